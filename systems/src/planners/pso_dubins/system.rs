//! The ECS wrapper of `pso_dubins`: bake before tick 0, then fly the baked curve.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::PlannerMetrics;
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Issues, Scenario, UavSpec};

use super::PsoDubinsParams;
use super::core::{Baked, PENALTY, bake};
use super::rrt::length;
use super::track::Track;
use crate::physics::PhysicsWorld;
use crate::planners::{Planner, PlannerConfig, PlannerSystems, check_cruise_speed};
use crate::kinematics::wrap_angle;
use crate::space::{Clearance, InflatedObstacles};

/// Marks a UAV flown by `pso_dubins`: its parameters, and once baked, the curve and the arc
/// length flown so far.
#[derive(Component, Debug, Clone)]
pub struct PsoDubinsPlanner {
    pub params: PsoDubinsParams,
    pub track: Option<Track>,
    pub travelled: f64,
}

/// Bake phase: plan every `pso_dubins` UAV's path. A UAV whose bake fails gets a
/// `plan_status` event and a planner fault, which stops the run with a non-zero exit.
pub fn bake_pso_dubins(
    seed: Res<RunSeed>,
    bounds: Res<WorldBounds>,
    physics: Res<PhysicsWorld>,
    mut log: ResMut<EventLog>,
    mut metrics: ResMut<PlannerMetrics>,
    mut fault: ResMut<Fault>,
    mut q: Query<(&Uav, &StartPose, &Goal, &Limits, &mut PsoDubinsPlanner, &mut PlannedPath, &mut StagePaths)>,
) {
    let mut fleet: Vec<_> = q.iter_mut().collect();
    fleet.sort_by_key(|(u, ..)| u.id);
    for (uav, start, goal, limits, planner, plan, stages) in fleet {
        let params = planner.params.clone();
        let speed = params.cruise_speed.clamp(limits.0.speed_min, limits.0.speed_max);
        let r_min = limits.min_turn_radius_at(speed);
        let r = uav.radius;
        // The paper plans offline on a known map: the bake reads the world's obstacles,
        // inflated by d_min + body radius, inside the bounds shrunk by the body radius.
        let space = InflatedObstacles {
            obstacles: physics.obstacles(),
            margin: params.safety_distance + r,
            lo: bounds.min + DVec2::splat(r),
            hi: bounds.max - DVec2::splat(r),
        };
        let (from, to) = (start.0, Pose { position: goal.position, heading_rad: goal.heading_rad });
        let mut rng = RandomStream::for_uav(seed.0, uav.id, "pso_dubins");
        match bake(&space, from, to, r_min, &params, &mut rng) {
            Err(e) => {
                let status = format!("failed_{}", e.stage);
                log.push(
                    0,
                    uav.id,
                    EventKind::PlanStatus { planner: "pso_dubins".into(), status, detail: e.detail.clone() },
                );
                fault.raise(FaultKind::Planner {
                    uav_id: uav.id,
                    planner: "pso_dubins",
                    message: format!("{}: {}", e.stage, e.detail),
                });
            }
            Ok(baked) => {
                let figures = bake_figures(&baked, &space, (from, to), r_min, uav.radius);
                for (name, value) in figures {
                    metrics.set(uav.id, name, value);
                }
                log.push(
                    0,
                    uav.id,
                    EventKind::PlanStatus {
                        planner: "pso_dubins".into(),
                        status: "found".into(),
                        detail: format!("{:?}: length {:.1} m", params.method, baked.track.length()),
                    },
                );
                if !baked.convergence.is_empty() {
                    // Iterations whose best particle is still infeasible have no length.
                    let curve = baked.convergence.iter().map(|v| (*v < PENALTY).then_some(*v)).collect();
                    metrics.set_curve(uav.id, "pso_best_length", curve);
                }
                let (mut planner, mut plan, mut stages) = (planner, plan, stages);
                plan.replace(baked.flown_preview.clone());
                stages.stages = vec![
                    ("rrt".into(), baked.rrt),
                    ("pruned".into(), baked.pruned),
                    ("final".into(), baked.flown_preview),
                ];
                stages.revision += 1;
                planner.track = Some(baked.track);
            }
        }
    }
}

