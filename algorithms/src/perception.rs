//! What a UAV believes about obstacles it has only partly seen (paper 000 §4.2): sensed
//! boundary points, grouped per obstacle, each group fitted with a least-squares circle and
//! refitted as more of the boundary appears. Pure: no bevy.
//!
//! Grouping is by proximity (single linkage): a point within `gap` of a group's point joins
//! it, and a point that reaches two groups merges them. Points are processed in the order
//! given (ray order, tick by tick), so the groups are a function of the readings.

use glam::DVec2;

use crate::geometry::Disc;

/// A circle a UAV believes in: the algorithms' one [`Disc`] type under perception's name.
pub type Circle = Disc;

/// Paper 000 §4.2: the algebraic (Kåsa) least-squares circle through `points`:
/// (x_c, y_c) = argmin Σ[(xᵢ − x_c)² + (yᵢ − y_c)² − r²]², which is linear in
/// (D, E, F) = (−2x_c, −2y_c, x_c² + y_c² − r²); then, as the paper says,
/// r = (1/n) Σ ‖pᵢ − c‖ (the mean distance to the fitted centre, not √(x_c² + y_c² − F)).
/// Coordinates are taken relative to the points' mean for conditioning. `None` for fewer
/// than three points or (nearly) collinear ones.
pub fn fit_circle(points: &[DVec2]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().copied().sum::<DVec2>() / n;
    // Normal equations of min Σ (uᵢ D + vᵢ E + F + (uᵢ² + vᵢ²))² in relative (u, v).
    let (mut suu, mut suv, mut svv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut suz, mut svz, mut sz) = (0.0, 0.0, 0.0);
    let mut scale: f64 = 0.0;
    for p in points {
        let d = *p - mean;
        let z = d.length_squared();
        scale = scale.max(z);
        suu += d.x * d.x;
        suv += d.x * d.y;
        svv += d.y * d.y;
        su += d.x;
        sv += d.y;
        suz += d.x * z;
        svz += d.y * z;
        sz += z;
    }
    let m = [[suu, suv, su], [suv, svv, sv], [su, sv, n]];
    let rhs = [-suz, -svz, -sz];
    let [dd, ee, _ff] = solve3(m, rhs, 1e-12 * scale.max(1e-300) * scale.max(1e-300) * n)?;
    let center = mean + DVec2::new(-dd / 2.0, -ee / 2.0);
    if !center.is_finite() {
        return None;
    }
    let radius = points.iter().map(|p| p.distance(center)).sum::<f64>() / n;
    radius.is_finite().then_some(Circle { center, radius })
}

/// Solves a 3 × 3 system by Cramer's rule; `None` when |det| ≤ `tiny`.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3], tiny: f64) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    if !d.is_finite() || d.abs() <= tiny {
        return None;
    }
    let mut out = [0.0; 3];
    for (col, slot) in out.iter_mut().enumerate() {
        let mut mc = m;
        for row in 0..3 {
            mc[row][col] = b[row];
        }
        *slot = det(mc) / d;
    }
    Some(out)
}

/// How boundary points are grouped and kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryConfig {
    /// A point within this distance of a group's point belongs to it, m.
    pub gap: f64,
    /// A point closer than this to a kept point of its group adds nothing and is dropped, m
    /// (bounds the points kept per obstacle by its perimeter / spacing).
    pub spacing: f64,
    /// Points kept per group at most; later ones are dropped once the group is full.
    pub max_points: usize,
    /// Groups kept at most; points that would start another are dropped.
    pub max_groups: usize,
    /// A fitted radius above this is not believed (a nearly straight arc): the group is then
    /// estimated by its points' enclosing circle, m.
    pub max_radius: f64,
    /// The radius believed for a group of one or two points (or a degenerate fit) beyond
    /// their own spread, m.
    pub min_radius: f64,
}

