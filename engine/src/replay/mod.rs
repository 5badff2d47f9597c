//! MCAP replays: byte-identical for the same scenario and seed.
//!
//! Everything that reaches the bytes is pinned here: the header's library string (sortie's
//! replay format, never the mcap crate's version), zstd at a fixed level with no worker
//! threads, a fixed chunk size, channels registered in one fixed order, log_time =
//! publish_time = sim time, and no wall clock anywhere. The scenario's RON text is attached
//! and the seed is in the metadata, so `sortie verify` can re-simulate from the file alone.

pub mod foxglove;
pub mod integrity;
pub mod messages;
pub mod pipe;
pub mod read;
pub mod record;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::sync::{Arc, OnceLock};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};

pub use crate::scenario::ReplayLayout;

/// Version of sortie's replay layout (channels, schemas, metadata keys). Bump it whenever
/// a change makes old replays differ from what this build writes.
pub const REPLAY_FORMAT: u32 = 5;

/// The header's `library` string.
pub fn library_string() -> String {
    format!("sortie replay format {REPLAY_FORMAT}")
}

/// Attachment name of the embedded scenario text.
pub const SCENARIO_ATTACHMENT: &str = "scenario.ron";
/// Metadata record describing the run (seed, versions).
pub const RUN_METADATA: &str = "sortie.run";
/// Metadata record written last: how the run ended.
pub const END_METADATA: &str = "sortie.end";

/// Zstd level and chunk size: part of the replay format.
const ZSTD_LEVEL: u32 = 3;
/// The fleet layout's zstd level, -20 (zstd's fast strategy, skipping ahead 20× as fast
/// through input that does not match): its chunks are columns of doubles. On the 1 000-UAV
/// benchmark, compressing them at level 3 costs about as much as the rest of the tick's
/// recording; at -20 it takes ~2/5 of level 3's time (zstd's own timing, the same messages)
/// for chunks ~4× larger there (a grid flying in step compresses 25×) and ~15 % larger on
/// irregular fleets, whose coordinates compress little at any level. Levels below -20 gained
/// nothing measurable. `WriteOptions::compression_level` takes a `u32` that mcap 0.26 casts
/// back with `as i32`, so -20 is passed as its two's-complement bits; the fleet golden replay
/// pins the result (another level would change its bytes).
const FLEET_ZSTD_LEVEL: u32 = (-20i32).cast_unsigned();
const CHUNK_SIZE: u64 = 256 * 1024;

/// sortie's channels: the engine's, in registration order (which fixes their ids), and the
/// channels services and planners register ([`Topic::Extra`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    /// Bounds and obstacles, once at t = 0.
    World,
    /// UAV bodies, headings, sensor footprints (frame-locked to `uav/<id>`) and goals.
    Uavs,
    /// world → `uav/<id>` transforms, every recorded tick.
    Transforms,
    /// Flown trails, a segment every `trail_every` recorded ticks.
    Trails,
    /// Planned paths, whenever a planner replans.
    Plans,
    /// Radar and ray-fan hit points, every recorded tick.
    Detections,
    /// Per-UAV state, every recorded tick.
    State,
    /// Events (crash, arrival, replan…), as they happen.
    Events,
    /// Final metrics, once at the end.
    Metrics,
    /// A channel a service (the radio's `/links`) or a planner (`/beliefs`, `/maps`, …)
    /// declares; registered after the engine's channels, in name order, only in replays of
    /// runs that have that service or planner.
    Extra(Channel),
    /// The fleet's state as columns, every recorded tick: the fleet layout's `/sortie/state`
    /// (only in fleet-layout replays; this and [`Topic::FleetPoints`] are registered last).
    Fleet,
    /// The fleet as one Foxglove point cloud (x, y, status), every `trail_every` recorded
    /// ticks and at the end: the fleet layout's view of the UAVs in Foxglove's 3D panel.
    FleetPoints,
}

/// A channel that a service or planner declares: its topic name and schema. The engine knows
/// none of them; the run registers those of the services and planners it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Channel {
    /// The topic, e.g. `/beliefs`.
    pub name: &'static str,
    pub schema: ChannelSchema,
}

impl Channel {
    /// A channel of `foxglove.SceneUpdate` messages in JSON, as most planner channels are.
    pub const fn scene(name: &'static str) -> Self {
        Self { name, schema: SCENE_UPDATE_JSON }
    }
}