/// The bake's figures (`pm.*`): waypoints and length per stage, the path's clearance from
/// the body on 2 m samples, curvature against 1/r_min, heading jumps between 1 m samples,
/// PSO evaluations, and how far the curve's ends are from the start and goal poses.
fn bake_figures(
    b: &Baked,
    space: &impl Clearance,
    (from, to): (Pose, Pose),
    r_min: f64,
    body_radius: f64,
) -> [(&'static str, f64); BAKE_FIGURES.len()] {
    let (kappa, jump) = b.track.shape_figures(1.0);
    let samples = b.track.sample(2.0);
    let clearance = samples.iter().map(|s| space.clearance(s.position) - body_radius).fold(f64::INFINITY, f64::min);
    let (first, last) = (b.track.pose_at(0.0), b.track.pose_at(b.track.length()));
    let pose_error =
        |q: Pose, want: Pose| (q.position.distance(want.position), wrap_angle(q.heading_rad - want.heading_rad).abs());
    let (start_d, start_h) = pose_error(first, from);
    let (end_d, end_h) = pose_error(last, to);
    let values = [
        b.rrt.len() as f64,
        length(&b.rrt),
        b.pruned.len() as f64,
        length(&b.pruned),
        b.track.length(),
        clearance,
        kappa,
        1.0 / r_min,
        jump,
        b.evaluations as f64,
        start_d,
        start_h,
        end_d,
        end_h,
    ];
    std::array::from_fn(|i| (BAKE_FIGURES[i], values[i]))
}

/// The bake's figures, in the order `bake_figures` computes them.
const BAKE_FIGURES: [&str; 14] = [
    "rrt_waypoints",
    "rrt_length",
    "pruned_waypoints",
    "pruned_length",
    "final_length",
    "path_min_clearance",
    "max_curvature",
    "curvature_limit",
    "max_heading_jump",
    "pso_evaluations",
    "start_position_error",
    "start_heading_error",
    "end_position_error",
    "end_heading_error",
];

/// Plan phase: advance v·dt along the baked curve and take the pose there, with the turn rate
/// of the curve at that point (±v/R on arcs, 0 on straights).
pub fn follow_baked_track(
    clock: Res<SimClock>,
    mut q: Query<(&mut PsoDubinsPlanner, &Limits, &FlightStatus, &mut ControlCommand, &mut PoseOverride)>,
) {
    let dt = clock.dt_s();
    for (mut planner, limits, status, mut cmd, mut pinned) in &mut q {
        if *status != FlightStatus::Flying {
            continue;
        }
        let speed = planner.params.cruise_speed.clamp(limits.0.speed_min, limits.0.speed_max);
        let Some(track) = planner.track.as_ref() else { continue };
        let s = (planner.travelled + speed * dt).min(track.length());
        let q = track.pose_at(s);
        *cmd = ControlCommand { speed_mps: speed, turn_rate_radps: track.curvature_at(s) * speed };
        pinned.0 = Some(q);
        planner.travelled = s;
    }
}

/// The `pso_dubins` planner in the registry.
pub struct PsoDubins;

impl Planner for PsoDubins {
    const NAME: &'static str = "pso_dubins";
    const METRICS: &'static [&'static str] = &BAKE_FIGURES;
    type Params = PsoDubinsParams;

    fn validate(params: &PsoDubinsParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    fn validate_uav(
        params: &PsoDubinsParams,
        _scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        check_cruise_speed(&format!("{path}.planner.PsoDubins.cruise_speed"), params.cruise_speed, uav, issues);
    }

    fn attach(params: &PsoDubinsParams, uav: &mut EntityWorldMut) {
        let planner = PsoDubinsPlanner { params: params.clone(), track: None, travelled: 0.0 };
        uav.insert((planner, PoseOverride::default()));
    }

    fn build(systems: &mut PlannerSystems) {
        systems.bake(bake_pso_dubins).plan(follow_baked_track);
    }
}
