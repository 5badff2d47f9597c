//! Plane geometry shared by the algorithms: [`Disc`], the one disc type (a circular
//! obstacle, a fitted circle, a region to keep out of), what an obstacle outline must offer
//! to become a region ([`Outline`]), and polygon helpers.

use glam::DVec2;

/// A disc: centre and radius, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    pub center: DVec2,
    pub radius: f64,
}

impl Disc {
    pub const fn new(center: DVec2, radius: f64) -> Self {
        Self { center, radius }
    }

    /// The same centre, the radius grown by `margin` (shrunk when negative).
    pub fn grown(self, margin: f64) -> Self {
        Self { center: self.center, radius: self.radius + margin }
    }
}

/// An obstacle outline the algorithms can turn into a region: a disc, or a convex polygon
/// (the engine's `ObstacleShape` implements it).
pub trait Outline {
    /// The disc, when the shape is one.
    fn as_disc(&self) -> Option<Disc>;
    /// The boundary as a closed polyline, either orientation; a circle as `segments` points.
    fn outline(&self, segments: usize) -> Vec<DVec2>;
}

impl Outline for Disc {
    fn as_disc(&self) -> Option<Disc> {
        Some(*self)
    }

    fn outline(&self, segments: usize) -> Vec<DVec2> {
        (0..segments)
            .map(|i| {
                let a = core::f64::consts::TAU * i as f64 / segments as f64;
                self.center + DVec2::new(libm::cos(a), libm::sin(a)) * self.radius
            })
            .collect()
    }
}

/// Signed area of a closed polygon: positive when counter-clockwise.
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n).map(|i| points[i].perp_dot(points[(i + 1) % n])).sum::<f64>() * 0.5
}

/// Whether the polygon is strictly convex (every turn has the same sign, none collinear).
pub fn is_convex(points: &[DVec2]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0_f64;
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b - a).perp_dot(c - b);
        if cross == 0.0 || (sign != 0.0 && cross.signum() != sign) {
            return false;
        }
        sign = cross.signum();
    }
    true
}
