//! The validation pass run after parsing: everything serde cannot say (finite numbers, ranges,
//! geometry, uniqueness), reported as a list of `field.path: what was expected`.
//!
//! Each settings type checks its own fields with `validate(&self, path, issues)`, `path` being
//! where it sits in the file (`uavs[2].limits`); the types above it compose the paths, as the
//! planners' parameter types do. [`Scenario::validate`] composes them all and keeps what needs
//! the whole scenario: unique ids, poses inside the bounds, what the run would cost, and the
//! geometry once every number is sane.

use std::collections::BTreeSet;
use std::fmt;

use glam::DVec2;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::limits::{Budget, LARGE_FACTOR, Limits, count};
use super::model::{
    EndCondition, LimitsSpec, LinkSpec, ObstacleSpec, PathLossSpec, PoseSpec, RadioSpec, RandomObstacles,
    RecordingSpec, Scenario, SensorSpec, UavSpec, WorldSpec,
};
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

/// A number the check computed (a world's diagonal, a cell's width) as a message shows it:
/// 6 significant digits (1414.21, not 1414.213562373095), exponent form past 10¹⁵.
pub fn rounded(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    if !(1e-6..1e15).contains(&v.abs()) {
        let text = format!("{v:.5e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa =
            if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.') } else { mantissa };
        return format!("{mantissa}e{exponent}");
    }
    let decimals = (5 - libm::floor(libm::log10(v.abs())) as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_owned() } else { text }
}

/// A point as a message shows it: `(x, y)`, each a [`number`].
pub fn point(p: (f64, f64)) -> String {
    format!("({}, {})", number(p.0), number(p.1))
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
    /// The limits a UAV flying this planner takes for the `limits` fields its scenario does
    /// not write (`None`: Table 6's, [`super::model::LimitsSpec::TABLE_6`]).
    fn default_limits(&self) -> Option<super::model::LimitsSpec> {
        None
    }
}

/// Validates a parsed scenario against the default [`Limits`]. An empty list means valid.
pub fn validate<P: PlannerChoice>(s: &Scenario<P>) -> Vec<FieldIssue> {
    validate_with(s, Limits::default())
}

/// Validates a parsed scenario against `limits`: every number, the geometry, and what the
/// run would cost, before any of it is spent. An empty list means valid.
pub fn validate_with<P: PlannerChoice>(s: &Scenario<P>, limits: Limits) -> Vec<FieldIssue> {
    let mut is = Issues::with_limits(limits);
    s.validate(&mut is);
    is.into_vec()
}

impl<P: PlannerChoice> Scenario<P> {
    /// Checks the whole scenario against `is.limits()`: every field (each settings type's own
    /// `validate` at its path), then what needs the whole scenario (unique ids, poses inside the
    /// bounds, the cost of the run, the planners' scenario and fleet checks), then, once all of
    /// that holds, the geometry (random placement, poses clear of obstacles).
    pub fn validate(&self, is: &mut Issues) {
        if self.name.trim().is_empty() {
            is.push("name", "expected a non-empty name");
        }
        self.validate_dt("dt", is);
        self.end.validate("end", is);
        self.world.validate("world", is);
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"), is);
        }
        if let Some(r) = &self.random_obstacles {
            r.validate("random_obstacles", is);
            if r.on_line > 0 && self.uavs.is_empty() {
                is.push("random_obstacles.on_line", "expected a UAV whose start–goal line the circles block");
            }
        }
        if let Some(j) = &self.obstacle_jitter {
            is.non_negative("obstacle_jitter.position", j.position);
            if j.position.is_finite() && j.position > self.world.diagonal() {
                is.push(
                    "obstacle_jitter.position",
                    format!(
                        "expected at most the world's diagonal ({} m), found {}",
                        number(self.world.diagonal()),
                        number(j.position)
                    ),
                );
            }
            if !(j.radius >= 0.0 && j.radius < 0.9) {
                is.push(
                    "obstacle_jitter.radius",
                    format!("expected a fraction in [0, 0.9), found {}", number(j.radius)),
                );
            }
        }
        self.recording.validate("recording", is);
        self.radio.validate("radio", is);

        if self.uavs.is_empty() {
            is.push("uavs", "expected at least one UAV");
        }
        let mut ids = BTreeSet::new();
        for (i, u) in self.uavs.iter().enumerate() {
            let p = format!("uavs[{i}]");
            if !ids.insert(u.id) {
                is.push(format!("{p}.id"), format!("expected a unique id, {} is used twice", u.id));
            }
            u.validate(&p, is);
            self.check_inside_bounds(u, &p, is);
        }

        self.check_budgets(is);
        for (i, u) in self.uavs.iter().enumerate() {
            u.planner.validate_uav(self, u, &format!("uavs[{i}]"), is);
        }
        P::validate_fleets(self, is);

        // Geometry that needs every number to be sane and the placement bounded first: every
        // check above pushes an issue whenever it fails (an obstacle's shape, a limit), so an
        // empty list says all of them held.
        if is.is_empty() {
            match resolve_obstacles(self, self.seed) {
                Err(e) => is.push(e.field(), e.to_string()),
                Ok(obstacles) => self.check_clear_of_obstacles(&obstacles, is),
            }
            self.check_obstacles_reach_the_world(is);
            self.check_starts_apart(is);
        }
    }

    /// Every hand-placed obstacle reaches into the world: one entirely outside could never
    /// be met (a typo in its coordinates, most likely). Judged by its bounding box, so a
    /// turned rectangle just off a corner passes.
    fn check_obstacles_reach_the_world(&self, is: &mut Issues) {
        let (lo, hi) = (self.world.min, self.world.max);
        for (i, spec) in self.obstacles.iter().enumerate() {
            let (pose, shape) = ObstacleShape::from_spec(spec).to_parry();
            let aabb = shape.compute_aabb(&pose);
            let (min, max) = (aabb.mins, aabb.maxs);
            if max.x < lo.0 || max.y < lo.1 || min.x > hi.0 || min.y > hi.1 {
                is.push(
                    format!("obstacles[{i}]"),
                    format!(
                        "expected an obstacle that reaches into the world {}–{}, found it entirely outside (its bounding box is {}–{})",
                        point(lo),
                        point(hi),
                        point((min.x, min.y)),
                        point((max.x, max.y))
                    ),
                );
            }
        }
    }

    /// No two UAVs' bodies overlap at their starts when touching is a crash
    /// (`world.uav_collisions`): both would crash on the first tick. The starts are sorted
    /// along x so the check is O(n log n + overlapping pairs) for a fleet spread out.
    fn check_starts_apart(&self, is: &mut Issues) {
        if !self.world.uav_collisions {
            return;
        }
        let widest = self.uavs.iter().map(|u| u.radius).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..self.uavs.len()).collect();
        order.sort_by(|&a, &b| self.uavs[a].start.x.total_cmp(&self.uavs[b].start.x).then(a.cmp(&b)));
        let mut found = Vec::new();
        for (k, &a) in order.iter().enumerate() {
            let ua = &self.uavs[a];
            for &b in order[k + 1..].iter().take_while(|&&b| self.uavs[b].start.x - ua.start.x < ua.radius + widest) {
                let ub = &self.uavs[b];
                let d = libm::hypot(ub.start.x - ua.start.x, ub.start.y - ua.start.y);
                if d < ua.radius + ub.radius {
                    found.push((a.min(b), a.max(b), d));
                }
            }
        }
        found.sort_by_key(|&(a, b, _)| (b, a));
        for (a, b, d) in found {
            let (ua, ub) = (&self.uavs[a], &self.uavs[b]);
            is.push(
                format!("uavs[{b}].start"),
                format!(
                    "expected a start clear of uavs[{a}] (id {}), found the bodies overlapping at tick 0 (centres {} m apart, radii {} + {} m): both would crash on the first tick (move a start, or set world.uav_collisions: false)",
                    ua.id,
                    number(d),
                    number(ua.radius),
                    number(ub.radius)
                ),
            );
        }
    }

    /// `dt` must be a positive whole number of nanoseconds, 1 ns to 1000 s.
    fn validate_dt(&self, path: &str, is: &mut Issues) {
        let dt = self.dt;
        is.positive(path, dt);
        if dt.is_finite() && dt > 0.0 {
            let ns = dt * 1e9;
            if (ns - libm::round(ns)).abs() > 1e-3 || !(1.0..=1e12).contains(&ns) {
                is.push(
                    path,
                    format!("expected a whole number of nanoseconds between 1 ns and 1000 s, found {}", number(dt)),
                );
            }
        }
    }

    /// The UAV at `path` starts and ends inside the world (when the bounds and the poses are
    /// numbers at all; their own checks report them otherwise).
    fn check_inside_bounds(&self, u: &UavSpec<P>, path: &str, is: &mut Issues) {
        for (name, pose) in [("start", u.start), ("goal", u.goal)] {
            if pose.x.is_finite()
                && pose.y.is_finite()
                && self.world.bounds_finite()
                && !self.world.contains(pose.x, pose.y)
            {
                is.push(
                    format!("{path}.{name}"),
                    format!(
                        "expected a point inside the world bounds {}–{}, found {}",
                        point(self.world.min),
                        point(self.world.max),
                        point((pose.x, pose.y))
                    ),
                );
            }
        }
    }

    /// What the run would cost (ticks, UAV-ticks, recording, rays, obstacles, placement)
    /// against the limits.
    fn check_budgets(&self, is: &mut Issues) {
        let l = *is.limits();
        let ticks = self.end.max_ticks as f64;
        let uavs = self.uavs.len() as f64;
        let mut ok = is.within_limit("end.max_ticks", "ticks", ticks, l.max_ticks);
        ok &= is.within_limit("uavs", "UAVs", uavs, l.uavs);
        let mut rays_per_tick = 0.0;
        for (i, u) in self.uavs.iter().enumerate() {
            ok &= is.within_limit(&format!("uavs[{i}].sensors"), "sensors", u.sensors.len() as f64, l.sensors_per_uav);
            for sensor in &u.sensors {
                rays_per_tick += sensor.rays();
            }
        }
        // What follows from ticks, UAVs and sensors, once each of those is within its own
        // limit (one cause, one message).
        if ok {
            is.within_limit("end.max_ticks", "UAV-ticks (max_ticks × UAVs)", ticks * uavs, l.uav_ticks);
            let recorded = libm::ceil(ticks / f64::from(self.recording.every_k_ticks.max(1))) * uavs;
            is.within_limit(
                "recording.every_k_ticks",
                "recorded UAV-ticks (max_ticks / every_k_ticks × UAVs)",
                recorded,
                l.recorded_uav_ticks,
            );
            is.within_limit(
                "uavs",
                "rays cast (max_ticks × beams and rays of every sensor)",
                ticks * rays_per_tick,
                l.rays,
            );
        }
        let random = self.random_obstacles.as_ref();
        let obstacles = self.obstacles.len() as f64 + random.map_or(0.0, |r| f64::from(r.count));
        is.within_limit("obstacles", "obstacles (hand-placed and random)", obstacles, l.obstacles);
        for (i, o) in self.obstacles.iter().enumerate() {
            if let ObstacleSpec::Polygon { points } = o {
                is.within_limit(&format!("obstacles[{i}].points"), "vertices", points.len() as f64, l.polygon_vertices);
            }
        }
        if let Some(r) = random {
            let candidates = f64::from(r.count) * f64::from(r.attempts_per_obstacle);
            is.within_limit(
                "random_obstacles.attempts_per_obstacle",
                "placement candidates (count × attempts_per_obstacle)",
                candidates,
                l.placement_candidates,
            );
        }
    }

    /// Every UAV's start and goal leave its body radius free of every obstacle, hand-placed
    /// (`obstacles`, in file order) and random (after them, in draw order).
    fn check_clear_of_obstacles(&self, obstacles: &[ObstacleShape], is: &mut Issues) {
        for (i, u) in self.uavs.iter().enumerate() {
            for (name, pose) in [("start", u.start), ("goal", u.goal)] {
                let at = DVec2::new(pose.x, pose.y);
                for (k, o) in obstacles.iter().enumerate() {
                    let d = o.signed_distance(at);
                    if d < u.radius {
                        let which = if k < self.obstacles.len() {
                            format!("obstacles[{k}]")
                        } else {
                            format!("random obstacle #{}", k - self.obstacles.len())
                        };
                        let how = if d < 0.0 { "inside" } else { "touching" };
                        is.push(format!("uavs[{i}].{name}"), format!("expected a pose clear of obstacles, found it {how} {which} (clearance {}, body radius {})", if d.abs() < 1e12 { format!("{d:.3}") } else { number(d) }, number(u.radius)));
                    }
                }
            }
        }
    }
}

