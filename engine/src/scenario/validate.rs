//! The validation pass run after parsing: everything serde cannot say (finite numbers, ranges,
//! geometry, uniqueness), reported as a list of `field.path: what was expected`.

use std::collections::BTreeSet;
use std::fmt;

use glam::DVec2;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::limits::{Budget, LARGE_FACTOR, Limits, count};
use super::model::{LinkSpec, ObstacleSpec, Scenario, SensorSpec, UavSpec};
use super::resolve::resolve_obstacles;
use crate::geometry::{ObstacleShape, is_convex};

/// One invalid field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldIssue {
    /// Field path, e.g. `uavs[2].sensors[0].range`.
    pub path: String,
    /// What was expected, and what was found.
    pub message: String,
}

impl fmt::Display for FieldIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// Collects issues under a field path, and carries the limits they are checked against.
#[derive(Debug, Default)]
pub struct Issues {
    list: Vec<FieldIssue>,
    limits: Limits,
}

/// A number as a message shows it: as written for ordinary magnitudes, in exponent form for
/// huge or tiny ones (1e300 prints as `1e300`, not 301 digits).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) { format!("{v:e}") } else { format!("{v}") }
}

impl Issues {
    /// An empty list checked against `limits`.
    pub fn with_limits(limits: Limits) -> Self {
        Self { list: Vec::new(), limits }
    }

    /// The limits in force.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// `needed` (an estimate of what the run would allocate or compute, in `unit`) must not
    /// exceed `limit`; returns whether it is within.
    pub fn within_limit(&mut self, path: &str, unit: &str, needed: f64, limit: u64) -> bool {
        if needed <= limit as f64 {
            return true;
        }
        self.push(
            path,
            format!(
                "needs {} {unit}, more than the limit of {} (--allow-large raises the limits ×{LARGE_FACTOR})",
                count(needed),
                count(limit as f64)
            ),
        );
        false
    }

    /// `needed` units of a planner's `budget` must fit its limit in force (see
    /// [`Limits::budget`]); returns whether they do.
    pub fn within_budget(&mut self, path: &str, budget: &Budget, needed: f64) -> bool {
        let limit = self.limits.budget(budget);
        self.within_limit(path, budget.unit, needed, limit)
    }

    pub fn push(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.list.push(FieldIssue { path: path.into(), message: message.into() });
    }

    /// `value` must be a finite number.
    pub fn finite(&mut self, path: &str, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.push(path, format!("expected a finite number, found {}", number(value)));
            false
        }
    }

    /// `value` must be finite and > 0.
    pub fn positive(&mut self, path: &str, value: f64) {
        if self.finite(path, value) && value <= 0.0 {
            self.push(path, format!("expected a number > 0, found {}", number(value)));
        }
    }

    /// `value` must be finite and ≥ 0.
    pub fn non_negative(&mut self, path: &str, value: f64) {
        if self.finite(path, value) && value < 0.0 {
            self.push(path, format!("expected a number ≥ 0, found {}", number(value)));
        }
    }

    /// `value` must be finite and within [lo, hi].
    pub fn within(&mut self, path: &str, value: f64, lo: f64, hi: f64) {
        if self.finite(path, value) && !(lo..=hi).contains(&value) {
            self.push(path, format!("expected a number in [{}, {}], found {}", number(lo), number(hi), number(value)));
        }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    pub fn into_vec(self) -> Vec<FieldIssue> {
        self.list
    }
}

/// What the engine needs of the planner choice that the `systems` crate defines.
pub trait PlannerChoice: Clone + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned + 'static {
    /// The planner's registered name (`direct`, `pso_dubins`, …).
    fn name(&self) -> &'static str;
    /// Checks the planner's parameters; `path` is e.g. `uavs[0].planner`.
    fn validate(&self, path: &str, issues: &mut Issues);
    /// Checks what the planner needs of its UAV and of the scenario (ids, sensors, the cost of
    /// its grids against `issues.limits()`); `path` is e.g. `uavs[0]`.
    fn validate_uav(&self, _scenario: &Scenario<Self>, _uav: &UavSpec<Self>, _path: &str, _issues: &mut Issues) {}
    /// Checks what holds across the UAVs of each planner (shared parameters, one search for
    /// the fleet, the size of the fleet's problem): called once per scenario, so a fleet rule
    /// costs O(UAVs) and says each thing once.
    fn validate_fleets(_scenario: &Scenario<Self>, _issues: &mut Issues) {}
}

/// Validates a parsed scenario against the default [`Limits`]. An empty list means valid.
pub fn validate<P: PlannerChoice>(s: &Scenario<P>) -> Vec<FieldIssue> {
    validate_with(s, Limits::default())
}

