//! `leader_follower`: smooth online planning for one UAV with a two-level leader-follower
//! decision model and a discrete decision rule set, against the fixed-interval greedy
//! baseline M2 (paper 003 `003_2854966ea03ae3ad.txt`).
//!
//! - `params.rs`: §IV's values (v, Ω, ρ), eq. (4)'s constants (ours), Step 2's grid, M2's
//!   interval and yaw-rate bound (inferred from Table II).
//! - `core.rs`: b₁–b₃, Table I, Steps 2–8 (follower: least D, eq. 6; leader: least |η|,
//!   eq. 5), M2, and Definitions 1–2's smoothness counted per planning event.
//! - `system.rs`: the ECS wrapper (planning events in the plan phase, the peak risk in the
//!   measure phase).
//!
//! The risk model (eq. 4) is the shared layer `crate::risk`; the arc of eq. (6) is
//! `crate::kinematics::arc_end`.

pub mod core;
pub mod params;
mod system;

pub use params::{Greedy, LeaderFollowerParams, Method};
pub use system::{LeaderFollower, LeaderFollowerPlanner};
