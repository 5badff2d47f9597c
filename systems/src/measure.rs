//! The measure phase: metrics every run reports, arrivals, and the end condition.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::events::{EventKind, EventLog};
use sortie_engine::metrics::FlightMetrics;
use sortie_engine::scenario::EndCondition;

use crate::kinematics::wrap_angle;
use crate::physics::PhysicsWorld;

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
    mut q: Query<(&Uav, &Pose, &PreviousPose, &Goal, &mut FlightStatus, &mut FlightMetrics)>,
) {
    let obstacles = physics.obstacles();
    for (uav, pose, prev, goal, mut status, mut m) in &mut q {
        m.path_length += (pose.position - prev.0.position).length();
        if *status == FlightStatus::Crashed {
            m.crashes = m.crashes.max(1);
        }
        if (pose.position != prev.0.position || clock.tick == 0)
            && let Some((_, d, _)) = obstacles.nearest(pose.position, f64::MAX)
        {
            m.min_clearance = m.min_clearance.min(d - uav.radius);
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

/// Least separation (centre distance minus both radii) between UAVs not yet arrived, by sort
/// and sweep along x.
pub fn measure_separation(mut q: Query<(&Uav, &Pose, &FlightStatus, &mut FlightMetrics)>) {
    let mut fleet: Vec<(u32, DVec2, f64)> = q
        .iter()
        .filter(|(_, _, s, _)| **s != FlightStatus::Arrived)
        .map(|(u, p, _, _)| (u.id, p.position, u.radius))
        .collect();
    if fleet.len() < 2 {
        return;
    }
    fleet.sort_by(|a, b| a.1.x.total_cmp(&b.1.x).then(a.0.cmp(&b.0)));
    let best = nearest_separations(&fleet);
    let mut by_id: Vec<(u32, f64)> = fleet.iter().zip(&best).map(|(f, b)| (f.0, *b)).collect();
    by_id.sort_by_key(|(id, _)| *id);
    for (uav, _, _, mut m) in &mut q {
        if let Ok(i) = by_id.binary_search_by_key(&uav.id, |(id, _)| *id) {
            m.min_separation = m.min_separation.min(by_id[i].1);
        }
    }
}

/// For UAVs sorted by x: each one's least separation to any other. Each UAV sweeps left and
/// right and stops once |Δx| − r_i − r_max can no longer beat its best, so the work is about
/// n·√n for a spread-out fleet instead of n².
pub fn nearest_separations(sorted: &[(u32, DVec2, f64)]) -> Vec<f64> {
    let max_r = sorted.iter().map(|f| f.2).fold(0.0, f64::max);
    let mut best = vec![f64::INFINITY; sorted.len()];
    for (i, &(_, pi, ri)) in sorted.iter().enumerate() {
        let mut b = f64::INFINITY;
        for &(_, pj, rj) in &sorted[i + 1..] {
            if (pj.x - pi.x) - ri - max_r > b {
                break;
            }
            b = b.min(pi.distance(pj) - ri - rj);
        }
        for &(_, pj, rj) in sorted[..i].iter().rev() {
            if (pi.x - pj.x) - ri - max_r > b {
                break;
            }
            b = b.min(pi.distance(pj) - ri - rj);
        }
        best[i] = b;
    }
    best
}

/// Sets `RunState::finished` once the end condition holds.
pub fn check_end_condition(clock: Res<SimClock>, mut state: ResMut<RunState>, q: Query<&FlightStatus>) {
    let all_done = q.iter().all(|s| *s != FlightStatus::Flying);
    let any_crash = q.iter().any(|s| *s == FlightStatus::Crashed);
    state.finished = clock.tick + 1 >= state.end.max_ticks
        || (state.end.when_all_done && all_done)
        || (state.end.on_first_crash && any_crash);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_separation_equals_brute_force() {
        let mut rng = sortie_engine::rng::RandomStream::new(3, "test/separation");
        let mut pts: Vec<(u32, DVec2, f64)> = (0..300)
            .map(|i| (i, DVec2::new(rng.uniform(0.0, 1000.0), rng.uniform(0.0, 1000.0)), rng.uniform(0.5, 3.0)))
            .collect();
        pts.sort_by(|a, b| a.1.x.total_cmp(&b.1.x));
        let fast = nearest_separations(&pts);
        for (i, a) in pts.iter().enumerate() {
            let brute = pts
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, b)| a.1.distance(b.1) - a.2 - b.2)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(fast[i], brute, "UAV {}", a.0);
        }
    }
}
