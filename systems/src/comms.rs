//! The radio: a service the run loop registers once, used by every planner that attaches a
//! [`Radio`] to its UAVs. What a UAV sends in one tick's plan phase reaches the radios that
//! have a link from it in the next tick's communicate phase (one tick of latency). The medium
//! is broadcast (paper 004 §3.2, Fig. 3.3): every linked radio hears every packet and the
//! receiver filters by the header's destination. Packets are raw bytes here; decoding (and
//! dropping what is malformed) is the receiver's job.
//!
//! Which pairs are linked is the scenario's [`LinkSpec`], behind the [`LinkModel`] interface:
//! "is there a link from a to b this tick, and of what quality". `Complete` links every pair;
//! other models are recorded each tick on `/links`.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::{Pose, Uav};
use sortie_engine::replay::Channel;
use sortie_engine::replay::foxglove::{Color, LinePrimitive, LineType, SceneEntity, SceneUpdate};
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME};
use sortie_engine::scenario::{LinkSpec, PathLossSpec};

use crate::physics::PhysicsWorld;
use sortie_engine::schedule::TickSet;

/// A UAV's radio.
#[derive(Component, Debug, Clone, Default)]
pub struct Radio {
    /// Packets delivered this tick: (sender's UAV id, bytes), by sender id then send order.
    pub inbox: Vec<(u32, Vec<u8>)>,
    /// Packets sent this tick, delivered next tick.
    pub outbox: Vec<Vec<u8>>,
    /// A failed receiver: hears nothing (for drop-out scenarios).
    pub deaf: bool,
}

/// One end of a possible link, as the link model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadioEnd {
    pub uav_id: u32,
    pub position: DVec2,
}

/// A link's quality in [0, 1]: 1 is a perfect link, values near 0 barely hold.
pub type LinkQuality = f64;

/// Whether the straight segment between two points crosses no obstacle (the real geometry:
/// the physics world's obstacle shapes).
pub trait LineOfSight {
    fn clear(&self, a: DVec2, b: DVec2) -> bool;
}

/// No obstacles at all.
pub struct OpenSky;

impl LineOfSight for OpenSky {
    fn clear(&self, _: DVec2, _: DVec2) -> bool {
        true
    }
}

impl LineOfSight for crate::physics::ObstacleQuery<'_> {
    fn clear(&self, a: DVec2, b: DVec2) -> bool {
        self.segment_clear(a, b, 0.0)
    }
}

/// Whether radio `to` hears radio `from` this tick, and how well.
pub trait LinkModel: Send + Sync + 'static {
    fn link(&self, from: RadioEnd, to: RadioEnd, sight: &dyn LineOfSight) -> Option<LinkQuality>;
}

/// Every radio hears every other one (paper 004's network).
pub struct CompleteLinks;

impl LinkModel for CompleteLinks {
    fn link(&self, _from: RadioEnd, _to: RadioEnd, _: &dyn LineOfSight) -> Option<LinkQuality> {
        Some(1.0)
    }
}

/// A unit-disc graph: linked within `range` metres, quality 1 − d / range.
pub struct DiscLinks {
    pub range: f64,
}

impl LinkModel for DiscLinks {
    fn link(&self, from: RadioEnd, to: RadioEnd, _: &dyn LineOfSight) -> Option<LinkQuality> {
        let d = from.position.distance(to.position);
        (d <= self.range).then(|| 1.0 - d / self.range)
    }
}

/// Paper 001 §2.1's path loss (see [`PathLossSpec`]), the pure part: what planners evaluate
/// on their own candidate paths and what the radio uses between the UAVs' positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLoss {
    /// β₀·10^((P_t − P_n)/10): the SNR at 1 m in line of sight.
    snr_at_1m: f64,
    nlos_factor: f64,
    exponent: f64,
    threshold: f64,
    /// The longest links in line of sight and behind an obstacle (SNR = SNR_t), m.
    range_los: f64,
    range_nlos: f64,
}

