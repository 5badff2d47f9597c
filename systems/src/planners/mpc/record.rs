//! `/beliefs`: what each `mpc` UAV believes of the obstacles (the circles it fitted to what
//! its sensors saw, §4.2), coloured by its planning group, recorded at the recording rate
//! when they change; `/mpc/groups`: the fleet's planning groups at the recording rate (their
//! count, for Foxglove's Plot panel, and their members); `/mpc/group_links`: the same groups
//! drawn, a line from each group's centre to each member in the group's colour (what
//! `sortie plot`, the animation and Foxglove's 3D panel show, as for any scene channel).
//! The planner's own channels: declared in `Mpc::CHANNELS`, recorded in its record slot.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use sortie_algorithms::geometry::Disc;
use glam::DVec2;
use sortie_engine::components::{Pose, Uav};
use sortie_engine::replay::{Channel, ChannelSchema};
use sortie_engine::replay::foxglove::*;
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME, circle};

/// The channel.
pub const BELIEFS: Channel = Channel::scene("/beliefs");

/// The planning groups drawn: one entity per group of two or more, `groups/<index>`.
pub const GROUP_LINKS: Channel = Channel::scene("/mpc/group_links");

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

/// The groups drawn at the recording rate: every entity replaced, one per group of two or
/// more UAVs, a line from the members' centroid to each member (singletons draw nothing).
fn record_group_links(buffer: &mut ReplayBuffer, groups: &FleetGroups, poses: &Query<(&Uav, &Pose)>) {
    let now = buffer.now();
    if !now.on_rate || groups.groups().is_empty() {
        return;
    }
    let poses: BTreeMap<u32, DVec2> = poses.iter().map(|(u, p)| (u.id, p.position)).collect();
    let mut update = SceneUpdate::default();
    update.deletions.push(SceneEntityDeletion::all(now.time_ns));
    for (g, members) in groups.groups().iter().enumerate() {
        let at: Vec<DVec2> = members.iter().filter_map(|id| poses.get(id).copied()).collect();
        if at.len() < 2 {
            continue;
        }
        let centre = at.iter().copied().sum::<DVec2>() / at.len() as f64;
        let colour = GROUP_COLOURS[g % GROUP_COLOURS.len()];
        let mut e = SceneEntity::new(now.time_ns, WORLD_FRAME, format!("groups/{g}"));
        for p in &at {
            e.lines.push(LinePrimitive::planar(LineType::Strip, &[centre, *p], 0.2, 1.5, colour));
        }
        e.metadata.push(KeyValuePair { key: "group".to_owned(), value: g.to_string() });
        update.entities.push(e);
    }
    buffer.push_json(GROUP_LINKS, now.time_ns, &update);
}

/// Record phase, at the recording rate: the groups and their drawing, then one entity per UAV
/// whose beliefs changed, `beliefs/<uav>`, replaced each time.
pub fn record_beliefs(
    mut buffer: ResMut<ReplayBuffer>,
    mut published: ResMut<PublishedBeliefs>,
    groups: Res<FleetGroups>,
    believed: Query<(&Uav, &BelievedObstacles)>,
    poses: Query<(&Uav, &Pose)>,
) {
    record_groups(&mut buffer, &groups);
    record_group_links(&mut buffer, &groups, &poses);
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