/// Validates a parsed scenario against `limits`: every number, the geometry, and what the
/// run would cost, before any of it is spent. An empty list means valid.
pub fn validate_with<P: PlannerChoice>(s: &Scenario<P>, limits: Limits) -> Vec<FieldIssue> {
    let mut is = Issues::with_limits(limits);
    if s.name.trim().is_empty() {
        is.push("name", "expected a non-empty name");
    }
    is.positive("dt", s.dt);
    if s.dt.is_finite() && s.dt > 0.0 {
        let ns = s.dt * 1e9;
        if (ns - libm::round(ns)).abs() > 1e-3 || !(1.0..=1e12).contains(&ns) {
            is.push(
                "dt",
                format!("expected a whole number of nanoseconds between 1 ns and 1000 s, found {}", number(s.dt)),
            );
        }
    }
    if s.end.max_ticks == 0 {
        is.push("end.max_ticks", "expected at least 1 tick");
    }
    let (wmin, wmax) = (s.world.min, s.world.max);
    let bounds_ok =
        [("world.min.0", wmin.0), ("world.min.1", wmin.1), ("world.max.0", wmax.0), ("world.max.1", wmax.1)]
            .iter()
            .all(|(p, v)| is.finite(p, *v));
    if bounds_ok && (wmin.0 >= wmax.0 || wmin.1 >= wmax.1) {
        is.push("world", format!("expected min < max on both axes, found min {wmin:?}, max {wmax:?}"));
    }
    let inside = |x: f64, y: f64| x >= wmin.0 && x <= wmax.0 && y >= wmin.1 && y <= wmax.1;

    let mut shapes_ok = true;
    for (i, o) in s.obstacles.iter().enumerate() {
        shapes_ok &= validate_obstacle(&format!("obstacles[{i}]"), o, &mut is);
    }
    if let Some(r) = &s.random_obstacles {
        is.positive("random_obstacles.radius.0", r.radius.0);
        is.positive("random_obstacles.radius.1", r.radius.1);
        if r.radius.0 > r.radius.1 {
            is.push("random_obstacles.radius", format!("expected min ≤ max, found {:?}", r.radius));
        }
        is.non_negative("random_obstacles.clearance", r.clearance);
        if r.attempts_per_obstacle == 0 {
            is.push("random_obstacles.attempts_per_obstacle", "expected at least 1");
        }
        if r.on_line > r.count {
            is.push("random_obstacles.on_line", format!("expected at most `count` ({}), found {}", r.count, r.on_line));
        }
        if r.on_line > 0 && s.uavs.is_empty() {
            is.push("random_obstacles.on_line", "expected a UAV whose start–goal line the circles block");
        }
    }
    if s.recording.every_k_ticks == 0 {
        is.push("recording.every_k_ticks", "expected at least 1");
    }
    if s.recording.trail_every == 0 {
        is.push("recording.trail_every", "expected at least 1");
    }

    match s.radio.link {
        LinkSpec::Complete => {}
        LinkSpec::Disc { range } => is.positive("radio.link.Disc.range", range),
        LinkSpec::PathLoss(p) => {
            let at = |f: &str| format!("radio.link.PathLoss.{f}");
            is.positive(&at("speed_of_light"), p.speed_of_light);
            is.positive(&at("carrier_hz"), p.carrier_hz);
            is.positive(&at("exponent"), p.exponent);
            is.positive(&at("snr_threshold"), p.snr_threshold);
            is.finite(&at("transmit_dbm"), p.transmit_dbm);
            is.finite(&at("noise_dbm"), p.noise_dbm);
            if !(p.nlos_factor > 0.0 && p.nlos_factor <= 1.0) {
                is.push(at("nlos_factor"), format!("expected 0 < k ≤ 1 (a power attenuation), got {}", p.nlos_factor));
            }
        }
    }

    if s.uavs.is_empty() {
        is.push("uavs", "expected at least one UAV");
    }
    let mut ids = BTreeSet::new();
    for (i, u) in s.uavs.iter().enumerate() {
        let p = format!("uavs[{i}]");
        if !ids.insert(u.id) {
            is.push(format!("{p}.id"), format!("expected a unique id, {} is used twice", u.id));
        }
        validate_uav(&p, u, &mut is);
        for (name, pose) in [("start", u.start), ("goal", u.goal)] {
            if pose.x.is_finite() && pose.y.is_finite() && bounds_ok && !inside(pose.x, pose.y) {
                is.push(
                    format!("{p}.{name}"),
                    format!("expected a point inside the world bounds, found ({}, {})", pose.x, pose.y),
                );
            }
        }
    }

    let within_budget = check_budgets(s, &mut is);

    // Geometry that needs every number to be sane and the placement bounded first.
    if is.is_empty() && shapes_ok && within_budget {
        match resolve_obstacles(s, s.seed) {
            Err(e) => is.push("random_obstacles", e.to_string()),
            Ok(obstacles) => check_clear_of_obstacles(s, &obstacles, &mut is),
        }
    }
    is.into_vec()
}