impl PathLoss {
    pub fn new(spec: PathLossSpec) -> Self {
        let beta0 = {
            let r = spec.speed_of_light / (4.0 * core::f64::consts::PI * spec.carrier_hz);
            r * r
        };
        let gain = libm::pow(10.0, (spec.transmit_dbm - spec.noise_dbm) / 10.0);
        let snr_at_1m = beta0 * gain;
        let range = |k: f64| libm::pow(k * snr_at_1m / spec.snr_threshold, 1.0 / spec.exponent);
        Self {
            snr_at_1m,
            nlos_factor: spec.nlos_factor,
            exponent: spec.exponent,
            threshold: spec.snr_threshold,
            range_los: range(1.0),
            range_nlos: range(spec.nlos_factor),
        }
    }

    /// SNR = β(d)·10^((P_t − P_n)/10) at distance `d` m, `los` or behind an obstacle.
    pub fn snr(&self, d: f64, los: bool) -> f64 {
        let k = if los { 1.0 } else { self.nlos_factor };
        k * self.snr_at_1m * libm::pow(d.max(1e-9), -self.exponent)
    }

    /// Whether the SNR exceeds the threshold (paper 001: no link when SNR ≤ SNR_t): as SNR
    /// falls with d, exactly when d is below the range.
    pub fn linked(&self, d: f64, los: bool) -> bool {
        d < self.range(los)
    }

    /// The longest link: d where SNR = SNR_t.
    pub fn range(&self, los: bool) -> f64 {
        if los { self.range_los } else { self.range_nlos }
    }

    /// Whether `a` and `b` are linked, asking `line_of_sight` only when the distance alone
    /// does not decide (between the NLOS and the LOS range).
    pub fn linked_between(&self, a: DVec2, b: DVec2, line_of_sight: impl FnOnce() -> bool) -> bool {
        let d = a.distance(b);
        d < self.range_nlos || d < self.range_los && line_of_sight()
    }
}

impl LinkModel for PathLoss {
    /// Quality 1 − SNR_t / SNR: 0 at the threshold, → 1 close by.
    fn link(&self, from: RadioEnd, to: RadioEnd, sight: &dyn LineOfSight) -> Option<LinkQuality> {
        let d = from.position.distance(to.position);
        if !self.linked_between(from.position, to.position, || sight.clear(from.position, to.position)) {
            return None;
        }
        let los = d < self.range_nlos || sight.clear(from.position, to.position);
        Some((1.0 - self.threshold / self.snr(d, los)).max(0.0))
    }
}

/// The network: the scenario's link model, and the links that existed this tick.
#[derive(Resource)]
pub struct Network {
    model: Box<dyn LinkModel>,
    /// This tick's links (from, to, quality), by sender id then receiver id.
    pub live: Vec<(u32, u32, LinkQuality)>,
}

impl Network {
    pub fn new(spec: LinkSpec) -> Self {
        let model: Box<dyn LinkModel> = match spec {
            LinkSpec::Complete => Box::new(CompleteLinks),
            LinkSpec::Disc { range } => Box::new(DiscLinks { range }),
            LinkSpec::PathLoss(p) => Box::new(PathLoss::new(p)),
        };
        Self { model, live: Vec::new() }
    }
}

/// Registers the radio service: the network resource and delivery in the communicate phase.
/// Called once by the run loop, whichever planners use radios; the run loop also adds
/// [`record_links`] with the other services' recorders when [`records_links`].
pub fn register(world: &mut World, tick: &mut Schedule, spec: LinkSpec) {
    world.insert_resource(Network::new(spec));
    tick.add_systems(deliver_packets.in_set(TickSet::Communicate));
}

/// `/links`: the radio's live links, every recorded tick (a service's channel).
pub const LINKS: Channel = Channel::scene("/links");

/// Whether a replay of a scenario with this link model has a `/links` channel.
pub fn records_links(spec: LinkSpec) -> bool {
    spec != LinkSpec::Complete
}

