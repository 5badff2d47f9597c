//! The ECS wrapper of `woa`: the whole fleet's search ([`Search`], kept in the plan system's
//! `Local`), one iteration per tick. The world's rectangle becomes a grid of 2R cells; a cell
//! is an obstacle when its centre lies inside one of the scenario's obstacles; the target is
//! the UAVs' common `goal` (the engine's arrival test with `goal_tolerance` = R is
//! Definition 3), which the planner reads only to test Definition 3. Each UAV flies pinned to
//! its cell's centre; maps are shared along the radio's links of the last communicate phase.
//! The lowest-id UAV's map η fills in on `/maps` (shaded by searches); finds are events.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Issues, Scenario};

use super::core::{Area, Cell, Search, target_candidates};
use super::params::{Target, WoaParams};
use crate::comms::{Network, Radio};
use crate::grid::GridFrame;
use crate::planner_channels::{COST_MAPS, CostMapChanges};
use crate::planners::{FleetMember, Planner, PlannerBuilder, PlannerConfig, require_same_params};
use sortie_engine::replay::Channel;

const NAME: &str = "woa";

/// A UAV flown by `woa`.
#[derive(Component, Debug, Clone)]
pub struct WoaPlanner {
    pub params: WoaParams,
}

/// The fleet's one search, a resource (registered by the planner's `build`) that other
/// systems and tests can see; `None` until the first plan phase builds it.
#[derive(Resource, Default)]
pub struct WoaSearch(pub Option<FleetSearch>);

/// The fleet's search and where it lies in the world.
pub struct FleetSearch {
    search: Search,
    frame: GridFrame,
    ids: Vec<u32>,
    rng: RandomStream,
    reported: Vec<bool>,
}

/// Largest area, cells.
pub const MAX_CELLS: u64 = 4_000_000;

/// The search grid over the world: 2R cells; a cell is an obstacle cell when any part of it,
/// grown by the UAV's radius, touches an obstacle (then a move between two free cells'
/// centres, inside their union, is clear). Returns the frame and the blocked flags, row-major.
fn search_grid(params: &WoaParams, bounds: &WorldBounds, obstacles: &[&Obstacle], body_radius: f64) -> (GridFrame, Vec<bool>) {
    let cell = 2.0 * params.coverage_radius();
    let frame = GridFrame::covering(bounds.min, bounds.max, cell);
    let (w, h) = (frame.w as i32, frame.h as i32);
    let reach = cell * core::f64::consts::FRAC_1_SQRT_2 + body_radius;
    let blocked: Vec<bool> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|c| obstacles.iter().any(|o| o.shape.signed_distance(cell_centre(&frame, c)) < reach))
        .collect();
    (frame, blocked)
}

fn cell_centre(frame: &GridFrame, c: Cell) -> DVec2 {
    frame.origin + (DVec2::new(f64::from(c.0), f64::from(c.1)) + 0.5) * frame.cell
}

fn cell_of(frame: &GridFrame, p: DVec2) -> Cell {
    frame.cell_of(p).map_or((0, 0), |(x, y)| (x as i32, y as i32))
}

fn build_search(
    params: &WoaParams,
    bounds: &WorldBounds,
    obstacles: &[&Obstacle],
    fleet: &[(u32, DVec2, DVec2)],
    body_radius: f64,
    seed: u64,
) -> FleetSearch {
    let (frame, blocked) = search_grid(params, bounds, obstacles, body_radius);
    let (w, h) = (frame.w as i32, frame.h as i32);
    let target = fleet.first().map_or((0, 0), |f| cell_of(&frame, f.2));
    let starts: Vec<Cell> = fleet.iter().map(|f| cell_of(&frame, f.1)).collect();
    let n = fleet.len();
    FleetSearch {
        search: Search::new(Area { w, h, blocked, target }, &starts, params.clone()),
        frame,
        ids: fleet.iter().map(|f| f.0).collect(),
        rng: RandomStream::new(seed, "woa/search"),
        reported: vec![false; n],
    }
}