fn check_clear_of_obstacles<P>(s: &Scenario<P>, obstacles: &[ObstacleShape], is: &mut Issues) {
    for (i, u) in s.uavs.iter().enumerate() {
        for (name, pose) in [("start", u.start), ("goal", u.goal)] {
            let at = DVec2::new(pose.x, pose.y);
            for (k, o) in obstacles.iter().enumerate() {
                let d = o.signed_distance(at);
                if d < u.radius {
                    let which = if k < s.obstacles.len() {
                        format!("obstacles[{k}]")
                    } else {
                        format!("random obstacle #{}", k - s.obstacles.len())
                    };
                    let how = if d < 0.0 { "inside" } else { "touching" };
                    is.push(format!("uavs[{i}].{name}"), format!("expected a pose clear of obstacles, found it {how} {which} (clearance {d:.3}, body radius {})", u.radius));
                }
            }
        }
    }
}

fn validate_obstacle(p: &str, o: &ObstacleSpec, is: &mut Issues) -> bool {
    let before = is.list.len();
    match o {
        ObstacleSpec::Circle { center, radius } => {
            is.finite(&format!("{p}.center.0"), center.0);
            is.finite(&format!("{p}.center.1"), center.1);
            is.positive(&format!("{p}.radius"), *radius);
        }
        ObstacleSpec::Rect { min, max } => {
            for (n, v) in [("min.0", min.0), ("min.1", min.1), ("max.0", max.0), ("max.1", max.1)] {
                is.finite(&format!("{p}.{n}"), v);
            }
            if min.0 >= max.0 || min.1 >= max.1 {
                is.push(p, format!("expected min < max on both axes, found min {min:?}, max {max:?}"));
            }
        }
        ObstacleSpec::RotatedRect { center, half_extents, angle } => {
            is.finite(&format!("{p}.center.0"), center.0);
            is.finite(&format!("{p}.center.1"), center.1);
            is.positive(&format!("{p}.half_extents.0"), half_extents.0);
            is.positive(&format!("{p}.half_extents.1"), half_extents.1);
            is.finite(&format!("{p}.angle"), *angle);
        }
        ObstacleSpec::Polygon { points } => {
            let mut finite = true;
            for (k, v) in points.iter().enumerate() {
                finite &= is.finite(&format!("{p}.points[{k}].0"), v.0);
                finite &= is.finite(&format!("{p}.points[{k}].1"), v.1);
            }
            let pts: Vec<DVec2> = points.iter().map(|v| DVec2::new(v.0, v.1)).collect();
            if points.len() < 3 {
                is.push(format!("{p}.points"), format!("expected at least 3 vertices, found {}", points.len()));
            } else if finite && !is_convex(&pts) {
                is.push(
                    format!("{p}.points"),
                    "expected a strictly convex polygon (split concave obstacles into convex parts)",
                );
            }
        }
    }
    is.list.len() == before
}

