//! sortie's own replay messages (schemas `sortie.*`), one definition for the recorder that
//! writes them and the readers (`sortie plot`) that parse them. Foxglove's message types are
//! in [`super::foxglove`] (JSON) and the `foxglove` crate (protobuf); events are
//! [`crate::events::SimEvent`].
//!
//! `/sortie/state` is written every recorded tick for every UAV, so it is protobuf (binary
//! doubles, no float formatting): [`UavStates`] below, with the schema [`uav_states_schema`]
//! describes as a `FileDescriptorSet` embedded in the replay, so any protobuf reader decodes
//! it (Foxglove Studio, `mcap-protobuf-support`) without sortie's code.

use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use prost::Message;
use prost::encoding::encoded_len_varint;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, EnumDescriptorProto, EnumValueDescriptorProto, FieldDescriptorProto, FileDescriptorProto,
    FileDescriptorSet,
};

use crate::components::FlightStatus;

/// The fleet's state after `tick` ticks (schema `sortie.UavStates`).
#[derive(Clone, PartialEq, Message)]
pub struct UavStates {
    #[prost(uint64, tag = "1")]
    pub tick: u64,
    #[prost(message, repeated, tag = "2")]
    pub uavs: Vec<UavState>,
}

/// One UAV's state on `/sortie/state` (schema `sortie.UavState`).
#[derive(Clone, Copy, PartialEq, Message)]
pub struct UavState {
    #[prost(uint32, tag = "1")]
    pub id: u32,
    #[prost(double, tag = "2")]
    pub x: f64,
    #[prost(double, tag = "3")]
    pub y: f64,
    /// Radians, counter-clockwise from +x.
    #[prost(double, tag = "4")]
    pub heading: f64,
    #[prost(double, tag = "5")]
    pub speed: f64,
    #[prost(double, tag = "6")]
    pub turn_rate: f64,
    /// A [`StatusCode`]; read it with [`UavState::flight_status`].
    #[prost(enumeration = "StatusCode", tag = "7")]
    pub status: i32,
}

/// `sortie.FlightStatus` on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, prost::Enumeration)]
#[repr(i32)]
pub enum StatusCode {
    Flying = 0,
    Arrived = 1,
    Crashed = 2,
}

impl From<FlightStatus> for StatusCode {
    fn from(s: FlightStatus) -> Self {
        match s {
            FlightStatus::Flying => StatusCode::Flying,
            FlightStatus::Arrived => StatusCode::Arrived,
            FlightStatus::Crashed => StatusCode::Crashed,
        }
    }
}

impl UavState {
    /// The status, or `None` for a code this build does not know (a hostile or newer file).
    pub fn flight_status(&self) -> Option<FlightStatus> {
        match StatusCode::try_from(self.status).ok()? {
            StatusCode::Flying => Some(FlightStatus::Flying),
            StatusCode::Arrived => Some(FlightStatus::Arrived),
            StatusCode::Crashed => Some(FlightStatus::Crashed),
        }
    }
}

/// The `FileDescriptorSet` of `sortie.UavStates` (schema encoding `protobuf`), built once.
/// It describes exactly the prost attributes above; `tools/mcap_check.py` decodes every
/// `/sortie/state` message with it and checks the positions against `/tf`.
pub fn uav_states_schema() -> &'static [u8] {
    static SCHEMA: OnceLock<Vec<u8>> = OnceLock::new();
    SCHEMA.get_or_init(|| {
        let one = Label::Optional;
        let states = DescriptorProto {
            name: Some("UavStates".to_owned()),
            field: vec![
                field("tick", 1, Type::Uint64, None, one),
                field("uavs", 2, Type::Message, Some(".sortie.UavState"), Label::Repeated),
            ],
            ..Default::default()
        };
        let state = DescriptorProto {
            name: Some("UavState".to_owned()),
            field: vec![
                field("id", 1, Type::Uint32, None, one),
                field("x", 2, Type::Double, None, one),
                field("y", 3, Type::Double, None, one),
                field("heading", 4, Type::Double, None, one),
                field("speed", 5, Type::Double, None, one),
                field("turn_rate", 6, Type::Double, None, one),
                field("status", 7, Type::Enum, Some(".sortie.FlightStatus"), one),
            ],
            ..Default::default()
        };
        sortie_file("sortie/UavStates.proto", vec![states, state])
    })
}

