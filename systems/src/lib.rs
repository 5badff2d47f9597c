//! sortie's behaviour: sensing, dynamics, collision, metrics and planners as bevy systems,
//! and the run loop that assembles them around the engine's data model.
//!
//! Architecture invariant: planner cores (`planners/*/core.rs`) never import bevy_ecs.

pub mod clustering;
pub mod comms;
pub mod dynamics;
pub mod formation;
pub mod grid;
pub mod kinematics;
pub mod measure;
pub mod neighbours;
pub mod optim;
pub mod perception;
pub mod physics;
pub mod planners;
pub mod regions;
pub mod risk;
pub mod scenes;
pub mod sensing;
pub mod sim;
pub mod space;
pub mod stats;
pub mod wall_time;

pub use planners::PlannerConfig;
pub use sim::{RunOptions, RunResult, SimError, Simulation, Source, simulate};
