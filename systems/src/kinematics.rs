//! Planar kinematics on the engine's components: `sortie_algorithms::kinematics` (the
//! unicycle step of paper 000 eq. (3), angle wrapping, bearings, pure pursuit, constant-rate
//! arcs) taking and returning [`Pose`], [`Control`] and [`ControlCommand`]. No bevy.

use glam::DVec2;
use sortie_algorithms::kinematics as pure;
use sortie_engine::components::{Control, ControlCommand, Pose};

pub use sortie_algorithms::kinematics::wrap_angle;

/// The turn from `pose`'s heading to the bearing of `target`, in (−π, π] (positive = left).
pub fn heading_error_to(pose: Pose, target: DVec2) -> f64 {
    pure::heading_error(pose.position, pose.heading_rad, target)
}

/// Paper 000 §2, eq. (3): X_{k+1} = X_k + Δt·[v cos(θ_k + ωΔt), v sin(θ_k + ωΔt), ω]ᵀ.
/// The heading turns first, then the UAV moves along the new heading.
pub fn unicycle_step(pose: Pose, control: Control, dt_s: f64) -> Pose {
    let (position, heading_rad) =
        pure::unicycle(pose.position, pose.heading_rad, control.speed_mps, control.turn_rate_radps, dt_s);
    Pose { position, heading_rad }
}

/// Flies toward `target`: turn rate = gain × heading error; the speed falls linearly from
/// `cruise` at no error to `slow` at `slow_error` and beyond, so a UAV that must turn hard
/// turns tighter instead of overshooting (the control phase clamps both to the limits).
pub fn track_waypoint(pose: Pose, target: DVec2, cruise: f64, slow: f64, gain: f64, slow_error: f64) -> ControlCommand {
    let (speed_mps, turn_rate_radps) =
        pure::waypoint_command(pose.position, pose.heading_rad, target, cruise, slow, gain, slow_error);
    ControlCommand { speed_mps, turn_rate_radps }
}

/// Pure pursuit (Coulter 1992): the turn rate that flies the circle through `target` tangent
/// to the current heading, ω = 2·v·sin α / d, with α the heading error to the target and d its
/// distance. The control phase clamps ω to the limits of eq. (3); a target on the UAV is 0.
pub fn pure_pursuit_turn_rate(pose: Pose, target: DVec2, speed: f64) -> f64 {
    pure::pure_pursuit_turn_rate(pose.position, pose.heading_rad, target, speed)
}

/// The pose after flying `t` seconds at speed `v` and constant yaw rate `omega` (positive =
/// left) from `pose`: paper 003 eq. (6), the chord along the mean heading (see
/// [`sortie_algorithms::kinematics::arc_end`]).
pub fn arc_end(pose: Pose, v: f64, omega: f64, t: f64) -> Pose {
    let (position, heading_rad) = pure::arc_end(pose.position, pose.heading_rad, v, omega, t);
    Pose { position, heading_rad }
}

/// The constant-rate arc from `pose` through `target` at speed `v`: (ω, t) with the chord
/// at the mean heading (ωt/2 = the heading error η₀, chord = d), `None` when the target lies
/// straight behind. Straight ahead gives ω = 0, t = d/v.
pub fn arc_through(pose: Pose, v: f64, target: DVec2) -> Option<(f64, f64)> {
    pure::arc_through(pose.position, pose.heading_rad, v, target)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, h: f64) -> Pose {
        Pose { position: DVec2::new(x, y), heading_rad: h }
    }

    /// The components in, the same numbers out as the pure functions.
    #[test]
    fn the_pose_forms_are_the_pure_ones() {
        let p = pose(3.0, -2.0, 0.7);
        let target = DVec2::new(40.0, 25.0);
        let step = unicycle_step(p, Control { speed_mps: 10.0, turn_rate_radps: 0.5 }, 0.1);
        assert_eq!((step.position, step.heading_rad), pure::unicycle(p.position, p.heading_rad, 10.0, 0.5, 0.1));
        let arc = arc_end(p, 50.0, 0.05, 40.0);
        assert_eq!((arc.position, arc.heading_rad), pure::arc_end(p.position, p.heading_rad, 50.0, 0.05, 40.0));
        let command = track_waypoint(p, target, 12.0, 4.0, 2.0, 1.0);
        let expected = pure::waypoint_command(p.position, p.heading_rad, target, 12.0, 4.0, 2.0, 1.0);
        assert_eq!((command.speed_mps, command.turn_rate_radps), expected);
        assert_eq!(heading_error_to(p, target), pure::heading_error(p.position, p.heading_rad, target));
        assert_eq!(
            pure_pursuit_turn_rate(p, target, 10.0),
            pure::pure_pursuit_turn_rate(p.position, 0.7, target, 10.0)
        );
        assert_eq!(arc_through(p, 50.0, target), pure::arc_through(p.position, p.heading_rad, 50.0, target));
    }
}
