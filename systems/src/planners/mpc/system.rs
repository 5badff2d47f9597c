//! The ECS wrapper of `mpc`: sensing into beliefs, grouping, one SQP solve per group per
//! tick, fallbacks, and the trajectory broadcast.
//!
//! Per tick (plan phase; the communicate phase has just delivered last tick's packets), over
//! the flying `mpc` UAVs in id order:
//! 1. Add this tick's sensed boundary points (ray fans, radars, range discs; each range
//!    perturbed by the UAV's own noise stream) to its beliefs and refit (§4.2).
//! 2. Decode the inbox: each neighbour's predicted positions from last tick, shifted one step
//!    to line up with this tick's horizon.
//! 3. Form the groups: one per UAV (`Distributed`), one for all (`Centralized`), or (`Hybrid`)
//!    the §4.4 rule and K-means every `regroup_interval` ticks (and whenever a UAV leaves).
//! 4. Per group, lowest id first: the transition pose of each member, one NMPC problem with
//!    the group's members as variables and the heard trajectories of everyone else as fixed
//!    obstacles (§4.4: centralized inside, distributed between), solved by SQP (timed on the
//!    wall clock, outside the state). The first control of each member's plan is commanded.
//! 5. Broadcast the predicted positions.
//!
//! Fallback when a step's SQP is `Infeasible` or `SolverFailed`, per member: the previous
//! plan shifted by one step, if it still meets every constraint this UAV knows; else, for an
//! infeasible step, the least-violating (elastic) solution the SQP found if it gives up only
//! separation, never clearance; else the UAV re-solved alone with its obstacles and the
//! world's edge only (the least clearance violation it can find); else, if that solver
//! failed, brake: v_min, turning at ω_max away from the nearest believed obstacle. Each is
//! counted.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use crate::neighbours::{Body, FleetGrid};
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics, PlanningWallTime};
use sortie_engine::replay::Channel;
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::{Budget, Issues, Scenario, SensorSpec, UavSpec, number};

use super::grouping::form_groups;
use super::messages::PredictedTrajectory;
use super::nmpc::{Agent, InputBounds, Problem, QP_STEPS_PER_INPUT, QpMethod, Solution, SqpStatus, clearance_only, cost_and_violation, predict, solve};
use super::params::{MpcParams, Strategy};
use super::transition::{terminal_heading, transition_pose};
use crate::comms::Radio;
use crate::kinematics::heading_error_to;
use crate::perception::{Circle, ObstacleBeliefs};
use sortie_algorithms::geometry::Disc;
use super::record::{BELIEFS, BelievedObstacles, FleetGroups, GROUP_LINKS, GROUPS, PublishedBeliefs, record_beliefs};
use crate::planners::{FleetMember, Planner, PlannerBuilder, PlannerConfig, require_same_params};
use crate::sensing::radar_target_world;
use crate::wall_time::Stopwatch;

const NAME: &str = "mpc";

/// A UAV flown by `mpc`, with its parameters and state.
#[derive(Component, Debug, Clone)]
pub struct MpcPlanner {
    pub params: MpcParams,
    pub beliefs: ObstacleBeliefs,
    noise: Option<RandomStream>,
    sensor_range: Option<f64>,
    /// The plan being flown: N controls and N + 1 predicted poses from the tick it was made.
    plan: Option<(Vec<Control>, Vec<Pose>)>,
    group: Option<u32>,
    stats: MpcFigures,
}

#[derive(Debug, Clone, Default)]
struct MpcFigures {
    steps: u64,
    converged: u64,
    iteration_limit: u64,
    infeasible: u64,
    solver_failed: u64,
    step_budget_spent: u64,
    fallback_shifted: u64,
    fallback_elastic: u64,
    fallback_clearance: u64,
    fallback_brake: u64,
    sqp_iterations: u64,
    qp_iterations: u64,
    max_violation: f64,
    dropped_packets: u64,
    /// Least centre distance to any other `mpc` UAV, and to a true obstacle's surface.
    centre_separation_min: f64,
    centre_clearance_min: f64,
}

impl MpcPlanner {
    pub fn new(params: MpcParams) -> Self {
        let stats = MpcFigures {
            centre_separation_min: f64::INFINITY,
            centre_clearance_min: f64::INFINITY,
            ..MpcFigures::default()
        };
        Self { params, beliefs: ObstacleBeliefs::default(), noise: None, sensor_range: None, plan: None, group: None, stats }
    }
}

/// The problems the MPC solved in flight, with the tick and how the solve ended: filled only
/// when a tool inserts it (`Simulation::insert_observer`; `examples/mpc_flight_problems.rs`
/// logs them for the IPOPT cross-check). Never read by the planner, so a run with it is the
/// same run.
#[derive(Resource, Debug, Default)]
pub struct MpcProblemLog {
    pub problems: Vec<LoggedProblem>,
}

#[derive(Debug, Clone)]
pub struct LoggedProblem {
    pub tick: u64,
    pub problem: Problem,
    pub status: SqpStatus,
}