impl EndCondition {
    /// `max_ticks` is at least 1 (its upper bound is a cost limit, checked by the scenario).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        if self.max_ticks == 0 {
            is.push(format!("{path}.max_ticks"), "expected at least 1 tick");
        }
    }
}

impl WorldSpec {
    /// The bounds are numbers and `min < max` on both axes. Only the first bound that is not a
    /// number is reported.
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let (min, max) = (self.min, self.max);
        let finite = [("min.0", min.0), ("min.1", min.1), ("max.0", max.0), ("max.1", max.1)]
            .iter()
            .all(|(f, v)| is.finite(&format!("{path}.{f}"), *v));
        if finite && (min.0 >= max.0 || min.1 >= max.1) {
            is.push(path, format!("expected min < max on both axes, found min {}, max {}", point(min), point(max)));
        }
    }

    /// Width and height, m.
    pub fn size(&self) -> (f64, f64) {
        (self.max.0 - self.min.0, self.max.1 - self.min.1)
    }

    /// The diagonal, m: no two points of the world are farther apart.
    pub fn diagonal(&self) -> f64 {
        let (w, h) = self.size();
        libm::hypot(w, h)
    }

    /// Whether all four bounds are finite numbers.
    fn bounds_finite(&self) -> bool {
        [self.min.0, self.min.1, self.max.0, self.max.1].iter().all(|v| v.is_finite())
    }

    /// Whether `(x, y)` is inside the bounds, edges included.
    fn contains(&self, x: f64, y: f64) -> bool {
        let (min, max) = (self.min, self.max);
        x >= min.0 && x <= max.0 && y >= min.1 && y <= max.1
    }
}

