//! The ECS data model: components on UAV, sensor and obstacle entities, and the world
//! resources. Behaviour lives in `sortie-systems`; this file only says what the state is.

use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::Serialize;

use crate::geometry::ObstacleShape;
use crate::scenario::{LimitsSpec, RecordingSpec};

/// A UAV. `id` is the scenario's stable id: sort by it wherever order reaches the state.
#[derive(Component, Debug, Clone, Copy)]
pub struct Uav {
    pub id: u32,
    /// Body radius for collisions and clearance, m.
    pub radius: f64,
}

/// Planar pose: position and heading (rad, counter-clockwise from +x, wrapped to (−π, π]).
#[derive(Component, Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    pub position: DVec2,
    pub heading_rad: f64,
}

/// The control applied last tick: what the unicycle integrates (paper 000 §2's u_k).
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Control {
    pub speed_mps: f64,
    pub turn_rate_radps: f64,
}

/// What the planner asks for this tick; the control phase clamps it to [`Limits`].
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ControlCommand {
    pub speed_mps: f64,
    pub turn_rate_radps: f64,
}

/// Kinematic limits, clamped every tick.
#[derive(Component, Debug, Clone, Copy)]
pub struct Limits(pub LimitsSpec);

impl Limits {
    /// Standard gravity, m/s², for the bank-angle bound of paper 000 §2.
    pub const G: f64 = 9.806_65;

    /// The largest |ω| allowed at speed `v`: `turn_rate_max`, and `g·tan θ_max / v` when a
    /// bank angle is given (paper 000 §2, r_min ≤ v / (g tan θ_max) read as ω ≤ g tan θ_max / v).
    pub fn turn_rate_max_at(&self, speed_mps: f64) -> f64 {
        match self.0.bank_max {
            Some(bank) if speed_mps > 0.0 => self.0.turn_rate_max.min(Self::G * libm::tan(bank) / speed_mps),
            _ => self.0.turn_rate_max,
        }
    }

    /// Minimum turning radius at speed `v`: v / ω_max(v).
    pub fn min_turn_radius_at(&self, speed_mps: f64) -> f64 {
        speed_mps / self.turn_rate_max_at(speed_mps)
    }
}

/// Where the UAV is going.
#[derive(Component, Debug, Clone, Copy)]
pub struct Goal {
    pub position: DVec2,
    pub heading_rad: f64,
    /// Arrival radius, m.
    pub tolerance: f64,
}

/// Where the UAV started (planners that bake from the start read this).
#[derive(Component, Debug, Clone, Copy)]
pub struct StartPose(pub Pose);

/// Flight status. A UAV that arrived or crashed no longer moves or collides.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightStatus {
    Flying,
    Arrived,
    Crashed,
}

/// The path a planner intends to fly, for recording and plots. `revision` increases on
/// every replan, so the recorder publishes only changes.
#[derive(Component, Debug, Clone, Default)]
pub struct PlannedPath {
    pub points: Vec<DVec2>,
    pub revision: u32,
}

impl PlannedPath {
    pub fn replace(&mut self, points: Vec<DVec2>) {
        self.points = points;
        self.revision += 1;
    }
}

/// An obstacle. `id` is its index in the resolved obstacle list.
#[derive(Component, Debug, Clone)]
pub struct Obstacle {
    pub id: u32,
    pub shape: ObstacleShape,
}

/// A sensor entity, mounted on its UAV through bevy's `ChildOf`. `index` is its position in
/// the UAV's `sensors` list: stable, unlike `Entity`.
#[derive(Component, Debug, Clone, Copy)]
pub struct Sensor {
    pub uav_id: u32,
    pub index: u32,
}

/// Range-disc sensor: every obstacle within `range_m`.
#[derive(Component, Debug, Clone, Copy)]
pub struct RangeDisc {
    pub range_m: f64,
}

