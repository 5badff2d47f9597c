//! sortie's own replay messages (schemas `sortie.*`), one definition for the recorder that
//! writes them and the readers (`sortie plot`) that parse them. Foxglove's message types are
//! in [`super::foxglove`] (JSON) and the `foxglove` crate (protobuf); events are
//! [`crate::events::SimEvent`].
//!
//! `/sortie/state` is written every recorded tick for every UAV, so it is protobuf (binary
//! doubles, no float formatting): [`UavStates`] below, with the schema [`uav_states_schema`]
//! describes as a `FileDescriptorSet` embedded in the replay, so any protobuf reader decodes
//! it (Foxglove Studio, `mcap-protobuf-support`) without sortie's code.

use std::sync::OnceLock;

use prost::Message;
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
        let field = |name: &str, number: i32, kind: Type, type_name: Option<&str>, label: Label| FieldDescriptorProto {
            name: Some(name.to_owned()),
            number: Some(number),
            label: Some(label as i32),
            r#type: Some(kind as i32),
            type_name: type_name.map(str::to_owned),
            json_name: Some(name.to_owned()),
            ..Default::default()
        };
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
            name: Some("sortie/UavStates.proto".to_owned()),
            package: Some("sortie".to_owned()),
            message_type: vec![states, state],
            enum_type: vec![status],
            syntax: Some("proto3".to_owned()),
            ..Default::default()
        };
        FileDescriptorSet { file: vec![file] }.encode_to_vec()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
