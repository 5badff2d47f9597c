//! The ECS wrapper of `field_dstar`: the election and the formation's state machine, the
//! radar cost map, replans in the plan phase, and the waypoint tracker.
//!
//! Per tick, for each `field_dstar` UAV in id order (plan phase; the communicate phase has
//! just delivered last tick's packets):
//! 1. Decode the inbox; a malformed packet is dropped and logged (`dropped_packets`).
//! 2. Mark this tick's radar returns in the UAV's own cost map (every UAV maps, so a follower
//!    that loses its leader can plan alone).
//! 3. By state (Table 3.1): INIT runs FloodMax rounds; RUN (leader, or a follower flying
//!    alone) replans when cells changed, tracks its waypoints and sends each follower its
//!    slot; F_RUN / F_WAIT fly to the last waypoint the leader sent.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics, PlanningWallTime};
use sortie_engine::scenario::limits::count;
use sortie_engine::scenario::{Issues, LimitsSpec, Scenario, SensorSpec, UavSpec};

use super::cost_map::{GridRoute, RadarMap};
use super::params::{FieldDStarParams, LeaderLoss, MAX_BUFFER_CELLS};
use crate::comms::Radio;
use crate::physics::{ObstacleQuery, PhysicsWorld};
use crate::formation::{
    BROADCAST, FloodMax, FormationEvent, FormationState, Packet, Role, leg_heading, offset_in_leader_frame, slot,
    transition,
};
use crate::grid::{GridFrame, PlanError};
use crate::kinematics::track_waypoint;
use crate::wall_time::Stopwatch;
use crate::planner_channels::{COST_MAPS, CostMapChanges};
use crate::planners::{Planner, PlannerBuilder, PlannerConfig, check_cruise_speed};
use sortie_engine::replay::Channel;
use crate::sensing::radar_target_world;

const NAME: &str = "field_dstar";

/// A UAV flown by `field_dstar`, with its parameters and its planner state.
#[derive(Component, Debug, Clone)]
pub struct FieldDStarPlanner {
    pub params: FieldDStarParams,
    pub state: FormationState,
    /// Set once elected; `Follower` keeps its leader's id.
    pub role: Option<Role>,
    /// A follower that timed out on its leader and flies to its own goal.
    pub alone: bool,
    election: Option<FloodMax>,
    map: Option<RadarMap>,
    /// The map as it truly is (every obstacle known), for scoring the flight only.
    truth: Option<RadarMap>,
    route: Option<GridRoute>,
    waypoints: Vec<DVec2>,
    next: usize,
    /// Leader: each follower's offset in the leader's frame, by id.
    followers: BTreeMap<u8, DVec2>,
    /// Leader: what was last sent (waypoint index, path revision) and when.
    last_sent: Option<(usize, u32, u64)>,
    /// Follower: the waypoint the leader assigned, and the tick it last heard from it.
    assigned: Option<DVec2>,
    last_heard: u64,
    /// The pose the formation's offsets are taken in: the start for the first election, the
    /// pose when a re-election ended after that (`None` until then: the start).
    frame: Option<Pose>,
    /// The tick the current election began (its first round is sent then, read after).
    election_began: u64,
    /// Set once `radio_fails_at` has passed.
    radio_failed: bool,
    stats: PlannerFigures,
}

#[derive(Debug, Clone, Default)]
struct PlannerFigures {
    replans: u32,
    expanded: u64,
    expanded_per_plan: Vec<Option<f64>>,
    /// Cost of the flown track over the map as known when flown, in cost × cells.
    flown_cost: f64,
    /// Cost of the flown track over the true map (every obstacle known), cost × cells.
    true_cost: f64,
    dropped_packets: u32,
    formation_sq_sum: f64,
    formation_max: f64,
    formation_samples: u64,
    /// Elections this UAV finished (1 + re-elections), leaders it lost, and the time from
    /// last hearing a lost leader to the end of the re-election, s.
    elections: u32,
    leader_losses: u32,
    time_without_leader_s: f64,
    /// How many plans the curves in `PlannerMetrics` hold.
    curves_published: usize,
}