/// One flying UAV's view for this tick.
struct Member {
    index: usize,
    id: u32,
    pose: Pose,
    previous: Control,
    goal: DVec2,
    bounds: InputBounds,
    heard: BTreeMap<u32, Vec<DVec2>>,
    /// The obstacles it believes in, as circles.
    obstacles: Vec<Circle>,
    /// R_sensor: its longest sensor's range.
    sensor_range: f64,
}

/// The input bounds a UAV's limits give at this step length. With a bank limit, ω_max at
/// v_max (the tightest) holds at every speed.
pub fn input_bounds(limits: &Limits, dt_s: f64) -> InputBounds {
    let l = &limits.0;
    InputBounds {
        v_min: l.speed_min,
        v_max: l.speed_max,
        w_max: limits.turn_rate_max_at(l.speed_max),
        dv_max: l.accel_max * dt_s,
        dw_max: l.turn_accel_max * dt_s,
    }
}

/// The plan phase of every `mpc` UAV.
#[allow(clippy::too_many_arguments)]
pub fn plan_mpc(
    clock: Res<SimClock>,
    bounds: Res<WorldBounds>,
    seed: Res<RunSeed>,
    recording: Res<RecordingOptions>,
    mut log: ResMut<EventLog>,
    mut wall: ResMut<PlanningWallTime>,
    mut last_groups: ResMut<FleetGroups>,
    mut problem_log: Option<ResMut<MpcProblemLog>>,
    fans: Query<(&Sensor, &RayFan, &RayFanScan)>,
    radars: Query<(&Sensor, &Radar, &RadarScan)>,
    discs: Query<(&Sensor, &RangeDisc, &RangeReading)>,
    mut q: Query<(
        &Uav,
        &Pose,
        &Control,
        &Goal,
        &Limits,
        &FlightStatus,
        &mut MpcPlanner,
        &mut Radio,
        &mut ControlCommand,
        &mut PlannedPath,
        &mut BelievedObstacles,
    )>,
) {
    let dt = clock.dt_s();
    let mut fleet: Vec<_> = q.iter_mut().collect();
    fleet.sort_by_key(|f| f.0.id);
    let mut members: Vec<Member> = Vec::new();
    for (index, (uav, pose, control, goal, limits, status, planner, radio, ..)) in fleet.iter_mut().enumerate() {
        if **status != FlightStatus::Flying {
            radio.inbox.clear();
            continue;
        }
        let mpc = &mut **planner;
        let noise = mpc.noise.get_or_insert_with(|| RandomStream::for_uav(seed.0, uav.id, "mpc/range_noise"));
        let points = sensed_points(uav.id, **pose, mpc.params.sensing.range_noise, noise, &fans, &radars, &discs);
        mpc.beliefs.observe(&points, pose.position, &mpc.params.sensing.boundary());
        let heard = receive(mpc, &mut radio.inbox);
        let sensor_range = *mpc.sensor_range.get_or_insert_with(|| {
            let fan = fans.iter().filter(|f| f.0.uav_id == uav.id).map(|f| f.1.range_m);
            let radar = radars.iter().filter(|f| f.0.uav_id == uav.id).map(|f| f.1.range_m);
            let disc = discs.iter().filter(|f| f.0.uav_id == uav.id).map(|f| f.1.range_m);
            fan.chain(radar).chain(disc).fold(0.0, f64::max)
        });
        members.push(Member {
            index,
            id: uav.id,
            pose: **pose,
            previous: **control,
            goal: goal.position,
            bounds: input_bounds(limits, dt),
            heard,
            obstacles: mpc.beliefs.circles().collect(),
            sensor_range,
        });
    }
    let Some(first) = fleet.iter().find(|f| *f.5 == FlightStatus::Flying) else { return };
    let params = first.6.params.clone();
    let groups = choose_groups(&params, &members, &mut last_groups, clock.tick, &mut log);
    for (g, group) in groups.iter().enumerate() {
        let group_members: Vec<&Member> = group.iter().filter_map(|id| members.iter().find(|m| m.id == *id)).collect();
        let arena = (bounds.min, bounds.max);
        let problem = group_problem(&params, &group_members, &fleet_plans(&fleet, &group_members), dt, arena);
        let watch = Stopwatch::start();
        let solution = solve(&problem, &params.sqp);
        wall.add(clock.tick, watch.elapsed());
        if let Some(log) = problem_log.as_mut() {
            log.problems.push(LoggedProblem { tick: clock.tick, problem: problem.clone(), status: solution.status });
        }
        for (a, m) in group_members.iter().enumerate() {
            let f = &mut fleet[m.index];
            let (plan, command) = choose_plan(&problem, &solution, a, &mut f.6, m, &params, clock.tick, &mut log);
            *f.8 = command;
            // The plan changes every tick; it is shown at the recording rate.
            if (clock.tick + 1).is_multiple_of(u64::from(recording.0.every_k_ticks.max(1))) {
                f.9.replace(plan.1.iter().map(|p| p.position).collect());
            }
            let broadcast = PredictedTrajectory { uav_id: m.id, points: plan.1.iter().map(|p| p.position).collect() };
            f.7.outbox.push(broadcast.encode());
            let mpc = &mut *f.6;
            mpc.plan = Some(plan);
            let group_id = (params.strategy != Strategy::Distributed).then_some(g as u32);
            let circles: Vec<Disc> = mpc.beliefs.circles().collect();
            if f.10.circles != circles || f.10.group != group_id {
                f.10.circles = circles;
                f.10.group = group_id;
                f.10.revision += 1;
            }
            mpc.group = group_id;
        }
    }
}

