//! `cachho`: multi-UAV cooperative waypoint paths under a LOS/NLOS communication model,
//! searched by CACHHO or a baseline optimiser (paper 001 `001_3ef085bc02bb119a.txt`).
//!
//! - `params.rs`: the §1.3/§3.1 parameters (N, N_s, N_r, θ_max, d_min, penalties, weights).
//! - `core.rs`: the cooperative problem, its penalty objective (eq. (10)) and the
//!   cooperative search of §2.4 (one population per UAV).
//! - shared layers it uses: `crate::optim` (CACHHO, HHO, PSO, ABC, WPA, ACO_R: one
//!   interface), `crate::comms::PathLoss` (§2.1, also the radio's link model),
//!   `crate::regions` (point / segment tests, the visibility-graph lower bound).
//! - `system.rs`: the ECS wrapper (bake before tick 0; fly the polylines in step).

pub mod core;
pub mod params;
mod system;

pub use params::{CachhoParams, Encoding, Weights};
pub use system::{Cachho, CachhoPlanner};
