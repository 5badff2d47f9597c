//! Obstacle geometry: the one conversion from scenario shapes to parry shapes, used by
//! validation, random placement, physics, sensing and metrics alike. The plain geometry
//! (the [`Disc`], polygon area and convexity) is `sortie_algorithms::geometry`'s.

use glam::DVec2;
use parry2d_f64::math::Pose;
use parry2d_f64::shape::SharedShape;
use serde::Serialize;
pub use sortie_algorithms::geometry::{Disc, Outline, is_convex, signed_area};

use crate::scenario::model::ObstacleSpec;

/// An obstacle resolved to world geometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ObstacleShape {
    Circle {
        center: DVec2,
        radius: f64,
    },
    /// A rectangle `center`, `half_extents`, turned by `angle` (axis-aligned when 0).
    Rect {
        center: DVec2,
        half_extents: DVec2,
        angle: f64,
    },
    /// A convex polygon, counter-clockwise.
    Polygon {
        points: Vec<DVec2>,
    },
}

impl ObstacleShape {
    /// Converts a validated spec (polygons must be convex with ≥ 3 vertices).
    pub fn from_spec(spec: &ObstacleSpec) -> Self {
        let v = |p: (f64, f64)| DVec2::new(p.0, p.1);
        match spec {
            ObstacleSpec::Circle { center, radius } => Self::Circle { center: v(*center), radius: *radius },
            ObstacleSpec::Rect { min, max } => {
                Self::Rect { center: (v(*min) + v(*max)) * 0.5, half_extents: (v(*max) - v(*min)) * 0.5, angle: 0.0 }
            }
            ObstacleSpec::RotatedRect { center, half_extents, angle } => {
                Self::Rect { center: v(*center), half_extents: v(*half_extents), angle: *angle }
            }
            ObstacleSpec::Polygon { points } => {
                let mut pts: Vec<DVec2> = points.iter().map(|p| v(*p)).collect();
                if signed_area(&pts) < 0.0 {
                    pts.reverse();
                }
                Self::Polygon { points: pts }
            }
        }
    }

    /// The parry shape and its pose in the world.
    pub fn to_parry(&self) -> (Pose, SharedShape) {
        match self {
            Self::Circle { center, radius } => (Pose::from_translation(*center), SharedShape::ball(*radius)),
            Self::Rect { center, half_extents, angle } => {
                (Pose::new(*center, *angle), SharedShape::cuboid(half_extents.x, half_extents.y))
            }
            Self::Polygon { points } => {
                let c = centroid(points);
                let local: Vec<DVec2> = points.iter().map(|p| *p - c).collect();
                let shape = SharedShape::convex_polyline(local).unwrap_or_else(|| SharedShape::ball(0.0));
                (Pose::from_translation(c), shape)
            }
        }
    }

    /// Signed distance from `p` to the boundary: negative inside.
    pub fn signed_distance(&self, p: DVec2) -> f64 {
        match self {
            // Analytic: parry projects a ball's exact centre to NaN (see below).
            Self::Circle { center, radius } => p.distance(*center) - radius,
            _ => {
                let (pose, shape) = self.to_parry();
                signed_distance_to_shape(&*shape, &pose, p)
            }
        }
    }

    /// The boundary as a closed polyline (for recording and plots); circles use `segments`.
    pub fn outline(&self, segments: usize) -> Vec<DVec2> {
        match self {
            Self::Circle { center, radius } => Disc::new(*center, *radius).outline(segments),
            Self::Rect { center, half_extents, angle } => {
                let (c, s) = (libm::cos(*angle), libm::sin(*angle));
                let rot = |p: DVec2| DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y);
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .iter()
                    .map(|&(sx, sy)| *center + rot(DVec2::new(sx * half_extents.x, sy * half_extents.y)))
                    .collect()
            }
            Self::Polygon { points } => points.clone(),
        }
    }
}

/// What the algorithms' regions are built from (`Region::from_shape`).
impl Outline for ObstacleShape {
    fn as_disc(&self) -> Option<Disc> {
        match self {
            Self::Circle { center, radius } => Some(Disc::new(*center, *radius)),
            _ => None,
        }
    }

    fn outline(&self, segments: usize) -> Vec<DVec2> {
        ObstacleShape::outline(self, segments)
    }
}

/// Signed distance from `p` to a parry shape's boundary, negative inside.
///
/// parry 0.31 projects a point at a ball's exact centre (non-solid projection) to
/// `(NaN, NaN)`; balls are therefore done analytically, and any other non-finite projection
/// is read as "inside, depth unknown" (−0), never as NaN.
pub fn signed_distance_to_shape(shape: &dyn parry2d_f64::shape::Shape, pose: &Pose, p: DVec2) -> f64 {
    if let Some(ball) = shape.as_ball() {
        return p.distance(pose.translation) - ball.radius;
    }
    let proj = shape.project_point(pose, p, false);
    if !proj.point.is_finite() {
        return -0.0;
    }
    let d = (proj.point - p).length();
    if proj.is_inside { -d } else { d }
}

fn centroid(points: &[DVec2]) -> DVec2 {
    points.iter().copied().sum::<DVec2>() / points.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_is_negative_inside_and_exact_outside() {
        let c = ObstacleShape::Circle { center: DVec2::new(10.0, 0.0), radius: 2.0 };
        assert!((c.signed_distance(DVec2::ZERO) - 8.0).abs() < 1e-12);
        assert!((c.signed_distance(DVec2::new(10.5, 0.0)) + 1.5).abs() < 1e-12);
        let r = ObstacleShape::from_spec(&ObstacleSpec::Rect { min: (0.0, 0.0), max: (4.0, 2.0) });
        assert!((r.signed_distance(DVec2::new(7.0, 1.0)) - 3.0).abs() < 1e-12);
        assert!(r.signed_distance(DVec2::new(2.0, 1.0)) < 0.0);
    }

    /// Regression: a start placed exactly at a circle's centre was accepted, because parry's
    /// projection of that point is NaN and `NaN < radius` is false.
    #[test]
    fn point_at_circle_centre_is_inside() {
        let c = ObstacleShape::Circle { center: DVec2::new(500.0, 190.0), radius: 45.0 };
        assert_eq!(c.signed_distance(DVec2::new(500.0, 190.0)), -45.0);
        let (pose, shape) = c.to_parry();
        assert_eq!(signed_distance_to_shape(&*shape, &pose, DVec2::new(500.0, 190.0)), -45.0);
    }

    #[test]
    fn polygon_winding_is_normalised_and_convexity_detected() {
        let cw = ObstacleSpec::Polygon { points: vec![(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)] };
        let ObstacleShape::Polygon { points } = ObstacleShape::from_spec(&cw) else { unreachable!() };
        assert!(signed_area(&points) > 0.0);
        assert!(is_convex(&points));
        let dart = [(0.0, 0.0), (2.0, 1.0), (0.0, 2.0), (0.5, 1.0)].map(|(x, y)| DVec2::new(x, y));
        assert!(!is_convex(&dart));
        let poly = ObstacleShape::Polygon { points };
        assert!(poly.signed_distance(DVec2::new(0.5, 0.5)) < 0.0);
        assert!((poly.signed_distance(DVec2::new(3.0, 0.5)) - 2.0).abs() < 1e-12);
    }
}