/// Boundary points this tick from the UAV's sensors, in sensor then ray order, each range
/// perturbed by a uniform draw in ±`noise` (one draw per point, so the stream advances the
/// same way whatever the world looks like at the other UAVs).
fn sensed_points(
    uav_id: u32,
    pose: Pose,
    noise: f64,
    rng: &mut RandomStream,
    fans: &Query<(&Sensor, &RayFan, &RayFanScan)>,
    radars: &Query<(&Sensor, &Radar, &RadarScan)>,
    discs: &Query<(&Sensor, &RangeDisc, &RangeReading)>,
) -> Vec<DVec2> {
    // (sensor index, direction, range) of every return, then sorted by sensor index.
    let mut returns: Vec<(u32, usize, DVec2, f64)> = Vec::new();
    for (sensor, fan, scan) in fans {
        if sensor.uav_id == uav_id {
            for (i, &r) in scan.ranges_m.iter().enumerate() {
                if r < fan.range_m {
                    let dir = beam_direction(pose.heading_rad, beam_azimuth(i as u32, fan.rays, fan.fov_rad));
                    returns.push((sensor.index, i, dir, r));
                }
            }
        }
    }
    for (sensor, _, scan) in radars {
        if sensor.uav_id == uav_id {
            for (i, r) in scan.returns.iter().enumerate() {
                let hit = radar_target_world(pose.position, pose.heading_rad, *r);
                returns.push((sensor.index, i, (hit - pose.position).normalize_or(DVec2::X), r.range_m));
            }
        }
    }
    for (sensor, _, reading) in discs {
        if sensor.uav_id == uav_id {
            for (i, d) in reading.detections.iter().enumerate() {
                let to = d.closest - pose.position;
                returns.push((sensor.index, i, to.normalize_or(DVec2::X), to.length()));
            }
        }
    }
    returns.sort_by_key(|r| (r.0, r.1));
    returns
        .into_iter()
        .map(|(_, _, dir, range)| {
            let jitter = if noise > 0.0 { rng.uniform(-noise, noise) } else { 0.0 };
            pose.position + dir * (range + jitter).max(0.0)
        })
        .collect()
}

/// Decodes the inbox: each sender's predicted positions, shifted one step (they were made
/// last tick). Malformed packets are dropped and counted.
fn receive(mpc: &mut MpcPlanner, inbox: &mut Vec<(u32, Vec<u8>)>) -> BTreeMap<u32, Vec<DVec2>> {
    let mut heard = BTreeMap::new();
    for (from, bytes) in inbox.drain(..) {
        match PredictedTrajectory::decode(&bytes) {
            Ok(t) if t.uav_id == from && !t.points.is_empty() => {
                heard.insert(from, t.points[1.min(t.points.len() - 1)..].to_vec());
            }
            _ => mpc.stats.dropped_packets += 1,
        }
    }
    heard
}

/// This tick's groups (UAV ids, each sorted; groups by lowest id).
fn choose_groups(
    params: &MpcParams,
    members: &[Member],
    last: &mut FleetGroups,
    tick: u64,
    log: &mut EventLog,
) -> Vec<Vec<u32>> {
    let ids: Vec<u32> = members.iter().map(|m| m.id).collect();
    let groups = match params.strategy {
        Strategy::Distributed => ids.iter().map(|&id| vec![id]).collect(),
        Strategy::Centralized => vec![ids.clone()],
        Strategy::Hybrid => {
            let still: Vec<Vec<u32>> = last
                .groups
                .iter()
                .map(|g| g.iter().copied().filter(|id| ids.contains(id)).collect::<Vec<u32>>())
                .filter(|g| !g.is_empty())
                .collect();
            let someone_left = still.iter().map(Vec::len).sum::<usize>() != ids.len() || still.len() != last.groups.len();
            if tick.is_multiple_of(u64::from(params.grouping.regroup_interval)) || someone_left || last.groups.is_empty() {
                let positions: Vec<DVec2> = members.iter().map(|m| m.pose.position).collect();
                let labels = form_groups(&positions, &params.grouping);
                let count = labels.iter().max().map_or(0, |m| m + 1);
                (0..count).map(|g| ids.iter().zip(&labels).filter(|(_, l)| **l == g).map(|(id, _)| *id).collect()).collect()
            } else {
                still
            }
        }
    };
    if params.strategy == Strategy::Hybrid && groups != last.groups && !ids.is_empty() {
        let text = format!(
            "groups: {}",
            groups.iter().map(|g: &Vec<u32>| format!("{g:?}")).collect::<Vec<_>>().join(" ")
        );
        log.push(tick, ids[0], EventKind::Note { source: NAME.into(), text });
    }
    last.groups.clone_from(&groups);
    if !groups.is_empty() {
        last.ticks += 1;
        last.group_sum += groups.len() as u64;
        last.multi_group_ticks += u64::from(groups.len() >= 2);
    }
    groups
}

