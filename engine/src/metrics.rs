//! Engine-level metrics every run reports, whatever the planner: path length, arrival time,
//! clearance, separation, crashes, and paper 003 §II.A's smoothness measures.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use serde::Serialize;

/// Which way a metric is better, for reports and plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    Lower,
    Higher,
    /// Neither: a setting echoed back, a count of work done, a size.
    Neither,
}

/// How a run combines its UAVs' values of one metric into the run's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Aggregate {
    /// The least over the UAVs (a minimum clearance stays a minimum).
    Min,
    /// The largest over the UAVs.
    Max,
    Mean,
    Sum,
    /// How many UAVs report a non-zero value (a flag per UAV).
    Count,
}

impl Better {
    pub fn as_str(self) -> &'static str {
        match self {
            Better::Lower => "lower",
            Better::Higher => "higher",
            Better::Neither => "neither",
        }
    }
}

impl Aggregate {
    pub fn as_str(self) -> &'static str {
        match self {
            Aggregate::Min => "min",
            Aggregate::Max => "max",
            Aggregate::Mean => "mean",
            Aggregate::Sum => "sum",
            Aggregate::Count => "count",
        }
    }

    /// The run's value of `values` (`None` when no UAV reported one).
    pub fn of(self, values: impl IntoIterator<Item = f64>) -> Option<f64> {
        let mut it = values.into_iter();
        let first = it.next()?;
        let (mut n, mut acc) = (1.0, if self == Aggregate::Count { f64::from(u8::from(first != 0.0)) } else { first });
        for v in it {
            n += 1.0;
            acc = match self {
                Aggregate::Min => acc.min(v),
                Aggregate::Max => acc.max(v),
                Aggregate::Mean | Aggregate::Sum => acc + v,
                Aggregate::Count => acc + f64::from(u8::from(v != 0.0)),
            };
        }
        Some(if self == Aggregate::Mean { acc / n } else { acc })
    }
}

/// One metric, declared once: its name, unit, meaning, which way is better, how a run
/// aggregates its UAVs, and whether it describes a flight (undefined for a run that did not
/// fly: a fault, a failed plan, a run that never started). Reports, CSV, SQLite and OMPL logs
/// take their units and labels from here.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MetricDecl {
    pub name: &'static str,
    /// SI symbol (`m`, `s`, `rad/s`, `km`); empty for counts and ratios.
    pub unit: &'static str,
    /// One line for people.
    pub meaning: &'static str,
    pub better: Better,
    pub aggregate: Aggregate,
    pub flight: bool,
    /// A time to an event (censored): the run's value is the event's time where the metric
    /// named here (of the same planner, else the run metric of that name, e.g. `success`) is
    /// positive, else the time the run stopped watching (a censoring time). Reports give
    /// success rate, Kaplan–Meier median and restricted mean, never a ratio.
    pub event: Option<&'static str>,
}

impl MetricDecl {
    /// A metric that is better neither way, averaged over the UAVs, defined for every run.
    pub const fn new(name: &'static str, unit: &'static str, meaning: &'static str) -> Self {
        Self { name, unit, meaning, better: Better::Neither, aggregate: Aggregate::Mean, flight: false, event: None }
    }
    pub const fn lower(mut self) -> Self {
        self.better = Better::Lower;
        self
    }
    pub const fn higher(mut self) -> Self {
        self.better = Better::Higher;
        self
    }
    pub const fn min(mut self) -> Self {
        self.aggregate = Aggregate::Min;
        self
    }
    pub const fn max(mut self) -> Self {
        self.aggregate = Aggregate::Max;
        self
    }
    pub const fn sum(mut self) -> Self {
        self.aggregate = Aggregate::Sum;
        self
    }
    pub const fn count(mut self) -> Self {
        self.aggregate = Aggregate::Count;
        self
    }
    /// Undefined for a run that did not fly.
    pub const fn flight(mut self) -> Self {
        self.flight = true;
        self
    }
    /// A censored time to an event, observed where metric `observed` is positive (see
    /// [`MetricDecl::event`]).
    pub const fn time_to_event(mut self, observed: &'static str) -> Self {
        self.event = Some(observed);
        self
    }

