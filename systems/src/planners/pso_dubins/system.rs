//! The ECS wrapper of `pso_dubins`: bake before tick 0, then fly the baked curve.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Budget, Issues, Scenario, UavSpec};

use super::params::{Flight, MAX_LOOKAHEAD};
use super::PsoDubinsParams;
use super::core::{Baked, PENALTY, bake};
use super::rrt::length;
use super::track::Track;
use crate::physics::PhysicsWorld;
use crate::planner_channels::{STAGES, StagePaths};
use crate::planners::{Planner, PlannerBuilder, PlannerConfig, check_cruise_speed};
use sortie_engine::replay::Channel;
use crate::kinematics::{pure_pursuit_turn_rate, wrap_angle};
use crate::space::{Clearance, FreeSpace, InflatedObstacles};

/// Marks a UAV flown by `pso_dubins`: its parameters, and once baked, the curve and the arc
/// length flown so far.
#[derive(Component, Debug, Clone)]
pub struct PsoDubinsPlanner {
    pub params: PsoDubinsParams,
    pub track: Option<Track>,
    /// Arc length reached on the curve: placed, v·Δt a tick; tracked, the projection of the
    /// UAV's position (searched forward from the last).
    pub travelled: f64,
    pub flown: FlownFigures,
}

/// What the flight did against the baked curve and eq. (3)'s limits, from the flown poses.
#[derive(Debug, Clone, Default)]
pub struct FlownFigures {
    error_sum: f64,
    error_max: f64,
    samples: u64,
    last_turn_rate: f64,
    max_turn_rate: f64,
    max_turn_accel: f64,
    max_curvature: f64,
}

impl FlownFigures {
    /// One flown tick: the turn rate and speed flown, and the distance from the curve (while
    /// the curve is not yet done).
    fn observe(&mut self, turn_rate: f64, speed: f64, dt: f64, tracking_error: Option<f64>) {
        self.max_turn_rate = self.max_turn_rate.max(turn_rate.abs());
        self.max_turn_accel = self.max_turn_accel.max((turn_rate - self.last_turn_rate).abs() / dt);
        if speed > 0.0 {
            self.max_curvature = self.max_curvature.max(turn_rate.abs() / speed);
        }
        self.last_turn_rate = turn_rate;
        if let Some(e) = tracking_error {
            self.error_sum += e;
            self.error_max = self.error_max.max(e);
            self.samples += 1;
        }
    }

