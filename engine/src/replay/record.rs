//! The record phase: ECS systems that turn the world's state into replay messages.
//!
//! They append to [`ReplayBuffer`]; the run loop moves the buffer into the MCAP writer after
//! every tick, so the writer itself never lives in the ECS. Every query result is sorted by
//! UAV id (and sensor index) before it becomes bytes, and no `Entity` is ever written.

use std::collections::BTreeMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::DVec2;

use super::foxglove::{self as fg, *};
use ::foxglove::messages as pb;

use super::ReplayLayout;
use super::messages::{FleetColumnPool, FleetColumns, FleetIds, StatusCode, UavFrame, UavFrames, UavState, UavStates};
use super::{OutMessage, Payload, Topic};
use crate::components::Pose;
use crate::components::*;
use crate::events::EventLog;
use crate::geometry::ObstacleShape;

/// Messages produced this tick, plus what the recorder remembers between ticks.
#[derive(Resource, Debug)]
pub struct ReplayBuffer {
    pub messages: Vec<OutMessage>,
    layout: ReplayLayout,
    /// Per UAV, in id order (the order of every fleet-wide message).
    fleet: Vec<UavRecord>,
    /// Per-UAV layout: the rows of `/sortie/state`, kept between ticks with one entry per UAV
    /// in id order, so a recorded tick rewrites numbers in place.
    states: UavStates,
    /// Fleet layout: the fleet's ids, and the columns of the last recorded tick (the view
    /// draws them; the next tick reuses their memory once the writer is done with them).
    fleet_ids: Arc<FleetIds>,
    last_columns: Option<Arc<FleetColumns>>,
    column_pool: FleetColumnPool,
    recorded_ticks: u64,
    /// When the record phase that is running records (see [`ReplayBuffer::now`]).
    now: RecordTime,
    /// Fleet layout: the time of the last recorded state, while its view is unpublished.
    view_pending: Option<u64>,
}

/// When a record phase records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordTime {
    /// Ticks completed (0 in the bake).
    pub ticks_done: u64,
    /// The messages' log time, ns.
    pub time_ns: u64,
    /// Whether this tick is on the recording rate (`every_k_ticks`); the bake's is.
    pub on_rate: bool,
}

/// What the recorder remembers of one UAV.
#[derive(Debug)]
struct UavRecord {
    id: u32,
    status: FlightStatus,
    /// Points flown since the last trail segment.
    trail_pending: Vec<DVec2>,
    trail_segments: u32,
    plan_revision: Option<u32>,
}

impl ReplayBuffer {
    pub fn new(layout: ReplayLayout) -> Self {
        Self {
            messages: Vec::new(),
            layout,
            fleet: Vec::new(),
            states: UavStates::default(),
            fleet_ids: Arc::default(),
            last_columns: None,
            column_pool: FleetColumnPool::default(),
            recorded_ticks: 0,
            now: RecordTime { ticks_done: 0, time_ns: 0, on_rate: true },
            view_pending: None,
        }
    }

    /// When the running record phase records: the bake's at t = 0, a tick's at its end. The
    /// engine's recorder sets it before the services' and planners' recorders run, so every
    /// channel of a tick carries the same time and follows the same recording rate.
    pub fn now(&self) -> RecordTime {
        self.now
    }

    /// Appends a message on a declared channel.
    pub fn push_json(&mut self, channel: super::Channel, time_ns: u64, value: &impl serde::Serialize) {
        self.messages.push(OutMessage::json(Topic::Extra(channel), time_ns, value));
    }

    /// The layout this run records (fixed when the buffer is made).
    pub fn layout(&self) -> ReplayLayout {
        self.layout
    }

    pub fn take(&mut self) -> Vec<OutMessage> {
        std::mem::take(&mut self.messages)
    }

    /// Fleet layout: publishes the view of the last recorded state.
    fn publish_view(&mut self) {
        if let (Some(t), Some(columns)) = (self.view_pending.take(), &self.last_columns) {
            self.messages.push(fleet_view(columns, t));
        }
    }

