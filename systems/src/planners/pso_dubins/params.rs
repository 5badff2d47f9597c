//! Parameters of `pso_dubins`. Defaults are paper 000 Table 2 where it gives a value; the
//! rest are sortie's choices, each marked and recorded in docs/planners/pso_dubins.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Budget, Issues};

/// Samples of one RRT / RRT* search.
pub const RRT_SAMPLES: Budget = Budget {
    name: "pso_dubins.rrt_samples",
    unit: "RRT samples",
    limit: 50_000,
    doc: "samples of one RRT / RRT* search (the nearest-node scan is linear: about a second at the limit)",
};

/// Which path the UAV flies: the paper's method or one of the baselines it compares against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// RRT → greedy pruning → Dubins curves optimised by PSO (paper 000 §3).
    DubinsPso,
    /// The raw RRT polyline.
    Rrt,
    /// The pruned polyline.
    Pruned,
    /// Cubic B-spline smoothing of the pruned path: a stronger variant of §3.5's B-spline
    /// baseline (it starts from the path the proposed method starts from).
    BSpline,
    /// RRT* with the same sample budget, pruned and B-spline smoothed: a stronger variant of
    /// §3.5's "literature method".
    RrtStar,
    /// §3.5's B-spline baseline as the paper describes it: cubic B-spline smoothing of the
    /// raw RRT path (no pruning; "compared it with B-spline smoothing").
    BSplineRaw,
    /// §3.5's "recently published RRT*-based method" as the paper describes it: RRT* with the
    /// same sample budget, its path B-spline smoothed, without the pruning step.
    RrtStarRaw,
}

/// How the UAV follows the baked path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Flight {
    /// Flown: pure pursuit of a point `lookahead` ahead on the path, through the unicycle of
    /// eq. (3) with the UAV's limits (|ω| ≤ ω_max, |Δω| ≤ a_ω·Δt each tick).
    Tracked,
    /// Placed: the pose is set on the curve every tick (v·Δt further along); eq. (3)'s limits
    /// do not apply. For comparing the geometry of the methods' paths.
    Placed,
}

/// How each Dubins curve's word (ξ_s, ξ_g) is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum WordChoice {
    /// The paper: ξ are PSO variables (§3.4).
    Pso,
    /// sortie's option: the shortest feasible of the allowed words for the particle's poses
    /// and radius (ξ leave the search space).
    Shortest,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PsoDubinsParams {
    pub method: Method,
    /// Safety distance d_min kept between the body and every obstacle, m (Table 2: 5).
    pub safety_distance: f64,
    /// Flight speed along the baked path, m/s (sortie; r_min follows from it and the limits).
    pub cruise_speed: f64,
    /// RRT extension step, m (sortie: 30).
    pub rrt_step: f64,
    /// RRT goal bias (sortie: 0.1).
    pub rrt_goal_bias: f64,
    /// RRT sample budget (sortie: 5000); RRT* gets the same.
    pub rrt_max_samples: u32,
    /// RRT goal tolerance, m (sortie: 30).
    pub rrt_goal_tolerance: f64,
    /// RRT* rewiring radius, m (sortie: 3 × step).
    pub rrt_star_radius: f64,
    /// PSO population (Table 2: 50).
    pub particles: usize,
    /// PSO iterations (Table 2: 100).
    pub iterations: usize,
    /// Cognitive coefficient c₁ (Table 2: 2).
    pub c1: f64,
    /// Social coefficient c₂ (Table 2: 2).
    pub c2: f64,
    /// Inertia weight ω (Table 2: 0.8).
    pub inertia: f64,
    /// Radius range R_i ∈ [lo·r_min, hi·r_min] (Table 2: [1, 4]).
    pub radius_range: (f64, f64),
    /// R_p,i, the disc around each pruned waypoint its pose may move in, m (§3.4 gives no
    /// value; sortie: 40).
    pub position_radius: f64,
    /// Half-width of the heading window around the direction to the next waypoint, rad
    /// (§3.4 gives no value; sortie: π/3).
    pub heading_window: f64,
    /// How words are chosen.
    pub word_choice: WordChoice,
    /// Also allow the CCC words RLR, LRL (the paper uses only LSL, LSR, RSL, RSR).
    pub allow_ccc: bool,
    /// How the path is flown (sortie: `Tracked`; the paper's simulations place the UAV on
    /// the curve, `Placed`).
    pub flight: Flight,
    /// Pure pursuit's look-ahead distance along the path, m. Default (`None`): the distance
    /// flown while the turn rate ramps from 0 to ω_max, v·ω_max/a_ω (40 m at Table 6's limits
    /// and 20 m/s), at least two ticks of flight; docs/planners/pso_dubins.md has the sweep behind it.
    pub lookahead: Option<f64>,
}