/// One obstacle as a UAV believes it: the boundary points seen and the circle fitted to them.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleEstimate {
    pub points: Vec<DVec2>,
    pub circle: Circle,
    /// Whether `circle` is the §4.2 least-squares fit (else the fallback enclosing circle).
    pub fitted: bool,
}

impl ObstacleEstimate {
    /// Whether `p` belongs to this obstacle: within `gap` of a kept point, or (once fitted)
    /// within `gap / 4` of the fitted circle and within the circle's radius of a kept point
    /// (a fit extrapolated some 60° beyond its arc, no farther), so a full group still claims
    /// its boundary. The second condition keeps a poor fit from
    /// a few points of a short arc (a radius of 89 m fitted to five points of a 55 m circle)
    /// from claiming another obstacle's boundary where its circle happens to pass 175 m
    /// away: the two groups merged and refitted as one circle of radius 192 m over neither
    /// obstacle, and a UAV flew into the one it no longer believed in (issue 32: `mpc_swap`,
    /// Hybrid, seed 8027).
    fn claims(&self, p: DVec2, config: &BoundaryConfig) -> bool {
        let near_point = |reach: f64| self.points.iter().any(|q| q.distance_squared(p) <= reach * reach);
        let on_circle = self.fitted && (p.distance(self.circle.center) - self.circle.radius).abs() <= config.gap / 4.0;
        near_point(config.gap) || (on_circle && near_point(self.circle.radius.max(config.gap)))
    }
}

/// The obstacles one UAV believes in.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObstacleBeliefs {
    pub estimates: Vec<ObstacleEstimate>,
    /// Points dropped because the group or the belief was full.
    pub dropped_points: u64,
}

impl ObstacleBeliefs {
    /// Adds one tick's boundary points seen from `viewpoint` and refits the groups that
    /// changed. Returns whether anything changed.
    pub fn observe(&mut self, points: &[DVec2], viewpoint: DVec2, config: &BoundaryConfig) -> bool {
        let mut changed = vec![false; self.estimates.len()];
        for &p in points {
            if !p.is_finite() {
                continue;
            }
            let near: Vec<usize> = (0..self.estimates.len()).filter(|&g| self.estimates[g].claims(p, config)).collect();
            let Some(&first) = near.first() else {
                if self.estimates.len() >= config.max_groups {
                    self.dropped_points += 1;
                    continue;
                }
                self.estimates.push(ObstacleEstimate {
                    points: vec![p],
                    circle: Circle { center: p, radius: config.min_radius },
                    fitted: false,
                });
                changed.push(true);
                continue;
            };
            // Merge every other group it reaches into the first (highest index first, so
            // the indices left to merge stay valid).
            for &g in near[1..].iter().rev() {
                let merged = self.estimates.remove(g);
                changed.remove(g);
                self.estimates[first].points.extend(merged.points);
                changed[first] = true;
            }
            let group = &mut self.estimates[first];
            if group.points.iter().any(|q| q.distance_squared(p) < config.spacing * config.spacing) {
                continue;
            }
            if group.points.len() >= config.max_points {
                self.dropped_points += 1;
                continue;
            }
            group.points.push(p);
            changed[first] = true;
            if !group.fitted {
                // Fit as soon as possible, so the group claims its circle for the points that
                // follow in this batch.
                (group.circle, group.fitted) = estimate_circle(&group.points, viewpoint, config);
            }
        }
        for (estimate, _) in self.estimates.iter_mut().zip(&changed).filter(|(_, c)| **c) {
            let (circle, fitted) = estimate_circle(&estimate.points, viewpoint, config);
            estimate.circle = circle;
            estimate.fitted = fitted;
        }
        changed.iter().any(|&c| c)
    }

    pub fn circles(&self) -> impl Iterator<Item = Circle> + '_ {
        self.estimates.iter().map(|e| e.circle)
    }
}

