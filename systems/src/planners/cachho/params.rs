//! Parameters of the `cachho` planner. Defaults are paper 001's (§1.3, §3.1, Table 2) where
//! it gives a value; the rest are ours, documented here and in docs/planners/cachho.md.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Issues, PathLossSpec};

use crate::optim::Method;

/// ω₁ … ω₅ of F_obj = ω₁ f_L + ω₂ f_T + ω₃ f_S + ω₄ f_R + ω₅ f_C (paper 001 eq. (10)).
///
/// The paper asks for Σω = 1 and also says "when a feasible path is found, F_obj is the path
/// length": both cannot hold. Ours keep the second (all ω = 1): a feasible swarm's F_obj is
/// its mean path length in km, the unit its Table 6 reports, and every violation adds the
/// paper's penalty of 10.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// ω₁ on f_L, the path length in `length_unit`s.
    pub length: f64,
    /// ω₂ on f_T, the waypoints turning more than θ_max (each adds `penalty`).
    pub turn: f64,
    /// ω₃ on f_S, the (instant, other UAV) pairs closer than d_min (each adds `penalty`).
    pub separation: f64,
    /// ω₄ on f_R, the risk points inside an obstacle (each adds `penalty`).
    pub risk: f64,
    /// ω₅ on f_C, the instants the swarm's link graph is not connected (each adds `penalty`).
    pub communication: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self { length: 1.0, turn: 1.0, separation: 1.0, risk: 1.0, communication: 1.0 }
    }
}

/// What a UAV's decision coordinates mean. HHO's and CACHHO's updates (Heidari et al.'s
/// soft siege ΔX − E|J X_rabbit − X|, the exploration (X_rabbit − X_m) − r(lb + r(ub − lb)),
/// and CACHHO's ω X_rabbit → 0 late in the run) produce differences of positions and so pull
/// the population toward the coordinate origin: on the benchmark functions, whose optimum is
/// the origin, that is a help; on waypoints in world coordinates it drags every path toward
/// the world's corner (0, 0). The origin has to be somewhere; ours puts it on the straight
/// line, which the paper does not specify.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Encoding {
    /// Waypoint k = its point on the straight start–goal line + (x, y).
    #[default]
    Offsets,
    /// Waypoint k = (x, y) in world coordinates (the paper's literal reading).
    Absolute,
}

/// How the cooperative search moves the swarm (paper 001 §2.4 describes one population per
/// UAV; §1.3's problem is one decision over the whole swarm).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Search {
    /// One population over every UAV's decision vector at once (D = UAVs × 2(N − 2)),
    /// minimising the swarm's F_obj (the mean of the UAVs' objectives, Table 6's value): a
    /// candidate moves several UAVs together.
    Joint,
    /// Steps 1–4 as printed: one population per UAV, each iteration every UAV in id order
    /// iterates among the others' current bests (Gauss–Seidel). Each move is judged with the
    /// others fixed, so a connection that needs two UAVs to move at once is out of its reach.
    #[default]
    PerUav,
    /// `PerUav` for the first half of the iterations, then `Joint` from its swarm.
    Staged,
}

