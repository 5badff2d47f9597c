//! sortie's engine: the scenario model, the ECS data model and tick phases, deterministic
//! random streams, and MCAP replays.
//!
//! Architecture invariants: nothing here reads the wall clock; nothing here knows a
//! planner (the planner choice is a type parameter supplied by `sortie-systems`); nothing
//! here depends on rapier (geometry goes through parry shapes only).

pub mod components;
pub mod events;
pub mod geometry;
pub mod metrics;
pub mod replay;
pub mod rng;
pub mod scenario;
pub mod schedule;

pub use glam::DVec2;
