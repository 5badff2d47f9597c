//! What a planner is to the rest of sortie: one type implementing [`Planner`], modelled on
//! bevy's `Plugin` (`build` adds the feature's systems in one place). The list in
//! `planners/mod.rs` generates the scenario's `PlannerConfig` enum, its dispatch and the
//! chained [`PlannerSet`]s from these implementations, so a planner is its folder plus one
//! line in that list.
//!
//! Uniqueness: each planner type appears once in the list and its `NAME` is unique (a test
//! checks both), so a planner's systems are added exactly once.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::IntoScheduleConfigs;
use bevy_ecs::system::ScheduleSystem;
use serde::Serialize;
use serde::de::DeserializeOwned;
use sortie_engine::metrics::MetricDecl;
use sortie_engine::scenario::{Budget, Issues, Scenario, UavSpec};
use sortie_engine::schedule::PlannerSet;

use super::PlannerConfig;

/// A planner: its name, its parameters, how it checks a scenario, what it puts on a UAV and
/// which systems it adds.
pub trait Planner: 'static {
    /// The registered name, used in reports, events and metrics (`pso_dubins`).
    const NAME: &'static str;
    /// The figures it reports in `PlannerMetrics` (`pm.<name>` in experiments), each declared
    /// once with its unit, meaning, direction and how a run aggregates its UAVs. An experiment
    /// naming one that does not exist is refused, and a run whose planner sets a name it did
    /// not declare fails its debug build's report (every golden test runs one).
    const METRICS: &'static [MetricDecl] = &[];
    /// Its named work estimates, checked before the run with `Issues::within_budget` (the
    /// registry is open: the engine names no planner's budget); `--allow-large` scales them.
    const BUDGETS: &'static [Budget] = &[];
    /// The optional replay channels it records on (e.g. `Topic::Beliefs`).
    const TOPICS: &'static [sortie_engine::replay::Topic] = &[];
    /// The parameters a scenario gives: `serde(default, deny_unknown_fields)`, `Default` =
    /// the paper's table.
    type Params: Clone + std::fmt::Debug + PartialEq + Default + Send + Sync + Serialize + DeserializeOwned + 'static;

    /// Checks the parameters; `path` is e.g. `uavs[0].planner.PsoDubins`.
    fn validate(params: &Self::Params, path: &str, issues: &mut Issues);

    /// Checks what the planner needs of its UAV and what it would cost in this scenario (ids,
    /// sensors, grid sizes against `issues.limits()`); `path` is e.g. `uavs[0]`.
    fn validate_uav(
        _params: &Self::Params,
        _scenario: &Scenario<PlannerConfig>,
        _uav: &UavSpec<PlannerConfig>,
        _path: &str,
        _issues: &mut Issues,
    ) {
    }

    /// Puts the planner's components on a UAV entity (and any service component it uses,
    /// such as a `comms::Radio`).
    fn attach(params: &Self::Params, uav: &mut EntityWorldMut);

    /// Adds the planner's systems; each lands in this planner's slot of its phase.
    fn build(systems: &mut PlannerSystems);
}

/// Where a planner adds its systems: the bake, plan and measure phases, always inside the
/// planner's own [`PlannerSet`], so no planner orders itself against another module's system.
pub struct PlannerSystems<'a> {
    tick: &'a mut Schedule,
    bake: &'a mut Schedule,
    index: u8,
}

impl<'a> PlannerSystems<'a> {
    pub(super) fn new(tick: &'a mut Schedule, bake: &'a mut Schedule, index: u8) -> Self {
        Self { tick, bake, index }
    }

    /// Systems run once before tick 0 (offline planners' search).
    pub fn bake<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M>) -> &mut Self {
        self.bake.add_systems(systems.in_set(PlannerSet::Bake(self.index)));
        self
    }

    /// Systems run every tick in the plan phase.
    pub fn plan<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M>) -> &mut Self {
        self.tick.add_systems(systems.in_set(PlannerSet::Plan(self.index)));
        self
    }

    /// Systems run every tick in the measure phase, after the engine's own measurements.
    pub fn measure<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M>) -> &mut Self {
        self.tick.add_systems(systems.in_set(PlannerSet::Measure(self.index)));
        self
    }
}

/// A planner's cruise speed must be one the UAV can fly: the control phase would otherwise
/// clamp it to the limits without a word.
pub fn check_cruise_speed(path: &str, cruise_speed: f64, uav: &UavSpec<PlannerConfig>, issues: &mut Issues) {
    let (lo, hi) = (uav.limits.speed_min, uav.limits.speed_max);
    if cruise_speed.is_finite() && lo <= hi && !(lo..=hi).contains(&cruise_speed) {
        issues.push(
            path,
            format!(
                "expected a speed within the UAV's limits [speed_min, speed_max] = [{lo}, {hi}] m/s, found {cruise_speed} (change the speed or `limits`)"
            ),
        );
    }
}