/// The fleet's state after `tick` ticks as columns (schema `sortie.FleetState`): the fleet
/// layout's `/sortie/fleet`. Entry i of every column is the i-th UAV in id order. Packed
/// columns are one length and the raw numbers each, so encoding is a copy and zstd meets
/// each coordinate column as one run of doubles instead of fields interleaved with tags.
#[derive(Clone, PartialEq, Message)]
pub struct FleetState {
    #[prost(uint64, tag = "1")]
    pub tick: u64,
    #[prost(uint32, repeated, tag = "2")]
    pub id: Vec<u32>,
    #[prost(double, repeated, tag = "3")]
    pub x: Vec<f64>,
    #[prost(double, repeated, tag = "4")]
    pub y: Vec<f64>,
    /// Radians, counter-clockwise from +x.
    #[prost(double, repeated, tag = "5")]
    pub heading: Vec<f64>,
    #[prost(double, repeated, tag = "6")]
    pub speed: Vec<f64>,
    #[prost(double, repeated, tag = "7")]
    pub turn_rate: Vec<f64>,
    /// [`StatusCode`]s.
    #[prost(enumeration = "StatusCode", repeated, tag = "8")]
    pub status: Vec<i32>,
}

impl FleetState {
    /// The columns of `rows` (in their order) after `tick` ticks.
    pub fn from_rows(tick: u64, rows: &[UavState]) -> Self {
        let column = |get: fn(&UavState) -> f64| rows.iter().map(get).collect();
        Self {
            tick,
            id: rows.iter().map(|r| r.id).collect(),
            x: column(|r| r.x),
            y: column(|r| r.y),
            heading: column(|r| r.heading),
            speed: column(|r| r.speed),
            turn_rate: column(|r| r.turn_rate),
            status: rows.iter().map(|r| r.status).collect(),
        }
    }

    /// The same state as rows, or `None` when the columns differ in length (a hostile file).
    pub fn to_rows(&self) -> Option<UavStates> {
        let n = self.id.len();
        let columns = [self.x.len(), self.y.len(), self.heading.len(), self.speed.len(), self.turn_rate.len()];
        if columns.iter().any(|&len| len != n) || self.status.len() != n {
            return None;
        }
        let uavs = (0..n)
            .map(|i| UavState {
                id: self.id[i],
                x: self.x[i],
                y: self.y[i],
                heading: self.heading[i],
                speed: self.speed[i],
                turn_rate: self.turn_rate[i],
                status: self.status[i],
            })
            .collect();
        Some(UavStates { tick: self.tick, uavs })
    }
}

/// The fleet's ids in id order, and their packed `id` column as it is written (field 2, the
/// varints): made once per fleet, shared by every recorded tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FleetIds {
    ids: Vec<u32>,
    column: Vec<u8>,
}

