//! Parameters of the `mpc` planner. Defaults are paper 000 Table 6 where the paper gives a
//! value (Δt = 0.1 s is the scenario's `dt`; v, ω, a_v, a_ω are the UAV's `limits`); every
//! other default is ours, chosen as documented here and in docs/planners/mpc.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Issues, number};

use super::nmpc::{Extension, SqpSettings, Weights};
use crate::perception::BoundaryConfig;

/// How the fleet's problems are split (paper 000 §4.4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Strategy {
    /// Each UAV solves alone; the others' last broadcast trajectories are its constraints.
    Distributed,
    /// One problem for every `mpc` UAV.
    Centralized,
    /// Groups from the covariance rule and K-means, re-formed every `regroup_interval`
    /// ticks: centralized inside a group, distributed between groups.
    #[default]
    Hybrid,
}

/// The group-count rule of §4.4: m = n when λ_max > b − b₀, 1 when λ_max < a + b₀, else
/// round(1 + (n − 1)(λ_max − (a + b₀)) / ((b − b₀) − (a + b₀))). The paper gives no values;
/// ours read λ_max as the variance of the swarm along its widest axis: a UAV swarm within
/// ≈ 150 m (λ ≤ a = 150²) interacts as one group, one spread beyond ≈ 450 m (λ ≥ b = 450²)
/// flies as singletons, b₀ = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grouping {
    /// a: below a + b₀ the fleet is one group, m² (150²).
    pub a: f64,
    /// b: above b − b₀ every UAV is its own group, m² (450²).
    pub b: f64,
    /// b₀: the rule's margin on both thresholds, m².
    pub b0: f64,
    /// T: re-group every this many ticks (Table 8 tests 10, 20, 30, 40).
    pub regroup_interval: u32,
}

impl Default for Grouping {
    fn default() -> Self {
        Self { a: 150.0 * 150.0, b: 450.0 * 450.0, b0: 0.0, regroup_interval: 10 }
    }
}

/// How the UAV turns its sensor readings into believed obstacles (§4.1–4.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensing {
    /// Boundary points within this distance are one obstacle's, m.
    pub group_gap: f64,
    /// Closer points add nothing and are dropped, m.
    pub point_spacing: f64,
    /// Boundary points kept per obstacle at most; later ones are dropped.
    pub max_points_per_obstacle: u32,
    /// Believed obstacles at most; points that would start another are dropped.
    pub max_obstacles: u32,
    /// A fit wider than this is not believed, m.
    pub max_radius: f64,
    /// Believed radius of a group too small to fit, m.
    pub min_radius: f64,
    /// Each sensed range is perturbed by a uniform draw in ±this, from the UAV's own
    /// stream (`uav/<id>/mpc/range_noise`), m: the seed's effect on a run.
    pub range_noise: f64,
}

impl Default for Sensing {
    fn default() -> Self {
        Self {
            group_gap: 20.0,
            point_spacing: 2.0,
            max_points_per_obstacle: 256,
            max_obstacles: 64,
            max_radius: 400.0,
            min_radius: 5.0,
            range_noise: 0.5,
        }
    }
}

