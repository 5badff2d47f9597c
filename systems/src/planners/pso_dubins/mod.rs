//! `pso_dubins`: the offline bake of paper 000 §3 (file `000_8666078f95a1df50.txt`):
//! RRT → greedy pruning (§3.2) → Dubins curves (§3.3) → PSO over intermediate poses, turn
//! directions and radii (§3.4, Table 2), and the baselines of §3.5 (raw RRT, pruned
//! polyline, B-spline, RRT*-based), all flown by the same pure-pursuit tracker
//! through the unicycle's limits (or placed on the curve, for comparing geometry).

mod bspline;
mod core;
mod dubins;
mod params;
mod rrt;
mod system;
mod track;

pub use core::{BakeFailure, Baked, PENALTY, bake};
pub use params::{Flight, Method, PsoDubinsParams, WordChoice};
pub use system::{PsoDubins, PsoDubinsPlanner};