impl ObstacleSpec {
    /// Finite coordinates, positive sizes, `min < max`, a strictly convex polygon of at least
    /// 3 vertices (its vertex count against the limit is checked by the scenario).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let p = path;
        match self {
            ObstacleSpec::Circle { center, radius } => {
                is.finite(&format!("{p}.center.0"), center.0);
                is.finite(&format!("{p}.center.1"), center.1);
                is.positive(&format!("{p}.radius"), *radius);
            }
            ObstacleSpec::Rect { min, max } => {
                let finite = [("min.0", min.0), ("min.1", min.1), ("max.0", max.0), ("max.1", max.1)]
                    .iter()
                    .fold(true, |all, (n, v)| is.finite(&format!("{p}.{n}"), *v) && all);
                if finite && (min.0 >= max.0 || min.1 >= max.1) {
                    is.push(
                        p,
                        format!("expected min < max on both axes, found min {}, max {}", point(*min), point(*max)),
                    );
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
    }
}

impl RandomObstacles {
    /// Positive radii with `min ≤ max`, a clearance ≥ 0, at least one attempt, `on_line` at
    /// most `count` (that a UAV exists for `on_line`, and the cost, are checked by the scenario).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.positive(&format!("{path}.radius.0"), self.radius.0);
        is.positive(&format!("{path}.radius.1"), self.radius.1);
        if self.radius.0 > self.radius.1 {
            is.push(format!("{path}.radius"), format!("expected min ≤ max, found {:?}", self.radius));
        }
        is.non_negative(&format!("{path}.clearance"), self.clearance);
        if self.attempts_per_obstacle == 0 {
            is.push(format!("{path}.attempts_per_obstacle"), "expected at least 1");
        }
        if self.on_line > self.count {
            is.push(
                format!("{path}.on_line"),
                format!("expected at most `count` ({}), found {}", self.count, self.on_line),
            );
        }
    }
}

impl RecordingSpec {
    /// Both periods are at least 1.
    pub fn validate(&self, path: &str, is: &mut Issues) {
        if self.every_k_ticks == 0 {
            is.push(format!("{path}.every_k_ticks"), "expected at least 1");
        }
        if self.trail_every == 0 {
            is.push(format!("{path}.trail_every"), "expected at least 1");
        }
    }
}

impl RadioSpec {
    /// The link model at `{path}.link`.
    pub fn validate(&self, path: &str, is: &mut Issues) {
        self.link.validate(&format!("{path}.link"), is);
    }
}

impl LinkSpec {
    /// The chosen model's parameters, under the variant's name (`radio.link.Disc.range`).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        match self {
            LinkSpec::Complete => {}
            LinkSpec::Disc { range } => is.positive(&format!("{path}.Disc.range"), *range),
            LinkSpec::PathLoss(p) => p.validate(&format!("{path}.PathLoss"), is),
        }
    }
}

