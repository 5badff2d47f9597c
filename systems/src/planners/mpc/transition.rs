//! Paper 000 §4.2: the transition pose, the temporary goal of one MPC step.
//!
//! The paper: "a transition (intermediate) pose that lies along the line from its current
//! position to the final goal … chosen to minimise the distance to the goal while avoiding
//! detected obstacles", heading θ_trans = atan2(y_goal − y_trans, x_goal − x_trans). Ours:
//! the point `lookahead` metres along that line (or the goal, if nearer); if it falls inside
//! a believed obstacle inflated by r_safe + `margin`, it moves to the inflated boundary
//! beside the obstacle, on the side of the line away from the obstacle's centre (left on a
//! tie), so the MPC is led around it rather than stopped in front of it; repeated for an
//! obstacle the moved point lands in, a bounded number of times.

use glam::DVec2;
use sortie_engine::components::Pose;

use crate::kinematics::wrap_angle;
use crate::perception::Circle;

/// Moves after which the point is kept wherever it is (the MPC's constraints still hold).
const MAX_MOVES: usize = 8;

pub fn transition_pose(position: DVec2, goal: DVec2, lookahead: f64, inflate: f64, obstacles: &[Circle]) -> Pose {
    let to_goal = goal - position;
    let distance = to_goal.length();
    let along = if distance > 1e-9 { to_goal / distance } else { DVec2::X };
    let mut point = if distance <= lookahead { goal } else { position + along * lookahead };
    for _ in 0..MAX_MOVES {
        let Some(c) = obstacles.iter().find(|c| point.distance(c.center) < c.radius + inflate) else {
            break;
        };
        // The side of the line the centre lies on; move to the other side.
        let left = along.perp();
        let side = if left.dot(c.center - position) > 0.0 { -1.0 } else { 1.0 };
        point = c.center + left * side * (c.radius + inflate + 1e-6);
    }
    let heading = goal - point;
    let heading_rad = if heading.length() > 1e-9 { libm::atan2(heading.y, heading.x) } else { libm::atan2(along.y, along.x) };
    Pose { position: point, heading_rad }
}

/// Heading errors beyond this (rad) count as "the goal is behind".
const BEHIND: f64 = 2.0 * core::f64::consts::FRAC_PI_3;

/// The terminal heading to aim for (ours, not the paper's): θ_trans, unless the transition
/// pose lies behind the UAV (|wrap(θ_trans − θ)| > 2π/3). Then J is nearly symmetric in the
/// turn's direction, and a UAV flying along the world's edge that plans the turn toward the
/// edge defers it tick after tick (the edge forbids it now, never later in the horizon),
/// crawling on away from its goal. So a U-turn aims a quarter turn toward the side of
/// `interior` (the world's centre; left on a tie).
pub fn terminal_heading(pose: Pose, transition_heading: f64, interior: DVec2) -> f64 {
    if wrap_angle(transition_heading - pose.heading_rad).abs() <= BEHIND {
        return transition_heading;
    }
    let forward = DVec2::new(libm::cos(pose.heading_rad), libm::sin(pose.heading_rad));
    let side = if forward.perp_dot(interior - pose.position) < 0.0 { -1.0 } else { 1.0 };
    wrap_angle(pose.heading_rad + side * core::f64::consts::FRAC_PI_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_line_gives_the_lookahead_point_heading_to_the_goal() {
        let t = transition_pose(DVec2::ZERO, DVec2::new(1000.0, 0.0), 120.0, 10.0, &[]);
        assert_eq!(t.position, DVec2::new(120.0, 0.0));
        assert_eq!(t.heading_rad, 0.0);
        let near = transition_pose(DVec2::ZERO, DVec2::new(30.0, 40.0), 120.0, 10.0, &[]);
        assert_eq!(near.position, DVec2::new(30.0, 40.0), "the goal itself when nearer");
    }

    /// An obstacle centred just right of the line: the point moves beside it on the left,
    /// outside the inflated circle, and the heading is atan2 toward the goal (§4.2).
    #[test]
    fn a_blocked_point_moves_beside_the_obstacle_away_from_its_centre() {
        let c = Circle { center: DVec2::new(120.0, -3.0), radius: 40.0 };
        let t = transition_pose(DVec2::ZERO, DVec2::new(1000.0, 0.0), 120.0, 10.0, &[c]);
        assert!(t.position.y > 0.0);
        assert!(t.position.distance(c.center) >= 50.0 - 1e-9);
        let expected = libm::atan2(0.0 - t.position.y, 1000.0 - t.position.x);
        assert!((t.heading_rad - expected).abs() < 1e-15);
    }

    /// Flying north along the east edge with the goal due south: the U-turn aims west (into
    /// the world), a quarter turn left; a goal ahead keeps θ_trans.
    #[test]
    fn a_goal_behind_turns_toward_the_interior() {
        let north_at_east_edge = Pose { position: DVec2::new(996.0, 800.0), heading_rad: core::f64::consts::FRAC_PI_2 };
        let centre = DVec2::new(500.0, 500.0);
        let south = -core::f64::consts::FRAC_PI_2;
        let aim = terminal_heading(north_at_east_edge, south, centre);
        assert!((aim - core::f64::consts::PI).abs() < 1e-12, "{aim}");
        let at_west_edge = Pose { position: DVec2::new(4.0, 800.0), ..north_at_east_edge };
        assert!(terminal_heading(at_west_edge, south, centre).abs() < 1e-12, "east, into the world");
        assert_eq!(terminal_heading(north_at_east_edge, 1.0, centre), 1.0);
    }
}
