//! Parameters of the `woa` planner: paper 002 Table 1 and §3.1 where it gives a value (τ = 300,
//! θ = π/9, h_max = 150 m, λ₁ = 0.6 with λ₁ + λ₂ = 1); the rest are ours, documented here and
//! in docs/planners/woa.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

/// The search method (paper 002's ASWOA and the baselines it compares against).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SearchMethod {
    /// Adaptive whale search with path marking (eqs. 1–11): the shared map η steers each
    /// move to the least-searched admissible neighbour, the whale update breaks ties.
    #[default]
    Aswoa,
    /// Plain WOA: the whale update alone (no marking), fitness with ω = 1.
    Woa,
    /// PSO on the same grid and fitness (ω 0.8, c₁ = c₂ = 2).
    Pso,
    /// GWO on the same grid and fitness (α, β, δ = the three fittest UAVs).
    Gwo,
}

/// Which eq. (7) ASWOA ranks by.
///
/// As printed, λ₁ is inert: ω = 2τ/(t + 1) ≥ 2 (t < τ), so a one-step difference in η moves
/// λ₁ω e^{η+1} by at least λ₁·2·e(e − 1) ≥ 0.93 for λ₁ ≥ 0.1, while the whole repeat term
/// λ₂ log₂(RP/(SN + 1) + 1) lies in [0, λ₂), below 0.9 for λ₂ ≤ 0.9 (RP ≤ SN): whenever two
/// cells' η differ, η decides, whatever λ₁ in [0.1, 0.9].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fitness {
    /// Eq. (7) as printed: λ₁ ω e^{η+1} + λ₂ log₂(RP/(SN + 1) + 1).
    #[default]
    Printed,
    /// Both terms in [0, 1] (ours, so that λ₁ acts): λ₁ e^{η − η_max} + λ₂ log₂(RP/(SN + 1) +
    /// 1), η_max the largest count in the UAV's map; the repeat term is below 1 already
    /// (RP ≤ SN). Eq. (8)'s ω is left out: scaled to [0, 1] it is 1/(t + 1), which would make
    /// the first term vanish within a few steps and λ₁ inert the other way.
    Normalised,
}

/// How PSO's personal best is kept (issue 34). Eq. (7)'s fitness is not fixed: a cell's η
/// grows as the swarm searches it and RP grows when a UAV comes back, so the value a cell had
/// when the particle stood there goes stale.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PsoMemory {
    /// Every step the personal best is re-evaluated as the fitness UAV i would have were it to
    /// move there now (its map's η and RP, SN as that move would leave them), before it is
    /// compared with the current cell: the memory re-evaluation of PSO for changing
    /// landscapes (Hu & Eberhart 2002, Carlisle & Dozier 2002).
    #[default]
    Reevaluated,
    /// The fitness stored when the cell was reached, never updated (literal PSO): the first
    /// fresh cell keeps the lowest value, so every particle is pulled back toward where it
    /// started (the ablation).
    Kept,
}

/// Where the target the UAVs search for lies (issue 34).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Target {
    /// The UAVs' common `goal`: one fixed cell for every seed (the paper's Fig. 7 setting as
    /// we read it; kept as the regression case).
    #[default]
    Goal,
    /// One cell drawn per run seed (the `woa/target` stream), uniformly over the free cells
    /// no UAV starts in; with `within_moves: Some(k)`, only cells at most k moves (Chebyshev
    /// distance, Fig. 2's eight moves) from a start cell, so a first find at step k is
    /// possible. The drawn cell's centre becomes every `woa` UAV's goal before tick 0 (the
    /// replay's goals are the drawn ones).
    Drawn {
        /// Largest distance from the nearest start cell, moves (`None`: anywhere).
        #[serde(default)]
        within_moves: Option<u32>,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WoaParams {
    /// The search method: the paper's ASWOA or a baseline (see [`SearchMethod`]).
    pub method: SearchMethod,
    /// λ₁ of eq. (7); λ₂ = 1 − λ₁ (§3.1: λ₁ + λ₂ = 1; Table 2 picks 0.6).
    pub lambda1: f64,
    /// Eq. (7) as printed (`Printed`, default; λ₁ is inert there) or with both terms in
    /// [0, 1] (`Normalised`, see [`Fitness`]).
    pub fitness: Fitness,
    /// τ: search steps at most (300); β = 2 − 2t/τ.
    pub horizon: u32,
    /// b: the logarithmic spiral's constant (1, as in WOA).
    pub spiral: f64,
    /// Flying height, m (Table 1's h_max = 150 m): with θ = π/9 the coverage radius is
    /// R = h·tan θ = 54.6 m, and a cell is 2R wide (§2.1: "R is half of the cell").
    pub altitude: f64,
    /// θ: the detector's cone half angle, rad (π/9).
    pub detector_half_angle: f64,
    /// The target: the UAVs' common goal (`Goal`, default) or a cell drawn per seed
    /// (`Drawn(within_moves: None)`; see [`Target`]).
    pub target: Target,
    /// PSO only: its personal best re-evaluated on the current map every step
    /// (`Reevaluated`, default) or kept at the value it had when found (`Kept`, the ablation;
    /// see [`PsoMemory`]).
    pub pso_memory: PsoMemory,
}

impl Default for WoaParams {
    fn default() -> Self {
        Self {
            method: SearchMethod::Aswoa,
            lambda1: 0.6,
            fitness: Fitness::Printed,
            horizon: 300,
            spiral: 1.0,
            altitude: 150.0,
            detector_half_angle: core::f64::consts::PI / 9.0,
            target: Target::Goal,
            pso_memory: PsoMemory::Reevaluated,
        }
    }
}

/// Steps of one search at most.
pub const MAX_HORIZON: u32 = 1_000_000;

impl WoaParams {
    /// R = h·tan θ.
    pub fn coverage_radius(&self) -> f64 {
        self.altitude * libm::tan(self.detector_half_angle)
    }

    pub fn validate(&self, path: &str, is: &mut Issues) {
        let at = |f: &str| format!("{path}.{f}");
        if let Target::Drawn { within_moves: Some(0) } = self.target {
            is.push(at("target.Drawn.within_moves"), "expected at least 1 move: a cell 0 moves from a start is a start cell, where no target is drawn");
        }
        if !(self.lambda1 >= 0.0 && self.lambda1 <= 1.0) {
            is.push(at("lambda1"), format!("expected λ₁ in [0, 1] (λ₂ = 1 − λ₁), found {}", sortie_engine::scenario::number(self.lambda1)));
        }
        if !(1..=MAX_HORIZON).contains(&self.horizon) {
            is.push(at("horizon"), format!("expected 1 to {MAX_HORIZON} steps"));
        }
        is.positive(&at("altitude"), self.altitude);
        if !(self.detector_half_angle > 0.0 && self.detector_half_angle < core::f64::consts::FRAC_PI_2) {
            is.push(at("detector_half_angle"), "expected an angle in (0, π/2) rad");
        }
        if !self.spiral.is_finite() {
            is.push(at("spiral"), "expected a finite number");
        }
    }
}
