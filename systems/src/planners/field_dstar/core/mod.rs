//! Field D* (Ferguson & Stentz 2006; paper 004 §2.3, Algorithms 2–5) and D* Lite on the
//! same 8-connected grid (A* from scratch is the shared `crate::grid::astar`). Pure: no bevy.
//!
//! All searches run backward from the goal, so g(s) is the cost from s to the goal and a
//! replan after the UAV moves reuses the tree (D* Lite's k_m offset). Costs are in cell units
//! (one cell edge = 1) on a [`CostGrid`](crate::grid::CostGrid).
//!
//! - `compute_cost.rs`: Algorithm 2 and the monotone edge cost the search uses;
//! - `search.rs`: the incremental search (Algorithms 3–4) and its heuristic;
//! - `extraction.rs`: path extraction (Algorithm 5, and the continuous variant).

mod compute_cost;
mod extraction;
mod search;

pub use compute_cost::{compute_cost, edge_cost};
pub use search::DStar;

/// Which heuristic the search uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Heuristic {
    /// Each search its own: octile distance for D* Lite, Euclidean / √2 for Field D* (the
    /// largest each admits while staying causal; see `DStar::h`).
    #[default]
    Native,
    /// Euclidean / √2 for both, so D* Lite and Field D* expand under the same guidance.
    Shared,
}

/// Which cost the planner computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Field D*: interpolated costs across cell edges.
    Field,
    /// D* Lite: edges between nodes only (axis edges cost the cheaper adjacent cell, diagonals
    /// c·√2 of the cell crossed; paper 004 §2.3.4).
    NodeToNode,
}

/// How Algorithm 5 handles case 2 (f > b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extraction {
    /// Ferguson & Stentz: move x along s→s₁, then to s₂.
    Exact,
    /// Paper 004's simplification: fly straight to s₂.
    StraightToS2,
    /// Not Algorithm 5: from the current point (a node or a point on a cell edge), the next
    /// point is the cheapest on the boundary of the cells around it, by cell cost × distance
    /// plus g interpolated along the edge (the extraction Ferguson & Stentz describe in
    /// words). Field D* only; D* Lite and A* always move node to node.
    Continuous,
}