    /// Publishes every pending trail point (called once more when the run ends), and in the
    /// fleet layout the view of the last recorded state, so the replay ends where the run did.
    pub fn flush_trails(&mut self, time_ns: u64) {
        self.publish_view();
        let mut update = pb::SceneUpdate::default();
        for uav in &mut self.fleet {
            uav.trail_segment(time_ns, &mut update);
        }
        if !update.entities.is_empty() {
            self.messages.push(OutMessage { topic: Topic::Trails, log_time_ns: time_ns, data: Payload::Scene(update) });
        }
    }

    /// Keeps one record per UAV, in the order of `fleet` (sorted by id). The fleet never
    /// changes during a run, so after the first tick this is one comparison per UAV.
    fn align(&mut self, fleet: &[FleetRow]) {
        let same = self.fleet.len() == fleet.len() && self.fleet.iter().zip(fleet).all(|(r, (u, ..))| r.id == u.id);
        if same {
            return;
        }
        let mut old: BTreeMap<u32, UavRecord> = self.fleet.drain(..).map(|r| (r.id, r)).collect();
        self.fleet = fleet
            .iter()
            .map(|(u, _, _, status, _)| {
                old.remove(&u.id).unwrap_or(UavRecord {
                    id: u.id,
                    status: **status,
                    trail_pending: Vec::new(),
                    trail_segments: 0,
                    plan_revision: None,
                })
            })
            .collect();
        self.states.uavs = fleet.iter().map(|(u, ..)| UavState { id: u.id, ..Default::default() }).collect();
        self.fleet_ids = Arc::new(FleetIds::new(fleet.iter().map(|(u, ..)| u.id).collect()));
        self.last_columns = None;
    }
}

impl UavRecord {
    fn trail_segment(&mut self, time_ns: u64, update: &mut pb::SceneUpdate) {
        let points = &mut self.trail_pending;
        if points.len() < 2 {
            return;
        }
        let id = entity_id("trail", self.id, self.trail_segments);
        self.trail_segments += 1;
        update.entities.push(line_entity(time_ns, id, pb::line_primitive::Type::LineStrip, points, 0.5, 2.0, TRAIL));
        let last = *points.last().expect("at least two points");
        points.clear();
        points.push(last);
    }
}

pub const WORLD_FRAME: &str = "world";
const OBSTACLE: Color = Color::rgba(0.55, 0.55, 0.6, 0.9);
const BOUNDS: Color = Color::rgba(0.9, 0.9, 0.9, 1.0);
const UAV_FLYING: Color = Color::rgba(0.2, 0.6, 1.0, 1.0);
const UAV_ARRIVED: Color = Color::rgba(0.2, 0.85, 0.3, 1.0);
const UAV_CRASHED: Color = Color::rgba(1.0, 0.2, 0.2, 1.0);
const TRAIL: Color = Color::rgba(0.2, 0.6, 1.0, 0.8);
const PLAN: Color = Color::rgba(1.0, 0.75, 0.1, 0.9);
const SENSOR: Color = Color::rgba(0.6, 1.0, 0.6, 0.35);
const BEAM: Color = Color::rgba(1.0, 0.4, 0.8, 0.7);
const GOAL: Color = Color::rgba(0.2, 0.85, 0.3, 0.8);

/// The frame of a UAV in `/tf` and in its frame-locked entities.
pub fn uav_frame(id: u32) -> String {
    let mut frame = String::new();
    super::messages::push_uav_frame(&mut frame, id);
    frame
}

