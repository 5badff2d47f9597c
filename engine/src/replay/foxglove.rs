//! Foxglove's well-known message types (JSON encoding), field for field as the published
//! schemas in `schemas/foxglove.*.json` require them. Only what sortie writes as JSON is here
//! (the protobuf channels use the `foxglove` crate's types). They serialise for the recorder
//! and deserialise for the readers (`sortie plot`), one definition.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// `time` / `duration`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default, PartialEq)]
pub struct Time {
    pub sec: u64,
    pub nsec: u32,
}

impl Time {
    pub fn from_ns(ns: u64) -> Self {
        Self { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3 {
    pub fn xy(p: DVec2, z: f64) -> Self {
        Self { x: p.x, y: p.y, z }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quaternion {
    pub const IDENTITY: Self = Self { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// Rotation by `yaw` radians about +z.
    pub fn yaw(yaw: f64) -> Self {
        Self { x: 0.0, y: 0.0, z: libm::sin(yaw * 0.5), w: libm::cos(yaw * 0.5) }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    pub const IDENTITY: Self = Self { position: Vector3 { x: 0.0, y: 0.0, z: 0.0 }, orientation: Quaternion::IDENTITY };

    pub fn planar(p: DVec2, yaw: f64, z: f64) -> Self {
        Self { position: Vector3::xy(p, z), orientation: Quaternion::yaw(yaw) }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl Color {
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Self { r, g, b, a }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    pub pose: Pose,
    pub shaft_length: f64,
    pub shaft_diameter: f64,
    pub head_length: f64,
    pub head_diameter: f64,
    pub color: Color,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CubePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// `foxglove.LineType`, written as its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    Strip = 0,
    Loop = 1,
    List = 2,
}

impl Serialize for LineType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

impl<'de> Deserialize<'de> for LineType {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match u8::deserialize(d)? {
            0 => Ok(LineType::Strip),
            1 => Ok(LineType::Loop),
            2 => Ok(LineType::List),
            n => Err(serde::de::Error::custom(format!("expected a line type 0, 1 or 2, found {n}"))),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: LineType,
    pub pose: Pose,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

impl LinePrimitive {
    /// A world-frame polyline at height `z`, thickness in pixels.
    pub fn planar(kind: LineType, points: &[DVec2], z: f64, thickness_px: f64, color: Color) -> Self {
        Self {
            kind,
            pose: Pose::IDENTITY,
            thickness: thickness_px,
            scale_invariant: true,
            points: points.iter().map(|p| Vector3::xy(*p, z)).collect(),
            color,
            colors: Vec::new(),
            indices: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TextPrimitive {
    pub pose: Pose,
    pub billboard: bool,
    pub font_size: f64,
    pub scale_invariant: bool,
    pub color: Color,
    pub text: String,
}

/// `foxglove.SceneEntity`. Every array is required by the schema, so all are present.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    /// Zero: stays until replaced or deleted.
    pub lifetime: Time,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Vec<ArrowPrimitive>,
    pub cubes: Vec<CubePrimitive>,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub texts: Vec<TextPrimitive>,
    /// sortie draws no meshes; always empty.
    pub models: Vec<serde_json::Value>,
}

impl SceneEntity {
    pub fn new(timestamp_ns: u64, frame_id: impl Into<String>, id: impl Into<String>) -> Self {
        Self {
            timestamp: Time::from_ns(timestamp_ns),
            frame_id: frame_id.into(),
            id: id.into(),
            lifetime: Time::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    /// 0 = MATCHING_ID, 1 = ALL.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

impl SceneEntityDeletion {
    /// Deletes every entity of the channel (applied before the update's entities).
    pub fn all(timestamp_ns: u64) -> Self {
        Self { timestamp: Time::from_ns(timestamp_ns), kind: 1, id: String::new() }
    }
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}