/// `foxglove.SceneUpdate` in JSON, with Foxglove's published JSON Schema.
pub const SCENE_UPDATE_JSON: ChannelSchema = ChannelSchema {
    name: "foxglove.SceneUpdate",
    encoding: "jsonschema",
    data: include_str!("schemas/foxglove.SceneUpdate.json").as_bytes(),
    message_encoding: "json",
};

impl Topic {
    /// The engine's channels of every replay, in registration order (the declared ones,
    /// [`Topic::Extra`], follow when the run has them, then the fleet layout's).
    pub const ALL: [Topic; 9] = [
        Topic::World,
        Topic::Uavs,
        Topic::Transforms,
        Topic::Trails,
        Topic::Plans,
        Topic::Detections,
        Topic::State,
        Topic::Events,
        Topic::Metrics,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Topic::World => "/world",
            Topic::Uavs => "/uavs",
            Topic::Transforms => "/tf",
            Topic::Trails => "/trails",
            Topic::Plans => "/plans",
            Topic::Detections => "/detections",
            Topic::State => "/sortie/state",
            Topic::Events => "/sortie/events",
            Topic::Metrics => "/sortie/metrics",
            Topic::Extra(channel) => channel.name,
            Topic::Fleet => "/sortie/fleet",
            Topic::FleetPoints => "/fleet",
        }
    }

    /// The channel's schema: name, schema encoding and schema data.
    pub fn schema(self) -> ChannelSchema {
        let json = |name: &'static str, text: &'static str| ChannelSchema {
            name,
            encoding: "jsonschema",
            data: text.as_bytes(),
            message_encoding: "json",
        };
        match self {
            Topic::World | Topic::Uavs | Topic::Plans => SCENE_UPDATE_JSON,
            Topic::Extra(channel) => channel.schema,
            Topic::Trails | Topic::Detections => ChannelSchema {
                name: "foxglove.SceneUpdate",
                encoding: "protobuf",
                data: published_schema::<::foxglove::messages::SceneUpdate>(&SCENE_UPDATE),
                message_encoding: "protobuf",
            },
            Topic::Transforms => ChannelSchema {
                name: "foxglove.FrameTransforms",
                encoding: "protobuf",
                data: published_schema::<::foxglove::messages::FrameTransforms>(&FRAME_TRANSFORMS),
                message_encoding: "protobuf",
            },
            Topic::State => ChannelSchema {
                name: "sortie.UavStates",
                encoding: "protobuf",
                data: messages::uav_states_schema(),
                message_encoding: "protobuf",
            },
            Topic::Fleet => ChannelSchema {
                name: "sortie.FleetState",
                encoding: "protobuf",
                data: messages::fleet_state_schema(),
                message_encoding: "protobuf",
            },
            Topic::FleetPoints => ChannelSchema {
                name: "foxglove.PointCloud",
                encoding: "protobuf",
                data: published_schema::<::foxglove::messages::PointCloud>(&POINT_CLOUD),
                message_encoding: "protobuf",
            },
            Topic::Events => json("sortie.Event", include_str!("schemas/sortie.Event.json")),
            Topic::Metrics => json("sortie.RunReport", include_str!("schemas/sortie.RunReport.json")),
        }
    }
}

/// A channel's schema as the MCAP file declares it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct ChannelSchema {
    pub name: &'static str,
    /// `jsonschema` or `protobuf` (a binary `FileDescriptorSet`).
    pub encoding: &'static str,
    pub data: &'static [u8],
    /// `json` or `protobuf`.
    pub message_encoding: &'static str,
}

static SCENE_UPDATE: OnceLock<Vec<u8>> = OnceLock::new();
static FRAME_TRANSFORMS: OnceLock<Vec<u8>> = OnceLock::new();
static POINT_CLOUD: OnceLock<Vec<u8>> = OnceLock::new();

