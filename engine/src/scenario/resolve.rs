//! Turning a scenario's obstacle description into world geometry, including the circles
//! that `random_obstacles` places from the seed.

use glam::DVec2;

use super::model::Scenario;
use crate::geometry::ObstacleShape;
use crate::rng::RandomStream;

/// Random placement ran out of attempts.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error(
    "could place only {placed} of {count} random obstacles ({attempts} attempts each): the world is too crowded for the radius and clearance asked"
)]
pub struct PlacementError {
    pub placed: u32,
    pub count: u32,
    pub attempts: u32,
}

/// Hand-placed obstacles first, in file order, then the random circles in draw order.
///
/// Random circles: radius uniform in the range; centre uniform in the bounds shrunk by the
/// radius, except for the first `on_line`, whose centre is on the first UAV's start–goal
/// segment at a uniform fraction [0.15, 0.85] of the way, moved sideways by a uniform ±half
/// the radius (so the segment crosses the circle). A candidate is rejected when it comes
/// within `clearance` of a UAV start or goal (plus the UAV's body radius) or of an obstacle
/// already placed, or leaves the bounds.
pub fn resolve_obstacles<P>(s: &Scenario<P>, seed: u64) -> Result<Vec<ObstacleShape>, PlacementError> {
    let mut out: Vec<ObstacleShape> = s.obstacles.iter().map(ObstacleShape::from_spec).collect();
    let Some(r) = &s.random_obstacles else {
        return Ok(out);
    };
    let mut rng = RandomStream::new(seed, "obstacles/random");
    let keep_clear: Vec<(DVec2, f64)> = s
        .uavs
        .iter()
        .flat_map(|u| [(DVec2::new(u.start.x, u.start.y), u.radius), (DVec2::new(u.goal.x, u.goal.y), u.radius)])
        .collect();
    let (lo, hi) = (DVec2::new(s.world.min.0, s.world.min.1), DVec2::new(s.world.max.0, s.world.max.1));
    let line = s.uavs.first().map(|u| (DVec2::new(u.start.x, u.start.y), DVec2::new(u.goal.x, u.goal.y)));
    for placed in 0..r.count {
        let mut ok = false;
        for _ in 0..r.attempts_per_obstacle {
            let radius = rng.uniform(r.radius.0, r.radius.1);
            let center = match line {
                Some((a, b)) if placed < r.on_line => {
                    let along = a.lerp(b, rng.uniform(0.15, 0.85));
                    let side = (b - a).perp().normalize_or_zero();
                    along + side * rng.uniform(-0.5 * radius, 0.5 * radius)
                }
                _ => DVec2::new(rng.uniform(lo.x + radius, hi.x - radius), rng.uniform(lo.y + radius, hi.y - radius)),
            };
            let inside = center.cmpge(lo + radius).all() && center.cmple(hi - radius).all();
            let candidate = ObstacleShape::Circle { center, radius };
            let clear_of_uavs =
                inside && keep_clear.iter().all(|(p, body)| candidate.signed_distance(*p) >= r.clearance + body);
            let clear_of_obstacles = out.iter().all(|o| o.signed_distance(center) >= radius + r.clearance);
            if clear_of_uavs && clear_of_obstacles {
                out.push(candidate);
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(PlacementError { placed, count: r.count, attempts: r.attempts_per_obstacle });
        }
    }
    Ok(out)
}
