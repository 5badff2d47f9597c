//! Paper 003 Definition 4: the real-time probabilistic risk of known threats at a point
//! (eq. 4), with the soft `Step` of its ref. [5]. Plain Rust, no bevy: the `leader_follower`
//! planner's M1 and M2 both evaluate it, and its measure phase reports the peak.
//!
//! P(w) = 1 − Π_i { 1 − [1 − Step(d_i, R_i, k₁)] · Step(d_i, 0.1·R_i, k₂) · Step(asin(h/d_i), γ, k₃) }
//!
//! A threat i at distance d_i with purview R_i (the paper's R{l,m,s}) is dangerous inside
//! its purview, harmless inside 0.1·R_i (the weapon's least range) and beyond the elevation
//! γ below which it cannot see a UAV flying at height h. The paper names γ by a glyph the
//! extraction lost and gives no values for k₁–k₃, h or γ: [`RiskModel::default`] documents
//! ours.

use glam::DVec2;

use crate::geometry::Disc;

/// Step(a, a₀, k) = ½·(1 + (a − a₀)/√(k² + (a − a₀)²)): 0 well below a₀, ½ at a₀, 1 well
/// above; k is the softness (the width of the ramp).
pub fn soft_step(a: f64, a0: f64, k: f64) -> f64 {
    let x = a - a0;
    0.5 * (1.0 + x / libm::sqrt(k * k + x * x))
}

/// A point threat (a SAM site, a no-fly zone's centre) with its functional purview.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threat {
    pub center: DVec2,
    /// R_i, m: the radius inside which it is dangerous.
    pub purview: f64,
}

impl Threat {
    /// The disc inside which it is dangerous: the purview about the centre.
    pub fn disc(&self) -> Disc {
        Disc::new(self.center, self.purview)
    }
}

/// The constants of eq. (4), as a scenario gives them (`risk: (outer_softness: 1000, …)`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RiskModel {
    /// k₁, m: softness of the purview's edge.
    pub outer_softness: f64,
    /// k₂, m: softness of the inner edge at `inner_fraction`·R.
    pub inner_softness: f64,
    /// k₃, rad: softness of the elevation cut-off.
    pub elevation_softness: f64,
    /// h, m: the UAV's flying height.
    pub altitude: f64,
    /// γ, rad: the least elevation at which a threat sees the UAV.
    pub min_elevation: f64,
    /// The inner edge as a fraction of the purview (the paper's 0.1).
    pub inner_fraction: f64,
    /// m: every distance is shortened by this much before eq. (4) is applied, so the risk is
    /// the worst case over threat positions known to within it and a flown path within it of
    /// the planned one (0 = eq. (4) exactly). Worst case for a UAV outside the inner ring,
    /// where the risk falls with distance. Set by the planner from its errors, not by a
    /// scenario.
    #[serde(skip)]
    pub distance_margin: f64,
}

impl Default for RiskModel {
    /// k₁ = 1 km (risk 0.1 lies 1.33 km outside a purview), k₂ = 0.5 km, k₃ = 0.01 rad,
    /// h = 1 km, γ = 0.035 rad (2°: a threat sees a UAV at 1 km height within 28.6 km),
    /// inner edge 0.1·R as printed, no margin.
    fn default() -> Self {
        Self {
            outer_softness: 1000.0,
            inner_softness: 500.0,
            elevation_softness: 0.01,
            altitude: 1000.0,
            min_elevation: 0.035,
            inner_fraction: 0.1,
            distance_margin: 0.0,
        }
    }
}

impl RiskModel {
    /// One threat's term: [1 − Step(d, R, k₁)] · Step(d, 0.1R, k₂) · Step(asin(h/d), γ, k₃).
    pub fn threat_risk(&self, threat: &Threat, w: DVec2) -> f64 {
        let d = (threat.center.distance(w) - self.distance_margin).max(0.0);
        let elevation = if d <= self.altitude { std::f64::consts::FRAC_PI_2 } else { libm::asin(self.altitude / d) };
        (1.0 - soft_step(d, threat.purview, self.outer_softness))
            * soft_step(d, self.inner_fraction * threat.purview, self.inner_softness)
            * soft_step(elevation, self.min_elevation, self.elevation_softness)
    }

    /// Eq. (4): P(w) = 1 − Π (1 − p_i) over the known threats.
    pub fn risk(&self, threats: &[Threat], w: DVec2) -> f64 {
        1.0 - threats.iter().map(|t| 1.0 - self.threat_risk(t, w)).product::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_is_half_at_its_edge_and_saturates() {
        assert_eq!(soft_step(5.0, 5.0, 1.0), 0.5);
        assert!(soft_step(1e6, 0.0, 1.0) > 0.999_999);
        assert!(soft_step(-1e6, 0.0, 1.0) < 1e-6);
        // (a − a₀) = 4k/3 → x/√(k² + x²) = 0.8 → Step = 0.9.
        assert!((soft_step(4.0 / 3.0, 0.0, 1.0) - 0.9).abs() < 1e-12);
    }

    /// Eq. (4) by hand for one threat far above the elevation cut-off: risk 0.1 at
    /// d = R + 4k₁/3 (the purview's edge term alone), near 1 mid-ring, near 0 at the centre.
    #[test]
    fn one_threat_follows_equation_4() {
        let model = RiskModel { min_elevation: -10.0, ..RiskModel::default() };
        let t = Threat { center: DVec2::ZERO, purview: 10_000.0 };
        let edge = DVec2::new(10_000.0 + 4000.0 / 3.0, 0.0);
        let inner = soft_step(edge.x, 1000.0, 500.0);
        let seen = soft_step(libm::asin(1000.0 / edge.x), -10.0, 0.01);
        assert!((model.threat_risk(&t, edge) - 0.1 * inner * seen).abs() < 1e-12);
        assert!(seen > 0.999_999);
        assert!(model.risk(&[t], DVec2::new(5000.0, 0.0)) > 0.98);
        assert!(model.risk(&[t], DVec2::ZERO) < 0.06, "the weapon's dead zone, softened by k₂");
    }

    #[test]
    fn threats_combine_as_independent_events() {
        let model = RiskModel::default();
        let a = Threat { center: DVec2::ZERO, purview: 8000.0 };
        let b = Threat { center: DVec2::new(30_000.0, 0.0), purview: 12_000.0 };
        let w = DVec2::new(15_000.0, 4000.0);
        let (pa, pb) = (model.threat_risk(&a, w), model.threat_risk(&b, w));
        assert!((model.risk(&[a, b], w) - (1.0 - (1.0 - pa) * (1.0 - pb))).abs() < 1e-15);
        assert_eq!(model.risk(&[], w), 0.0);
    }

    /// A margin is the worst case: the risk never falls, and moving a threat by up to the
    /// margin never raises it past the margin's value.
    #[test]
    fn a_margin_bounds_the_risk_of_a_misplaced_threat() {
        let exact = RiskModel::default();
        let robust = RiskModel { distance_margin: 150.0, ..exact };
        let t = Threat { center: DVec2::ZERO, purview: 12_000.0 };
        for x in [13_000.0, 14_000.0, 16_000.0, 25_000.0] {
            let w = DVec2::new(x, 0.0);
            let moved = Threat { center: DVec2::new(100.0, 100.0), ..t };
            assert!(robust.threat_risk(&t, w) >= exact.threat_risk(&moved, w), "at {x}");
        }
    }
}
