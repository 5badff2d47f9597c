//! Cost grids shared by the grid planners (paper 004's Field D* / D* Lite today, paper 002's
//! search grid next): cell costs with nodes at the cell corners, where the grid lies in the
//! world, and A* from scratch. Pure: no bevy.
//!
//! A grid of `w × h` cells has `(w+1) × (h+1)` nodes (paper 004 Fig. 2.2b); a cell's
//! traversal cost is > 0 (∞ = impassable); costs are in cell units (one cell edge = 1).

mod astar;

use glam::DVec2;

pub use astar::{astar, astar_path, path_cost};

/// Cell costs of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct CostGrid {
    pub w: usize,
    pub h: usize,
    /// Row-major, `cost[y * w + x]`.
    pub cost: Vec<f64>,
}

impl CostGrid {
    pub fn uniform(w: usize, h: usize, c: f64) -> Self {
        Self { w, h, cost: vec![c; w * h] }
    }

    /// As [`CostGrid::uniform`], failing cleanly when `w × h` cells cannot be allocated.
    pub fn try_uniform(w: usize, h: usize, c: f64) -> Result<Self, PlanError> {
        let cells = w.checked_mul(h).ok_or(PlanError::TooLarge { bytes: u64::MAX })?;
        // The node arrays of a search over the grid are one row and column larger.
        (w + 1).checked_mul(h + 1).ok_or(PlanError::TooLarge { bytes: u64::MAX })?;
        Ok(Self { w, h, cost: try_filled(cells, c)? })
    }

    /// The cost of cell (x, y); ∞ outside the grid.
    pub fn cell(&self, x: i64, y: i64) -> f64 {
        if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 {
            f64::INFINITY
        } else {
            self.cost[y as usize * self.w + x as usize]
        }
    }

    pub fn set(&mut self, x: usize, y: usize, c: f64) {
        self.cost[y * self.w + x] = c;
    }

    pub fn nodes(&self) -> usize {
        (self.w + 1) * (self.h + 1)
    }

    pub fn node(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x <= self.w as i64 && y <= self.h as i64).then(|| y as usize * (self.w + 1) + x as usize)
    }

    pub fn xy(&self, n: usize) -> (i64, i64) {
        ((n % (self.w + 1)) as i64, (n / (self.w + 1)) as i64)
    }

    /// The cell between node (x, y) and the neighbour offsets d1, d2 (one axis each, or a
    /// diagonal and an axis): its lower-left corner.
    pub fn cell_between(&self, x: i64, y: i64, dx: i64, dy: i64) -> f64 {
        // dx, dy ∈ {−1, 1}: the cell in that quadrant of node (x, y).
        self.cell(if dx > 0 { x } else { x - 1 }, if dy > 0 { y } else { y - 1 })
    }
}

/// Neighbour offsets counter-clockwise from east; even indices are axis neighbours, odd are
/// diagonals.
pub const NBRS: [(i64, i64); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// A search queue's two-part key (D* Lite's (k₁, k₂); A*'s (f, g)), ordered lexicographically by `total_cmp` (∞ sorts last).
#[derive(Debug, Clone, Copy)]
pub struct QueueKey(pub f64, pub f64);

impl Ord for QueueKey {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0).then(self.1.total_cmp(&o.1))
    }
}
impl PartialOrd for QueueKey {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl PartialEq for QueueKey {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o).is_eq()
    }
}
impl Eq for QueueKey {}

/// Why a grid search found no route.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanError {
    OutsideGrid,
    NoPath,
    /// The grid's search state could not be allocated (`bytes` asked for).
    TooLarge {
        bytes: u64,
    },
}

/// `n` copies of `value`, or [`PlanError::TooLarge`] when the memory cannot be had: grid
/// sizes come from user input, and a failed allocation must be an outcome, not an abort.
pub fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>, PlanError> {
    let too_large = || PlanError::TooLarge { bytes: (n as u64).saturating_mul(size_of::<T>() as u64) };
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| too_large())?;
    v.resize(n, value);
    Ok(v)
}

/// Where the grid lies in the world: cell (i, j) spans `origin + [i, i+1) × [j, j+1)` cells;
/// node (i, j) is the corner `origin + (i, j)·cell`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFrame {
    pub origin: DVec2,
    pub cell: f64,
    pub w: usize,
    pub h: usize,
}

impl GridFrame {
    /// The grid of `cell`-sized cells covering the rectangle `min`–`max`.
    pub fn covering(min: DVec2, max: DVec2, cell: f64) -> Self {
        // Saturating: a grid too large to count is refused when it is allocated.
        let n = |len: f64| (libm::ceil(len / cell) as usize).max(1);
        Self { origin: min, cell, w: n(max.x - min.x), h: n(max.y - min.y) }
    }

    /// The cell containing `p`, if inside the grid.
    pub fn cell_of(&self, p: DVec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.cell;
        let (x, y) = (libm::floor(q.x), libm::floor(q.y));
        (x >= 0.0 && y >= 0.0 && (x as usize) < self.w && (y as usize) < self.h).then_some((x as usize, y as usize))
    }

    /// The node nearest `p`, clamped into the grid.
    pub fn nearest_node(&self, p: DVec2) -> (i64, i64) {
        let q = (p - self.origin) / self.cell;
        (libm::round(q.x).clamp(0.0, self.w as f64) as i64, libm::round(q.y).clamp(0.0, self.h as f64) as i64)
    }

    /// A point in cell units (as the planners return them) in the world.
    pub fn to_world(&self, (x, y): (f64, f64)) -> DVec2 {
        self.origin + DVec2::new(x, y) * self.cell
    }
}
