//! Parameters of the `leader_follower` planner: paper 003 §IV where it gives a value
//! (v = 0.05 km/s, Ω = π/60 rad/s, ρ = 0.1; R = 40 km is the UAV's `RangeDisc` sensor), the
//! risk constants it leaves open (see [`crate::risk::RiskModel`]), the discretisation of
//! Step 2, and the M2 baseline's settings inferred from Table II. Everything here is in
//! docs/planners/leader_follower.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

use crate::risk::RiskModel;

/// Which planner of Table II.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Paper 003's solution: a waypoint at planning events only, (ω, t) from the two-level
    /// leader-follower model (eqs. 5–16) and the decision rule set of Table I.
    #[default]
    M1,
    /// The baseline of Table II (its ref. [5]): a new heading change every `interval`
    /// seconds, picked greedily (least distance to the target after the interval) among the
    /// turns the same risk model admits.
    M2,
}

/// What M2's greedy step minimises after its interval.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Greedy {
    /// The distance to the target, with no memory and no map (an ablation: a dead end holds
    /// it until `end.max_ticks`, which the paper's M2 escapes, Fig. 6).
    Distance,
    /// The shortest way to the target round the known threats (the same estimate M1's
    /// leader falls back on): a stronger baseline that no dead end traps.
    RoundThreats,
    /// The distance to the target, and out of a dead end a boundary follow round the
    /// blocking threats until the UAV is nearer than where it was caught (Bug2's leaving
    /// rule; ours: the paper's ref. [5] is not described, but its Fig. 6 escapes both dead
    /// ends of (X)). No "must be able to circle" rule: that is M1's (see `core::Escape`).
    #[default]
    Escape,
}

/// Which way the escaping M2's boundary follow goes round its threats ([`Greedy::Escape`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FollowSide {
    /// Ours: both ways followed ahead over the known threats (`core::FOLLOW_LOOKAHEAD`
    /// events each) and the one that ends nearer the target taken, as TangentBug chooses its
    /// way round by what its range sensor shows (Kamon, Rivlin & Rimon 1998); the nearest
    /// threat's side on a tie or when neither can be flown.
    #[default]
    Lookahead,
    /// Round the nearest known threat on the side away from the line to the target (the
    /// ablation; a fixed rule as in Bug2): in a cluster it often picks the way back.
    NearestThreat,
}

/// How M1's two levels score a waypoint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum M1Model {
    /// Ours: the follower's D (eq. 6) measured round the known threats, and the leader first
    /// preferring a waypoint with a clear line to the target, then the shortest way round,
    /// then |η| (eq. 5). Each key is documented with the failure it fixes.
    #[default]
    Ours,
    /// The paper's eqs. (5)–(6) as printed (an ablation): the follower on the straight
    /// distance to the target, the leader on |η| alone (ties by D, then |ω|).
    PaperLiteral,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeaderFollowerParams {
    /// Which planner of Table II: `M1` (the paper's) or the `M2` baseline.
    pub method: Method,
    /// v, m/s (§IV: 0.05 km/s), constant.
    pub speed: f64,
    /// Ω, rad/s (§IV: π/60): |ω| ≤ Ω (eq. 12).
    pub max_yaw_rate: f64,
    /// ρ (§IV: 0.1): a point is admissible when P(w) < ρ (eq. 14).
    pub risk_threshold: f64,
    /// Eq. (4)'s constants (the paper gives none; defaults in [`RiskModel::default`]).
    pub risk: RiskModel,
    /// Step 2: ω takes this many evenly spaced values in [−Ω, Ω] (odd, so ω = 0 is one).
    pub yaw_rate_steps: u32,
    /// Step 2: t takes the values Δt, 2Δt, … up to R/v, s (R/v = 800 s at the defaults: 80).
    pub time_step: f64,
    /// Eq. (14) is checked at points this far apart along a candidate arc, m.
    pub sample_spacing: f64,
    /// Each threat's position is known to within this much on each axis, m: the seed draws
    /// the error once per threat when it is detected, and the risk is the worst case over
    /// it (ours: the paper's positions are exact; 0 restores them, and 30 seeds then repeat
    /// one run).
    pub threat_position_error: f64,
    /// M2: seconds between heading changes. Table II's M2 plans every 21.6–23.4 s (flight
    /// distance / v / PT on all ten scenarios), so 22 s.
    pub interval: f64,
    /// M2: what its greedy step minimises.
    pub m2_greedy: Greedy,
    /// M1: our two-level scoring or the paper's eqs. (5)–(6) as printed (see [`M1Model`]).
    pub m1_model: M1Model,
    /// M2: its largest yaw rate, rad/s. Table II's M2 local smoothness tops out at 0.1571 =
    /// 2·π/40 (a full reversal) in four scenarios and is π/40 in (V), so π/40.
    pub m2_max_yaw_rate: f64,
    /// M2 with `Escape`: which way a boundary follow goes round (`Lookahead`, default, or
    /// `NearestThreat`, the ablation; see [`FollowSide`]).
    pub m2_follow_side: FollowSide,
}

impl Default for LeaderFollowerParams {
    fn default() -> Self {
        use std::f64::consts::PI;
        Self {
            method: Method::M1,
            speed: 50.0,
            max_yaw_rate: PI / 60.0,
            risk_threshold: 0.1,
            risk: RiskModel::default(),
            yaw_rate_steps: 201,
            time_step: 10.0,
            sample_spacing: 250.0,
            threat_position_error: 100.0,
            interval: 22.0,
            m2_greedy: Greedy::Escape,
            m1_model: M1Model::Ours,
            m2_max_yaw_rate: PI / 40.0,
            m2_follow_side: FollowSide::Lookahead,
        }
    }
}

