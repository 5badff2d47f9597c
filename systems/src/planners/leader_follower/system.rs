//! The ECS wrapper of `leader_follower`: every tick it takes in what the UAV's `RangeDisc`
//! reports (a circle obstacle is a threat; its radius is its purview R{l,m,s}), and plans a
//! new waypoint only at planning events: when the UAV has flown the chosen t, or when a
//! newly detected threat makes the rest of the arc inadmissible (§II.C). Between events ω
//! is constant and the engine's dynamics fly the arc. The measure phase keeps the peak of
//! eq. (4)'s risk at the flown positions, over every threat of the scenario at its true
//! position.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::geometry::ObstacleShape;
use sortie_engine::metrics::{MetricDecl, FlightMetrics, PlannerMetrics, PlanningWallTime};
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Budget, Issues, ObstacleSpec, Scenario, SensorSpec, UavSpec};

use super::core::{Decision, Escape, Line, Setup, Situation, Smoothness};
use super::params::{LeaderFollowerParams, MAX_TIME_STEPS, Method};
use crate::kinematics::arc_end;
use crate::planners::{Planner, PlannerBuilder, PlannerConfig, check_cruise_speed};
use crate::risk::Threat;
use crate::wall_time::Stopwatch;

const NAME: &str = "leader_follower";

/// A UAV flown by `leader_follower`, with its flight's planning state.
#[derive(Component, Debug, Clone)]
pub struct LeaderFollowerPlanner {
    pub params: LeaderFollowerParams,
    flight: Option<Flight>,
}

/// One UAV's planning state.
#[derive(Debug, Clone)]
struct Flight {
    setup: Setup,
    /// Threats detected so far, by obstacle id, at their believed positions.
    known: BTreeMap<u32, Threat>,
    /// `known`'s values in id order, rebuilt when a threat is learned (what the core reads).
    threats: Vec<Threat>,
    errors: RandomStream,
    /// The decision being flown, the tick it was taken, and whether the line to the target
    /// was blocked then (b₂).
    current: Option<(Decision, u64, bool)>,
    /// M2's memory between events (used by `Greedy::Escape` only).
    escape: Escape,
    smoothness: Smoothness,
    lines: [u64; Line::ALL.len()],
    threat_replans: u64,
    peak_risk: f64,
}

/// Why a planning event happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Trigger {
    Start,
    WaypointReached,
    /// A new threat makes the rest of the arc inadmissible.
    ThreatOnArc,
    /// A new threat blocks the line to the target the decision was taken with clear (b₂).
    ThreatOnLine,
}

impl Trigger {
    fn reason(self) -> &'static str {
        match self {
            Trigger::Start => "start",
            Trigger::WaypointReached => "waypoint reached",
            Trigger::ThreatOnArc => "new threat on the arc",
            Trigger::ThreatOnLine => "new threat on the line to the target",
        }
    }
}

/// The threats of the scenario's obstacles (circles; `validate_uav` refuses others).
fn threat_of(shape: &ObstacleShape) -> Option<Threat> {
    match shape {
        ObstacleShape::Circle { center, radius } => Some(Threat { center: *center, purview: *radius }),
        _ => None,
    }
}

