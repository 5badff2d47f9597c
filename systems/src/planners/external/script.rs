//! The recorded commands of an `external` run: what `/external/commands` holds, and how a
//! re-simulation reads them back.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sortie_engine::replay::read::Replay;

/// The topic the commands are recorded on.
pub const COMMANDS_TOPIC: &str = "/external/commands";

/// One tick's commands: `{"tick": 12, "commands": [{"uav": 1, "speed": 20.0, "turn_rate": 0.1}]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandRecord {
    pub tick: u64,
    pub commands: Vec<UavCommand>,
}

/// One UAV's command: speed (m/s) and turn rate (rad/s), before the UAV's limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavCommand {
    pub uav: u32,
    pub speed: f64,
    pub turn_rate: f64,
}

/// The commands of a whole run, by tick, then UAV id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExternalScript(pub BTreeMap<u64, BTreeMap<u32, (f64, f64)>>);

#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    #[error("{COMMANDS_TOPIC} message {index}: {why}")]
    BadMessage { index: usize, why: String },
    #[error("{COMMANDS_TOPIC} message {index}: tick {tick} given twice, or out of order")]
    OutOfOrder { index: usize, tick: u64 },
}

impl ExternalScript {
    /// The commands a replay recorded, or `None` when it has none (no `external` UAV).
    pub fn from_replay(replay: &Replay) -> Result<Option<Self>, ScriptError> {
        let mut script = BTreeMap::new();
        let mut last: Option<u64> = None;
        let on_topic = replay.messages.iter().filter(|m| m.topic == COMMANDS_TOPIC);
        for (index, m) in on_topic.enumerate() {
            let record: CommandRecord = serde_json::from_slice(&m.data)
                .map_err(|e| ScriptError::BadMessage { index, why: e.to_string() })?;
            if last.is_some_and(|t| t >= record.tick) {
                return Err(ScriptError::OutOfOrder { index, tick: record.tick });
            }
            last = Some(record.tick);
            let mut tick = BTreeMap::new();
            for c in record.commands {
                if !(c.speed.is_finite() && c.turn_rate.is_finite()) {
                    return Err(ScriptError::BadMessage { index, why: format!("UAV {}: a command that is not finite", c.uav) });
                }
                tick.insert(c.uav, (c.speed, c.turn_rate));
            }
            script.insert(record.tick, tick);
        }
        Ok((last.is_some()).then_some(Self(script)))
    }
}
