//! The random-cost-map comparison of Ferguson & Stentz 2006 §5, as paper 004 cites it (§2.3:
//! Field D* paths ≈ 96 % of D* Lite's cost, planning ≈ 1.7× slower): Field D* against D* Lite
//! and A* on the same maps. Pure apart from the wall clock, which only times the searches.
//!
//! A map is `size × size` cells of cost 1 with `patches` random rectangles (2–12 cells a side),
//! each of a random cost from 2 to 16 or, one in five, impassable; start and goal are near
//! opposite edges (at any height) and kept free. After the initial plan the start advances `replans` times
//! along the route while a new patch appears just ahead of it, and each planner replans
//! (Field D* and D* Lite incrementally, A* from scratch). D* Lite runs twice: with its own
//! octile heuristic and with Field D*'s (Euclidean / √2), so its planning time can be set
//! beside Field D*'s like for like; initial plans are timed [`TIMING_REPEATS`] times.


use sortie_engine::rng::RandomStream;

use super::core::{DStar, Extraction, Heuristic, Interpolation};
use crate::grid::{CostGrid, astar_path, path_cost};
use crate::wall_time::Stopwatch;

/// The map family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSpec {
    pub size: usize,
    pub patches: usize,
    pub replans: usize,
}

impl Default for MapSpec {
    fn default() -> Self {
        Self { size: 150, patches: 300, replans: 10 }
    }
}

/// One planner on one map.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Cost of the extracted route over the map, cost × cells (the same measure for all).
    pub path_cost: f64,
    /// The planner's own value of the start, g(s_start) (for Field D* an interpolated
    /// estimate, which the extracted route's cost need not reach).
    pub value: f64,
    /// Euclidean length of the route, cells.
    pub path_length: f64,
    pub expanded: u64,
    /// The initial plan's wall time, s: the median of [`TIMING_REPEATS`] plans from scratch.
    pub plan_s: f64,
    /// Sum over the replans.
    pub replan_expanded: u64,
    pub replan_s: f64,
}

/// The three planners on one seed's map, or `None` when the map has no route.
#[derive(Debug, Clone, PartialEq)]
pub struct MapResult {
    pub seed: u64,
    pub field_dstar: Outcome,
    /// Field D*'s initial plan extracted with [`Extraction::Continuous`] instead of Alg. 5.
    pub field_dstar_continuous_cost: f64,
    pub dstar_lite: Outcome,
    /// D* Lite with Field D*'s heuristic ([`Heuristic::Shared`]): the like-for-like timing.
    pub dstar_lite_shared: Outcome,
    pub astar: Outcome,
}

/// Initial plans are timed this many times from scratch; the median is reported.
pub const TIMING_REPEATS: usize = 5;

/// The median of `TIMING_REPEATS` timings of `plan` (it must succeed each time).
fn median_time(mut plan: impl FnMut() -> Option<()>) -> Option<f64> {
    let mut times = Vec::with_capacity(TIMING_REPEATS);
    for _ in 0..TIMING_REPEATS {
        let t = Stopwatch::start();
        plan()?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Some(times[TIMING_REPEATS / 2])
}

struct Map {
    grid: CostGrid,
    start: (i64, i64),
    goal: (i64, i64),
    /// Patches that appear during the run: (dx ahead of the start, cells, cost).
    changes: Vec<Vec<(usize, usize, f64)>>,
}

fn patch_cost(rng: &mut RandomStream) -> f64 {
    if rng.below(5) == 0 { f64::INFINITY } else { 2.0 + rng.below(15) as f64 }
}

fn make_map(spec: &MapSpec, seed: u64) -> Map {
    let n = spec.size;
    let mut rng = RandomStream::new(seed, "field_dstar/random_map");
    let mut grid = CostGrid::uniform(n, n, 1.0);
    // Start in the left tenth, goal in the right tenth, each at any height: routes run at
    // every angle from about −45° to 45°, not only along the grid's axis.
    let band = (n as u64 / 10).max(1);
    let start = ((2 + rng.below(band)) as i64, (2 + rng.below(n as u64 - 4)) as i64);
    let goal = ((n as u64 - 2 - rng.below(band)) as i64, (2 + rng.below(n as u64 - 4)) as i64);
    let keep_free = |x: usize, y: usize| {
        [start, goal].iter().any(|&(sx, sy)| (x as i64 - sx).abs() <= 3 && (y as i64 - sy).abs() <= 3)
    };
    let rect = |rng: &mut RandomStream, grid: &mut CostGrid, cx: usize, cy: usize| {
        let (w, h) = (2 + rng.below(11) as usize, 2 + rng.below(11) as usize);
        let c = patch_cost(rng);
        let mut cells = vec![];
        for y in cy.saturating_sub(h / 2)..(cy + h / 2 + 1).min(n) {
            for x in cx.saturating_sub(w / 2)..(cx + w / 2 + 1).min(n) {
                if !keep_free(x, y) && c > grid.cell(x as i64, y as i64) {
                    grid.set(x, y, c);
                    cells.push((x, y, c));
                }
            }
        }
        cells
    };
    for _ in 0..spec.patches {
        let (cx, cy) = (rng.below(n as u64) as usize, rng.below(n as u64) as usize);
        rect(&mut rng, &mut grid, cx, cy);
    }
    // The patches that appear later are drawn now, so every planner sees the same ones; their
    // position is fixed relative to where the start will be (see `run_map`).
    let mut changes = vec![];
    let mut later = grid.clone();
    for i in 0..spec.replans {
        let x = (start.0 as usize + (i + 1) * (n - 4) / (spec.replans + 2)).min(n - 1);
        let y = rng.below(n as u64) as usize;
        changes.push(rect(&mut rng, &mut later, x, y));
    }
    Map { grid, start, goal, changes }
}

fn length(points: &[(f64, f64)]) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            (dx * dx + dy * dy).sqrt()
        })
        .sum()
}

