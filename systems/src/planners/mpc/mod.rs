//! `mpc`: real-time multi-UAV nonlinear MPC on sensed obstacles (paper 000
//! `000_8666078f95a1df50.txt` §4), distributed, centralized or with the K-means hybrid
//! grouping of §4.4.
//!
//! - `transition.rs`: the transition pose of §4.2.
//! - `nmpc.rs`: the §4.3 problem of one group and its SQP (QPs by Clarabel).
//! - `grouping.rs`: the §4.4 group-count rule and K-means.
//! - `messages.rs`: the predicted-trajectory packet the UAVs broadcast.
//! - `crosscheck.rs`: fixed problems exported for the IPOPT cross-check and the benchmark.
//! - shared layers it uses: `crate::perception` (§4.2 boundary grouping and circle fit),
//!   `crate::clustering` (covariance, K-means), `crate::optim::qp` (Clarabel), `crate::comms`.
//! - `record.rs`: its `/beliefs` channel (what each UAV believes of the obstacles).
//! - `system.rs`: the ECS wrapper (plan phase every tick; figures in the measure phase).

pub mod crosscheck;
pub mod grouping;
pub mod messages;
pub mod nmpc;
pub mod params;
pub mod record;
mod system;
pub mod transition;

pub use params::{Grouping, MpcParams, Sensing, Strategy};
pub use system::{LoggedProblem, Mpc, MpcPlanner, MpcProblemLog, input_bounds};
