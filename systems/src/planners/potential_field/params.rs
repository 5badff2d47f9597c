//! Parameters of `potential_field`. Khatib (1986) gives the forms of the forces, not values;
//! the defaults are ours, chosen for a UAV that cannot stop: an obstacle 40 m away repels as
//! hard as the goal attracts (see `docs/planners/potential_field.md`).

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

/// Parameters of the artificial potential field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PotentialFieldParams {
    /// Commanded forward speed, m/s (clamped to the UAV's limits) (default: 20).
    pub cruise_speed: f64,
    /// ζ, the attractive gain of U_att = ½ ζ d² (Khatib eq. 5), 1/s² per unit mass; the
    /// force is ζ·d toward the goal within `attraction_radius`, ζ·d* beyond (default: 1).
    pub attraction_gain: f64,
    /// d*, the distance to the goal past which the attraction stops growing (the conic
    /// well), m (default: 50).
    pub attraction_radius: f64,
    /// η, the repulsive gain of U_rep = ½ η (1/ρ − 1/ρ₀)² (Khatib eq. 13), m³/s² per unit
    /// mass: at the default, an obstacle 40 m away repels as hard as the goal attracts
    /// (default: 5 000 000).
    pub repulsion_gain: f64,
    /// ρ₀, the influence distance: an obstacle farther than this from the body repels not at
    /// all, m; a fixed-wing UAV turning at 0.6 rad/s needs about this much room (default: 100).
    pub influence_distance: f64,
    /// The least clearance the repulsion is evaluated at (it grows as 1/ρ² toward contact),
    /// m (default: 0.5).
    pub min_clearance: f64,
    /// Proportional gain from the heading error to the resultant force (rad) to the
    /// commanded turn rate (rad/s), 1/s (default: 2).
    pub heading_gain: f64,
}

impl Default for PotentialFieldParams {
    fn default() -> Self {
        Self {
            cruise_speed: 20.0,
            attraction_gain: 1.0,
            attraction_radius: 50.0,
            repulsion_gain: 5.0e6,
            influence_distance: 100.0,
            min_clearance: 0.5,
            heading_gain: 2.0,
        }
    }
}

/// The largest influence distance, m: a sensor reaches no farther than the world, and 10 km
/// of influence turns every obstacle of a large world into a wall.
pub const MAX_INFLUENCE_M: f64 = 10_000.0;

impl PotentialFieldParams {
    pub fn validate(&self, path: &str, is: &mut Issues) {
        let at = |f: &str| format!("{path}.{f}");
        is.positive(&at("cruise_speed"), self.cruise_speed);
        is.within(&at("attraction_gain"), self.attraction_gain, 1e-9, 1e9);
        is.within(&at("attraction_radius"), self.attraction_radius, 1e-3, 1e7);
        is.within(&at("repulsion_gain"), self.repulsion_gain, 0.0, 1e15);
        is.within(&at("influence_distance"), self.influence_distance, 1e-3, MAX_INFLUENCE_M);
        is.within(&at("min_clearance"), self.min_clearance, 1e-6, 1e3);
        is.positive(&at("heading_gain"), self.heading_gain);
        if self.min_clearance.is_finite()
            && self.influence_distance.is_finite()
            && self.min_clearance >= self.influence_distance
        {
            is.push(
                at("min_clearance"),
                format!(
                    "expected less than influence_distance ({}), found {}: no obstacle would ever repel",
                    sortie_engine::scenario::number(self.influence_distance),
                    sortie_engine::scenario::number(self.min_clearance)
                ),
            );
        }
    }
}