impl FieldDStarPlanner {
    pub fn new(params: FieldDStarParams) -> Self {
        Self {
            params,
            state: FormationState::Init,
            role: None,
            alone: false,
            election: None,
            map: None,
            truth: None,
            route: None,
            waypoints: vec![],
            next: 0,
            followers: BTreeMap::new(),
            last_sent: None,
            assigned: None,
            last_heard: 0,
            frame: None,
            election_began: 0,
            radio_failed: false,
            stats: PlannerFigures::default(),
        }
    }

    /// The follower's leader while it follows one.
    pub fn leader(&self) -> Option<u8> {
        match self.role {
            Some(Role::Follower { leader }) if !self.alone => Some(leader),
            _ => None,
        }
    }
}

/// Everything the per-UAV step reads of the world.
struct Ctx<'a> {
    tick: u64,
    dt_s: f64,
    bounds: &'a WorldBounds,
    obstacles: ObstacleQuery<'a>,
    log: &'a mut EventLog,
    /// Wall time spent planning (never recorded).
    wall: &'a mut PlanningWallTime,
}

/// The plan phase of every `field_dstar` UAV.
#[allow(clippy::type_complexity)]
pub fn plan_field_dstar(
    clock: Res<SimClock>,
    (bounds, physics): (Res<WorldBounds>, Res<PhysicsWorld>),
    mut log: ResMut<EventLog>,
    mut fault: ResMut<Fault>,
    mut wall: ResMut<PlanningWallTime>,
    radars: Query<(&Sensor, &RadarScan)>,
    mut q: Query<(
        &Uav,
        &Pose,
        &PreviousPose,
        &StartPose,
        &Goal,
        &Limits,
        &FlightStatus,
        &mut FieldDStarPlanner,
        &mut Radio,
        &mut ControlCommand,
        &mut PlannedPath,
        &mut CostMapChanges,
    )>,
) {
    // Radar returns by UAV id, sensors in their listed order.
    let mut scans: BTreeMap<(u32, u32), &RadarScan> = BTreeMap::new();
    for (sensor, scan) in &radars {
        scans.insert((sensor.uav_id, sensor.index), scan);
    }
    let mut fleet: Vec<_> = q.iter_mut().collect();
    fleet.sort_by_key(|f| f.0.id);
    let mut ctx = Ctx {
        tick: clock.tick,
        dt_s: clock.dt_s(),
        bounds: &bounds,
        obstacles: physics.obstacles(),
        log: &mut log,
        wall: &mut wall,
    };
    for (uav, pose, prev, start, goal, limits, status, mut planner, mut radio, mut cmd, mut path, mut learned) in fleet
    {
        learned.cells.clear();
        let Some(id) = radio_id(uav.id) else {
            fault.raise(FaultKind::Planner {
                uav_id: uav.id,
                planner: NAME,
                message: "field_dstar's packets carry 1-byte ids: UAV ids must be 0–254".into(),
            });
            continue;
        };
        let fd = &mut *planner;
        if *status != FlightStatus::Flying {
            radio.inbox.clear();
            continue;
        }
        if !fd.radio_failed && fd.params.radio_fails_at.is_some_and(|t| clock.tick as f64 * ctx.dt_s >= t) {
            fd.radio_failed = true;
            radio.deaf = true;
            radio.inbox.clear();
            let text = "radio failed: sends and hears nothing from now on".to_string();
            ctx.log.push(ctx.tick, uav.id, EventKind::Note { source: "radio".into(), text });
        }
        let packets = receive(fd, id, uav.id, &mut radio.inbox, &mut ctx);
        let hits: Vec<DVec2> = scans
            .range((uav.id, 0)..=(uav.id, u32::MAX))
            .flat_map(|(_, scan)| scan.returns.iter().map(|r| radar_target_world(pose.position, pose.heading_rad, *r)))
            .collect();
        let changed = match update_map(fd, &hits, (prev.0.position, pose.position), &mut learned, &ctx) {
            Ok(changed) => changed,
            Err(e) => {
                let message = format!("cannot build the cost map: {e:?}");
                fault.raise(FaultKind::Planner { uav_id: uav.id, planner: NAME, message });
                continue;
            }
        };
        let out = &mut radio.outbox;
        match fd.state {
            FormationState::Init => {
                elect(fd, id, uav.id, (start.0, *pose), &packets, out, &mut ctx);
                *cmd = hold(limits);
            }
            FormationState::Run => {
                let mut changed = changed;
                for pk in &packets {
                    if let Packet::InitialPosition { source, position, .. } = *pk {
                        fd.followers.insert(source, offset_in_leader_frame(fd.frame.unwrap_or(start.0), position));
                    }
                }
                if let Some(map) = fd.map.as_mut() {
                    let widened = map.widen(formation_rings(&fd.followers, map.frame.cell));
                    learned.cells.extend(widened.iter().map(|&(x, y, c)| (x as u32, y as u32, c)));
                    changed.extend(widened);
                }
                if let Err(message) = lead(fd, id, uav.id, *pose, goal, &changed, &mut path, out, &mut ctx) {
                    fault.raise(FaultKind::Planner { uav_id: uav.id, planner: NAME, message });
                    continue;
                }
                let target = fd.waypoints.get(fd.next).copied().unwrap_or(goal.position);
                *cmd = steer(&fd.params, limits, *pose, target);
            }
            FormationState::FRun | FormationState::FWait => *cmd = follow(fd, uav.id, *pose, limits, &packets, &mut ctx),
            FormationState::End => {}
        }
        if fd.radio_failed {
            radio.outbox.clear();
        }
    }
}

