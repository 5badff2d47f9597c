//! The forces of Khatib (1986), pure: the attraction of the goal and the repulsion of sensed
//! obstacle points, as vectors in the world frame (per unit mass).

use glam::DVec2;

use super::PotentialFieldParams;

/// The forces on one UAV at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    pub attraction: DVec2,
    pub repulsion: DVec2,
}

impl Forces {
    /// F = F_att + F_rep, the direction the UAV turns toward.
    pub fn resultant(&self) -> DVec2 {
        self.attraction + self.repulsion
    }
}

/// F_att = −∇U_att for U_att = ½ ζ d² inside d* and ζ d* d − ½ ζ d*² outside (the
/// quadratic well of Khatib eq. 5 with a conic tail, so a far goal does not swamp every
/// obstacle): ζ (goal − q) inside, ζ d* (goal − q)/d outside.
pub fn attraction(position: DVec2, goal: DVec2, p: &PotentialFieldParams) -> DVec2 {
    let to_goal = goal - position;
    let d = to_goal.length();
    if d <= p.attraction_radius { p.attraction_gain * to_goal } else { to_goal * (p.attraction_gain * p.attraction_radius / d) }
}

/// F_rep = η (1/ρ − 1/ρ₀) (1/ρ²) ∇ρ for ρ ≤ ρ₀, else 0 (Khatib eq. 13–14), from an obstacle
/// point at `obstacle`, where ρ is the body's clearance from it (distance − body radius,
/// no less than `min_clearance`) and ∇ρ the unit vector from the point to the UAV.
pub fn repulsion(position: DVec2, obstacle: DVec2, body_radius: f64, p: &PotentialFieldParams) -> DVec2 {
    let away = position - obstacle;
    let distance = away.length();
    let rho = (distance - body_radius).max(p.min_clearance);
    if rho > p.influence_distance || distance == 0.0 {
        return DVec2::ZERO;
    }
    let magnitude = p.repulsion_gain * (1.0 / rho - 1.0 / p.influence_distance) / (rho * rho);
    away / distance * magnitude
}

/// The forces at `position` from the goal and each obstacle point (Khatib's nearest point of
/// each obstacle: see `system.rs` for how sensor returns become points).
pub fn forces(position: DVec2, goal: DVec2, obstacles: &[DVec2], body_radius: f64, p: &PotentialFieldParams) -> Forces {
    let repulsion = obstacles.iter().map(|&o| repulsion(position, o, body_radius, p)).fold(DVec2::ZERO, |a, f| a + f);
    Forces { attraction: attraction(position, goal, p), repulsion }
}

/// The nearest point of each run of consecutive hits in a scan (rays in angular order,
/// `None` = no hit): one point per obstacle the scan crossed, as Khatib sums one force per
/// obstacle, so a finer scan does not push harder.
pub fn nearest_per_run(position: DVec2, hits: impl IntoIterator<Item = Option<DVec2>>) -> Vec<DVec2> {
    let mut out = Vec::new();
    let mut run: Option<DVec2> = None;
    for hit in hits {
        match (hit, run) {
            (Some(h), Some(r)) if h.distance_squared(position) < r.distance_squared(position) => run = Some(h),
            (Some(_), Some(_)) => {}
            (Some(h), None) => run = Some(h),
            (None, Some(r)) => {
                out.push(r);
                run = None;
            }
            (None, None) => {}
        }
    }
    out.extend(run);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> PotentialFieldParams {
        PotentialFieldParams::default()
    }

    /// Khatib eq. 5 inside d*: F = ζ (goal − q); beyond it the magnitude stays ζ d*.
    #[test]
    fn attraction_is_quadratic_near_the_goal_and_conic_far_from_it() {
        let near = attraction(DVec2::ZERO, DVec2::new(30.0, 40.0), &p());
        assert_eq!(near, DVec2::new(30.0, 40.0));
        let far = attraction(DVec2::ZERO, DVec2::new(300.0, 400.0), &p());
        assert!((far.length() - 50.0).abs() < 1e-12);
        assert!((far.normalize() - DVec2::new(0.6, 0.8)).length() < 1e-12);
    }

    /// Khatib eq. 14 on a hand-computed case: η = 1e5, ρ₀ = 50, ρ = 10 m of clearance (11 m
    /// from a 1 m body): 1e5 × (0.1 − 0.02) / 100 = 80, pointing away from the obstacle.
    #[test]
    fn repulsion_follows_khatib_eq_14() {
        let p = PotentialFieldParams { repulsion_gain: 1e5, influence_distance: 50.0, ..p() };
        let f = repulsion(DVec2::new(11.0, 0.0), DVec2::ZERO, 1.0, &p);
        assert!((f - DVec2::new(80.0, 0.0)).length() < 1e-9, "{f}");
        assert_eq!(repulsion(DVec2::new(52.0, 0.0), DVec2::ZERO, 1.0, &p), DVec2::ZERO, "beyond ρ₀");
        let close = repulsion(DVec2::new(1.1, 0.0), DVec2::ZERO, 1.0, &p);
        assert!(close.x.is_finite() && close.x > 1e5, "bounded at min_clearance, pointing away: {close}");
    }

    /// The defaults balance attraction and repulsion 40 m from an obstacle: η (1/40 − 1/100)
    /// / 40² = 46.9 against ζ d* = 50.
    #[test]
    fn by_default_an_obstacle_40_m_away_repels_about_as_hard_as_the_goal_attracts() {
        let f = repulsion(DVec2::new(41.0, 0.0), DVec2::ZERO, 1.0, &p());
        assert!((f.x - 46.875).abs() < 1e-9, "{f}");
    }

    /// An obstacle straight ahead on the way to the goal pushes the resultant back; one to
    /// the side turns it away.
    #[test]
    fn the_resultant_turns_away_from_an_obstacle_beside_the_path() {
        let goal = DVec2::new(500.0, 0.0);
        let beside = forces(DVec2::ZERO, goal, &[DVec2::new(8.0, 6.0)], 1.0, &p());
        assert!(beside.resultant().y < 0.0, "pushed to the right of an obstacle on the left: {beside:?}");
        let free = forces(DVec2::ZERO, goal, &[], 1.0, &p());
        assert_eq!(free.resultant(), DVec2::new(50.0, 0.0));
    }

    #[test]
    fn a_scan_gives_the_nearest_point_of_each_run_of_hits() {
        let q = DVec2::ZERO;
        let h = |x: f64, y: f64| Some(DVec2::new(x, y));
        let points = nearest_per_run(q, [None, h(10.0, 1.0), h(9.0, 0.0), h(10.0, -1.0), None, None, h(20.0, 5.0)]);
        assert_eq!(points, vec![DVec2::new(9.0, 0.0), DVec2::new(20.0, 5.0)]);
        assert!(nearest_per_run(q, [None, None]).is_empty());
    }
}