impl PathLossSpec {
    /// Positive physical constants, finite powers, `0 < nlos_factor ≤ 1`.
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let at = |f: &str| format!("{path}.{f}");
        is.positive(&at("speed_of_light"), self.speed_of_light);
        is.positive(&at("carrier_hz"), self.carrier_hz);
        is.positive(&at("exponent"), self.exponent);
        is.positive(&at("snr_threshold"), self.snr_threshold);
        is.finite(&at("transmit_dbm"), self.transmit_dbm);
        is.finite(&at("noise_dbm"), self.noise_dbm);
        if !(self.nlos_factor > 0.0 && self.nlos_factor <= 1.0) {
            is.push(
                at("nlos_factor"),
                format!("expected 0 < k ≤ 1 (a power attenuation), found {}", number(self.nlos_factor)),
            );
        }
    }
}

impl<P: PlannerChoice> UavSpec<P> {
    /// The UAV's own fields: its poses, sizes, limits, initial speed, sensors and planner
    /// parameters (its id's uniqueness, its poses against the world and the obstacles, and its
    /// cost are checked by the scenario).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let p = path;
        self.start.validate(&format!("{p}.start"), is);
        self.goal.validate(&format!("{p}.goal"), is);
        is.positive(&format!("{p}.goal_tolerance"), self.goal_tolerance);
        is.positive(&format!("{p}.radius"), self.radius);
        let l = &self.limits;
        l.validate(&format!("{p}.limits"), is);
        if let Some(v0) = self.initial_speed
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
        for (k, s) in self.sensors.iter().enumerate() {
            s.validate(&format!("{p}.sensors[{k}]"), is);
        }
        self.planner.validate(&format!("{p}.planner"), is);
    }
}

