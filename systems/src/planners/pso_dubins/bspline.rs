//! The B-spline baseline of paper 000 §3.5: a clamped cubic B-spline through the pruned
//! waypoints as control points, with the scenario's end poses.
//!
//! End poses: the second and second-to-last control points are placed one `handle` along the
//! start and goal headings, so the curve leaves the start and reaches the goal tangentially.
//! Collision repair (the paper says only that the curve is collision-checked): when the curve
//! comes inside the margin, the interior control points' multiplicity is raised (1 → 2 → 3),
//! then every pruned segment is subdivided into control points ever more densely (100 m down
//! to 3 m apart). Each step pulls the curve closer to the pruned polygon, which is itself
//! free, so the baseline is repaired as far as it can be rather than dropped; a curve still
//! inside the margin at 3 m is reported as infeasible.

use glam::DVec2;

/// Evaluates a clamped uniform cubic B-spline with control points `c` at `n` parameters.
pub fn sample_clamped_cubic(c: &[DVec2], n: usize) -> Vec<DVec2> {
    let k = 3;
    let m = c.len();
    if m < 2 {
        return c.to_vec();
    }
    if m <= k {
        // Too few points for a cubic: the polyline is the curve.
        return c.to_vec();
    }
    // Clamped knots: k+1 zeros, m−k−1 interior, k+1 ones.
    let interior = m - k - 1;
    let mut knots = vec![0.0; k + 1];
    knots.extend((1..=interior).map(|i| i as f64 / (interior + 1) as f64));
    knots.extend(std::iter::repeat_n(1.0, k + 1));
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1) as f64;
            de_boor(c, &knots, u, k)
        })
        .collect()
}

fn de_boor(c: &[DVec2], t: &[f64], u: f64, k: usize) -> DVec2 {
    let m = c.len();
    // Knot span s with t[s] ≤ u < t[s+1], the last span for u = 1.
    let s = if u >= 1.0 { m - 1 } else { (k..m).rfind(|&i| t[i] <= u).unwrap_or(k) };
    let mut d: Vec<DVec2> = (0..=k).map(|j| c[j + s - k]).collect();
    for r in 1..=k {
        for j in (r..=k).rev() {
            let i = j + s - k;
            let den = t[i + k + 1 - r] - t[i];
            let a = if den == 0.0 { 0.0 } else { (u - t[i]) / den };
            d[j] = d[j - 1] * (1.0 - a) + d[j] * a;
        }
    }
    d[k]
}

/// Control points for `waypoints` with end tangents along `start_heading` / `goal_heading`:
/// interior waypoints repeated `multiplicity` times, and each segment subdivided so control
/// points are at most `spacing` apart (`f64::INFINITY`: no subdivision).
pub fn control_points(
    waypoints: &[DVec2],
    start_heading: f64,
    goal_heading: f64,
    handle: f64,
    multiplicity: usize,
    spacing: f64,
) -> Vec<DVec2> {
    let dir = |h: f64| DVec2::new(libm::cos(h), libm::sin(h));
    let n = waypoints.len();
    let (first, last) = (waypoints[0], waypoints[n - 1]);
    let mut c = vec![first, first + dir(start_heading) * handle];
    for (i, w) in waypoints.windows(2).enumerate() {
        let pieces = if spacing.is_finite() { (w[0].distance(w[1]) / spacing).ceil().max(1.0) as usize } else { 1 };
        for k in 1..pieces {
            c.push(w[0].lerp(w[1], k as f64 / pieces as f64));
        }
        if i + 1 < n - 1 {
            c.extend(std::iter::repeat_n(w[1], multiplicity));
        }
    }
    c.push(last - dir(goal_heading) * handle);
    c.push(last);
    c
}

/// The repair schedule: (multiplicity, spacing) from the plain spline to the tightest.
pub const REPAIR: [(usize, f64); 9] = [
    (1, f64::INFINITY),
    (2, f64::INFINITY),
    (3, f64::INFINITY),
    (3, 100.0),
    (3, 50.0),
    (3, 25.0),
    (3, 12.0),
    (3, 6.0),
    (3, 3.0),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_spline_interpolates_the_ends_with_the_given_tangents() {
        let wps = [DVec2::new(0.0, 0.0), DVec2::new(50.0, 80.0), DVec2::new(100.0, 0.0)];
        let c = control_points(&wps, 0.0, 0.0, 20.0, 1, f64::INFINITY);
        let pts = sample_clamped_cubic(&c, 201);
        assert!((pts[0] - wps[0]).length() < 1e-12 && (pts[200] - wps[2]).length() < 1e-12);
        let t0 = (pts[1] - pts[0]).normalize();
        let t1 = (pts[200] - pts[199]).normalize();
        assert!(t0.y.abs() < 0.05 && t0.x > 0.0, "leaves along +x: {t0:?}");
        assert!(t1.y.abs() < 0.05 && t1.x > 0.0, "arrives along +x: {t1:?}");
        // Multiplicity 3 makes the curve pass through the interior waypoint.
        let tight = sample_clamped_cubic(&control_points(&wps, 0.0, 0.0, 20.0, 3, f64::INFINITY), 2001);
        let closest = tight.iter().map(|p| p.distance(wps[1])).fold(f64::INFINITY, f64::min);
        assert!(closest < 0.5, "{closest}");
    }
}
