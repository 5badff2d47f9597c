//! A* from scratch over a [`CostGrid`]'s 8-connected node graph, and the cost of a path
//! flown over the grid.

use std::collections::BTreeSet;

use super::{CostGrid, NBRS, PlanError, QueueKey};

/// A* from scratch on the same 8-connected costs as D* Lite, from `start` to `goal`:
/// (path cost, nodes expanded).
pub fn astar(grid: &CostGrid, start: (i64, i64), goal: (i64, i64)) -> Result<(f64, u64), PlanError> {
    astar_path(grid, start, goal).map(|(c, e, _)| (c, e))
}

/// A* as [`astar`], with the path (nodes, in cell units) from start to goal.
pub fn astar_path(
    grid: &CostGrid,
    start: (i64, i64),
    goal: (i64, i64),
) -> Result<(f64, u64, Vec<(f64, f64)>), PlanError> {
    let s = grid.node(start.0, start.1).ok_or(PlanError::OutsideGrid)?;
    let t = grid.node(goal.0, goal.1).ok_or(PlanError::OutsideGrid)?;
    let h = |n: usize| {
        let ((ax, ay), (bx, by)) = (grid.xy(n), grid.xy(t));
        let (dx, dy) = ((ax - bx).abs() as f64, (ay - by).abs() as f64);
        dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
    };
    let mut g = vec![f64::INFINITY; grid.nodes()];
    let mut parent = vec![usize::MAX; grid.nodes()];
    let mut closed = vec![false; grid.nodes()];
    let mut open = BTreeSet::new();
    g[s] = 0.0;
    open.insert((QueueKey(h(s), 0.0), s));
    let mut expanded = 0;
    while let Some((_, n)) = open.pop_first() {
        if closed[n] {
            continue;
        }
        if n == t {
            let mut path = vec![];
            let mut m = n;
            while m != usize::MAX {
                let (x, y) = grid.xy(m);
                path.push((x as f64, y as f64));
                m = parent[m];
            }
            path.reverse();
            return Ok((g[n], expanded, path));
        }
        closed[n] = true;
        expanded += 1;
        let (x, y) = grid.xy(n);
        for (k, (dx, dy)) in NBRS.iter().enumerate() {
            let Some(m) = grid.node(x + dx, y + dy) else { continue };
            let cost = if k % 2 == 0 {
                // Axis edge: the cheaper of the two cells along it.
                let (c1, c2) = if *dx != 0 {
                    (grid.cell_between(x, y, *dx, 1), grid.cell_between(x, y, *dx, -1))
                } else {
                    (grid.cell_between(x, y, 1, *dy), grid.cell_between(x, y, -1, *dy))
                };
                c1.min(c2)
            } else {
                grid.cell_between(x, y, *dx, *dy) * std::f64::consts::SQRT_2
            };
            let ng = g[n] + cost;
            if ng < g[m] {
                g[m] = ng;
                parent[m] = n;
                open.insert((QueueKey(ng + h(m), ng), m));
            }
        }
    }
    Err(PlanError::NoPath)
}

/// The cost of flying `path` (cell units) over `grid`: each short piece costs its length times
/// the cheapest cell its midpoint touches (a piece along an edge pays the cheaper side).
pub fn path_cost(grid: &CostGrid, path: &[(f64, f64)]) -> f64 {
    let mut total = 0.0;
    for w in path.windows(2) {
        let ((ax, ay), (bx, by)) = (w[0], w[1]);
        let len = ((bx - ax) * (bx - ax) + (by - ay) * (by - ay)).sqrt();
        let n = ((len * 16.0).ceil() as usize).max(1);
        for i in 0..n {
            let t = (i as f64 + 0.5) / n as f64;
            let (mx, my) = (ax + (bx - ax) * t, ay + (by - ay) * t);
            let xs = cells_touching(mx);
            let ys = cells_touching(my);
            let c = xs
                .iter()
                .flat_map(|&cx| ys.iter().map(move |&cy| (cx, cy)))
                .map(|(cx, cy)| grid.cell(cx, cy))
                .fold(f64::INFINITY, f64::min);
            total += c * len / n as f64;
        }
    }
    total
}

fn cells_touching(v: f64) -> Vec<i64> {
    let f = v.floor();
    if (v - f).abs() < 1e-9 {
        vec![f as i64 - 1, f as i64]
    } else if (v - f - 1.0).abs() < 1e-9 {
        vec![f as i64, f as i64 + 1]
    } else {
        vec![f as i64]
    }
}
