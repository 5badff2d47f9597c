//! Parameters of `field_dstar` (paper 004). The paper gives no numeric table for the planner
//! or the formation; the defaults are a careful reimplementation's choices, each recorded in
//! docs/planners/field_dstar.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

use super::core::Extraction;

/// Which grid search plans the route (the paper's planner and the baselines it is compared
/// with, §2.3; Ferguson & Stentz 2006 §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Search {
    /// Field D*: incremental, interpolated (Algorithms 2–5).
    FieldDStar,
    /// D* Lite on the same 8-connected grid: incremental, node to node.
    DStarLite,
    /// A* on the same 8-connected grid, from scratch on every replan.
    AStar,
}

/// How path extraction treats Algorithm 5's case 2 (f > b).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PathExtraction {
    /// Ferguson & Stentz: the point x along s–s₁ (Alg. 2 line 27), then s₂.
    Exact,
    /// Paper 004's simplification: straight to s₂.
    StraightToS2,
    /// Not the paper's: the cheapest point on the surrounding cells' boundary at each step
    /// (see `core::Extraction::Continuous`); closer to Field D*'s value than Algorithm 5.
    Continuous,
}

impl From<PathExtraction> for Extraction {
    fn from(p: PathExtraction) -> Self {
        match p {
            PathExtraction::Exact => Extraction::Exact,
            PathExtraction::StraightToS2 => Extraction::StraightToS2,
            PathExtraction::Continuous => Extraction::Continuous,
        }
    }
}

/// What a follower does when its leader falls silent for `leader_timeout` (the paper says
/// nothing; both are sortie's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LeaderLoss {
    /// Plan with its own radar map and fly to its own goal (the formation dissolves).
    FlyAlone,
    /// Run FloodMax again with whoever still answers; the new leader plans for the
    /// survivors, who keep the shape they are in when the election ends.
    Reelect,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldDStarParams {
    /// The grid search: Field D* (the paper's) or a baseline (see [`Search`]).
    pub search: Search,
    /// How the path is read off the Field D* values (see [`PathExtraction`]).
    pub extraction: PathExtraction,
    /// Edge of a grid cell, m. The grid covers the world bounds (§2.3.4, nodes at corners).
    pub cell_size: f64,
    /// Traversal cost c of a cell with a radar return in it; its 8 neighbours get c/2, the
    /// buffer zone of §2.2.1. Free and unknown cells cost 1.
    pub obstacle_cost: f64,
    /// Rings of buffer cells around a hit (1: the paper's 8 neighbours). A leader whose
    /// followers fly beside it can widen it to keep the whole formation clear: paper 004's
    /// followers hit obstacles the leader's path only just missed (§4.2).
    pub buffer_cells: u32,
    /// Commanded speed on a straight leg, m/s (clamped to the UAV's limits).
    pub cruise_speed: f64,
    /// Heading controller (§2.1.2 in spirit): turn rate = gain × heading error, 1/s.
    pub heading_gain: f64,
    /// Heading error, rad, at which the speed has fallen to the UAV's minimum; below it the
    /// speed falls linearly from cruise (the paper's UAVs slow for large corrections, §4.2).
    pub slow_heading_error: f64,
    /// A waypoint counts as reached within this distance, m.
    pub waypoint_radius: f64,
    /// FloodMax's D: rounds before a UAV decides (1 for the complete network of §3.2).
    pub election_rounds: u32,
    /// A follower that has heard nothing from its leader for this long, s, flies to its own
    /// goal with its own planner (the documented safe behaviour).
    pub leader_timeout: f64,
    /// What a follower does when its leader falls silent (default `FlyAlone`).
    pub leader_loss: LeaderLoss,
    /// Drop every packet addressed to this UAV (a radio failure, for the drop-out test).
    pub deaf: bool,
    /// Sim time, s, at which this UAV's radio fails for good: from then it sends and hears
    /// nothing (a leader drop-out; default: never). The UAV flies on with its own planner.
    pub radio_fails_at: Option<f64>,
}

impl Default for FieldDStarParams {
    fn default() -> Self {
        Self {
            search: Search::FieldDStar,
            extraction: PathExtraction::Exact,
            cell_size: 5.0,
            obstacle_cost: 50.0,
            buffer_cells: 1,
            cruise_speed: 10.0,
            heading_gain: 2.0,
            slow_heading_error: 1.2,
            waypoint_radius: 4.0,
            election_rounds: 1,
            leader_timeout: 3.0,
            leader_loss: LeaderLoss::FlyAlone,
            deaf: false,
            radio_fails_at: None,
        }
    }
}

/// The widest buffer zone: each radar hit marks (2b + 1)² cells.
pub const MAX_BUFFER_CELLS: u32 = 16;

impl FieldDStarParams {
    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.positive(&format!("{path}.cell_size"), self.cell_size);
        if is.finite(&format!("{path}.obstacle_cost"), self.obstacle_cost) && self.obstacle_cost < 2.0 {
            is.push(
                format!("{path}.obstacle_cost"),
                format!(
                    "expected at least 2 (its buffer c/2 must cost at least a free cell's 1), found {}",
                    sortie_engine::scenario::number(self.obstacle_cost)
                ),
            );
        }
        is.positive(&format!("{path}.cruise_speed"), self.cruise_speed);
        is.positive(&format!("{path}.heading_gain"), self.heading_gain);
        is.within(&format!("{path}.slow_heading_error"), self.slow_heading_error, 1e-3, std::f64::consts::PI);
        is.positive(&format!("{path}.waypoint_radius"), self.waypoint_radius);
        if self.election_rounds == 0 {
            is.push(format!("{path}.election_rounds"), "expected at least 1 (the network's diameter)");
        }
        is.positive(&format!("{path}.leader_timeout"), self.leader_timeout);
        if let Some(t) = self.radio_fails_at {
            is.non_negative(&format!("{path}.radio_fails_at"), t);
        }
        if self.buffer_cells > MAX_BUFFER_CELLS {
            is.push(
                format!("{path}.buffer_cells"),
                format!("expected 0 to {MAX_BUFFER_CELLS} rings (the paper uses 1), found {}", self.buffer_cells),
            );
        }
    }
}
