//! Reading sortie replays back: the embedded scenario and seed, the messages, a digest of
//! the decoded records, and where two replays first differ.

use std::collections::BTreeMap;

use mcap::{MessageStream, Summary};
use sha2::{Digest, Sha256};

use super::{END_METADATA, REPLAY_FORMAT, RUN_METADATA, ReplayError, SCENARIO_ATTACHMENT};

/// One decoded message.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadMessage {
    pub topic: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// A replay's contents.
#[derive(Debug, Clone)]
pub struct Replay {
    pub library: String,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<(String, String, Vec<u8>)>,
    pub messages: Vec<ReadMessage>,
    /// Schema name per topic.
    pub channels: BTreeMap<String, String>,
    /// Message encoding per topic (`json`, `protobuf`).
    pub encodings: BTreeMap<String, String>,
}

impl Replay {
    /// Reads a replay from untrusted bytes: the whole file is checked first (lengths bounded,
    /// every CRC; see [`super::integrity`]), and a panic inside the `mcap` crate on a file
    /// that still fools it becomes an error, never a crash.
    pub fn parse(bytes: &[u8]) -> Result<Self, ReplayError> {
        super::integrity::check(bytes)?;
        std::panic::catch_unwind(|| Self::parse_checked(bytes)).unwrap_or_else(|panic| {
            let why = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(ReplayError::Corrupt(format!("the MCAP reader gave up on this file ({why})")))
        })
    }

    fn parse_checked(bytes: &[u8]) -> Result<Self, ReplayError> {
        let library = match mcap::read::LinearReader::new(bytes)?.next() {
            Some(Ok(mcap::records::Record::Header(h))) => h.library,
            _ => {
                return Err(ReplayError::NotSortie("the file does not start with an MCAP header".into()));
            }
        };
        let summary = Summary::read(bytes)?.ok_or_else(|| ReplayError::NotSortie("no summary section".into()))?;
        let mut metadata = BTreeMap::new();
        for idx in &summary.metadata_indexes {
            let m = mcap::read::metadata(bytes, idx)?;
            metadata.insert(m.name, m.metadata);
        }
        let mut attachments = Vec::new();
        for idx in &summary.attachment_indexes {
            let a = mcap::read::attachment(bytes, idx)?;
            attachments.push((a.name, a.media_type, a.data.into_owned()));
        }
        let (mut channels, mut encodings) = (BTreeMap::new(), BTreeMap::new());
        for ch in summary.channels.values() {
            let schema = ch.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
            channels.insert(ch.topic.clone(), schema);
            encodings.insert(ch.topic.clone(), ch.message_encoding.clone());
        }
        let mut messages = Vec::new();
        for m in MessageStream::new(bytes)? {
            let m = m?;
            messages.push(ReadMessage {
                topic: m.channel.topic.clone(),
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            });
        }
        Ok(Self { library, metadata, attachments, messages, channels, encodings })
    }

    fn run_field(&self, key: &str) -> Result<&str, ReplayError> {
        self.metadata
            .get(RUN_METADATA)
            .and_then(|m| m.get(key))
            .map(String::as_str)
            .ok_or_else(|| ReplayError::NotSortie(format!("metadata `{RUN_METADATA}` has no `{key}`")))
    }

    /// The replay-format number in the header's library string (`sortie replay format N`).
    pub fn format(&self) -> Option<u32> {
        self.library.strip_prefix("sortie replay format ")?.parse().ok()
    }

    /// An error unless this build writes the same replay format: readers that decode
    /// messages (`sortie plot`) cannot read another format's channels.
    pub fn ensure_current_format(&self) -> Result<(), ReplayError> {
        match self.format() {
            Some(REPLAY_FORMAT) => Ok(()),
            Some(found) => Err(ReplayError::OtherFormat { found, expected: REPLAY_FORMAT }),
            None => Err(ReplayError::NotSortie(format!("header library {:?} is not sortie's", self.library))),
        }
    }

    /// The scenario text the run was made from.
    pub fn scenario_text(&self) -> Result<String, ReplayError> {
        let (_, _, data) = self
            .attachments
            .iter()
            .find(|(n, ..)| n == SCENARIO_ATTACHMENT)
            .ok_or_else(|| ReplayError::NotSortie(format!("no `{SCENARIO_ATTACHMENT}` attachment")))?;
        String::from_utf8(data.clone()).map_err(|_| ReplayError::NotSortie("scenario attachment is not UTF-8".into()))
    }

    pub fn seed(&self) -> Result<u64, ReplayError> {
        self.run_field("seed")?.parse().map_err(|_| ReplayError::NotSortie("seed is not a number".into()))
    }

    pub fn dt_ns(&self) -> Result<u64, ReplayError> {
        self.run_field("dt_ns")?.parse().map_err(|_| ReplayError::NotSortie("dt_ns is not a number".into()))
    }

    /// `complete`, a fault, or `None` when the end record is missing.
    pub fn outcome(&self) -> Option<&str> {
        self.metadata.get(END_METADATA).and_then(|m| m.get("outcome")).map(String::as_str)
    }

