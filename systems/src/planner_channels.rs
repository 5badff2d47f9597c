//! Replay channels that more than one planner records on, as services: a planner that draws
//! its intermediate paths (`pso_dubins`, `cachho`) or the cost map it learns (`field_dstar`,
//! `woa`) declares the channel and attaches its component; the channel's recorder is added
//! once for every run (it records nothing where no UAV carries the component), and the
//! channel is registered only in replays of runs with such a planner. A channel only one
//! planner records on lives in that planner's folder (`mpc`'s `/beliefs`).
//!
//! Their recorders are added, once, by the run loop with the other services' (the radio's
//! `/links`), in one chain, in the bake's and every tick's `Services` record set.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::Uav;
use sortie_engine::replay::Channel;
use sortie_engine::replay::foxglove::*;
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME};

/// `/plans/stages`: a planner's intermediate paths (e.g. RRT, pruned, final), when they change.
pub const STAGES: Channel = Channel::scene("/plans/stages");

/// `/maps`: the cells a planner's cost map learned, as they change (one entity per UAV and
/// tick, kept for the rest of the replay, so the scene accumulates what the planner knows).
pub const COST_MAPS: Channel = Channel::scene("/maps");

/// A planner's intermediate paths (e.g. RRT, pruned, smoothed), recorded on [`STAGES`] so they
/// can be shown side by side. `revision` increases on every change.
#[derive(Component, Debug, Clone, Default)]
pub struct StagePaths {
    pub stages: Vec<(String, Vec<DVec2>)>,
    pub revision: u32,
}

/// The cells whose cost a planner learned this tick (e.g. from its radar), for [`COST_MAPS`]:
/// the planner replaces `cells` every tick, the record phase publishes what is there. Cells
/// are `cell`-sized squares with lower-left corner `origin + (x, y)·cell`.
#[derive(Component, Debug, Clone, Default)]
pub struct CostMapChanges {
    pub origin: DVec2,
    pub cell: f64,
    /// The cost of an obstacle cell (the darkest shade).
    pub max_cost: f64,
    /// (x, y, new cost) this tick.
    pub cells: Vec<(u32, u32, f64)>,
}

/// Each stage's colour, by its position in the list.
const STAGE_COLORS: [Color; 4] = [
    Color::rgba(0.85, 0.3, 0.3, 0.8),
    Color::rgba(0.3, 0.7, 0.3, 0.9),
    Color::rgba(1.0, 0.75, 0.1, 1.0),
    Color::rgba(0.6, 0.4, 0.9, 0.9),
];

/// What the stage recorder has published, by UAV id.
#[derive(Resource, Debug, Default)]
pub struct PublishedStages(BTreeMap<u32, u32>);

/// The resources of the shared planner channels' recorders (the run loop adds the
/// recorders themselves, [`record_stages`] and [`record_cost_maps`], with the other
/// services').
pub fn init(world: &mut World) {
    world.init_resource::<PublishedStages>();
}

/// Record phase: the stages of every UAV whose stages changed, one entity per stage,
/// `stage/<uav>/<name>`.
pub fn record_stages(
    mut buffer: ResMut<ReplayBuffer>,
    mut published: ResMut<PublishedStages>,
    staged: Query<(&Uav, &StagePaths)>,
) {
    let mut changed: Vec<(&Uav, &StagePaths)> =
        staged.iter().filter(|(u, st)| !st.stages.is_empty() && published.0.get(&u.id) != Some(&st.revision)).collect();
    if changed.is_empty() {
        return;
    }
    changed.sort_by_key(|(u, _)| u.id);
    let t = buffer.now().time_ns;
    let mut update = SceneUpdate::default();
    for (uav, st) in changed {
        published.0.insert(uav.id, st.revision);
        for (k, (name, points)) in st.stages.iter().enumerate() {
            let mut e = SceneEntity::new(t, WORLD_FRAME, format!("stage/{}/{name}", uav.id));
            let color = STAGE_COLORS[k % STAGE_COLORS.len()];
            e.lines.push(LinePrimitive::planar(LineType::Strip, points, 0.2 + 0.05 * k as f64, 1.5, color));
            e.metadata.push(KeyValuePair { key: "stage".to_owned(), value: name.clone() });
            update.entities.push(e);
        }
    }
    buffer.push_json(STAGES, t, &update);
}

/// Record phase: the cost-map cells learned this tick, one entity per UAV and tick
/// (`costmap/<uav>/<tick>`). Darker = costlier.
pub fn record_cost_maps(mut buffer: ResMut<ReplayBuffer>, maps: Query<(&Uav, &CostMapChanges)>) {
    let mut learned: Vec<(&Uav, &CostMapChanges)> = maps.iter().filter(|(_, m)| !m.cells.is_empty()).collect();
    if learned.is_empty() {
        return;
    }
    learned.sort_by_key(|(u, _)| u.id);
    let now = buffer.now();
    let mut update = SceneUpdate::default();
    for (uav, m) in learned {
        let mut e = SceneEntity::new(now.time_ns, WORLD_FRAME, format!("costmap/{}/{}", uav.id, now.ticks_done));
        for &(x, y, cost) in &m.cells {
            let centre = m.origin + (DVec2::new(f64::from(x), f64::from(y)) + DVec2::splat(0.5)) * m.cell;
            let shade = (cost / m.max_cost).clamp(0.0, 1.0);
            e.cubes.push(CubePrimitive {
                pose: Pose::planar(centre, 0.0, -0.2),
                size: Vector3 { x: m.cell, y: m.cell, z: 0.1 },
                color: Color::rgba(0.9 - 0.5 * shade, 0.5 - 0.3 * shade, 0.2, 0.25 + 0.45 * shade),
            });
        }
        e.metadata.push(KeyValuePair { key: "uav".to_owned(), value: uav.id.to_string() });
        update.entities.push(e);
    }
    buffer.push_json(COST_MAPS, now.time_ns, &update);
}
