//! Free-space and clearance queries shared by the planners: RRT's segment checks, the PSO
//! fitness's margins (paper 000), and next MPC's obstacle constraints and CACHHO's penalties.
//! The traits are plain (planner cores take `&impl FreeSpace`); the one implementation over
//! the world, `InflatedObstacles`, is the systems' (it wraps the physics world's queries).

use glam::DVec2;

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
    /// `true` only if every segment with both ends within `reach` of `centre` is
    /// [`segment_clear`](Clearance::segment_clear) with `extra`: one test for all the chords
    /// of an arc. `false` says nothing (the default: test the segments).
    fn disc_clear(&self, _centre: DVec2, _reach: f64, _extra: f64) -> bool {
        false
    }
}