/// The UAV's radio id: its UAV id in one byte, 255 being broadcast.
fn radio_id(uav_id: u32) -> Option<u8> {
    u8::try_from(uav_id).ok().filter(|&i| i != BROADCAST)
}

/// Marks this tick's radar hits in the UAV's own map (made on first use, with the true map
/// beside it) and adds the last move's cost over the map as known and over the true map;
/// returns the changed cells, which also go to `CostMapChanges` for the recorder.
fn update_map(
    fd: &mut FieldDStarPlanner,
    hits: &[DVec2],
    (from, to): (DVec2, DVec2),
    learned: &mut CostMapChanges,
    ctx: &Ctx,
) -> Result<Vec<(usize, usize, f64)>, PlanError> {
    if fd.map.is_none() {
        let frame = GridFrame::covering(ctx.bounds.min, ctx.bounds.max, fd.params.cell_size);
        let (cost, rings) = (fd.params.obstacle_cost, fd.params.buffer_cells);
        fd.map = Some(RadarMap::try_new(frame, cost, rings)?);
        let reach = frame.cell;
        let signed_distance = |p| ctx.obstacles.nearest(p, reach).map_or(f64::INFINITY, |(_, d, _)| d);
        fd.truth = Some(RadarMap::of_obstacles(frame, cost, rings, signed_distance)?);
    }
    let Some(map) = fd.map.as_mut() else { return Ok(Vec::new()) };
    let changed = map.mark(hits);
    learned.origin = map.frame.origin;
    learned.cell = map.frame.cell;
    learned.cells.extend(changed.iter().map(|&(x, y, c)| (x as u32, y as u32, c)));
    // The flown track's cost over the map as known (the last tick's move).
    let mid = (from + to) * 0.5;
    let cells = from.distance(to) / map.frame.cell;
    fd.stats.flown_cost += map.cost_at(mid) * cells;
    if let Some(truth) = &fd.truth {
        fd.stats.true_cost += truth.cost_at(mid) * cells;
    }
    Ok(changed)
}

