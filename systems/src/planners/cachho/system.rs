//! The ECS wrapper of `cachho`: one cooperative bake of every `cachho` UAV before tick 0
//! (paper 001 §2.4), then each UAV flies its waypoint polyline, all passing waypoint j at the
//! same time (§3: "take off simultaneously … arrive simultaneously"; speeds constant per
//! segment). The common segment time is set by the longest segment flown at the slowest
//! `speed_max` of the fleet.
//!
//! Before a plan is flown, the feasibility gate ([`gate_plan`]): a plan entering a keep-out
//! region (a no-fly zone grown by the margin and the UAV's radius) is replaced by the
//! shortest path clear of them all, flown at constant speed so it arrives with the swarm (or
//! at `speed_max`, later, if it must); with no clear path the planner faults. A `PlanStatus`
//! event and the `plan_gate` metric say which.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Budget, Issues, Scenario, number};

use super::core::{CooperativeProblem, PlanGate, gate_plan, search};
use super::params::CachhoParams;
use crate::comms::Radio;
use crate::planner_channels::{STAGES, StagePaths};
use crate::planners::{FleetMember, Planner, PlannerBuilder, PlannerConfig, require_same_params};
use sortie_engine::replay::Channel;
use crate::regions::{Region, shortest_path};

const NAME: &str = "cachho";
/// The joint search's random stream (the per-UAV search draws from `uav/<id>/cachho`).
const JOINT_STREAM: &str = "cachho/joint";

/// A UAV flown by `cachho`: its parameters and, once baked, its polyline and timing.
#[derive(Component, Debug, Clone)]
pub struct CachhoPlanner {
    pub params: CachhoParams,
    pub path: Vec<DVec2>,
    /// When the UAV passes each waypoint of `path`, s from take-off (searched plans: every UAV
    /// passes waypoint j together).
    pub times: Vec<f64>,
    pub elapsed_s: f64,
}

/// Bake phase: the cooperative search for every `cachho` UAV at once.
pub fn bake_cachho(
    seed: Res<RunSeed>,
    bounds: Res<WorldBounds>,
    obstacles: Query<&Obstacle>,
    mut log: ResMut<EventLog>,
    mut metrics: ResMut<PlannerMetrics>,
    mut fault: ResMut<Fault>,
    mut q: Query<(&Uav, &StartPose, &Goal, &Limits, &mut CachhoPlanner, &mut PlannedPath, &mut StagePaths)>,
) {
    let mut fleet: Vec<_> = q.iter_mut().collect();
    if fleet.is_empty() {
        return;
    }
    fleet.sort_by_key(|(u, ..)| u.id);
    let params = fleet[0].4.params.clone();
    let radius = fleet.iter().map(|f| f.0.radius).fold(0.0, f64::max);
    let mut shapes: Vec<&Obstacle> = obstacles.iter().collect();
    shapes.sort_by_key(|o| o.id);
    let keep_out: Vec<Region> = shapes.iter().map(|o| Region::from_shape(&o.shape, params.obstacle_margin + radius)).collect();
    let blockers: Vec<Region> = shapes.iter().map(|o| Region::from_shape(&o.shape, 0.0)).collect();
    let problem = CooperativeProblem::new(
        fleet.iter().map(|f| f.1.0.position).collect(),
        fleet.iter().map(|f| f.2.position).collect(),
        keep_out,
        blockers,
        (bounds.min, bounds.max),
        params.clone(),
    );
    let mut streams: Vec<RandomStream> = fleet.iter().map(|f| RandomStream::for_uav(seed.0, f.0.id, NAME)).collect();
    let mut joint = RandomStream::new(seed.0, JOINT_STREAM);
    let outcome = match search(&problem, params.optimiser, &mut joint, &mut streams) {
        Ok(o) => o,
        Err(status) => {
            let first = fleet[0].0.id;
            fault.raise(FaultKind::Planner { uav_id: first, planner: NAME, message: format!("the search could not start: {status:?}") });
            return;
        }
    };
    let speed = fleet.iter().map(|f| f.3.0.speed_max).fold(f64::INFINITY, f64::min);
    let longest = outcome.paths.iter().flat_map(|p| p.windows(2).map(|w| w[0].distance(w[1]))).fold(0.0, f64::max);
    let segment_s = (longest / speed.max(1e-9)).max(1e-9);
    let (objective, feasible) = (outcome.objective(), outcome.feasible());
    let curve: Vec<Option<f64>> = outcome.curve.iter().map(|v| Some(*v)).collect();
    let swarm_s = segment_s * outcome.paths.first().map_or(0, |p| p.len().saturating_sub(1)) as f64;
    for (k, (uav, _, _, limits, mut planner, mut plan, mut stages)) in fleet.into_iter().enumerate() {
        let (searched, b) = (&outcome.paths[k], outcome.breakdowns[k]);
        let (gate, flown) = gate_plan(&problem, k, searched);
        let path = &flown;
        let times = match gate {
            PlanGate::Rerouted => constant_speed_times(path, swarm_s, limits.0.speed_max),
            _ => (0..path.len()).map(|j| j as f64 * segment_s).collect(),
        };
        report_gate(&mut log, &mut fault, uav.id, gate, searched, path, &times);
        metrics.set(uav.id, "plan_gate", gate.code());
        metrics.set(uav.id, "flown_length_km", polyline_length(path) / 1000.0);
        let bound = shortest_path(problem.starts[k], problem.goals[k], &problem.keep_out, problem.bounds).map(|(l, _)| l);
        let figures = [
            ("objective", b.objective),
            ("swarm_objective", objective),
            ("completed", f64::from(u8::from(feasible))),
            ("path_length_km", b.length_m / 1000.0),
            ("turn_violations", f64::from(b.turn)),
            ("separation_violations", f64::from(b.separation)),
            ("risk_violations", f64::from(b.risk)),
            ("comm_violations", f64::from(b.communication)),
            ("lower_bound_km", bound.map_or(f64::NAN, |l| l / 1000.0)),
            ("optimality_gap", bound.map_or(f64::NAN, |l| b.length_m / l - 1.0)),
            ("straight_km", problem.starts[k].distance(problem.goals[k]) / 1000.0),
            ("evaluations", outcome.evaluations as f64),
        ];
        for (name, value) in figures {
            metrics.set(uav.id, name, value);
        }
        metrics.set_curve(uav.id, "swarm_objective", curve.clone());
        let status = if feasible { "found" } else { "infeasible" };
        log.push(
            0,
            uav.id,
            EventKind::PlanStatus {
                planner: NAME.into(),
                status: status.into(),
                detail: format!("{:?}: F_obj {objective:.3}, own {:.2} km, {} violations", params.optimiser, b.length_m / 1000.0, b.turn + b.separation + b.risk + b.communication),
            },
        );
        plan.replace(path.clone());
        stages.stages = vec![("waypoints".into(), path.clone())];
        stages.revision += 1;
        planner.path = path.clone();
        planner.times = times;
    }
}

