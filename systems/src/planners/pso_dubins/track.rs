//! What a UAV flies: a baked curve parametrised by arc length, the same for every method
//! (Dubins segments exactly; polylines and B-splines as dense polylines).

use dubins_paths::f64::DubinsPath;
use glam::DVec2;

use super::dubins::{curvature_at, pose_at};
use sortie_engine::components::Pose;
use crate::kinematics::wrap_angle;

/// Arc-length spacing of [`Track::project`]'s samples, m: the projection is off the true
/// nearest point by at most half of it along the curve.
pub const PROJECTION_STEP: f64 = 0.1;

/// A flyable curve.
#[derive(Debug, Clone)]
pub enum Track {
    /// Consecutive Dubins curves (the method of paper 000 §3.3–3.4).
    Dubins(Vec<DubinsPath>),
    /// A polyline with cumulative arc length (RRT, pruned, B-spline samples).
    Polyline { points: Vec<DVec2>, cumulative: Vec<f64> },
}

impl Track {
    pub fn polyline(points: Vec<DVec2>) -> Self {
        let mut cumulative = vec![0.0];
        for w in points.windows(2) {
            let last = *cumulative.last().expect("non-empty");
            cumulative.push(last + w[0].distance(w[1]));
        }
        Track::Polyline { points, cumulative }
    }

    pub fn length(&self) -> f64 {
        match self {
            Track::Dubins(segs) => segs.iter().map(DubinsPath::length).sum(),
            Track::Polyline { cumulative, .. } => *cumulative.last().unwrap_or(&0.0),
        }
    }

    /// The pose at arc length `s` (clamped to [0, length]).
    pub fn pose_at(&self, s: f64) -> Pose {
        let s = s.clamp(0.0, self.length());
        match self {
            Track::Dubins(segs) => {
                let mut rest = s;
                for (i, seg) in segs.iter().enumerate() {
                    if rest <= seg.length() || i == segs.len() - 1 {
                        return pose_at(seg, rest);
                    }
                    rest -= seg.length();
                }
                Pose { position: DVec2::ZERO, heading_rad: 0.0 }
            }
            Track::Polyline { points, cumulative } => {
                let i = cumulative.partition_point(|c| *c < s).clamp(1, points.len() - 1);
                let (a, b) = (points[i - 1], points[i]);
                let span = cumulative[i] - cumulative[i - 1];
                let t = if span > 0.0 { (s - cumulative[i - 1]) / span } else { 0.0 };
                let d = b - a;
                Pose { position: a.lerp(b, t), heading_rad: libm::atan2(d.y, d.x) }
            }
        }
    }

    /// Signed curvature at `s` (Dubins exactly; polylines 0, their corners are not curves).
    pub fn curvature_at(&self, s: f64) -> f64 {
        match self {
            Track::Dubins(segs) => {
                let mut rest = s.clamp(0.0, self.length());
                for (i, seg) in segs.iter().enumerate() {
                    if rest <= seg.length() || i == segs.len() - 1 {
                        return curvature_at(seg, rest);
                    }
                    rest -= seg.length();
                }
                0.0
            }
            Track::Polyline { .. } => 0.0,
        }
    }

    /// The point of the curve nearest `p` among arc lengths [from, from + window], sampled
    /// every [`PROJECTION_STEP`]: (arc length, distance). Searching forward from the last
    /// projection keeps the progress monotone where the curve passes near itself.
    pub fn project(&self, p: DVec2, from: f64, window: f64) -> (f64, f64) {
        let from = from.clamp(0.0, self.length());
        let to = (from + window).min(self.length());
        let n = ((to - from) / PROJECTION_STEP).ceil() as usize;
        let mut best = (from, self.pose_at(from).position.distance(p));
        for i in 1..=n {
            let s = from + (to - from) * i as f64 / n as f64;
            let d = self.pose_at(s).position.distance(p);
            if d < best.1 {
                best = (s, d);
            }
        }
        best
    }

    /// The point `ahead` metres of arc length past `s`; past the end, on the straight line
    /// through the end along its heading (a pursuer then settles on the goal's heading).
    pub fn point_ahead(&self, s: f64, ahead: f64) -> DVec2 {
        let want = s + ahead;
        let length = self.length();
        if want <= length {
            return self.pose_at(want).position;
        }
        let end = self.pose_at(length);
        end.position + (want - length) * DVec2::new(libm::cos(end.heading_rad), libm::sin(end.heading_rad))
    }

    /// Points every `step` of arc length, ends included.
    pub fn sample(&self, step: f64) -> Vec<Pose> {
        let n = (self.length() / step).ceil().max(1.0) as usize;
        (0..=n).map(|i| self.pose_at(self.length() * i as f64 / n as f64)).collect()
    }

    /// Geometry of the curve from dense samples: (max |curvature| by the three-point
    /// circumcircle, max heading jump between consecutive samples).
    pub fn shape_figures(&self, step: f64) -> (f64, f64) {
        let pts = self.sample(step);
        let mut kappa: f64 = match self {
            Track::Dubins(segs) => segs.iter().map(|s| 1.0 / s.rho).fold(0.0, f64::max),
            Track::Polyline { .. } => 0.0,
        };
        if matches!(self, Track::Polyline { .. }) {
            for w in pts.windows(3) {
                let (a, b, c) = (w[0].position, w[1].position, w[2].position);
                let area2 = (b - a).perp_dot(c - a).abs();
                let den = a.distance(b) * b.distance(c) * c.distance(a);
                if den > 1e-12 {
                    kappa = kappa.max(2.0 * area2 / den);
                }
            }
        }
        let jump = pts.windows(2).map(|w| wrap_angle(w[1].heading_rad - w[0].heading_rad).abs()).fold(0.0, f64::max);
        (kappa, jump)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped polyline: 100 m east, then 100 m north.
    fn ell() -> Track {
        Track::polyline(vec![DVec2::ZERO, DVec2::new(100.0, 0.0), DVec2::new(100.0, 100.0)])
    }

    #[test]
    fn projection_finds_the_nearest_point_ahead() {
        let t = ell();
        let (s, d) = t.project(DVec2::new(40.0, 3.0), 30.0, 20.0);
        assert!((s - 40.0).abs() <= PROJECTION_STEP / 2.0 + 1e-12 && (d - 3.0).abs() < 1e-6, "{s} {d}");
        // Inside the corner the second leg is nearer; the search only looks ahead of `from`.
        let (s, d) = t.project(DVec2::new(97.0, 10.0), 95.0, 20.0);
        assert!((s - 110.0).abs() <= PROJECTION_STEP && (d - 3.0).abs() < 1e-6, "{s} {d}");
        let (s, _) = t.project(DVec2::new(0.0, 0.0), 150.0, 20.0);
        assert_eq!(s, 150.0, "never behind the last projection");
    }

    #[test]
    fn the_point_ahead_continues_straight_past_the_end() {
        let t = ell();
        assert!(t.point_ahead(50.0, 20.0).distance(DVec2::new(70.0, 0.0)) < 1e-9);
        assert!(t.point_ahead(190.0, 20.0).distance(DVec2::new(100.0, 110.0)) < 1e-9);
    }
}
