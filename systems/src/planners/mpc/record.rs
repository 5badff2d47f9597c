//! `/beliefs`: what each `mpc` UAV believes of the obstacles (the circles it fitted to what
//! its sensors saw, §4.2), coloured by its planning group, recorded at the recording rate
//! when they change; `/mpc/groups`: the fleet's planning groups at the recording rate (their
//! count, for Foxglove's Plot panel, and their members). The planner's own channels:
//! declared in `Mpc::CHANNELS`, recorded in its record slot.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use sortie_algorithms::geometry::Disc;
use sortie_engine::components::Uav;
use sortie_engine::replay::{Channel, ChannelSchema};
use sortie_engine::replay::foxglove::*;
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME, circle};

/// The channel.
pub const BELIEFS: Channel = Channel::scene("/beliefs");

/// The groups of the last tick (by UAV id), for `Hybrid`'s re-grouping interval: fleet
/// state as a resource (registered by the planner's `build`; here, beside its recorder, because the plan, measure
/// and record systems all read it).
#[derive(Resource, Debug, Default)]
pub struct FleetGroups {
    pub(super) groups: Vec<Vec<u32>>,
    /// Ticks planned, Σ groups over them, and ticks with two groups or more (for the
    /// `group_count_mean` and `multi_group_fraction` metrics).
    pub(super) ticks: u64,
    pub(super) group_sum: u64,
    pub(super) multi_group_ticks: u64,
}

impl FleetGroups {
    /// The groups of the last tick, by UAV id.
    pub fn groups(&self) -> &[Vec<u32>] {
        &self.groups
    }
}

/// The planning groups: `{"count": 2, "groups": [[1, 2], [3, 4]]}` (UAV ids).
pub const GROUPS: Channel = Channel {
    name: "/mpc/groups",
    schema: ChannelSchema {
        name: "sortie.MpcGroups",
        encoding: "jsonschema",
        data: br#"{"type":"object","title":"sortie.MpcGroups","properties":{"count":{"type":"integer","description":"planning groups this tick"},"groups":{"type":"array","items":{"type":"array","items":{"type":"integer"}},"description":"each group's UAV ids"}},"required":["count","groups"]}"#,
        message_encoding: "json",
    },
};

#[derive(serde::Serialize)]
struct GroupsMessage<'a> {
    count: usize,
    groups: &'a [Vec<u32>],
}

/// The groups the last plan used, at the recording rate (called by [`record_beliefs`]: one
/// system, so the two channels' messages keep one order).
fn record_groups(buffer: &mut ReplayBuffer, groups: &FleetGroups) {
    let now = buffer.now();
    if !now.on_rate || groups.groups().is_empty() {
        return;
    }
    buffer.push_json(GROUPS, now.time_ns, &GroupsMessage { count: groups.groups().len(), groups: groups.groups() });
}

/// The obstacles a UAV believes in and the group it plans with, for [`BELIEFS`]. `revision`
/// increases on every change.
#[derive(Component, Debug, Clone, Default)]
pub struct BelievedObstacles {
    /// Each believed circle.
    pub circles: Vec<Disc>,
    /// The UAV's planning group, if it plans in one (colours the circles).
    pub group: Option<u32>,
    pub revision: u32,
}

/// Planning groups (Okabe–Ito: blue, vermilion, bluish green, reddish purple, sky blue).
const GROUP_COLOURS: [Color; 5] = [
    Color::rgba(0.0, 0.45, 0.7, 0.9),
    Color::rgba(0.84, 0.37, 0.0, 0.9),
    Color::rgba(0.0, 0.62, 0.45, 0.9),
    Color::rgba(0.8, 0.47, 0.65, 0.9),
    Color::rgba(0.34, 0.71, 0.91, 0.9),
];
/// A UAV that plans alone.
const UNGROUPED: Color = Color::rgba(1.0, 0.4, 0.8, 0.7);

/// The revision of each UAV's beliefs last recorded.
#[derive(Resource, Debug, Default)]
pub struct PublishedBeliefs(BTreeMap<u32, u32>);

/// Record phase, at the recording rate: the groups, then one entity per UAV whose beliefs changed,
/// `beliefs/<uav>`, replaced each time.
pub fn record_beliefs(
    mut buffer: ResMut<ReplayBuffer>,
    mut published: ResMut<PublishedBeliefs>,
    groups: Res<FleetGroups>,
    believed: Query<(&Uav, &BelievedObstacles)>,
) {
    record_groups(&mut buffer, &groups);
    let now = buffer.now();
    if !now.on_rate {
        return;
    }
    let mut changed: Vec<(&Uav, &BelievedObstacles)> =
        believed.iter().filter(|(u, b)| published.0.get(&u.id) != Some(&b.revision)).collect();
    if changed.is_empty() {
        return;
    }
    changed.sort_by_key(|(u, _)| u.id);
    let mut update = SceneUpdate::default();
    for (uav, b) in changed {
        published.0.insert(uav.id, b.revision);
        let mut e = SceneEntity::new(now.time_ns, WORLD_FRAME, format!("beliefs/{}", uav.id));
        let color = b.group.map_or(UNGROUPED, |g| GROUP_COLOURS[g as usize % GROUP_COLOURS.len()]);
        for d in &b.circles {
            e.lines.push(LinePrimitive::planar(LineType::Loop, &circle(d.center, d.radius, 32), 0.15, 1.5, color));
        }
        e.metadata.push(KeyValuePair { key: "uav".to_owned(), value: uav.id.to_string() });
        if let Some(g) = b.group {
            e.metadata.push(KeyValuePair { key: "group".to_owned(), value: g.to_string() });
        }
        update.entities.push(e);
    }
    buffer.push_json(BELIEFS, now.time_ns, &update);
}