/// Bake phase, for [`Target::Drawn`]: one cell drawn from the `woa/target` stream (uniform
/// over [`target_candidates`]) becomes every `woa` UAV's goal (its centre), before the world
/// is recorded; no candidate is a planner fault.
pub fn draw_woa_target(
    seed: Res<RunSeed>,
    bounds: Res<WorldBounds>,
    obstacles: Query<&Obstacle>,
    mut log: ResMut<EventLog>,
    mut fault: ResMut<Fault>,
    mut q: Query<(&Uav, &StartPose, &WoaPlanner, &mut Goal)>,
) {
    let Some((first_id, params)) = q.iter().min_by_key(|(u, ..)| u.id).map(|(u, _, p, _)| (u.id, p.params.clone())) else { return };
    let Target::Drawn { within_moves } = params.target else { return };
    let mut shapes: Vec<&Obstacle> = obstacles.iter().collect();
    shapes.sort_by_key(|o| o.id);
    let body_radius = q.iter().map(|(u, ..)| u.radius).fold(0.0, f64::max);
    let (frame, blocked) = search_grid(&params, &bounds, &shapes, body_radius);
    let mut starts: Vec<(u32, Cell)> = q.iter().map(|(u, s, ..)| (u.id, cell_of(&frame, s.0.position))).collect();
    starts.sort_unstable();
    let starts: Vec<Cell> = starts.into_iter().map(|s| s.1).collect();
    let candidates = target_candidates(frame.w as i32, frame.h as i32, &blocked, &starts, within_moves);
    if candidates.is_empty() {
        fault.raise(FaultKind::Planner { uav_id: first_id, planner: NAME, message: "no free cell to draw the target from (within_moves too small, or the area is full)".into() });
        return;
    }
    let mut rng = RandomStream::new(seed.0, "woa/target");
    let cell = candidates[rng.below(candidates.len() as u64) as usize];
    let centre = cell_centre(&frame, cell);
    for (.., mut goal) in &mut q {
        goal.position = centre;
    }
    log.push(0, first_id, EventKind::PlanStatus { planner: NAME.into(), status: "target".into(), detail: format!("target drawn at cell ({}, {}) of {} candidates", cell.0, cell.1, candidates.len()) });
}