    /// "path length (m)", or the name alone for a unitless metric.
    pub fn label(&self) -> String {
        let human = self.name.replace('_', " ");
        if self.unit.is_empty() { human } else { format!("{human} ({})", self.unit) }
    }
}

/// The declaration named `name` in `decls`.
pub fn find_decl<'a>(decls: &'a [MetricDecl], name: &str) -> Option<&'a MetricDecl> {
    decls.iter().find(|d| d.name == name)
}

/// Running measurements of one UAV, updated in the measure phase.
#[derive(Component, Debug, Clone, Serialize)]
pub struct FlightMetrics {
    /// Flown distance, m (sum of per-tick displacements).
    pub path_length: f64,
    /// Sim time of arrival, s.
    pub arrival_time_s: Option<f64>,
    /// Least distance between the body and any obstacle surface, m (negative = penetration).
    pub min_clearance: f64,
    /// Least centre-to-centre distance minus both radii to any other UAV still in the air, m.
    pub min_separation: f64,
    pub crashes: u32,
    /// Paper 003 Definition 1: GS = Σ C_i / PT, rad/s.
    pub global_smoothness: f64,
    /// Paper 003 Definition 2: LS = max C_i, rad/s.
    pub local_smoothness: f64,
    /// Paper 003: PT, the number of yaw-rate changes.
    pub yaw_rate_changes: u64,
    #[serde(skip)]
    pub smoothness: YawRateChanges,
}

/// The running state behind paper 003's smoothness measures, from the yaw rate each UAV flew.
///
/// A yaw-rate *change* is a maximal run of consecutive ticks whose flown yaw rate moves the
/// same way (all up, or all down); C_i is the size of that run's total move. So one decision
/// ramped over several ticks by the rate-of-turn limit is one change of its full size, and a
/// polyline corner (the rate jumps up for one tick and back) is two. Changes smaller than
/// [`FlightMetrics::YAW_RATE_EPSILON`] per tick are none.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct YawRateChanges {
    last_rate: Option<f64>,
    /// Completed changes: count, sum and largest C_i.
    closed: (u64, f64, f64),
    /// The change in progress: its direction (−1, 0 = none, 1) and its move so far.
    open: (i8, f64),
}

impl Default for FlightMetrics {
    fn default() -> Self {
        Self {
            path_length: 0.0,
            arrival_time_s: None,
            min_clearance: f64::INFINITY,
            min_separation: f64::INFINITY,
            crashes: 0,
            global_smoothness: 0.0,
            local_smoothness: 0.0,
            yaw_rate_changes: 0,
            smoothness: YawRateChanges::default(),
        }
    }
}

impl FlightMetrics {
    /// A per-tick move of the flown yaw rate smaller than this is no change (rad/s).
    pub const YAW_RATE_EPSILON: f64 = 1e-9;

    /// Paper 003 §II.A (GS = Σ C_i / PT, LS = max C_i, PT = number of changes), from the yaw
    /// rate the UAV actually flew this tick (its heading change over dt), whatever planner
    /// or curve follower moved it; see [`YawRateChanges`] for what counts as one change.
    pub fn observe_flown_turn_rate(&mut self, omega: f64) {
        let s = &mut self.smoothness;
        if let Some(prev) = s.last_rate {
            let step = omega - prev;
            let direction = if step.abs() <= Self::YAW_RATE_EPSILON {
                0
            } else if step > 0.0 {
                1
            } else {
                -1
            };
            if direction != 0 && direction == s.open.0 {
                s.open.1 += step;
            } else {
                if s.open.0 != 0 {
                    let c = s.open.1.abs();
                    s.closed = (s.closed.0 + 1, s.closed.1 + c, s.closed.2.max(c));
                }
                s.open = (direction, if direction == 0 { 0.0 } else { step });
            }
        }
        s.last_rate = Some(omega);
        let (mut n, mut sum, mut max) = s.closed;
        if s.open.0 != 0 {
            let c = s.open.1.abs();
            (n, sum, max) = (n + 1, sum + c, max.max(c));
        }
        self.yaw_rate_changes = n;
        self.local_smoothness = max;
        self.global_smoothness = if n == 0 { 0.0 } else { sum / n as f64 };
    }
}

