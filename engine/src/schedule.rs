//! The phases of a tick and of the bake, as bevy system sets in a fixed, explicit order.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};

/// The phases of one tick, run in this order (chained).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TickSet {
    /// Sensors read the world as the last collide phase left it.
    Sense,
    /// Messages between UAVs are delivered (one tick of latency).
    Communicate,
    /// Planners turn readings into `ControlCommand`s and `PlannedPath`s.
    Plan,
    /// Commands are clamped to the UAV's limits and become `Control`.
    Control,
    /// The unicycle model advances every flying UAV by dt.
    Integrate,
    /// rapier detects contacts and bounds exits; crashes become events.
    Collide,
    /// Metrics, arrivals and end-of-run conditions.
    Measure,
    /// State and events become replay messages.
    Record,
}

impl TickSet {
    pub const ALL: [TickSet; 8] = [
        TickSet::Sense,
        TickSet::Communicate,
        TickSet::Plan,
        TickSet::Control,
        TickSet::Integrate,
        TickSet::Collide,
        TickSet::Measure,
        TickSet::Record,
    ];
}

/// The phases of the bake, run once before tick 0.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BakeSet {
    /// Offline planners (PSO-Dubins, CACHHO) compute their whole path.
    Plan,
    /// The initial world and poses become replay messages at time 0.
    Record,
}

/// The two parts of the measure phase, chained: the engine's own measurements (flight
/// metrics, separation, arrivals, the end condition), then every planner's measure systems.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeasureSet {
    /// `measure_flight` → `measure_separation` → `check_end_condition`.
    Flight,
    /// Planners' figures, in their registration slots ([`PlannerSet::Measure`]).
    Planners,
}

/// The three parts of the record phase, chained: the engine's state and events, then the
/// services' channels (the radio's `/links`, the planner channels several planners share),
/// then each planner's own channels in its slot ([`PlannerSet::Record`]).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecordSet {
    /// `record_tick` (or dropping events when not recording).
    State,
    /// Channels of services registered by the run loop.
    Services,
    /// Planners' channels, in their registration slots.
    Planners,
}

/// The bake's record phase, in the same three parts as a tick's ([`RecordSet`]).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BakeRecordSet {
    /// The world and the state at t = 0.
    State,
    /// Services' channels at t = 0.
    Services,
    /// Planners' channels at t = 0 ([`PlannerSet::BakeRecord`]).
    Planners,
}

/// One registered planner's systems: its index in the registry and the phase. The sets of a
/// phase are chained in registration order, so two planners that write the same component
/// types (on different UAVs) always run in the same order and the strict schedule has no
/// ambiguity to refuse.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlannerSet {
    /// Inside [`BakeSet::Plan`].
    Bake(u8),
    /// Inside [`TickSet::Plan`].
    Plan(u8),
    /// Inside [`MeasureSet::Planners`].
    Measure(u8),
    /// Inside [`RecordSet::Planners`].
    Record(u8),
    /// Inside [`BakeRecordSet::Planners`].
    BakeRecord(u8),
}

/// Chains `count` planners' sets inside their phases (called once, by the registry).
pub fn configure_planner_sets(tick: &mut Schedule, bake: &mut Schedule, count: u8) {
    for i in 1..count {
        tick.configure_sets(PlannerSet::Plan(i).after(PlannerSet::Plan(i - 1)));
        tick.configure_sets(PlannerSet::Measure(i).after(PlannerSet::Measure(i - 1)));
        tick.configure_sets(PlannerSet::Record(i).after(PlannerSet::Record(i - 1)));
        bake.configure_sets(PlannerSet::Bake(i).after(PlannerSet::Bake(i - 1)));
        bake.configure_sets(PlannerSet::BakeRecord(i).after(PlannerSet::BakeRecord(i - 1)));
    }
    for i in 0..count {
        tick.configure_sets(PlannerSet::Plan(i).in_set(TickSet::Plan));
        tick.configure_sets(PlannerSet::Measure(i).in_set(MeasureSet::Planners));
        tick.configure_sets(PlannerSet::Record(i).in_set(RecordSet::Planners));
        bake.configure_sets(PlannerSet::Bake(i).in_set(BakeSet::Plan));
        bake.configure_sets(PlannerSet::BakeRecord(i).in_set(BakeRecordSet::Planners));
    }
}

/// The schedule run once per tick.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Tick;

/// The schedule run once before tick 0.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Bake;

/// Build settings that make every order explicit: an ambiguity (two systems with conflicting
/// access and no order between them) is a build error, not a warning.
pub fn strict_build_settings() -> ScheduleBuildSettings {
    ScheduleBuildSettings { ambiguity_detection: LogLevel::Error, ..Default::default() }
}

/// A tick schedule with the phases chained and strict build settings.
pub fn new_tick_schedule() -> Schedule {
    let mut s = Schedule::new(Tick);
    s.set_build_settings(strict_build_settings());
    s.configure_sets(
        (
            TickSet::Sense,
            TickSet::Communicate,
            TickSet::Plan,
            TickSet::Control,
            TickSet::Integrate,
            TickSet::Collide,
            TickSet::Measure,
            TickSet::Record,
        )
            .chain(),
    );
    s.configure_sets((MeasureSet::Flight, MeasureSet::Planners).chain().in_set(TickSet::Measure));
    s.configure_sets((RecordSet::State, RecordSet::Services, RecordSet::Planners).chain().in_set(TickSet::Record));
    s
}

/// A bake schedule with its phases chained and strict build settings.
pub fn new_bake_schedule() -> Schedule {
    let mut s = Schedule::new(Bake);
    s.set_build_settings(strict_build_settings());
    s.configure_sets((BakeSet::Plan, BakeSet::Record).chain());
    s.configure_sets(
        (BakeRecordSet::State, BakeRecordSet::Services, BakeRecordSet::Planners).chain().in_set(BakeSet::Record),
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Resource, Default)]
    struct Counter(u32);

    fn bump_a(mut c: ResMut<Counter>) {
        c.0 += 1;
    }
    fn bump_b(mut c: ResMut<Counter>) {
        c.0 *= 2;
    }

    /// Two systems that write the same resource with no order between them must not build:
    /// their order would be up to the executor, and so would the result.
    #[test]
    fn ambiguous_systems_are_a_build_error() {
        let mut world = World::new();
        world.init_resource::<Counter>();
        let mut s = new_tick_schedule();
        s.add_systems((bump_a, bump_b).in_set(TickSet::Plan));
        assert!(s.initialize(&mut world).is_err());

        let mut ordered = new_tick_schedule();
        ordered.add_systems((bump_a, bump_b).chain().in_set(TickSet::Plan));
        assert!(ordered.initialize(&mut world).is_ok());
        ordered.run(&mut world);
        assert_eq!(world.resource::<Counter>().0, 2);
    }
}