/// Plan phase: one search iteration, then every UAV's pose pinned to its cell's centre.
#[allow(clippy::too_many_arguments)]
pub fn plan_woa(
    mut state: ResMut<WoaSearch>,
    seed: Res<RunSeed>,
    clock: Res<SimClock>,
    bounds: Res<WorldBounds>,
    network: Option<Res<Network>>,
    obstacles: Query<&Obstacle>,
    mut log: ResMut<EventLog>,
    mut metrics: ResMut<PlannerMetrics>,
    mut q: Query<(&Uav, &StartPose, &Goal, &WoaPlanner, &FlightStatus, &mut ControlCommand, &mut PoseOverride, &mut PlannedPath)>,
    mut maps: Query<(&Uav, &mut CostMapChanges)>,
) {
    if state.0.is_none() {
        let mut fleet: Vec<(u32, DVec2, DVec2, WoaParams)> =
            q.iter().map(|(u, s, g, p, ..)| (u.id, s.0.position, g.position, p.params.clone())).collect();
        let body_radius = q.iter().map(|(u, ..)| u.radius).fold(0.0, f64::max);
        if fleet.is_empty() {
            return;
        }
        fleet.sort_by_key(|f| f.0);
        let mut shapes: Vec<&Obstacle> = obstacles.iter().collect();
        shapes.sort_by_key(|o| o.id);
        let params = fleet[0].3.clone();
        let plain: Vec<(u32, DVec2, DVec2)> = fleet.iter().map(|f| (f.0, f.1, f.2)).collect();
        state.0 = Some(build_search(&params, &bounds, &shapes, &plain, body_radius, seed.0));
    }
    let Some(fs) = state.0.as_mut() else { return };
    let n = fs.ids.len();
    // Who can share maps: the radio's links of this tick (every UAV with itself).
    let groups: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| {
                    j == i
                        || network.as_ref().is_none_or(|net| {
                            net.live.binary_search_by(|l| (l.0, l.1).cmp(&(fs.ids[j], fs.ids[i]))).is_ok()
                        })
                })
                .collect()
        })
        .collect();
    fs.search.step(&groups, &mut fs.rng);
    let figures = figures_of(&fs.search);
    for (k, &id) in fs.ids.iter().enumerate() {
        for (name, value) in &figures {
            metrics.set(id, name, *value);
        }
        metrics.set(id, "path_cells", fs.search.uavs[k].length());
        if let Some(t) = fs.search.uavs[k].found_at {
            metrics.set(id, "found_at_iteration", f64::from(t));
        }
    }
    record_map(fs, &mut maps);
    let dt = clock.dt_s();
    for (uav, _, _, _, status, mut cmd, mut pinned, mut plan) in &mut q {
        let Some(k) = fs.ids.iter().position(|&id| id == uav.id) else { continue };
        if *status != FlightStatus::Flying {
            continue;
        }
        let u = &fs.search.uavs[k];
        let at = |c: Cell| cell_centre(&fs.frame, c);
        let here = at(u.cell);
        let before = u.path.len().checked_sub(2).map_or(here, |p| at(u.path[p]));
        let d = here - before;
        let heading = if d.length() > 0.0 { libm::atan2(d.y, d.x) } else { 0.0 };
        *cmd = ControlCommand { speed_mps: d.length() / dt, turn_rate_radps: 0.0 };
        pinned.0 = Some(Pose { position: here, heading_rad: heading });
        if u.found_at.is_some() && !fs.reported[k] {
            fs.reported[k] = true;
            plan.replace(u.path.iter().map(|&c| at(c)).collect());
            log.push(
                clock.tick,
                uav.id,
                EventKind::PlanStatus { planner: NAME.into(), status: "found".into(), detail: format!("target found at step {}", fs.search.t) },
            );
        }
    }
}

/// η of the lowest-id UAV's map (with `Complete` links, everyone's), the cells that changed
/// this step, for `/maps`: shade by searches (5 and more darkest), known obstacles darkest.
fn record_map(fs: &FleetSearch, maps: &mut Query<(&Uav, &mut CostMapChanges)>) {
    const DARKEST: f64 = 5.0;
    for (uav, mut map) in maps.iter_mut() {
        map.cells.clear();
        if fs.ids.first() != Some(&uav.id) {
            continue;
        }
        let u = &fs.search.uavs[0];
        map.origin = fs.frame.origin;
        map.cell = fs.frame.cell;
        map.max_cost = DARKEST;
        let mut cells: Vec<usize> = u.changed.clone();
        cells.sort_unstable();
        cells.dedup();
        for k in cells {
            let (x, y) = fs.search.area.cell(k);
            let value = if u.known_blocked[k] { DARKEST } else { f64::from(u.eta[k]) };
            map.cells.push((x as u32, y as u32, value));
        }
    }
}

/// The figures every `woa` UAV reports: the fleet's Table 2 columns and invariant counters,
/// then its own path length (cells).
const FIGURES: [MetricDecl; 11] = [
    MetricDecl::new("n_iteration", "", "Table 2's N_iteration: iterations until the first UAV found the target (τ if none did: censored)").lower().time_to_event("n_uavs_found"),
    MetricDecl::new("n_uavs_found", "", "Table 2's N_UAVs: UAVs that found the target").higher(),
    MetricDecl::new("n_repeat", "", "Table 2's N_repeat: revisits of already searched cells").lower(),
    MetricDecl::new("l_average", "", "Table 2's L_average: mean searched path, cells").lower(),
    MetricDecl::new("l_shortest", "", "Table 2's L_shortest: shortest finder's path, cells (absent: none found)").lower(),
    MetricDecl::new("shared_cell_steps", "", "steps two UAVs shared a cell").lower(),
    MetricDecl::new("obstacle_cell_steps", "", "steps a UAV stood in an obstacle cell").lower(),
    MetricDecl::new("outside_steps", "", "steps a UAV stood outside the area").lower(),
    MetricDecl::new("refused_obstacle_moves", "", "moves into obstacle cells refused"),
    MetricDecl::new("path_cells", "", "this UAV's searched path, cells").lower(),
    MetricDecl::new("found_at_iteration", "", "the iteration this UAV found the target (absent: it did not)").lower(),
];

