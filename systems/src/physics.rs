//! rapier2d (f64, `enhanced-determinism`) as the query back end over the obstacles, and
//! the collide phase.
//!
//! Obstacles are parentless colliders (rapier treats them as fixed) in one BVH built once:
//! they never move, so sensor, clearance and line-of-sight queries never walk past a fleet.
//! UAVs are not in rapier at all. The collide phase finds a UAV's obstacle contact by
//! sweeping its disc from the last pose to the new one (continuous, so a fast UAV cannot
//! tunnel through a thin wall), and UAV–UAV contacts through the fleet grid
//! (`neighbours::FleetGrid`, O(N) a tick) — no per-tick broad phase, BVH refit or narrow
//! phase over a thousand kinematic bodies (docs/decisions.md, "Engine speed").

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use glam::DVec2;
use rapier2d_f64::parry::query::ShapeCastOptions;
use rapier2d_f64::prelude::*;
use sortie_engine::components::{
    ClearanceBound, FlightStatus, Pose as UavPose, SeparationBound, SimClock, Uav, WorldBounds,
};
use sortie_engine::events::{CrashCause, EventKind, EventLog};
use sortie_engine::geometry::{ObstacleShape, signed_distance_to_shape};

use crate::neighbours::{Body, FleetGrid};
use sortie_algorithms::geometry::Disc;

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

