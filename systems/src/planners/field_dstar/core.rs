//! Field D* (Ferguson & Stentz 2006; paper 004 §2.3, Algorithms 2–5), D* Lite on the same
//! 8-connected grid, and A* from scratch. Pure: no bevy.
//!
//! The grid has nodes at cell corners (paper 004 Fig. 2.2b): `w × h` cells, `(w+1) × (h+1)`
//! nodes; a cell's traversal cost is > 0 (∞ = impassable). All algorithms search backward
//! from the goal, so g(s) is the cost from s to the goal and a replan after the UAV moves
//! reuses the tree (D* Lite's k_m offset). Costs are in cell units (one cell edge = 1).

use std::collections::BTreeSet;

use crate::grid::{CostGrid, NBRS, PlanError, QueueKey as Key};
#[cfg(test)]
use crate::grid::{astar, path_cost};

/// Algorithm 2 (ComputeCost), square roots restored (paper 004's eqs. 2.12–2.13 drop them;
/// Ferguson & Stentz 2006 have them): the cost of reaching the edge s₁–s₂ from s, where s₁
/// is the axis neighbour and s₂ the diagonal one, `c` the cost of the cell with corners s,
/// s₁, s₂ and `b` of the cell across the edge s–s₁. Returns v_s, exactly as the algorithm
/// writes it (the planner uses [`edge_cost`]).
pub fn compute_cost(g1: f64, g2: f64, c: f64, b: f64) -> f64 {
    const SQRT2: f64 = std::f64::consts::SQRT_2;
    if c.min(b).is_infinite() {
        return f64::INFINITY; // Alg. 2, line 10
    }
    if g1 <= g2 {
        return c.min(b) + g1; // line 13
    }
    let f = g1 - g2; // line 15
    if f <= b {
        if c <= f {
            c * SQRT2 + g2 // line 18
        } else {
            let y = (f / (c * c - f * f).sqrt()).min(1.0); // line 20
            c * (1.0 + y * y).sqrt() + f * (1.0 - y) + g2 // line 21
        }
    } else if c <= b {
        c * SQRT2 + g2 // line 25
    } else {
        let x = 1.0 - (b / (c * c - b * b).sqrt()).min(1.0); // line 27
        c * (1.0 + (1.0 - x) * (1.0 - x)).sqrt() + b * x + g2 // line 28
    }
}