    /// The flight's figures, by name.
    fn values(&self) -> [(&'static str, f64); 5] {
        let mean = if self.samples > 0 { self.error_sum / self.samples as f64 } else { 0.0 };
        [
            ("tracking_error_max", self.error_max),
            ("tracking_error_mean", mean),
            ("flown_max_turn_rate", self.max_turn_rate),
            ("flown_max_turn_accel", self.max_turn_accel),
            ("flown_max_curvature", self.max_curvature),
        ]
    }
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
        let space = InflatedObstacles::new(
            physics.obstacles(),
            params.safety_distance + r,
            bounds.min + DVec2::splat(r),
            bounds.max - DVec2::splat(r),
        );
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
                let flaws = plan_flaws(&baked, &space, figures, r_min);
                for (name, value) in figures {
                    metrics.set(uav.id, name, value);
                }
                metrics.set(uav.id, "plan_feasible", f64::from(u8::from(flaws.is_empty())));
                let (status, detail) = if flaws.is_empty() {
                    ("found", format!("{:?}: length {:.1} m", params.method, baked.track.length()))
                } else {
                    ("infeasible", format!("{:?}: length {:.1} m, flown although it {}", params.method, baked.track.length(), flaws.join("; ")))
                };
                log.push(0, uav.id, EventKind::PlanStatus { planner: "pso_dubins".into(), status: status.into(), detail });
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
) -> [(&'static str, f64); 14] {
    let (kappa, jump) = b.track.shape_figures(1.0);
    let samples = b.track.sample(2.0);
    let clearance = samples.iter().map(|s| space.clearance(s.position) - body_radius).fold(f64::INFINITY, f64::min);
    let (first, last) = (b.track.pose_at(0.0), b.track.pose_at(b.track.length()));
    let pose_error =
        |q: Pose, want: Pose| (q.position.distance(want.position), wrap_angle(q.heading_rad - want.heading_rad).abs());
    let (start_d, start_h) = pose_error(first, from);
    let (end_d, end_h) = pose_error(last, to);
    [
        ("rrt_waypoints", b.rrt.len() as f64),
        ("rrt_length", length(&b.rrt)),
        ("pruned_waypoints", b.pruned.len() as f64),
        ("pruned_length", length(&b.pruned)),
        ("final_length", b.track.length()),
        ("path_min_clearance", clearance),
        ("max_curvature", kappa),
        ("curvature_limit", 1.0 / r_min),
        ("max_heading_jump", jump),
        ("pso_evaluations", b.evaluations as f64),
        ("start_position_error", start_d),
        ("start_heading_error", start_h),
        ("end_position_error", end_d),
        ("end_heading_error", end_h),
    ]
}

/// What makes a baked path one the UAV cannot fly as planned, by the planner's own checks:
/// a 2 m sample outside the world's bounds shrunk by the body radius (leaving them is a
/// crash), a sample inside an obstacle's body clearance, or curvature above 1/r_min (the
/// tracker cuts or overshoots such turns: the paper's B-spline and polyline baselines, whose
/// flights can end out of bounds). Empty: feasible. The baselines are flown as the paper
/// flies them; the `infeasible` status and `plan_feasible` say so.
fn plan_flaws(b: &Baked, space: &InflatedObstacles, figures: [(&'static str, f64); 14], r_min: f64) -> Vec<String> {
    let figure = |name: &str| figures.iter().find(|f| f.0 == name).map_or(f64::NAN, |f| f.1);
    let mut flaws = Vec::new();
    let (lo, hi) = space.bounds();
    if let Some(out) = b.track.sample(2.0).iter().map(|s| s.position).find(|p| p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y) {
        flaws.push(format!("leaves the world's bounds (less the body radius) at ({:.1}, {:.1})", out.x, out.y));
    }
    let clearance = figure("path_min_clearance");
    if clearance < 0.0 {
        flaws.push(format!("comes within the body radius of an obstacle (clearance {clearance:.2} m)"));
    }
    let kappa = figure("max_curvature");
    if kappa > (1.0 / r_min) * (1.0 + 1e-6) {
        flaws.push(format!("turns at curvature {kappa:.4} /m, above the UAV's 1/r_min = {:.4} /m", 1.0 / r_min));
    }
    flaws
}

/// The tracker's look-ahead for the UAV's limits at `speed`.
fn lookahead(params: &PsoDubinsParams, limits: &Limits, speed: f64, dt: f64) -> f64 {
    params.lookahead_at(speed, limits.turn_rate_max_at(speed), limits.0.turn_accel_max, dt)
}

/// The planner's figures: the bake's (`bake_figures`), then the flight's
/// (`FlownFigures::values`).
const ALL_FIGURES: [MetricDecl; 20] = [
    MetricDecl::new("plan_feasible", "", "1 when the baked path passes the planner's own checks: inside the world, clear of obstacles, curvature within 1/r_min").higher().min(),
    MetricDecl::new("rrt_waypoints", "", "waypoints of the RRT path"),
    MetricDecl::new("rrt_length", "m", "length of the RRT path").lower(),
    MetricDecl::new("pruned_waypoints", "", "waypoints after pruning"),
    MetricDecl::new("pruned_length", "m", "length of the pruned path").lower(),
    MetricDecl::new("final_length", "m", "length of the final Dubins + PSO curve").lower(),
    MetricDecl::new("path_min_clearance", "m", "least clearance of the curve from the body (2 m samples)").higher().min(),
    MetricDecl::new("max_curvature", "1/m", "largest curvature of the curve (1 m samples)").lower().max(),
    MetricDecl::new("curvature_limit", "1/m", "the curvature limit 1/r_min"),
    MetricDecl::new("max_heading_jump", "rad", "largest heading change between 1 m samples").lower().max(),
    MetricDecl::new("pso_evaluations", "", "PSO objective evaluations"),
    MetricDecl::new("start_position_error", "m", "distance from the curve's start to the start pose").lower().max(),
    MetricDecl::new("start_heading_error", "rad", "heading error at the curve's start").lower().max(),
    MetricDecl::new("end_position_error", "m", "distance from the curve's end to the goal pose").lower().max(),
    MetricDecl::new("end_heading_error", "rad", "heading error at the curve's end").lower().max(),
    MetricDecl::new("tracking_error_max", "m", "largest distance flown from the curve").lower().max().flight(),
    MetricDecl::new("tracking_error_mean", "m", "mean distance flown from the curve").lower().flight(),
    MetricDecl::new("flown_max_turn_rate", "rad/s", "largest flown turn rate").lower().max().flight(),
    MetricDecl::new("flown_max_turn_accel", "rad/s²", "largest flown change of turn rate").lower().max().flight(),
    MetricDecl::new("flown_max_curvature", "1/m", "largest flown curvature").lower().max().flight(),
];

/// Plan phase. Placed: advance v·dt along the baked curve and take the pose there, with the
/// curve's turn rate (±v/R on arcs, 0 on straights). Tracked: command pure pursuit of the
/// point one look-ahead past the UAV's projection; the control phase applies the limits.
pub fn follow_baked_track(
    clock: Res<SimClock>,
    mut q: Query<(&mut PsoDubinsPlanner, &Pose, &Limits, &FlightStatus, &mut ControlCommand, &mut PoseOverride)>,
) {
    let dt = clock.dt_s();
    for (mut planner, pose, limits, status, mut cmd, mut pinned) in &mut q {
        if *status != FlightStatus::Flying {
            continue;
        }
        let speed = planner.params.cruise_speed.clamp(limits.0.speed_min, limits.0.speed_max);
        let Some(track) = planner.track.as_ref() else { continue };
        match planner.params.flight {
            Flight::Placed => {
                let s = (planner.travelled + speed * dt).min(track.length());
                let q = track.pose_at(s);
                *cmd = ControlCommand { speed_mps: speed, turn_rate_radps: track.curvature_at(s) * speed };
                pinned.0 = Some(q);
                planner.travelled = s;
            }
            Flight::Tracked => {
                let lookahead = lookahead(&planner.params, limits, speed, dt);
                let target = track.point_ahead(planner.travelled, lookahead);
                *cmd = ControlCommand { speed_mps: speed, turn_rate_radps: pure_pursuit_turn_rate(*pose, target, speed) };
            }
        }
    }
}

/// Measure phase: the flown turn rate (heading change over Δt), its change per second, the
/// flown curvature, and the distance from the curve (tracked: at the new projection).
#[allow(clippy::type_complexity)]
pub fn measure_flown_track(
    clock: Res<SimClock>,
    mut metrics: ResMut<PlannerMetrics>,
    mut q: Query<(&Uav, &mut PsoDubinsPlanner, &Pose, &PreviousPose, &Control, &Limits, &FlightStatus)>,
) {
    let dt = clock.dt_s();
    for (uav, mut planner, pose, prev, control, limits, status) in &mut q {
        if *status == FlightStatus::Crashed || prev.0.position == pose.position {
            continue;
        }
        let planner = &mut *planner;
        let Some(track) = planner.track.as_ref() else { continue };
        let on_curve = planner.travelled < track.length();
        let error = match planner.params.flight {
            Flight::Placed => track.pose_at(planner.travelled).position.distance(pose.position),
            Flight::Tracked => {
                // Four ticks of flight and 5 m past the last projection: the projection moves
                // about v·Δt a tick (more where the UAV cuts a corner; it then catches up).
                let speed = planner.params.cruise_speed.clamp(limits.0.speed_min, limits.0.speed_max);
                let window = (4.0 * speed * dt + 5.0).min(MAX_LOOKAHEAD);
                let (s, d) = track.project(pose.position, planner.travelled, window);
                planner.travelled = s;
                d
            }
        };
        let turn_rate = wrap_angle(pose.heading_rad - prev.0.heading_rad) / dt;
        planner.flown.observe(turn_rate, control.speed_mps, dt, on_curve.then_some(error));
        for (name, value) in planner.flown.values() {
            metrics.set(uav.id, name, value);
        }
    }
}

/// The `pso_dubins` planner in the registry.
pub struct PsoDubins;

impl Planner for PsoDubins {
    const NAME: &'static str = "pso_dubins";
    const METRICS: &'static [MetricDecl] = &ALL_FIGURES;
    const BUDGETS: &'static [Budget] = &[super::params::RRT_SAMPLES];
    const CHANNELS: &'static [Channel] = &[STAGES];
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
        let planner = PsoDubinsPlanner {
            params: params.clone(),
            track: None,
            travelled: 0.0,
            flown: FlownFigures::default(),
        };
        uav.insert((planner, PoseOverride::default(), StagePaths::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.bake(bake_pso_dubins).plan(follow_baked_track).measure(measure_flown_track);
    }
}