/// What the per-UAV search (`search: PerUav`, and `Staged`'s first half) does with a
/// population's stored best when the other UAVs have moved (ours; Steps 1–4 do not say).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Incumbents {
    /// Re-evaluated among the others' current bests before every iteration (one evaluation
    /// per UAV and iteration): a best whose links the others have since broken no longer
    /// keeps the value it had, which would block every candidate that restores them.
    #[default]
    Rescored,
    /// Keeps the value it had when found: stale once the others move, and usually optimistic.
    Kept,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CachhoParams {
    /// The optimiser of the cooperative search: `Cachho` (the paper's) or a baseline. The
    /// American spelling `optimizer` is accepted as an alias.
    #[serde(alias = "optimizer")]
    pub optimiser: Method,
    /// How the search moves the swarm (see [`Search`]; default `PerUav`, the paper's).
    pub search: Search,
    /// A stored best when the others move, in the per-UAV search (see [`Incumbents`];
    /// default `Rescored`).
    pub incumbents: Incumbents,
    /// N: waypoints per UAV, start and goal included (10: D = 16 free coordinates).
    pub waypoints: u32,
    /// What the decision coordinates mean (see [`Encoding`]).
    pub encoding: Encoding,
    /// N_s: division points per segment, both ends included (5), where separation and
    /// connectivity are checked. All UAVs pass waypoint j at the same time (§1.3: speeds
    /// are constant per segment and differ between segments), so division point u of
    /// segment j is one instant for the whole swarm.
    pub division_points: u32,
    /// N_r: risk points per segment, both ends included (20). The paper spreads N_r over
    /// the whole path; 20 points 4 km apart would miss a 6 km circle's chord, so ours are per
    /// segment.
    pub risk_points: u32,
    /// θ_max, degrees (45).
    pub turn_max_deg: f64,
    /// d_min, m (0.02 km).
    pub separation_min: f64,
    /// The penalty per violation (10).
    pub penalty: f64,
    /// ω₁ … ω₅ of F_obj (see [`Weights`]).
    pub weights: Weights,
    /// Metres per unit of f_L in F_obj (1000: km, as the paper's tables).
    pub length_unit: f64,
    /// Population per UAV (50).
    pub population: u32,
    /// T_max: the optimiser's iterations (500).
    pub iterations: u32,
    /// The communication model of f_C (§2.1; the paper's values).
    pub comm: PathLossSpec,
    /// Risk points must keep this far from obstacles, m, on top of the UAV's radius (ours,
    /// 50 m: the paper's no-fly zones have no margin, and a path the optimiser makes tangent
    /// to one would graze it in flight).
    pub obstacle_margin: f64,
}

impl Default for CachhoParams {
    fn default() -> Self {
        Self {
            optimiser: Method::Cachho,
            search: Search::PerUav,
            incumbents: Incumbents::Rescored,
            waypoints: 10,
            encoding: Encoding::Offsets,
            division_points: 5,
            risk_points: 20,
            turn_max_deg: 45.0,
            separation_min: 20.0,
            penalty: 10.0,
            weights: Weights::default(),
            length_unit: 1000.0,
            population: 50,
            iterations: 500,
            comm: PathLossSpec::default(),
            obstacle_margin: 50.0,
        }
    }
}

/// Largest counts the objective's cost is checked against (it grows with their product).
pub const MAX_WAYPOINTS: u32 = 100;
pub const MAX_POINTS_PER_SEGMENT: u32 = 1000;
/// The penalty per violation and each weight ω at most: F_obj is O(1–100) at the defaults
/// (km plus 10 per violation); with at most ~10⁸ violations in one evaluation, 10⁶ × 10⁶ ×
/// 10⁸ stays far from overflow (a penalty of 10³⁰⁸ made F_obj infinite and the figure
/// absent), and beyond 10⁶ the length no longer orders feasible paths against the penalty.
pub const MAX_WEIGHT: f64 = 1e6;

impl CachhoParams {
    /// The cooperative search's work, in units of about one risk-point test (one point
    /// against one region, ~3 ns on the reference machine; a link test, path loss plus its
    /// line of sight, counts 2), for `uavs` UAVs among `obstacles` obstacles. Per objective
    /// evaluation ([`CooperativeProblem::evaluate`](super::core::CooperativeProblem)): each
    /// of the N − 1 segments tests N_r risk points against every keep-out region and N_s
    /// instants against the other UAVs' links (each crossing every blocker); per UAV and
    /// iteration, the others' links are rebuilt (instants × UAVs² links). Evaluations are
    /// the optimiser's most ([`Method::max_evaluations`](crate::optim::Method)) per UAV.
    /// Measured (2 cores, idle): the paper's configuration is 5.0·10⁸ units, baked in 1.7 s;
    /// 10 waypoints × 1000 division points × 20 iterations, 3.1·10⁹ in 9.8 s.
    pub fn search_work(&self, uavs: f64, obstacles: f64) -> f64 {
        let segments = f64::from(self.waypoints.max(2) - 1);
        let (risk, division) = (f64::from(self.risk_points), f64::from(self.division_points));
        let (regions, link) = (obstacles + 1.0, 2.0 * (obstacles + 1.0));
        let per_evaluation = segments * (risk * regions + division * uavs * link);
        let instants = segments * (division - 1.0).max(1.0) + 1.0;
        let links_rebuilt = instants * uavs * uavs * link;
        let evaluations = self.optimiser.max_evaluations(self.population, self.iterations);
        match self.search {
            // Every evaluation scores the whole swarm, the others' links rebuilt per UAV.
            Search::Joint => evaluations * uavs * (per_evaluation + links_rebuilt),
            // Per UAV and iteration, the others' links rebuilt and (rescored) one more
            // evaluation.
            Search::PerUav => uavs * ((evaluations + f64::from(self.iterations)) * per_evaluation + (f64::from(self.iterations) + 1.0) * links_rebuilt),
            // Half of each, bounded by the dearer (joint) one.
            Search::Staged => evaluations * uavs * (per_evaluation + links_rebuilt),
        }
    }

