//! The radar-built cost grid (paper 004 §2.2.1, §2.3.4) and the route planner over it. Pure:
//! no bevy.

use std::collections::BTreeMap;

use glam::DVec2;

use super::core::{DStar, Extraction, Interpolation};
use crate::grid::{CostGrid, GridFrame, PlanError, astar_path, path_cost};
use super::params::Search;

/// The cost map the radar builds: free and unknown cells cost 1, a cell with a return costs
/// `c` and its 8 neighbours at least c/2 (§2.2.1's buffer zone). Costs only rise.
#[derive(Debug, Clone)]
pub struct RadarMap {
    pub frame: GridFrame,
    pub grid: CostGrid,
    pub obstacle_cost: f64,
    /// How many rings of cells around a hit get the buffer cost (1: the paper's 8 cells).
    pub buffer_cells: u32,
}

impl RadarMap {
    pub fn new(frame: GridFrame, obstacle_cost: f64, buffer_cells: u32) -> Self {
        Self { frame, grid: CostGrid::uniform(frame.w, frame.h, 1.0), obstacle_cost, buffer_cells }
    }

    /// As [`RadarMap::new`], failing cleanly when the grid cannot be allocated.
    pub fn try_new(frame: GridFrame, obstacle_cost: f64, buffer_cells: u32) -> Result<Self, PlanError> {
        Ok(Self { frame, grid: CostGrid::try_uniform(frame.w, frame.h, 1.0)?, obstacle_cost, buffer_cells })
    }

    /// Marks the cells of world points where the radar saw an obstacle; returns the cells
    /// whose cost changed, with their new cost, in (y, x) order.
    pub fn mark(&mut self, hits: &[DVec2]) -> Vec<(usize, usize, f64)> {
        let mut want: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        let c = self.obstacle_cost;
        for &p in hits {
            let Some((x, y)) = self.frame.cell_of(p) else { continue };
            let k = i64::from(self.buffer_cells);
            for dy in -k..=k {
                for dx in -k..=k {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= self.frame.w as i64 || ny >= self.frame.h as i64 {
                        continue;
                    }
                    let cost = if dx == 0 && dy == 0 { c } else { c / 2.0 };
                    let e = want.entry((ny as usize, nx as usize)).or_insert(cost);
                    *e = e.max(cost);
                }
            }
        }
        let mut changed = vec![];
        for ((y, x), cost) in want {
            if cost > self.grid.cell(x as i64, y as i64) {
                self.grid.set(x, y, cost);
                changed.push((x, y, cost));
            }
        }
        changed
    }

    /// The map a radar that had seen every surface would build: each cell an obstacle
    /// overlaps (its centre inside, or within half a cell diagonal of a surface) is a hit,
    /// with the same costs and buffer rings. `signed_distance(p)` is the distance from `p`
    /// to the nearest obstacle surface (negative inside; anything above half a diagonal
    /// may be reported as infinite). Flown routes are scored on it.
    pub fn of_obstacles(
        frame: GridFrame,
        obstacle_cost: f64,
        buffer_cells: u32,
        signed_distance: impl Fn(DVec2) -> f64,
    ) -> Result<Self, PlanError> {
        let mut map = Self::try_new(frame, obstacle_cost, buffer_cells)?;
        let half_diagonal = frame.cell * std::f64::consts::FRAC_1_SQRT_2;
        let mut hits = Vec::new();
        for y in 0..frame.h {
            for x in 0..frame.w {
                let centre = frame.to_world((x as f64 + 0.5, y as f64 + 0.5));
                if signed_distance(centre) <= half_diagonal {
                    hits.push(centre);
                }
            }
        }
        map.mark(&hits);
        Ok(map)
    }

    /// Widens the buffer zone to `rings` around every hit so far (every cell costing `c`);
    /// returns the cells whose cost rose. Narrower than today's is no change: costs only rise.
    pub fn widen(&mut self, rings: u32) -> Vec<(usize, usize, f64)> {
        if rings <= self.buffer_cells {
            return Vec::new();
        }
        self.buffer_cells = rings;
        let mut hits = Vec::new();
        for y in 0..self.frame.h {
            for x in 0..self.frame.w {
                if self.grid.cell(x as i64, y as i64) >= self.obstacle_cost {
                    hits.push(self.frame.to_world((x as f64 + 0.5, y as f64 + 0.5)));
                }
            }
        }
        self.mark(&hits)
    }

