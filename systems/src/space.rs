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
    fn inside(&self, p: DVec2) -> bool {
        p.x >= self.lo.x && p.y >= self.lo.y && p.x <= self.hi.x && p.y <= self.hi.y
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
        self.inside(a) && self.inside(b) && self.obstacles.segment_clear(a, b, self.margin + extra)
    }
}