impl PoseSpec {
    /// Finite coordinates, a heading in radians within [−2π, 2π].
    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.finite(&format!("{path}.x"), self.x);
        is.finite(&format!("{path}.y"), self.y);
        let h = self.heading;
        if is.finite(&format!("{path}.heading"), h) && h.abs() > std::f64::consts::TAU {
            is.push(
                format!("{path}.heading"),
                format!(
                    "expected radians in [−2π, 2π], found {} (degrees? {}° is {} rad)",
                    number(h),
                    number(h),
                    if h.abs() < 1e12 { format!("{:.4}", h.to_radians()) } else { number(h.to_radians()) }
                ),
            );
        }
    }
}

impl LimitsSpec {
    /// Speeds ≥ 0 with `speed_min ≤ speed_max`, positive rates, a bank angle in (0, π/2).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let lp = path;
        is.non_negative(&format!("{lp}.speed_min"), self.speed_min);
        is.positive(&format!("{lp}.speed_max"), self.speed_max);
        is.positive(&format!("{lp}.turn_rate_max"), self.turn_rate_max);
        is.positive(&format!("{lp}.accel_max"), self.accel_max);
        is.positive(&format!("{lp}.turn_accel_max"), self.turn_accel_max);
        if self.speed_min.is_finite() && self.speed_max.is_finite() && self.speed_min > self.speed_max {
            is.push(
                lp,
                format!(
                    "expected speed_min ≤ speed_max, found {} > {}",
                    number(self.speed_min),
                    number(self.speed_max)
                ),
            );
        }
        if let Some(b) = self.bank_max
            && is.finite(&format!("{lp}.bank_max"), b)
            && !(b > 0.0 && b < std::f64::consts::FRAC_PI_2)
        {
            is.push(format!("{lp}.bank_max"), format!("expected a bank angle in (0, π/2) rad, found {}", number(b)));
        }
    }
}

impl SensorSpec {
    /// A positive range; for radar and ray fan a field of view in (0, 2π] and 1 to 4096 beams
    /// or rays (the sensor count and the rays cast are cost limits, checked by the scenario).
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let sp = path;
        match self {
            SensorSpec::RangeDisc { range } => is.positive(&format!("{sp}.range"), *range),
            SensorSpec::Radar { range, fov, beams: n } | SensorSpec::RayFan { range, fov, rays: n } => {
                is.positive(&format!("{sp}.range"), *range);
                let field = if matches!(self, SensorSpec::Radar { .. }) { "beams" } else { "rays" };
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

    /// Rays this sensor casts each tick (0 for a range disc).
    fn rays(&self) -> f64 {
        match self {
            SensorSpec::RangeDisc { .. } => 0.0,
            SensorSpec::Radar { beams: n, .. } | SensorSpec::RayFan { rays: n, .. } => f64::from(*n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{number, rounded};

    #[test]
    fn computed_numbers_print_with_six_significant_digits_and_written_ones_as_written() {
        assert_eq!(rounded(1414.213562373095), "1414.21");
        assert_eq!(rounded(72794.04685324046), "72794");
        assert_eq!(rounded(0.0300000001), "0.03");
        assert_eq!(rounded(7.279404685324047e299), "7.2794e299");
        assert_eq!(rounded(-2.5e-9), "-2.5e-9");
        assert_eq!(rounded(100.0), "100");
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(45.0), "45");
        assert_eq!(number(0.6), "0.6");
    }
}