/// F_RUN / F_WAIT: take the leader's waypoints, fly to the assigned one, wait there; after
/// `leader_timeout` of silence, by `leader_loss`: switch to RUN and fly alone to the UAV's
/// own goal, or go back to INIT and re-elect.
fn follow(
    fd: &mut FieldDStarPlanner,
    uav_id: u32,
    pose: Pose,
    limits: &Limits,
    packets: &[Packet],
    ctx: &mut Ctx,
) -> ControlCommand {
    for pk in packets {
        if let Packet::Waypoint { waypoint, .. } = *pk {
            fd.assigned = Some(waypoint);
            fd.last_heard = ctx.tick;
            change_state(fd, FormationEvent::WaypointReceived, uav_id, ctx.tick, ctx.log);
        }
    }
    let silent_s = (ctx.tick - fd.last_heard) as f64 * ctx.dt_s;
    if silent_s > fd.params.leader_timeout {
        fd.stats.leader_losses += 1;
        match fd.params.leader_loss {
            LeaderLoss::FlyAlone => {
                // The documented safe behaviour: plan and fly to its own goal.
                fd.alone = true;
                let text = format!("no word from the leader for {silent_s:.1} s: flying to own goal; F_WAIT → RUN");
                ctx.log.push(ctx.tick, uav_id, EventKind::Note { source: "formation".into(), text });
                fd.state = FormationState::Run;
            }
            LeaderLoss::Reelect => {
                let text = format!("no word from the leader for {silent_s:.1} s: re-electing");
                ctx.log.push(ctx.tick, uav_id, EventKind::Note { source: "formation".into(), text });
                change_state(fd, FormationEvent::LeaderLost, uav_id, ctx.tick, ctx.log);
                fd.role = None;
                fd.assigned = None;
                fd.election = None;
                // The first round goes out next tick, in INIT, and is read the tick after.
                fd.election_began = ctx.tick + 1;
            }
        }
        return hold(limits);
    }
    match (fd.state, fd.assigned) {
        (FormationState::FRun, Some(wp)) => {
            if pose.position.distance(wp) < fd.params.waypoint_radius {
                change_state(fd, FormationEvent::WaypointReached, uav_id, ctx.tick, ctx.log);
            }
            steer(&fd.params, limits, pose, wp)
        }
        // Waiting: hold the heading at the slowest speed.
        _ => hold(limits),
    }
}

/// The buffer rings that keep a leader's followers clear of what it avoids: the widest
/// follower's offset across the leader's heading, in cells, rounded up, plus one; at most
/// [`MAX_BUFFER_CELLS`]. The leader's map never narrows below its `buffer_cells`.
fn formation_rings(followers: &BTreeMap<u8, DVec2>, cell: f64) -> u32 {
    let widest = followers.values().map(|o| o.y.abs()).fold(0.0, f64::max);
    ((libm::ceil(widest / cell) + 1.0).min(f64::from(MAX_BUFFER_CELLS))) as u32
}

/// Hold the heading at the slowest speed.
fn hold(limits: &Limits) -> ControlCommand {
    ControlCommand { speed_mps: limits.0.speed_min, turn_rate_radps: 0.0 }
}

fn steer(params: &FieldDStarParams, limits: &Limits, pose: Pose, target: DVec2) -> ControlCommand {
    let cruise = params.cruise_speed.clamp(limits.0.speed_min, limits.0.speed_max);
    track_waypoint(pose, target, cruise, limits.0.speed_min, params.heading_gain, params.slow_heading_error)
}

/// Decodes the inbox: packets for this UAV (or broadcast); malformed ones are dropped and
/// logged, never a panic.
fn receive(
    fd: &mut FieldDStarPlanner,
    id: u8,
    uav_id: u32,
    inbox: &mut Vec<(u32, Vec<u8>)>,
    ctx: &mut Ctx,
) -> Vec<Packet> {
    let mut out = vec![];
    for (from, bytes) in inbox.drain(..) {
        match Packet::decode(&bytes) {
            Ok(pk) => {
                let dst = match pk {
                    Packet::Election { destination, .. }
                    | Packet::InitialPosition { destination, .. }
                    | Packet::Waypoint { destination, .. } => destination,
                };
                if dst == id || dst == BROADCAST {
                    out.push(pk);
                }
            }
            Err(e) => {
                fd.stats.dropped_packets += 1;
                ctx.log.push(
                    ctx.tick,
                    uav_id,
                    EventKind::Note {
                        source: "radio".into(),
                        text: format!("dropped a malformed packet from UAV {from}: {e}"),
                    },
                );
            }
        }
    }
    out
}