/// The interpolated cost the planner uses: Algorithm 2's value, never worse than the two
/// node-to-node moves of the same pair (along s–s₁ at min(c, b), or the diagonal at c√2).
///
/// Algorithm 2 alone is not monotone in the g-values. With b < c and g(s₁) just above g(s₂)
/// it takes line 21 (through cell c, ≈ c + g(s₁)) where line 13 gave b + g(s₁) a moment
/// before: lowering g(s₂) *raises* v. D* Lite's bookkeeping assumes the opposite, so every such
/// raise turned a node under-consistent and reset it to ∞; beside obstacles and buffer zones
/// (where b ≠ c) this cascaded (801 551 expansions for a 1 027-node grid with one wall). Every
/// candidate is a real path of the same family, so the minimum is still an upper bound on the
/// true cost, is monotone, and equals Algorithm 2 wherever Algorithm 2 picked the best of them.
/// With c = ∞ it also keeps the edge move at cost b that Algorithm 2 returns ∞ for.
pub fn edge_cost(g1: f64, g2: f64, c: f64, b: f64) -> f64 {
    let along = c.min(b) + g1;
    let diagonal = c * std::f64::consts::SQRT_2 + g2;
    let interpolated = if c.is_finite() { compute_cost(g1, g2, c, b) } else { f64::INFINITY };
    along.min(diagonal).min(interpolated)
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

/// The incremental planner (Field D* or D* Lite).
#[derive(Debug, Clone)]
pub struct DStar {
    pub grid: CostGrid,
    mode: Interpolation,
    g: Vec<f64>,
    rhs: Vec<f64>,
    key_of: Vec<Option<Key>>,
    open: BTreeSet<(Key, usize)>,
    k_m: f64,
    start: usize,
    goal: usize,
    /// Nodes expanded since construction (planning effort).
    pub expanded: u64,
    /// Heuristic scale: the cheapest cell cost at construction (at most 1).
    h_scale: f64,
}

impl DStar {
    pub fn new(grid: CostGrid, start: (i64, i64), goal: (i64, i64), mode: Interpolation) -> Result<Self, PlanError> {
        let n = grid.nodes();
        let start = grid.node(start.0, start.1).ok_or(PlanError::OutsideGrid)?;
        let goal = grid.node(goal.0, goal.1).ok_or(PlanError::OutsideGrid)?;
        let mut d = Self {
            grid,
            mode,
            g: vec![f64::INFINITY; n],
            rhs: vec![f64::INFINITY; n],
            key_of: vec![None; n],
            open: BTreeSet::new(),
            k_m: 0.0,
            start,
            goal,
            expanded: 0,
            h_scale: 1.0,
        };
        d.h_scale = d.grid.cost.iter().copied().fold(1.0, f64::min).max(1e-9);
        d.rhs[goal] = 0.0;
        d.push(goal);
        Ok(d)
    }

    /// The heuristic: it must never exceed the true cost, and it must keep the expansion order
    /// causal (a node is expanded after the nodes its value rests on).
    ///
    /// 8-connected (D* Lite) paths are bounded below by the octile distance, which is
    /// consistent with their edges. Interpolated (Field D*) paths cut across cells, so only the
    /// straight-line distance bounds them, and the full distance is not causal: through the
    /// interpolated branch (Alg. 2 line 21) v(s) − g(s₁) = √(c² − f²), which can be as small as
    /// c/√2 while the heuristic falls by up to a whole cell between s and s₁. A node then came
    /// off the queue before a neighbour it depends on, and every later improvement of that
    /// neighbour re-opened it: 284 178 expansions for 40 401 nodes on the 200 × 200 bench map
    /// with a wall, and a value that depended on the order. Weighted by 1/√2 the heuristic is
    /// causal for every branch, each node is settled once, and the value equals the
    /// converged fixed point (17 586 expansions on the same map). Both are scaled by the
    /// cheapest cell cost (cells later made cheaper than that would break admissibility; the
    /// paper's maps only raise costs).
    fn h(&self, a: usize, b: usize) -> f64 {
        let ((ax, ay), (bx, by)) = (self.grid.xy(a), self.grid.xy(b));
        let (dx, dy) = ((ax - bx).abs() as f64, (ay - by).abs() as f64);
        let d = match self.mode {
            Interpolation::Field => (dx * dx + dy * dy).sqrt() * std::f64::consts::FRAC_1_SQRT_2,
            Interpolation::NodeToNode => dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy),
        };
        d * self.h_scale
    }

    fn key(&self, s: usize) -> Key {
        let m = self.g[s].min(self.rhs[s]);
        Key(m + self.h(self.start, s) + self.k_m, m)
    }

    fn push(&mut self, s: usize) {
        let k = self.key(s);
        self.key_of[s] = Some(k);
        self.open.insert((k, s));
    }

    fn remove(&mut self, s: usize) {
        if let Some(k) = self.key_of[s].take() {
            self.open.remove(&(k, s));
        }
    }

    /// The eight (s₁ axis, s₂ diagonal) neighbour pairs of s with their cells and the cost
    /// through each: (v, s₁, s₂, c, b, axis offset, diagonal offset). `c` is the cell with
    /// corners s, s₁, s₂; `b` the cell across the edge s–s₁.
    fn pairs(&self, s: usize) -> impl Iterator<Item = (f64, usize, usize, f64, f64, (i64, i64), (i64, i64))> + '_ {
        let (x, y) = self.grid.xy(s);
        (0..8).filter_map(move |k| {
            let (a, d) = (NBRS[k], NBRS[(k + 1) % 8]);
            // With k even, a is the axis neighbour.
            let (axis, diag) = if k % 2 == 0 { (a, d) } else { (d, a) };
            let s1 = self.grid.node(x + axis.0, y + axis.1)?;
            let s2 = self.grid.node(x + diag.0, y + diag.1)?;
            let c = self.grid.cell_between(x, y, diag.0, diag.1);
            // Mirror the diagonal across the axis for the cell on the other side of s–s₁.
            let other = if axis.0 != 0 { (diag.0, -diag.1) } else { (-diag.0, diag.1) };
            let b = self.grid.cell_between(x, y, other.0, other.1);
            let v = match self.mode {
                Interpolation::Field => edge_cost(self.g[s1], self.g[s2], c, b),
                Interpolation::NodeToNode => (c.min(b) + self.g[s1]).min(c * std::f64::consts::SQRT_2 + self.g[s2]),
            };
            Some((v, s1, s2, c, b, axis, diag))
        })
    }

    /// The one-step lookahead cost of s.
    fn lookahead(&self, s: usize) -> f64 {
        self.pairs(s).map(|p| p.0).fold(f64::INFINITY, f64::min)
    }

    /// Algorithm 4 (UpdateNode).
    fn update_node(&mut self, s: usize) {
        if s != self.goal {
            self.rhs[s] = self.lookahead(s);
        }
        self.remove(s);
        if self.g[s] != self.rhs[s] {
            self.push(s);
        }
    }

    fn neighbours(&self, s: usize) -> impl Iterator<Item = usize> + '_ {
        let (x, y) = self.grid.xy(s);
        NBRS.iter().filter_map(move |(dx, dy)| self.grid.node(x + dx, y + dy))
    }

    /// Algorithm 3's loop: expand until the start is consistent and no key beats it.
    ///
    /// With the causal heuristic (see `h`) the start's value at that point is already the
    /// fixed point that [`DStar::compute_converged`] reaches, so incremental and from-scratch
    /// plans agree.
    pub fn compute(&mut self) -> Result<f64, PlanError> {
        self.run(false)
    }

    /// Expands until OPEN is empty: every node is consistent, so the values are the fixed
    /// point of the interpolated Bellman equation and do not depend on history.
    pub fn compute_converged(&mut self) -> Result<f64, PlanError> {
        self.run(true)
    }

    /// Algorithm 3's loop condition: `TopKey < CalculateKey(s_start) or rhs ≠ g` at the start.
    ///
    /// First key components within a relative 1e-9 count as equal. Keys of nodes on the
    /// start's optimal route equal the start's key in exact arithmetic (a consistent heuristic
    /// along a straight stretch); rounded, they scatter on both sides of it, and the queue's
    /// exact order can put one with a larger second component first. So the loop goes on while
    /// any node in that band has a smaller second component than the start's. Stopping on the
    /// top key alone ended replans early on random maps, with a start value 1.6 % too low.
    fn start_unsettled(&self, top: Key) -> bool {
        if self.rhs[self.start] != self.g[self.start] {
            return true;
        }
        let ks = self.key(self.start);
        if !ks.0.is_finite() {
            return top < ks;
        }
        let tol = 1e-9 * (1.0 + ks.0.abs());
        if top.0 < ks.0 - tol {
            return true;
        }
        if top.0 > ks.0 + tol {
            return false;
        }
        let band = (Key(ks.0 - tol, f64::NEG_INFINITY), 0)..=(Key(ks.0 + tol, f64::INFINITY), usize::MAX);
        self.open.range(band).any(|(k, _)| k.1 < ks.1)
    }

    fn run(&mut self, converge: bool) -> Result<f64, PlanError> {
        while let Some(&(k_old, s)) = self.open.first() {
            if !converge && !self.start_unsettled(k_old) {
                break;
            }
            self.open.pop_first();
            self.key_of[s] = None;
            let k_new = self.key(s);
            if k_old < k_new {
                self.push(s); // stale key after k_m grew (D* Lite)
                continue;
            }
            self.expanded += 1;
            let nbrs: Vec<usize> = self.neighbours(s).collect();
            if self.g[s] > self.rhs[s] {
                self.g[s] = self.rhs[s];
                for n in nbrs {
                    self.update_node(n);
                }
            } else {
                self.g[s] = f64::INFINITY;
                for n in nbrs.into_iter().chain(std::iter::once(s)) {
                    self.update_node(n);
                }
            }
        }
        let g = self.g[self.start];
        if g.is_finite() { Ok(g) } else { Err(PlanError::NoPath) }
    }

    /// Changes cell costs and marks the affected nodes (their four corners); Alg. 3 lines 1–5.
    pub fn change_cells(&mut self, changed: &[(usize, usize, f64)]) {
        let mut touched = BTreeSet::new();
        for &(x, y, c) in changed {
            self.grid.set(x, y, c);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                if let Some(n) = self.grid.node(x as i64 + dx, y as i64 + dy) {
                    touched.insert(n);
                }
            }
        }
        for n in touched {
            self.update_node(n);
        }
    }

    /// Moves the start (the UAV advanced); D* Lite's k_m keeps old keys valid lower bounds.
    pub fn move_start(&mut self, to: (i64, i64)) -> Result<(), PlanError> {
        let s = self.grid.node(to.0, to.1).ok_or(PlanError::OutsideGrid)?;
        self.k_m += self.h(self.start, s);
        self.start = s;
        Ok(())
    }

    pub fn g_at(&self, x: i64, y: i64) -> f64 {
        self.grid.node(x, y).map_or(f64::INFINITY, |n| self.g[n])
    }

    /// Algorithm 5: the waypoints from the start to the goal, in cell units.
    ///
    /// At each node s the pair (s₁, s₂) that gives s its value is found again; the waypoint is
    /// s₁ (f ≤ 0), s₂ (f > b; with [`Extraction::Exact`], first the point x along s–s₁ of
    /// Alg. 2 line 27), or the interpolated point s_y on the edge s₁–s₂ (line 10 of Alg. 5,
    /// square root restored); then s moves to whichever of s₁, s₂ has the lower g. The nodes
    /// themselves are not waypoints (the UAV cuts from one s_y to the next), except where the
    /// value came from a node-to-node move (see [`edge_cost`]).
    pub fn extract_path(&self, how: Extraction) -> Result<Vec<(f64, f64)>, PlanError> {
        if how == Extraction::Continuous && self.mode == Interpolation::Field {
            return self.extract_continuous();
        }
        let mut s = self.start;
        let (sx, sy) = self.grid.xy(s);
        let mut out = vec![(sx as f64, sy as f64)];
        let node_point = |n: usize| {
            let (x, y) = self.grid.xy(n);
            (x as f64, y as f64)
        };
        let mut visited = vec![false; self.grid.nodes()];
        visited[s] = true;
        for _ in 0..self.grid.nodes() {
            if s == self.goal {
                let goal = node_point(self.goal);
                if out.last() != Some(&goal) {
                    out.push(goal);
                }
                return Ok(out);
            }
            let (x, y) = self.grid.xy(s);
            // The (s₁, s₂) pair that gives s its lookahead cost (the first of equals).
            let mut best: Option<(f64, usize, usize, f64, f64, (i64, i64), (i64, i64))> = None;
            for pair in self.pairs(s) {
                if best.is_none_or(|bst| pair.0 < bst.0) {
                    best = Some(pair);
                }
            }
            let Some((v, s1, s2, c, b, axis, diag)) = best else { return Err(PlanError::NoPath) };
            if !v.is_finite() {
                return Err(PlanError::NoPath);
            }
            let (g1, g2) = (self.g[s1], self.g[s2]);
            let p = |dx: f64, dy: f64| (x as f64 + dx, y as f64 + dy);
            let along = c.min(b) + g1;
            let diagonal = c * std::f64::consts::SQRT_2 + g2;
            let next = if self.mode == Interpolation::NodeToNode || v == along || v == diagonal {
                // A node-to-node move (always, for D* Lite).
                let n = if along <= diagonal { s1 } else { s2 };
                out.push(node_point(n));
                n
            } else {
                let f = g1 - g2;
                if f > b {
                    if how == Extraction::Exact && c > b {
                        let x_ = 1.0 - (b / (c * c - b * b).sqrt()).min(1.0);
                        if x_ > 0.0 {
                            out.push(p(axis.0 as f64 * x_, axis.1 as f64 * x_));
                        }
                    }
                    out.push(node_point(s2));
                } else {
                    let y_ = (f / (c * c - f * f).sqrt()).min(1.0);
                    // s_y on the edge s₁–s₂, y from s₁ toward s₂.
                    out.push(p(
                        axis.0 as f64 + (diag.0 - axis.0) as f64 * y_,
                        axis.1 as f64 + (diag.1 - axis.1) as f64 * y_,
                    ));
                }
                if g1 < g2 { s1 } else { s2 }
            };
            // After an incremental replan, nodes off the start's route may be left
            // inconsistent (the stopping rule does not need them), so g need not fall
            // strictly along the extraction; a node visited twice is a loop.
            if std::mem::replace(&mut visited[next], true) {
                return Err(PlanError::NoPath);
            }
            s = next;
        }
        Err(PlanError::NoPath)
    }

    /// g interpolated linearly along the grid line through nodes a and b at fraction t.
    fn g_between(&self, a: (i64, i64), b: (i64, i64), t: f64) -> f64 {
        let (ga, gb) = (self.g_at(a.0, a.1), self.g_at(b.0, b.1));
        if t <= 0.0 {
            ga
        } else if t >= 1.0 {
            gb
        } else {
            (1.0 - t) * ga + t * gb
        }
    }

    /// [`Extraction::Continuous`]: repeatedly move to the cheapest point on the boundary of
    /// the cells around the current point.
    fn extract_continuous(&self) -> Result<Vec<(f64, f64)>, PlanError> {
        const EPS: f64 = 1e-9;
        let (gx, gy) = self.grid.xy(self.goal);
        let goal = (gx as f64, gy as f64);
        let (sx, sy) = self.grid.xy(self.start);
        let mut p = (sx as f64, sy as f64);
        let mut out = vec![p];
        let on_line = |v: f64| (v - libm::round(v)).abs() < EPS;
        for _ in 0..4 * self.grid.nodes() {
            if (p.0 - goal.0).abs() < EPS && (p.1 - goal.1).abs() < EPS {
                out.pop();
                out.push(goal);
                return Ok(out);
            }
            // The cells around p: four at a node, two on an edge.
            let xs: Vec<i64> = if on_line(p.0) {
                vec![libm::round(p.0) as i64 - 1, libm::round(p.0) as i64]
            } else {
                vec![libm::floor(p.0) as i64]
            };
            let ys: Vec<i64> = if on_line(p.1) {
                vec![libm::round(p.1) as i64 - 1, libm::round(p.1) as i64]
            } else {
                vec![libm::floor(p.1) as i64]
            };
            let mut best: Option<(f64, (f64, f64))> = None;
            let mut consider = |v: f64, q: (f64, f64)| {
                let moved = (q.0 - p.0).abs() > EPS || (q.1 - p.1).abs() > EPS;
                if moved && v.is_finite() && best.is_none_or(|b| v < b.0) {
                    best = Some((v, q));
                }
            };
            for &cx in &xs {
                for &cy in &ys {
                    let c = self.grid.cell(cx, cy);
                    if !c.is_finite() {
                        continue;
                    }
                    // Every edge of the cell, including one through p (moving along it at this
                    // cell's cost; the cell on its other side offers its own price).
                    let corners = [(cx, cy), (cx + 1, cy), (cx + 1, cy + 1), (cx, cy + 1)];
                    for k in 0..4 {
                        let (a, b) = (corners[k], corners[(k + 1) % 4]);
                        let point = |t: f64| (a.0 as f64 + (b.0 - a.0) as f64 * t, a.1 as f64 + (b.1 - a.1) as f64 * t);
                        let cost = |t: f64| {
                            let q = point(t);
                            let d = ((q.0 - p.0) * (q.0 - p.0) + (q.1 - p.1) * (q.1 - p.1)).sqrt();
                            c * d + self.g_between(a, b, t)
                        };
                        // The cost along an edge is convex in t: golden-section search.
                        let (mut lo, mut hi) = (0.0f64, 1.0f64);
                        let r = (5f64.sqrt() - 1.0) / 2.0;
                        for _ in 0..60 {
                            let (m1, m2) = (hi - r * (hi - lo), lo + r * (hi - lo));
                            if cost(m1) <= cost(m2) { hi = m2 } else { lo = m1 }
                        }
                        for t in [0.0, 1.0, 0.5 * (lo + hi)] {
                            consider(cost(t), point(t));
                        }
                    }
                }
            }
            let Some((_, q)) = best else { return Err(PlanError::NoPath) };
            out.push(q);
            p = q;
        }
        Err(PlanError::NoPath)
    }

    /// The number of nodes in the grid.
    pub fn node_count(&self) -> usize {
        self.grid.nodes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S2: f64 = std::f64::consts::SQRT_2;

    /// One hand-computed case per branch of Algorithm 2.
    #[test]
    fn compute_cost_branches_by_hand() {
        // Line 10: both cells impassable.
        assert_eq!(compute_cost(0.0, 0.0, f64::INFINITY, f64::INFINITY), f64::INFINITY);
        // Line 13: g(s₁) ≤ g(s₂): go along the edge at the cheaper cell: min(2, 3) + 5.
        assert_eq!(compute_cost(5.0, 6.0, 2.0, 3.0), 7.0);
        // Line 18: f ≤ b and c ≤ f: the diagonal, c√2 + g₂ = 1·√2 + 3.
        assert!((compute_cost(5.0, 3.0, 1.0, 4.0) - (S2 + 3.0)).abs() < 1e-12);
        // Line 21: f ≤ b, c > f: y = f/√(c²−f²) = 1/√3; v = c√(1+y²) + f(1−y) + g₂.
        let (c, f, g2) = (2.0f64, 1.0f64, 3.0);
        let y = f / (c * c - f * f).sqrt();
        let want = c * (1.0 + y * y).sqrt() + f * (1.0 - y) + g2;
        assert!((compute_cost(g2 + f, g2, c, 5.0) - want).abs() < 1e-12);
        assert!((want - (2.0 * (4.0f64 / 3.0).sqrt() + 1.0 - 1.0 / 3.0f64.sqrt() + 3.0)).abs() < 1e-12);
        // Line 25: f > b and c ≤ b: the diagonal again.
        assert!((compute_cost(10.0, 3.0, 1.0, 2.0) - (S2 + 3.0)).abs() < 1e-12);
        // Line 28: f > b, c > b: x = 1 − b/√(c²−b²) with c = 2, b = 1: x = 1 − 1/√3.
        let (c, b, g2) = (2.0f64, 1.0f64, 0.0);
        let x = 1.0 - b / (c * c - b * b).sqrt();
        let want = c * (1.0 + (1.0 - x) * (1.0 - x)).sqrt() + b * x + g2;
        assert!((compute_cost(5.0, g2, c, b) - want).abs() < 1e-12);
    }

    #[test]
    fn field_dstar_beats_the_8_connected_path_on_an_open_grid() {
        // From (0,0) to (10,3) on uniform cost 1: the straight line costs √109 ≈ 10.44; the
        // 8-connected path costs 7 + 3√2 ≈ 11.24. Field D* interpolates toward the line.
        let grid = CostGrid::uniform(12, 6, 1.0);
        let mut fd = DStar::new(grid.clone(), (0, 0), (10, 3), Interpolation::Field).unwrap();
        let mut dl = DStar::new(grid.clone(), (0, 0), (10, 3), Interpolation::NodeToNode).unwrap();
        let (gf, gl) = (fd.compute().unwrap(), dl.compute().unwrap());
        assert!((gl - (7.0 + 3.0 * S2)).abs() < 1e-9, "{gl}");
        assert!(gf < gl && gf >= 109f64.sqrt() - 1e-9, "{gf}");
        let (a, _) = astar(&grid, (0, 0), (10, 3)).unwrap();
        assert!((a - gl).abs() < 1e-9, "A* and D* Lite agree on the 8-connected optimum");
        let path = fd.extract_path(Extraction::Exact).unwrap();
        assert_eq!(path.first(), Some(&(0.0, 0.0)));
        assert_eq!(path.last(), Some(&(10.0, 3.0)));
        // The flown path costs less than the 8-connected optimum, and more than the value g
        // (linear interpolation of g along an edge is optimistic): 11.08 against g = 10.62.
        let flown = path_cost(&grid, &path);
        assert!(flown < gl && flown > gf && flown < gf * 1.05, "flown {flown}, g {gf}, D* Lite {gl}");
    }

    /// The continuous extraction flies close to the straight line on an open grid, below
    /// Algorithm 5's route, and stays on the finite cells around a wall.
    #[test]
    fn continuous_extraction_follows_the_interpolated_values() {
        let grid = CostGrid::uniform(12, 6, 1.0);
        let mut fd = DStar::new(grid.clone(), (0, 0), (10, 3), Interpolation::Field).unwrap();
        fd.compute().unwrap();
        let alg5 = path_cost(&grid, &fd.extract_path(Extraction::Exact).unwrap());
        let path = fd.extract_path(Extraction::Continuous).unwrap();
        let flown = path_cost(&grid, &path);
        assert_eq!((path.first(), path.last()), (Some(&(0.0, 0.0)), Some(&(10.0, 3.0))));
        assert!(flown < alg5 && flown < 109f64.sqrt() * 1.01, "continuous {flown}, Alg. 5 {alg5}");
        let mut walled = CostGrid::uniform(20, 12, 1.0);
        for y in 2..12 {
            walled.set(10, y, f64::INFINITY);
        }
        let mut d = DStar::new(walled.clone(), (2, 8), (18, 8), Interpolation::Field).unwrap();
        d.compute().unwrap();
        let path = d.extract_path(Extraction::Continuous).unwrap();
        let flown = path_cost(&walled, &path);
        assert!(flown.is_finite() && flown < d.g_at(2, 8) * 1.05, "{flown} vs g {}", d.g_at(2, 8));
        // D* Lite ignores the option: node to node.
        let mut dl = DStar::new(grid.clone(), (0, 0), (10, 3), Interpolation::NodeToNode).unwrap();
        dl.compute().unwrap();
        assert_eq!(dl.extract_path(Extraction::Continuous), dl.extract_path(Extraction::Exact));
    }

    /// Incremental replanning after a local change gives the same result as planning from
    /// scratch on the changed map: g at the start and along the path, and the path itself.
    #[test]
    fn incremental_replan_equals_planning_from_scratch() {
        for mode in [Interpolation::Field, Interpolation::NodeToNode] {
            let mut grid = CostGrid::uniform(30, 20, 1.0);
            for y in 3..12 {
                grid.set(12, y, 5.0);
            }
            let plan = |d: &mut DStar| d.compute();
            let mut inc = DStar::new(grid.clone(), (2, 10), (27, 8), mode).unwrap();
            plan(&mut inc).unwrap();
            // The UAV moves, then a wall appears.
            inc.move_start((5, 10)).unwrap();
            let wall: Vec<(usize, usize, f64)> = (6..18).map(|y| (18, y, f64::INFINITY)).collect();
            inc.change_cells(&wall);
            let expanded_before = inc.expanded;
            let g_inc = plan(&mut inc).unwrap();

            let mut changed = grid.clone();
            for &(x, y, c) in &wall {
                changed.set(x, y, c);
            }
            let mut scratch = DStar::new(changed, (5, 10), (27, 8), mode).unwrap();
            let g_scr = plan(&mut scratch).unwrap();
            assert!((g_inc - g_scr).abs() < 1e-9, "{mode:?}: {g_inc} vs {g_scr}");
            let (pi, ps) =
                (inc.extract_path(Extraction::Exact).unwrap(), scratch.extract_path(Extraction::Exact).unwrap());
            assert_eq!(pi, ps, "{mode:?}: same path");
            for &(x, y) in &ps {
                let (nx, ny) = (x.round() as i64, y.round() as i64);
                if (x - nx as f64).abs() < 1e-12 && (y - ny as f64).abs() < 1e-12 {
                    assert!((inc.g_at(nx, ny) - scratch.g_at(nx, ny)).abs() < 1e-9, "{mode:?}: g at ({nx},{ny})");
                }
            }
            assert!(inc.expanded - expanded_before < scratch.expanded, "{mode:?}: the replan reuses the tree");
            // And both equal the fixed point (the order of expansion does not show).
            let mut converged = scratch.clone();
            assert!((converged.compute_converged().unwrap() - g_scr).abs() < 1e-9, "{mode:?}");
        }
    }

    /// The planner's edge cost is monotone in g(s₂) where Algorithm 2 is not (b < c, g(s₁)
    /// just above g(s₂)), and agrees with Algorithm 2 where Algorithm 2 chose well.
    #[test]
    fn edge_cost_is_monotone_where_algorithm_2_is_not() {
        let (c, b) = (4.0, 1.0);
        // Algorithm 2 at g₁ = g₂ = 5 (line 13) and at g₂ slightly lower (line 21).
        let (at, below) = (compute_cost(5.0, 5.0, c, b), compute_cost(5.0, 4.99, c, b));
        assert!(below > at + 2.0, "Algorithm 2 jumps: {at} → {below}");
        assert_eq!(edge_cost(5.0, 5.0, c, b), 6.0);
        assert_eq!(edge_cost(5.0, 4.99, c, b), 6.0, "the edge move along s–s₁ at b is still there");
        // An impassable c leaves the edge move at b.
        assert_eq!(edge_cost(5.0, 1.0, f64::INFINITY, 2.0), 7.0);
        // Where Algorithm 2's pick is the best candidate, the two agree.
        for (g1, g2, c, b) in [(4.0, 3.0, 2.0, 5.0), (5.0, 3.0, 1.0, 4.0), (5.0, 0.0, 2.0, 1.0)] {
            assert_eq!(edge_cost(g1, g2, c, b), compute_cost(g1, g2, c, b));
        }
        // Monotone on a sweep of g₂.
        let mut last = f64::NEG_INFINITY;
        for i in 0..=400 {
            let g2 = 3.0 + i as f64 * 0.01;
            let v = edge_cost(5.0, g2, c, b);
            assert!(v >= last - 1e-12, "g₂ = {g2}: {v} < {last}");
            last = v;
        }
    }

    #[test]
    fn an_enclosed_goal_has_no_path() {
        let mut grid = CostGrid::uniform(10, 10, 1.0);
        for i in 3..7 {
            for (x, y) in [(i, 3), (i, 6), (3, i), (6, i)] {
                grid.set(x, y, f64::INFINITY);
            }
        }
        let mut d = DStar::new(grid.clone(), (0, 0), (5, 5), Interpolation::Field).unwrap();
        assert_eq!(d.compute(), Err(PlanError::NoPath));
        assert_eq!(astar(&grid, (0, 0), (5, 5)), Err(PlanError::NoPath));
    }
}