impl FleetIds {
    pub fn new(ids: Vec<u32>) -> Self {
        let mut column = Vec::new();
        if !ids.is_empty() {
            put_varints(&mut column, 2, &ids, |id| u64::from(*id));
        }
        Self { ids, column }
    }

    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// The numbers of [`FleetColumns`], in the order of `sortie.FleetState`'s fields 3 to 7.
pub const FLEET_VALUE_COLUMNS: usize = 5;

/// One recorded tick of `sortie.FleetState` as the recorder fills it, in one pass over the
/// fleet: its columns are the message's, so the writer copies them instead of gathering them
/// from rows. Every column has one entry per id. Dropped (on the writer's thread, once
/// written), it gives its memory back to the [`FleetColumnPool`] it came from.
#[derive(Debug)]
pub struct FleetColumns {
    tick: u64,
    ids: Arc<FleetIds>,
    /// x, y, heading, speed, turn rate: `ids.len()` values each, one column after another.
    values: Vec<f64>,
    /// [`StatusCode`]s.
    status: Vec<i32>,
    pool: FleetColumnPool,
}

impl FleetColumns {
    /// The state after `tick` ticks: `rows` gives the numbers and status of each UAV of `ids`
    /// in order (the first `ids.len()` of them), in memory from `pool`.
    pub fn from_rows(
        tick: u64,
        ids: Arc<FleetIds>,
        pool: &FleetColumnPool,
        rows: impl IntoIterator<Item = ([f64; FLEET_VALUE_COLUMNS], i32)>,
    ) -> Self {
        let n = ids.len();
        // A spare from the same fleet is already this long: nothing to clear or fill.
        let (mut values, mut status) = pool.take();
        values.resize(FLEET_VALUE_COLUMNS * n, 0.0);
        status.resize(n, 0);
        let (x, rest) = values.split_at_mut(n);
        let (y, rest) = rest.split_at_mut(n);
        let (heading, rest) = rest.split_at_mut(n);
        let (speed, turn_rate) = rest.split_at_mut(n);
        let columns = x.iter_mut().zip(y).zip(heading).zip(speed).zip(turn_rate).zip(&mut status);
        let mut filled = 0;
        for ((((((x, y), heading), speed), turn_rate), code), ([vx, vy, vh, vs, vt], s)) in columns.zip(rows) {
            (*x, *y, *heading, *speed, *turn_rate, *code) = (vx, vy, vh, vs, vt, s);
            filled += 1;
        }
        if filled < n {
            // Fewer rows than ids (the recorder never does this): zeros, not a spare's old numbers.
            values.chunks_exact_mut(n).for_each(|column| column[filled..].fill(0.0));
            status[filled..].fill(0);
        }
        Self { tick, ids, values, status, pool: pool.clone() }
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn ids(&self) -> &[u32] {
        self.ids.ids()
    }

    /// Column `k` of [`FLEET_VALUE_COLUMNS`] (0 x, 1 y, 2 heading, 3 speed, 4 turn rate).
    pub fn values(&self, k: usize) -> &[f64] {
        let n = self.ids.len();
        &self.values[k * n..(k + 1) * n]
    }

    pub fn status(&self) -> &[i32] {
        &self.status
    }

    /// The same columns as prost's message.
    pub fn to_message(&self) -> FleetState {
        FleetState {
            tick: self.tick,
            id: self.ids().to_vec(),
            x: self.values(0).to_vec(),
            y: self.values(1).to_vec(),
            heading: self.values(2).to_vec(),
            speed: self.values(3).to_vec(),
            turn_rate: self.values(4).to_vec(),
            status: self.status.clone(),
        }
    }
}

impl Drop for FleetColumns {
    fn drop(&mut self) {
        self.pool.give(std::mem::take(&mut self.values), std::mem::take(&mut self.status));
    }
}

/// Spare memory for [`FleetColumns`], shared by the recorder (which takes) and the columns it
/// made (which give back when dropped), so a run allocates its columns about as many times as
/// it has ticks in flight to the writer, not once a recorded tick. It keeps at most
/// [`FleetColumnPool::SPARES`] sets or [`FleetColumnPool::SPARE_BYTES`] of them, whichever is
/// more; only memory is reused, never numbers (every column is rewritten).
#[derive(Debug, Clone, Default)]
pub struct FleetColumnPool(Arc<Mutex<Spares>>);

#[derive(Debug, Default)]
struct Spares {
    sets: Vec<(Vec<f64>, Vec<i32>)>,
    bytes: usize,
}

impl FleetColumnPool {
    pub const SPARES: usize = 8;
    pub const SPARE_BYTES: usize = 8 << 20;

    /// A spare's columns (their old numbers, to be overwritten), or empty ones.
    fn take(&self) -> (Vec<f64>, Vec<i32>) {
        let mut spares = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        let Some((values, status)) = spares.sets.pop() else { return Default::default() };
        spares.bytes -= set_bytes(&values, &status);
        (values, status)
    }

    fn give(&self, values: Vec<f64>, status: Vec<i32>) {
        let bytes = set_bytes(&values, &status);
        let mut spares = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if spares.sets.len() < Self::SPARES || spares.bytes + bytes <= Self::SPARE_BYTES {
            spares.bytes += bytes;
            spares.sets.push((values, status));
        }
    }

