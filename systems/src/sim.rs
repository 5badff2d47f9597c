//! Assembly and the run loop: scenario → `World` + bake and tick schedules → replay bytes
//! and a report.

use std::time::Duration;

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{MultiThreadedExecutor, SingleThreadedExecutor};
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::EventLog;
use sortie_engine::metrics::PlanningWallTime;
use sortie_engine::metrics::{FlightMetrics, PlannerMetrics, RunReport, UavReport};
use sortie_engine::replay::pipe::ReplaySink;
use sortie_engine::replay::record::{ReplayBuffer, record_initial_state, record_tick, record_world};
use sortie_engine::replay::{Channel, OutMessage, ReplayError, ReplayWriter, RunInfo, Topic, registered_topics};
use sortie_engine::scenario::{
    LinkSpec, PlacementError, PlannerChoice, ScenarioSource, SensorSpec, UavSpec, resolve_obstacles,
};
use sortie_engine::schedule::{BakeRecordSet, MeasureSet, RecordSet, TickSet, new_bake_schedule, new_tick_schedule};

use crate::dynamics::{apply_limits, integrate_unicycle};
use crate::kinematics::wrap_angle;
use crate::measure::{RunState, check_end_condition, measure_flight, measure_separation};
use crate::physics::{NearbyObstacles, PhysicsWorld, detect_collisions};
use crate::planners::{PlannerConfig, register_all};
use crate::sensing::{cast_radar, cast_ray_fans, sense_range_discs};
use crate::wall_time::Stopwatch;

/// A scenario whose planner choice is sortie's planner enum.
pub type Source = ScenarioSource<PlannerConfig>;

/// A scenario whose planner choice is sortie's planner enum.
pub type ScenarioOf = sortie_engine::scenario::Scenario<PlannerConfig>;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// 1: single-threaded executor; more: bevy's multi-threaded executor on that many
    /// threads (the pool is process-wide and set by the first run that needs it).
    pub threads: usize,
    /// Build the replay.
    pub record: bool,
    /// Write the replay on a thread of its own, beside the simulation (the same bytes): a
    /// single run uses an idle core for the compression. A batch whose jobs fill the cores
    /// writes on each run's thread instead, which costs less CPU in all.
    pub replay_thread: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { seed: None, threads: 1, record: true, replay_thread: true }
    }
}

/// Why a run could not start or finish (bad input or a bug; outcomes are data).
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("with seed {seed}: {source}")]
    Placement {
        seed: u64,
        #[source]
        source: PlacementError,
    },
    #[error("schedule: {0}")]
    Schedule(String),
    #[error("replay: {0}")]
    Replay(#[from] ReplayError),
}

/// What a run produced.
#[derive(Debug)]
pub struct RunResult {
    pub report: RunReport,
    /// The replay bytes, when recording.
    pub replay: Option<Vec<u8>>,
    /// Set when a fault stopped the run; the replay's end record says so too.
    pub fault: Option<FaultKind>,
    /// Per-iteration series planners reported (never part of the replay).
    pub curves: Vec<sortie_engine::metrics::PlannerCurve>,
    /// Wall time of the bake and of the ticks; never part of the replay.
    pub bake_wall: Duration,
    pub run_wall: Duration,
    /// Wall time planners spent replanning during the ticks (part of `run_wall`), and how
    /// many plans they timed.
    pub plan_wall: Duration,
    pub plans: u64,
    /// Single plans' wall time: median, 95th percentile and maximum, seconds.
    pub plan_wall_quantiles: Option<(f64, f64, f64)>,
    /// Per tick the longest plan, summed: the planning time had every plan of a tick (each
    /// MPC group, each replanning UAV) run in parallel.
    pub plan_critical: Duration,
}