/// One FloodMax round per tick (Algorithm 6): a round's messages are sent in one tick and
/// read in the next, so D rounds take D + 1 ticks. The formation's frame is the start pose
/// for the first election and the pose at the end of a re-election.
fn elect(
    fd: &mut FieldDStarPlanner,
    id: u8,
    uav_id: u32,
    (start, pose): (Pose, Pose),
    packets: &[Packet],
    out: &mut Vec<Vec<u8>>,
    ctx: &mut Ctx,
) {
    let fm = fd.election.get_or_insert_with(|| FloodMax::new(id, fd.params.election_rounds));
    if ctx.tick > fd.election_began {
        let seen: Vec<u8> = packets
            .iter()
            .filter_map(|pk| if let Packet::Election { max_id, .. } = *pk { Some(max_id) } else { None })
            .collect();
        if let Some(role) = fm.finish_round(&seen) {
            let frame = if fd.stats.elections == 0 { start } else { pose };
            if fd.stats.elections > 0 {
                fd.stats.time_without_leader_s += (ctx.tick - fd.last_heard) as f64 * ctx.dt_s;
            }
            fd.stats.elections += 1;
            fd.frame = Some(frame);
            fd.role = Some(role);
            change_state(fd, FormationEvent::Elected(role), uav_id, ctx.tick, ctx.log);
            if let Role::Follower { leader } = role {
                fd.last_heard = ctx.tick;
                out.push(
                    Packet::InitialPosition { source: id, destination: leader, position: frame.position }.encode(),
                );
            }
            return;
        }
    }
    out.push(Packet::Election { source: id, destination: BROADCAST, max_id: fm.outgoing() }.encode());
}

/// Applies a Table 3.1 transition and logs it; events that do not apply are ignored.
fn change_state(fd: &mut FieldDStarPlanner, e: FormationEvent, uav_id: u32, tick: u64, log: &mut EventLog) {
    if let Some(next) = transition(fd.state, e)
        && next != fd.state
    {
        let detail = match e {
            FormationEvent::Elected(Role::Leader) => " (elected leader)".to_string(),
            FormationEvent::Elected(Role::Follower { leader }) => format!(" (leader is UAV {leader})"),
            _ => String::new(),
        };
        log.push(
            tick,
            uav_id,
            EventKind::Note {
                source: "formation".into(),
                text: format!("{} → {}{detail}", state_name(fd.state), state_name(next)),
            },
        );
        fd.state = next;
    }
}

fn state_name(s: FormationState) -> &'static str {
    match s {
        FormationState::Init => "INIT",
        FormationState::Run => "RUN",
        FormationState::FRun => "F_RUN",
        FormationState::FWait => "F_WAIT",
        FormationState::End => "END",
    }
}

/// The waypoint tracker commands turn rate = heading_gain × heading error, so its command can
/// swing by heading_gain × turn_rate_max per second; a UAV whose rate of turn is slower lags
/// every correction and weaves until it crashes or runs out of ticks. Measured: with paper
/// 000's Table 6 limits (α_max 0.3 rad/s², ω_max 0.6 rad/s) and the default gain 2 /s, every
/// course crashed; with α_max ≥ 2 × 0.6 = 1.2 each arrived.
fn check_tracker_fits_limits(params: &FieldDStarParams, uav: &UavSpec<PlannerConfig>, path: &str, issues: &mut Issues) {
    let (alpha, omega, gain) = (uav.limits.turn_accel_max, uav.limits.turn_rate_max, params.heading_gain);
    let needed = gain * omega;
    if alpha.is_finite() && needed.is_finite() && alpha < needed {
        issues.push(
            format!("{path}.limits.turn_accel_max"),
            format!(
                "expected at least heading_gain × turn_rate_max = {} × {} = {} rad/s² for field_dstar's heading tracker, found {}: the UAV would weave behind its own corrections; raise turn_accel_max, or leave the fields out for field_dstar's own (paper 004's UAV: limits: (speed_min: 2, speed_max: 12, turn_rate_max: 1.2, accel_max: 4, turn_accel_max: 3))",
                sortie_engine::scenario::number(gain),
                sortie_engine::scenario::number(omega),
                sortie_engine::scenario::number(needed),
                sortie_engine::scenario::number(alpha)
            ),
        );
    }
}

