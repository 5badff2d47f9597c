//! sortie's shared algorithms, in a crate that cannot see an ECS: kinematics, disc and
//! polygon geometry, obstacle regions, threat risk, cost grids and A*, the population
//! optimisers and the QP layer, perception's circle fit and grouping, clustering, formation
//! messages and election, statistics, and the deterministic random streams they draw from.
//!
//! Architecture invariant: this crate depends on neither bevy nor `sortie-engine`, so the
//! compiler, not a grep, keeps the ECS out of it (`tests/architecture.rs` checks `cargo
//! tree`). The engine and the systems depend on it, never the reverse; what needs the
//! engine's components (a `Pose`, a `Control`) or the physics world stays in
//! `sortie-systems`, which re-exports these modules under their old paths.

pub mod clustering;
pub mod formation;
pub mod geometry;
pub mod grid;
pub mod kinematics;
pub mod optim;
pub mod perception;
pub mod regions;
pub mod risk;
pub mod rng;
pub mod space;
pub mod stats;
pub mod wall_time;

pub use geometry::Disc;
