//! The planners, and the one place they are registered.
//!
//! Adding a planner: write `planners/<name>/` (params, core, system, and a type implementing
//! [`Planner`]) and add one line to the list at the bottom of this file:
//! `Variant => module::PlannerType`. The list declares the module and generates the
//! [`PlannerConfig`] enum a scenario names (`planner: Variant(...)`), its dispatch, and the
//! planner's chained system sets.

mod registry;

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use sortie_engine::scenario::{Issues, PlannerChoice, Scenario, UavSpec};
use sortie_engine::schedule::configure_planner_sets;

pub use registry::{Planner, PlannerSystems, check_cruise_speed};

/// Generates the planner modules, [`PlannerConfig`], its dispatch and [`register_all`] from
/// one list of `Variant => module::Type` lines (doc comments become the variant's docs; an
/// optional `#[cfg(...)]` applies to the whole entry).
macro_rules! planners {
    ($( $(#[doc = $doc:literal])* $(#[cfg($cfg:meta)])? $variant:ident => $module:ident :: $planner:ident ),+ $(,)?) => {
        $( $(#[cfg($cfg)])? pub mod $module; )+

        /// The planner a UAV flies with, and its parameters: `planner: Direct(cruise_speed: 25)`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub enum PlannerConfig {
            $( $(#[doc = $doc])* $(#[cfg($cfg)])? $variant(#[serde(default)] <$module::$planner as Planner>::Params), )+
        }

        impl PlannerChoice for PlannerConfig {
            fn name(&self) -> &'static str {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(_) => <$module::$planner as Planner>::NAME, )+
                }
            }

            fn validate(&self, path: &str, issues: &mut Issues) {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(params) => {
                        let path = format!("{path}.{}", stringify!($variant));
                        <$module::$planner as Planner>::validate(params, &path, issues)
                    } )+
                }
            }

            fn validate_uav(&self, scenario: &Scenario<Self>, uav: &UavSpec<Self>, path: &str, issues: &mut Issues) {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(params) => {
                        <$module::$planner as Planner>::validate_uav(params, scenario, uav, path, issues)
                    } )+
                }
            }

            fn optional_topics(&self) -> &'static [sortie_engine::replay::Topic] {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(_) => <$module::$planner as Planner>::TOPICS, )+
                }
            }
        }

        impl PlannerConfig {
            /// Puts the planner's components on a UAV entity.
            pub fn attach(&self, uav: &mut EntityWorldMut) {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(params) => <$module::$planner as Planner>::attach(params, uav), )+
                }
            }
        }

        /// Every figure any registered planner reports, sorted (`pm.<name>` in experiments).
        pub fn metric_names() -> Vec<&'static str> {
            let mut names: Vec<&'static str> = Vec::new();
            $( $(#[cfg($cfg)])? names.extend_from_slice(<$module::$planner as Planner>::METRICS); )+
            names.sort_unstable();
            names.dedup();
            names
        }

        /// Every registered planner's name, in registration order.
        pub const NAMES: &[&str] = &[ $( $(#[cfg($cfg)])? <$module::$planner as Planner>::NAME, )+ ];

        /// Adds every planner's systems to the schedules, each in its own chained slot (a
        /// planner's systems do nothing when no UAV carries its component).
        pub fn register_all(tick: &mut Schedule, bake: &mut Schedule) {
            let mut index: u8 = 0;
            $(
                $(#[cfg($cfg)])?
                {
                    <$module::$planner as Planner>::build(&mut PlannerSystems::new(tick, bake, index));
                    index += 1;
                }
            )+
            configure_planner_sets(tick, bake, index);
        }
    };
}

planners! {
    /// Turn toward the goal, fly at cruise speed (engine baseline).
    Direct => direct::Direct,
    /// Paper 000 §3: RRT → pruning → Dubins + PSO, baked before tick 0 (and its baselines).
    PsoDubins => pso_dubins::PsoDubins,
    /// Paper 004: Field D* replanning on a radar cost grid (or D* Lite / A*), with
    /// leader-follower formation among all `FieldDStar` UAVs.
    FieldDStar => field_dstar::FieldDStar,
    /// Paper 000 §4: per-tick nonlinear MPC on sensed obstacles (SQP + Clarabel), distributed,
    /// centralized or K-means hybrid.
    Mpc => mpc::Mpc,
    /// Paper 001: cooperative waypoint paths under a LOS/NLOS link model, baked before tick 0
    /// by CACHHO (or HHO, PSO, ABC, WPA, ACO_R).
    Cachho => cachho::Cachho,
    /// Paper 002: ASWOA grid search for an unknown target (or WOA / PSO / GWO), one
    /// iteration per tick.
    Woa => woa::Woa,
    /// Paper 003: smooth online planning for one UAV, a waypoint per planning event from a
    /// two-level leader-follower model and Table I's rule set (or the fixed-interval M2).
    LeaderFollower => leader_follower::LeaderFollower,
    /// A test-only planner that shows what adding a planner takes: its folder and this line.
    #[cfg(test)]
    TestCircler => test_circler::TestCircler,
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::*;

    #[test]
    fn planner_names_are_unique() {
        let unique: BTreeSet<&str> = NAMES.iter().copied().collect();
        assert_eq!(unique.len(), NAMES.len(), "{NAMES:?}");
    }
}
