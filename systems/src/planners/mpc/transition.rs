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
}
