//! What a planner is to the rest of sortie: one type implementing [`Planner`], modelled on
//! bevy's `Plugin`. The list in `planners/mod.rs` generates the scenario's `PlannerConfig`
//! enum, its dispatch and the chained [`PlannerSet`]s from these implementations, so a
//! planner is its folder plus one line in that list.
//!
//! A planner brings everything it needs. What `sortie check`, reports and exports read
//! without building a world is declared as associated items the compiler checks: its typed
//! metrics (`METRICS`), its budgets (`BUDGETS`), its recorded channels (`CHANNELS`), its
//! parameter, per-UAV and fleet-level checks (`validate`, `validate_uav`, `validate_fleet`).
//! What a run assembles goes through the [`PlannerBuilder`] that `build` receives: its
//! systems in the bake, plan, measure and record phases, and its fleet state as resources.
//!
//! Uniqueness: each planner type appears once in the list and its `NAME` is unique (a test
//! checks both), so a planner's systems are added exactly once.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::IntoScheduleConfigs;
use bevy_ecs::system::ScheduleSystem;
use serde::Serialize;
use serde::de::DeserializeOwned;
use sortie_engine::metrics::MetricDecl;
use sortie_engine::replay::Channel;
use sortie_engine::scenario::{Budget, Issues, LimitsSpec, Scenario, UavSpec};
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
    /// The replay channels it records on (e.g. `mpc`'s `/beliefs`), registered in replays of
    /// runs that have one of its UAVs; its recorders are added with
    /// [`PlannerBuilder::record`]. A replay message on a channel no planner of the run
    /// declared is refused by the writer.
    const CHANNELS: &'static [Channel] = &[];
    /// The kinematic limits its UAVs take for the `limits` fields a scenario does not write
    /// (`None`: Table 6's): a planner whose paper flies another airframe declares it, so a
    /// scenario that names the planner and leaves `limits` out passes `check`.
    const DEFAULT_LIMITS: Option<LimitsSpec> = None;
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

    /// Checks what holds across this planner's UAVs (shared parameters, one search for the
    /// fleet, the fleet problem's size against its budgets); called once with all of them, in
    /// scenario order, so each issue is reported once. `fleet` is never empty.
    fn validate_fleet(_fleet: &[FleetMember<Self::Params>], _scenario: &Scenario<PlannerConfig>, _issues: &mut Issues) {
    }

    /// Puts the planner's components on a UAV entity (and any service component it uses,
    /// such as a `comms::Radio`).
    fn attach(params: &Self::Params, uav: &mut EntityWorldMut);

    /// Adds the planner's systems and resources; each system lands in this planner's slot of
    /// its phase.
    fn build(builder: &mut PlannerBuilder);
}

/// One UAV of a planner's fleet, for [`Planner::validate_fleet`].
#[derive(Debug)]
pub struct FleetMember<'a, P> {
    /// Its place in `scenario.uavs` (field paths are `uavs[index]`).
    pub index: usize,
    pub uav: &'a UavSpec<PlannerConfig>,
    pub params: &'a P,
}

impl<P> FleetMember<'_, P> {
    /// `uavs[i]`, the member's field path.
    pub fn path(&self) -> String {
        format!("uavs[{}]", self.index)
    }
}

/// A fleet rule that every member has the first member's parameters (`variant` is the
/// planner's scenario name, e.g. `Mpc`; `why` says what makes them one): one issue per UAV
/// that differs, naming both UAVs and the fields that differ.
pub fn require_same_params<P: PartialEq + Serialize>(
    fleet: &[FleetMember<P>],
    variant: &str,
    why: &str,
    issues: &mut Issues,
) {
    let Some(first) = fleet.first() else { return };
    for m in &fleet[1..] {
        if m.params != first.params {
            let fields = differing_fields(first.params, m.params);
            issues.push(
                format!("{}.planner.{variant}", m.path()),
                format!(
                    "expected the same {variant} parameters as {} (id {}), found other {} ({why}): give every {variant} UAV the same {variant}(...)",
                    first.path(),
                    first.uav.id,
                    fields
                ),
            );
        }
    }
}

/// "`horizon`, `weights`": the top-level fields in which two parameter sets differ.
fn differing_fields<P: Serialize>(a: &P, b: &P) -> String {
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::to_value(a), serde_json::to_value(b))
    else {
        return "values".to_owned();
    };
    let names: Vec<String> = a.iter().filter(|(k, v)| b.get(*k) != Some(v)).map(|(k, _)| format!("`{k}`")).collect();
    if names.is_empty() { "values".to_owned() } else { names.join(", ") }
}

/// Where a planner adds its systems and resources: the bake, plan, measure and record phases,
/// always inside the planner's own [`PlannerSet`], so no planner orders itself against
/// another module's system.
pub struct PlannerBuilder<'a> {
    world: &'a mut World,
    tick: &'a mut Schedule,
    bake: &'a mut Schedule,
    index: u8,
    recording: bool,
}

impl<'a> PlannerBuilder<'a> {
    pub(super) fn new(
        world: &'a mut World,
        tick: &'a mut Schedule,
        bake: &'a mut Schedule,
        index: u8,
        recording: bool,
    ) -> Self {
        Self { world, tick, bake, index, recording }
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

    /// Recorders of the planner's own channels ([`Planner::CHANNELS`]), run in the record
    /// phase of the bake (t = 0) and of every tick, after the engine's and the services'
    /// (`ReplayBuffer::now` says when); added only when the run records.
    pub fn record<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M> + Clone) -> &mut Self {
        if self.recording {
            self.bake.add_systems(systems.clone().in_set(PlannerSet::BakeRecord(self.index)));
            self.tick.add_systems(systems.in_set(PlannerSet::Record(self.index)));
        }
        self
    }

    /// Fleet state as a resource other systems and tests can see (not a system `Local`).
    pub fn init_resource<R: Resource + FromWorld>(&mut self) -> &mut Self {
        self.world.init_resource::<R>();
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
                "expected a speed within the UAV's limits [speed_min, speed_max] = [{}, {}] m/s, found {} (change the speed or `limits`)",
                sortie_engine::scenario::number(lo),
                sortie_engine::scenario::number(hi),
                sortie_engine::scenario::number(cruise_speed)
            ),
        );
    }
}