/// One obstacle seen by a range disc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObstacleDetection {
    pub obstacle_id: u32,
    /// Distance from the UAV centre to the obstacle boundary (0 inside).
    pub distance_m: f64,
    /// Closest boundary point, world frame.
    pub closest: DVec2,
}

/// The latest range-disc reading, sorted by obstacle id.
#[derive(Component, Debug, Clone, Default)]
pub struct RangeReading {
    pub detections: Vec<ObstacleDetection>,
}

/// Radar (paper 004 §2.2): `beams` rays over `fov_rad` centred on the heading.
#[derive(Component, Debug, Clone, Copy)]
pub struct Radar {
    pub range_m: f64,
    pub fov_rad: f64,
    pub beams: u32,
}

/// One radar return: range and azimuth of a detected boundary point. Azimuth follows paper
/// 004 §2.2.1: the angle α from the heading to the target, positive clockwise, so the target
/// lies at world angle γ = β − α (eq. 2.8's γ, β the heading).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RadarReturn {
    pub range_m: f64,
    pub azimuth_rad: f64,
}

/// The latest radar scan, in beam order (left to right).
#[derive(Component, Debug, Clone, Default)]
pub struct RadarScan {
    pub returns: Vec<RadarReturn>,
}

/// Ray fan: `rays` rays over `fov_rad`.
#[derive(Component, Debug, Clone, Copy)]
pub struct RayFan {
    pub range_m: f64,
    pub fov_rad: f64,
    pub rays: u32,
}

/// The latest ray-fan reading: one range per ray, `range_m` where nothing was hit.
#[derive(Component, Debug, Clone, Default)]
pub struct RayFanScan {
    pub ranges_m: Vec<f64>,
}

/// World rectangle and length label.
#[derive(Resource, Debug, Clone)]
pub struct WorldBounds {
    pub min: DVec2,
    pub max: DVec2,
    pub length_unit: String,
    pub uav_collisions: bool,
}

impl WorldBounds {
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}

/// Simulation time: an integer tick counter and an integer step in nanoseconds. Time is
/// never accumulated in floating point.
#[derive(Resource, Debug, Clone, Copy)]
pub struct SimClock {
    /// The tick being run (0 for the first step).
    pub tick: u64,
    pub dt_ns: u64,
}

impl SimClock {
    /// dt in seconds, for the arithmetic of the step.
    pub fn dt_s(&self) -> f64 {
        self.dt_ns as f64 * 1e-9
    }

    /// Time at the start of the current tick, ns.
    pub fn now_ns(&self) -> u64 {
        self.tick * self.dt_ns
    }

    /// Time at the end of the current tick (the state the tick produces), ns.
    pub fn next_ns(&self) -> u64 {
        (self.tick + 1) * self.dt_ns
    }
}

/// The run's seed, for systems that open random streams lazily.
#[derive(Resource, Debug, Clone, Copy)]
pub struct RunSeed(pub u64);

/// Recording options, read by the record phase.
#[derive(Resource, Debug, Clone)]
pub struct RecordingOptions(pub RecordingSpec);

/// A fault that stops the run: raised by any system, checked by the run loop after each
/// tick. The first fault wins.
#[derive(Resource, Debug, Default)]
pub struct Fault(pub Option<FaultKind>);