/// The previous plan of each member, for the shifted guess.
fn fleet_plans(fleet: &[FleetItem], members: &[&Member]) -> Vec<Option<Vec<Control>>> {
    members.iter().map(|m| fleet[m.index].6.plan.as_ref().map(|(u, _)| u.clone())).collect()
}

type FleetItem<'a> = (
    &'a Uav,
    &'a Pose,
    &'a Control,
    &'a Goal,
    &'a Limits,
    &'a FlightStatus,
    Mut<'a, MpcPlanner>,
    Mut<'a, Radio>,
    Mut<'a, ControlCommand>,
    Mut<'a, PlannedPath>,
    Mut<'a, BelievedObstacles>,
);

/// One group's NMPC problem: members' transition poses (§4.2) and beliefs; everyone else
/// heard by a member (lowest id's copy first) is a fixed trajectory to keep d_safe from.
fn group_problem(
    params: &MpcParams,
    members: &[&Member],
    plans: &[Option<Vec<Control>>],
    dt: f64,
    arena: (DVec2, DVec2),
) -> Problem {
    let steps = params.horizon as usize;
    let bounds = members.first().map_or(InputBounds { v_min: 0.0, v_max: 1.0, w_max: 1.0, dv_max: 1.0, dw_max: 1.0 }, |m| m.bounds);
    let inflate = params.r_safe + params.transition_margin;
    let mut others: BTreeMap<u32, Vec<DVec2>> = BTreeMap::new();
    for m in members {
        for (id, t) in &m.heard {
            if !members.iter().any(|x| x.id == *id) {
                others.entry(*id).or_insert_with(|| t.clone());
            }
        }
    }
    let agents = members
        .iter()
        .zip(plans)
        .map(|(m, plan)| {
            // The farthest point along the line the UAV can know about: R_sensor by default.
            let lookahead = params.lookahead.unwrap_or(m.sensor_range).max(bounds.v_max * dt * steps as f64);
            let mut target = transition_pose(m.pose.position, m.goal, lookahead, inflate, &m.obstacles);
            target.heading_rad = terminal_heading(m.pose, target.heading_rad, (arena.0 + arena.1) * 0.5);
            let guess = match plan {
                Some(u) if !u.is_empty() => u[1.min(u.len() - 1)..].to_vec(),
                _ => vec![m.previous; steps],
            };
            Agent { id: m.id, start: m.pose, previous: m.previous, target, obstacles: m.obstacles.clone(), guess }
        })
        .collect::<Vec<_>>();
    Problem {
        dt,
        steps,
        bounds,
        weights: params.weights,
        r_safe: params.r_safe,
        d_safe: params.d_safe,
        agents,
        others: others.into_values().collect(),
        arena: Some(arena),
        extension: params.extension,
    }
}

/// The plan a member flies this tick, and its command (see the module's fallback order).
#[allow(clippy::too_many_arguments)]
fn choose_plan(
    problem: &Problem,
    solution: &Solution,
    a: usize,
    planner: &mut MpcPlanner,
    m: &Member,
    params: &MpcParams,
    tick: u64,
    log: &mut EventLog,
) -> ((Vec<Control>, Vec<Pose>), ControlCommand) {
    let s = &mut planner.stats;
    s.steps += 1;
    s.sqp_iterations += u64::from(solution.iterations);
    s.qp_iterations += u64::from(solution.qp_iterations);
    s.max_violation = s.max_violation.max(solution.violation);
    s.step_budget_spent += u64::from(solution.step_budget_spent);
    match solution.status {
        SqpStatus::Converged => s.converged += 1,
        SqpStatus::IterationLimit => s.iteration_limit += 1,
        SqpStatus::Infeasible => s.infeasible += 1,
        SqpStatus::SolverFailed => s.solver_failed += 1,
    }
    let plan = match solution.status {
        SqpStatus::Converged | SqpStatus::IterationLimit => {
            Some((solution.controls[a].clone(), solution.poses[a].clone()))
        }
        SqpStatus::Infeasible | SqpStatus::SolverFailed => {
            let shifted = planner.plan.as_ref().and_then(|(u, _)| shifted_if_feasible(problem, solution, a, u, params));
            let elastic = (solution.status == SqpStatus::Infeasible).then(|| (solution.controls[a].clone(), solution.poses[a].clone()));
            if let Some(plan) = shifted {
                planner.stats.fallback_shifted += 1;
                note_fallback(log, tick, m.id, planner.stats.fallback_shifted, "the previous plan, shifted");
                Some(plan)
            } else if let Some(plan) = elastic.filter(|(u, _)| clearance_violation(problem, a, u) <= params.sqp.feasibility_tolerance) {
                planner.stats.fallback_elastic += 1;
                note_fallback(log, tick, m.id, planner.stats.fallback_elastic, "the least-violating solution (separation given up, clearance kept)");
                Some(plan)
            } else if let Some(plan) = clear_of_obstacles(problem, a, solution, m, params) {
                planner.stats.fallback_clearance += 1;
                note_fallback(log, tick, m.id, planner.stats.fallback_clearance, "a plan that keeps clear of obstacles only");
                Some(plan)
            } else {
                planner.stats.fallback_brake += 1;
                note_fallback(log, tick, m.id, planner.stats.fallback_brake, "braking away from the nearest obstacle");
                None
            }
        }
    };
    let plan = plan.unwrap_or_else(|| brake(problem, a, m));
    let first = plan.0.first().copied().unwrap_or(m.previous);
    (plan, ControlCommand { speed_mps: first.speed_mps, turn_rate_radps: first.turn_rate_radps })
}