/// Everything the per-tick recorder reads.
#[derive(SystemParam)]
pub struct RecordInputs<'w, 's> {
    clock: Res<'w, SimClock>,
    options: Res<'w, RecordingOptions>,
    events: ResMut<'w, EventLog>,
    buffer: ResMut<'w, ReplayBuffer>,
    uavs: Query<
        'w,
        's,
        (&'static Uav, &'static Pose, &'static Control, &'static FlightStatus, Option<&'static PlannedPath>),
    >,
    radars: Query<'w, 's, (&'static Sensor, &'static Radar, &'static RadarScan)>,
    fans: Query<'w, 's, (&'static Sensor, &'static RayFan, &'static RayFanScan)>,
}

/// Bake phase: the static world (bounds, obstacles, goals, UAV bodies and sensor
/// footprints) at t = 0.
pub fn record_world(
    bounds: Res<WorldBounds>,
    obstacles: Query<&Obstacle>,
    uavs: Query<(&Uav, &Goal, &Children)>,
    sensors: Query<(&Sensor, Option<&RangeDisc>, Option<&Radar>, Option<&RayFan>)>,
    mut buffer: ResMut<ReplayBuffer>,
) {
    let mut world = SceneUpdate::default();
    let mut b = SceneEntity::new(0, WORLD_FRAME, "bounds");
    let corners =
        [bounds.min, DVec2::new(bounds.max.x, bounds.min.y), bounds.max, DVec2::new(bounds.min.x, bounds.max.y)];
    b.lines.push(LinePrimitive::planar(LineType::Loop, &corners, 0.0, 2.0, BOUNDS));
    world.entities.push(b);
    let mut obs: Vec<&Obstacle> = obstacles.iter().collect();
    obs.sort_by_key(|o| o.id);
    for o in obs {
        world.entities.push(obstacle_entity(o));
    }
    buffer.messages.push(OutMessage::json(Topic::World, 0, &world));

    let mut fleet: Vec<(&Uav, &Goal, &Children)> = uavs.iter().collect();
    fleet.sort_by_key(|(u, _, _)| u.id);
    let mut update = SceneUpdate::default();
    for (uav, goal, children) in fleet {
        let mut footprints = Vec::new();
        let mut mounted: Vec<_> = children.iter().filter_map(|c| sensors.get(c).ok()).collect();
        mounted.sort_by_key(|(s, ..)| s.index);
        for (_, disc, radar, fan) in mounted {
            if let Some(d) = disc {
                footprints.push(LinePrimitive::planar(
                    LineType::Loop,
                    &circle(DVec2::ZERO, d.range_m, 48),
                    0.2,
                    1.0,
                    SENSOR,
                ));
            }
            if let Some(r) = radar {
                footprints.push(LinePrimitive::planar(LineType::Loop, &wedge(r.range_m, r.fov_rad), 0.2, 1.0, SENSOR));
            }
            if let Some(f) = fan {
                footprints.push(LinePrimitive::planar(LineType::Loop, &wedge(f.range_m, f.fov_rad), 0.2, 1.0, SENSOR));
            }
        }
        if buffer.layout == ReplayLayout::PerUav {
            update.entities.push(uav_entity(0, uav, FlightStatus::Flying, footprints));
        }
        let mut g = SceneEntity::new(0, WORLD_FRAME, format!("goal/{}", uav.id));
        g.lines.push(LinePrimitive::planar(LineType::Loop, &circle(goal.position, goal.tolerance, 24), 0.1, 2.0, GOAL));
        g.arrows.push(ArrowPrimitive {
            pose: fg::Pose::planar(goal.position, goal.heading_rad, 0.1),
            shaft_length: goal.tolerance,
            shaft_diameter: goal.tolerance * 0.1,
            head_length: goal.tolerance * 0.4,
            head_diameter: goal.tolerance * 0.3,
            color: GOAL,
        });
        update.entities.push(g);
    }
    buffer.messages.push(OutMessage::json(Topic::Uavs, 0, &update));
}

/// Bake phase: the state at t = 0 (after the bake planned).
pub fn record_initial_state(inputs: RecordInputs) {
    record_state(inputs, 0, 0);
}

/// Record phase of every tick.
pub fn record_tick(inputs: RecordInputs) {
    let (done, t) = (inputs.clock.tick + 1, inputs.clock.next_ns());
    record_state(inputs, done, t);
}

fn record_state(mut inp: RecordInputs, ticks_done: u64, t: u64) {
    // Events are recorded as they happen, whatever the recording rate.
    for e in inp.events.drain_sorted() {
        inp.buffer.messages.push(OutMessage::json(Topic::Events, t, &e));
    }
    // Gathered by `for_each`, which walks bevy's tables densely (`collect` pays `next` a UAV).
    let mut fleet = Vec::with_capacity(inp.uavs.iter().len());
    inp.uavs.iter().for_each(|row| fleet.push(row));
    if !fleet.is_sorted_by_key(|(u, ..)| u.id) {
        fleet.sort_by_key(|(u, ..)| u.id);
    }
    let buffer = &mut *inp.buffer;
    buffer.align(&fleet);
    let on_rate = ticks_done.is_multiple_of(u64::from(inp.options.0.every_k_ticks));
    if on_rate {
        buffer.recorded_ticks += 1;
    }
    buffer.now = RecordTime { ticks_done, time_ns: t, on_rate };
    record_poses(buffer, &fleet, on_rate, inp.options.0.trail_every, ticks_done, t);
    record_plans(buffer, &fleet, t);
    if !on_rate {
        return;
    }
    if buffer.layout == ReplayLayout::PerUav {
        record_trails(buffer, &fleet, inp.options.0.trail_every, t);
    }
    if inp.options.0.detections {
        record_detections(&inp.radars, &inp.fans, buffer, &fleet, t);
    }
}

/// One recorded UAV: id, pose, control, status, plan.
type FleetRow<'a> = (&'a Uav, &'a Pose, &'a Control, &'a FlightStatus, Option<&'a PlannedPath>);

/// Transforms and states at the recording rate, and at once when a status changed (crash,
/// arrival), with the body recoloured; in the fleet layout, its columns and point cloud.
fn record_poses(
    buffer: &mut ReplayBuffer,
    fleet: &[FleetRow],
    on_rate: bool,
    view_every: u32,
    ticks_done: u64,
    t: u64,
) {
    if buffer.layout == ReplayLayout::Fleet {
        let mut changed = false;
        for (record, (_, _, _, status, _)) in buffer.fleet.iter_mut().zip(fleet) {
            changed |= record.status != **status;
            record.status = **status;
        }
        if on_rate || changed {
            record_fleet(buffer, fleet, ticks_done, t);
            // The view: the first recorded tick and every `view_every`-th after it (a crash or
            // an arrival shows at the next one; `/sortie/fleet` and the events have it at once).
            buffer.view_pending = Some(t);
            if on_rate && (buffer.recorded_ticks - 1).is_multiple_of(u64::from(view_every)) {
                buffer.publish_view();
            }
        }
        return;
    }
    let mut recolour = SceneUpdate::default();
    for (record, (uav, _, _, status, _)) in buffer.fleet.iter_mut().zip(fleet) {
        if record.status != **status {
            record.status = **status;
            recolour.entities.push(uav_entity(t, uav, **status, Vec::new()));
        }
    }
    if on_rate || !recolour.entities.is_empty() {
        let stamp = timestamp(t);
        let frames = fleet
            .iter()
            .map(|(u, p, ..)| UavFrame { id: u.id, x: p.position.x, y: p.position.y, heading: p.heading_rad })
            .collect();
        // Encoded by the writer (`Payload`).
        let data = Payload::Transforms(UavFrames { sec: stamp.sec(), nsec: stamp.nsec(), frames });
        buffer.messages.push(OutMessage { topic: Topic::Transforms, log_time_ns: t, data });
        buffer.states.tick = ticks_done;
        fill_states(&mut buffer.states.uavs, fleet);
        let data = Payload::UavStates(buffer.states.clone());
        buffer.messages.push(OutMessage { topic: Topic::State, log_time_ns: t, data });
    }
    if !recolour.entities.is_empty() {
        buffer.messages.push(OutMessage::json(Topic::Uavs, t, &recolour));
    }
}

/// Rewrites each UAV's row of `/sortie/state` in place (`states` is in `fleet`'s order).
fn fill_states(states: &mut [UavState], fleet: &[FleetRow]) {
    for (st, (_, p, c, s, _)) in states.iter_mut().zip(fleet) {
        st.x = p.position.x;
        st.y = p.position.y;
        st.heading = p.heading_rad;
        st.speed = c.speed_mps;
        st.turn_rate = c.turn_rate_radps;
        st.status = StatusCode::from(**s) as i32;
    }
}

/// The fleet layout's data: `/sortie/fleet`, the fleet's columns, filled in one pass over the
/// fleet (the writer encodes them: `Payload`).
fn record_fleet(buffer: &mut ReplayBuffer, fleet: &[FleetRow], ticks_done: u64, t: u64) {
    // Let go of the last tick's columns first: if the writer has too, they are the spare this
    // tick fills (always, when the writer runs on this thread).
    buffer.last_columns = None;
    let rows = fleet.iter().map(|(_, p, c, s, _)| {
        ([p.position.x, p.position.y, p.heading_rad, c.speed_mps, c.turn_rate_radps], StatusCode::from(**s) as i32)
    });
    let columns = FleetColumns::from_rows(ticks_done, Arc::clone(&buffer.fleet_ids), &buffer.column_pool, rows);
    let columns = Arc::new(columns);
    buffer.last_columns = Some(Arc::clone(&columns));
    buffer.messages.push(OutMessage { topic: Topic::Fleet, log_time_ns: t, data: Payload::FleetState(columns) });
}

/// The fleet layout's view at `t`: the `/fleet` point cloud of the columns last recorded (x, y
/// as f32 — a picture; the columns keep the f64 — and status as u8 a point, for Foxglove's
/// colour-by).
fn fleet_view(columns: &FleetColumns, t: u64) -> OutMessage {
    let (xs, ys) = (columns.values(0), columns.values(1));
    let mut data = vec![0; xs.len() * FLEET_POINT_STRIDE as usize];
    for (point, ((x, y), status)) in
        data.chunks_exact_mut(FLEET_POINT_STRIDE as usize).zip(xs.iter().zip(ys).zip(columns.status()))
    {
        point[0..4].copy_from_slice(&(*x as f32).to_le_bytes());
        point[4..8].copy_from_slice(&(*y as f32).to_le_bytes());
        point[8] = *status as u8;
    }
    let cloud = pb::PointCloud {
        timestamp: Some(timestamp(t)),
        frame_id: WORLD_FRAME.to_owned(),
        pose: Some(pb::Pose {
            position: Some(pb::Vector3 { x: 0.0, y: 0.0, z: 0.0 }),
            orientation: Some(pb::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
        }),
        point_stride: FLEET_POINT_STRIDE,
        fields: fleet_point_fields(),
        data: data.into(),
    };
    OutMessage::protobuf(Topic::FleetPoints, t, &cloud)
}

/// Bytes per point of `/fleet`: x, y (f32), status (u8), little-endian, unaligned.
pub const FLEET_POINT_STRIDE: u32 = 9;

fn fleet_point_fields() -> Vec<pb::PackedElementField> {
    use pb::packed_element_field::NumericType;
    let field = |name: &str, offset: u32, kind: NumericType| pb::PackedElementField {
        name: name.to_owned(),
        offset,
        r#type: kind as i32,
    };
    vec![
        field("x", 0, NumericType::Float32),
        field("y", 4, NumericType::Float32),
        field("status", 8, NumericType::Uint8),
    ]
}

/// Sim time as a protobuf timestamp, whose seconds are a `u32`: beyond 2³² s (136 years,
/// which only a run of millions of ticks near the 1 000 s `dt` bound reaches) they saturate.
/// The messages' log times (u64 ns) stay exact.
fn timestamp(t_ns: u64) -> pb::Timestamp {
    let t = Time::from_ns(t_ns);
    pb::Timestamp::new(u32::try_from(t.sec).unwrap_or(u32::MAX), t.nsec)
}

/// Planned paths, when they change.
fn record_plans(buffer: &mut ReplayBuffer, fleet: &[FleetRow], t: u64) {
    let mut plans = SceneUpdate::default();
    for (record, (uav, _, _, _, plan)) in buffer.fleet.iter_mut().zip(fleet) {
        let Some(plan) = plan else { continue };
        if record.plan_revision != Some(plan.revision) {
            record.plan_revision = Some(plan.revision);
            let mut e = SceneEntity::new(t, WORLD_FRAME, format!("plan/{}", uav.id));
            e.lines.push(LinePrimitive::planar(LineType::Strip, &plan.points, 0.3, 2.0, PLAN));
            plans.entities.push(e);
        }
    }
    if !plans.entities.is_empty() {
        buffer.messages.push(OutMessage::json(Topic::Plans, t, &plans));
    }
}

/// Trail points at the recording rate; a segment every `trail_every` recorded ticks, and at
/// once when a UAV settles.
fn record_trails(buffer: &mut ReplayBuffer, fleet: &[FleetRow], trail_every: u32, t: u64) {
    let publish = buffer.recorded_ticks.is_multiple_of(u64::from(trail_every));
    let mut trails = pb::SceneUpdate::default();
    for (record, (_, pose, _, status, _)) in buffer.fleet.iter_mut().zip(fleet) {
        let settled = **status != FlightStatus::Flying;
        if settled && record.trail_pending.len() == 1 {
            continue; // already flushed at the moment it settled
        }
        record.trail_pending.push(pose.position);
        if publish || settled {
            record.trail_segment(t, &mut trails);
        }
    }
    if !trails.entities.is_empty() {
        buffer.messages.push(OutMessage { topic: Topic::Trails, log_time_ns: t, data: Payload::Scene(trails) });
    }
}

fn record_detections(
    radars: &Query<(&Sensor, &Radar, &RadarScan)>,
    fans: &Query<(&Sensor, &RayFan, &RayFanScan)>,
    buffer: &mut ReplayBuffer,
    fleet: &[FleetRow],
    t: u64,
) {
    // `fleet` is sorted by UAV id (record_state sorts it), so a binary search finds each pose.
    let pose_of = |id: u32| fleet.binary_search_by_key(&id, |(u, ..)| u.id).ok().map(|i| *fleet[i].1);
    let mut beams: Vec<(u32, u32, Vec<DVec2>)> = Vec::new();
    for (s, _, scan) in radars.iter() {
        let Some(p) = pose_of(s.uav_id) else { continue };
        let pts = scan
            .returns
            .iter()
            .flat_map(|r| [p.position, p.position + beam_direction(p.heading_rad, r.azimuth_rad) * r.range_m])
            .collect();
        beams.push((s.uav_id, s.index, pts));
    }
    for (s, fan, scan) in fans.iter() {
        let Some(p) = pose_of(s.uav_id) else { continue };
        let n = scan.ranges_m.len() as u32;
        let pts = scan
            .ranges_m
            .iter()
            .enumerate()
            .filter(|(_, r)| **r < fan.range_m)
            .flat_map(|(i, r)| {
                let a = beam_azimuth(i as u32, n, fan.fov_rad);
                [p.position, p.position + beam_direction(p.heading_rad, a) * *r]
            })
            .collect();
        beams.push((s.uav_id, s.index, pts));
    }
    if beams.is_empty() {
        return;
    }
    beams.sort_by_key(|(u, i, _)| (*u, *i));
    let mut update = pb::SceneUpdate::default();
    for (uav, index, pts) in beams {
        let id = entity_id("detections", uav, index);
        update.entities.push(line_entity(t, id, pb::line_primitive::Type::LineList, &pts, 0.4, 1.0, BEAM));
    }
    buffer.messages.push(OutMessage { topic: Topic::Detections, log_time_ns: t, data: Payload::Scene(update) });
}

/// `<kind>/<uav>/<k>`: the id of a UAV's trail segment (k its number) or of a sensor's
/// detections (k the sensor's index), with itoa: `format!` was a tenth of what recording a
/// per-UAV run cost its thread.
fn entity_id(kind: &str, uav: u32, k: u32) -> String {
    let mut id = String::with_capacity(kind.len() + 22);
    id.push_str(kind);
    id.push('/');
    id.push_str(itoa::Buffer::new().format(uav));
    id.push('/');
    id.push_str(itoa::Buffer::new().format(k));
    id
}

/// A world-frame polyline entity in protobuf (the channels written every recorded tick), the
/// same shape [`LinePrimitive::planar`] gives the JSON channels: height `z`, thickness in
/// pixels, one colour.
fn line_entity(
    t: u64,
    id: String,
    kind: pb::line_primitive::Type,
    points: &[DVec2],
    z: f64,
    thickness_px: f64,
    color: Color,
) -> pb::SceneEntity {
    let line = pb::LinePrimitive {
        r#type: kind as i32,
        pose: Some(pb::Pose {
            position: Some(pb::Vector3 { x: 0.0, y: 0.0, z: 0.0 }),
            orientation: Some(pb::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
        }),
        thickness: thickness_px,
        scale_invariant: true,
        points: points.iter().map(|p| pb::Point3 { x: p.x, y: p.y, z }).collect(),
        color: Some(pb::Color { r: color.r, g: color.g, b: color.b, a: color.a }),
        ..Default::default()
    };
    pb::SceneEntity {
        timestamp: Some(timestamp(t)),
        frame_id: WORLD_FRAME.to_owned(),
        id,
        lines: vec![line],
        ..Default::default()
    }
}

fn uav_entity(t: u64, uav: &Uav, status: FlightStatus, footprints: Vec<LinePrimitive>) -> SceneEntity {
    let color = match status {
        FlightStatus::Flying => UAV_FLYING,
        FlightStatus::Arrived => UAV_ARRIVED,
        FlightStatus::Crashed => UAV_CRASHED,
    };
    let r = uav.radius;
    let mut e = SceneEntity::new(t, uav_frame(uav.id), format!("uav/{}", uav.id));
    e.frame_locked = true;
    e.cylinders.push(CylinderPrimitive {
        pose: fg::Pose::planar(DVec2::ZERO, 0.0, 0.0),
        size: Vector3 { x: 2.0 * r, y: 2.0 * r, z: 0.5 * r },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    });
    let len = (4.0 * r).max(5.0);
    e.arrows.push(ArrowPrimitive {
        pose: fg::Pose::planar(DVec2::ZERO, 0.0, 0.5 * r),
        shaft_length: len * 0.7,
        shaft_diameter: len * 0.08,
        head_length: len * 0.3,
        head_diameter: len * 0.2,
        color,
    });
    e.texts.push(TextPrimitive {
        pose: fg::Pose::planar(DVec2::new(0.0, 2.0 * r), 0.0, r),
        billboard: true,
        font_size: 12.0,
        scale_invariant: true,
        color,
        text: format!("UAV {}", uav.id),
    });
    e.lines = footprints;
    e.metadata.push(KeyValuePair { key: "status".to_owned(), value: format!("{status:?}").to_lowercase() });
    e
}

fn obstacle_entity(o: &Obstacle) -> SceneEntity {
    let mut e = SceneEntity::new(0, WORLD_FRAME, format!("obstacle/{}", o.id));
    const H: f64 = 10.0;
    match &o.shape {
        ObstacleShape::Circle { center, radius } => e.cylinders.push(CylinderPrimitive {
            pose: fg::Pose::planar(*center, 0.0, H * 0.5),
            size: Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: H },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: OBSTACLE,
        }),
        ObstacleShape::Rect { center, half_extents, angle } => e.cubes.push(CubePrimitive {
            pose: fg::Pose::planar(*center, *angle, H * 0.5),
            size: Vector3 { x: 2.0 * half_extents.x, y: 2.0 * half_extents.y, z: H },
            color: OBSTACLE,
        }),
        ObstacleShape::Polygon { points } => {
            let fan: Vec<Vector3> = (1..points.len() - 1)
                .flat_map(|i| [points[0], points[i], points[i + 1]])
                .map(|p| Vector3::xy(p, 0.0))
                .collect();
            e.triangles.push(TriangleListPrimitive {
                pose: fg::Pose::IDENTITY,
                points: fan,
                color: OBSTACLE,
                colors: Vec::new(),
                indices: Vec::new(),
            });
        }
    }
    e.lines.push(LinePrimitive::planar(LineType::Loop, &o.shape.outline(48), 0.05, 1.5, OBSTACLE));
    e.metadata.push(KeyValuePair { key: "obstacle_id".to_owned(), value: o.id.to_string() });
    e
}

/// `n` points on the circle of centre `c` and radius `r` (a closed loop's vertices).
pub fn circle(c: DVec2, r: f64, n: usize) -> Vec<DVec2> {
    ObstacleShape::Circle { center: c, radius: r }.outline(n)
}

/// A sensor's field-of-view outline in the UAV frame (+x = heading).
fn wedge(range: f64, fov: f64) -> Vec<DVec2> {
    if fov >= std::f64::consts::TAU - 1e-9 {
        return circle(DVec2::ZERO, range, 48);
    }
    let n = 24;
    let mut pts = vec![DVec2::ZERO];
    pts.extend((0..=n).map(|i| beam_direction(0.0, beam_azimuth(i, n + 1, fov)) * range));
    pts
}