    /// The cost of the cell containing `p` (1 outside the grid: unknown = free).
    pub fn cost_at(&self, p: DVec2) -> f64 {
        self.frame.cell_of(p).map_or(1.0, |(x, y)| self.grid.cell(x as i64, y as i64))
    }
}

/// One plan: the route in cell units from the start node to the goal node, its cost on the
/// map (Field D*'s value g, the 8-connected optimum for the others), and the effort.
#[derive(Debug, Clone, PartialEq)]
pub struct RoutePlan {
    pub points: Vec<(f64, f64)>,
    pub cost: f64,
    pub expanded: u64,
}

/// The selected search, kept between replans (the incremental ones keep their tree).
#[derive(Debug, Clone)]
pub struct GridRoute {
    search: Search,
    extraction: Extraction,
    goal: (i64, i64),
    incremental: Option<DStar>,
    grid: CostGrid,
}

impl GridRoute {
    pub fn new(search: Search, extraction: Extraction, grid: CostGrid, goal: (i64, i64)) -> Self {
        Self { search, extraction, goal, incremental: None, grid }
    }

    /// Plans from `start` after the cells in `changed` took their new costs: the first call
    /// plans from scratch; later calls replan incrementally (Field D*, D* Lite) or from
    /// scratch again (A*).
    pub fn plan(&mut self, start: (i64, i64), changed: &[(usize, usize, f64)]) -> Result<RoutePlan, PlanError> {
        for &(x, y, c) in changed {
            self.grid.set(x, y, c);
        }
        let mode = match self.search {
            Search::AStar => {
                let (cost, expanded, points) = astar_path(&self.grid, start, self.goal)?;
                return Ok(RoutePlan { points, cost, expanded });
            }
            Search::FieldDStar => Interpolation::Field,
            Search::DStarLite => Interpolation::NodeToNode,
        };
        let d = match &mut self.incremental {
            Some(d) => {
                d.move_start(start)?;
                d.change_cells(changed);
                d
            }
            slot @ None => slot.insert(DStar::new(self.grid.clone(), start, self.goal, mode)?),
        };
        let before = d.expanded;
        let cost = d.compute()?;
        let points = d.extract_path(self.extraction)?;
        Ok(RoutePlan { points, cost, expanded: d.expanded - before })
    }

