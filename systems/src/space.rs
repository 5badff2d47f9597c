//! The free space over the world: [`InflatedObstacles`], the one implementation of
//! `sortie_algorithms::space`'s [`FreeSpace`] and [`Clearance`] (re-exported here), wraps
//! the physics world's static obstacle queries. Planner cores take `&impl FreeSpace`.

use glam::DVec2;
pub use sortie_algorithms::space::{Clearance, FreeSpace};

use crate::physics::ObstacleQuery;

/// The world's obstacles inflated by `margin` (e.g. safety distance + body radius), inside
/// `lo`–`hi` (the bounds shrunk by the body radius).
pub struct InflatedObstacles<'a> {
    pub obstacles: ObstacleQuery<'a>,
    pub margin: f64,
    pub lo: DVec2,
    pub hi: DVec2,
}

impl InflatedObstacles<'_> {
    /// Whether `p` is at least `extra` inside the bounds.
    fn inside(&self, p: DVec2, extra: f64) -> bool {
        p.x >= self.lo.x + extra && p.y >= self.lo.y + extra && p.x <= self.hi.x - extra && p.y <= self.hi.y - extra
    }
}

impl FreeSpace for InflatedObstacles<'_> {
    fn segment_free(&self, a: DVec2, b: DVec2) -> bool {
        self.segment_clear(a, b, 0.0)
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }
}

impl Clearance for InflatedObstacles<'_> {
    fn clearance(&self, p: DVec2) -> f64 {
        self.obstacles.nearest(p, f64::MAX).map_or(f64::INFINITY, |(_, d, _)| d)
    }
    fn segment_clear(&self, a: DVec2, b: DVec2, extra: f64) -> bool {
        // `extra` (an arc chord's sagitta) widens the check on both sides: the arc may bulge
        // past its chord's ends toward the bounds as toward an obstacle.
        self.inside(a, extra) && self.inside(b, extra) && self.obstacles.segment_clear(a, b, self.margin + extra)
    }
}