/// The RUN state: (re)plan when the map changed, advance along the waypoints, send the
/// followers their slots.
#[allow(clippy::too_many_arguments)]
fn lead(
    fd: &mut FieldDStarPlanner,
    id: u8,
    uav_id: u32,
    pose: Pose,
    goal: &Goal,
    changed: &[(usize, usize, f64)],
    path: &mut PlannedPath,
    out: &mut Vec<Vec<u8>>,
    ctx: &mut Ctx,
) -> Result<(), String> {
    let Some(map) = &fd.map else { return Ok(()) };
    let frame = map.frame;
    let reason = match &fd.route {
        None => Some("initial plan".to_string()),
        Some(_) if !changed.is_empty() => Some(format!("{} cells changed", changed.len())),
        Some(_) => None,
    };
    if let Some(reason) = reason {
        let route = fd.route.get_or_insert_with(|| {
            GridRoute::new(
                fd.params.search,
                fd.params.extraction.into(),
                map.grid.clone(),
                frame.nearest_node(goal.position),
            )
        });
        // A route made just now already has the map; only later replans pass the changes.
        let changes: &[(usize, usize, f64)] = if reason == "initial plan" { &[] } else { changed };
        let clock = Stopwatch::start();
        let plan = route.plan(frame.nearest_node(pose.position), changes).map_err(|e| format!("no route: {e:?}"))?;
        ctx.wall.add(ctx.tick, clock.elapsed());
        let s = &mut fd.stats;
        s.replans += 1;
        s.expanded += plan.expanded;
        s.expanded_per_plan.push(Some(plan.expanded as f64));
        let mut points: Vec<DVec2> = plan.points.iter().map(|&c| frame.to_world(c)).collect();
        if let Some(last) = points.last_mut() {
            *last = goal.position;
        }
        if points.len() < 2 {
            // Start and goal share a node: one leg, to the goal.
            points.insert(0, pose.position);
        }
        fd.waypoints = points;
        fd.next = 1;
        path.replace(fd.waypoints.clone());
        ctx.log.push(ctx.tick, uav_id, EventKind::Replanned { planner: NAME.into(), reason });
    }
    // Advance past waypoints reached or passed (projection beyond the leg's end).
    while fd.next + 1 < fd.waypoints.len() {
        let (a, b) = (fd.waypoints[fd.next - 1], fd.waypoints[fd.next]);
        let passed = (pose.position - b).dot(b - a) > 0.0;
        if pose.position.distance(b) < fd.params.waypoint_radius || passed {
            fd.next += 1;
        } else {
            break;
        }
    }
    // Each follower's next waypoint: its offset rotated by the leg's heading, at the
    // leader's waypoint; sent when the waypoint changes and at least once a second.
    let u = fd.waypoints[fd.next];
    let v = fd.waypoints.get(fd.next + 1).copied().unwrap_or(u);
    let theta = leg_heading(u, v, leg_heading(fd.waypoints[fd.next - 1], u, pose.heading_rad));
    let heartbeat = (1.0 / ctx.dt_s).ceil() as u64;
    let due = match fd.last_sent {
        None => true,
        Some((n, rev, t)) => n != fd.next || rev != path.revision || ctx.tick - t >= heartbeat,
    };
    if due && !fd.followers.is_empty() {
        for (&f, &offset) in &fd.followers {
            out.push(Packet::Waypoint { source: id, destination: f, waypoint: slot(u, theta, offset) }.encode());
        }
        fd.last_sent = Some((fd.next, path.revision, ctx.tick));
    }
    Ok(())
}