    /// Spare sets held now.
    pub fn spares(&self) -> usize {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).sets.len()
    }
}

fn set_bytes(values: &Vec<f64>, status: &Vec<i32>) -> usize {
    values.capacity() * 8 + status.capacity() * 4
}

/// Appends `sortie.FleetState` of `columns` to `out`: byte for byte what prost writes for
/// [`FleetColumns::to_message`] (tested), the id column as [`FleetIds`] keeps it and each
/// number column one copy, so a recorded tick pays neither prost's per-value buffer checks
/// nor a gathering of rows into columns.
pub fn encode_fleet_columns(columns: &FleetColumns, out: &mut Vec<u8>) {
    if columns.tick != 0 {
        put_varint(out, 1 << 3); // field 1, varint
        put_varint(out, columns.tick);
    }
    if columns.ids.is_empty() {
        return;
    }
    out.extend_from_slice(&columns.ids.column);
    for (k, tag) in (0..FLEET_VALUE_COLUMNS).zip(3..) {
        put_doubles(out, tag, columns.values(k));
    }
    // An enum is an int32 on the wire: a negative one is ten bytes, as prost writes it.
    put_varints(out, 8, &columns.status, |s| i64::from(*s) as u64);
}

/// Appends `sortie.UavStates` to `out`: byte for byte what prost writes for `states` (tested),
/// written here because prost's derived encoder calls its varint writer out of line for every
/// field of every UAV, which made `/sortie/state` the per-UAV layout's costliest message to
/// encode. proto3: a field equal to its default (0, 0.0 or -0.0) is left out.
pub fn encode_uav_states(states: &UavStates, out: &mut Vec<u8>) {
    if states.tick != 0 {
        put_varint(out, 1 << 3);
        put_varint(out, states.tick);
    }
    for u in &states.uavs {
        let doubles = [u.x, u.y, u.heading, u.speed, u.turn_rate];
        let id_len = if u.id == 0 { 0 } else { 1 + encoded_len_varint(u64::from(u.id)) };
        let status = i64::from(u.status) as u64;
        let status_len = if u.status == 0 { 0 } else { 1 + encoded_len_varint(status) };
        let len = id_len + doubles.iter().filter(|v| **v != 0.0).count() * 9 + status_len;
        put_packed_key(out, 2, len);
        if u.id != 0 {
            put_varint(out, 1 << 3);
            put_varint(out, u64::from(u.id));
        }
        for (field, v) in (2u64..).zip(doubles) {
            if v != 0.0 {
                out.push(((field << 3) | 1) as u8); // fixed64
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        if u.status != 0 {
            put_varint(out, 7 << 3);
            put_varint(out, status);
        }
    }
}

/// Protobuf's base-128 varint (prost's `encode_varint`, generic over its buffer trait, ran
/// out of line at ~40 instructions a call in the profile of these per-UAV loops).
fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// The key of a length-delimited field.
fn put_packed_key(out: &mut Vec<u8>, tag: u32, len: usize) {
    put_varint(out, (u64::from(tag) << 3) | 2);
    put_varint(out, len as u64);
}

/// A packed column of varints: key, byte length, the values.
fn put_varints<T>(out: &mut Vec<u8>, tag: u32, column: &[T], value: impl Fn(&T) -> u64) {
    let len: usize = column.iter().map(|c| encoded_len_varint(value(c))).sum();
    put_packed_key(out, tag, len);
    if len == column.len() {
        // Every value below 128 (statuses, small ids): one byte each.
        out.extend(column.iter().map(|c| value(c) as u8));
        return;
    }
    for c in column {
        put_varint(out, value(c));
    }
}

/// A packed column of doubles: key, byte length, 8 little-endian bytes a value (on a
/// little-endian machine, the column's memory as it is).
fn put_doubles(out: &mut Vec<u8>, tag: u32, column: &[f64]) {
    put_packed_key(out, tag, 8 * column.len());
    if cfg!(target_endian = "little") {
        out.extend_from_slice(bytemuck::cast_slice(column));
    } else {
        out.extend(column.iter().flat_map(|v| v.to_le_bytes()));
    }
}

/// The `FileDescriptorSet` of `sortie.FleetState` (proto3: its repeated numbers are packed,
/// as prost writes them), built once.
pub fn fleet_state_schema() -> &'static [u8] {
    static SCHEMA: OnceLock<Vec<u8>> = OnceLock::new();
    SCHEMA.get_or_init(|| {
        let many = Label::Repeated;
        let fleet = DescriptorProto {
            name: Some("FleetState".to_owned()),
            field: vec![
                field("tick", 1, Type::Uint64, None, Label::Optional),
                field("id", 2, Type::Uint32, None, many),
                field("x", 3, Type::Double, None, many),
                field("y", 4, Type::Double, None, many),
                field("heading", 5, Type::Double, None, many),
                field("speed", 6, Type::Double, None, many),
                field("turn_rate", 7, Type::Double, None, many),
                field("status", 8, Type::Enum, Some(".sortie.FlightStatus"), many),
            ],
            ..Default::default()
        };
        sortie_file("sortie/FleetState.proto", vec![fleet])
    })
}

fn field(name: &str, number: i32, kind: Type, type_name: Option<&str>, label: Label) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.to_owned()),
        number: Some(number),
        label: Some(label as i32),
        r#type: Some(kind as i32),
        type_name: type_name.map(str::to_owned),
        json_name: Some(name.to_owned()),
        ..Default::default()
    }
}

