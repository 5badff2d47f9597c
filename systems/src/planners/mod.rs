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
use sortie_engine::metrics::{MetricDecl, RunReport};
use sortie_engine::replay::Channel;
use sortie_engine::scenario::{Budget, Issues, LimitsSpec, PlannerChoice, Scenario, UavSpec};
use sortie_engine::schedule::configure_planner_sets;

pub use registry::{FleetMember, Planner, PlannerBuilder, check_cruise_speed, require_same_params};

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

            fn default_limits(&self) -> Option<LimitsSpec> {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(_) => <$module::$planner as Planner>::DEFAULT_LIMITS, )+
                }
            }

            fn validate_fleets(scenario: &Scenario<Self>, issues: &mut Issues) {
                $(
                    $(#[cfg($cfg)])?
                    {
                        let fleet: Vec<FleetMember<<$module::$planner as Planner>::Params>> = scenario
                            .uavs
                            .iter()
                            .enumerate()
                            .filter_map(|(index, uav)| match &uav.planner {
                                PlannerConfig::$variant(params) => Some(FleetMember { index, uav, params }),
                                #[allow(unreachable_patterns)]
                                _ => None,
                            })
                            .collect();
                        if !fleet.is_empty() {
                            <$module::$planner as Planner>::validate_fleet(&fleet, scenario, issues);
                        }
                    }
                )+
            }
        }

        impl PlannerConfig {
            /// Puts the planner's components on a UAV entity.
            pub fn attach(&self, uav: &mut EntityWorldMut) {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(params) => <$module::$planner as Planner>::attach(params, uav), )+
                }
            }

            /// The replay channels this UAV's planner declares.
            pub fn channels(&self) -> &'static [Channel] {
                match self {
                    $( $(#[cfg($cfg)])? PlannerConfig::$variant(_) => <$module::$planner as Planner>::CHANNELS, )+
                }
            }
        }

        /// Every registered planner's budgets, with its name.
        pub fn all_budgets() -> Vec<(&'static str, &'static Budget)> {
            let mut all = Vec::new();
            $( $(#[cfg($cfg)])? all.extend(<$module::$planner as Planner>::BUDGETS.iter().map(|b| (<$module::$planner as Planner>::NAME, b))); )+
            all
        }

        /// The figures `planner` (a registered name) declares; empty for an unknown name.
        pub fn metric_decls(planner: &str) -> &'static [MetricDecl] {
            $( $(#[cfg($cfg)])? if planner == <$module::$planner as Planner>::NAME { return <$module::$planner as Planner>::METRICS; } )+
            &[]
        }

        /// Every figure any registered planner declares, by name (planners that share a name
        /// declare it alike: a test checks), sorted.
        pub fn all_metric_decls() -> Vec<&'static MetricDecl> {
            let mut decls: Vec<&'static MetricDecl> = Vec::new();
            $( $(#[cfg($cfg)])? decls.extend(<$module::$planner as Planner>::METRICS.iter()); )+
            decls.sort_by_key(|d| d.name);
            decls.dedup_by_key(|d| d.name);
            decls
        }

        /// Every figure any registered planner reports, sorted (`pm.<name>` in experiments).
        pub fn metric_names() -> Vec<&'static str> {
            all_metric_decls().into_iter().map(|d| d.name).collect()
        }

        /// Every registered planner's name, in registration order.
        pub const NAMES: &[&str] = &[ $( $(#[cfg($cfg)])? <$module::$planner as Planner>::NAME, )+ ];

        /// Adds every planner's systems and resources, each system in its planner's chained
        /// slot (a planner's systems do nothing when no UAV carries its component); its
        /// recorders only when the run records.
        pub fn register_all(world: &mut World, tick: &mut Schedule, bake: &mut Schedule, recording: bool) {
            let mut index: u8 = 0;
            $(
                $(#[cfg($cfg)])?
                {
                    <$module::$planner as Planner>::build(&mut PlannerBuilder::new(world, tick, bake, index, recording));
                    index += 1;
                }
            )+
            configure_planner_sets(tick, bake, index);
        }
    };
}

/// Radio packets addressed to the UAV that the link model dropped (every planner that uses
/// the radio reports it alike).
pub const DROPPED_PACKETS: MetricDecl =
    MetricDecl::new("dropped_packets", "", "radio packets to this UAV the link model dropped").sum();

/// The planner figures of `report` that the UAV's planner did not declare: (UAV id, planner,
/// name). `planner_of` names each UAV's planner.
pub fn undeclared_metrics<'a>(
    report: &RunReport,
    planner_of: impl Fn(u32) -> Option<&'a str>,
) -> Vec<(u32, &'a str, String)> {
    report
        .planner_metrics
        .iter()
        .filter_map(|m| {
            let planner = planner_of(m.uav_id).unwrap_or("");
            sortie_engine::metrics::find_decl(metric_decls(planner), &m.name)
                .is_none()
                .then(|| (m.uav_id, planner, m.name.clone()))
        })
        .collect()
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
    /// Khatib (1986): artificial potential field on sensed obstacles, the reactive baseline.
    PotentialField => potential_field::PotentialField,
    /// Commands from outside the simulation each tick (Python's `sortie.Sim`), recorded so a
    /// replay re-simulates without them.
    External => external::External,
    /// A test-only planner that shows what adding a planner takes: its folder and this line.
    #[cfg(test)]
    TestCircler => test_circler::TestCircler,
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::*;

    /// Two planners that report a figure of the same name declare it alike, so `pm.<name>`
    /// has one unit and one aggregation in every report.
    #[test]
    fn shared_metric_names_are_declared_alike() {
        for &planner in NAMES {
            for d in metric_decls(planner) {
                for &other in NAMES {
                    if let Some(o) = sortie_engine::metrics::find_decl(metric_decls(other), d.name) {
                        assert_eq!(
                            (d.unit, d.aggregate, d.flight, d.better),
                            (o.unit, o.aggregate, o.flight, o.better),
                            "{planner} and {other} declare `{}` differently",
                            d.name
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn every_planner_declares_each_metric_once_with_a_meaning() {
        for &planner in NAMES {
            let decls = metric_decls(planner);
            let names: BTreeSet<&str> = decls.iter().map(|d| d.name).collect();
            assert_eq!(names.len(), decls.len(), "{planner} declares a metric twice");
            for d in decls {
                assert!(!d.meaning.is_empty(), "{planner}.{} has no meaning", d.name);
            }
        }
    }

    #[test]
    fn an_undeclared_planner_metric_is_found() {
        use sortie_engine::metrics::PlannerMetric;
        let report = |name: &str| RunReport {
            scenario: String::new(),
            seed: 0,
            ticks: 0,
            sim_time_s: 0.0,
            outcome: "complete".into(),
            uavs: Vec::new(),
            planner_metrics: vec![PlannerMetric { uav_id: 3, name: name.into(), value: 1.0 }],
        };
        let planner_of = |_: u32| Some(test_circler::TestCircler::NAME);
        assert!(undeclared_metrics(&report("planned_ticks"), planner_of).is_empty());
        assert_eq!(
            undeclared_metrics(&report("planed_ticks"), planner_of),
            vec![(3, "test_circler", "planed_ticks".to_owned())]
        );
    }

    /// A budget is named `<planner>.<what>` (the key of an override) and each name is unique.
    #[test]
    fn budgets_are_named_after_their_planner() {
        let budgets = all_budgets();
        let names: BTreeSet<&str> = budgets.iter().map(|(_, b)| b.name).collect();
        assert_eq!(names.len(), budgets.len());
        for (planner, b) in budgets {
            assert!(b.name.starts_with(&format!("{planner}.")), "{} of {planner}", b.name);
            assert!(b.limit > 0 && !b.doc.is_empty());
        }
    }

    fn mpc_fleet(uavs: &[(u32, &str, &str)]) -> String {
        let uavs: Vec<String> = uavs
            .iter()
            .map(|(id, limits, planner)| {
                format!(
                    "(id: {id}, start: (x: 10, y: {y}), goal: (x: 900, y: {y}), limits: ({limits}), \
                     sensors: [RayFan(range: 200, fov: 6.28, rays: 90)], planner: {planner})",
                    y = 10 + 50 * id
                )
            })
            .collect();
        format!("(name: \"f\", world: (min: (0, 0), max: (1000, 1000)), uavs: [{}])", uavs.join(", "))
    }

    /// A fleet rule is checked once for the fleet and says each thing once, naming both UAVs
    /// (it was checked once per UAV, O(N²), and each issue came N times).
    #[test]
    fn a_fleet_rule_reports_each_differing_uav_once_naming_both() {
        let mut uavs: Vec<(u32, &str, &str)> = (1..=6).map(|i| (i, "", "Mpc()")).collect();
        uavs[2].2 = "Mpc(horizon: 12)";
        uavs[4].2 = "Mpc(horizon: 12)";
        let err = crate::Source::from_text("f.ron", mpc_fleet(&uavs)).expect_err("mixed params");
        let report = err.report();
        assert_eq!(report.matches("expected the same Mpc parameters").count(), 2, "{report}");
        assert!(
            report.contains(
                "uavs[2].planner.Mpc: expected the same Mpc parameters as uavs[0] (id 1), found other `horizon`"
            ),
            "{report}"
        );
    }

    /// In a centralized or hybrid MPC group the QP has one set of input bounds: a UAV with
    /// other limits is refused (it was planned with the first member's: 26.1 s to arrive at
    /// its minimum speed instead of 10.6 s); distributed, each UAV plans with its own.
    #[test]
    fn mpc_uavs_that_may_share_a_group_must_share_their_limits() {
        let uavs =
            [(1, "", "Mpc(strategy: Centralized)"), (2, "speed_min: 30, speed_max: 80", "Mpc(strategy: Centralized)")];
        let err = crate::Source::from_text("f.ron", mpc_fleet(&uavs)).expect_err("mixed limits");
        assert!(
            err.report().contains("uavs[1].limits: expected the same limits as uavs[0] (id 1)"),
            "{}",
            err.report()
        );
        let uavs =
            [(1, "", "Mpc(strategy: Distributed)"), (2, "speed_min: 30, speed_max: 80", "Mpc(strategy: Distributed)")];
        crate::Source::from_text("f.ron", mpc_fleet(&uavs)).unwrap_or_else(|e| panic!("{}", e.report()));
    }

    #[test]
    fn planner_names_are_unique() {
        let unique: BTreeSet<&str> = NAMES.iter().copied().collect();
        assert_eq!(unique.len(), NAMES.len(), "{NAMES:?}");
    }
}
