//! rapier2d (f64, `enhanced-determinism`) as the collision and query back end.
//!
//! Obstacles are parentless colliders (rapier treats them as fixed); UAVs are kinematic
//! position-based bodies whose pose is copied in every tick. Only the collision pipeline
//! runs: sortie does its own kinematics, so there is no dynamics solver.
//!
//! Library pitfall (ARCHITECTURE.md): `ActiveCollisionTypes::default()` leaves KINEMATIC_FIXED out, so a UAV
//! flying into an obstacle would raise nothing. UAV colliders enable KINEMATIC_FIXED (and
//! KINEMATIC_KINEMATIC when UAV–UAV collisions are on) plus COLLISION_EVENTS; the test
//! `uav_flying_into_obstacle_crashes` keeps that honest.

use std::collections::BTreeMap;
use std::sync::Mutex;

use bevy_ecs::prelude::*;
use glam::DVec2;
use rapier2d_f64::parry::query::ShapeCastOptions;
use rapier2d_f64::prelude::*;
use sortie_engine::components::{FlightStatus, Pose as UavPose, SimClock, Uav, WorldBounds};
use sortie_engine::events::{CrashCause, EventKind, EventLog};
use sortie_engine::geometry::{ObstacleShape, signed_distance_to_shape};

/// What a collider stands for, stored in its `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Owner {
    Obstacle(u32),
    Uav(u32),
}

impl Owner {
    fn encode(self) -> u128 {
        match self {
            Owner::Obstacle(id) => (1u128 << 64) | u128::from(id),
            Owner::Uav(id) => (2u128 << 64) | u128::from(id),
        }
    }

    fn decode(v: u128) -> Option<Self> {
        let id = (v & u128::from(u32::MAX)) as u32;
        match v >> 64 {
            1 => Some(Owner::Obstacle(id)),
            2 => Some(Owner::Uav(id)),
            _ => None,
        }
    }
}

/// The rapier world.
#[derive(Resource)]
pub struct PhysicsWorld {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    islands: IslandManager,
    pipeline: CollisionPipeline,
    /// UAV id → (body, collider). Ordered, so iteration never depends on hashing.
    uavs: BTreeMap<u32, (RigidBodyHandle, ColliderHandle)>,
    /// Obstacles alone, for queries. Obstacles never move, so this BVH is built once and
    /// sensor, clearance and line-of-sight queries never walk past the fleet's leaves.
    static_obstacles: StaticObstacles,
}

/// A collider set and BVH holding only the obstacles.
struct StaticObstacles {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
}

impl StaticObstacles {
    fn new(obstacles: &[ObstacleShape]) -> Self {
        let mut w = Self {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
        };
        for c in obstacle_colliders(obstacles) {
            w.colliders.insert(c);
        }
        // One collision step builds the BVH.
        CollisionPipeline::new().step(
            0.0,
            &mut IslandManager::new(),
            &mut w.broad_phase,
            &mut w.narrow_phase,
            &mut w.bodies,
            &mut w.colliders,
            &(),
            &(),
        );
        w
    }
}

fn obstacle_colliders(obstacles: &[ObstacleShape]) -> impl Iterator<Item = Collider> + '_ {
    obstacles.iter().enumerate().map(|(id, o)| {
        let (pose, shape) = o.to_parry();
        ColliderBuilder::new(shape).position(pose).user_data(Owner::Obstacle(id as u32).encode()).build()
    })
}

/// Collects `Started` collision events during a step.
#[derive(Default)]
struct StartedContacts(Mutex<Vec<(Owner, Owner)>>);

impl EventHandler for StartedContacts {
    fn handle_collision_event(
        &self,
        _: &RigidBodySet,
        colliders: &ColliderSet,
        event: CollisionEvent,
        _: Option<&ContactPair>,
    ) {
        if let CollisionEvent::Started(a, b, _) = event {
            let owner = |h| colliders.get(h).and_then(|c: &Collider| Owner::decode(c.user_data));
            if let (Some(a), Some(b)) = (owner(a), owner(b)) {
                self.0.lock().expect("collision event lock").push((a, b));
            }
        }
    }