/// Why a run was stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultKind {
    #[error("non-finite {quantity} for UAV {uav_id} at tick {tick}")]
    NonFinite { tick: u64, uav_id: u32, quantity: &'static str },
    #[error("planner {planner} failed for UAV {uav_id}: {message}")]
    Planner { uav_id: u32, planner: &'static str, message: String },
}

impl Fault {
    pub fn raise(&mut self, kind: FaultKind) {
        if self.0.is_none() {
            self.0 = Some(kind);
        }
    }
}

/// Azimuth of beam `i` of `n` spread over `fov_rad`, in the paper-004 convention (positive
/// clockwise from the heading): from −fov/2 (leftmost) to +fov/2 (rightmost); a single beam
/// looks straight ahead. Shared by sensing and recording so both agree on every ray.
pub fn beam_azimuth(i: u32, n: u32, fov_rad: f64) -> f64 {
    if n <= 1 { 0.0 } else { fov_rad * (f64::from(i) / f64::from(n - 1) - 0.5) }
}

/// World direction of a ray at `azimuth` (clockwise) from `heading`: γ = β − α (paper 004
/// eq. 2.8), so the direction is (cos γ, sin γ).
pub fn beam_direction(heading_rad: f64, azimuth_rad: f64) -> DVec2 {
    let gamma = heading_rad - azimuth_rad;
    DVec2::new(libm::cos(gamma), libm::sin(gamma))
}

/// The pose before this tick's integration (for swept collision tests and path length).
#[derive(Component, Debug, Clone, Copy)]
pub struct PreviousPose(pub Pose);

/// A lower bound on the distance from a UAV to every obstacle surface: `distance` was the
/// distance from `at` to the nearest surface when last measured, so from any point p it is at
/// least `distance − |p − at|` (distance to a set is 1-Lipschitz). The measure phase keeps it
/// (querying only when it no longer proves what it must); sensing and collision read it to
/// skip queries whose answer it already gives. Engine-internal: never recorded, and the
/// answers it skips are the ones the queries would give.
#[derive(Component, Debug, Clone, Copy)]
pub struct ClearanceBound {
    pub at: DVec2,
    pub distance: f64,
}

impl Default for ClearanceBound {
    fn default() -> Self {
        Self { at: DVec2::ZERO, distance: f64::NEG_INFINITY }
    }
}

impl ClearanceBound {
    /// Slack for rounding in the distances compared against the bound, m.
    pub const SPARE: f64 = 1e-6;

    /// The least distance to any surface from `p` this bound proves (−∞: nothing known).
    pub fn from(&self, p: DVec2) -> f64 {
        self.distance - self.at.distance(p) - Self::SPARE
    }

    /// Whether no surface lies within `reach` of `p` (so a query out to `reach` finds none).
    pub fn clears(&self, p: DVec2, reach: f64) -> bool {
        self.from(p) > reach
    }
}

/// A lower bound on a UAV's separation (centre distance minus both radii) from every other
/// UAV still in the air: `distance` was its exact least separation at `at` when the measure
/// phase of tick `tick` ended. Until others move, that holds from p up to `|p − at|` less;
/// the collide phase of tick `tick + 1` subtracts the farthest any UAV moved since, and needs
/// no neighbour search for a UAV the bound keeps clear of contact. Engine-internal: never
/// recorded, and it skips only searches whose answer it already gives.
#[derive(Component, Debug, Clone, Copy)]
pub struct SeparationBound {
    pub tick: u64,
    pub at: DVec2,
    pub distance: f64,
}

impl SeparationBound {
    /// Slack for rounding in the distances compared against the bound, m.
    pub const SPARE: f64 = 1e-6;

    /// Whether the UAV, now at `p`, is clear of every other UAV, each of which has moved at
    /// most `others_moved` since the bound was measured (false for NaN: nothing proven).
    pub fn clears(&self, p: DVec2, others_moved: f64) -> bool {
        self.distance - self.at.distance(p) - others_moved > Self::SPARE
    }
}

impl Default for SeparationBound {
    fn default() -> Self {
        Self { tick: u64::MAX, at: DVec2::ZERO, distance: f64::NEG_INFINITY }
    }
}

/// A pose a planner has placed the UAV at for the end of this tick, bypassing the unicycle:
/// for planners that fly a baked curve exactly ("takes the pose on the curve", paper 000
/// §3). The integrate phase applies and clears it; the control phase then passes the
/// planner's command through unclamped, since the curve already respects the turning radius.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PoseOverride(pub Option<Pose>);
