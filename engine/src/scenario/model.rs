//! The scenario model: what one RON file says about a whole run.
//!
//! Every struct is `deny_unknown_fields`; defaults come from the papers' tables and are named
//! beside each field. Units are SI throughout (metres, seconds, radians) unless the world's
//! `length_unit` label says otherwise; the engine never converts units, it only labels them.

use serde::{Deserialize, Serialize};

/// A point in world coordinates, written `(x, y)` in RON.
pub type Point = (f64, f64);

/// One run: world, obstacles, UAVs with their sensors and planners, recording options.
///
/// `P` is the planner choice; the `systems` crate supplies the enum of planners, so the engine
/// never depends on any planner.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "P: Deserialize<'de>"))]
pub struct Scenario<P> {
    /// Short name, used in file names and reports.
    pub name: String,
    /// Free text for people.
    #[serde(default)]
    pub description: String,
    /// Root of every random stream in the run (overridable from the CLI).
    #[serde(default)]
    pub seed: u64,
    /// Fixed time step in seconds; stored as integer nanoseconds (paper 000 Table 6: 0.1 s).
    #[serde(default = "defaults::dt")]
    pub dt: f64,
    /// When the run stops.
    #[serde(default)]
    pub end: EndCondition,
    /// World bounds and units.
    pub world: WorldSpec,
    /// Obstacles placed by hand.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Circular obstacles placed from the scenario seed (stream `obstacles/random`).
    #[serde(default)]
    pub random_obstacles: Option<RandomObstacles>,
    /// Hand-placed obstacles moved (and circles resized) per run seed (stream
    /// `obstacles/jitter`), so that seeds vary a fixed layout within its class.
    #[serde(default)]
    pub obstacle_jitter: Option<ObstacleJitter>,
    /// The fleet.
    pub uavs: Vec<UavSpec<P>>,
    /// How the UAVs' radios reach each other (for planners that talk).
    #[serde(default)]
    pub radio: RadioSpec,
    /// What goes into the replay.
    #[serde(default)]
    pub recording: RecordingSpec,
}

/// When a run ends: at `max_ticks`, or earlier as the flags say.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EndCondition {
    /// Hard limit on the number of ticks.
    pub max_ticks: u64,
    /// Stop once every UAV has arrived or crashed.
    pub when_all_done: bool,
    /// Stop at the first crash.
    pub on_first_crash: bool,
}

impl Default for EndCondition {
    fn default() -> Self {
        Self { max_ticks: 10_000, when_all_done: true, on_first_crash: false }
    }
}

/// The world rectangle and the label of its length unit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
    /// Label for lengths in tables and plots (the engine does not convert).
    #[serde(default = "defaults::length_unit")]
    pub length_unit: String,
    /// Whether two UAVs touching counts as a crash for both.
    #[serde(default = "defaults::yes")]
    pub uav_collisions: bool,
}

/// An obstacle shape in world coordinates.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A disc.
    Circle { center: Point, radius: f64 },
    /// An axis-aligned rectangle from `min` to `max`.
    Rect { min: Point, max: Point },
    /// A rectangle of half extents `half_extents` turned by `angle` radians about `center`.
    RotatedRect { center: Point, half_extents: Point, angle: f64 },
    /// A convex polygon, vertices in order (either winding).
    Polygon { points: Vec<Point> },
}

/// Circular obstacles drawn uniformly inside the bounds from the scenario seed.
///
/// Placement is rejection sampling: a candidate is kept when it leaves `clearance` free
/// around every UAV start and goal and does not overlap an obstacle already placed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomObstacles {
    /// How many circles.
    pub count: u32,
    /// Radius range `(min, max)`, m, drawn uniformly.
    pub radius: (f64, f64),
    /// Free distance kept around every start and goal, and between circles, m.
    #[serde(default = "defaults::clearance")]
    pub clearance: f64,
    /// Candidates tried per circle before the scenario is declared impossible.
    #[serde(default = "defaults::attempts")]
    pub attempts_per_obstacle: u32,
    /// How many of the circles block the first UAV's straight line from start to goal
    /// (default 0): each is drawn with its centre on that line, at a uniform fraction
    /// [0.15, 0.85] of the way, moved sideways by a uniform ±half its radius, so the line
    /// crosses its inner half. They are placed first, under the same clearance rules.
    #[serde(default)]
    pub on_line: u32,
}

/// How far the run seed moves each hand-placed obstacle: every obstacle, in file order, is
/// translated by a uniform draw in ±`position` on each axis and, when a circle, its radius
/// scaled by a uniform factor in 1 ± `radius`. A draw whose obstacle would cover a UAV's start
/// or goal is drawn again (at most 100 times, then the scenario is refused).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleJitter {
    /// Largest move on each axis, m (default 0).
    pub position: f64,
    /// Largest relative change of a circle's radius, in [0, 0.9) (default 0: radii kept).
    pub radius: f64,
}

