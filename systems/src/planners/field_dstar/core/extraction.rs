//! Path extraction from a searched [`DStar`]: Algorithm 5 as written, and the continuous
//! extraction (ours) that follows the interpolated values across cell edges.

use super::{DStar, Extraction, Interpolation};
use crate::grid::PlanError;

impl DStar {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{CostGrid, path_cost};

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
}