fn validate_uav<P: PlannerChoice>(p: &str, u: &UavSpec<P>, is: &mut Issues) {
    for (name, pose) in [("start", u.start), ("goal", u.goal)] {
        is.finite(&format!("{p}.{name}.x"), pose.x);
        is.finite(&format!("{p}.{name}.y"), pose.y);
        let h = pose.heading;
        if is.finite(&format!("{p}.{name}.heading"), h) && h.abs() > std::f64::consts::TAU {
            is.push(
                format!("{p}.{name}.heading"),
                format!(
                    "expected radians in [−2π, 2π], found {} (degrees? {}° is {:.4} rad)",
                    number(h),
                    number(h),
                    h.to_radians()
                ),
            );
        }
    }
    is.positive(&format!("{p}.goal_tolerance"), u.goal_tolerance);
    is.positive(&format!("{p}.radius"), u.radius);
    let l = &u.limits;
    let lp = format!("{p}.limits");
    is.non_negative(&format!("{lp}.speed_min"), l.speed_min);
    is.positive(&format!("{lp}.speed_max"), l.speed_max);
    is.positive(&format!("{lp}.turn_rate_max"), l.turn_rate_max);
    is.positive(&format!("{lp}.accel_max"), l.accel_max);
    is.positive(&format!("{lp}.turn_accel_max"), l.turn_accel_max);
    if l.speed_min.is_finite() && l.speed_max.is_finite() && l.speed_min > l.speed_max {
        is.push(
            lp.clone(),
            format!("expected speed_min ≤ speed_max, found {} > {}", number(l.speed_min), number(l.speed_max)),
        );
    }
    if let Some(b) = l.bank_max
        && is.finite(&format!("{lp}.bank_max"), b)
        && !(b > 0.0 && b < std::f64::consts::FRAC_PI_2)
    {
        is.push(format!("{lp}.bank_max"), format!("expected a bank angle in (0, π/2) rad, found {}", number(b)));
    }
    if let Some(v0) = u.initial_speed
        && is.finite(&format!("{p}.initial_speed"), v0)
        && !(l.speed_min..=l.speed_max).contains(&v0)
    {
        is.push(
            format!("{p}.initial_speed"),
            format!(
                "expected a speed within [speed_min, speed_max] = [{}, {}], found {}",
                number(l.speed_min),
                number(l.speed_max),
                number(v0)
            ),
        );
    }
    for (k, s) in u.sensors.iter().enumerate() {
        let sp = format!("{p}.sensors[{k}]");
        match s {
            SensorSpec::RangeDisc { range } => is.positive(&format!("{sp}.range"), *range),
            SensorSpec::Radar { range, fov, beams: n } | SensorSpec::RayFan { range, fov, rays: n } => {
                is.positive(&format!("{sp}.range"), *range);
                let field = if matches!(s, SensorSpec::Radar { .. }) { "beams" } else { "rays" };
                if is.finite(&format!("{sp}.fov"), *fov) && !(*fov > 0.0 && *fov <= std::f64::consts::TAU) {
                    is.push(
                        format!("{sp}.fov"),
                        format!("expected a field of view in (0, 2π] rad, found {}", number(*fov)),
                    );
                }
                if *n == 0 || *n > 4096 {
                    is.push(format!("{sp}.{field}"), format!("expected 1 to 4096, found {n}"));
                }
            }
        }
    }
    u.planner.validate(&format!("{p}.planner"), is);
}

/// What the run would cost (ticks, UAV-ticks, recording, rays, obstacles, placement) against
/// the limits; returns whether everything is within.
fn check_budgets<P: PlannerChoice>(s: &Scenario<P>, is: &mut Issues) -> bool {
    let l = *is.limits();
    let ticks = s.end.max_ticks as f64;
    let uavs = s.uavs.len() as f64;
    let mut ok = is.within_limit("end.max_ticks", "ticks", ticks, l.max_ticks);
    ok &= is.within_limit("uavs", "UAVs", uavs, l.uavs);
    let mut rays_per_tick = 0.0;
    for (i, u) in s.uavs.iter().enumerate() {
        ok &= is.within_limit(&format!("uavs[{i}].sensors"), "sensors", u.sensors.len() as f64, l.sensors_per_uav);
        for sensor in &u.sensors {
            rays_per_tick += match sensor {
                SensorSpec::RangeDisc { .. } => 0.0,
                SensorSpec::Radar { beams: n, .. } | SensorSpec::RayFan { rays: n, .. } => f64::from(*n),
            };
        }
    }
    // What follows from ticks, UAVs and sensors, once each of those is within its own limit
    // (one cause, one message).
    if ok {
        ok &= is.within_limit("end.max_ticks", "UAV-ticks (max_ticks × UAVs)", ticks * uavs, l.uav_ticks);
        let recorded = libm::ceil(ticks / f64::from(s.recording.every_k_ticks.max(1))) * uavs;
        ok &= is.within_limit(
            "recording.every_k_ticks",
            "recorded UAV-ticks (max_ticks / every_k_ticks × UAVs)",
            recorded,
            l.recorded_uav_ticks,
        );
        ok &= is.within_limit(
            "uavs",
            "rays cast (max_ticks × beams and rays of every sensor)",
            ticks * rays_per_tick,
            l.rays,
        );
    }
    let random = s.random_obstacles.as_ref();
    let obstacles = s.obstacles.len() as f64 + random.map_or(0.0, |r| f64::from(r.count));
    ok &= is.within_limit("obstacles", "obstacles (hand-placed and random)", obstacles, l.obstacles);
    for (i, o) in s.obstacles.iter().enumerate() {
        if let ObstacleSpec::Polygon { points } = o {
            ok &=
                is.within_limit(&format!("obstacles[{i}].points"), "vertices", points.len() as f64, l.polygon_vertices);
        }
    }
    if let Some(r) = random {
        let candidates = f64::from(r.count) * f64::from(r.attempts_per_obstacle);
        ok &= is.within_limit(
            "random_obstacles.attempts_per_obstacle",
            "placement candidates (count × attempts_per_obstacle)",
            candidates,
            l.placement_candidates,
        );
    }
    for (i, u) in s.uavs.iter().enumerate() {
        u.planner.validate_uav(s, u, &format!("uavs[{i}]"), is);
    }
    P::validate_fleets(s, is);
    ok
}