/// Foxglove's published descriptor (`FileDescriptorSet`) of `M`, from the `foxglove` crate.
fn published_schema<M: ::foxglove::Encode>(cell: &'static OnceLock<Vec<u8>>) -> &'static [u8] {
    cell.get_or_init(|| {
        M::get_schema().expect("the foxglove crate ships a descriptor for its message types").data.into_owned()
    })
}

/// One message on its way into the file.
#[derive(Debug, Clone)]
pub struct OutMessage {
    pub topic: Topic,
    pub log_time_ns: u64,
    pub data: Payload,
}

/// A message's bytes, or what the writer encodes into them: `/tf`, `/sortie/state` and
/// `/sortie/fleet` are written for every UAV at every recorded tick, the trails and the
/// detections whenever they are due, and encoding them was most of what recording cost the
/// simulation's thread, so the writer (on its own thread, see [`pipe`]) does it. The bytes are
/// the same wherever they are encoded.
#[derive(Debug, Clone)]
pub enum Payload {
    Bytes(Vec<u8>),
    /// `sortie.UavStates`, written by [`messages::encode_uav_states`].
    UavStates(messages::UavStates),
    /// `sortie.FleetState`, written by [`messages::encode_fleet_columns`]; shared with the
    /// recorder, which keeps the last tick's for the fleet's view (`Arc`: no copy).
    FleetState(Arc<messages::FleetColumns>),
    /// `foxglove.FrameTransforms` from `world`, written by [`messages::encode_uav_frames`].
    Transforms(messages::UavFrames),
    /// A `foxglove.SceneUpdate` (the trails, the sensors' detections), encoded by prost on
    /// the writer's thread: the same bytes as `encode_to_vec` on the run's.
    Scene(::foxglove::messages::SceneUpdate),
}

impl Payload {
    /// About how many bytes it encodes to (exact for bytes; a UAV's row is at most ~52, its
    /// columns' share ~46, its transform ~96).
    pub fn size_hint(&self) -> usize {
        match self {
            Payload::Bytes(bytes) => bytes.len(),
            Payload::UavStates(states) => 16 + states.uavs.len() * 52,
            Payload::FleetState(columns) => 32 + columns.ids().len() * 46,
            Payload::Transforms(frames) => frames.frames.len() * 96,
            Payload::Scene(update) => scene_size_hint(update),
        }
    }

    /// Its bytes, encoded into `scratch` when it holds rows.
    pub fn encoded<'a>(&'a self, scratch: &'a mut Vec<u8>) -> &'a [u8] {
        scratch.clear();
        match self {
            Payload::Bytes(bytes) => return bytes,
            Payload::UavStates(states) => messages::encode_uav_states(states, scratch),
            Payload::FleetState(columns) => messages::encode_fleet_columns(columns, scratch),
            Payload::Transforms(frames) => messages::encode_uav_frames(frames, record::WORLD_FRAME, scratch),
            Payload::Scene(update) => prost::Message::encode_raw(update, scratch),
        }
        scratch
    }
}

/// About how many bytes a scene update of lines encodes to (an entity's stamp, frame and id,
/// a line's pose, colour and type, 29 bytes a point at most), without walking it as prost's
/// exact `encoded_len` would: the channels that carry these have only line primitives.
fn scene_size_hint(update: &::foxglove::messages::SceneUpdate) -> usize {
    let line = |l: &::foxglove::messages::LinePrimitive| 96 + l.points.len() * 29;
    update.entities.iter().map(|e| 128 + e.id.len() + e.lines.iter().map(line).sum::<usize>()).sum()
}

impl OutMessage {
    /// Serialises `value` as JSON. Serialising sortie's own types cannot fail (no maps with
    /// non-string keys, no non-finite floats once the integrate phase has checked them).
    pub fn json(topic: Topic, log_time_ns: u64, value: &impl serde::Serialize) -> Self {
        let data = serde_json::to_vec(value).expect("replay messages serialise to JSON");
        Self { topic, log_time_ns, data: Payload::Bytes(data) }
    }

    /// Encodes `value` as protobuf (it cannot fail: the buffer is sized to the message).
    pub fn protobuf(topic: Topic, log_time_ns: u64, value: &impl prost::Message) -> Self {
        Self { topic, log_time_ns, data: Payload::Bytes(value.encode_to_vec()) }
    }

    /// A message of these bytes.
    pub fn bytes(topic: Topic, log_time_ns: u64, data: Vec<u8>) -> Self {
        Self { topic, log_time_ns, data: Payload::Bytes(data) }
    }
}

/// What goes into the run metadata record.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub scenario_name: String,
    pub scenario_text: String,
    pub seed: u64,
    pub dt_ns: u64,
    /// The channels the run's services and planners declare, registered after
    /// [`Topic::ALL`] in name order (a channel two planners share is registered once).
    pub channels: Vec<Channel>,
    /// How the fleet is laid out: it fixes the zstd level, and the fleet layout registers
    /// [`Topic::Fleet`] and [`Topic::FleetPoints`] after the declared channels.
    pub layout: ReplayLayout,
}