    pub fn validate(&self, path: &str, is: &mut Issues) {
        let at = |f: &str| format!("{path}.{f}");
        if !(3..=MAX_WAYPOINTS).contains(&self.waypoints) {
            is.push(at("waypoints"), format!("expected 3 to {MAX_WAYPOINTS} waypoints (start and goal included)"));
        }
        for (name, v) in [("division_points", self.division_points), ("risk_points", self.risk_points)] {
            if !(2..=MAX_POINTS_PER_SEGMENT).contains(&v) {
                is.push(at(name), format!("expected 2 to {MAX_POINTS_PER_SEGMENT} points per segment (both ends included)"));
            }
        }
        if !(self.turn_max_deg > 0.0 && self.turn_max_deg <= 180.0) {
            is.push(at("turn_max_deg"), "expected an angle in (0, 180] degrees");
        }
        is.positive(&at("length_unit"), self.length_unit);
        // Each factor is finite and ≥ 0; the penalty and the weights are also capped.
        for (name, v, capped) in [
            ("separation_min", self.separation_min, false),
            ("penalty", self.penalty, true),
            ("obstacle_margin", self.obstacle_margin, false),
            ("weights.length", self.weights.length, true),
            ("weights.turn", self.weights.turn, true),
            ("weights.separation", self.weights.separation, true),
            ("weights.risk", self.weights.risk, true),
            ("weights.communication", self.weights.communication, true),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                is.push(at(name), format!("expected a finite value ≥ 0, found {}", sortie_engine::scenario::number(v)));
            } else if capped && v > MAX_WEIGHT {
                is.push(
                    at(name),
                    format!(
                        "expected at most {} (F_obj is O(1–100) at the defaults; a larger factor overflows it or drowns the path length), found {}",
                        sortie_engine::scenario::number(MAX_WEIGHT),
                        sortie_engine::scenario::number(v)
                    ),
                );
            }
        }
        if self.population < 2 {
            is.push(at("population"), "expected a population of at least 2");
        }
        if self.iterations == 0 {
            is.push(at("iterations"), "expected at least 1 iteration");
        }
        let p = &self.comm;
        for (name, v) in [("comm.speed_of_light", p.speed_of_light), ("comm.carrier_hz", p.carrier_hz), ("comm.exponent", p.exponent), ("comm.snr_threshold", p.snr_threshold)] {
            is.positive(&at(name), v);
        }
        if !(p.nlos_factor > 0.0 && p.nlos_factor <= 1.0) {
            is.push(at("comm.nlos_factor"), "expected 0 < k ≤ 1");
        }
        if !(p.transmit_dbm.is_finite() && p.noise_dbm.is_finite()) {
            is.push(at("comm"), "expected finite transmit_dbm and noise_dbm");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One spelling in the docs and CLI (`optimiser`), the other accepted.
    #[test]
    fn optimizer_is_an_alias_of_optimiser() {
        let british: CachhoParams = ron::from_str("(optimiser: Hho)").expect("the field");
        let american: CachhoParams = ron::from_str("(optimizer: Hho)").expect("its alias");
        assert_eq!(british, american);
        assert_eq!(british.optimiser, Method::Hho);
    }
}
