//! `/beliefs`: what each `mpc` UAV believes of the obstacles (the circles it fitted to what
//! its sensors saw, §4.2), coloured by its planning group, recorded at the recording rate
//! when they change. The planner's own channel: declared in `Mpc::CHANNELS`, recorded in its
//! record slot.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use sortie_algorithms::geometry::Disc;
use sortie_engine::components::Uav;
use sortie_engine::replay::Channel;
use sortie_engine::replay::foxglove::*;
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME, circle};

/// The channel.
pub const BELIEFS: Channel = Channel::scene("/beliefs");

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
const GROUPS: [Color; 5] = [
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

/// Record phase, at the recording rate: one entity per UAV whose beliefs changed,
/// `beliefs/<uav>`, replaced each time.
pub fn record_beliefs(
    mut buffer: ResMut<ReplayBuffer>,
    mut published: ResMut<PublishedBeliefs>,
    believed: Query<(&Uav, &BelievedObstacles)>,
) {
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
        let color = b.group.map_or(UNGROUPED, |g| GROUPS[g as usize % GROUPS.len()]);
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
