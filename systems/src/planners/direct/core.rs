//! The `direct` rule: pure, no ECS.

use glam::DVec2;
use sortie_engine::components::{ControlCommand, Pose};

use super::DirectParams;
use crate::kinematics::heading_error_to;

/// Heading error to the goal times the gain, at cruise speed. The control phase clamps the
/// result to the UAV's turn-rate and rate-of-turn limits.
pub fn direct_command(pose: Pose, goal: DVec2, p: &DirectParams) -> ControlCommand {
    let error = heading_error_to(pose, goal);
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