/// The per-UAV line of the final metrics.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct UavReport {
    pub id: u32,
    pub planner: String,
    pub status: crate::components::FlightStatus,
    pub arrived: bool,
    /// `null` when it never came within range of anything (JSON has no infinity).
    #[serde(flatten)]
    pub metrics: FlightMetricsJson,
}

/// [`FlightMetrics`] with infinities turned into `null` for JSON.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct FlightMetricsJson {
    pub path_length: f64,
    pub arrival_time_s: Option<f64>,
    pub min_clearance: Option<f64>,
    pub min_separation: Option<f64>,
    pub crashes: u32,
    pub global_smoothness: f64,
    pub local_smoothness: f64,
    pub yaw_rate_changes: u64,
}

impl From<&FlightMetrics> for FlightMetricsJson {
    fn from(m: &FlightMetrics) -> Self {
        let fin = |v: f64| v.is_finite().then_some(v);
        Self {
            path_length: m.path_length,
            arrival_time_s: m.arrival_time_s,
            min_clearance: fin(m.min_clearance),
            min_separation: fin(m.min_separation),
            crashes: m.crashes,
            global_smoothness: m.global_smoothness,
            local_smoothness: m.local_smoothness,
            yaw_rate_changes: m.yaw_rate_changes,
        }
    }
}

/// The final metrics of a run; goes into the replay (`/sortie/metrics`) and `--metrics`.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct RunReport {
    pub scenario: String,
    pub seed: u64,
    pub ticks: u64,
    pub sim_time_s: f64,
    /// `complete`, or `fault: …` when the run was stopped.
    pub outcome: String,
    pub uavs: Vec<UavReport>,
    /// Planner-specific figures, by UAV id then name (sorted).
    pub planner_metrics: Vec<PlannerMetric>,
}

/// One planner-specific figure (e.g. `rrt_length`), reported beside the engine metrics.
#[derive(Debug, Clone, Serialize, PartialEq, serde::Deserialize)]
pub struct PlannerMetric {
    pub uav_id: u32,
    pub name: String,
    pub value: f64,
}

/// A per-iteration series a planner reports (e.g. PSO's global best), for convergence plots;
/// `None` where the iteration has no value (e.g. no feasible solution yet). Curves go to batch
/// results, not into the replay.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct PlannerCurve {
    pub uav_id: u32,
    pub name: String,
    pub values: Vec<Option<f64>>,
}

/// Wall time planners spent planning during the ticks (replans, MPC solves), summed over
/// UAVs, with the distribution of single plans. Read from the wall clock, so it is never part
/// of the state or the replay; it reaches the run's result and batch lines (`plan_wall_s`,
/// `plan_wall_median_s`, …) only.
#[derive(Resource, Debug, Default)]
pub struct PlanningWallTime {
    pub total: std::time::Duration,
    /// How many plans `total` covers.
    pub plans: u64,
    /// The longest single plan.
    pub longest: std::time::Duration,
    /// Plans by duration in logarithmic bins ([`WALL_BIN_RATIO`] wide from
    /// [`WALL_BIN_FLOOR_NS`]): fixed memory whatever the run's length; quantiles within 2 %.
    bins: Vec<u64>,
    /// The critical path of the ticks closed so far: per tick, its longest plan, summed (the
    /// planning time if every plan of a tick ran in parallel: one per MPC group, one per UAV).
    critical_closed: std::time::Duration,
    /// The tick being planned and its longest plan so far.
    open_tick: Option<(u64, std::time::Duration)>,
}

/// The lower edge of the first duration bin, ns (shorter plans count in it).
pub const WALL_BIN_FLOOR_NS: f64 = 100.0;
/// Each duration bin is this much wider than the one before.
pub const WALL_BIN_RATIO: f64 = 1.02;
/// Bins up to 100 ns × 1.02^1400 ≈ 10⁴ s; longer plans count in the last.
const WALL_BINS: usize = 1400;