/// Errors from writing a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("not a sortie replay: {0}")]
    NotSortie(String),
    #[error("corrupt replay: {0}")]
    Corrupt(String),
    #[error("replay writer: {0}")]
    Writer(String),
    #[error(
        "replay format {found}, this sortie reads format {expected}: re-record it with this build from its scenario"
    )]
    OtherFormat { found: u32, expected: u32 },
}

/// The channels a replay registers, in order: [`Topic::ALL`], then the declared channels in
/// name order (each once), then the fleet layout's. The writer and the live stream use it.
pub fn registered_topics(declared: &[Channel], layout: ReplayLayout) -> Vec<Topic> {
    let fleet: &[Topic] = match layout {
        ReplayLayout::PerUav => &[],
        ReplayLayout::Fleet => &[Topic::Fleet, Topic::FleetPoints],
    };
    let mut declared = declared.to_vec();
    declared.sort_unstable_by_key(|c| c.name);
    declared.dedup_by_key(|c| c.name);
    Topic::ALL.into_iter().chain(declared.into_iter().map(Topic::Extra)).chain(fleet.iter().copied()).collect()
}

/// Writes one replay into memory; the caller puts the bytes on disk atomically.
pub struct ReplayWriter {
    writer: Writer<Cursor<Vec<u8>>>,
    /// Where rows are encoded (see [`Payload`]), kept between messages.
    scratch: Vec<u8>,
    channels: BTreeMap<Topic, u16>,
    sequences: BTreeMap<Topic, u32>,
}

impl ReplayWriter {
    pub fn new(info: &RunInfo) -> Result<Self, ReplayError> {
        let options = WriteOptions::new()
            .library(library_string())
            .profile("")
            .compression(Some(Compression::Zstd))
            .compression_level(match info.layout {
                ReplayLayout::PerUav => ZSTD_LEVEL,
                ReplayLayout::Fleet => FLEET_ZSTD_LEVEL,
            })
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE));
        let mut writer = options.create(Cursor::new(Vec::new()))?;
        let mut channels = BTreeMap::new();
        for topic in registered_topics(&info.channels, info.layout) {
            let schema = topic.schema();
            let schema_id = writer.add_schema(schema.name, schema.encoding, schema.data)?;
            let id = writer.add_channel(schema_id, topic.name(), schema.message_encoding, &BTreeMap::new())?;
            channels.insert(topic, id);
        }
        writer.write_metadata(&Metadata {
            name: RUN_METADATA.to_owned(),
            metadata: BTreeMap::from([
                ("scenario".to_owned(), info.scenario_name.clone()),
                ("seed".to_owned(), info.seed.to_string()),
                ("dt_ns".to_owned(), info.dt_ns.to_string()),
                ("sortie_version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
                ("replay_format".to_owned(), REPLAY_FORMAT.to_string()),
            ]),
        })?;
        writer.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: SCENARIO_ATTACHMENT.to_owned(),
            media_type: "text/x-ron".to_owned(),
            data: info.scenario_text.as_bytes().into(),
        })?;
        Ok(Self { writer, scratch: Vec::new(), channels, sequences: BTreeMap::new() })
    }

    pub fn write(&mut self, m: &OutMessage) -> Result<(), ReplayError> {
        let seq = self.sequences.entry(m.topic).or_insert(0);
        *seq += 1;
        let Some(&channel_id) = self.channels.get(&m.topic) else {
            return Err(ReplayError::NotSortie(format!(
                "a message on {}, a channel this replay did not register",
                m.topic.name()
            )));
        };
        let header = MessageHeader { channel_id, sequence: *seq, log_time: m.log_time_ns, publish_time: m.log_time_ns };
        self.writer.write_to_known_channel(&header, m.data.encoded(&mut self.scratch))?;
        Ok(())
    }

    /// Writes the end record and returns the file's bytes. `outcome` is `complete` for a run
    /// that ended by its end condition, otherwise the fault.
    pub fn finish(mut self, outcome: &str, ticks: u64) -> Result<Vec<u8>, ReplayError> {
        self.writer.write_metadata(&Metadata {
            name: END_METADATA.to_owned(),
            metadata: BTreeMap::from([
                ("outcome".to_owned(), outcome.to_owned()),
                ("ticks".to_owned(), ticks.to_string()),
            ]),
        })?;
        self.writer.finish()?;
        Ok(self.writer.into_inner().into_inner())
    }
}
