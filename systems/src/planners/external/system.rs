//! The ECS wrapper of `external`.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use sortie_engine::components::{ControlCommand, FlightStatus, SimClock, Uav};
use sortie_engine::replay::record::ReplayBuffer;
use sortie_engine::replay::{Channel, ChannelSchema};
use sortie_engine::scenario::Issues;


use super::script::{COMMANDS_TOPIC, CommandRecord, ExternalScript, UavCommand};
use super::ExternalParams;
use crate::comms::Radio;
use crate::planners::{Planner, PlannerBuilder};

/// `/external/commands`: the commands given from outside, one message per tick that had any.
pub const COMMANDS: Channel = Channel {
    name: COMMANDS_TOPIC,
    schema: ChannelSchema {
        name: "sortie.ExternalCommands",
        encoding: "jsonschema",
        data: br#"{"type":"object","title":"sortie.ExternalCommands","properties":{"tick":{"type":"integer","description":"the tick the commands were flown from"},"commands":{"type":"array","items":{"type":"object","properties":{"uav":{"type":"integer"},"speed":{"type":"number","description":"m/s, before the UAV's limits"},"turn_rate":{"type":"number","description":"rad/s, before the UAV's limits"}},"required":["uav","speed","turn_rate"]}}},"required":["tick","commands"]}"#,
        message_encoding: "json",
    },
};

/// A UAV flown from outside: its last command.
#[derive(Component, Debug, Clone)]
pub struct ExternalPlanner {
    last: (f64, f64),
}

/// The commands from outside: `given` (set before a tick by whoever steps the simulation,
/// taken by the tick) or, when re-simulating a replay, its recorded `script`.
#[derive(Resource, Debug, Clone, Default)]
pub struct ExternalInput {
    pub given: BTreeMap<u32, (f64, f64)>,
    pub script: Option<ExternalScript>,
    /// The commands the last tick took, for the recorder.
    taken: Vec<UavCommand>,
}

impl ExternalInput {
    /// Re-simulating a recorded run: its commands, tick by tick.
    pub fn scripted(script: ExternalScript) -> Self {
        Self { script: Some(script), ..Self::default() }
    }
}

/// Plan phase: each flying external UAV takes this tick's command, or keeps its last.
fn plan_external(
    clock: Res<SimClock>,
    mut input: ResMut<ExternalInput>,
    mut q: Query<(&Uav, &FlightStatus, &mut ExternalPlanner, &mut ControlCommand)>,
) {
    let input = &mut *input;
    input.taken.clear();
    let mut given = std::mem::take(&mut input.given);
    let scripted = input.script.as_ref().and_then(|s| s.0.get(&clock.tick));
    let mut flying: Vec<_> = q.iter_mut().filter(|(_, status, ..)| **status == FlightStatus::Flying).collect();
    flying.sort_by_key(|(uav, ..)| uav.id);
    for (uav, _, mut planner, mut cmd) in flying {
        let new = match scripted {
            Some(tick) => tick.get(&uav.id).copied(),
            None => given.remove(&uav.id),
        };
        if let Some((speed, turn_rate)) = new {
            planner.last = (speed, turn_rate);
            input.taken.push(UavCommand { uav: uav.id, speed, turn_rate });
        }
        *cmd = ControlCommand { speed_mps: planner.last.0, turn_rate_radps: planner.last.1 };
    }
}

/// Record phase: the commands taken this tick (every tick that had one).
fn record_external(clock: Res<SimClock>, input: Res<ExternalInput>, mut buffer: ResMut<ReplayBuffer>) {
    if input.taken.is_empty() {
        return;
    }
    let record = CommandRecord { tick: clock.tick, commands: input.taken.clone() };
    buffer.push_json(COMMANDS, clock.tick * clock.dt_ns, &record);
}

/// The `external` planner in the registry.
pub struct External;

impl Planner for External {
    const NAME: &'static str = "external";
    const CHANNELS: &'static [Channel] = &[COMMANDS];
    type Params = ExternalParams;

    fn validate(params: &ExternalParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    fn attach(params: &ExternalParams, uav: &mut EntityWorldMut) {
        uav.insert((ExternalPlanner { last: (params.speed, params.turn_rate) }, Radio::default()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_external).record(record_external).init_resource::<ExternalInput>();
    }
}
