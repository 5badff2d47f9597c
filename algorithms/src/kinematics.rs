//! Planar kinematics shared by the dynamics and the planner cores: the unicycle step of
//! paper 000 eq. (3), angle wrapping, bearings, pure pursuit and constant-rate arcs. A pose
//! here is its parts, a position and a heading (rad, counter-clockwise from +x); the
//! systems' `kinematics` takes and returns the engine's `Pose` and `ControlCommand` on top.

use glam::DVec2;

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

/// The turn from `heading` at `position` to the bearing of `target`, in (−π, π] (positive =
/// left).
pub fn heading_error(position: DVec2, heading: f64, target: DVec2) -> f64 {
    let to = target - position;
    wrap_angle(libm::atan2(to.y, to.x) - heading)
}

/// Paper 000 §2, eq. (3): X_{k+1} = X_k + Δt·[v cos(θ_k + ωΔt), v sin(θ_k + ωΔt), ω]ᵀ.
/// The heading turns first, then the UAV moves along the new heading. Returns the new
/// (position, heading).
pub fn unicycle(position: DVec2, heading: f64, speed: f64, turn_rate: f64, dt_s: f64) -> (DVec2, f64) {
    let theta = heading + turn_rate * dt_s;
    let step = DVec2::new(libm::cos(theta), libm::sin(theta)) * (speed * dt_s);
    (position + step, wrap_angle(theta))
}

/// Flies toward `target`: turn rate = gain × heading error; the speed falls linearly from
/// `cruise` at no error to `slow` at `slow_error` and beyond, so a UAV that must turn hard
/// turns tighter instead of overshooting. Returns (speed, turn rate), unclamped.
pub fn waypoint_command(
    position: DVec2,
    heading: f64,
    target: DVec2,
    cruise: f64,
    slow: f64,
    gain: f64,
    slow_error: f64,
) -> (f64, f64) {
    let error = heading_error(position, heading, target);
    let t = (error.abs() / slow_error).min(1.0);
    (cruise + (slow - cruise) * t, gain * error)
}

/// Pure pursuit (Coulter 1992): the turn rate that flies the circle through `target` tangent
/// to the current heading, ω = 2·v·sin α / d, with α the heading error to the target and d its
/// distance. A target on the UAV is 0.
pub fn pure_pursuit_turn_rate(position: DVec2, heading: f64, target: DVec2, speed: f64) -> f64 {
    let d = position.distance(target);
    if d < 1e-9 {
        return 0.0;
    }
    2.0 * speed * libm::sin(heading_error(position, heading, target)) / d
}

/// The (position, heading) after flying `t` seconds at speed `v` and constant yaw rate
/// `omega` (positive = left): paper 003 eq. (6). The chord of a constant-rate arc has length
/// (2v/ω)·sin(ωt/2) and lies along the *mean* heading θ + ωt/2; the paper prints the chord's
/// direction as π/2 − θ_k − ωt in its north-clockwise frame, which does not bisect the arc,
/// so the geometric form is used (`arc_end_matches_integrated_flight` checks it). ω = 0 is
/// the straight line.
pub fn arc_end(position: DVec2, heading: f64, v: f64, omega: f64, t: f64) -> (DVec2, f64) {
    let turn = omega * t;
    let chord = if omega.abs() < 1e-12 { v * t } else { 2.0 * v / omega * libm::sin(0.5 * turn) };
    let along = heading + 0.5 * turn;
    (position + DVec2::new(libm::cos(along), libm::sin(along)) * chord, wrap_angle(heading + turn))
}