/// The obstacles as rapier colliders, with the BVH every query walks.
#[derive(Resource)]
pub struct PhysicsWorld {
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
        for (id, o) in obstacles.iter().enumerate() {
            let (pose, shape) = o.to_parry();
            let c = ColliderBuilder::new(shape).position(pose).user_data(Owner::Obstacle(id as u32).encode()).build();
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

impl PhysicsWorld {
    /// Builds the obstacles' BVH once, before tick 0.
    pub fn new(obstacles: &[ObstacleShape]) -> Self {
        Self { static_obstacles: StaticObstacles::new(obstacles) }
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

/// Queries against the obstacle set, as they stood after the last collision step. The
/// primitives sensors, metrics and planners share (ray casts, nearest surface, line of
/// sight, swept discs).
#[derive(Clone, Copy)]
pub struct ObstacleQuery<'a> {
    pipeline: QueryPipeline<'a>,
}

/// An obstacle's bounding box (min, max corners) and, for a circle, its disc: what quick
/// tests before an exact query need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    pub lo: DVec2,
    pub hi: DVec2,
    pub disc: Option<Disc>,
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

    /// The signed distance from `p` to the nearest obstacle surface, as `nearest(p, ∞)` gives
    /// it (None: no obstacles), through the UAV's `nearby` list while that still applies and
    /// `p` is outside every obstacle on it; otherwise by the BVH search, refreshing the list
    /// with a skin of `SKIN_STEPS` × `step` (the UAV's latest move).
    pub fn nearest_distance_tracked(&self, p: DVec2, step: f64, nearby: &mut NearbyObstacles) -> Option<f64> {
        let serves = nearby.serves(p);
        if serves && let Some(handles) = nearby.listed() {
            let colliders = self.pipeline.colliders;
            let d = handles
                .iter()
                .filter_map(|h| colliders.get(*h))
                .map(|c| signed_distance_to_shape(c.shape(), c.position(), p))
                .fold(f64::INFINITY, f64::min);
            // Outside them all (so outside every obstacle): the BVH's nearest surface is the
            // nearest of these. Inside one, the search decides (it projects onto boundaries).
            if d > 0.0 {
                return Some(d);
            }
        }
        let (_, d, _) = self.nearest(p, f64::MAX)?;
        if !serves {
            // From within `skin` of here the nearest is within d + skin, any other farther.
            let skin = NearbyObstacles::SKIN_STEPS * step;
            nearby.refresh(self, p, (d > 0.0).then_some(d + 2.0 * skin), skin);
        }
        Some(d)
    }

    /// Every obstacle whose surface is within `radius` of `p`, sorted by id: (id, distance
    /// to surface clamped at 0, closest boundary point).
    pub fn within(&self, p: DVec2, radius: f64) -> Vec<(u32, f64, DVec2)> {
        let mut out = Vec::new();
        self.each_within(p, radius, |id, d, closest| out.push((id, d, closest)));
        out.sort_by_key(|(id, ..)| *id);
        out
    }

    /// [`Self::within`] without the vector: each obstacle in the BVH's order (fixed for a
    /// fixed obstacle set), for a caller that appends into a buffer it keeps and sorts it by
    /// id (stably, so equal ids keep this order and the result is `within`'s).
    pub fn each_within(&self, p: DVec2, radius: f64, mut visit: impl FnMut(u32, f64, DVec2)) {
        let ball = Ball::new(radius);
        let pose = rapier2d_f64::math::Pose::from_translation(p);
        for (h, c) in self.pipeline.intersect_shape(pose, &ball) {
            let Some(id) = self.owner(h) else { continue };
            let (d, closest) = Self::surface_figures(c, p);
            visit(id, d, closest);
        }
    }

    /// [`Self::each_within`] through the sensor's `nearby` list while that still applies
    /// (refreshed otherwise, skin `SKIN_STEPS` × `step`): the same obstacles, each with the
    /// same figures, since a candidate is kept by the very intersection test the BVH walk
    /// ends in; the order differs, so the caller sorts by id as for `each_within`.
    pub fn each_within_tracked(
        &self,
        p: DVec2,
        radius: f64,
        step: f64,
        nearby: &mut NearbyObstacles,
        mut visit: impl FnMut(u32, f64, DVec2),
    ) {
        if !nearby.serves(p) {
            // An obstacle within `radius` of a point within `skin` of here is within
            // radius + skin of here.
            let skin = NearbyObstacles::SKIN_STEPS * step;
            nearby.refresh(self, p, Some(radius + skin), skin);
        }
        let Some(handles) = nearby.listed() else {
            return self.each_within(p, radius, visit);
        };
        let ball = Ball::new(radius);
        let pose = rapier2d_f64::math::Pose::from_translation(p);
        for h in handles {
            let Some(c) = self.pipeline.colliders.get(*h) else { continue };
            let touches = self
                .pipeline
                .dispatcher
                .intersection_test(&pose.inv_mul(c.position()), &ball, c.shape())
                .is_ok_and(|hit| hit.intersecting);
            if touches && let Some(id) = self.owner(*h) {
                let (d, closest) = Self::surface_figures(c, p);
                visit(id, d, closest);
            }
        }
    }

    /// Distance to the surface clamped at 0 and the closest boundary point, as `within`
    /// reports them.
    fn surface_figures(c: &Collider, p: DVec2) -> (f64, DVec2) {
        let proj = c.shape().project_point(c.position(), p, false);
        let d = signed_distance_to_shape(c.shape(), c.position(), p).max(0.0);
        (d, if proj.point.is_finite() { proj.point } else { p })
    }

    /// Every obstacle's footprint for quick tests, in no set order; `None` when there are
    /// more than `max` obstacles (a scan of that many would cost more than the BVH walk it
    /// saves).
    pub fn footprints_if_at_most(&self, max: usize) -> Option<Vec<Footprint>> {
        let colliders = self.pipeline.colliders;
        (colliders.len() <= max).then(|| {
            colliders
                .iter()
                .map(|(_, c)| {
                    let b = c.compute_aabb();
                    let t = c.position().translation;
                    Footprint {
                        lo: DVec2::new(b.mins.x, b.mins.y),
                        hi: DVec2::new(b.maxs.x, b.maxs.y),
                        disc: c.shape().as_ball().map(|ball| Disc::new(DVec2::new(t.x, t.y), ball.radius)),
                    }
                })
                .collect()
        })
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

/// The obstacles near a UAV or a sensor, kept between ticks so that a query is a few exact
/// shape tests instead of a BVH walk (Verlet's neighbour list, with obstacles that never
/// move): `handles` holds every obstacle within `reach` of `at`, and serves queries from
/// points within `skin` of `at`. The clearance metric lists d + 2·skin (d the nearest
/// surface's distance at `at`: from within the skin the nearest is within d + skin and every
/// obstacle left off is farther, so the nearest is on the list); a range disc of radius r
/// lists r + skin. Engine-internal: never recorded.
#[derive(Component, Debug, Clone, Default)]
pub struct NearbyObstacles {
    at: DVec2,
    skin: f64,
    handles: Vec<ColliderHandle>,
    state: ListState,
}

/// What a `NearbyObstacles` knows of the points within its skin.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum ListState {
    /// Nothing: the next query lists afresh.
    #[default]
    Unset,
    /// `handles` holds every obstacle within reach.
    Listed,
    /// More than `MAX_HANDLES` are within reach: the BVH search answers there, with no
    /// listing tried again until the UAV leaves the skin.
    Crowded,
}

impl NearbyObstacles {
    /// A list longer than this is not kept (the BVH search answers instead).
    pub const MAX_HANDLES: usize = 32;
    /// The skin, in the UAV's latest moves: the list serves about this many ticks.
    pub const SKIN_STEPS: f64 = 8.0;

    /// Whether what is known holds for a query from `p` (listed or crowded).
    fn serves(&self, p: DVec2) -> bool {
        self.state != ListState::Unset && p.distance(self.at) <= self.skin * (1.0 - 1e-9)
    }

    /// The obstacles within reach, when they were few enough to list.
    fn listed(&self) -> Option<&[ColliderHandle]> {
        (self.state == ListState::Listed).then_some(&self.handles[..])
    }

    /// Lists every obstacle within `reach` of `at` (None, or a reach or point that is not
    /// finite: nothing known), for queries within `skin` of `at`.
    fn refresh(&mut self, obstacles: &ObstacleQuery, at: DVec2, reach: Option<f64>, skin: f64) {
        self.handles.clear();
        self.state = ListState::Unset;
        // A margin for rounding in the reach and the distances compared against it.
        let reach = reach.map(|r| r * (1.0 + 1e-9) + 1e-9).filter(|r| r.is_finite() && *r > 0.0);
        let Some(reach) = reach.filter(|_| at.is_finite() && skin.is_finite()) else { return };
        (self.at, self.skin) = (at, skin);
        let pose = rapier2d_f64::math::Pose::from_translation(at);
        for (h, _) in obstacles.pipeline.intersect_shape(pose, &Ball::new(reach)) {
            if self.handles.len() == Self::MAX_HANDLES {
                self.handles.clear();
                self.state = ListState::Crowded;
                return;
            }
            self.handles.push(h);
        }
        self.state = ListState::Listed;
    }
}

/// Collide phase: bounds exits, obstacle contacts by the swept disc (the UAV stops where it
/// touched) and UAV–UAV contacts (centres closer than the two radii, at the poses after the
/// sweep, among the UAVs flying this tick, when `uav_collisions` is on) become crashes; a
/// UAV's first cause wins, obstacle before UAV, lower other id first.
pub fn detect_collisions(
    clock: Res<SimClock>,
    bounds: Res<WorldBounds>,
    physics: Res<PhysicsWorld>,
    mut log: ResMut<EventLog>,
    mut scratch: Local<CollisionScratch>,
    mut uavs: Query<(
        Entity,
        &Uav,
        &mut UavPose,
        &sortie_engine::components::PreviousPose,
        &ClearanceBound,
        &SeparationBound,
        &mut FlightStatus,
    )>,
) {
    // One pass in query order (each UAV's own causes do not depend on the others), a second
    // for the UAVs that may touch another, then crashes applied in id order: the event log's
    // order is the id order.
    let mut crashes: BTreeMap<u32, (Entity, CrashCause)> = BTreeMap::new();
    let mut motion = FleetMotion::since(clock.tick);
    let q = physics.obstacles();
    for (entity, uav, mut pose, prev, clearance, separation, status) in &mut uavs {
        if *status != FlightStatus::Flying {
            continue;
        }
        // Every point of the step is within the farther end's distance of where the bound was
        // taken; a bound clearing the body there proves the sweep touches nothing.
        let (a, b) = (prev.0.position, pose.position);
        let far_end = if clearance.at.distance(a) > clearance.at.distance(b) { a } else { b };
        if !bounds.contains(pose.position) {
            crashes.entry(uav.id).or_insert((entity, CrashCause::OutOfBounds));
        } else if !clearance.clears(far_end, uav.radius)
            && let Some((obstacle_id, t)) = q.swept_disc_hit(a, b, uav.radius)
        {
            // The crash happened part-way through the step: the UAV stops where it touched.
            pose.position = prev.0.position.lerp(pose.position, t);
            crashes.entry(uav.id).or_insert((entity, CrashCause::Obstacle { obstacle_id }));
        }
        motion.observe(pose.position, separation);
    }
    if bounds.uav_collisions && motion.flying > 1 {
        let CollisionScratch { bodies, touching, grid, pairs, contacts } = &mut *scratch;
        bodies.clear();
        touching.clear();
        for (entity, uav, pose, _, _, separation, status) in &uavs {
            if *status == FlightStatus::Flying && !motion.clears(pose.position, separation) {
                bodies.push(Body { id: uav.id, position: pose.position, radius: uav.radius });
                touching.push(entity);
            }
        }
        grid.rebuild(bodies);
        grid.pairs_closer_than(0.0, pairs);
        contacts.clear();
        contacts.extend(
            pairs.iter().flat_map(|&(i, j)| [(bodies[i].id, bodies[j].id, i), (bodies[j].id, bodies[i].id, j)]),
        );
        contacts.sort_unstable();
        for &(uav_id, other_id, i) in contacts.iter() {
            crashes.entry(uav_id).or_insert((touching[i], CrashCause::Uav { other_id }));
        }
    }
    for (&uav_id, &(entity, cause)) in &crashes {
        if let Ok((.., mut status)) = uavs.get_mut(entity) {
            *status = FlightStatus::Crashed;
            log.push(clock.tick, uav_id, EventKind::Crash { cause });
        }
    }
}

/// What the collide phase needs of the flying fleet's motion to trust separation bounds: a
/// contact needs both UAVs of the pair, so a UAV whose bound proves it clear of every other
/// drops out of the contact search, and the pairs among the rest are all the contacts there
/// are. The bounds prove anything only when every one was measured at the end of the last
/// tick; then each other UAV moved at most `farthest` since, so UAV i's separation is at
/// least its bound less its own move less `farthest`.
#[derive(Debug, Clone, Copy)]
struct FleetMotion {
    last_tick: Option<u64>,
    fresh: bool,
    farthest: f64,
    flying: usize,
}

impl FleetMotion {
    fn since(tick: u64) -> Self {
        Self { last_tick: tick.checked_sub(1), fresh: true, farthest: 0.0, flying: 0 }
    }

    /// A flying UAV, now at `p` (after its obstacle sweep).
    fn observe(&mut self, p: DVec2, bound: &SeparationBound) {
        self.flying += 1;
        self.fresh &= self.last_tick == Some(bound.tick);
        let moved = p.distance(bound.at);
        self.farthest = if moved.is_nan() { f64::INFINITY } else { self.farthest.max(moved) };
    }

    /// Whether the UAV now at `p` is proven clear of every other (never before every flying
    /// UAV has been observed).
    fn clears(&self, p: DVec2, bound: &SeparationBound) -> bool {
        self.fresh && bound.clears(p, self.farthest)
    }
}

/// `detect_collisions`' buffers, kept between ticks.
#[derive(Default)]
pub struct CollisionScratch {
    bodies: Vec<Body>,
    /// The entity of each of `bodies`.
    touching: Vec<Entity>,
    grid: FleetGrid,
    pairs: Vec<(usize, usize)>,
    /// (UAV id, other id, index in `bodies`)
    contacts: Vec<(u32, u32, usize)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> UavPose {
        UavPose { position: DVec2::new(x, y), heading_rad: 0.0 }
    }

    /// Runs the collide phase once over UAVs given as (id, radius, previous pose, pose).
    fn collide(obstacles: &[ObstacleShape], fleet: &[(u32, f64, UavPose, UavPose)], uav_collisions: bool) -> World {
        use bevy_ecs::system::RunSystemOnce;
        use sortie_engine::components::PreviousPose;
        let mut world = World::new();
        world.insert_resource(SimClock { tick: 3, dt_ns: 100_000_000 });
        world.insert_resource(WorldBounds {
            min: DVec2::splat(-100.0),
            max: DVec2::splat(100.0),
            length_unit: "m".into(),
            uav_collisions,
        });
        world.insert_resource(PhysicsWorld::new(obstacles));
        world.insert_resource(EventLog::default());
        for &(id, radius, prev, pose) in fleet {
            world.spawn((
                Uav { id, radius },
                pose,
                PreviousPose(prev),
                ClearanceBound::default(),
                SeparationBound::default(),
                FlightStatus::Flying,
            ));
        }
        world.run_system_once(detect_collisions).unwrap();
        world
    }

    fn outcome(world: &mut World) -> Vec<(u32, FlightStatus, DVec2)> {
        let mut v: Vec<_> = world
            .query::<(&Uav, &FlightStatus, &UavPose)>()
            .iter(world)
            .map(|(u, s, p)| (u.id, *s, p.position))
            .collect();
        v.sort_by_key(|x| x.0);
        v
    }

    /// A UAV whose step crosses a thin wall crashes where it first touched it, however far
    /// past the wall the step ends (no tunnelling).
    #[test]
    fn uav_flying_into_obstacle_crashes_where_it_touched() {
        let wall =
            ObstacleShape::Rect { center: DVec2::new(10.0, 0.0), half_extents: DVec2::new(0.1, 5.0), angle: 0.0 };
        let mut w = collide(std::slice::from_ref(&wall), &[(7, 0.5, at(0.0, 0.0), at(5.0, 0.0))], true);
        assert_eq!(outcome(&mut w), vec![(7, FlightStatus::Flying, DVec2::new(5.0, 0.0))], "clear of the wall");
        let mut w = collide(&[wall], &[(7, 0.5, at(5.0, 0.0), at(30.0, 0.0))], true);
        let (_, status, p) = outcome(&mut w)[0];
        assert_eq!(status, FlightStatus::Crashed);
        assert!((p.x - 9.4).abs() < 1e-9 && p.y == 0.0, "stopped at the wall's face: {p}");
        let log = w.resource::<EventLog>();
        assert!(format!("{:?}", log).contains("Obstacle { obstacle_id: 0 }"), "{log:?}");
    }

    /// Touching (centres closer than the radii) crashes both, only with UAV collisions on;
    /// exactly the sum of the radii apart is no contact.
    #[test]
    fn uavs_touching_each_other_both_crash_only_when_enabled() {
        for enabled in [true, false] {
            let fleet = [
                (1, 1.0, at(0.0, 0.0), at(0.0, 0.0)),
                (2, 1.0, at(10.0, 0.0), at(1.5, 0.0)),
                (3, 1.0, at(20.0, 0.0), at(20.0, 0.0)),
                (4, 1.0, at(22.0, 0.0), at(22.0, 0.0)),
            ];
            let mut w = collide(&[], &fleet, enabled);
            let crashed: Vec<u32> =
                outcome(&mut w).into_iter().filter(|o| o.1 == FlightStatus::Crashed).map(|o| o.0).collect();
            assert_eq!(crashed, if enabled { vec![1, 2] } else { vec![] }, "uav_collisions = {enabled}");
        }
    }

    /// The collide phase trusts a UAV's separation bound only when every bound is from the
    /// last tick, and drops only UAVs it keeps clear of everyone.
    #[test]
    fn only_uavs_a_fresh_bound_clears_skip_the_contact_search() {
        let bound = |tick, x: f64, distance| SeparationBound { tick, at: DVec2::new(x, 0.0), distance };
        // 1 and 2 were 1.5 m apart (surfaces) and moved 1 m each towards each other (now
        // touching); 3 is at least 50 m clear and moved 1 m.
        let fleet = [(1.0, bound(6, 0.0, 1.5)), (2.5, bound(6, 3.5, 1.5)), (101.0, bound(6, 100.0, 50.0))];
        let uncertain = |fleet: &[(f64, SeparationBound)], tick| {
            let mut motion = FleetMotion::since(tick);
            let at = |x: f64| if x.is_nan() { DVec2::NAN } else { DVec2::new(x, 0.0) };
            fleet.iter().for_each(|(x, b)| motion.observe(at(*x), b));
            (1..).zip(fleet).filter(|(_, (x, b))| !motion.clears(at(*x), b)).map(|(id, _)| id).collect::<Vec<u32>>()
        };
        assert_eq!(uncertain(&fleet, 7), vec![1, 2], "3's bound keeps it clear: 50 − 1 − 1 > 0");
        assert_eq!(uncertain(&fleet, 8), vec![1, 2, 3], "bounds from two ticks ago prove nothing");
        assert_eq!(uncertain(&fleet, 0), vec![1, 2, 3], "tick 0 has no last tick");
        let mut stale = fleet;
        stale[0].1.tick = 5;
        assert_eq!(uncertain(&stale, 7), vec![1, 2, 3], "one stale bound: nobody is trusted");
        let mut lost = fleet;
        lost[1].0 = f64::NAN;
        assert_eq!(uncertain(&lost, 7), vec![1, 2, 3], "a NaN move is unbounded");
    }

    /// Several ticks of collide + measure: UAVs closing head-on crash on the tick their
    /// centres first come within the radii, with every bound fresh from the tick before; a
    /// far UAV flies on.
    #[test]
    fn closing_uavs_crash_on_the_first_touching_tick_through_fresh_bounds() {
        use crate::measure::measure_separation;
        use sortie_engine::components::PreviousPose;
        use sortie_engine::metrics::FlightMetrics;
        let mut world = World::new();
        world.insert_resource(WorldBounds {
            min: DVec2::splat(-1000.0),
            max: DVec2::splat(1000.0),
            length_unit: "m".into(),
            uav_collisions: true,
        });
        world.insert_resource(PhysicsWorld::new(&[]));
        world.insert_resource(EventLog::default());
        // (id, x at tick 0, velocity per tick)
        let fleet = [(1, -30.0, 1.5), (2, 30.0, -1.5), (3, 0.0, 0.0), (4, 300.0, 2.0)];
        let start = |x: f64| if x == 0.0 { at(0.0, 500.0) } else { at(x, 0.0) };
        for &(id, x, _) in &fleet {
            world.spawn((
                Uav { id, radius: 1.0 },
                start(x),
                PreviousPose(start(x)),
                ClearanceBound::default(),
                SeparationBound::default(),
                FlightStatus::Flying,
                FlightMetrics::default(),
            ));
        }
        let mut schedule = Schedule::default();
        schedule.add_systems((detect_collisions, measure_separation).chain());
        // 1 and 2 close 3 m a tick from 60 m: centres under 2 m apart first after tick 20
        // (60 − 3·20 = 0 → touching by tick 20 at the latest; 60 − 3·19 = 3 is still clear).
        let mut crashed_at = None;
        for tick in 0..30u64 {
            world.insert_resource(SimClock { tick, dt_ns: 100_000_000 });
            let mut q = world.query::<(&Uav, &FlightStatus, &mut UavPose, &mut PreviousPose)>();
            for (u, status, mut pose, mut prev) in q.iter_mut(&mut world) {
                prev.0 = *pose;
                let v = fleet.iter().find(|f| f.0 == u.id).unwrap().2;
                if *status == FlightStatus::Flying {
                    pose.position.x += v;
                }
            }
            schedule.run(&mut world);
            let crashed =
                outcome(&mut world).iter().filter(|o| o.1 == FlightStatus::Crashed).map(|o| o.0).collect::<Vec<_>>();
            if !crashed.is_empty() && crashed_at.is_none() {
                crashed_at = Some((tick, crashed));
            }
        }
        // At tick t (after t + 1 moves) the gap is 60 − 3(t + 1): below 2 first at t = 19.
        assert_eq!(crashed_at, Some((19, vec![1, 2])));
    }

    /// Nearby-obstacle lists give the BVH searches' answers bit for bit (the clearance, and a
    /// range disc's detections) along a path
    /// that weaves between circles and boxes, speeds up and slows down, and passes through
    /// an obstacle (inside, the search decides).
    #[test]
    fn nearby_obstacles_give_the_searched_distance_bit_for_bit() {
        let mut obstacles = Vec::new();
        for i in 0..40 {
            let c = DVec2::new(f64::from(i % 8) * 60.0, f64::from(i / 8) * 60.0 + f64::from(i % 3) * 7.0);
            obstacles.push(if i % 2 == 0 {
                ObstacleShape::Circle { center: c, radius: 8.0 + f64::from(i % 5) }
            } else {
                ObstacleShape::Rect { center: c, half_extents: DVec2::new(9.0, 4.0), angle: 0.3 * f64::from(i) }
            });
        }
        let world = PhysicsWorld::new(&obstacles);
        let q = world.obstacles();
        let (mut nearby, mut disc) = (NearbyObstacles::default(), NearbyObstacles::default());
        let mut p = DVec2::new(-20.0, -15.0);
        let (mut searched, mut inside, mut seen) = (0, 0, 0);
        for k in 0..2000 {
            let step = 0.2 + f64::from(k % 13) * 0.4;
            let heading = 0.4 + 0.0015 * f64::from(k);
            p += DVec2::new(libm::cos(heading), libm::sin(heading)) * step;
            let (_, want, _) = q.nearest(p, f64::MAX).unwrap();
            let was_valid = nearby.listed().is_some() && p.distance(nearby.at) <= nearby.skin;
            let got = q.nearest_distance_tracked(p, step, &mut nearby).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "step {k} at {p}");
            searched += usize::from(!was_valid);
            // The range disc: the same obstacles with the same figures, sorted by id.
            let mut within = Vec::new();
            q.each_within_tracked(p, 35.0, step, &mut disc, |id, d, c| within.push((id, d.to_bits(), c.x.to_bits())));
            within.sort_by_key(|w| w.0);
            let listed: Vec<_> =
                q.within(p, 35.0).into_iter().map(|(id, d, c)| (id, d.to_bits(), c.x.to_bits())).collect();
            assert_eq!(within, listed, "range disc, step {k} at {p}");
            seen += listed.len();
            inside += usize::from(want < 0.0);
        }
        assert!(inside > 0 && seen > 200, "the path never entered an obstacle or saw few: {seen}");
        assert!(disc.listed().is_some(), "the disc's list was never kept");
        assert!(searched < 2000 / 3, "the list served too few ticks: {searched} searches");
    }

    /// Over 32 obstacles within a disc's reach: the skin is marked crowded, the BVH answers
    /// there (the same detections), and no listing is tried again until the UAV leaves it.
    #[test]
    fn a_crowded_disc_asks_the_bvh_without_listing_every_tick() {
        let obstacles: Vec<_> = (0..100)
            .map(|i| ObstacleShape::Circle {
                center: DVec2::new(f64::from(i % 10) * 6.0, f64::from(i / 10) * 6.0),
                radius: 1.0,
            })
            .collect();
        let world = PhysicsWorld::new(&obstacles);
        let q = world.obstacles();
        let mut disc = NearbyObstacles::default();
        let mut p = DVec2::new(-40.0, 27.0);
        let mut crowded_at = None;
        for k in 0..60 {
            p.x += 1.0;
            let mut got = Vec::new();
            q.each_within_tracked(p, 40.0, 1.0, &mut disc, |id, d, c| got.push((id, d.to_bits(), c.x.to_bits())));
            got.sort_by_key(|g| g.0);
            let want: Vec<_> =
                q.within(p, 40.0).into_iter().map(|(id, d, c)| (id, d.to_bits(), c.x.to_bits())).collect();
            assert_eq!(got, want, "step {k}");
            if disc.state == ListState::Crowded {
                // Marked where it was refreshed; it stays put while the UAV is in the skin.
                let at = *crowded_at.get_or_insert(disc.at);
                if p.distance(at) <= disc.skin * 0.99 {
                    assert_eq!(disc.at, at, "re-listed inside a crowded skin at step {k}");
                } else {
                    crowded_at = Some(disc.at);
                }
            }
        }
        assert!(crowded_at.is_some(), "the field never crowded the disc");
    }

    #[test]
    fn queries_see_obstacles() {
        let disc = ObstacleShape::Circle { center: DVec2::new(20.0, 0.0), radius: 5.0 };
        let w = PhysicsWorld::new(&[disc]);
        let q = w.obstacles();
        let (id, d) = q.cast_ray(DVec2::ZERO, DVec2::X, 100.0).expect("ray hits the disc");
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