    fn handle_contact_force_event(&self, _: Real, _: &RigidBodySet, _: &ColliderSet, _: &ContactPair, _: Real) {}

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}

impl PhysicsWorld {
    /// Builds the world: obstacles, then UAVs at their start poses, then one collision step
    /// so the broad phase (and so every query) sees everything before tick 0.
    pub fn new(obstacles: &[ObstacleShape], uavs: &[(u32, f64, UavPose)], uav_collisions: bool) -> Self {
        let mut w = Self {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            islands: IslandManager::new(),
            pipeline: CollisionPipeline::new(),
            uavs: BTreeMap::new(),
            static_obstacles: StaticObstacles::new(obstacles),
        };
        for c in obstacle_colliders(obstacles) {
            w.colliders.insert(c);
        }
        let mut types = ActiveCollisionTypes::KINEMATIC_FIXED;
        if uav_collisions {
            types |= ActiveCollisionTypes::KINEMATIC_KINEMATIC;
        }
        for &(id, radius, pose) in uavs {
            let body = RigidBodyBuilder::kinematic_position_based().pose(to_rapier(pose)).build();
            let bh = w.bodies.insert(body);
            let c = ColliderBuilder::ball(radius)
                .active_collision_types(types)
                .active_events(ActiveEvents::COLLISION_EVENTS)
                .user_data(Owner::Uav(id).encode())
                .build();
            let ch = w.colliders.insert_with_parent(c, bh, &mut w.bodies);
            w.uavs.insert(id, (bh, ch));
        }
        w.step();
        w
    }

    /// Runs the collision pipeline; returns new contacts as (UAV, other), sorted.
    fn step(&mut self) -> Vec<(u32, Owner)> {
        let events = StartedContacts::default();
        // Prediction distance 0: a contact is a real touch, not a near miss.
        self.pipeline.step(
            0.0,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &events,
        );
        let mut out = Vec::new();
        for (a, b) in events.0.into_inner().expect("collision event lock") {
            if let Owner::Uav(id) = a {
                out.push((id, b));
            }
            if let Owner::Uav(id) = b {
                out.push((id, a));
            }
        }
        out.sort();
        out.dedup();
        out
    }

    fn move_uav(&mut self, id: u32, pose: UavPose) {
        if let Some(&(bh, _)) = self.uavs.get(&id)
            && let Some(b) = self.bodies.get_mut(bh)
        {
            b.set_position(to_rapier(pose), true);
        }
    }

    /// Takes a settled UAV out of collisions.
    fn retire_uav(&mut self, id: u32) {
        if let Some(&(_, ch)) = self.uavs.get(&id)
            && let Some(c) = self.colliders.get_mut(ch)
        {
            c.set_enabled(false);
        }
    }

    /// Spatial queries against obstacles only.
    pub fn obstacles(&self) -> ObstacleQuery<'_> {
        let o = &self.static_obstacles;
        ObstacleQuery {
            pipeline: o.broad_phase.as_query_pipeline(
                o.narrow_phase.query_dispatcher(),
                &o.bodies,
                &o.colliders,
                QueryFilter::default(),
            ),
        }
    }
}

fn to_rapier(p: UavPose) -> rapier2d_f64::math::Pose {
    rapier2d_f64::math::Pose::new(p.position, p.heading_rad)
}

/// Queries against the obstacle set, as they stood after the last collision step. The
/// primitives sensors, metrics and planners share (ray casts, nearest surface, line of
/// sight, swept discs).
#[derive(Clone, Copy)]
pub struct ObstacleQuery<'a> {
    pipeline: QueryPipeline<'a>,
}

