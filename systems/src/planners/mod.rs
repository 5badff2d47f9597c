//! The planners, and the one place they are registered.
//!
//! Adding a planner: write `planners/<name>/` (params, core, system) and add it to the three
//! lists below: a variant of [`PlannerConfig`], its arm in `attach`, its `register` call.

pub mod direct;
pub mod field_dstar;
pub mod pso_dubins;

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Issues, PlannerChoice, SensorSpec, UavSpec};

/// The planner a UAV flies with, and its parameters: `planner: Direct(cruise_speed: 25)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PlannerConfig {
    /// Turn toward the goal, fly at cruise speed (engine baseline).
    Direct(#[serde(default)] direct::DirectParams),
    /// Paper 000 §3: RRT → pruning → Dubins + PSO, baked before tick 0 (and its baselines).
    PsoDubins(#[serde(default)] pso_dubins::PsoDubinsParams),
    /// Paper 004: Field D* replanning on a radar cost grid (or D* Lite / A*), with
    /// leader-follower formation among all `FieldDStar` UAVs.
    FieldDStar(#[serde(default)] field_dstar::FieldDStarParams),
}

impl PlannerChoice for PlannerConfig {
    fn name(&self) -> &'static str {
        match self {
            PlannerConfig::Direct(_) => "direct",
            PlannerConfig::PsoDubins(_) => "pso_dubins",
            PlannerConfig::FieldDStar(_) => "field_dstar",
        }
    }

    fn validate(&self, path: &str, issues: &mut Issues) {
        match self {
            PlannerConfig::Direct(p) => p.validate(&format!("{path}.Direct"), issues),
            PlannerConfig::PsoDubins(p) => p.validate(&format!("{path}.PsoDubins"), issues),
            PlannerConfig::FieldDStar(p) => p.validate(&format!("{path}.FieldDStar"), issues),
        }
    }

    fn validate_uav(&self, uav: &UavSpec<Self>, path: &str, issues: &mut Issues) {
        if let PlannerConfig::FieldDStar(_) = self {
            if uav.id > 254 {
                issues.push(
                    format!("{path}.id"),
                    format!(
                        "expected an id from 0 to 254 for field_dstar (its packets carry 1-byte ids), found {}",
                        uav.id
                    ),
                );
            }
            if !uav.sensors.iter().any(|s| matches!(s, SensorSpec::Radar { .. })) {
                issues.push(
                    format!("{path}.sensors"),
                    "expected a Radar sensor: field_dstar builds its cost map from radar returns",
                );
            }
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
            PlannerConfig::PsoDubins(p) => {
                let planner = pso_dubins::PsoDubinsPlanner { params: p.clone(), track: None, travelled: 0.0 };
                uav.insert((planner, sortie_engine::components::PoseOverride::default()));
            }
            PlannerConfig::FieldDStar(p) => {
                let radio = crate::comms::Radio { deaf: p.deaf, ..Default::default() };
                let map = sortie_engine::components::CostMapChanges { max_cost: p.obstacle_cost, ..Default::default() };
                uav.insert((field_dstar::FieldDStarPlanner::new(p.clone()), radio, map));
            }
        }
    }
}

/// Each planner's systems run in a slot of their own; slots are chained in registration
/// order, so two planners' systems (which write the same component types, on different
/// UAVs) always run in the same order and the strict schedule has no ambiguity.
#[derive(bevy_ecs::schedule::SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PlannerSlot(pub u8);

/// Adds every planner's systems to the schedules (a planner's systems do nothing when no
/// UAV carries its component).
pub fn register_all(tick: &mut Schedule, bake: &mut Schedule) {
    direct::register(tick, bake, PlannerSlot(0));
    pso_dubins::register(tick, bake, PlannerSlot(1));
    field_dstar::register(tick, bake, PlannerSlot(2));
    let slots = (PlannerSlot(0), PlannerSlot(1), PlannerSlot(2));
    tick.configure_sets(slots.chain().in_set(sortie_engine::schedule::TickSet::Plan));
    bake.configure_sets(slots.chain().in_set(sortie_engine::schedule::BakeSet::Plan));
}
