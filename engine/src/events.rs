//! Things that happen during a run (crash, arrival, replan, plan outcome), logged in a
//! resource that systems append to and the recorder drains every tick.

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// One event. Ordering within a tick is made stable by the recorder (by UAV id, then the
/// order systems ran in), so the parallel executor cannot reorder the replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimEvent {
    pub tick: u64,
    pub uav_id: u32,
    #[serde(flatten)]
    pub kind: EventKind,
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// The UAV touched an obstacle, another UAV or left the world.
    Crash { cause: CrashCause },
    /// The UAV reached its goal within tolerance.
    Arrived,
    /// A planner produced a new path; `reason` says why.
    Replanned { planner: String, reason: String },
    /// A planner's outcome that is data, not an error (e.g. no path within the budget).
    PlanStatus { planner: String, status: String, detail: String },
    /// Planner-specific state change (e.g. a formation state machine).
    Note { source: String, text: String },
}

/// What a UAV crashed into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "with", rename_all = "snake_case")]
pub enum CrashCause {
    Obstacle { obstacle_id: u32 },
    Uav { other_id: u32 },
    OutOfBounds,
}

/// The events of the current tick, in push order.
#[derive(Resource, Debug, Default)]
pub struct EventLog {
    pending: Vec<SimEvent>,
}

impl EventLog {
    pub fn push(&mut self, tick: u64, uav_id: u32, kind: EventKind) {
        self.pending.push(SimEvent { tick, uav_id, kind });
    }

    /// Takes this tick's events in the canonical order: stable sort by UAV id.
    pub fn drain_sorted(&mut self) -> Vec<SimEvent> {
        let mut out = std::mem::take(&mut self.pending);
        out.sort_by_key(|e| e.uav_id);
        out
    }
}
