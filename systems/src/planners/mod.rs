//! The planners, and the one place they are registered.
//!
//! Adding a planner: write `planners/<name>/` (params, core, system) and add it to the three
//! lists below: a variant of [`PlannerConfig`], its arm in `attach`, its `register` call.

pub mod direct;

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Issues, PlannerChoice};

/// The planner a UAV flies with, and its parameters: `planner: Direct(cruise_speed: 25)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PlannerConfig {
    /// Turn toward the goal, fly at cruise speed (engine baseline).
    Direct(#[serde(default)] direct::DirectParams),
}

impl PlannerChoice for PlannerConfig {
    fn name(&self) -> &'static str {
        match self {
            PlannerConfig::Direct(_) => "direct",
        }
    }

    fn validate(&self, path: &str, issues: &mut Issues) {
        match self {
            PlannerConfig::Direct(p) => p.validate(&format!("{path}.Direct"), issues),
        }
    }
}

impl PlannerConfig {
    /// Puts the planner's component on a UAV entity.
    pub fn attach(&self, uav: &mut EntityWorldMut) {
        match self {
            PlannerConfig::Direct(p) => {
                uav.insert(direct::DirectPlanner(p.clone()));
            }
        }
    }
}

/// Adds every planner's systems to the schedules (a planner's systems do nothing when no
/// UAV carries its component).
pub fn register_all(tick: &mut Schedule, bake: &mut Schedule) {
    direct::register(tick, bake);
}
