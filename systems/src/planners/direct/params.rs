//! Parameters of the `direct` planner.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DirectParams {
    /// Commanded forward speed, m/s (clamped to the UAV's limits).
    pub cruise_speed: f64,
    /// Proportional gain from heading error (rad) to commanded turn rate (rad/s), 1/s.
    /// The default turns as hard as the limits allow for any sizeable error.
    pub heading_gain: f64,
}

impl Default for DirectParams {
    fn default() -> Self {
        Self { cruise_speed: 20.0, heading_gain: 2.0 }
    }
}

impl DirectParams {
    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.positive(&format!("{path}.cruise_speed"), self.cruise_speed);
        is.positive(&format!("{path}.heading_gain"), self.heading_gain);
    }
}