/// A proto3 file of package `sortie` with `messages` and the `FlightStatus` enum, encoded.
fn sortie_file(name: &str, messages: Vec<DescriptorProto>) -> Vec<u8> {
    let value = |name: &str, number: i32| EnumValueDescriptorProto {
        name: Some(name.to_owned()),
        number: Some(number),
        ..Default::default()
    };
    let status = EnumDescriptorProto {
        name: Some("FlightStatus".to_owned()),
        value: vec![value("FLYING", 0), value("ARRIVED", 1), value("CRASHED", 2)],
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some(name.to_owned()),
        package: Some("sortie".to_owned()),
        message_type: messages,
        enum_type: vec![status],
        syntax: Some("proto3".to_owned()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// One UAV's frame on `/tf`: `world` → `uav/<id>`, at (x, y), turned by `heading`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavFrame {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

/// The fleet's `/tf` at one time: seconds and nanoseconds of its timestamp, and the frames in
/// id order.
#[derive(Debug, Clone, PartialEq)]
pub struct UavFrames {
    pub sec: u32,
    pub nsec: u32,
    pub frames: Vec<UavFrame>,
}

/// Appends `foxglove.FrameTransforms` of `frames` to `out`: for each UAV a transform stamped
/// `sec`.`nsec` from `parent` to `uav/<id>`, translated to (x, y, 0) and rotated about z by the
/// heading (quaternion (0, 0, sin h/2, cos h/2), `libm::sincos`). Byte for byte what prost
/// writes for the same `FrameTransforms` (tested): written here because prost's derived
/// encoder, with a frame-id string per UAV, was ~3/4 of what a per-UAV tick's recording cost.
pub fn encode_uav_frames(frames: &UavFrames, parent: &str, out: &mut Vec<u8>) {
    let mut stamp = Vec::with_capacity(12);
    put_uint_field(&mut stamp, 1, u64::from(frames.sec));
    put_uint_field(&mut stamp, 2, u64::from(frames.nsec));
    let mut child = String::with_capacity(16);
    for f in &frames.frames {
        child.clear();
        push_uav_frame(&mut child, f.id);
        let (sin, cos) = libm::sincos(f.heading * 0.5);
        let translation = [f.x, f.y, 0.0];
        let rotation = [0.0, 0.0, sin, cos];
        let len = 2
            + stamp.len()
            + string_field_len(parent)
            + string_field_len(&child)
            + 2
            + doubles_len(&translation)
            + 2
            + doubles_len(&rotation);
        put_packed_key(out, 1, len);
        put_packed_key(out, 1, stamp.len());
        out.extend_from_slice(&stamp);
        put_string_field(out, 2, parent);
        put_string_field(out, 3, &child);
        put_packed_key(out, 4, doubles_len(&translation));
        put_double_fields(out, &translation);
        put_packed_key(out, 5, doubles_len(&rotation));
        put_double_fields(out, &rotation);
    }
}

/// A proto3 varint field, left out when 0.
fn put_uint_field(out: &mut Vec<u8>, tag: u32, v: u64) {
    if v != 0 {
        put_varint(out, u64::from(tag) << 3);
        put_varint(out, v);
    }
}

/// A proto3 string field's bytes (none when empty; the keys and lengths here are one byte:
/// frame ids are short).
fn string_field_len(s: &str) -> usize {
    if s.is_empty() { 0 } else { 1 + encoded_len_varint(s.len() as u64) + s.len() }
}

fn put_string_field(out: &mut Vec<u8>, tag: u32, s: &str) {
    if !s.is_empty() {
        put_packed_key(out, tag, s.len());
        out.extend_from_slice(s.as_bytes());
    }
}

/// Doubles as fields 1, 2, … of a message, each left out when it equals 0.0 (or -0.0).
fn doubles_len(values: &[f64]) -> usize {
    values.iter().filter(|v| **v != 0.0).count() * 9
}

fn put_double_fields(out: &mut Vec<u8>, values: &[f64]) {
    for (field, v) in (1u64..).zip(values) {
        if *v != 0.0 {
            out.push(((field << 3) | 1) as u8); // fixed64
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// Appends the frame of UAV `id` (`uav/<id>`) to `out`: the one naming of a UAV's frame.
pub fn push_uav_frame(out: &mut String, id: u32) {
    // `itoa`, not `write!`: the writer names every UAV's frame at every recorded tick, and
    // the formatting machinery cost ~140 instructions a name.
    out.push_str("uav/");
    out.push_str(itoa::Buffer::new().format(id));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `/tf` as the recorder built it with prost before `encode_uav_frames`.
    fn frames_by_prost(frames: &UavFrames, parent: &str) -> Vec<u8> {
        use ::foxglove::messages as pb;
        let transforms = frames
            .frames
            .iter()
            .map(|f| {
                let (sin, cos) = libm::sincos(f.heading * 0.5);
                pb::FrameTransform {
                    timestamp: Some(pb::Timestamp::new(frames.sec, frames.nsec)),
                    parent_frame_id: parent.to_owned(),
                    child_frame_id: format!("uav/{}", f.id),
                    translation: Some(pb::Vector3 { x: f.x, y: f.y, z: 0.0 }),
                    rotation: Some(pb::Quaternion { x: 0.0, y: 0.0, z: sin, w: cos }),
                }
            })
            .collect();
        pb::FrameTransforms { transforms }.encode_to_vec()
    }

    #[test]
    fn uav_frames_are_the_bytes_prost_writes() {
        let frame = |id, x, y, heading| UavFrame { id, x, y, heading };
        let fleets = [
            vec![],
            vec![frame(0, 0.0, 0.0, 0.0)],
            vec![frame(1, -0.0, 12.5, -0.0), frame(7, 3.25, -0.0, std::f64::consts::PI)],
            vec![frame(42, 1e300, -1e-300, 2.0 * std::f64::consts::PI), frame(u32::MAX, f64::NAN, 4.0, -1.0)],
            (0..300u32)
                .map(|i| frame(i * 37, f64::from(i) * 0.1 - 3.0, f64::from(i), f64::from(i) * 0.01 - 1.5))
                .collect(),
        ];
        for frames in fleets {
            for (sec, nsec) in [(0, 0), (0, 100_000_000), (3, 0), (59, 999_999_999), (u32::MAX, 1)] {
                let fleet = UavFrames { sec, nsec, frames: frames.clone() };
                // The world frame, none, and a parent long enough for two-byte lengths.
                for parent in ["world", "", &"p".repeat(200)] {
                    let mut mine = Vec::new();
                    encode_uav_frames(&fleet, parent, &mut mine);
                    let n = frames.len();
                    assert!(mine == frames_by_prost(&fleet, parent), "{n} frames at {sec}.{nsec} from {parent:?}");
                }
            }
        }
    }

    #[test]
    fn a_state_round_trips_through_protobuf() {
        let st = UavStates {
            tick: 7,
            uavs: vec![UavState {
                id: 3,
                x: 1.5,
                y: -2.25,
                heading: 0.1,
                speed: 40.0,
                turn_rate: -0.01,
                status: StatusCode::Crashed as i32,
            }],
        };
        let back = UavStates::decode(st.encode_to_vec().as_slice()).unwrap();
        assert_eq!(back, st);
        assert_eq!(back.uavs[0].flight_status(), Some(FlightStatus::Crashed));
    }

    #[test]
    fn fleet_columns_read_back_as_the_same_rows() {
        let fleet = FleetState {
            tick: 4,
            id: vec![2, 5],
            x: vec![1.0, -3.5],
            y: vec![0.25, 8.0],
            heading: vec![0.1, -2.0],
            speed: vec![15.0, 0.0],
            turn_rate: vec![0.0, 0.3],
            status: vec![StatusCode::Flying as i32, StatusCode::Arrived as i32],
        };
        let back = FleetState::decode(fleet.encode_to_vec().as_slice()).unwrap();
        let rows = back.to_rows().unwrap();
        assert_eq!(rows.tick, 4);
        assert_eq!(
            rows.uavs[1],
            UavState { id: 5, x: -3.5, y: 8.0, heading: -2.0, speed: 0.0, turn_rate: 0.3, status: 1 }
        );
        // Packed: each column is one key and one length, then 8 bytes a UAV.
        assert_eq!(fleet.encode_to_vec().len(), 2 + (2 + 2) + 5 * (2 + 16) + (2 + 2));
    }

    #[test]
    fn the_fleet_encoder_writes_prosts_bytes() {
        let row = |i: u32| UavState {
            id: i * 300,
            x: f64::from(i) * 1.25 - 7.0,
            y: -f64::from(i) / 3.0,
            heading: libm::sin(f64::from(i)),
            speed: if i.is_multiple_of(2) { 0.0 } else { 40.0 },
            turn_rate: if i == 3 { f64::NAN } else { -0.0 },
            status: (i % 3) as i32,
        };
        let pool = FleetColumnPool::default();
        for (tick, rows) in [
            (0, vec![]),
            (9, vec![]),
            (0, vec![row(1)]),
            (123_456_789, (0..70).map(row).collect::<Vec<_>>()),
            (1, vec![UavState { status: -4, ..row(2) }]),
            (u64::MAX, vec![UavState { id: u32::MAX, x: 1e300, y: -1e-300, ..row(5) }, row(0)]),
            (2, (0..3).map(row).collect()),
        ] {
            let ids = Arc::new(FleetIds::new(rows.iter().map(|r| r.id).collect()));
            let columns = FleetColumns::from_rows(
                tick,
                ids,
                &pool,
                rows.iter().map(|r| ([r.x, r.y, r.heading, r.speed, r.turn_rate], r.status)),
            );
            let mut mine = Vec::new();
            encode_fleet_columns(&columns, &mut mine);
            let by_prost = FleetState::from_rows(tick, &rows).encode_to_vec();
            assert!(mine == by_prost, "tick {tick}, {} rows", rows.len());
            assert!(columns.to_message().to_rows().unwrap().uavs.iter().zip(&rows).all(|(a, b)| {
                a.id == b.id && a.x.to_bits() == b.x.to_bits() && a.turn_rate.to_bits() == b.turn_rate.to_bits()
            }));
            drop(columns);
            assert_eq!(pool.spares(), 1, "the columns' memory is back for the next tick");
        }
    }

    #[test]
    fn a_reused_spare_never_shows_its_old_numbers() {
        let pool = FleetColumnPool::default();
        let ids = Arc::new(FleetIds::new(vec![1, 2, 3]));
        drop(FleetColumns::from_rows(1, Arc::clone(&ids), &pool, [([7.0; FLEET_VALUE_COLUMNS], 2); 3]));
        assert_eq!(pool.spares(), 1);
        // One row for three ids: the other two are zeros, not tick 1's sevens.
        let short = FleetColumns::from_rows(2, ids, &pool, [([1.0; FLEET_VALUE_COLUMNS], 1)]);
        assert_eq!(pool.spares(), 0, "the spare was taken");
        for k in 0..FLEET_VALUE_COLUMNS {
            assert_eq!(short.values(k), [1.0, 0.0, 0.0]);
        }
        assert_eq!(short.status(), [1, 0, 0]);
    }

    #[test]
    fn the_pool_keeps_at_most_eight_sets_or_eight_mebibytes() {
        let pool = FleetColumnPool::default();
        // Tiny sets: as many as fit in 8 MiB.
        let tiny = Arc::new(FleetIds::new(vec![1]));
        let many: Vec<_> =
            (0..20).map(|t| FleetColumns::from_rows(t, Arc::clone(&tiny), &pool, [([0.5; 5], 0)])).collect();
        drop(many);
        assert_eq!(pool.spares(), 20);
        // 1.3 MB sets: eight, though eight are past 8 MiB.
        let big = Arc::new(FleetIds::new((0..30_000).collect()));
        let rows = || (0..30_000).map(|i| ([f64::from(i); 5], 0));
        let pool = FleetColumnPool::default();
        let sets: Vec<_> = (0..10).map(|t| FleetColumns::from_rows(t, Arc::clone(&big), &pool, rows())).collect();
        drop(sets);
        assert_eq!(pool.spares(), FleetColumnPool::SPARES);
    }

    #[test]
    fn the_state_encoder_writes_prosts_bytes() {
        let row = |i: u32| UavState {
            id: i * 150,
            x: if i.is_multiple_of(3) { 0.0 } else { f64::from(i) * 1.25 - 7.0 },
            y: if i % 4 == 1 { -0.0 } else { -f64::from(i) / 3.0 },
            heading: libm::sin(f64::from(i)),
            speed: if i.is_multiple_of(2) { 0.0 } else { 40.0 },
            turn_rate: if i == 5 { f64::NAN } else { 1e-300 * f64::from(i) },
            status: (i % 3) as i32,
        };
        for states in [
            UavStates { tick: 0, uavs: vec![] },
            UavStates { tick: 3, uavs: vec![UavState::default()] },
            UavStates { tick: 1 << 40, uavs: (0..70).map(row).collect() },
            UavStates { tick: 2, uavs: vec![UavState { status: -1, id: u32::MAX, ..row(1) }] },
        ] {
            let mut mine = Vec::new();
            encode_uav_states(&states, &mut mine);
            assert_eq!(mine, states.encode_to_vec(), "tick {}", states.tick);
        }
    }

    #[test]
    fn fleet_columns_of_different_lengths_are_refused() {
        let fleet = FleetState { id: vec![1, 2], x: vec![0.0], ..Default::default() };
        assert_eq!(fleet.to_rows(), None);
    }

    #[test]
    fn the_fleet_schema_declares_every_column_repeated() {
        let set = FileDescriptorSet::decode(fleet_state_schema()).unwrap();
        let fleet = &set.file[0].message_type[0];
        assert_eq!(fleet.name(), "FleetState");
        let columns: Vec<(&str, i32)> = fleet.field.iter().skip(1).map(|f| (f.name(), f.number())).collect();
        assert_eq!(
            columns,
            [("id", 2), ("x", 3), ("y", 4), ("heading", 5), ("speed", 6), ("turn_rate", 7), ("status", 8)]
        );
        assert!(fleet.field.iter().skip(1).all(|f| f.label() == Label::Repeated));
    }

    #[test]
    fn an_unknown_status_code_is_none_not_a_guess() {
        let st = UavState { status: 9, ..Default::default() };
        assert_eq!(st.flight_status(), None);
    }

    #[test]
    fn the_schema_names_every_field_of_the_message() {
        let set = FileDescriptorSet::decode(uav_states_schema()).unwrap();
        let file = &set.file[0];
        assert_eq!(file.package(), "sortie");
        let names: Vec<&str> = file.message_type[1].field.iter().map(|f| f.name()).collect();
        assert_eq!(names, ["id", "x", "y", "heading", "speed", "turn_rate", "status"]);
        // A message with every field non-default uses every tag the schema declares.
        let st = UavState { id: 1, x: 1.0, y: 1.0, heading: 1.0, speed: 1.0, turn_rate: 1.0, status: 1 };
        let bytes = st.encode_to_vec();
        let mut tags = Vec::new();
        let mut buf = bytes.as_slice();
        while !buf.is_empty() {
            let key = prost::encoding::decode_varint(&mut buf).unwrap();
            tags.push((key >> 3) as i32);
            let wire = key & 7;
            let skip = if wire == 1 { 8 } else { prost::encoding::decode_varint(&mut buf).map(|_| 0).unwrap() };
            buf = &buf[skip..];
        }
        let declared: Vec<i32> = file.message_type[1].field.iter().map(|f| f.number()).collect();
        assert_eq!(tags, declared);
    }
}
