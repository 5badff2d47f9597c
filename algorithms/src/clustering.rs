//! Clustering of points in the plane, for planners that group a swarm (paper 000 §4.4's
//! hybrid MPC): the sample covariance's largest eigenvalue and K-means with a deterministic
//! initialisation. Pure: no bevy, no randomness.

use glam::DVec2;

/// The largest eigenvalue of the sample covariance A = 1/(n−1) Σ (xᵢ − x̄)(xᵢ − x̄)ᵀ
/// (paper 000 §4.4), in closed form for 2 × 2; 0 for fewer than two points.
pub fn covariance_largest_eigenvalue(points: &[DVec2]) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let n = points.len() as f64;
    let mean = points.iter().copied().sum::<DVec2>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = *p - mean;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let (a, b, c) = (sxx / (n - 1.0), sxy / (n - 1.0), syy / (n - 1.0));
    let half_trace = 0.5 * (a + c);
    let half_diff = 0.5 * (a - c);
    half_trace + libm::sqrt(half_diff * half_diff + b * b)
}

/// K-means (Lloyd) into `k` clusters, returning each point's cluster. Initialisation is
/// farthest-point: the first centre is point 0 (the caller orders points, e.g. by UAV id),
/// each next centre the point farthest from the centres so far (ties: the lowest index).
/// Clusters are then numbered by their lowest point index, so the labelling is canonical.
/// Iterates until no assignment changes, at most `max_iterations` times. `k` is clamped to
/// [1, n].
pub fn k_means(points: &[DVec2], k: usize, max_iterations: usize) -> Vec<usize> {
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    let k = k.clamp(1, n);
    let mut centres = vec![points[0]];
    while centres.len() < k {
        let far = (0..n)
            .map(|i| (i, centres.iter().map(|c| c.distance_squared(points[i])).fold(f64::INFINITY, f64::min)))
            .fold((0, -1.0), |best, (i, d)| if d > best.1 { (i, d) } else { best });
        centres.push(points[far.0]);
    }
    let mut labels = vec![usize::MAX; n];
    for _ in 0..max_iterations.max(1) {
        let mut moved = false;
        for (i, p) in points.iter().enumerate() {
            let nearest = (0..k)
                .map(|c| (c, centres[c].distance_squared(*p)))
                .fold((0, f64::INFINITY), |best, (c, d)| if d < best.1 { (c, d) } else { best })
                .0;
            if labels[i] != nearest {
                labels[i] = nearest;
                moved = true;
            }
        }
        if !moved {
            break;
        }
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<DVec2> = (0..n).filter(|&i| labels[i] == c).map(|i| points[i]).collect();
            // An emptied cluster keeps its centre.
            if !members.is_empty() {
                *centre = members.iter().copied().sum::<DVec2>() / members.len() as f64;
            }
        }
    }
    canonical(&labels)
}

/// Renumbers labels in order of first appearance, so equal partitions compare equal.
fn canonical(labels: &[usize]) -> Vec<usize> {
    let mut order: Vec<usize> = Vec::new();
    labels
        .iter()
        .map(|l| match order.iter().position(|o| o == l) {
            Some(i) => i,
            None => {
                order.push(*l);
                order.len() - 1
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_eigenvalue_matches_a_hand_computed_covariance() {
        // Points along x: variance of (0, 10, 20) is 100; y has none.
        let pts = [DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0), DVec2::new(20.0, 0.0)];
        assert!((covariance_largest_eigenvalue(&pts) - 100.0).abs() < 1e-12);
        // Rotating the cloud by 45° keeps the eigenvalue.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let rotated: Vec<DVec2> = pts.iter().map(|p| DVec2::new(p.x * r, p.x * r)).collect();
        assert!((covariance_largest_eigenvalue(&rotated) - 100.0).abs() < 1e-9);
        assert_eq!(covariance_largest_eigenvalue(&pts[..1]), 0.0);
    }

    #[test]
    fn k_means_separates_two_obvious_clusters_canonically() {
        let pts = [
            DVec2::new(0.0, 0.0),
            DVec2::new(900.0, 900.0),
            DVec2::new(10.0, 5.0),
            DVec2::new(905.0, 880.0),
            DVec2::new(-5.0, 12.0),
        ];
        assert_eq!(k_means(&pts, 2, 50), vec![0, 1, 0, 1, 0]);
        assert_eq!(k_means(&pts, 1, 50), vec![0; 5]);
        assert_eq!(k_means(&pts, 9, 50), vec![0, 1, 2, 3, 4], "k is clamped to n");
    }
}