impl ObstacleQuery<'_> {
    fn owner(&self, h: ColliderHandle) -> Option<u32> {
        match self.pipeline.colliders.get(h).and_then(|c| Owner::decode(c.user_data)) {
            Some(Owner::Obstacle(id)) => Some(id),
            _ => None,
        }
    }

    /// First obstacle hit by the ray from `origin` along unit `dir` within `max_range`:
    /// (obstacle id, distance). A ray starting inside an obstacle hits at 0.
    pub fn cast_ray(&self, origin: DVec2, dir: DVec2, max_range: f64) -> Option<(u32, f64)> {
        let ray = Ray::new(origin, dir);
        let (h, toi) = self.pipeline.cast_ray(&ray, max_range, true)?;
        Some((self.owner(h)?, toi))
    }

    /// The nearest obstacle surface to `p` within `max_dist`: (obstacle id, signed distance
    /// (negative inside), closest boundary point).
    pub fn nearest(&self, p: DVec2, max_dist: f64) -> Option<(u32, f64, DVec2)> {
        let (h, proj) = self.pipeline.project_point(p, max_dist, false)?;
        let c = self.pipeline.colliders.get(h)?;
        let d = signed_distance_to_shape(c.shape(), c.position(), p);
        let closest = if proj.point.is_finite() { proj.point } else { p };
        Some((self.owner(h)?, d, closest))
    }

    /// Every obstacle whose surface is within `radius` of `p`, sorted by id: (id, distance
    /// to surface clamped at 0, closest boundary point).
    pub fn within(&self, p: DVec2, radius: f64) -> Vec<(u32, f64, DVec2)> {
        let ball = Ball::new(radius);
        let pose = rapier2d_f64::math::Pose::from_translation(p);
        let mut out: Vec<(u32, f64, DVec2)> = self
            .pipeline
            .intersect_shape(pose, &ball)
            .filter_map(|(h, c)| {
                let id = self.owner(h)?;
                let proj = c.shape().project_point(c.position(), p, false);
                let d = signed_distance_to_shape(c.shape(), c.position(), p).max(0.0);
                let closest = if proj.point.is_finite() { proj.point } else { p };
                Some((id, d, closest))
            })
            .collect();
        out.sort_by_key(|(id, ..)| *id);
        out
    }

    /// Whether the segment `a`→`b` is clear of every obstacle inflated by `margin`
    /// (a disc of radius `margin` swept along it; `margin = 0` is plain line of sight).
    pub fn segment_clear(&self, a: DVec2, b: DVec2, margin: f64) -> bool {
        self.swept_disc_hit(a, b, margin).is_none()
    }

    /// First obstacle touched by a disc of `radius` swept from `a` to `b`: (id, fraction of
    /// the way, 0..=1).
    pub fn swept_disc_hit(&self, a: DVec2, b: DVec2, radius: f64) -> Option<(u32, f64)> {
        let d = b - a;
        let pose = rapier2d_f64::math::Pose::from_translation(a);
        let opts = ShapeCastOptions { max_time_of_impact: 1.0, stop_at_penetration: true, ..Default::default() };
        if radius <= 0.0 {
            let len = d.length();
            if len == 0.0 {
                return self.nearest(a, 0.0).filter(|(_, s, _)| *s <= 0.0).map(|(id, ..)| (id, 0.0));
            }
            return self.cast_ray(a, d / len, len).map(|(id, t)| (id, t / len));
        }
        let (h, hit) = self.pipeline.cast_shape(&pose, d, &Ball::new(radius), opts)?;
        Some((self.owner(h)?, hit.time_of_impact))
    }
}

