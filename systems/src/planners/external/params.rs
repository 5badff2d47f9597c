//! Parameters of the `external` planner.

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::Issues;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExternalParams {
    /// The speed commanded until the first external command, m/s (default 20; clamped to the
    /// UAV's limits like every command).
    pub speed: f64,
    /// The turn rate commanded until the first external command, rad/s (default 0).
    pub turn_rate: f64,
}

impl Default for ExternalParams {
    fn default() -> Self {
        Self { speed: 20.0, turn_rate: 0.0 }
    }
}

impl ExternalParams {
    pub fn validate(&self, path: &str, is: &mut Issues) {
        is.positive(&format!("{path}.speed"), self.speed);
        is.within(&format!("{path}.turn_rate"), self.turn_rate, -100.0, 100.0);
    }
}
