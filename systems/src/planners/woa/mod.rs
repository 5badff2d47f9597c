//! `woa`: ASWOA multi-UAV search for an unknown target on a grid, with WOA / PSO / GWO
//! baselines (paper 002 `002_656ab01f2e8f9c8c.txt`).
//!
//! - `params.rs`: Table 1 and §3.1's values (τ, θ, h, λ₁).
//! - `core.rs`: the search area, the map η, fitness (eq. 7), the whale update (eqs. 9–11)
//!   mapped to the 8 neighbours, avoidance (eqs. 4–5), invariants and Table 2's figures.
//! - `system.rs`: the ECS wrapper (one iteration per tick in the plan phase).

pub mod core;
pub mod params;
mod system;

pub use params::{SearchMethod, WoaParams};
pub use system::{Woa, WoaPlanner};