/// Logs the first use of a fallback (later ones are counted only).
fn note_fallback(log: &mut EventLog, tick: u64, uav_id: u32, count: u64, what: &str) {
    if count == 1 {
        log.push(
            tick,
            uav_id,
            EventKind::PlanStatus { planner: NAME.into(), status: "fallback".into(), detail: format!("flying {what} (first time; later ones are counted)") },
        );
    }
}

/// The previous plan shifted one step, if it still meets every constraint of this problem
/// for agent `a` (its beliefs, the world's edge, everyone outside the group, and the group's
/// other members as the SQP left them), the terminal extension included.
fn shifted_if_feasible(
    problem: &Problem,
    solution: &Solution,
    a: usize,
    previous: &[Control],
    params: &MpcParams,
) -> Option<(Vec<Control>, Vec<Pose>)> {
    if previous.len() < 2 {
        return None;
    }
    let mut controls = previous[1..].to_vec();
    controls.push(*previous.last()?);
    let mut alone = clearance_only(problem, a, controls.clone());
    alone.others = problem.others.clone();
    alone.others.extend(
        solution.poses.iter().enumerate().filter(|(b, _)| *b != a).map(|(_, poses)| poses.iter().map(|p| p.position).collect()),
    );
    let (_, violation) = cost_and_violation(&alone, std::slice::from_ref(&controls));
    (violation <= params.sqp.feasibility_tolerance).then(|| {
        let poses = predict(problem.agents[a].start, &controls, problem.dt);
        (controls, poses)
    })
}

/// The largest violation of agent `a`'s obstacle and world-edge constraints under `controls`.
fn clearance_violation(problem: &Problem, a: usize, controls: &[Control]) -> f64 {
    let alone = clearance_only(problem, a, controls.to_vec());
    cost_and_violation(&alone, &[controls.to_vec()]).1
}

/// Agent `a` re-solved alone with only its obstacles and the world's edge (from the group's
/// solution): the plan that violates clearance least, unless the solver failed.
fn clear_of_obstacles(
    problem: &Problem,
    a: usize,
    solution: &Solution,
    m: &Member,
    params: &MpcParams,
) -> Option<(Vec<Control>, Vec<Pose>)> {
    let guess = solution.controls.get(a).cloned().unwrap_or_else(|| vec![m.previous; problem.steps]);
    let alone = clearance_only(problem, a, guess);
    let s = solve(&alone, &params.sqp);
    // Even when clearance cannot fully hold, this is the plan that violates it least: better
    // than braking blind.
    (s.status != SqpStatus::SolverFailed).then(|| (s.controls[0].clone(), s.poses[0].clone()))
}

/// Brake: v_min, turning at ω_max away from the nearest believed obstacle (straight if none).
fn brake(problem: &Problem, a: usize, m: &Member) -> (Vec<Control>, Vec<Pose>) {
    let agent = &problem.agents[a];
    let nearest = agent.obstacles.iter().min_by(|x, y| {
        let dx = x.center.distance(m.pose.position) - x.radius;
        let dy = y.center.distance(m.pose.position) - y.radius;
        dx.total_cmp(&dy)
    });
    let turn = nearest.map_or(0.0, |c| if heading_error_to(m.pose, c.center) > 0.0 { -m.bounds.w_max } else { m.bounds.w_max });
    let controls = vec![Control { speed_mps: m.bounds.v_min, turn_rate_radps: turn }; problem.steps];
    let poses = predict(m.pose, &controls, problem.dt);
    (controls, poses)
}

