//! The documented bounds on what a scenario may make a run allocate or compute, checked by
//! validation before any work starts. Every size, count and budget that comes from a scenario
//! is bounded here (or, for a planner's own parameters, by the planner's `validate` against
//! these same limits), so no accepted scenario can exhaust memory or run for hours by mistake.
//! `--allow-large` multiplies every limit by [`LARGE_FACTOR`] for runs meant to be big.

/// Every limit, with its default. The figures in the doc comments are what a run at the
/// limit costs on the reference machine (2 cores, 24 GiB), roughly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Scenario file size, bytes (default: 16 MiB).
    pub scenario_bytes: u64,
    /// `end.max_ticks` (default: 10 000 000).
    pub max_ticks: u64,
    /// UAVs (default: 10 000).
    pub uavs: u64,
    /// `max_ticks × UAVs`, the simulated UAV-ticks (default: 200 000 000; about a minute).
    pub uav_ticks: u64,
    /// Recorded UAV-ticks, `max_ticks / every_k_ticks × UAVs` (default: 4 000 000; a replay
    /// of some 800 MB held in memory).
    pub recorded_uav_ticks: u64,
    /// Sensors on one UAV (default: 16).
    pub sensors_per_uav: u64,
    /// Rays cast in a run, `max_ticks × Σ beams and rays` (default: 200 000 000).
    pub rays: u64,
    /// Obstacles, hand-placed plus random (default: 100 000).
    pub obstacles: u64,
    /// Vertices of one polygon obstacle (default: 1 000).
    pub polygon_vertices: u64,
    /// Random-obstacle candidates, `count × attempts_per_obstacle` (default: 10 000 000).
    pub placement_candidates: u64,
    /// Planner grid cells, summed over the UAVs that keep a grid (default: 4 000 000; some
    /// 300 MB of search state).
    pub grid_cells: u64,
    /// Objective evaluations of one optimiser run, `population × (iterations + 1)`
    /// (default: 1 000 000; paper 000's Table 2 run is 5 050). The population's memory,
    /// which depends on the path found, is allocated fallibly at run time.
    pub evaluations: u64,
    /// Each planner budget's limit is its [`Budget::limit`] × this (1 by default,
    /// [`LARGE_FACTOR`] with `--allow-large`).
    pub budget_scale: u64,
    /// Budgets given another limit (before `budget_scale`), by [`Budget::name`]: for tests
    /// that need tighter bounds than a user's.
    pub budget_overrides: &'static [(&'static str, u64)],
}

/// A named work estimate a planner (or service) declares and checks before the run: what one
/// of its units costs, and how many a run may need. The registry is open: each planner
/// declares its own (`Planner::BUDGETS`), so the engine names none of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// `<planner>.<what>`, unique; the key of `Limits::budget_overrides`.
    pub name: &'static str,
    /// What is counted, for the message ("RRT samples").
    pub unit: &'static str,
    /// The most a run may need by default.
    pub limit: u64,
    /// What a run at the limit costs on the reference machine, and why the limit is there.
    pub doc: &'static str,
}

/// How much `--allow-large` raises every limit.
pub const LARGE_FACTOR: u64 = 100;

impl Default for Limits {
    fn default() -> Self {
        Self {
            scenario_bytes: 16 << 20,
            max_ticks: 10_000_000,
            uavs: 10_000,
            uav_ticks: 200_000_000,
            recorded_uav_ticks: 4_000_000,
            sensors_per_uav: 16,
            rays: 200_000_000,
            obstacles: 100_000,
            polygon_vertices: 1_000,
            placement_candidates: 10_000_000,
            grid_cells: 4_000_000,
            evaluations: 1_000_000,
            budget_scale: 1,
            budget_overrides: &[],
        }
    }
}

impl Limits {
    /// Every limit × [`LARGE_FACTOR`]: for runs that are meant to be large.
    pub fn large() -> Self {
        let d = Self::default();
        let x = |v: u64| v.saturating_mul(LARGE_FACTOR);
        Self {
            scenario_bytes: x(d.scenario_bytes),
            max_ticks: x(d.max_ticks),
            uavs: x(d.uavs),
            uav_ticks: x(d.uav_ticks),
            recorded_uav_ticks: x(d.recorded_uav_ticks),
            sensors_per_uav: x(d.sensors_per_uav),
            rays: x(d.rays),
            obstacles: x(d.obstacles),
            polygon_vertices: x(d.polygon_vertices),
            placement_candidates: x(d.placement_candidates),
            grid_cells: x(d.grid_cells),
            evaluations: x(d.evaluations),
            budget_scale: LARGE_FACTOR,
            budget_overrides: &[],
        }
    }

    /// The limit of `budget` in force: its default (or override) × [`Limits::budget_scale`].
    pub fn budget(&self, budget: &Budget) -> u64 {
        let base = self.budget_overrides.iter().find(|(n, _)| *n == budget.name).map_or(budget.limit, |o| o.1);
        base.saturating_mul(self.budget_scale)
    }

    /// The default limits, or the large ones.
    pub fn new(allow_large: bool) -> Self {
        if allow_large { Self::large() } else { Self::default() }
    }
}

/// A count for a message: exact below 10¹², in exponent form above (a 1e18 request prints as
/// `1e18`, not 19 digits).
pub fn count(n: f64) -> String {
    if n.abs() < 1e12 { format!("{n:.0}") } else { format!("{n:e}") }
}