impl Default for PsoDubinsParams {
    fn default() -> Self {
        Self {
            method: Method::DubinsPso,
            safety_distance: 5.0,
            cruise_speed: 20.0,
            rrt_step: 30.0,
            rrt_goal_bias: 0.1,
            rrt_max_samples: 5000,
            rrt_goal_tolerance: 30.0,
            rrt_star_radius: 90.0,
            particles: 50,
            iterations: 100,
            c1: 2.0,
            c2: 2.0,
            inertia: 0.8,
            radius_range: (1.0, 4.0),
            position_radius: 40.0,
            heading_window: std::f64::consts::FRAC_PI_3,
            word_choice: WordChoice::Pso,
            allow_ccc: false,
            flight: Flight::Tracked,
            lookahead: None,
        }
    }
}

/// The longest look-ahead, m, and the longest stretch of path the tracker's per-tick
/// projection searches (every 0.1 m: at most 5 000 pose evaluations a tick).
pub const MAX_LOOKAHEAD: f64 = 500.0;

impl PsoDubinsParams {
    /// The look-ahead flown with, m: the parameter, or v·ω_max/a_ω (at least 2·v·Δt), within
    /// [`MAX_LOOKAHEAD`].
    pub fn lookahead_at(&self, speed: f64, turn_rate_max: f64, turn_accel_max: f64, dt: f64) -> f64 {
        let ramp = if turn_accel_max > 0.0 { speed * turn_rate_max / turn_accel_max } else { MAX_LOOKAHEAD };
        self.lookahead.unwrap_or(ramp.max(2.0 * speed * dt)).min(MAX_LOOKAHEAD)
    }

    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.non_negative(&format!("{path}.safety_distance"), self.safety_distance);
        is.positive(&format!("{path}.cruise_speed"), self.cruise_speed);
        is.positive(&format!("{path}.rrt_step"), self.rrt_step);
        is.within(&format!("{path}.rrt_goal_bias"), self.rrt_goal_bias, 0.0, 1.0);
        if self.rrt_max_samples == 0 {
            is.push(format!("{path}.rrt_max_samples"), "expected at least 1");
        }
        let limits = *is.limits();
        is.within_budget(&format!("{path}.rrt_max_samples"), &RRT_SAMPLES, f64::from(self.rrt_max_samples));
        let evaluations = self.particles as f64 * (self.iterations as f64 + 1.0);
        is.within_limit(&format!("{path}.iterations"), "PSO evaluations (particles × (iterations + 1))", evaluations, limits.evaluations);
        is.positive(&format!("{path}.rrt_goal_tolerance"), self.rrt_goal_tolerance);
        is.positive(&format!("{path}.rrt_star_radius"), self.rrt_star_radius);
        if self.particles == 0 {
            is.push(format!("{path}.particles"), "expected at least 1");
        }
        for (n, v) in [("c1", self.c1), ("c2", self.c2), ("inertia", self.inertia)] {
            is.non_negative(&format!("{path}.{n}"), v);
        }
        is.positive(&format!("{path}.radius_range.0"), self.radius_range.0);
        if self.radius_range.0 < 1.0 || self.radius_range.1 < self.radius_range.0 {
            is.push(
                format!("{path}.radius_range"),
                format!("expected 1 ≤ lo ≤ hi (multiples of r_min), found {:?}", self.radius_range),
            );
        }
        is.non_negative(&format!("{path}.position_radius"), self.position_radius);
        if let Some(lookahead) = self.lookahead {
            is.positive(&format!("{path}.lookahead"), lookahead);
            is.within(&format!("{path}.lookahead"), lookahead, 0.0, MAX_LOOKAHEAD);
        }
        is.within(&format!("{path}.heading_window"), self.heading_window, 0.0, std::f64::consts::PI);
    }
}
