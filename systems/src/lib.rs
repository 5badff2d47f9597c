//! sortie's behaviour: sensing, dynamics, collision, metrics and planners as bevy systems,
//! and the run loop that assembles them around the engine's data model.
//!
//! Architecture invariant: planner cores (`planners/*/core.rs`) never import bevy_ecs.

pub mod comms;
pub mod dynamics;
pub mod formation;
pub mod kinematics;
pub mod measure;
pub mod neighbours;
pub mod physics;
pub mod planner_channels;
pub mod planners;
pub mod scenes;
pub mod sensing;
pub mod sim;
pub mod space;

// The shared algorithms live in `sortie-algorithms`, which cannot see bevy; their old paths
// (`crate::optim`, `sortie_systems::grid`, …) stay valid through these re-exports.
// `formation`, `kinematics` and `space` are modules of their own here: they add what
// needs the engine's components or the physics world.
pub use sortie_algorithms::{clustering, grid, optim, perception, regions, risk, stats, wall_time};

pub use planners::PlannerConfig;
pub use sim::{RunOptions, RunResult, SimError, Simulation, Source, simulate};