impl Sensing {
    pub fn boundary(&self) -> BoundaryConfig {
        BoundaryConfig {
            gap: self.group_gap,
            spacing: self.point_spacing,
            max_points: self.max_points_per_obstacle as usize,
            max_groups: self.max_obstacles as usize,
            max_radius: self.max_radius,
            min_radius: self.min_radius,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcParams {
    /// How the fleet's problems are split (see [`Strategy`]).
    pub strategy: Strategy,
    /// N_p: the prediction horizon, steps of `dt` (Table 6: 15).
    pub horizon: u32,
    /// Obstacle safety distance r_safe, m (Table 6: 5).
    pub r_safe: f64,
    /// Inter-UAV safety distance d_safe, m (Table 6: 100).
    pub d_safe: f64,
    /// Distance of the transition pose along the line to the goal, m; `None` = R_sensor,
    /// the farthest the UAV can know is free (never less than the horizon's reach at v_max,
    /// N_p Δt v_max: 120 m with Table 6).
    pub lookahead: Option<f64>,
    /// Extra clearance the transition pose keeps from a believed obstacle beyond r_safe, m.
    pub transition_margin: f64,
    /// The weights of the cost J (see [`Weights`]).
    pub weights: Weights,
    /// Distance constraints on the continuation of each plan, its turn unwinding (ours;
    /// `samples: 0` is the paper's formulation): 4 points 0.5 s apart by default.
    pub extension: Extension,
    /// How the SQP iterates (see [`SqpSettings`]).
    pub sqp: SqpSettings,
    /// The hybrid strategy's group-count rule (see [`Grouping`]).
    pub grouping: Grouping,
    /// How sensor readings become believed obstacles (see [`Sensing`]).
    pub sensing: Sensing,
}

impl Default for MpcParams {
    fn default() -> Self {
        Self {
            strategy: Strategy::default(),
            horizon: 15,
            r_safe: 5.0,
            d_safe: 100.0,
            lookahead: None,
            transition_margin: 10.0,
            weights: Weights::default(),
            extension: Extension::default(),
            sqp: SqpSettings::default(),
            grouping: Grouping::default(),
            sensing: Sensing::default(),
        }
    }
}

/// The horizon at most (a centralized problem has 2 N_p variables per UAV; the QP-size
/// limit bounds the group as a whole).
pub const MAX_HORIZON: u32 = 200;
/// SQP iterations per step at most.
pub const MAX_SQP_ITERATIONS: u32 = 100;
/// A cost weight at most. J's terms are O(1) at the defaults (distances in metres over
/// the horizon's reach, speeds over v_max); a weight of 10⁶ already makes J outweigh the L1
/// penalty ρ per metre of violation, so constraints no longer hold, and 10³⁰⁸ overflows J.
pub const MAX_WEIGHT: f64 = 1e6;
/// ρ × the obstacle factor at most: the merit function's largest term per metre of
/// violation must stay far from overflow when squared distances of a whole world enter it.
pub const MAX_PENALTY: f64 = 1e12;

impl MpcParams {
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let f = |name: &str| format!("{path}.{name}");
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            is.push(f("horizon"), format!("expected 1 to {MAX_HORIZON} steps, found {}", self.horizon));
        }
        is.non_negative(&f("r_safe"), self.r_safe);
        is.non_negative(&f("d_safe"), self.d_safe);
        if let Some(l) = self.lookahead {
            is.positive(&f("lookahead"), l);
        }
        is.non_negative(&f("transition_margin"), self.transition_margin);
        let w = &self.weights;
        for (name, v) in [("terminal", w.terminal), ("heading", w.heading), ("speed", w.speed), ("turn", w.turn), ("smooth", w.smooth)] {
            is.non_negative(&f(&format!("weights.{name}")), v);
            if v.is_finite() && v > MAX_WEIGHT {
                is.push(
                    f(&format!("weights.{name}")),
                    format!("expected at most {} (J's terms are O(1): a larger weight swamps the penalty ρ that keeps the constraints), found {}", number(MAX_WEIGHT), number(v)),
                );
            }
        }
        if self.extension.samples > 100 || (self.extension.samples > 0 && self.extension.stride == 0) || self.extension.stride > 1000 {
            is.push(
                f("extension"),
                format!("expected 0 to 100 samples at a stride of 1 to 1000 steps, found {} at {}", self.extension.samples, self.extension.stride),
            );
        }
        let s = &self.sqp;
        if s.max_iterations == 0 || s.max_iterations > MAX_SQP_ITERATIONS {
            is.push(f("sqp.max_iterations"), format!("expected 1 to {MAX_SQP_ITERATIONS}, found {}", s.max_iterations));
        }
        is.positive(&f("sqp.trust_speed"), s.trust_speed);
        is.positive(&f("sqp.trust_turn"), s.trust_turn);
        is.positive(&f("sqp.tolerance"), s.tolerance);
        is.positive(&f("sqp.feasibility_tolerance"), s.feasibility_tolerance);
        is.positive(&f("sqp.penalty"), s.penalty);
        is.positive(&f("sqp.obstacle_penalty_factor"), s.obstacle_penalty_factor);
        let merit = s.penalty * s.obstacle_penalty_factor;
        if merit.is_finite() && merit > MAX_PENALTY || s.penalty.is_finite() && s.penalty > MAX_PENALTY {
            is.push(
                f("sqp.penalty"),
                format!(
                    "expected ρ and ρ × obstacle_penalty_factor at most {} (the merit function must stay far from overflow), found ρ = {} and ×{}",
                    number(MAX_PENALTY),
                    number(s.penalty),
                    number(s.obstacle_penalty_factor)
                ),
            );
        }
        let g = &self.grouping;
        is.non_negative(&f("grouping.a"), g.a);
        is.finite(&f("grouping.b"), g.b);
        is.non_negative(&f("grouping.b0"), g.b0);
        if g.a.is_finite() && g.b.is_finite() && g.b0.is_finite() && g.b - g.b0 <= g.a + g.b0 {
            is.push(
                f("grouping.b"),
                format!("expected b − b0 > a + b0 (the rule interpolates between them), found a = {}, b = {}, b0 = {}", number(g.a), number(g.b), number(g.b0)),
            );
        }
        if g.regroup_interval == 0 {
            is.push(f("grouping.regroup_interval"), "expected at least 1 tick, found 0".to_string());
        }
        let n = &self.sensing;
        is.positive(&f("sensing.group_gap"), n.group_gap);
        is.non_negative(&f("sensing.point_spacing"), n.point_spacing);
        for (name, v, max) in [("max_points_per_obstacle", n.max_points_per_obstacle, 4096), ("max_obstacles", n.max_obstacles, 1024)] {
            if v == 0 || v > max {
                is.push(f(&format!("sensing.{name}")), format!("expected 1 to {max}, found {v}"));
            }
        }
        is.positive(&f("sensing.max_radius"), n.max_radius);
        is.positive(&f("sensing.min_radius"), n.min_radius);
        is.non_negative(&f("sensing.range_noise"), n.range_noise);
    }
}