/// A built simulation, ready to run.
pub struct Simulation {
    world: World,
    bake: Schedule,
    tick: Schedule,
    /// The replay's writer, on this thread or its own (see [`ReplaySink`]).
    writer: Option<ReplaySink>,
    scenario_name: String,
    seed: u64,
    max_ticks: u64,
    ticks: u64,
    topics: Vec<Topic>,
    /// A live viewer of the recorded messages ([`Simulation::observe_messages`]).
    observer: Option<Box<dyn FnMut(&[OutMessage])>>,
}

impl Simulation {
    pub fn new(src: &Source, opts: &RunOptions) -> Result<Self, SimError> {
        let s = &src.scenario;
        let seed = opts.seed.unwrap_or(s.seed);
        let obstacles = resolve_obstacles(s, seed).map_err(|source| SimError::Placement { seed, source })?;
        let dt_ns = libm::round(s.dt * 1e9) as u64;

        let mut world = World::new();
        insert_resources(&mut world, s, seed, dt_ns);
        for (id, shape) in obstacles.iter().enumerate() {
            world.spawn(Obstacle { id: id as u32, shape: shape.clone() });
        }
        for u in &s.uavs {
            spawn_uav(&mut world, u);
        }
        world.insert_resource(PhysicsWorld::new(&obstacles));

        let (mut tick, mut bake) = (new_tick_schedule(), new_bake_schedule());
        add_engine_systems(&mut tick, &mut bake, opts.record);
        // Services several planners share are registered once, here; then every planner.
        crate::comms::register(&mut world, &mut tick, s.radio.link);
        if opts.record {
            add_service_recorders(&mut world, &mut tick, &mut bake, s.radio.link);
        }
        register_all(&mut world, &mut tick, &mut bake, opts.record);
        set_executors(&mut tick, &mut bake, opts.threads);
        for schedule in [&mut tick, &mut bake] {
            if let Err(e) = schedule.initialize(&mut world) {
                return Err(SimError::Schedule(e.to_string(schedule.graph(), &world)));
            }
        }

        let topics = registered_topics(&declared_channels(s), world.resource::<ReplayBuffer>().layout());
        let writer = if opts.record {
            Some(ReplaySink::new(
                ReplayWriter::new(&RunInfo {
                    scenario_name: s.name.clone(),
                    scenario_text: src.text.clone(),
                    seed,
                    dt_ns,
                    channels: declared_channels(s),
                    layout: world.resource::<ReplayBuffer>().layout(),
                })?,
                opts.replay_thread,
            )?)
        } else {
            None
        };
        Ok(Self {
            world,
            bake,
            tick,
            writer,
            scenario_name: s.name.clone(),
            seed,
            max_ticks: s.end.max_ticks,
            ticks: 0,
            topics,
            observer: None,
        })
    }

    /// The channels this run's replay registers (see [`registered_topics`]).
    pub fn topics(&self) -> &[Topic] {
        &self.topics
    }

    /// Hands every message the run records, as it is recorded (after the bake and after each
    /// tick, before the replay writer gets it), to `observer`: a live viewer. It sees the
    /// messages only; the run and its replay are the same with or without one.
    pub fn observe_messages(&mut self, observer: Box<dyn FnMut(&[OutMessage])>) {
        self.observer = Some(observer);
    }

    /// Runs the bake and the ticks. `progress(ticks_done, max_ticks)` is called after each tick.
    pub fn run(mut self, progress: &mut dyn FnMut(u64, u64)) -> Result<RunResult, SimError> {
        let started = Stopwatch::start();
        self.bake()?;
        let bake_wall = started.elapsed();
        let mut fault = self.take_fault();
        while fault.is_none() && self.ticks < self.max_ticks {
            let finished = self.step()?;
            progress(self.ticks, self.max_ticks);
            fault = self.take_fault();
            if finished {
                break;
            }
        }
        let run_wall = started.elapsed() - bake_wall;
        self.finish(fault, bake_wall, run_wall)
    }

    /// The fault that stopped the run, if one did since the last call.
    pub fn take_fault(&mut self) -> Option<FaultKind> {
        self.world.resource_mut::<Fault>().0.take()
    }

