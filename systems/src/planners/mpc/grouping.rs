//! Paper 000 §4.4: how many groups the swarm forms, and which UAV joins which.

use glam::DVec2;

use super::params::Grouping;
use crate::clustering::{covariance_largest_eigenvalue, k_means};

/// Lloyd iterations at most (four UAVs settle in two or three).
const K_MEANS_ITERATIONS: usize = 100;

/// The group count m from λ_max of the positions' covariance (the §4.4 rule; see
/// [`Grouping`]).
pub fn group_count(lambda_max: f64, n: usize, g: &Grouping) -> usize {
    if n <= 1 {
        return n;
    }
    let (lo, hi) = (g.a + g.b0, g.b - g.b0);
    if lambda_max > hi {
        n
    } else if lambda_max < lo {
        1
    } else {
        let m = 1.0 + (n as f64 - 1.0) * (lambda_max - lo) / (hi - lo);
        (libm::round(m) as usize).clamp(1, n)
    }
}

/// The groups of UAVs at `positions` (ordered by UAV id): K-means with m from the rule and
/// farthest-point initialisation from the lowest id. Returns each UAV's group, groups
/// numbered by their lowest member.
pub fn form_groups(positions: &[DVec2], g: &Grouping) -> Vec<usize> {
    let m = group_count(covariance_largest_eigenvalue(positions), positions.len(), g);
    k_means(positions, m, K_MEANS_ITERATIONS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_group_count_follows_the_three_cases_of_the_rule() {
        let g = Grouping { a: 100.0, b: 1100.0, b0: 50.0, regroup_interval: 10 };
        assert_eq!(group_count(149.0, 4, &g), 1, "λ < a + b0");
        assert_eq!(group_count(1051.0, 4, &g), 4, "λ > b − b0");
        // Halfway between 150 and 1050: 1 + 3 × 0.5 = 2.5 → round → 3 (half away from zero).
        assert_eq!(group_count(600.0, 4, &g), 3);
        assert_eq!(group_count(300.0, 4, &g), 2, "1 + 3 × 1/6 = 1.5 → 2");
        assert_eq!(group_count(1e9, 1, &g), 1);
    }

    #[test]
    fn two_pairs_far_apart_form_two_groups() {
        let pts = [DVec2::new(0.0, 0.0), DVec2::new(400.0, 0.0), DVec2::new(60.0, 0.0), DVec2::new(460.0, 0.0)];
        // λ_max = variance along x = 54 533: 1 + 3 (54 533 − 150²) / (450² − 150²) = 1.53 → m = 2.
        assert_eq!(form_groups(&pts, &Grouping::default()), vec![0, 1, 0, 1]);
    }
}
