//! The `direct` rule: pure, no ECS.

use glam::DVec2;
use sortie_engine::components::{ControlCommand, Pose};

use super::DirectParams;
use crate::dynamics::wrap_angle;

/// Heading error to the goal times the gain, at cruise speed. The control phase clamps the
/// result to the UAV's turn-rate and rate-of-turn limits.
pub fn direct_command(pose: Pose, goal: DVec2, p: &DirectParams) -> ControlCommand {
    let to_goal = goal - pose.position;
    let bearing = libm::atan2(to_goal.y, to_goal.x);
    let error = wrap_angle(bearing - pose.heading_rad);
    ControlCommand { speed_mps: p.cruise_speed, turn_rate_radps: p.heading_gain * error }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_toward_the_goal_on_the_shorter_side() {
        let p = DirectParams::default();
        let left = direct_command(Pose { position: DVec2::ZERO, heading_rad: 0.0 }, DVec2::new(10.0, 10.0), &p);
        assert!(left.turn_rate_radps > 0.0);
        let right = direct_command(Pose { position: DVec2::ZERO, heading_rad: 0.0 }, DVec2::new(10.0, -10.0), &p);
        assert!(right.turn_rate_radps < 0.0);
        let ahead = direct_command(Pose { position: DVec2::ZERO, heading_rad: 0.0 }, DVec2::new(10.0, 0.0), &p);
        assert_eq!(ahead.turn_rate_radps, 0.0);
        assert_eq!(ahead.speed_mps, p.cruise_speed);
    }
}
