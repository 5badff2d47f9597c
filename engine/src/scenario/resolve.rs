//! Turning a scenario's obstacle description into world geometry, including the circles
//! that `random_obstacles` places from the seed.

use glam::DVec2;

use super::model::Scenario;
use crate::geometry::ObstacleShape;
use crate::rng::RandomStream;

/// Placement ran out of attempts.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum PlacementError {
    #[error(
        "could place only {placed} of {count} random obstacles ({attempts} attempts each): the world is too crowded for the radius and clearance asked"
    )]
    Random { placed: u32, count: u32, attempts: u32 },
    #[error(
        "obstacles[{index}] covers a UAV's start or goal in each of {attempts} jittered draws: lower obstacle_jitter or move the obstacle"
    )]
    Jitter { index: usize, attempts: u32 },
}

impl PlacementError {
    /// The scenario field the failure is about.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Random { .. } => "random_obstacles",
            Self::Jitter { .. } => "obstacle_jitter",
        }
    }
}

/// Every UAV's start and goal with its body radius: the points obstacles must keep clear of.
fn uav_ends<P>(s: &Scenario<P>) -> Vec<(DVec2, f64)> {
    s.uavs
        .iter()
        .flat_map(|u| [(DVec2::new(u.start.x, u.start.y), u.radius), (DVec2::new(u.goal.x, u.goal.y), u.radius)])
        .collect()
}

/// Draws per obstacle before a jitter is declared impossible.
pub const JITTER_ATTEMPTS: u32 = 100;

/// The hand-placed obstacles moved by `obstacle_jitter` (see [`super::model::ObstacleJitter`]).
fn jittered<P>(s: &Scenario<P>, seed: u64, shapes: Vec<ObstacleShape>) -> Result<Vec<ObstacleShape>, PlacementError> {
    let Some(j) = &s.obstacle_jitter else { return Ok(shapes) };
    if j.position == 0.0 && j.radius == 0.0 {
        return Ok(shapes);
    }
    let mut rng = RandomStream::new(seed, "obstacles/jitter");
    let ends = uav_ends(s);
    shapes
        .into_iter()
        .enumerate()
        .map(|(index, shape)| {
            for _ in 0..JITTER_ATTEMPTS {
                let offset = DVec2::new(rng.uniform(-j.position, j.position), rng.uniform(-j.position, j.position));
                let scale = 1.0 + rng.uniform(-j.radius, j.radius);
                let moved = match &shape {
                    ObstacleShape::Circle { center, radius } => {
                        ObstacleShape::Circle { center: *center + offset, radius: radius * scale }
                    }
                    ObstacleShape::Rect { center, half_extents, angle } => {
                        ObstacleShape::Rect { center: *center + offset, half_extents: *half_extents, angle: *angle }
                    }
                    ObstacleShape::Polygon { points } => {
                        ObstacleShape::Polygon { points: points.iter().map(|p| *p + offset).collect() }
                    }
                };
                if ends.iter().all(|(p, body)| moved.signed_distance(*p) >= *body) {
                    return Ok(moved);
                }
            }
            Err(PlacementError::Jitter { index, attempts: JITTER_ATTEMPTS })
        })
        .collect()
}

/// Hand-placed obstacles first, in file order (moved by `obstacle_jitter` when set), then the
/// random circles in draw order.
///
/// Random circles: radius uniform in the range; centre uniform in the bounds shrunk by the
/// radius, except for the first `on_line`, whose centre is on the first UAV's start–goal
/// segment at a uniform fraction [0.15, 0.85] of the way, moved sideways by a uniform ±half
/// the radius (so the segment crosses the circle). A candidate is rejected when it comes
/// within `clearance` of a UAV start or goal (plus the UAV's body radius) or of an obstacle
/// already placed, or leaves the bounds.
pub fn resolve_obstacles<P>(s: &Scenario<P>, seed: u64) -> Result<Vec<ObstacleShape>, PlacementError> {
    let mut out = jittered(s, seed, s.obstacles.iter().map(ObstacleShape::from_spec).collect())?;
    let Some(r) = &s.random_obstacles else {
        return Ok(out);
    };
    let mut rng = RandomStream::new(seed, "obstacles/random");
    let keep_clear = uav_ends(s);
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
            return Err(PlacementError::Random { placed, count: r.count, attempts: r.attempts_per_obstacle });
        }
    }
    Ok(out)
}