/// Measure phase: formation error (distance of each follower from its slot beside the
/// leader's actual pose), and the planner's figures.
#[allow(clippy::type_complexity)]
pub fn measure_field_dstar(
    clock: Res<SimClock>,
    mut log: ResMut<EventLog>,
    mut metrics: ResMut<PlannerMetrics>,
    mut q: Query<(&Uav, &Pose, &StartPose, &FlightStatus, &mut FieldDStarPlanner)>,
) {
    // Each UAV's pose, the frame its formation offsets are taken in, and its status.
    let poses: BTreeMap<u32, (Pose, Pose, FlightStatus)> =
        q.iter().map(|(u, pose, start, st, fd)| (u.id, (*pose, fd.frame.unwrap_or(start.0), *st))).collect();
    let mut fleet: Vec<_> = q.iter_mut().collect();
    fleet.sort_by_key(|f| f.0.id);
    for (uav, pose, start, status, mut planner) in fleet {
        let fd = &mut *planner;
        if *status == FlightStatus::Arrived {
            change_state(fd, FormationEvent::GoalReached, uav.id, clock.tick, &mut log);
        }
        if let Some(leader) = fd.leader()
            && let Some(&(lp, ls, lst)) = poses.get(&u32::from(leader))
            && *status == FlightStatus::Flying
            && lst == FlightStatus::Flying
        {
            let offset = offset_in_leader_frame(ls, fd.frame.unwrap_or(start.0).position);
            let e = pose.position.distance(slot(lp.position, lp.heading_rad, offset));
            fd.stats.formation_sq_sum += e * e;
            fd.stats.formation_max = fd.stats.formation_max.max(e);
            fd.stats.formation_samples += 1;
        }
        let s = &fd.stats;
        let id = uav.id;
        metrics.set(id, "replans", f64::from(s.replans));
        metrics.set(id, "expanded_nodes", s.expanded as f64);
        metrics.set(id, "path_cost", s.flown_cost);
        metrics.set(id, "true_path_cost", s.true_cost);
        metrics.set(id, "dropped_packets", f64::from(s.dropped_packets));
        metrics.set(id, "elections", f64::from(s.elections));
        metrics.set(id, "leader_losses", f64::from(s.leader_losses));
        if s.elections > 1 {
            metrics.set(id, "time_without_leader_s", s.time_without_leader_s);
        }
        if s.formation_samples > 0 {
            metrics.set(id, "formation_error_rms", (s.formation_sq_sum / s.formation_samples as f64).sqrt());
            metrics.set(id, "formation_error_max", s.formation_max);
        }
        if s.expanded_per_plan.len() != s.curves_published {
            metrics.set_curve(id, "expanded_per_plan", s.expanded_per_plan.clone());
            fd.stats.curves_published = fd.stats.expanded_per_plan.len();
        }
    }
}

/// The `field_dstar` planner in the registry.
pub struct FieldDStar;