/// The §4.2 fit when it is believable (radius at most `max_radius`, the viewpoint outside
/// it: the UAV saw the boundary from outside), else the points' enclosing circle about their
/// mean, at least `min_radius`.
fn estimate_circle(points: &[DVec2], viewpoint: DVec2, config: &BoundaryConfig) -> (Circle, bool) {
    if let Some(c) = fit_circle(points)
        && c.radius <= config.max_radius
        && c.center.distance(viewpoint) > c.radius
    {
        return (c, true);
    }
    let mean = points.iter().copied().sum::<DVec2>() / points.len().max(1) as f64;
    let spread = points.iter().map(|p| p.distance(mean)).fold(0.0, f64::max);
    (Circle { center: mean, radius: spread.max(config.min_radius) }, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on_circle(c: DVec2, r: f64, from: f64, to: f64, n: usize) -> Vec<DVec2> {
        (0..n)
            .map(|i| {
                let a = from + (to - from) * i as f64 / (n - 1) as f64;
                c + DVec2::new(libm::cos(a), libm::sin(a)) * r
            })
            .collect()
    }

    fn config() -> BoundaryConfig {
        BoundaryConfig { gap: 15.0, spacing: 1.0, max_points: 200, max_groups: 8, max_radius: 400.0, min_radius: 5.0 }
    }

    /// Points exactly on a circle: the algebraic fit is exact, even on a 40° arc.
    #[test]
    fn the_fit_recovers_a_circle_from_a_short_arc() {
        let c = DVec2::new(420.0, -35.0);
        for (from, to) in [(0.0, 6.0), (1.0, 1.7), (-2.0, -1.2)] {
            let fit = fit_circle(&on_circle(c, 60.0, from, to, 9)).unwrap();
            assert!(fit.center.distance(c) < 1e-6, "{fit:?}");
            assert!((fit.radius - 60.0).abs() < 1e-6, "{fit:?}");
        }
    }

    /// The paper's radius is the mean distance to the fitted centre: with noisy points it
    /// differs from the algebraic radius, and equals the mean by construction.
    #[test]
    fn the_radius_is_the_mean_distance_to_the_fitted_centre() {
        let mut pts = on_circle(DVec2::ZERO, 50.0, 0.0, 3.0, 12);
        for (i, p) in pts.iter_mut().enumerate() {
            *p *= 1.0 + 0.01 * ((i % 3) as f64 - 1.0);
        }
        let fit = fit_circle(&pts).unwrap();
        let mean = pts.iter().map(|p| p.distance(fit.center)).sum::<f64>() / pts.len() as f64;
        assert!((fit.radius - mean).abs() < 1e-12);
        assert!((fit.radius - 50.0).abs() < 1.0);
    }

    #[test]
    fn collinear_or_too_few_points_have_no_fit() {
        assert!(fit_circle(&[DVec2::ZERO, DVec2::X]).is_none());
        assert!(fit_circle(&[DVec2::ZERO, DVec2::X, DVec2::X * 2.0, DVec2::X * 3.0]).is_none());
    }

    /// Two obstacles seen bit by bit: points group per obstacle, refits converge on both,
    /// and a bridge of points merges two groups of one obstacle.
    #[test]
    fn points_group_per_obstacle_and_refit_as_the_boundary_appears() {
        let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(200.0, 0.0));
        let mut beliefs = ObstacleBeliefs::default();
        let view = DVec2::new(100.0, 150.0);
        // An arc of `a`, then one on its fitted circle farther than `gap` but within a radius
        // (35 m) of it: one group; `b`: another.
        beliefs.observe(&on_circle(a, 40.0, 0.3, 0.6, 4), view, &config());
        beliefs.observe(&on_circle(a, 40.0, 1.5, 1.8, 4), view, &config());
        beliefs.observe(&on_circle(b, 30.0, 2.0, 2.6, 5), view, &config());
        assert_eq!(beliefs.estimates.len(), 2);
        // Two groups of one obstacle seen before either could be fitted merge once a bridge
        // of points joins them.
        let mut bridged = ObstacleBeliefs::default();
        bridged.observe(&[a + DVec2::new(40.0, 0.0)], view, &config());
        bridged.observe(&[a + DVec2::new(0.0, 40.0)], view, &config());
        assert_eq!(bridged.estimates.len(), 2);
        bridged.observe(&on_circle(a, 40.0, 0.0, std::f64::consts::FRAC_PI_2, 8), view, &config());
        assert_eq!(bridged.estimates.len(), 1);
        assert!(bridged.estimates[0].circle.center.distance(a) < 1e-6);
        beliefs.observe(&on_circle(a, 40.0, 0.6, 1.8, 10), view, &config());
        let circles: Vec<Circle> = beliefs.circles().collect();
        assert!(circles[0].center.distance(a) < 1e-6 && (circles[0].radius - 40.0).abs() < 1e-6, "{circles:?}");
        assert!(circles[1].center.distance(b) < 1e-6 && (circles[1].radius - 30.0).abs() < 1e-6, "{circles:?}");
        assert!(beliefs.estimates.iter().all(|e| e.fitted));
    }

    /// A poor fit far away does not claim another obstacle's boundary: a point on obstacle A
    /// that also lies on group B's (wrongly large) circle, 150 m from B's points, joins A
    /// only, and both keep their own circles.
    #[test]
    fn a_far_fit_does_not_claim_another_obstacles_points() {
        let config = config();
        let a = DVec2::new(330.0, 600.0);
        let mut beliefs = ObstacleBeliefs::default();
        let view_a = DVec2::new(330.0, 520.0);
        beliefs.observe(&on_circle(a, 45.0, -2.4, -0.7, 12), view_a, &config);
        // B: five points of a 55 m circle about (180, 780), fitted as one circle of radius 90
        // about (244, 651) by hand (as the noise made it in flight).
        let b_circle = Circle { center: DVec2::new(244.0, 651.0), radius: 89.0 };
        let b_points: Vec<DVec2> = on_circle(DVec2::new(180.0, 780.0), 55.0, -0.9, -0.5, 5);
        beliefs.estimates.push(ObstacleEstimate { points: b_points.clone(), circle: b_circle, fitted: true });
        // On A's circle, and 2 m from B's circle.
        let p = a + DVec2::new(libm::cos(-2.6), libm::sin(-2.6)) * 45.0;
        assert!(
            (p.distance(b_circle.center) - b_circle.radius).abs() < config.gap / 4.0,
            "the case: p is on B's circle too"
        );
        assert!(b_points.iter().all(|q| q.distance(p) > 100.0));
        beliefs.observe(&[p], view_a, &config);
        assert_eq!(beliefs.estimates.len(), 2, "{:?}", beliefs.estimates);
        assert!((beliefs.estimates[0].circle.center - a).length() < 1.0);
        assert_eq!(beliefs.estimates[1].points, b_points);
    }

    /// One point is believed as a small circle; a full group stops growing and counts drops.
    #[test]
    fn sparse_groups_fall_back_and_full_groups_drop_points() {
        let mut beliefs = ObstacleBeliefs::default();
        let cfg = BoundaryConfig { max_points: 3, ..config() };
        beliefs.observe(&[DVec2::new(10.0, 0.0)], DVec2::ZERO, &cfg);
        assert_eq!(beliefs.estimates[0].circle, Circle { center: DVec2::new(10.0, 0.0), radius: 5.0 });
        assert!(!beliefs.estimates[0].fitted);
        let mut arc = ObstacleBeliefs::default();
        arc.observe(&on_circle(DVec2::new(40.0, 0.0), 30.0, 2.6, 3.6, 6), DVec2::ZERO, &cfg);
        assert_eq!(arc.estimates.len(), 1);
        assert_eq!(arc.estimates[0].points.len(), 3);
        assert_eq!(arc.dropped_points, 3);
    }
}