impl Default for ObstacleJitter {
    fn default() -> Self {
        Self { position: 0.0, radius: 0.0 }
    }
}

/// A pose `(x, y, heading)`, heading in radians counter-clockwise from +x.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad counter-clockwise from +x.
    #[serde(default)]
    pub heading: f64,
}

/// One UAV.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "P: Deserialize<'de>"))]
pub struct UavSpec<P> {
    /// Stable id: sorts the fleet, keys random streams, names frames. Unique.
    pub id: u32,
    /// Start pose.
    pub start: PoseSpec,
    /// Goal pose (the heading is used by planners that honour it, e.g. Dubins).
    pub goal: PoseSpec,
    /// Arrival when the UAV's centre is within this distance of the goal position, m.
    #[serde(default = "defaults::goal_tolerance")]
    pub goal_tolerance: f64,
    /// Body radius for collisions and clearance, m.
    #[serde(default = "defaults::body_radius")]
    pub radius: f64,
    /// Speed at tick 0, m/s; defaults to `limits.speed_min`.
    #[serde(default)]
    pub initial_speed: Option<f64>,
    /// Kinematic limits, clamped every tick. A field not written takes the planner's own
    /// default when it declares one (`field_dstar`: paper 004's UAV), else Table 6's.
    #[serde(default)]
    pub limits: LimitsSpec,
    /// Sensors mounted on this UAV.
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// The planner and its parameters.
    pub planner: P,
}

/// Kinematic limits of the unicycle (paper 000 §2; defaults are Table 6).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSpec {
    /// Minimum forward speed v_min, m/s (Table 6: 10).
    pub speed_min: f64,
    /// Maximum forward speed v_max, m/s (Table 6: 80).
    pub speed_max: f64,
    /// Maximum |ω|, rad/s (Table 6: 0.6).
    pub turn_rate_max: f64,
    /// Maximum |dv/dt|, m/s² (Table 6: 20).
    pub accel_max: f64,
    /// Maximum |dω/dt|, rad/s² (Table 6: 0.3).
    pub turn_accel_max: f64,
    /// Optional maximum bank angle θ_max, rad: adds ω ≤ g·tan θ_max / v (paper 000 §2).
    pub bank_max: Option<f64>,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        Self::TABLE_6
    }
}

impl LimitsSpec {
    /// Paper 000's Table 6, the limits of a UAV whose planner declares none of its own.
    pub const TABLE_6: Self = Self {
        speed_min: 10.0,
        speed_max: 80.0,
        turn_rate_max: 0.6,
        accel_max: 20.0,
        turn_accel_max: 0.3,
        bank_max: None,
    };

    /// These limits with every field the scenario did not write (not in `written`) taken from
    /// `defaults` (a planner's own, `PlannerChoice::default_limits`).
    pub fn unwritten_from(self, written: &[String], defaults: &LimitsSpec) -> Self {
        let keep = |field: &str| written.iter().any(|w| w == field);
        Self {
            speed_min: if keep("speed_min") { self.speed_min } else { defaults.speed_min },
            speed_max: if keep("speed_max") { self.speed_max } else { defaults.speed_max },
            turn_rate_max: if keep("turn_rate_max") { self.turn_rate_max } else { defaults.turn_rate_max },
            accel_max: if keep("accel_max") { self.accel_max } else { defaults.accel_max },
            turn_accel_max: if keep("turn_accel_max") { self.turn_accel_max } else { defaults.turn_accel_max },
            bank_max: if keep("bank_max") { self.bank_max } else { defaults.bank_max },
        }
    }
}

/// A sensor mounted at the UAV's centre, looking along its heading.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SensorSpec {
    /// Every obstacle within `range` of the UAV: id, distance and closest boundary point
    /// (paper 000 §4.1's R_sensor; paper 003 Definition 3's sensory range).
    RangeDisc { range: f64 },
    /// `beams` rays over `fov` radians centred on the heading; each ray that hits an obstacle
    /// boundary returns range and azimuth (paper 004 §2.2).
    Radar { range: f64, fov: f64, beams: u32 },
    /// `rays` rays over `fov` radians; every ray returns a range (`range` when nothing is hit).
    RayFan { range: f64, fov: f64, rays: u32 },
}

/// The radio network shared by every UAV that carries a radio.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RadioSpec {
    /// Which pairs of radios hear each other each tick (default: `Complete`).
    pub link: LinkSpec,
}

/// The link model: is there a link from radio a to radio b this tick, and of what quality.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum LinkSpec {
    /// Every radio hears every other one (paper 004 §3.2's broadcast network), quality 1.
    #[default]
    Complete,
    /// A link exists while the two UAVs are within `range` metres (a unit-disc graph);
    /// quality falls linearly from 1 at distance 0 to 0 at `range`.
    Disc { range: f64 },
    /// Paper 001 §2.1's line-of-sight / non-line-of-sight path loss: a link while the SNR
    /// reaches a threshold, attenuated when the segment between the UAVs crosses an obstacle.
    PathLoss(PathLossSpec),
}