/// Measure phase: the figures of every `mpc` UAV, with the least centre distances the
/// paper's constraints are about (to true obstacles' surfaces, and between `mpc` UAVs).
pub fn measure_mpc(
    physics: Res<crate::physics::PhysicsWorld>,
    mut metrics: ResMut<PlannerMetrics>,
    groups: Res<FleetGroups>,
    mut q: Query<(&Uav, &Pose, &FlightStatus, &mut MpcPlanner)>,
) {
    let planned = groups.ticks.max(1) as f64;
    let mut flying: Vec<Body> = q
        .iter()
        .filter(|f| *f.2 == FlightStatus::Flying)
        .map(|(u, p, ..)| Body { id: u.id, position: p.position, radius: 0.0 })
        .collect();
    flying.sort_by_key(|b| b.id);
    let mut grid = FleetGrid::default();
    grid.rebuild(&flying);
    let mut nearest = Vec::new();
    grid.nearest_separations(&mut nearest);
    let separation: BTreeMap<u32, f64> = flying.iter().zip(&nearest).map(|(f, d)| (f.id, *d)).collect();
    let obstacles = physics.obstacles();
    let mut fleet: Vec<_> = q.iter_mut().collect();
    fleet.sort_by_key(|f| f.0.id);
    for (uav, pose, status, mut planner) in fleet {
        let believed = planner.beliefs.estimates.len() as f64;
        let s = &mut planner.stats;
        if *status == FlightStatus::Flying {
            if let Some(&d) = separation.get(&uav.id) {
                s.centre_separation_min = s.centre_separation_min.min(d);
            }
            if let Some((_, d, _)) = obstacles.nearest(pose.position, f64::MAX) {
                s.centre_clearance_min = s.centre_clearance_min.min(d);
            }
        }
        let id = uav.id;
        let steps = s.steps.max(1) as f64;
        metrics.set(id, "mpc_steps", s.steps as f64);
        metrics.set(id, "status_converged", s.converged as f64);
        metrics.set(id, "status_iteration_limit", s.iteration_limit as f64);
        metrics.set(id, "status_infeasible", s.infeasible as f64);
        metrics.set(id, "status_solver_failed", s.solver_failed as f64);
        metrics.set(id, "step_budget_spent", s.step_budget_spent as f64);
        metrics.set(id, "fallback_shifted", s.fallback_shifted as f64);
        metrics.set(id, "fallback_elastic", s.fallback_elastic as f64);
        metrics.set(id, "fallback_clearance", s.fallback_clearance as f64);
        metrics.set(id, "fallback_brake", s.fallback_brake as f64);
        metrics.set(id, "sqp_iterations_mean", s.sqp_iterations as f64 / steps);
        metrics.set(id, "qp_iterations_mean", s.qp_iterations as f64 / steps);
        metrics.set(id, "max_violation", s.max_violation);
        metrics.set(id, "dropped_packets", s.dropped_packets as f64);
        metrics.set(id, "believed_obstacles", believed);
        if groups.ticks > 0 {
            metrics.set(id, "group_count_mean", groups.group_sum as f64 / planned);
            metrics.set(id, "multi_group_fraction", groups.multi_group_ticks as f64 / planned);
        }
        if s.centre_separation_min.is_finite() {
            metrics.set(id, "centre_separation_min", s.centre_separation_min);
        }
        if s.centre_clearance_min.is_finite() {
            metrics.set(id, "centre_clearance_min", s.centre_clearance_min);
        }
    }
}

/// Decision variables of one QP, a centralized problem's 2 × horizon × UAVs.
pub const QP_VARIABLES: Budget = Budget {
    name: "mpc.qp_variables",
    unit: "QP variables (2 × horizon × mpc UAVs)",
    limit: 20_000,
    doc: "decision variables of one QP (an interior-point solve of 20 000 takes seconds a tick)",
};

/// The run's real work: [`step_work`] a tick × `end.max_ticks`.
pub const SOLVER_WORK: Budget = Budget {
    name: "mpc.solver_work",
    unit: "solver work units (~150 ns each: end.max_ticks × (QP work of the largest group + UAVs × QP work of one UAV), QP work of n = 2 × horizon × UAVs inputs = sqp.max_iterations × n² for the interior point and min(sqp.max_iterations × (10n + 50), 3n × sqp.max_iterations) × n² / 68 active-set steps for the active set; lower horizon, sqp.max_iterations or end.max_ticks)",
    limit: 2_000_000_000,
    doc: "work of the run's SQP solves when every iteration and every active-set step allowed is spent, some 5 minutes at the limit (paper 000's crossing, 4 UAVs × 1200 ticks Centralized at the default 16 iterations, is 1.6·10⁹)",
};

