//! Free-space and clearance queries shared by the planners: RRT's segment checks, the PSO
//! fitness's margins (paper 000), and next MPC's obstacle constraints and CACHHO's penalties.
//! The traits are plain (planner cores take `&impl FreeSpace`, no bevy); the one
//! implementation over the world, [`InflatedObstacles`], wraps the physics world's static
//! obstacle queries.

use glam::DVec2;

use crate::physics::ObstacleQuery;

/// The free space a planner searches: obstacles inflated by a margin, inside the bounds.
pub trait FreeSpace {
    /// Whether the straight segment `a`→`b` keeps the margin from every obstacle and stays
    /// inside the bounds.
    fn segment_free(&self, a: DVec2, b: DVec2) -> bool;
    /// The rectangle a point may lie in.
    fn bounds(&self) -> (DVec2, DVec2);
}

/// Distances to obstacles, for costs and constraints beyond a yes/no segment test.
pub trait Clearance {
    /// Distance from `p` to the nearest obstacle surface (negative inside).
    fn clearance(&self, p: DVec2) -> f64;
    /// Whether `a`→`b` keeps the free-space margin plus `extra` from obstacles and bounds.
    fn segment_clear(&self, a: DVec2, b: DVec2, extra: f64) -> bool;
}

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
