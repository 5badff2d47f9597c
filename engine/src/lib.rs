//! sortie's engine: the scenario model, the ECS data model and tick phases, deterministic
//! random streams, and MCAP replays.
//!
//! Architecture invariants: nothing here reads the wall clock; nothing here knows a
//! planner (the planner choice is a type parameter supplied by `sortie-systems`); nothing
//! here depends on rapier (geometry goes through parry shapes only).

pub mod components;
pub mod events;
pub mod geometry;
pub mod input;
pub mod metrics;
pub mod replay;
pub mod scenario;
pub mod schedule;

/// The random streams live in `sortie-algorithms` (the optimisers draw from them too); this
/// is their old path.
pub use sortie_algorithms::rng;

pub use glam::DVec2;