/// Communicate phase: last tick's outboxes become this tick's inboxes, over the links the
/// model gives between the UAVs' current positions.
pub fn deliver_packets(
    mut network: ResMut<Network>,
    physics: Option<Res<PhysicsWorld>>,
    mut radios: Query<(&Uav, &Pose, &mut Radio)>,
) {
    let mut sent: Vec<(RadioEnd, Vec<Vec<u8>>)> = radios
        .iter_mut()
        .map(|(u, pose, mut r)| (RadioEnd { uav_id: u.id, position: pose.position }, std::mem::take(&mut r.outbox)))
        .collect();
    sent.sort_by_key(|(end, _)| end.uav_id);
    let network = &mut *network;
    network.live.clear();
    let obstacles = physics.as_ref().map(|p| p.obstacles());
    let sight: &dyn LineOfSight = match &obstacles {
        Some(q) => q,
        None => &OpenSky,
    };
    for (from, _) in &sent {
        for (to, _) in &sent {
            if from.uav_id != to.uav_id
                && let Some(q) = network.model.link(*from, *to, sight)
            {
                network.live.push((from.uav_id, to.uav_id, q));
            }
        }
    }
    for (uav, _, mut radio) in &mut radios {
        radio.inbox.clear();
        if radio.deaf {
            continue;
        }
        for (from, packets) in &sent {
            let linked = network.live.binary_search_by(|l| (l.0, l.1).cmp(&(from.uav_id, uav.id))).is_ok();
            if linked {
                radio.inbox.extend(packets.iter().map(|p| (from.uav_id, p.clone())));
            }
        }
    }
}