/// Collide phase: move every flying UAV's body to its new pose, step rapier, and turn new
/// contacts, swept hits (so a fast UAV cannot tunnel through a thin wall between ticks) and
/// bounds exits into crashes. A UAV that crashed or arrived leaves the collision world.
pub fn detect_collisions(
    clock: Res<SimClock>,
    bounds: Res<WorldBounds>,
    mut physics: ResMut<PhysicsWorld>,
    mut log: ResMut<EventLog>,
    mut uavs: Query<(&Uav, &mut UavPose, &sortie_engine::components::PreviousPose, &mut FlightStatus)>,
) {
    let mut fleet: Vec<_> = uavs.iter_mut().collect();
    fleet.sort_by_key(|(u, ..)| u.id);
    let mut crashes: BTreeMap<u32, CrashCause> = BTreeMap::new();
    {
        let q = physics.obstacles();
        for (uav, pose, prev, status) in fleet.iter_mut() {
            if **status != FlightStatus::Flying {
                continue;
            }
            if !bounds.contains(pose.position) {
                crashes.entry(uav.id).or_insert(CrashCause::OutOfBounds);
            } else if let Some((obstacle_id, t)) = q.swept_disc_hit(prev.0.position, pose.position, uav.radius) {
                // The crash happened part-way through the step: the UAV stops where it touched.
                pose.position = prev.0.position.lerp(pose.position, t);
                crashes.entry(uav.id).or_insert(CrashCause::Obstacle { obstacle_id });
            }
        }
    }
    for (uav, pose, _, status) in &fleet {
        match **status {
            FlightStatus::Flying => physics.move_uav(uav.id, **pose),
            _ => physics.retire_uav(uav.id),
        }
    }
    for (uav_id, other) in physics.step() {
        let cause = match other {
            Owner::Obstacle(obstacle_id) => CrashCause::Obstacle { obstacle_id },
            Owner::Uav(other_id) => CrashCause::Uav { other_id },
        };
        crashes.entry(uav_id).or_insert(cause);
    }
    for (uav, _, _, status) in fleet.iter_mut() {
        if **status != FlightStatus::Flying {
            continue;
        }
        if let Some(cause) = crashes.get(&uav.id) {
            **status = FlightStatus::Crashed;
            log.push(clock.tick, uav.id, EventKind::Crash { cause: *cause });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> UavPose {
        UavPose { position: DVec2::new(x, y), heading_rad: 0.0 }
    }

    /// Library pitfall (ARCHITECTURE.md): rapier's default collision types leave KINEMATIC_FIXED out. This test
    /// talks to rapier alone (no swept check), so it fails if the flags regress.
    #[test]
    fn uav_flying_into_obstacle_crashes() {
        let wall =
            ObstacleShape::Rect { center: DVec2::new(10.0, 0.0), half_extents: DVec2::new(1.0, 5.0), angle: 0.0 };
        let mut w = PhysicsWorld::new(&[wall], &[(7, 0.5, at(0.0, 0.0))], true);
        w.move_uav(7, at(5.0, 0.0));
        assert!(w.step().is_empty(), "no contact while clear of the wall");
        w.move_uav(7, at(9.8, 0.0));
        assert_eq!(w.step(), vec![(7, Owner::Obstacle(0))]);
    }

    #[test]
    fn uavs_touching_each_other_both_report_only_when_enabled() {
        for enabled in [true, false] {
            let mut w = PhysicsWorld::new(&[], &[(1, 1.0, at(0.0, 0.0)), (2, 1.0, at(10.0, 0.0))], enabled);
            w.move_uav(2, at(1.5, 0.0));
            let expected = if enabled { vec![(1, Owner::Uav(2)), (2, Owner::Uav(1))] } else { vec![] };
            assert_eq!(w.step(), expected, "uav_collisions = {enabled}");
        }
    }

    #[test]
    fn queries_see_obstacles_and_ignore_uavs() {
        let disc = ObstacleShape::Circle { center: DVec2::new(20.0, 0.0), radius: 5.0 };
        let w = PhysicsWorld::new(&[disc], &[(1, 1.0, at(5.0, 0.0))], true);
        let q = w.obstacles();
        let (id, d) = q.cast_ray(DVec2::ZERO, DVec2::X, 100.0).expect("ray hits the disc, not the UAV");
        assert_eq!((id, d), (0, 15.0));
        let (_, s, p) = q.nearest(DVec2::new(20.0, 10.0), f64::MAX).unwrap();
        assert!((s - 5.0).abs() < 1e-9 && (p - DVec2::new(20.0, 5.0)).length() < 1e-9);
        assert_eq!(q.within(DVec2::ZERO, 14.0), vec![]);
        assert_eq!(q.within(DVec2::ZERO, 16.0).len(), 1);
        assert!(!q.segment_clear(DVec2::ZERO, DVec2::new(40.0, 0.0), 0.0));
        assert!(q.segment_clear(DVec2::new(0.0, 7.0), DVec2::new(40.0, 7.0), 1.0));
        assert!(!q.segment_clear(DVec2::new(0.0, 7.0), DVec2::new(40.0, 7.0), 2.5));
        let (_, t) = q.swept_disc_hit(DVec2::ZERO, DVec2::new(40.0, 0.0), 1.0).unwrap();
        assert!((t - 14.0 / 40.0).abs() < 1e-9);
    }
}