    /// Ticks run so far, and the scenario's cap.
    pub fn ticks(&self) -> (u64, u64) {
        (self.ticks, self.max_ticks)
    }

    /// Ends a run stepped by hand ([`Simulation::bake`], then [`Simulation::step`] until it
    /// returns true, faults or reaches the cap): the report and the finished replay, as
    /// [`Simulation::run`] gives them.
    pub fn finish(
        mut self,
        fault: Option<FaultKind>,
        bake_wall: Duration,
        run_wall: Duration,
    ) -> Result<RunResult, SimError> {
        let ticks = self.ticks;
        let end_ns = ticks * self.world.resource::<SimClock>().dt_ns;
        let outcome = fault.as_ref().map_or_else(|| "complete".to_owned(), |f| format!("fault: {f}"));
        let report = self.report(ticks, end_ns, &outcome);
        self.world.resource_mut::<ReplayBuffer>().flush_trails(end_ns);
        self.drain()?;
        let replay = match self.writer.take() {
            Some(w) => Some(w.finish(&[OutMessage::json(Topic::Metrics, end_ns, &report)], &outcome, ticks)?),
            None => None,
        };
        let curves = self.world.resource::<PlannerMetrics>().sorted_curves();
        let planning = self.world.resource::<PlanningWallTime>();
        let (plan_wall, plans) = (planning.total, planning.plans);
        let plan_wall_quantiles = planning
            .quantile_s(0.5)
            .zip(planning.quantile_s(0.95))
            .map(|(median, p95)| (median, p95, planning.longest.as_secs_f64()));
        let plan_critical = planning.critical_path();
        Ok(RunResult {
            report,
            replay,
            fault,
            curves,
            bake_wall,
            run_wall,
            plan_wall,
            plans,
            plan_wall_quantiles,
            plan_critical,
        })
    }

    /// An input resource a planner reads between ticks (`external`'s commands), for whoever
    /// steps the run; `None` when no planner of the run has it. What is put here is the run's
    /// input and must be recorded by the planner that reads it, or replays stop verifying.
    pub fn input_mut<R: Resource<Mutability = bevy_ecs::component::Mutable>>(&mut self) -> Option<Mut<'_, R>> {
        self.world.get_resource_mut::<R>()
    }

    /// The world as it stands, for tests and tools that inspect a run between ticks (the
    /// planned paths, the event log) without changing it.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Inserts a resource before the run, for tools that observe it: a logger the systems
    /// fill only when it is present (`planners::mpc::MpcProblemLog`). A resource that the
    /// systems read as state would change the run; those are the scenario's to set.
    pub fn insert_observer<R: Resource>(&mut self, resource: R) {
        self.world.insert_resource(resource);
    }

    /// Takes an observer resource back out after the run.
    pub fn take_observer<R: Resource>(&mut self) -> Option<R> {
        self.world.remove_resource::<R>()
    }

    /// Runs the bake schedule (once, before the first tick).
    pub fn bake(&mut self) -> Result<(), SimError> {
        self.bake.run(&mut self.world);
        self.drain()?;
        Ok(())
    }

    /// Runs one tick; returns whether the end condition now holds.
    pub fn step(&mut self) -> Result<bool, SimError> {
        self.world.resource_mut::<SimClock>().tick = self.ticks;
        self.tick.run(&mut self.world);
        self.ticks += 1;
        self.drain()?;
        Ok(self.world.resource::<RunState>().finished)
    }

    /// Returns once everything recorded so far is in the replay writer, which works on its
    /// own thread: a benchmark calls it before it stops its clock, so the time includes the
    /// recording's compression. A run does not need it.
    pub fn flush_replay(&mut self) -> Result<(), SimError> {
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        Ok(())
    }

    fn drain(&mut self) -> Result<(), ReplayError> {
        let messages = self.world.resource_mut::<ReplayBuffer>().take();
        if let Some(observe) = self.observer.as_mut() {
            observe(&messages);
        }
        match self.writer.as_mut() {
            Some(w) => w.send(messages),
            None => Ok(()),
        }
    }

    fn report(&mut self, ticks: u64, end_ns: u64, outcome: &str) -> RunReport {
        let mut q = self.world.query::<(&Uav, &FlightStatus, &FlightMetrics, &PlannerName)>();
        let mut uavs: Vec<UavReport> = Vec::new();
        for (uav, status, m, name) in q.iter(&self.world) {
            uavs.push(UavReport {
                id: uav.id,
                planner: name.0.to_owned(),
                status: *status,
                arrived: *status == FlightStatus::Arrived,
                metrics: m.into(),
            });
        }
        uavs.sort_by_key(|u| u.id);
        let report = RunReport {
            scenario: self.scenario_name.clone(),
            seed: self.seed,
            ticks,
            sim_time_s: end_ns as f64 * 1e-9,
            outcome: outcome.to_owned(),
            uavs,
            planner_metrics: self.world.resource::<PlannerMetrics>().sorted(),
        };
        if cfg!(debug_assertions) {
            let planner_of = |id: u32| report.uavs.iter().find(|u| u.id == id).map(|u| u.planner.as_str());
            let undeclared = crate::planners::undeclared_metrics(&report, planner_of);
            assert!(
                undeclared.is_empty(),
                "planners set figures they did not declare (uav, planner, name): {undeclared:?}"
            );
        }
        report
    }
}