    /// The cost of flying `points` (cell units) over the current map.
    pub fn cost_of(&self, points: &[(f64, f64)]) -> f64 {
        path_cost(&self.grid, points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The true map of one disc: every cell it overlaps costs c, the ring around them c/2,
    /// and cells farther away stay free.
    #[test]
    fn the_true_map_marks_every_cell_an_obstacle_overlaps() {
        let frame = GridFrame::covering(DVec2::ZERO, DVec2::new(100.0, 100.0), 5.0);
        let (centre, radius) = (DVec2::new(50.0, 50.0), 12.0);
        let map = RadarMap::of_obstacles(frame, 40.0, 1, |p| p.distance(centre) - radius).unwrap();
        assert_eq!(map.cost_at(centre), 40.0, "inside");
        assert_eq!(map.cost_at(DVec2::new(50.0 + radius + 1.0, 50.0)), 40.0, "overlapped");
        assert_eq!(map.cost_at(DVec2::new(50.0 + radius + 6.0, 50.0)), 20.0, "buffer");
        assert_eq!(map.cost_at(DVec2::new(90.0, 90.0)), 1.0, "free");
        // Exactly the cells within half a diagonal of the disc are hits.
        let half_diagonal = 5.0 * std::f64::consts::FRAC_1_SQRT_2;
        for y in 0..frame.h {
            for x in 0..frame.w {
                let c = frame.to_world((x as f64 + 0.5, y as f64 + 0.5));
                let hit = c.distance(centre) - radius <= half_diagonal;
                assert_eq!(map.grid.cell(x as i64, y as i64) == 40.0, hit, "cell ({x}, {y})");
            }
        }
    }

    #[test]
    fn widening_rings_every_hit_so_far_and_never_narrows() {
        let frame = GridFrame::covering(DVec2::ZERO, DVec2::new(50.0, 50.0), 5.0);
        let mut map = RadarMap::new(frame, 40.0, 1);
        map.mark(&[DVec2::new(22.0, 22.0)]);
        assert!(map.widen(1).is_empty() && map.widen(0).is_empty());
        let changed = map.widen(2);
        assert_eq!(changed.len(), 25 - 9, "the second ring");
        assert!(changed.iter().all(|&(_, _, c)| c == 20.0));
        assert_eq!(map.grid.cell(2, 2), 20.0);
        assert_eq!(map.grid.cell(4, 4), 40.0);
        // New hits get the wider ring too.
        assert_eq!(map.mark(&[DVec2::new(47.0, 47.0)]).len(), 9, "a corner hit: 3 × 3 inside the grid");
    }

    #[test]
    fn a_return_marks_its_cell_and_a_buffer_of_half_the_cost() {
        let frame = GridFrame::covering(DVec2::ZERO, DVec2::new(50.0, 30.0), 5.0);
        assert_eq!((frame.w, frame.h), (10, 6));
        let mut map = RadarMap::new(frame, 40.0, 1);
        let changed = map.mark(&[DVec2::new(22.0, 12.0)]);
        assert_eq!(changed.len(), 9);
        assert_eq!(map.grid.cell(4, 2), 40.0);
        for (x, y) in [(3, 1), (5, 3), (3, 3), (5, 1), (4, 1), (4, 3), (3, 2), (5, 2)] {
            assert_eq!(map.grid.cell(x, y), 20.0, "({x},{y})");
        }
        assert_eq!(map.grid.cell(6, 2), 1.0);
        // The same return again changes nothing; a neighbouring one raises one buffer cell to
        // c and adds three new buffer cells, and never lowers a cell.
        assert!(map.mark(&[DVec2::new(22.0, 12.0)]).is_empty());
        let changed = map.mark(&[DVec2::new(27.0, 12.0)]);
        assert_eq!(map.grid.cell(5, 2), 40.0);
        assert_eq!(map.grid.cell(4, 2), 40.0);
        assert_eq!(changed.len(), 4);
        // Outside the grid: ignored.
        assert!(map.mark(&[DVec2::new(-3.0, 12.0)]).is_empty());
        // A wider buffer: two rings, 25 cells.
        let mut wide = RadarMap::new(frame, 40.0, 2);
        assert_eq!(wide.mark(&[DVec2::new(22.0, 12.0)]).len(), 25);
        assert_eq!(wide.grid.cell(2, 0), 20.0);
    }

    #[test]
    fn nodes_and_world_points_agree() {
        let frame = GridFrame::covering(DVec2::new(-10.0, 0.0), DVec2::new(10.0, 10.0), 2.0);
        assert_eq!(frame.nearest_node(DVec2::new(-6.9, 3.1)), (2, 2));
        assert_eq!(frame.to_world((2.0, 2.0)), DVec2::new(-6.0, 4.0));
        assert_eq!(frame.nearest_node(DVec2::new(100.0, -5.0)), (10, 0));
    }

    #[test]
    fn every_search_replans_around_a_new_wall_and_field_dstar_is_cheapest() {
        let grid = CostGrid::uniform(40, 20, 1.0);
        let wall: Vec<(usize, usize, f64)> = (4..16).map(|y| (20, y, 50.0)).collect();
        let mut costs = vec![];
        for search in [Search::FieldDStar, Search::DStarLite, Search::AStar] {
            let mut r = GridRoute::new(search, Extraction::Exact, grid.clone(), (38, 10));
            let first = r.plan((2, 10), &[]).unwrap();
            assert_eq!(first.points.first(), Some(&(2.0, 10.0)));
            assert_eq!(first.points.last(), Some(&(38.0, 10.0)));
            let second = r.plan((6, 10), &wall).unwrap();
            assert!(second.cost > first.cost - 4.0 + 1.0, "{search:?}: the wall costs something");
            // The route goes around the wall, not through it.
            let flown = r.cost_of(&second.points);
            assert!(flown < 40.0, "{search:?}: {flown}");
            costs.push(flown);
        }
        assert!(costs[0] < costs[1] && (costs[1] - costs[2]).abs() < 1e-6, "{costs:?}");
    }
}
