//! `field_dstar`: Field D* replanning on a cost grid (paper 004 §2.3, Ferguson & Stentz 2006),
//! with D* Lite and A* as the baselines.
//!
//! Status: the algorithmic cores are implemented and tested — `core.rs` (ComputeCost, the
//! incremental main loop and UpdateNode, path extraction, D* Lite, A*, path cost),
//! `packet.rs` (§3.2 packets, checked decoding) and `election.rs` (FloodMax, Table 3.1's state
//! machine). Not written yet (issue 5 is open): the ECS wrapper (radar-built cost grid, replans
//! in the plan phase, messages through the communicate phase), formation offsets and the
//! follower controller, scenarios and the random-map experiment.
//!
//! Known gap: `extract_path` follows Algorithm 5 as paper 004 writes it, which returns to a
//! grid node after every interpolated point. Its paths zig-zag and can cost more than D* Lite's
//! (open 12 × 6 grid, (0,0) → (10,3): flown 12.22 vs D* Lite 11.24, while Field D*'s value g is
//! 10.74). Ferguson & Stentz's extraction continues from the interpolated edge point; that is
//! the next step before the random-map comparison means anything.

pub mod core;
pub mod election;
pub mod packet;
