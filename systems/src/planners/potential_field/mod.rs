//! `potential_field`: the artificial potential field of Khatib (1986), "Real-time obstacle
//! avoidance for manipulators and mobile robots", IJRR 5(1): the goal attracts, every sensed
//! obstacle within its influence distance repels, and the UAV turns toward the resultant
//! force. The classic reactive baseline every UAV paper compares against, and the planner
//! that shows a planner is one folder plus one registry line: its own channel
//! (`/potential_field/forces`), budget and typed metrics are declared here.
//!
//! - `params.rs`: the gains and distances (defaults and their reasons in the field docs).
//! - `core.rs`: the forces (pure: positions in, vectors out).
//! - `system.rs`: the ECS wrapper (plan phase every tick, figures in the measure phase, the
//!   forces on its channel in the record phase).
//!
//! Known limits, kept on purpose (a baseline is as strong as its paper, no stronger): a
//! local minimum where attraction and repulsion cancel stalls the UAV (the `stall_ticks`
//! figure counts it), and a goal close to an obstacle is hard to reach (GNRON). Choices of
//! ours are in `docs/planners/potential_field.md`.

mod core;
mod params;
mod system;

pub use core::{Forces, attraction, forces, repulsion};
pub use params::PotentialFieldParams;
pub use system::{PotentialField, PotentialFieldPlanner};