    /// SHA-256 over the decoded records (metadata, attachments, messages in file order),
    /// independent of compression and chunking: a change here is a simulation change.
    pub fn records_digest(&self) -> String {
        let mut h = Sha256::new();
        let mut field = |b: &[u8]| {
            h.update((b.len() as u64).to_le_bytes());
            h.update(b);
        };
        field(self.library.as_bytes());
        for (name, kv) in &self.metadata {
            field(name.as_bytes());
            for (k, v) in kv {
                field(k.as_bytes());
                field(v.as_bytes());
            }
        }
        for (name, media, data) in &self.attachments {
            field(name.as_bytes());
            field(media.as_bytes());
            field(data);
        }
        for m in &self.messages {
            field(m.topic.as_bytes());
            field(&m.sequence.to_le_bytes());
            field(&m.log_time.to_le_bytes());
            field(&m.publish_time.to_le_bytes());
            field(&m.data);
        }
        hex(&h.finalize())
    }
}

/// Where two replays first differ.
#[derive(Debug, Clone, PartialEq)]
pub enum Divergence {
    /// The same messages but different metadata or attachments.
    Header { what: String },
    /// Message `index` differs (or exists in only one file).
    Message { index: usize, topic: String, log_time: u64, tick: Option<u64>, detail: String },
    /// Messages and records agree; only the encoding of the file differs (compression,
    /// chunking, library version).
    Encoding,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Divergence::Header { what } => {
                write!(f, "records differ before the first message: {what}")
            }
            Divergence::Message { index, topic, tick, log_time, detail } => {
                let at = tick.map_or(format!("log_time {log_time} ns"), |t| format!("tick {t}"));
                write!(f, "first diverging message: #{index} on channel {topic} at {at}: {detail}")
            }
            Divergence::Encoding => write!(f, "decoded records are identical; only the file encoding differs"),
        }
    }
}

/// Compares `expected` with `actual`; `None` when the decoded records are identical.
pub fn first_divergence(expected: &Replay, actual: &Replay, dt_ns: Option<u64>) -> Option<Divergence> {
    let tick = |t: u64| dt_ns.filter(|d| *d > 0).map(|d| t / d);
    let n = expected.messages.len().max(actual.messages.len());
    for i in 0..n {
        match (expected.messages.get(i), actual.messages.get(i)) {
            (Some(a), Some(b)) if a == b => continue,
            (Some(a), Some(b)) => {
                let detail = if a.topic != b.topic {
                    format!("expected a message on {}, found one on {}", a.topic, b.topic)
                } else if a.log_time != b.log_time {
                    format!("expected log_time {}, found {}", a.log_time, b.log_time)
                } else {
                    format!("payload differs at byte {}", first_byte_diff(&a.data, &b.data))
                };
                return Some(Divergence::Message {
                    index: i,
                    topic: a.topic.clone(),
                    log_time: a.log_time,
                    tick: tick(a.log_time),
                    detail,
                });
            }
            (Some(a), None) => {
                return Some(Divergence::Message {
                    index: i,
                    topic: a.topic.clone(),
                    log_time: a.log_time,
                    tick: tick(a.log_time),
                    detail: "missing from the new run".into(),
                });
            }
            (None, Some(b)) => {
                return Some(Divergence::Message {
                    index: i,
                    topic: b.topic.clone(),
                    log_time: b.log_time,
                    tick: tick(b.log_time),
                    detail: "extra in the new run".into(),
                });
            }
            (None, None) => unreachable!("i < max(len)"),
        }
    }
    if expected.metadata != actual.metadata {
        return Some(Divergence::Header { what: "metadata".into() });
    }
    if expected.attachments != actual.attachments {
        return Some(Divergence::Header { what: "attachments".into() });
    }
    if expected.library != actual.library {
        return Some(Divergence::Header { what: format!("library `{}` vs `{}`", expected.library, actual.library) });
    }
    None
}

fn first_byte_diff(a: &[u8], b: &[u8]) -> usize {
    a.iter().zip(b).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()))
}

/// Lower-case hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of raw bytes, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// The readable summary kept beside a golden replay: per channel, message count, first and
/// last time and a digest of the payloads, so a reviewer sees what a re-bless changed.
pub fn golden_summary(name: &str, bytes: &[u8], r: &Replay) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "golden replay {name}.mcap");
    let _ = writeln!(s, "bytes    {}", bytes.len());
    let _ = writeln!(s, "sha256   {}", sha256_hex(bytes));
    let _ = writeln!(s, "records  {}", r.records_digest());
    let _ = writeln!(s, "outcome  {}", r.outcome().unwrap_or("missing"));
    let _ = writeln!(
        s,
        "{:<18} {:>8} {:>12} {:>12}  payload sha256 (first 16)",
        "channel", "messages", "first_s", "last_s"
    );
    for topic in r.channels.keys() {
        let msgs: Vec<&ReadMessage> = r.messages.iter().filter(|m| &m.topic == topic).collect();
        let mut h = Sha256::new();
        for m in &msgs {
            h.update(&m.data);
        }
        let first = msgs.first().map_or(0, |m| m.log_time) as f64 * 1e-9;
        let last = msgs.last().map_or(0, |m| m.log_time) as f64 * 1e-9;
        let _ = writeln!(s, "{topic:<18} {:>8} {first:>12.3} {last:>12.3}  {}", msgs.len(), &hex(&h.finalize())[..16]);
    }
    s
}
