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

/// Whether two closed axis-aligned boxes, each (min corner, max corner), share a point.
pub fn boxes_meet(a: (DVec2, DVec2), b: (DVec2, DVec2)) -> bool {
    a.0.x <= b.1.x && b.0.x <= a.1.x && a.0.y <= b.1.y && b.0.y <= a.1.y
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed boxes: overlapping and edge-touching boxes meet, boxes apart on either axis do not.
    #[test]
    fn boxes_meet_when_they_share_a_point() {
        let unit = (DVec2::ZERO, DVec2::ONE);
        assert!(boxes_meet(unit, (DVec2::splat(0.5), DVec2::splat(2.0))));
        assert!(boxes_meet(unit, (DVec2::new(1.0, 0.5), DVec2::new(2.0, 0.6))), "touching edge");
        assert!(!boxes_meet(unit, (DVec2::new(1.0 + 1e-12, 0.0), DVec2::new(2.0, 1.0))), "apart in x");
        assert!(!boxes_meet(unit, (DVec2::new(0.0, -2.0), DVec2::new(1.0, -1e-12))), "apart in y");
    }
}
