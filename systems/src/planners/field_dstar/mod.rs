//! `field_dstar`: Field D* replanning on a radar-built cost grid with leader-follower
//! formation flight and FloodMax leader election (paper 004, `004_cdd2ec6927c0693d.txt`
//! §2.2–§4; Ferguson & Stentz 2006 for Field D*), with D* Lite and A* as the baselines.
//!
//! - `core.rs`: ComputeCost (Alg. 2), the incremental loop and UpdateNode (Algs. 3–4), path
//!   extraction (Alg. 5), D* Lite, A*, path cost.
//! - `grid.rs`: the radar cost map (§2.2.1 buffer zones) and the selected route planner.
//! - `packet.rs`: §3.2 packets with checked decoding.
//! - `election.rs`: FloodMax (Alg. 6) and Table 3.1's state machine.
//! - `formation.rs`: formation offsets and slots (§2.4), the waypoint tracker (§2.1.2).
//! - `system.rs`: the ECS wrapper (plan phase; messages through the communicate phase).

pub mod core;
pub mod election;
pub mod formation;
pub mod grid;
pub mod packet;
pub mod params;
pub mod random_maps;
mod system;

pub use params::{FieldDStarParams, PathExtraction, Search};
pub use system::{FieldDStar, FieldDStarPlanner};