/// Plan phase: detections in, a decision at planning events, ω out.
#[allow(clippy::too_many_arguments)]
pub fn plan_leader_follower(
    seed: Res<RunSeed>,
    clock: Res<SimClock>,
    obstacles: Query<&Obstacle>,
    discs: Query<(&Sensor, &RangeDisc, &RangeReading)>,
    mut log: ResMut<EventLog>,
    mut metrics: ResMut<PlannerMetrics>,
    mut wall: ResMut<PlanningWallTime>,
    mut q: Query<(&Uav, &Pose, &Goal, &FlightStatus, &mut LeaderFollowerPlanner, &mut ControlCommand, &mut PlannedPath)>,
) {
    let dt = clock.dt_s();
    for (uav, pose, goal, status, mut planner, mut cmd, mut path) in &mut q {
        if *status != FlightStatus::Flying {
            continue;
        }
        let own = discs.iter().filter(|(s, ..)| s.uav_id == uav.id);
        let range = own.clone().map(|(_, d, _)| d.range_m).fold(0.0, f64::max);
        let params = planner.params.clone();
        let flight = planner.flight.get_or_insert_with(|| {
            // The flown path strays from the planned arc by at most one tick's flight (the
            // heading turns before the move, eq. 3 of paper 000).
            let flown_error = params.speed * dt;
            let setup = match params.method {
                Method::M1 => Setup::m1(&params, range, flown_error),
                Method::M2 => Setup::m2(&params, range, flown_error),
            };
            Flight {
                setup,
                known: BTreeMap::new(),
                threats: Vec::new(),
                errors: RandomStream::for_uav(seed.0, uav.id, "leader_follower/threat_error"),
                current: None,
                escape: Escape::default(),
                smoothness: Smoothness::default(),
                lines: [0; Line::ALL.len()],
                threat_replans: 0,
                peak_risk: 0.0,
            }
        });
        let learned = learn_threats(flight, &params, own.flat_map(|(_, _, r)| r.detections.iter()), &obstacles);
        let situation = Situation { pose: *pose, target: goal.position, threats: &flight.threats };
        let due = match flight.current {
            None => Some(Trigger::Start),
            Some((d, since, blocked)) => {
                let remaining = d.t - (clock.tick - since) as f64 * dt;
                if remaining <= 0.5 * dt {
                    Some(Trigger::WaypointReached)
                } else if learned && !flight.setup.still_admissible(&situation, &d, remaining) {
                    Some(Trigger::ThreatOnArc)
                } else if learned && !blocked && flight.setup.line_blocked(situation.threats, pose.position, goal.position) {
                    // Table I's line was chosen for a clear line to the target; a new threat
                    // on it changes the line (b₂), so the decision is taken again.
                    Some(Trigger::ThreatOnLine)
                } else {
                    None
                }
            }
        };
        if let Some(trigger) = due {
            let watch = Stopwatch::start();
            let (decision, conditions) = match params.method {
                Method::M1 => flight.setup.decide_m1(&situation),
                Method::M2 => flight.setup.decide_m2(&situation, &mut flight.escape),
            };
            wall.add(clock.tick, watch.elapsed());
            flight.smoothness.record(decision.omega);
            flight.lines[decision.line as usize] += 1;
            if matches!(trigger, Trigger::ThreatOnArc | Trigger::ThreatOnLine) {
                flight.threat_replans += 1;
                log.push(clock.tick, uav.id, EventKind::Replanned { planner: NAME.into(), reason: trigger.reason().into() });
            }
            if decision.line == Line::NoAdmissible {
                log.push(
                    clock.tick,
                    uav.id,
                    EventKind::PlanStatus {
                        planner: NAME.into(),
                        status: "no_admissible".into(),
                        detail: format!("no admissible (ω, t); flying ω = {:.5} rad/s for {:.0} s", decision.omega, decision.t),
                    },
                );
            }
            flight.current = Some((decision, clock.tick, conditions.b2));
            path.replace(arc_points(*pose, flight.setup.v, &decision));
        }
        if let Some((d, ..)) = flight.current {
            *cmd = ControlCommand { speed_mps: flight.setup.v, turn_rate_radps: d.omega };
        }
        if due.is_some() || learned {
            report(uav.id, flight, &mut metrics);
        }
    }
}

/// Adds the threats of new detections, each at its position plus the seed's error (drawn
/// once, uniform within ± the bound on each axis). Whether any was new.
fn learn_threats<'a>(
    flight: &mut Flight,
    params: &LeaderFollowerParams,
    detections: impl Iterator<Item = &'a ObstacleDetection>,
    obstacles: &Query<&Obstacle>,
) -> bool {
    let mut ids: Vec<u32> = detections.map(|d| d.obstacle_id).filter(|id| !flight.known.contains_key(id)).collect();
    if ids.is_empty() {
        return false;
    }
    ids.sort_unstable();
    ids.dedup();
    let e = params.threat_position_error;
    let mut shapes: Vec<(u32, Threat)> =
        obstacles.iter().filter(|o| ids.binary_search(&o.id).is_ok()).filter_map(|o| Some((o.id, threat_of(&o.shape)?))).collect();
    shapes.sort_by_key(|s| s.0);
    for (id, threat) in &shapes {
        let error = DVec2::new(flight.errors.uniform(-e, e), flight.errors.uniform(-e, e));
        flight.known.insert(*id, Threat { center: threat.center + error, purview: threat.purview });
    }
    flight.threats = flight.known.values().copied().collect();
    !shapes.is_empty()
}