fn polyline_length(path: &[DVec2]) -> f64 {
    path.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Waypoint times along `path` at one speed: its length over `swarm_s` (arriving with the
/// swarm), or `speed_max` if that is slower.
fn constant_speed_times(path: &[DVec2], swarm_s: f64, speed_max: f64) -> Vec<f64> {
    let speed = (polyline_length(path) / swarm_s.max(1e-9)).min(speed_max).max(1e-9);
    let mut t = 0.0;
    let mut times = vec![0.0];
    times.extend(path.windows(2).map(|w| {
        t += w[0].distance(w[1]) / speed;
        t
    }));
    times
}

/// The gate's verdict as an event (rerouted: how much longer, and when it arrives) or, with
/// no clear path, a planner fault.
fn report_gate(log: &mut EventLog, fault: &mut Fault, uav_id: u32, gate: PlanGate, searched: &[DVec2], flown: &[DVec2], times: &[f64]) {
    match gate {
        PlanGate::Clear => {}
        PlanGate::Rerouted => log.push(
            0,
            uav_id,
            EventKind::PlanStatus {
                planner: NAME.into(),
                status: "rerouted".into(),
                detail: format!(
                    "the searched plan enters a no-fly zone (with margin): flying the shortest clear path instead, {:.2} km (searched {:.2} km), arriving at {:.0} s",
                    polyline_length(flown) / 1000.0,
                    polyline_length(searched) / 1000.0,
                    times.last().copied().unwrap_or(0.0)
                ),
            },
        ),
        PlanGate::NoClearPath => fault.raise(FaultKind::Planner {
            uav_id,
            planner: NAME,
            message: "the searched plan enters a no-fly zone (with margin) and no path from start to goal stays clear of them".into(),
        }),
    }
}

/// Plan phase: the pose `elapsed` seconds along the polyline, each segment taking
/// `segment_s`.
pub fn follow_waypoints(clock: Res<SimClock>, mut q: Query<(&mut CachhoPlanner, &FlightStatus, &mut ControlCommand, &mut PoseOverride)>) {
    let dt = clock.dt_s();
    for (mut planner, status, mut cmd, mut pinned) in &mut q {
        if *status != FlightStatus::Flying || planner.path.len() < 2 {
            continue;
        }
        planner.elapsed_s += dt;
        let t = planner.elapsed_s;
        let segments = planner.path.len() - 1;
        // The segment under way: the last one whose start time has passed.
        let j = planner.times[1..segments].partition_point(|&start| start <= t);
        let (t0, t1) = (planner.times[j], planner.times[j + 1]);
        let span = (t1 - t0).max(1e-9);
        let fraction = ((t - t0) / span).clamp(0.0, 1.0);
        let (a, b) = (planner.path[j], planner.path[j + 1]);
        let d = b - a;
        let heading = if d.length() > 0.0 { libm::atan2(d.y, d.x) } else { 0.0 };
        *cmd = ControlCommand { speed_mps: d.length() / span, turn_rate_radps: 0.0 };
        pinned.0 = Some(Pose { position: a + d * fraction, heading_rad: heading });
    }
}

/// The figures `bake_cachho` reports (`pm.*`).
const FIGURES: [MetricDecl; 14] = [
    MetricDecl::new("objective", "", "this UAV's share of the objective, eq. (20)").lower(),
    MetricDecl::new("swarm_objective", "", "the swarm's objective, eq. (20)").lower(),
    MetricDecl::new("completed", "", "1 when the swarm's plan meets every constraint").higher().min(),
    MetricDecl::new("path_length_km", "km", "length of the planned path").lower(),
    MetricDecl::new("turn_violations", "", "waypoints turning more than the limit").lower().sum(),
    MetricDecl::new("separation_violations", "", "pairs of samples closer than the separation").lower().sum(),
    MetricDecl::new("risk_violations", "", "samples inside a no-fly or risk zone").lower().sum(),
    MetricDecl::new("comm_violations", "", "samples out of radio range of the swarm").lower().sum(),
    MetricDecl::new("lower_bound_km", "km", "shortest obstacle-avoiding path, a bound on the length (absent: none)"),
    MetricDecl::new("optimality_gap", "", "planned length over the lower bound, minus 1").lower(),
    MetricDecl::new("straight_km", "km", "start-to-goal distance"),
    MetricDecl::new("evaluations", "", "objective evaluations of the search"),
    MetricDecl::new("plan_gate", "", "the feasibility gate: 0 flown as searched, 1 rerouted round a no-fly zone, 2 no clear path (fault)").lower().max(),
    MetricDecl::new("flown_length_km", "km", "length of the path flown (the searched one unless rerouted)").lower(),
];

/// The cooperative search's real work ([`CachhoParams::search_work`]): the sizes that
/// multiply (UAVs, population, iterations, waypoints, division and risk points, obstacles).
pub const SEARCH_WORK: Budget = Budget {
    name: "cachho.search_work",
    unit: "search work units (~3 ns each: UAVs × optimiser evaluations × waypoints × (risk_points × obstacles + division_points × UAVs × 2 obstacles); lower population, iterations, waypoints, division_points or risk_points)",
    limit: 20_000_000_000,
    doc: "work of the cooperative search, about a minute at the limit (the paper's 5 UAVs × 50 × 500 is 5·10⁸ units, 1.7 s)",
};

/// The `cachho` planner in the registry.
pub struct Cachho;

impl Planner for Cachho {
    const NAME: &'static str = NAME;
    const METRICS: &'static [MetricDecl] = &FIGURES;
    const CHANNELS: &'static [Channel] = &[STAGES];
    const BUDGETS: &'static [Budget] = &[SEARCH_WORK];
    type Params = CachhoParams;

    fn validate(params: &CachhoParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    /// One cooperative search plans every `cachho` UAV: the same parameters, at most
    /// [`MAX_UAVS`](super::core::MAX_UAVS) of them, and the search's work within its budget.
    fn validate_fleet(fleet: &[FleetMember<CachhoParams>], scenario: &Scenario<PlannerConfig>, issues: &mut Issues) {
        require_same_params(fleet, "Cachho", "one cooperative search plans them all", issues);
        let first = &fleet[0];
        let diagonal = scenario.world.diagonal();
        for (name, v, why) in [
            ("separation_min", first.params.separation_min, "no two UAVs in it can be farther apart"),
            ("obstacle_margin", first.params.obstacle_margin, "every point of the world would be inside it"),
        ] {
            if v.is_finite() && diagonal.is_finite() && v >= diagonal {
                issues.push(
                    format!("{}.planner.Cachho.{name}", first.path()),
                    format!("expected less than the world's diagonal {} m ({why}), found {} m", sortie_engine::scenario::rounded(diagonal), number(v)),
                );
            }
        }
        if fleet.len() > super::core::MAX_UAVS {
            issues.push(
                format!("{}.planner", fleet[super::core::MAX_UAVS].path()),
                format!("expected at most {} cachho UAVs (one cooperative search), found {}", super::core::MAX_UAVS, fleet.len()),
            );
        }
        let obstacles = scenario.obstacles.len() as f64 + scenario.random_obstacles.as_ref().map_or(0.0, |r| f64::from(r.count));
        let work = first.params.search_work(fleet.len() as f64, obstacles);
        issues.within_budget(&format!("{}.planner.Cachho", first.path()), &SEARCH_WORK, work);
    }

    fn attach(params: &CachhoParams, uav: &mut EntityWorldMut) {
        let planner = CachhoPlanner { params: params.clone(), path: Vec::new(), times: Vec::new(), elapsed_s: 0.0 };
        uav.insert((planner, PoseOverride::default(), Radio::default(), StagePaths::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.bake(bake_cachho).plan(follow_waypoints);
    }
}
