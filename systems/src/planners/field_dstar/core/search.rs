//! The incremental search (Algorithms 3–4, D* Lite's bookkeeping with k_m) for Field D*
//! and D* Lite, and the heuristic that keeps Field D*'s interpolated values causal.

use std::collections::BTreeSet;

use super::{Heuristic, Interpolation};
use super::compute_cost::edge_cost;
use crate::grid::{CostGrid, NBRS, PlanError, QueueKey as Key, try_filled};

/// The incremental planner (Field D* or D* Lite).
#[derive(Debug, Clone)]
pub struct DStar {
    pub grid: CostGrid,
    pub(super) mode: Interpolation,
    pub(super) g: Vec<f64>,
    pub(super) rhs: Vec<f64>,
    pub(super) key_of: Vec<Option<Key>>,
    pub(super) open: BTreeSet<(Key, usize)>,
    pub(super) k_m: f64,
    pub(super) start: usize,
    pub(super) goal: usize,
    /// Nodes expanded since construction (planning effort).
    pub expanded: u64,
    /// Heuristic scale: the cheapest cell cost at construction (at most 1).
    pub(super) h_scale: f64,
    pub(super) heuristic: Heuristic,
}

impl DStar {
    pub fn new(grid: CostGrid, start: (i64, i64), goal: (i64, i64), mode: Interpolation) -> Result<Self, PlanError> {
        Self::with_heuristic(grid, start, goal, mode, Heuristic::Native)
    }

    /// [`DStar::new`] with a chosen heuristic ([`Heuristic::Shared`] gives D* Lite Field D*'s,
    /// for timing the two searches like for like).
    pub fn with_heuristic(
        grid: CostGrid,
        start: (i64, i64),
        goal: (i64, i64),
        mode: Interpolation,
        heuristic: Heuristic,
    ) -> Result<Self, PlanError> {
        let n = grid.nodes();
        let start = grid.node(start.0, start.1).ok_or(PlanError::OutsideGrid)?;
        let goal = grid.node(goal.0, goal.1).ok_or(PlanError::OutsideGrid)?;
        let mut d = Self {
            grid,
            mode,
            g: try_filled(n, f64::INFINITY)?,
            rhs: try_filled(n, f64::INFINITY)?,
            key_of: try_filled(n, None)?,
            open: BTreeSet::new(),
            k_m: 0.0,
            start,
            goal,
            expanded: 0,
            h_scale: 1.0,
            heuristic,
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
    /// converged fixed point (17 586 expansions on the same map). [`Heuristic::Shared`] gives
    /// D* Lite the same weighted Euclidean distance (consistent: a consistent heuristic
    /// scaled by ≤ 1 stays consistent), so the two can be timed like for like. Both are scaled by the
    /// cheapest cell cost (cells later made cheaper than that would break admissibility; the
    /// paper's maps only raise costs).
    fn h(&self, a: usize, b: usize) -> f64 {
        let ((ax, ay), (bx, by)) = (self.grid.xy(a), self.grid.xy(b));
        let (dx, dy) = ((ax - bx).abs() as f64, (ay - by).abs() as f64);
        let d = match (self.mode, self.heuristic) {
            (Interpolation::Field, _) | (Interpolation::NodeToNode, Heuristic::Shared) => {
                (dx * dx + dy * dy).sqrt() * std::f64::consts::FRAC_1_SQRT_2
            }
            (Interpolation::NodeToNode, Heuristic::Native) => dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy),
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
    pub(super) fn pairs(&self, s: usize) -> impl Iterator<Item = (f64, usize, usize, f64, f64, (i64, i64), (i64, i64))> + '_ {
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

    /// The number of nodes in the grid.
    pub fn node_count(&self) -> usize {
        self.grid.nodes()
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{astar, path_cost};
    use crate::planners::field_dstar::core::Extraction;

    const S2: f64 = std::f64::consts::SQRT_2;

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
