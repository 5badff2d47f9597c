//! Planar kinematics shared by the dynamics and the planner cores, with no bevy: the
//! unicycle step of paper 000 eq. (3), angle wrapping, bearings, and a waypoint tracker.

use glam::DVec2;
use sortie_engine::components::{Control, ControlCommand, Pose};

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

/// The turn from `pose`'s heading to the bearing of `target`, in (−π, π] (positive = left).
pub fn heading_error_to(pose: Pose, target: DVec2) -> f64 {
    let to = target - pose.position;
    wrap_angle(libm::atan2(to.y, to.x) - pose.heading_rad)
}

/// Paper 000 §2, eq. (3): X_{k+1} = X_k + Δt·[v cos(θ_k + ωΔt), v sin(θ_k + ωΔt), ω]ᵀ.
/// The heading turns first, then the UAV moves along the new heading.
pub fn unicycle_step(pose: Pose, control: Control, dt_s: f64) -> Pose {
    let theta = pose.heading_rad + control.turn_rate_radps * dt_s;
    let step = DVec2::new(libm::cos(theta), libm::sin(theta)) * (control.speed_mps * dt_s);
    Pose { position: pose.position + step, heading_rad: wrap_angle(theta) }
}

/// Flies toward `target`: turn rate = gain × heading error; the speed falls linearly from
/// `cruise` at no error to `slow` at `slow_error` and beyond, so a UAV that must turn hard
/// turns tighter instead of overshooting (the control phase clamps both to the limits).
pub fn track_waypoint(pose: Pose, target: DVec2, cruise: f64, slow: f64, gain: f64, slow_error: f64) -> ControlCommand {
    let error = heading_error_to(pose, target);
    let t = (error.abs() / slow_error).min(1.0);
    ControlCommand { speed_mps: cruise + (slow - cruise) * t, turn_rate_radps: gain * error }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, h: f64) -> Pose {
        Pose { position: DVec2::new(x, y), heading_rad: h }
    }

    /// Paper 000 eq. (3) by hand: θ=0, v=10, ω=0.5, Δt=0.1 → θ' = 0.05,
    /// x' = 10·0.1·cos 0.05, y' = 10·0.1·sin 0.05.
    #[test]
    fn unicycle_matches_paper_000_equation_3() {
        let next = unicycle_step(pose(0.0, 0.0, 0.0), Control { speed_mps: 10.0, turn_rate_radps: 0.5 }, 0.1);
        assert!((next.heading_rad - 0.05).abs() < 1e-15);
        assert!((next.position.x - libm::cos(0.05)).abs() < 1e-15);
        assert!((next.position.y - libm::sin(0.05)).abs() < 1e-15);
    }

    #[test]
    fn heading_wraps_into_minus_pi_pi() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_tracker_turns_toward_the_target_and_slows_for_large_errors() {
        let pose = pose(0.0, 0.0, 0.0);
        let ahead = track_waypoint(pose, DVec2::new(10.0, 0.0), 12.0, 4.0, 2.0, 1.0);
        assert_eq!((ahead.speed_mps, ahead.turn_rate_radps), (12.0, 0.0));
        let left = track_waypoint(pose, DVec2::new(10.0, 10.0), 12.0, 4.0, 2.0, 1.0);
        assert!(left.turn_rate_radps > 0.0 && left.speed_mps < 12.0 && left.speed_mps > 4.0);
        let behind = track_waypoint(pose, DVec2::new(-10.0, -0.1), 12.0, 4.0, 2.0, 1.0);
        assert!(behind.turn_rate_radps < 0.0 && behind.speed_mps == 4.0);
    }
}