/// ω values at most.
pub const MAX_YAW_RATE_STEPS: u32 = 1001;
/// t values (R/v / time_step) at most.
pub const MAX_TIME_STEPS: f64 = 100_000.0;

/// Corners [`crate::regions::CostToGo`] puts round each threat (`Setup::cost_field`).
pub const COST_FIELD_SIDES: usize = 16;
/// Line 3 tries at most this many turn lengths (`Setup::turn_hard`).
pub const TURN_HARD_STEPS: usize = 1000;
/// When the target lies inside the hard turn's circle, line 3 first tries at most this many
/// straight legs (one turning radius's flight each, `Setup::straight_out`), each followed by
/// a hard turn.
pub const STRAIGHT_OUT_LEGS: usize = 4;
/// [`Greedy::Escape`] with [`FollowSide::Lookahead`]: events each side of a boundary follow
/// is flown ahead (over the known threats) to choose the side.
pub const FOLLOW_LOOKAHEAD: u32 = 20;

impl LeaderFollowerParams {
    /// An upper bound on the work of one planning event, in risk terms (one threat's term of
    /// eq. 4 at one point) and corner visits of the way round the threats: the candidates
    /// (ω values and line 3's turn lengths) × the points along the longest arc, line to the
    /// target and loiter circle × the threats; the loiter checks of every (ω, t) a follower
    /// finds feasible (each a circle's points × threats); the cost-to-go's Dijkstra (n²
    /// corner pairs × threats) and its queries (every (ω, t) × corners × threats).
    /// `longest_line` is the world's diagonal or R, whichever is longer. Checked against the
    /// planner's own counter (`Setup::work`) in the core's tests.
    pub fn event_work(&self, sensor_range: f64, longest_line: f64, threats: f64) -> f64 {
        let omega = match self.method {
            Method::M1 => self.max_yaw_rate,
            Method::M2 => self.m2_max_yaw_rate,
        };
        let interval = if self.method == Method::M2 { self.interval } else { 0.0 };
        let points = (sensor_range.max(longest_line)
            + std::f64::consts::TAU * self.speed / omega
            + self.speed * interval)
            / self.sample_spacing;
        let candidates = f64::from(self.yaw_rate_steps) + ((1 + STRAIGHT_OUT_LEGS) * (1 + TURN_HARD_STEPS)) as f64;
        let corners = COST_FIELD_SIDES as f64 * threats;
        let times = (sensor_range / self.speed / self.time_step).ceil().max(1.0);
        let m = threats.max(1.0);
        let loiter = 2.0 * std::f64::consts::TAU * self.speed / omega / self.sample_spacing + 2.0;
        let pairs = f64::from(self.yaw_rate_steps) * times;
        // The escaping M2's side choice: both sides flown ahead, each event every yaw rate's
        // interval arc and loiter check.
        let lookahead = if self.method == Method::M2 && self.m2_greedy == Greedy::Escape && self.m2_follow_side == FollowSide::Lookahead {
            let interval_points = self.speed * self.interval / self.sample_spacing + 1.0;
            2.0 * f64::from(FOLLOW_LOOKAHEAD) * f64::from(self.yaw_rate_steps) * (interval_points + loiter + 1.0) * m
        } else {
            0.0
        };
        candidates * points * m + pairs * loiter * m + (corners + 1.0) * (corners + 1.0) * m + pairs * (corners + 1.0) * m + lookahead
    }


    /// The risk model the planner plans with: eq. (4) with the distances shortened by the
    /// position error's worst case (√2 × the per-axis bound) and by `flown_error` (how far
    /// the flown path may stray from the planned arc, m).
    pub fn planning_model(&self, flown_error: f64) -> RiskModel {
        RiskModel { distance_margin: self.threat_position_error * std::f64::consts::SQRT_2 + flown_error, ..self.true_model() }
    }

    /// Eq. (4) exactly, for the measured peak risk.
    pub fn true_model(&self) -> RiskModel {
        RiskModel { distance_margin: 0.0, ..self.risk }
    }

    pub fn validate(&self, path: &str, is: &mut Issues) {
        let at = |f: &str| format!("{path}.{f}");
        is.positive(&at("speed"), self.speed);
        is.positive(&at("max_yaw_rate"), self.max_yaw_rate);
        is.positive(&at("m2_max_yaw_rate"), self.m2_max_yaw_rate);
        if !(self.risk_threshold > 0.0 && self.risk_threshold < 1.0) {
            is.push(at("risk_threshold"), "expected ρ in (0, 1)");
        }
        let r = self.risk;
        is.positive(&at("risk.outer_softness"), r.outer_softness);
        is.positive(&at("risk.inner_softness"), r.inner_softness);
        is.positive(&at("risk.elevation_softness"), r.elevation_softness);
        is.positive(&at("risk.altitude"), r.altitude);
        is.within(&at("risk.min_elevation"), r.min_elevation, -std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        is.within(&at("risk.inner_fraction"), r.inner_fraction, 0.0, 1.0);
        if self.yaw_rate_steps.is_multiple_of(2) || !(3..=MAX_YAW_RATE_STEPS).contains(&self.yaw_rate_steps) {
            is.push(at("yaw_rate_steps"), format!("expected an odd count from 3 to {MAX_YAW_RATE_STEPS} (ω = 0 must be one)"));
        }
        is.positive(&at("time_step"), self.time_step);
        is.positive(&at("sample_spacing"), self.sample_spacing);
        is.non_negative(&at("threat_position_error"), self.threat_position_error);
        is.positive(&at("interval"), self.interval);
    }
}