/// Where the UAV will be at replan `i`: the route's point nearest the column of change i,
/// as a node.
fn advance(points: &[(f64, f64)], column: f64) -> (i64, i64) {
    let p = points.iter().copied().find(|p| p.0 >= column - 3.0).unwrap_or(*points.last().unwrap_or(&(0.0, 0.0)));
    (libm::round(p.0) as i64, libm::round(p.1) as i64)
}

/// Runs the three planners on the map of `seed`.
pub fn run_map(spec: &MapSpec, seed: u64) -> Option<MapResult> {
    let map = make_map(spec, seed);
    let columns: Vec<f64> =
        map.changes.iter().map(|c| c.iter().map(|p| p.0 as f64).fold(f64::INFINITY, f64::min)).collect();
    let incremental = |mode: Interpolation, heuristic: Heuristic| -> Option<(Outcome, f64)> {
        let plan_s = median_time(|| {
            let mut d = DStar::with_heuristic(map.grid.clone(), map.start, map.goal, mode, heuristic).ok()?;
            d.compute().ok()?;
            d.extract_path(Extraction::Exact).ok().map(|_| ())
        })?;
        let mut d = DStar::with_heuristic(map.grid.clone(), map.start, map.goal, mode, heuristic).ok()?;
        let value = d.compute().ok()?;
        let points = d.extract_path(Extraction::Exact).ok()?;
        let continuous = d.extract_path(Extraction::Continuous).map(|p| path_cost(&map.grid, &p)).ok()?;
        let first = Outcome {
            path_cost: path_cost(&map.grid, &points),
            value,
            path_length: length(&points),
            expanded: d.expanded,
            plan_s,
            replan_expanded: 0,
            replan_s: 0.0,
        };
        let (mut replan_expanded, mut replan_s) = (0, 0.0);
        let mut route = points;
        for (change, &col) in map.changes.iter().zip(&columns) {
            let at = advance(&route, if col.is_finite() { col } else { 0.0 });
            let before = d.expanded;
            let t = Stopwatch::start();
            d.move_start(at).ok()?;
            d.change_cells(change);
            if d.compute().is_err() {
                break; // the new patch closed the way from here: stop replanning this map
            }
            route = d.extract_path(Extraction::Exact).ok()?;
            replan_s += t.elapsed().as_secs_f64();
            replan_expanded += d.expanded - before;
        }
        Some((Outcome { replan_expanded, replan_s, ..first }, continuous))
    };
    let (field_dstar, field_dstar_continuous_cost) = incremental(Interpolation::Field, Heuristic::Native)?;
    let (dstar_lite, _) = incremental(Interpolation::NodeToNode, Heuristic::Native)?;
    let (dstar_lite_shared, _) = incremental(Interpolation::NodeToNode, Heuristic::Shared)?;
    let plan_s = median_time(|| astar_path(&map.grid, map.start, map.goal).ok().map(|_| ()))?;
    let (value, expanded, points) = astar_path(&map.grid, map.start, map.goal).ok()?;
    let mut astar = Outcome {
        path_cost: path_cost(&map.grid, &points),
        value,
        path_length: length(&points),
        expanded,
        plan_s,
        replan_expanded: 0,
        replan_s: 0.0,
    };
    let (mut grid, mut route) = (map.grid.clone(), points);
    for (change, &col) in map.changes.iter().zip(&columns) {
        let at = advance(&route, if col.is_finite() { col } else { 0.0 });
        for &(x, y, c) in change {
            grid.set(x, y, c);
        }
        let t = Stopwatch::start();
        let Ok((_, e, p)) = astar_path(&grid, at, map.goal) else { break };
        astar.replan_s += t.elapsed().as_secs_f64();
        astar.replan_expanded += e;
        route = p;
    }
    Some(MapResult { seed, field_dstar, field_dstar_continuous_cost, dstar_lite, dstar_lite_shared, astar })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_are_reproducible_and_field_dstar_is_cheaper_on_average() {
        let spec = MapSpec { size: 60, patches: 25, replans: 3 };
        let a = run_map(&spec, 5).map(|r| (r.field_dstar.path_cost, r.dstar_lite.expanded));
        let b = run_map(&spec, 5).map(|r| (r.field_dstar.path_cost, r.dstar_lite.expanded));
        assert_eq!(a, b, "same seed, same map and plans");
        let results: Vec<MapResult> = (0..8).filter_map(|s| run_map(&spec, s)).collect();
        assert!(results.len() >= 6, "most maps have a route");
        for r in &results {
            // A* and D* Lite search the same 8-connected graph: same optimal cost.
            assert!((r.astar.path_cost - r.dstar_lite.path_cost).abs() < 1e-6 * r.astar.path_cost, "seed {}", r.seed);
            // Field D*'s heuristic is admissible for D* Lite too: the same optimal value, and
            // a weaker heuristic never expands fewer nodes.
            assert!((r.dstar_lite_shared.value - r.dstar_lite.value).abs() < 1e-9 * r.dstar_lite.value, "seed {}", r.seed);
            assert!(r.dstar_lite_shared.expanded >= r.dstar_lite.expanded, "seed {}", r.seed);
        }
        let ratio: f64 = results.iter().map(|r| r.field_dstar.path_cost / r.dstar_lite.path_cost).sum::<f64>()
            / results.len() as f64;
        assert!(ratio < 1.0, "mean cost ratio {ratio}");
    }

    /// Every incremental replan on random maps (start moved, a patch raised) gives the value
    /// a from-scratch plan on the changed map gives, for Field D* and D* Lite.
    #[test]
    fn incremental_replans_equal_scratch_plans_on_random_maps() {
        let spec = MapSpec { size: 60, patches: 25, replans: 4 };
        let mut checked = 0;
        for seed in 0..16 {
            let map = make_map(&spec, seed);
            for mode in [Interpolation::Field, Interpolation::NodeToNode] {
                let mut d = DStar::new(map.grid.clone(), map.start, map.goal, mode).unwrap();
                d.compute().unwrap();
                let mut route = d.extract_path(Extraction::Exact).unwrap();
                let mut grid = map.grid.clone();
                for change in &map.changes {
                    let col = change.iter().map(|p| p.0 as f64).fold(f64::INFINITY, f64::min);
                    let at = advance(&route, if col.is_finite() { col } else { 0.0 });
                    d.move_start(at).unwrap();
                    d.change_cells(change);
                    for &(x, y, c) in change {
                        grid.set(x, y, c);
                    }
                    let mut scratch = DStar::new(grid.clone(), at, map.goal, mode).unwrap();
                    let (inc, scr) = (d.compute(), scratch.compute_converged());
                    match (inc.clone(), scr) {
                        (Ok(a), Ok(b)) => assert!((a - b).abs() < 1e-9 * b, "seed {seed} {mode:?}: {a} vs {b}"),
                        (a, b) => assert_eq!(a, b, "seed {seed} {mode:?}"),
                    }
                    let r = d.extract_path(Extraction::Exact);
                    assert_eq!(r.is_ok(), inc.is_ok(), "seed {seed} {mode:?}: a value has a route");
                    let Ok(r) = r else { break };
                    route = r;
                    checked += 1;
                }
            }
        }
        assert!(checked >= 100, "{checked}");
    }
}
