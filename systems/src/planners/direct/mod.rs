//! `direct`: turn toward the goal as fast as the limits allow and fly at cruise speed.
//!
//! Not from a paper: the engine's own baseline, so the pipeline runs end to end and every
//! planner has a floor to beat. It knows only its own pose and the goal (no sensing), so it
//! crashes into whatever lies on the straight line: that is the point of a floor.

mod core;
mod params;
mod system;

pub use core::direct_command;
pub use params::DirectParams;
pub use system::{Direct, DirectPlanner, plan_direct};
