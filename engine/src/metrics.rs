//! Engine-level metrics every run reports, whatever the planner: path length, arrival time,
//! clearance, separation, crashes, and paper 003 §II.A's smoothness measures.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use serde::Serialize;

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
    pub yaw_rate_change_sum: f64,
    #[serde(skip)]
    pub last_commanded_turn_rate: Option<f64>,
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
            yaw_rate_change_sum: 0.0,
            last_commanded_turn_rate: None,
        }
    }
}

impl FlightMetrics {
    /// A change of commanded yaw rate smaller than this is not a change (rad/s).
    pub const YAW_RATE_EPSILON: f64 = 1e-9;

    /// Paper 003 §II.A: C_i is the change of yaw rate at a planning change; PT counts them.
    /// sortie measures the *commanded* yaw rate (the planner's decision), not the rate-limited
    /// applied one, so a single decision is one change, as in the paper.
    pub fn observe_commanded_turn_rate(&mut self, omega: f64) {
        if let Some(prev) = self.last_commanded_turn_rate {
            let c = (omega - prev).abs();
            if c > Self::YAW_RATE_EPSILON {
                self.yaw_rate_changes += 1;
                self.yaw_rate_change_sum += c;
                self.local_smoothness = self.local_smoothness.max(c);
                self.global_smoothness = self.yaw_rate_change_sum / self.yaw_rate_changes as f64;
            }
        }
        self.last_commanded_turn_rate = Some(omega);
    }
}

/// The per-UAV line of the final metrics.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize, PartialEq)]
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

/// Wall time planners spent planning during the ticks (replans), summed over UAVs. Read from
/// the wall clock, so it is never part of the state or the replay; it reaches the run's
/// result and batch lines (`plan_wall_s`) only.
#[derive(Resource, Debug, Default)]
pub struct PlanningWallTime {
    pub total: std::time::Duration,
    /// How many plans `total` covers.
    pub plans: u64,
}

impl PlanningWallTime {
    /// Adds one timed plan.
    pub fn add(&mut self, elapsed: std::time::Duration) {
        self.total += elapsed;
        self.plans += 1;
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
    pub fn set(&mut self, uav_id: u32, name: &str, value: f64) {
        let of_uav = self.figures.entry(uav_id).or_default();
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
            m.observe_commanded_turn_rate(w);
        }
        assert_eq!(m.yaw_rate_changes, 3);
        assert!((m.global_smoothness - 0.2).abs() < 1e-12);
        assert!((m.local_smoothness - 0.3).abs() < 1e-12);
    }
}