/// The channels this scenario's replay declares beyond the engine's: `/links` for a link
/// model other than `Complete`, and those of the UAVs' planners (the writer orders them and
/// adds the fleet layout's).
fn declared_channels(s: &ScenarioOf) -> Vec<Channel> {
    let links = crate::comms::records_links(s.radio.link).then_some(crate::comms::LINKS);
    links.into_iter().chain(s.uavs.iter().flat_map(|u| u.planner.channels().iter().copied())).collect()
}

/// The run's resources: clock, bounds, seed, recording options, logs and metrics.
fn insert_resources(world: &mut World, s: &ScenarioOf, seed: u64, dt_ns: u64) {
    world.insert_resource(SimClock { tick: 0, dt_ns });
    world.insert_resource(WorldBounds {
        min: DVec2::new(s.world.min.0, s.world.min.1),
        max: DVec2::new(s.world.max.0, s.world.max.1),
        length_unit: s.world.length_unit.clone(),
        uav_collisions: s.world.uav_collisions,
    });
    world.insert_resource(RunSeed(seed));
    world.insert_resource(RecordingOptions(s.recording.clone()));
    world.insert_resource(Fault::default());
    world.insert_resource(EventLog::default());
    world.insert_resource(ReplayBuffer::new(s.recording.layout_for(s.uavs.len())));
    world.insert_resource(PlannerMetrics::default());
    world.insert_resource(PlanningWallTime::default());
    world.insert_resource(RunState { end: s.end.clone(), finished: false });
}

/// Spawns a UAV with its planner's components and its sensors.
fn spawn_uav(world: &mut World, u: &UavSpec<PlannerConfig>) {
    let pose = Pose { position: DVec2::new(u.start.x, u.start.y), heading_rad: wrap_angle(u.start.heading) };
    let v0 = u.initial_speed.unwrap_or(u.limits.speed_min);
    let mut e = world.spawn((
        Uav { id: u.id, radius: u.radius },
        pose,
        PreviousPose(pose),
        StartPose(pose),
        Control { speed_mps: v0, turn_rate_radps: 0.0 },
        ControlCommand { speed_mps: v0, turn_rate_radps: 0.0 },
        Limits(u.limits),
        Goal { position: DVec2::new(u.goal.x, u.goal.y), heading_rad: u.goal.heading, tolerance: u.goal_tolerance },
        FlightStatus::Flying,
        FlightMetrics::default(),
        // The engine's own bookkeeping, nested: a bundle tuple holds at most 15.
        (ClearanceBound::default(), SeparationBound::default(), NearbyObstacles::default()),
        PlannedPath::default(),
        PlannerName(u.planner.name()),
    ));
    u.planner.attach(&mut e);
    let uav = e.id();
    for (index, spec) in u.sensors.iter().enumerate() {
        let sensor = Sensor { uav_id: u.id, index: index as u32 };
        let parent = bevy_ecs::hierarchy::ChildOf(uav);
        match *spec {
            SensorSpec::RangeDisc { range } => world.spawn((
                sensor,
                parent,
                RangeDisc { range_m: range },
                RangeReading::default(),
                NearbyObstacles::default(),
            )),
            SensorSpec::Radar { range, fov, beams } => {
                world.spawn((sensor, parent, Radar { range_m: range, fov_rad: fov, beams }, RadarScan::default()))
            }
            SensorSpec::RayFan { range, fov, rays } => {
                world.spawn((sensor, parent, RayFan { range_m: range, fov_rad: fov, rays }, RayFanScan::default()))
            }
        };
    }
}

