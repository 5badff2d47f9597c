//! Formation geometry (paper 004 §2.4): offsets in the leader's frame, leg headings and slots. Pure.

use glam::DVec2;

/// A follower's offset in the frame of the leader at `leader` heading `leader_heading`, from
/// the initial positions: the leader's initial heading is the formation's forward axis
/// (§2.4.1, "a specific shape dictated by the initial position of the UAVs").
pub fn offset_in_leader_frame(leader: DVec2, leader_heading: f64, follower: DVec2) -> DVec2 {
    rotate(follower - leader, -leader_heading)
}

/// The heading θ from waypoint u to waypoint v, by atan2: eq. (2.17)'s arccos of the x
/// component gives |θ| and loses the sign for legs heading in −y. `fallback` when u = v.
pub fn leg_heading(u: DVec2, v: DVec2, fallback: f64) -> f64 {
    let w = v - u;
    if w.length_squared() == 0.0 { fallback } else { libm::atan2(w.y, w.x) }
}

/// The follower's waypoint: its offset rotated by θ (eq. 2.14) and translated to the
/// leader's waypoint u.
pub fn slot(u: DVec2, theta: f64, offset: DVec2) -> DVec2 {
    u + rotate(offset, theta)
}

fn rotate(v: DVec2, theta: f64) -> DVec2 {
    let (s, c) = (libm::sin(theta), libm::cos(theta));
    DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn offsets_are_kept_through_a_turn() {
        // A V: leader at the tip heading +x, followers behind on both sides.
        let leader = DVec2::new(10.0, 10.0);
        let left = offset_in_leader_frame(leader, 0.0, DVec2::new(0.0, 20.0));
        let right = offset_in_leader_frame(leader, 0.0, DVec2::new(0.0, 0.0));
        assert_eq!((left, right), (DVec2::new(-10.0, 10.0), DVec2::new(-10.0, -10.0)));
        // Heading +y (a left turn): "behind" is now −y and "left" is −x.
        let u = DVec2::new(50.0, 50.0);
        let s = slot(u, FRAC_PI_2, left);
        assert!((s - DVec2::new(40.0, 40.0)).length() < 1e-12, "{s}");
        // The offset is in the leader's frame: with the leader starting at heading π/2 the
        // same world positions give rotated offsets.
        let turned = offset_in_leader_frame(leader, FRAC_PI_2, DVec2::new(0.0, 20.0));
        assert!((turned - DVec2::new(10.0, 10.0)).length() < 1e-12);
    }

    #[test]
    fn leg_heading_keeps_the_sign_eq_2_17_loses() {
        let (u, down) = (DVec2::ZERO, DVec2::new(1.0, -1.0));
        let theta = leg_heading(u, down, 0.0);
        assert!((theta + PI / 4.0).abs() < 1e-12);
        // Eq. (2.17): θ = arccos(Δx / |w|) = +π/4 for the same leg.
        let eq_2_17 = libm::acos(down.x / down.length());
        assert!((eq_2_17 - PI / 4.0).abs() < 1e-12);
        assert_eq!(leg_heading(u, u, 0.7), 0.7);
    }
}