/// The constant-rate arc from (`position`, `heading`) through `target` at speed `v`: (ω, t)
/// with the chord at the mean heading (ωt/2 = the heading error η₀, chord = d), `None` when
/// the target lies straight behind. Straight ahead gives ω = 0, t = d/v.
pub fn arc_through(position: DVec2, heading: f64, v: f64, target: DVec2) -> Option<(f64, f64)> {
    let d = position.distance(target);
    let eta = heading_error(position, heading, target);
    if d == 0.0 || v <= 0.0 {
        return Some((0.0, 0.0));
    }
    if eta.abs() < 1e-12 {
        return Some((0.0, d / v));
    }
    if eta.abs() >= std::f64::consts::PI - 1e-9 {
        return None;
    }
    let omega = 2.0 * v * libm::sin(eta) / d;
    Some((omega, 2.0 * eta / omega))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORIGIN: DVec2 = DVec2::ZERO;

    /// Pure pursuit's circle passes through the target: flying ω = 2v·sin α / d for the
    /// circle's arc length reaches it.
    #[test]
    fn pure_pursuit_arc_reaches_its_target() {
        let (target, v) = (DVec2::new(40.0, 25.0), 10.0);
        let omega = pure_pursuit_turn_rate(ORIGIN, 0.3, target, v);
        let alpha = heading_error(ORIGIN, 0.3, target);
        let radius = v / omega.abs();
        let arc = 2.0 * alpha.abs() * radius;
        let (end, _) = arc_end(ORIGIN, 0.3, v, omega, arc / v);
        assert!(end.distance(target) < 1e-9, "{end:?}");
        assert_eq!(pure_pursuit_turn_rate(ORIGIN, 0.3, ORIGIN, v), 0.0);
        // Straight ahead: no turn.
        assert!(pure_pursuit_turn_rate(ORIGIN, 0.0, DVec2::new(30.0, 0.0), v).abs() < 1e-15);
    }

    /// Paper 000 eq. (3) by hand: θ=0, v=10, ω=0.5, Δt=0.1 → θ' = 0.05,
    /// x' = 10·0.1·cos 0.05, y' = 10·0.1·sin 0.05.
    #[test]
    fn unicycle_matches_paper_000_equation_3() {
        let (position, heading) = unicycle(ORIGIN, 0.0, 10.0, 0.5, 0.1);
        assert!((heading - 0.05).abs() < 1e-15);
        assert!((position.x - libm::cos(0.05)).abs() < 1e-15);
        assert!((position.y - libm::sin(0.05)).abs() < 1e-15);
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
    fn the_command_turns_toward_the_target_and_slows_for_large_errors() {
        let ahead = waypoint_command(ORIGIN, 0.0, DVec2::new(10.0, 0.0), 12.0, 4.0, 2.0, 1.0);
        assert_eq!(ahead, (12.0, 0.0));
        let (speed, turn) = waypoint_command(ORIGIN, 0.0, DVec2::new(10.0, 10.0), 12.0, 4.0, 2.0, 1.0);
        assert!(turn > 0.0 && speed < 12.0 && speed > 4.0);
        let (speed, turn) = waypoint_command(ORIGIN, 0.0, DVec2::new(-10.0, -0.1), 12.0, 4.0, 2.0, 1.0);
        assert!(turn < 0.0 && speed == 4.0);
    }

    /// Eq. (6) against many small unicycle steps: the chord form lands where the flight does.
    #[test]
    fn arc_end_matches_integrated_flight() {
        let (start, start_heading) = (DVec2::new(3.0, -2.0), 0.7);
        for &omega in &[0.0, 0.05, -0.03, 0.2] {
            let t = 40.0;
            let n = 400_000;
            let mut p = start;
            let (mut heading, dt) = (start_heading, t / n as f64);
            for _ in 0..n {
                // Midpoint rule: exact for a constant rate up to O(dt²).
                let mid = heading + 0.5 * omega * dt;
                p += DVec2::new(libm::cos(mid), libm::sin(mid)) * (50.0 * dt);
                heading += omega * dt;
            }
            let (end, end_heading) = arc_end(start, start_heading, 50.0, omega, t);
            assert!(end.distance(p) < 1e-6, "ω {omega}: {end:?} vs {p:?}");
            assert!((end_heading - wrap_angle(heading)).abs() < 1e-9);
        }
    }

    #[test]
    fn the_arc_through_a_target_ends_on_it() {
        for target in [DVec2::new(1000.0, 200.0), DVec2::new(-50.0, 900.0), DVec2::new(800.0, -600.0)] {
            let (omega, t) = arc_through(ORIGIN, 0.3, 50.0, target).expect("not straight behind");
            assert!(t > 0.0);
            assert!(arc_end(ORIGIN, 0.3, 50.0, omega, t).0.distance(target) < 1e-6);
        }
        assert_eq!(arc_through(ORIGIN, 0.0, 50.0, DVec2::new(500.0, 0.0)), Some((0.0, 10.0)));
        assert_eq!(arc_through(ORIGIN, 0.0, 50.0, DVec2::new(-500.0, 0.0)), None);
    }
}