/// The engine's own systems in their phases: sensing, limits, integration, collision,
/// measurement and recording (or discarding events when not recording).
fn add_engine_systems(tick: &mut Schedule, bake: &mut Schedule, record: bool) {
    tick.add_systems((sense_range_discs, cast_radar, cast_ray_fans).in_set(TickSet::Sense));
    tick.add_systems(apply_limits.in_set(TickSet::Control));
    tick.add_systems(integrate_unicycle.in_set(TickSet::Integrate));
    tick.add_systems(detect_collisions.in_set(TickSet::Collide));
    tick.add_systems((measure_flight, measure_separation, check_end_condition).chain().in_set(MeasureSet::Flight));
    if record {
        tick.add_systems(record_tick.in_set(RecordSet::State));
        bake.add_systems((record_world, record_initial_state).chain().in_set(BakeRecordSet::State));
    } else {
        // Nothing is recorded, so nothing is serialised: events are only dropped.
        tick.add_systems(discard_events.in_set(RecordSet::State));
        bake.add_systems(discard_events.in_set(BakeRecordSet::State));
    }
}

/// The services' recorders, chained in one fixed order: the radio's `/links` (only for a link
/// model other than `Complete`), then the planner channels several planners share.
fn add_service_recorders(world: &mut World, tick: &mut Schedule, bake: &mut Schedule, link: LinkSpec) {
    use crate::planner_channels::{init, record_cost_maps, record_stages};
    init(world);
    if crate::comms::records_links(link) {
        tick.add_systems(
            (crate::comms::record_links, record_stages, record_cost_maps).chain().in_set(RecordSet::Services),
        );
    } else {
        tick.add_systems((record_stages, record_cost_maps).chain().in_set(RecordSet::Services));
    }
    bake.add_systems((record_stages, record_cost_maps).chain().in_set(BakeRecordSet::Services));
}

/// 1 thread: bevy's single-threaded executor; more: the multi-threaded one on a process-wide
/// pool of that many threads (set by the first run that needs it).
fn set_executors(tick: &mut Schedule, bake: &mut Schedule, threads: usize) {
    if threads <= 1 {
        tick.set_executor(SingleThreadedExecutor::new());
        bake.set_executor(SingleThreadedExecutor::new());
    } else {
        bevy_tasks::ComputeTaskPool::get_or_init(|| bevy_tasks::TaskPoolBuilder::new().num_threads(threads).build());
        tick.set_executor(MultiThreadedExecutor::new());
        bake.set_executor(MultiThreadedExecutor::new());
    }
}

/// The record phase when not recording.
fn discard_events(mut log: ResMut<EventLog>) {
    log.drain_sorted();
}

/// The registered name of a UAV's planner, for reports.
#[derive(Component, Debug, Clone, Copy)]
pub struct PlannerName(pub &'static str);

/// Runs a scenario to completion.
pub fn simulate(src: &Source, opts: &RunOptions, progress: &mut dyn FnMut(u64, u64)) -> Result<RunResult, SimError> {
    Simulation::new(src, opts)?.run(progress)
}