impl Planner for FieldDStar {
    const NAME: &'static str = NAME;
    /// Paper 004's UAV as `scenarios/paper004/` flies it (2–12 m/s, and the turn limits its
    /// heading tracker needs: `check_tracker_fits_limits`), for the `limits` fields a
    /// scenario does not write.
    const DEFAULT_LIMITS: Option<LimitsSpec> =
        Some(LimitsSpec { speed_min: 2.0, speed_max: 12.0, turn_rate_max: 1.2, accel_max: 4.0, turn_accel_max: 3.0, bank_max: None });
    const METRICS: &'static [MetricDecl] = &[
        MetricDecl::new("replans", "", "plans after the first (the map changed on the path)"),
        MetricDecl::new("expanded_nodes", "", "search nodes expanded over every plan").lower(),
        MetricDecl::new("path_cost", "", "cost of the flown track on the map as known when flown (cost × cells)")
            .lower()
            .flight(),
        MetricDecl::new("true_path_cost", "", "cost of the flown track on the true map (cost × cells)").lower().flight(),
        crate::planners::DROPPED_PACKETS,
        MetricDecl::new("elections", "", "leader elections the UAV took part in"),
        MetricDecl::new("leader_losses", "", "times the UAV lost its leader").lower().sum(),
        MetricDecl::new("time_without_leader_s", "s", "time flown without a leader after the first election")
            .lower()
            .flight(),
        MetricDecl::new("formation_error_rms", "m", "RMS distance from the UAV's slot behind its leader").lower().flight(),
        MetricDecl::new("formation_error_max", "m", "largest distance from the UAV's slot behind its leader")
            .lower()
            .max()
            .flight(),
    ];
    const CHANNELS: &'static [Channel] = &[COST_MAPS];
    type Params = FieldDStarParams;

    fn validate(params: &FieldDStarParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    /// Radio ids are UAV ids carried in 1 byte (255 is broadcast), the cost map is built from
    /// radar returns, and every `field_dstar` UAV keeps a grid over the whole world: their
    /// cells together are bounded by the grid limit.
    fn validate_uav(
        params: &FieldDStarParams,
        scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        check_cruise_speed(&format!("{path}.planner.FieldDStar.cruise_speed"), params.cruise_speed, uav, issues);
        check_tracker_fits_limits(params, uav, path, issues);
        let (min, max) = (scenario.world.min, scenario.world.max);
        let cells = |len: f64| libm::ceil(len / params.cell_size).max(1.0);
        let per_uav = cells(max.0 - min.0) * cells(max.1 - min.1);
        let fleet = scenario.uavs.iter().filter(|u| matches!(u.planner, PlannerConfig::FieldDStar(_))).count();
        // A world or cell size that is not finite counts as past the limit.
        if params.cell_size > 0.0 {
            let limit = issues.limits().grid_cells;
            issues.within_limit(
                &format!("{path}.planner.FieldDStar.cell_size"),
                &format!("grid cells (world / cell_size = {} per UAV, for {fleet} field_dstar UAVs)", count(per_uav)),
                per_uav * fleet as f64,
                limit,
            );
        }
        if uav.id > 254 {
            issues.push(
                format!("{path}.id"),
                format!("expected an id from 0 to 254 for field_dstar (its packets carry 1-byte ids), found {}", uav.id),
            );
        }
        if !uav.sensors.iter().any(|s| matches!(s, SensorSpec::Radar { .. })) {
            issues.push(
                format!("{path}.sensors"),
                "expected a Radar sensor: field_dstar builds its cost map from radar returns",
            );
        }
    }

    fn attach(params: &FieldDStarParams, uav: &mut EntityWorldMut) {
        let radio = Radio { deaf: params.deaf, ..Default::default() };
        let map = CostMapChanges { max_cost: params.obstacle_cost, ..Default::default() };
        uav.insert((FieldDStarPlanner::new(params.clone()), radio, map));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_field_dstar).measure(measure_field_dstar);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Malformed packets are dropped, counted and logged; good ones addressed elsewhere are
    /// ignored; nothing panics.
    #[test]
    fn malformed_packets_are_dropped_and_logged() {
        let bounds =
            WorldBounds { min: DVec2::ZERO, max: DVec2::splat(10.0), length_unit: "m".into(), uav_collisions: true };
        let mut log = EventLog::default();
        let mut wall = PlanningWallTime::default();
        let physics = PhysicsWorld::new(&[]);
        let mut ctx =
            Ctx { tick: 7, dt_s: 0.1, bounds: &bounds, obstacles: physics.obstacles(), log: &mut log, wall: &mut wall };
        let mut fd = FieldDStarPlanner::new(FieldDStarParams::default());
        let good = Packet::Waypoint { source: 3, destination: 1, waypoint: DVec2::new(1.0, 2.0) }.encode();
        let other = Packet::Waypoint { source: 3, destination: 2, waypoint: DVec2::new(1.0, 2.0) }.encode();
        let mut truncated = good.clone();
        truncated.truncate(10);
        let mut inbox = vec![(3, truncated), (3, vec![]), (3, other), (3, vec![9; 12]), (3, good.clone())];
        let got = receive(&mut fd, 1, 1, &mut inbox, &mut ctx);
        assert_eq!(got, vec![Packet::decode(&good).unwrap()]);
        assert!(inbox.is_empty());
        assert_eq!(fd.stats.dropped_packets, 3);
        let logged = log.drain_sorted();
        assert_eq!(logged.len(), 3);
        assert!(logged.iter().all(|e| matches!(&e.kind, EventKind::Note { source, .. } if source == "radio")));
    }
}