/// One tick's work bound, in units of about 150 ns on the reference machine: the SQP of the
/// largest group (every `mpc` UAV in one group, n = 2 N_p inputs each), plus each UAV's
/// clearance-only fallback solve, with everything allowed spent. By the method `sqp.method`
/// gives that group:
/// - interior point: n² units a QP, `sqp.max_iterations` QPs (the KKT factorisation and the
///   constraint Jacobians grow with the variables squared: H 15 → 60 took 16× as long;
///   measured, Centralized with 4 UAVs: 9.1 ms a tick at N_p = 15, 158 ns a unit, and 142 ms
///   at N_p = 60, 154 ns), each QP's own iterations capped at `QP_MAX_ITERATIONS`;
/// - active set: n² / [`ACTIVE_SET_N2_PER_UNIT`] units a step (a step updates n × n
///   factors; measured 2.2 ns per n² at n ≈ 35), and at most [`qp_step_budget`](super::nmpc::qp_step_budget) steps a
///   solve (3n a QP on average; each QP also at most `dense_max_steps(n)` = 10n + 50). In
///   flight a QP takes about n steps, so the bound is some three times the typical cost. (n
///   here leaves out the QP's slacks, one per constraint source within reach, a few beside
///   30 inputs a UAV.)
pub fn step_work(params: &MpcParams, uavs: f64) -> f64 {
    let horizon = params.horizon as usize;
    let iterations = f64::from(params.sqp.max_iterations);
    let qp = |agents: f64| {
        let n = 2.0 * f64::from(params.horizon) * agents;
        match params.sqp.method.resolve(horizon, agents as usize) {
            QpMethod::ActiveSet => {
                let per_qp_caps = iterations * f64::from(crate::optim::qp::dense_max_steps(n as usize));
                let budget = f64::from(QP_STEPS_PER_INPUT) * n * iterations;
                per_qp_caps.min(budget) * n * n / ACTIVE_SET_N2_PER_UNIT
            }
            _ => iterations * n * n,
        }
    };
    qp(uavs) + uavs * qp(1.0)
}

/// How many n² multiply-adds of an active-set step make one work unit (~150 ns at 2.2 ns).
pub const ACTIVE_SET_N2_PER_UNIT: f64 = 68.0;

/// r_safe and d_safe against the physical scales: a UAV must see an obstacle before it is
/// within r_safe of it (r_safe below its longest sensor range `sensor_range`), and two UAVs
/// can be d_safe apart only if d_safe is below the world's diagonal (beyond it, every step's
/// separation constraints fail: measured, 162 of 170 steps with d_safe = 10⁹).
fn check_safety_distances(params: &MpcParams, scenario: &Scenario<PlannerConfig>, sensor_range: f64, path: &str, issues: &mut Issues) {
    if params.r_safe.is_finite() && sensor_range.is_finite() && params.r_safe >= sensor_range {
        issues.push(
            format!("{path}.r_safe"),
            format!(
                "expected less than the UAV's longest sensor range {} m (it must see an obstacle before it is within r_safe of it), found {} m",
                number(sensor_range),
                number(params.r_safe)
            ),
        );
    }
    let diagonal = scenario.world.diagonal();
    if params.d_safe.is_finite() && diagonal.is_finite() && params.d_safe >= diagonal {
        issues.push(
            format!("{path}.d_safe"),
            format!(
                "expected less than the world's diagonal {} m (no two UAVs in it can be farther apart), found {} m",
                sortie_engine::scenario::rounded(diagonal),
                number(params.d_safe)
            ),
        );
    }
}

/// The world must hold every `mpc` UAV d_safe from every other: on a grid of pitch d_safe a
/// W × H rectangle has (⌊W/d⌋ + 1)(⌊H/d⌋ + 1) places, a generous bound on how many points
/// it holds pairwise d apart. Fewer places than UAVs and the separation constraints cannot
/// all hold at any step (measured: d_safe 1400 m in a 1000 m square world, 79 of 80 steps
/// infeasible, 3 of 4 UAVs crashed).
fn check_room_for_d_safe(d_safe: f64, uavs: usize, scenario: &Scenario<PlannerConfig>, path: &str, issues: &mut Issues) {
    let (w, h) = scenario.world.size();
    if !(d_safe.is_finite() && d_safe > 0.0 && w.is_finite() && h.is_finite()) || uavs < 2 {
        return;
    }
    let places = (libm::floor(w / d_safe) + 1.0) * (libm::floor(h / d_safe) + 1.0);
    if places < uavs as f64 {
        issues.push(
            path,
            format!(
                "expected a d_safe the world has room for: {} × {} m holds at most {} place(s) {} m apart, fewer than the {uavs} mpc UAVs, so separation could never hold",
                number(w),
                number(h),
                sortie_engine::scenario::limits::count(places),
                number(d_safe)
            ),
        );
    }
}

/// The `mpc` planner in the registry.
pub struct Mpc;