/// Paper 001 §2.1: β(d) = β₀ d^(−α) in line of sight, k β₀ d^(−α) when the segment between the
/// two UAVs crosses an obstacle, β₀ = (c / 4π f_c)², SNR = β(d)·10^((P_t − P_n)/10), a link
/// when SNR ≥ SNR_t. Defaults: the paper's values.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PathLossSpec {
    /// c, m/s.
    pub speed_of_light: f64,
    /// f_c, Hz.
    pub carrier_hz: f64,
    /// P_t, dBm.
    pub transmit_dbm: f64,
    /// P_n, dBm.
    pub noise_dbm: f64,
    /// k: the extra attenuation behind an obstacle (a power factor, 0 < k ≤ 1).
    pub nlos_factor: f64,
    /// α: the path-loss exponent.
    pub exponent: f64,
    /// SNR_t: the least SNR (a power ratio) of a link.
    pub snr_threshold: f64,
}

impl Default for PathLossSpec {
    fn default() -> Self {
        Self {
            speed_of_light: 3e8,
            carrier_hz: 2.4e9,
            transmit_dbm: 26.0,
            noise_dbm: -110.0,
            nlos_factor: 0.1,
            exponent: 2.0,
            snr_threshold: 2.5,
        }
    }
}

/// What is recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordingSpec {
    /// Record state every k-th tick (1 = every tick).
    pub every_k_ticks: u32,
    /// Publish a trail segment every this many recorded ticks (fleet layout: the `/fleet`
    /// point cloud, the fleet's picture in Foxglove; its data is on `/sortie/fleet` every
    /// recorded tick).
    pub trail_every: u32,
    /// Record sensor detections (radar and ray-fan hit points).
    pub detections: bool,
    /// How the fleet's poses are laid out in the replay (see [`RecordingLayout`]).
    pub layout: RecordingLayout,
}

impl Default for RecordingSpec {
    fn default() -> Self {
        Self { every_k_ticks: 1, trail_every: 10, detections: true, layout: RecordingLayout::Auto }
    }
}

impl RecordingSpec {
    /// The layout a run of `uavs` UAVs records.
    pub fn layout_for(&self, uavs: usize) -> ReplayLayout {
        match self.layout {
            RecordingLayout::PerUav => ReplayLayout::PerUav,
            RecordingLayout::Fleet => ReplayLayout::Fleet,
            RecordingLayout::Auto if uavs > PER_UAV_LAYOUT_MAX_UAVS => ReplayLayout::Fleet,
            RecordingLayout::Auto => ReplayLayout::PerUav,
        }
    }
}

/// `Auto` records per-UAV frames up to this many UAVs and the fleet layout above.
pub const PER_UAV_LAYOUT_MAX_UAVS: usize = 64;

/// The replay layout a scenario asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RecordingLayout {
    /// `PerUav` up to [`PER_UAV_LAYOUT_MAX_UAVS`] UAVs, `Fleet` above.
    #[default]
    Auto,
    /// Every recorded tick: a `/tf` frame per UAV (its body, label and sensor footprints
    /// follow it in Foxglove), `/sortie/state` rows and `/trails` segments.
    PerUav,
    /// Every recorded tick, the fleet as columns on `/sortie/fleet` (the same numbers as
    /// `/sortie/state`); every `trail_every` recorded ticks and at each crash or arrival, one
    /// Foxglove point cloud of it on `/fleet` (Foxglove's decay time draws the trails). No
    /// per-UAV frames, bodies or trail segments. A fifth of `PerUav`'s cost per UAV-tick.
    Fleet,
}

/// The layout a run records, [`RecordingLayout`] resolved for its fleet size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplayLayout {
    PerUav,
    Fleet,
}

mod defaults {
    pub fn dt() -> f64 {
        0.1
    }
    pub fn length_unit() -> String {
        "m".to_owned()
    }
    pub fn yes() -> bool {
        true
    }
    pub fn clearance() -> f64 {
        20.0
    }
    pub fn attempts() -> u32 {
        1000
    }
    pub fn goal_tolerance() -> f64 {
        10.0
    }
    pub fn body_radius() -> f64 {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_switches_layout_above_the_per_uav_limit_and_explicit_layouts_hold() {
        let with = |layout| RecordingSpec { layout, ..RecordingSpec::default() };
        let auto = RecordingSpec::default();
        assert_eq!(auto.layout_for(1), ReplayLayout::PerUav);
        assert_eq!(auto.layout_for(PER_UAV_LAYOUT_MAX_UAVS), ReplayLayout::PerUav);
        assert_eq!(auto.layout_for(PER_UAV_LAYOUT_MAX_UAVS + 1), ReplayLayout::Fleet);
        assert_eq!(with(RecordingLayout::PerUav).layout_for(10_000), ReplayLayout::PerUav);
        assert_eq!(with(RecordingLayout::Fleet).layout_for(1), ReplayLayout::Fleet);
    }
}