impl PlanningWallTime {
    /// Adds one timed plan, made at `tick`.
    pub fn add(&mut self, tick: u64, elapsed: std::time::Duration) {
        match &mut self.open_tick {
            Some((open, longest)) if *open == tick => *longest = (*longest).max(elapsed),
            open => {
                if let Some((_, longest)) = open.replace((tick, elapsed)) {
                    self.critical_closed += longest;
                }
            }
        }
        self.total += elapsed;
        self.plans += 1;
        self.longest = self.longest.max(elapsed);
        if self.bins.is_empty() {
            self.bins = vec![0; WALL_BINS];
        }
        let ns = elapsed.as_nanos() as f64;
        let bin =
            if ns <= WALL_BIN_FLOOR_NS { 0.0 } else { libm::log(ns / WALL_BIN_FLOOR_NS) / libm::log(WALL_BIN_RATIO) };
        self.bins[(bin as usize).min(WALL_BINS - 1)] += 1;
    }

    /// The critical path: per tick, the longest plan made in it, summed over the ticks.
    pub fn critical_path(&self) -> std::time::Duration {
        self.critical_closed + self.open_tick.map_or(std::time::Duration::ZERO, |(_, longest)| longest)
    }

    /// The q-quantile of single plans' durations (geometric middle of its bin), seconds;
    /// `None` before any plan.
    pub fn quantile_s(&self, q: f64) -> Option<f64> {
        if self.plans == 0 {
            return None;
        }
        let rank = (q.clamp(0.0, 1.0) * self.plans as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (i, &count) in self.bins.iter().enumerate() {
            seen += count;
            if seen >= rank {
                let mid = WALL_BIN_FLOOR_NS * libm::pow(WALL_BIN_RATIO, i as f64 + 0.5);
                return Some((mid * 1e-9).min(self.longest.as_secs_f64()));
            }
        }
        Some(self.longest.as_secs_f64())
    }
}

/// Planner figures collected during the run, kept by UAV id then name so a planner can update
/// its figures every tick cheaply and the report reads them in a fixed order.
#[derive(Resource, Debug, Default)]
pub struct PlannerMetrics {
    figures: BTreeMap<u32, BTreeMap<String, f64>>,
    curves: BTreeMap<u32, BTreeMap<String, Vec<Option<f64>>>>,
}

impl PlannerMetrics {
    /// Sets a UAV's figure. A value that is not finite is undefined for this UAV (a bound
    /// that does not exist, a mean of nothing): the figure is absent, never NaN or `null`.
    pub fn set(&mut self, uav_id: u32, name: &str, value: f64) {
        let of_uav = self.figures.entry(uav_id).or_default();
        if !value.is_finite() {
            of_uav.remove(name);
            return;
        }
        match of_uav.get_mut(name) {
            Some(v) => *v = value,
            None => {
                of_uav.insert(name.to_owned(), value);
            }
        }
    }

    pub fn set_curve(&mut self, uav_id: u32, name: &str, values: Vec<Option<f64>>) {
        self.curves.entry(uav_id).or_default().insert(name.to_owned(), values);
    }

    /// The figures, sorted by (UAV id, name).
    pub fn sorted(&self) -> Vec<PlannerMetric> {
        self.figures
            .iter()
            .flat_map(|(&uav_id, m)| {
                m.iter().map(move |(name, &value)| PlannerMetric { uav_id, name: name.clone(), value })
            })
            .collect()
    }