/// Record phase: this tick's links as line segments on `/links` (one entity, replaced each
/// recorded tick), coloured by quality.
pub fn record_links(network: Res<Network>, uavs: Query<(&Uav, &Pose), With<Radio>>, mut buffer: ResMut<ReplayBuffer>) {
    let now = buffer.now();
    if !now.on_rate {
        return;
    }
    let t = now.time_ns;
    let positions: std::collections::BTreeMap<u32, DVec2> = uavs.iter().map(|(u, p)| (u.id, p.position)).collect();
    let mut entity = SceneEntity::new(t, WORLD_FRAME, "links");
    for &(from, to, quality) in &network.live {
        // One segment per linked pair: the lower id's link is drawn, its reverse is the same.
        if from > to && network.live.binary_search_by(|l| (l.0, l.1).cmp(&(to, from))).is_ok() {
            continue;
        }
        if let (Some(&a), Some(&b)) = (positions.get(&from), positions.get(&to)) {
            let color = Color::rgba(1.0 - quality, quality, 0.2, 0.8);
            entity.lines.push(LinePrimitive::planar(LineType::Strip, &[a, b], 0.5, 1.0, color));
        }
    }
    let update = SceneUpdate { entities: vec![entity], ..Default::default() };
    buffer.push_json(LINKS, t, &update);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radio_world(spec: LinkSpec) -> (World, Schedule) {
        let mut world = World::new();
        world.insert_resource(Network::new(spec));
        let mut schedule = Schedule::default();
        schedule.add_systems(deliver_packets);
        (world, schedule)
    }

    fn at(x: f64) -> Pose {
        Pose { position: DVec2::new(x, 0.0), heading_rad: 0.0 }
    }

    #[test]
    fn packets_arrive_next_tick_at_every_other_radio_except_deaf_ones() {
        let (mut world, mut schedule) = radio_world(LinkSpec::Complete);
        let a = world.spawn((Uav { id: 2, radius: 1.0 }, at(0.0), Radio::default())).id();
        let b = world.spawn((Uav { id: 1, radius: 1.0 }, at(1e6), Radio::default())).id();
        let c = world.spawn((Uav { id: 3, radius: 1.0 }, at(5.0), Radio { deaf: true, ..Default::default() })).id();
        world.get_mut::<Radio>(a).unwrap().outbox.push(vec![1, 2]);
        world.get_mut::<Radio>(b).unwrap().outbox.push(vec![9]);
        world.get_mut::<Radio>(c).unwrap().outbox.push(vec![7]);
        schedule.run(&mut world);
        assert_eq!(world.get::<Radio>(a).unwrap().inbox, vec![(1, vec![9]), (3, vec![7])]);
        assert_eq!(world.get::<Radio>(b).unwrap().inbox, vec![(2, vec![1, 2]), (3, vec![7])]);
        assert!(world.get::<Radio>(c).unwrap().inbox.is_empty(), "deaf");
        assert_eq!(world.resource::<Network>().live.len(), 6, "a complete network links every ordered pair");
        // Nothing sent: next tick's inboxes are empty.
        schedule.run(&mut world);
        assert!(world.get::<Radio>(a).unwrap().inbox.is_empty());
    }

    #[test]
    fn a_disc_model_delivers_only_within_range_with_falling_quality() {
        let (mut world, mut schedule) = radio_world(LinkSpec::Disc { range: 100.0 });
        let near = world.spawn((Uav { id: 0, radius: 1.0 }, at(0.0), Radio::default())).id();
        let mid = world.spawn((Uav { id: 1, radius: 1.0 }, at(75.0), Radio::default())).id();
        let far = world.spawn((Uav { id: 2, radius: 1.0 }, at(300.0), Radio::default())).id();
        for e in [near, mid, far] {
            world.get_mut::<Radio>(e).unwrap().outbox.push(vec![1]);
        }
        schedule.run(&mut world);
        assert_eq!(world.get::<Radio>(near).unwrap().inbox.len(), 1, "hears only the UAV 75 m away");
        assert_eq!(world.get::<Radio>(near).unwrap().inbox[0].0, 1);
        assert!(world.get::<Radio>(far).unwrap().inbox.is_empty(), "300 m is out of range");
        let live = &world.resource::<Network>().live;
        assert_eq!(live.len(), 2);
        assert_eq!((live[0].0, live[0].1), (0, 1));
        assert!((live[0].2 - 0.25).abs() < 1e-12, "quality 1 − 75/100");
    }

    /// Paper 001's defaults: β₀ = (3e8 / 4π·2.4e9)², 10^(136/10) → a link up to 39.7 km in
    /// line of sight and 12.55 km behind an obstacle (k = 0.1 shortens it by √10).
    #[test]
    fn path_loss_thresholds_match_paper_001s_parameters() {
        let model = PathLoss::new(PathLossSpec::default());
        assert!((model.range(true) - 39_700.0).abs() < 50.0, "LOS range {}", model.range(true));
        assert!((model.range(false) - 12_550.0).abs() < 10.0, "NLOS range {}", model.range(false));
        assert!(model.linked(39_600.0, true) && !model.linked(39_800.0, true));
        assert!(model.linked(12_500.0, false) && !model.linked(12_600.0, false));
        assert!((model.snr(1000.0, true) / model.snr(1000.0, false) - 10.0).abs() < 1e-9);
    }

    /// Behind an obstacle the same pair loses its link; in the open it keeps it.
    #[test]
    fn an_obstacle_between_two_radios_attenuates_their_link() {
        struct Wall;
        impl LineOfSight for Wall {
            fn clear(&self, a: DVec2, b: DVec2) -> bool {
                (a.x < 0.0) == (b.x < 0.0)
            }
        }
        let model = PathLoss::new(PathLossSpec::default());
        let end = |id, x| RadioEnd { uav_id: id, position: DVec2::new(x, 0.0) };
        let (a, b) = (end(1, -10_000.0), end(2, 10_000.0));
        assert!(model.link(a, b, &OpenSky).is_some_and(|q| q > 0.0 && q < 1.0), "20 km in the open");
        assert_eq!(model.link(a, b, &Wall), None, "20 km behind a wall is beyond 12.55 km");
        assert!(model.link(end(1, -5000.0), end(2, 5000.0), &Wall).is_some(), "10 km behind it holds");
    }
}