/// The planned arc as a polyline, one point per ~500 m (for the replay's `/paths`).
fn arc_points(pose: Pose, v: f64, d: &Decision) -> Vec<DVec2> {
    let n = ((v * d.t / 500.0).ceil() as usize).clamp(1, 2000);
    (0..=n).map(|j| arc_end(pose, v, d.omega, d.t * j as f64 / n as f64).position).collect()
}

/// The figures every `leader_follower` UAV reports.
const FIGURES: [MetricDecl; 15] = [
    MetricDecl::new("flight_distance_km", "km", "Table II's flight distance: the distance flown (until arrival; censored when the run ends first)").lower().flight().time_to_event("success"),
    MetricDecl::new("planning_times", "", "Table II's planning times: planning events (until arrival; censored when the run ends first)").lower().time_to_event("success"),
    MetricDecl::new("global_smoothness", "rad/s", "Definition 1, GS over the planned turn rates").lower().flight(),
    MetricDecl::new("local_smoothness", "rad/s", "Definition 2, LS: the largest planned turn-rate change").lower().max().flight(),
    MetricDecl::new("peak_risk", "", "largest eq. (4) risk at the flown position (every threat at its true place)").lower().max().flight(),
    MetricDecl::new("threat_replans", "", "planning events a newly detected threat forced"),
    MetricDecl::new("known_threats", "", "threats detected by the end"),
    MetricDecl::new("line_one_shot", "", "events decided by Table I's one-shot line"),
    MetricDecl::new("line_leader_follower", "", "events decided by Table I's leader-follower line"),
    MetricDecl::new("line_turn_hard", "", "events decided by Table I's turn-hard line"),
    MetricDecl::new("line_longest_leg", "", "events decided by Table I's longest-leg line"),
    MetricDecl::new("line_greedy", "", "M2 events decided by the greedy turn"),
    MetricDecl::new("line_follow", "", "M2 (Escape) events decided by the boundary-following turn"),
    MetricDecl::new("escape_episodes", "", "M2 (Escape) boundary follows started (dead ends met)"),
    MetricDecl::new("no_admissible", "", "events with no admissible decision").lower(),
];

fn report(id: u32, f: &Flight, metrics: &mut PlannerMetrics) {
    let s = &f.smoothness;
    metrics.set(id, "planning_times", s.planning_times as f64);
    metrics.set(id, "global_smoothness", s.global());
    metrics.set(id, "local_smoothness", s.largest_change);
    metrics.set(id, "peak_risk", f.peak_risk);
    metrics.set(id, "threat_replans", f.threat_replans as f64);
    metrics.set(id, "known_threats", f.known.len() as f64);
    metrics.set(id, "escape_episodes", f.escape.episodes as f64);
    for (line, count) in Line::ALL.iter().zip(f.lines) {
        metrics.set(id, line.metric(), count as f64);
    }
}

/// Every obstacle's threat at its true place (detected or not), read once: what the measure
/// phase scores the flown risk against. A resource, registered by the planner's `build`.
#[derive(Resource, Debug, Default)]
pub struct TrueThreats(pub Option<Vec<Threat>>);

/// Measure phase: eq. (4) at the flown position over every threat at its true position
/// (detected or not), the peak kept; the flown distance in Table II's km. Obstacles never
/// move, so their threats are read once.
pub fn measure_leader_follower_risk(
    mut all_threats: ResMut<TrueThreats>,
    obstacles: Query<&Obstacle>,
    mut metrics: ResMut<PlannerMetrics>,
    mut q: Query<(&Uav, &Pose, &FlightMetrics, &mut LeaderFollowerPlanner)>,
) {
    let threats = all_threats.0.get_or_insert_with(|| {
        let mut by_id: Vec<(u32, Threat)> = obstacles.iter().filter_map(|o| Some((o.id, threat_of(&o.shape)?))).collect();
        by_id.sort_by_key(|t| t.0);
        by_id.into_iter().map(|t| t.1).collect()
    });
    for (uav, pose, flown, mut planner) in &mut q {
        let model = planner.params.true_model();
        if let Some(flight) = planner.flight.as_mut() {
            flight.peak_risk = flight.peak_risk.max(model.risk(threats, pose.position));
            metrics.set(uav.id, "peak_risk", flight.peak_risk);
            metrics.set(uav.id, "flight_distance_km", flown.path_length * 1e-3);
        }
    }
}

