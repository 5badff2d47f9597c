//! The ECS wrapper of `cachho`: one cooperative bake of every `cachho` UAV before tick 0
//! (paper 001 §2.4), then each UAV flies its waypoint polyline, all passing waypoint j at the
//! same time (§3: "take off simultaneously … arrive simultaneously"; speeds constant per
//! segment). The common segment time is set by the longest segment flown at the slowest
//! `speed_max` of the fleet.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Budget, Issues, Scenario, number};

use super::core::{CooperativeProblem, cooperative_search};
use super::params::CachhoParams;
use crate::comms::{PathLoss, Radio};
use crate::planner_channels::{STAGES, StagePaths};
use crate::planners::{FleetMember, Planner, PlannerBuilder, PlannerConfig, require_same_params};
use sortie_engine::replay::Channel;
use crate::regions::{Region, shortest_path};

const NAME: &str = "cachho";

/// A UAV flown by `cachho`: its parameters and, once baked, its polyline and timing.
#[derive(Component, Debug, Clone)]
pub struct CachhoPlanner {
    pub params: CachhoParams,
    pub path: Vec<DVec2>,
    /// Seconds per segment (the same for the whole fleet).
    pub segment_s: f64,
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
    let problem = CooperativeProblem {
        starts: fleet.iter().map(|f| f.1.0.position).collect(),
        goals: fleet.iter().map(|f| f.2.position).collect(),
        keep_out: shapes.iter().map(|o| Region::from_shape(&o.shape, params.obstacle_margin + radius)).collect(),
        blockers: shapes.iter().map(|o| Region::from_shape(&o.shape, 0.0)).collect(),
        bounds: (bounds.min, bounds.max),
        params: params.clone(),
        radio: PathLoss::new(params.comm),
    };
    let mut streams: Vec<RandomStream> = fleet.iter().map(|f| RandomStream::for_uav(seed.0, f.0.id, NAME)).collect();
    let outcome = match cooperative_search(&problem, params.optimizer, &mut streams) {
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
    for (k, (uav, _, _, _, mut planner, mut plan, mut stages)) in fleet.into_iter().enumerate() {
        let (path, b) = (&outcome.paths[k], outcome.breakdowns[k]);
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
                detail: format!("{:?}: F_obj {objective:.3}, own {:.2} km, {} violations", params.optimizer, b.length_m / 1000.0, b.turn + b.separation + b.risk + b.communication),
            },
        );
        plan.replace(path.clone());
        stages.stages = vec![("waypoints".into(), path.clone())];
        stages.revision += 1;
        planner.path = path.clone();
        planner.segment_s = segment_s;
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
        let segments = planner.path.len() - 1;
        let s = planner.elapsed_s / planner.segment_s;
        let j = (s.floor() as usize).min(segments - 1);
        let fraction = (s - j as f64).min(1.0);
        let (a, b) = (planner.path[j], planner.path[j + 1]);
        let d = b - a;
        let heading = if d.length() > 0.0 { libm::atan2(d.y, d.x) } else { 0.0 };
        *cmd = ControlCommand { speed_mps: d.length() / planner.segment_s, turn_rate_radps: 0.0 };
        pinned.0 = Some(Pose { position: a + d * fraction, heading_rad: heading });
    }
}

/// The figures `bake_cachho` reports (`pm.*`).
const FIGURES: [MetricDecl; 12] = [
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
        let planner = CachhoPlanner { params: params.clone(), path: Vec::new(), segment_s: 1.0, elapsed_s: 0.0 };
        uav.insert((planner, PoseOverride::default(), Radio::default(), StagePaths::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.bake(bake_cachho).plan(follow_waypoints);
    }
}