    /// The curves, sorted by (UAV id, name).
    pub fn sorted_curves(&self) -> Vec<PlannerCurve> {
        self.curves
            .iter()
            .flat_map(|(&uav_id, m)| {
                m.iter().map(move |(name, values)| PlannerCurve { uav_id, name: name.clone(), values: values.clone() })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The critical path takes each tick's longest plan: plans of one tick count as parallel.
    #[test]
    fn the_critical_path_sums_each_ticks_longest_plan() {
        let ms = std::time::Duration::from_millis;
        let mut wall = PlanningWallTime::default();
        assert_eq!(wall.critical_path(), ms(0));
        for (tick, t) in [(0, 3), (0, 5), (0, 1), (1, 2), (3, 4), (3, 7)] {
            wall.add(tick, ms(t));
        }
        assert_eq!(wall.total, ms(22));
        assert_eq!(wall.critical_path(), ms(5 + 2 + 7));
    }

    #[test]
    fn a_run_aggregates_its_uavs_as_declared() {
        let v = [4.47, 2.95, 6.0];
        assert_eq!(Aggregate::Min.of(v), Some(2.95), "a minimum stays a minimum");
        assert_eq!(Aggregate::Max.of(v), Some(6.0));
        assert_eq!(Aggregate::Sum.of(v), Some(4.47 + 2.95 + 6.0));
        assert!((Aggregate::Mean.of(v).unwrap() - (4.47 + 2.95 + 6.0) / 3.0).abs() < 1e-12);
        assert_eq!(Aggregate::Count.of([1.0, 0.0, 1.0, 2.0]), Some(3.0), "UAVs with a non-zero value");
        assert_eq!(Aggregate::Min.of([]), None, "no UAV reported it");
    }

    #[test]
    fn a_figure_that_is_not_finite_is_absent() {
        let mut m = PlannerMetrics::default();
        m.set(1, "l_shortest", 3.0);
        m.set(1, "l_shortest", f64::NAN);
        m.set(1, "bound", f64::INFINITY);
        m.set(1, "kept", 1.0);
        let names: Vec<String> = m.sorted().into_iter().map(|f| f.name).collect();
        assert_eq!(names, ["kept"]);
    }

    #[test]
    fn planner_figures_update_in_place_and_come_out_sorted() {
        let mut m = PlannerMetrics::default();
        m.set(2, "replans", 1.0);
        m.set(1, "path_cost", 5.0);
        m.set(1, "expanded", 3.0);
        m.set(2, "replans", 4.0);
        let got: Vec<(u32, String, f64)> = m.sorted().into_iter().map(|f| (f.uav_id, f.name, f.value)).collect();
        assert_eq!(got, vec![(1, "expanded".into(), 3.0), (1, "path_cost".into(), 5.0), (2, "replans".into(), 4.0)]);
        m.set_curve(1, "b", vec![Some(1.0)]);
        m.set_curve(1, "a", vec![None]);
        m.set_curve(1, "b", vec![Some(2.0)]);
        let curves = m.sorted_curves();
        assert_eq!(curves.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(curves[1].values, vec![Some(2.0)]);
    }

    /// Paper 003 §II.A on a hand-made yaw-rate sequence: changes 0.1, 0.3, 0.2 → PT = 3,
    /// GS = 0.2, LS = 0.3; repeats are not changes.
    #[test]
    fn smoothness_follows_paper_003_definitions() {
        let mut m = FlightMetrics::default();
        for w in [0.0, 0.0, 0.1, 0.1, -0.2, 0.0, 0.0] {
            m.observe_flown_turn_rate(w);
        }
        assert_eq!(m.yaw_rate_changes, 3);
        assert!((m.global_smoothness - 0.2).abs() < 1e-12);
        assert!((m.local_smoothness - 0.3).abs() < 1e-12);
    }
}

#[cfg(test)]
mod smoothness_tests {
    use super::FlightMetrics;

    fn measured(rates: &[f64]) -> (f64, f64, u64) {
        let mut m = FlightMetrics::default();
        for &w in rates {
            m.observe_flown_turn_rate(w);
        }
        (m.global_smoothness, m.local_smoothness, m.yaw_rate_changes)
    }

    /// One decision (0 → 0.3 rad/s) ramped by a rate-of-turn limit over three ticks is one
    /// change of its full size, as paper 003 counts a planning decision.
    #[test]
    fn a_ramped_decision_is_one_change() {
        let (gs, ls, pt) = measured(&[0.0, 0.1, 0.2, 0.3, 0.3, 0.3]);
        assert_eq!(pt, 1);
        assert!((gs - 0.3).abs() < 1e-12 && (ls - 0.3).abs() < 1e-12);
    }

    /// A polyline corner: the heading jumps in one tick, so the flown rate spikes and falls
    /// back: two changes (regression: polyline tracks reported 0 for GS, LS and PT).
    #[test]
    fn a_polyline_corner_is_two_changes() {
        let (gs, ls, pt) = measured(&[0.0, 0.0, 5.0, 0.0, 0.0]);
        assert_eq!((pt, gs, ls), (2, 5.0, 5.0));
    }

    #[test]
    fn steady_flight_has_no_change() {
        assert_eq!(measured(&[0.2; 10]), (0.0, 0.0, 0));
        let (gs, _, pt) = measured(&[0.0, 0.2, 0.2, -0.1, -0.1]);
        assert_eq!(pt, 2, "up, then down");
        assert!((gs - 0.25).abs() < 1e-12);
    }
}
