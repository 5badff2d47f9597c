//! The measure phase: metrics every run reports, arrivals, and the end condition.

use bevy_ecs::prelude::*;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::FlightMetrics;
use sortie_engine::scenario::EndCondition;

use crate::kinematics::wrap_angle;
use crate::neighbours::{Body, NearestSeparations};
use crate::physics::{NearbyObstacles, ObstacleQuery, PhysicsWorld};
use glam::DVec2;

/// Whether the run has met its end condition.
#[derive(Resource, Debug, Clone)]
pub struct RunState {
    pub end: EndCondition,
    pub finished: bool,
}

/// Path length, clearance, smoothness, arrival and crash count of every UAV.
pub fn measure_flight(
    clock: Res<SimClock>,
    physics: Res<PhysicsWorld>,
    mut log: ResMut<EventLog>,
    mut q: Query<(
        &Uav,
        &Pose,
        &PreviousPose,
        &Goal,
        &mut FlightStatus,
        &mut FlightMetrics,
        &mut ClearanceBound,
        &mut NearbyObstacles,
    )>,
) {
    let obstacles = physics.obstacles();
    for (uav, pose, prev, goal, mut status, mut m, mut bound, mut nearby) in &mut q {
        let step = (pose.position - prev.0.position).length();
        m.path_length += step;
        if *status == FlightStatus::Crashed {
            m.crashes = m.crashes.max(1);
        }
        if step > 0.0 || clock.tick == 0 {
            let at = Footing { p: pose.position, radius: uav.radius, step };
            observe_clearance(&mut m, &mut bound, &mut nearby, &obstacles, at);
        }
        if *status != FlightStatus::Flying {
            continue;
        }
        m.observe_flown_turn_rate(wrap_angle(pose.heading_rad - prev.0.heading_rad) / clock.dt_s());
        if pose.position.distance(goal.position) <= goal.tolerance {
            *status = FlightStatus::Arrived;
            m.arrival_time_s = Some(clock.next_ns() as f64 * 1e-9);
            log.push(clock.tick, uav.id, EventKind::Arrived);
        }
    }
}

/// Where a UAV stands for its clearance: position, radius and its latest move.
struct Footing {
    p: DVec2,
    radius: f64,
    step: f64,
}

/// Lowers the least clearance when the nearest obstacle surface is nearer than ever. The
/// search is skipped while the UAV's clearance bound proves no surface is nearer than the
/// least clearance so far, and is the least over its nearby obstacles while those still
/// hold the nearest, so the result is the same as searching every tick.
fn observe_clearance(
    m: &mut FlightMetrics,
    bound: &mut ClearanceBound,
    nearby: &mut NearbyObstacles,
    obstacles: &ObstacleQuery,
    Footing { p, radius, step }: Footing,
) {
    if bound.clears(p, m.min_clearance + radius) {
        return;
    }
    match obstacles.nearest_distance_tracked(p, step, nearby) {
        Some(d) => {
            *bound = ClearanceBound { at: p, distance: d };
            m.min_clearance = m.min_clearance.min(d - radius);
        }
        None => *bound = ClearanceBound { at: p, distance: f64::INFINITY },
    }
}

/// Least separation (centre distance minus both radii) between UAVs not yet arrived: each
/// UAV's exact nearest neighbour (neighbour lists over the fleet grid, O(N) a tick for a
/// spread-out fleet), kept as the UAV's `SeparationBound` for the next collide phase.
pub fn measure_separation(
    clock: Res<SimClock>,
    mut scratch: Local<SeparationScratch>,
    mut q: Query<(&Uav, &Pose, &FlightStatus, &mut FlightMetrics, &mut SeparationBound)>,
) {
    let SeparationScratch { bodies, nearest, best } = &mut *scratch;
    bodies.clear();
    bodies.extend(q.iter().filter(|(_, _, s, ..)| **s != FlightStatus::Arrived).map(|(u, p, ..)| Body {
        id: u.id,
        position: p.position,
        radius: u.radius,
    }));
    if bodies.len() < 2 {
        return;
    }
    // In query order, not sorted by id: each UAV's nearest separation is an exact minimum,
    // the same whatever order the lists hold the fleet in, and the loop below walks the
    // query in the order the bodies were collected (no structural change in between).
    nearest.update(bodies, best);
    let in_air = q.iter_mut().filter(|(_, _, s, ..)| **s != FlightStatus::Arrived);
    for ((_, pose, _, mut m, mut bound), nearest) in in_air.zip(best.iter()) {
        m.min_separation = m.min_separation.min(*nearest);
        *bound = SeparationBound { tick: clock.tick, at: pose.position, distance: *nearest };
    }
}

/// `measure_separation`'s buffers, kept between ticks.
#[derive(Default)]
pub struct SeparationScratch {
    bodies: Vec<Body>,
    nearest: NearestSeparations,
    best: Vec<f64>,
}

/// Sets `RunState::finished` once the end condition holds.
pub fn check_end_condition(clock: Res<SimClock>, mut state: ResMut<RunState>, q: Query<&FlightStatus>) {
    let all_done = q.iter().all(|s| *s != FlightStatus::Flying);
    let any_crash = q.iter().any(|s| *s == FlightStatus::Crashed);
    state.finished = clock.tick + 1 >= state.end.max_ticks
        || (state.end.when_all_done && all_done)
        || (state.end.on_first_crash && any_crash);
}
