//! `field_dstar`: Field D* replanning on a radar-built cost grid with leader-follower
//! formation flight and FloodMax leader election (paper 004, `004_cdd2ec6927c0693d.txt`
//! §2.2–§4; Ferguson & Stentz 2006 for Field D*), with D* Lite and A* as the baselines.
//!
//! - `core.rs`: ComputeCost (Alg. 2), the incremental loop and UpdateNode (Algs. 3–4), path
//!   extraction (Alg. 5), D* Lite, A*, path cost.
//! - `cost_map.rs`: the radar cost map (§2.2.1 buffer zones) and the selected route planner.
//! - shared layers it uses: `crate::formation` (§3.2 packets, FloodMax and Table 3.1,
//!   offsets and slots), `crate::grid` (cost grid, A*), `crate::kinematics` (tracker).
//! - `system.rs`: the ECS wrapper (plan phase; messages through the communicate phase).

pub mod core;
pub mod cost_map;
pub mod params;
pub mod grid_maps;
pub mod random_maps;
mod system;

pub use params::{FieldDStarParams, PathExtraction, Search};
pub use system::{FieldDStar, FieldDStarPlanner};