/// Work of one planning event, in risk terms and corner visits (a worst case).
pub const EVENT_WORK: Budget = Budget {
    name: "leader_follower.event_work",
    unit: "units of work per planning event (ω values, sample spacing, Ω, threats; LeaderFollowerParams::event_work)",
    limit: 5_000_000_000,
    doc: "work of one planning event (some seconds at the limit; paper 003's scenario (X) needs 2·10⁸)",
};

/// The `leader_follower` planner in the registry.
pub struct LeaderFollower;

impl Planner for LeaderFollower {
    const NAME: &'static str = NAME;
    const METRICS: &'static [MetricDecl] = &FIGURES;
    const BUDGETS: &'static [Budget] = &[EVENT_WORK];
    type Params = LeaderFollowerParams;

    fn validate(params: &LeaderFollowerParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    fn validate_uav(
        params: &LeaderFollowerParams,
        scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        let at = |f: &str| format!("{path}.planner.LeaderFollower.{f}");
        check_cruise_speed(&at("speed"), params.speed, uav, issues);
        let (omega, field) = match params.method {
            Method::M1 => (params.max_yaw_rate, "max_yaw_rate"),
            Method::M2 => (params.m2_max_yaw_rate, "m2_max_yaw_rate"),
        };
        if omega > uav.limits.turn_rate_max {
            issues.push(
                at(field),
                format!(
                    "expected at most the UAV's limits.turn_rate_max = {} rad/s, found {} (the engine would clamp the arcs the planner flies)",
                    sortie_engine::scenario::number(uav.limits.turn_rate_max),
                    sortie_engine::scenario::number(omega)
                ),
            );
        }
        let range = uav.sensors.iter().filter_map(|s| if let SensorSpec::RangeDisc { range } = s { Some(*range) } else { None }).fold(0.0, f64::max);
        if range <= 0.0 {
            issues.push(format!("{path}.sensors"), "expected a RangeDisc sensor: its range is paper 003's sensory range R");
            return;
        }
        for (i, o) in scenario.obstacles.iter().enumerate() {
            if !matches!(o, ObstacleSpec::Circle { .. }) {
                issues.push(
                    format!("obstacles[{i}]"),
                    "expected a Circle: leader_follower's threats are points with a purview (centre and radius)",
                );
            }
        }
        let omega_ok = params.max_yaw_rate > 0.0 && params.m2_max_yaw_rate > 0.0;
        if !(params.speed > 0.0 && params.time_step > 0.0 && params.sample_spacing > 0.0 && params.interval > 0.0 && omega_ok) {
            return; // `validate` has said why
        }
        let times = (range / params.speed / params.time_step).ceil();
        if times > MAX_TIME_STEPS {
            issues.push(
                at("time_step"),
                format!("expected at most {MAX_TIME_STEPS} t values (R/v / time_step), found {}: raise time_step", sortie_engine::scenario::limits::count(times)),
            );
            return;
        }
        // The longest line sampled at an event (b₂ to the target) is the world's diagonal.
        let longest = range.max(scenario.world.diagonal());
        let threats = scenario.obstacles.len() as f64 + scenario.random_obstacles.as_ref().map_or(0.0, |r| f64::from(r.count));
        let work = params.event_work(range, longest, threats);
        issues.within_budget(&format!("{path}.planner.LeaderFollower"), &EVENT_WORK, work);
    }

    fn attach(params: &LeaderFollowerParams, uav: &mut EntityWorldMut) {
        uav.insert(LeaderFollowerPlanner { params: params.clone(), flight: None });
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_leader_follower).measure(measure_leader_follower_risk).init_resource::<TrueThreats>();
    }
}