impl Planner for Mpc {
    const NAME: &'static str = NAME;
    const METRICS: &'static [MetricDecl] = &[
        MetricDecl::new("mpc_steps", "", "MPC problems this UAV's plans came from (one a tick)"),
        MetricDecl::new("status_converged", "", "steps whose SQP converged").higher().sum(),
        MetricDecl::new("status_iteration_limit", "", "steps stopped at the SQP iteration limit").lower().sum(),
        MetricDecl::new("status_infeasible", "", "steps whose QP was infeasible").lower().sum(),
        MetricDecl::new("status_solver_failed", "", "steps whose QP solver failed").lower().sum(),
        MetricDecl::new("step_budget_spent", "", "steps whose SQP stopped on its active-set step budget (counted in status_iteration_limit or status_infeasible)").lower().sum(),
        MetricDecl::new("fallback_shifted", "", "steps flown on the previous plan, shifted").lower().sum(),
        MetricDecl::new("fallback_elastic", "", "steps flown on the elastic (slack) problem").lower().sum(),
        MetricDecl::new("fallback_clearance", "", "steps flown on the clearance fallback").lower().sum(),
        MetricDecl::new("fallback_brake", "", "steps flown braking (no plan)").lower().sum(),
        MetricDecl::new("sqp_iterations_mean", "", "SQP iterations per step"),
        MetricDecl::new("qp_iterations_mean", "", "QP solver iterations per step"),
        MetricDecl::new("max_violation", "m", "largest constraint violation of an accepted plan").lower().max(),
        crate::planners::DROPPED_PACKETS,
        MetricDecl::new("believed_obstacles", "", "obstacles the UAV believes in at the end"),
        MetricDecl::new("group_count_mean", "", "planning groups of the fleet, averaged over the ticks planned (Distributed: one per UAV)"),
        MetricDecl::new("multi_group_fraction", "", "share of the ticks planned in two groups or more"),
        MetricDecl::new("centre_separation_min", "m", "least centre-to-centre distance to another UAV in flight")
            .higher()
            .min()
            .flight(),
        MetricDecl::new("centre_clearance_min", "m", "least distance from the UAV's centre to an obstacle's centre")
            .higher()
            .min()
            .flight(),
    ];
    const CHANNELS: &'static [Channel] = &[BELIEFS, GROUPS, GROUP_LINKS];
    const BUDGETS: &'static [Budget] = &[QP_VARIABLES, SOLVER_WORK];
    type Params = MpcParams;

    fn validate(params: &MpcParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    /// An `mpc` UAV senses obstacles with at least one sensor and has the input-change
    /// bounds the QP needs.
    fn validate_uav(
        params: &MpcParams,
        scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        let sensed = uav.sensors.iter().map(|s| match s {
            SensorSpec::RayFan { range, .. } | SensorSpec::Radar { range, .. } | SensorSpec::RangeDisc { range } => *range,
        });
        let Some(range) = sensed.reduce(f64::max) else {
            issues.push(
                format!("{path}.sensors"),
                "expected a sensor for mpc to see obstacles with (paper 000 §4.1: RayFan(range: 200, fov: 6.2832, rays: 90))",
            );
            return;
        };
        check_safety_distances(params, scenario, range, &format!("{path}.planner.Mpc"), issues);
        let l = &uav.limits;
        if l.speed_min > 0.0 && !(l.accel_max > 0.0 && l.turn_accel_max > 0.0) {
            issues.push(format!("{path}.limits"), "expected positive accel_max and turn_accel_max for mpc's input-change bounds");
        }
    }

    /// Every `mpc` UAV plans with the same parameters (one strategy, one horizon: a group's
    /// problem is one QP); the largest problem (every `mpc` UAV in one group) fits the QP
    /// budget; and UAVs that may share a group (centralized or hybrid) have the same limits,
    /// since a group's QP has one set of input bounds (§4.3).
    fn validate_fleet(fleet: &[FleetMember<MpcParams>], scenario: &Scenario<PlannerConfig>, issues: &mut Issues) {
        require_same_params(fleet, "Mpc", "the strategy and horizon make one problem per group", issues);
        let first = &fleet[0];
        check_room_for_d_safe(first.params.d_safe, fleet.len(), scenario, &format!("{}.planner.Mpc.d_safe", first.path()), issues);
        let variables = fleet.len() as f64 * 2.0 * f64::from(first.params.horizon);
        if issues.within_budget(&format!("{}.planner.Mpc.horizon", first.path()), &QP_VARIABLES, variables) {
            let work = scenario.end.max_ticks as f64 * step_work(first.params, fleet.len() as f64);
            issues.within_budget(&format!("{}.planner.Mpc", first.path()), &SOLVER_WORK, work);
        }
        if first.params.strategy != Strategy::Distributed {
            for m in fleet.iter().filter(|m| m.uav.limits != first.uav.limits) {
                issues.push(
                    format!("{}.limits", m.path()),
                    format!(
                        "expected the same limits as {} (id {}): a {:?} group plans its UAVs in one QP with one set of input bounds, so a UAV with other limits would fly the first's (use strategy: Distributed, or give them the same limits)",
                        first.path(),
                        first.uav.id,
                        first.params.strategy
                    ),
                );
            }
        }
    }

    fn attach(params: &MpcParams, uav: &mut EntityWorldMut) {
        uav.insert((MpcPlanner::new(params.clone()), Radio::default(), BelievedObstacles::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_mpc).measure(measure_mpc).record(record_beliefs).init_resource::<PublishedBeliefs>().init_resource::<FleetGroups>();
    }
}