/// The figures of the search as it stands (cells; L in cells).
pub fn figures_of(search: &Search) -> Vec<(&'static str, f64)> {
    let (n_iteration, n_found, n_repeat, l_average, l_shortest) = search.table2();
    let inv = search.invariants;
    let values = [
        f64::from(n_iteration),
        f64::from(n_found),
        f64::from(n_repeat),
        l_average,
        l_shortest,
        f64::from(inv.shared_cells),
        f64::from(inv.obstacle_cells),
        f64::from(inv.outside),
        f64::from(search.refused_obstacle_moves),
    ];
    FIGURES.iter().map(|d| d.name).zip(values).collect()
    // (`path_cells` is per UAV: set by `plan_woa`.)
}

/// The `woa` planner in the registry.
pub struct Woa;

impl Planner for Woa {
    const NAME: &'static str = NAME;
    const METRICS: &'static [MetricDecl] = &FIGURES;
    const CHANNELS: &'static [Channel] = &[COST_MAPS];
    type Params = WoaParams;

    fn validate(params: &WoaParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    /// One search for the fleet: every `woa` UAV has the same parameters and the same goal
    /// (the one target they search for), and the fleet's maps fit the planner-grid limit.
    fn validate_fleet(fleet: &[FleetMember<WoaParams>], scenario: &Scenario<PlannerConfig>, issues: &mut Issues) {
        require_same_params(fleet, "Woa", "one search for the fleet", issues);
        let first = &fleet[0];
        for m in fleet.iter().filter(|m| (m.uav.goal.x, m.uav.goal.y) != (first.uav.goal.x, first.uav.goal.y)) {
            issues.push(
                format!("{}.goal", m.path()),
                format!(
                    "expected the same goal as {} (id {}): the goal is the one target the woa UAVs search for",
                    first.path(),
                    first.uav.id
                ),
            );
        }
        let cell = 2.0 * first.params.coverage_radius();
        let (width, height) = scenario.world.size();
        let (w, h) = (width / cell, height / cell);
        let cells = (w.ceil() * h.ceil()).max(0.0);
        let path = format!("{}.planner.Woa", first.path());
        let needed = 2.0 * fleet.len() as f64;
        if cell.is_finite() && (w < 1.0 || h < 1.0 || cells < needed) {
            issues.push(
                format!("{path}.altitude"),
                format!(
                    "expected a coverage cell 2R = 2·h·tan θ = {} m that fits the world ({} × {} m) at least {} times ({} per woa UAV), found {} cell(s): lower the altitude (Table 1: 150 m) or the detector's half angle",
                    sortie_engine::scenario::rounded(cell),
                    sortie_engine::scenario::number(width),
                    sortie_engine::scenario::number(height),
                    needed,
                    2,
                    sortie_engine::scenario::limits::count(cells)
                ),
            );
            return;
        }
        if issues.within_limit(&format!("{path}.altitude"), "search cells (world area / (2R)²)", cells, MAX_CELLS) {
            // Every woa UAV keeps its own map of the area: the maps' cells summed over the
            // fleet, against the planner-grid limit field_dstar's grids share.
            let limit = issues.limits().grid_cells;
            issues.within_limit(&path, "map cells (search cells × woa UAVs)", cells * fleet.len() as f64, limit);
        }
    }

    fn attach(params: &WoaParams, uav: &mut EntityWorldMut) {
        uav.insert((WoaPlanner { params: params.clone() }, PoseOverride::default(), Radio::default(), CostMapChanges::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.bake(draw_woa_target).plan(plan_woa).init_resource::<WoaSearch>();
    }
}
