//! `sortie run --live`: the run's recorded messages streamed to Foxglove while it runs, over
//! Foxglove's WebSocket protocol (the `foxglove` crate's server).
//!
//! The stream only observes: it gets each batch of messages after the bake and after every
//! tick ([`sortie_systems::Simulation::observe_messages`]), as the replay writer does, encodes
//! them the same way and logs them on one Foxglove channel per replay channel, with the sim
//! time as log time. The wall clock is read for pacing alone (sleeping so that `speed` sim
//! seconds pass per wall second) and never reaches the run: the replay is the same bytes with
//! or without `--live` (`tests/live.rs`). The server runs on its own threads.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use sortie_engine::replay::{OutMessage, Topic};

/// Errors starting the stream.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error("--live {0}: expected HOST:PORT (e.g. 127.0.0.1:8765)")]
    Address(String),
    #[error("cannot start the Foxglove WebSocket server on {addr}: {why}")]
    Server { addr: String, why: String },
    #[error("cannot open the Foxglove channel {topic}: {why}")]
    Channel { topic: &'static str, why: String },
}

/// Notes the first subscription, so the run can wait for a viewer before it starts.
#[derive(Default)]
struct FirstSubscription(AtomicBool);

impl ServerListener for FirstSubscription {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// A running stream: the server and one channel per topic.
pub struct LiveStream {
    server: WebSocketServerHandle,
    subscribed: Arc<FirstSubscription>,
    channels: BTreeMap<Topic, Arc<RawChannel>>,
    scratch: Vec<u8>,
}

/// How long connected viewers get, after the run, to receive the messages still queued.
const DRAIN_GRACE: Duration = Duration::from_secs(2);

/// How long a viewer gets, after its first subscription, to subscribe to the rest.
const SUBSCRIBE_GRACE: Duration = Duration::from_millis(500);

impl LiveStream {
    /// Starts the server on `addr` (HOST:PORT; port 0 picks a free one) with a channel for
    /// each of `topics`.
    pub fn start(addr: &str, topics: &[Topic]) -> Result<Self, LiveError> {
        let (host, port) = addr.rsplit_once(':').ok_or_else(|| LiveError::Address(addr.to_owned()))?;
        let port: u16 = port.parse().map_err(|_| LiveError::Address(addr.to_owned()))?;
        if host.is_empty() {
            return Err(LiveError::Address(addr.to_owned()));
        }
        let subscribed = Arc::new(FirstSubscription::default());
        let server = WebSocketServer::new()
            .name("sortie")
            .bind(host, port)
            .listener(subscribed.clone())
            .start_blocking()
            .map_err(|e| LiveError::Server { addr: addr.to_owned(), why: e.to_string() })?;
        let mut channels = BTreeMap::new();
        for &topic in topics {
            let schema = topic.schema();
            let channel = ChannelBuilder::new(topic.name())
                .message_encoding(schema.message_encoding)
                .schema(Schema::new(schema.name, schema.encoding, schema.data))
                .build_raw()
                .map_err(|e| LiveError::Channel { topic: topic.name(), why: e.to_string() })?;
            channels.insert(topic, channel);
        }
        Ok(Self { server, subscribed, channels, scratch: Vec::new() })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Blocks until a viewer has subscribed to a channel (then gives it a moment for the
    /// rest), so that it sees the run from its first message.
    pub fn wait_for_viewer(&self) {
        while !self.subscribed.0.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(SUBSCRIBE_GRACE);
    }

    /// Logs a batch of recorded messages at their sim time.
    pub fn publish(&mut self, messages: &[OutMessage]) {
        for m in messages {
            if let Some(channel) = self.channels.get(&m.topic) {
                let bytes = m.data.encoded(&mut self.scratch);
                channel.log_with_meta(bytes, PartialMetadata { log_time: Some(m.log_time_ns) });
            }
        }
    }

    /// Stops the server (after the run: viewers keep what they received). foxglove's server
    /// has no flush: stopping drops what is still queued for a viewer (seen: the last 13 of
    /// 458 state messages, on a loaded machine). So a connected viewer gets up to
    /// [`DRAIN_GRACE`] to take the queue first; a viewer that disconnects ends the wait.
    pub fn stop(self) {
        let deadline = Instant::now() + DRAIN_GRACE;
        while self.server.client_count() > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        for channel in self.channels.values() {
            channel.close();
        }
        self.server.stop().wait_blocking();
    }
}

/// Sleeps so that `speed` sim seconds pass per wall second (`speed` 0: no pacing).
pub struct Pacer {
    started: Instant,
    speed: f64,
}

impl Pacer {
    pub fn new(speed: f64) -> Self {
        Self { started: Instant::now(), speed }
    }

    /// Waits until `sim_s` sim seconds are due.
    pub fn wait_until(&self, sim_s: f64) {
        if self.speed > 0.0 {
            let due = Duration::from_secs_f64(sim_s / self.speed);
            if let Some(left) = due.checked_sub(self.started.elapsed()) {
                std::thread::sleep(left);
            }
        }
    }
}
