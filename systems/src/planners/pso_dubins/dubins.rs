//! Dubins curves (paper 000 §3.3) through the `dubins_paths` crate, built with its `libm`
//! feature so every transcendental goes through libm.
//!
//! Library pitfall (docs/library_pitfalls.md): `dubins_paths` 3.3 tests a word's feasibility exactly, so a word whose straight
//! part is exactly zero can be rejected by a 1e-16 rounding error and a much longer word wins
//! ((0,0,0) → (100,100,π/2), ρ = 100: RSL 785.40 instead of LSL 157.08). [`word`] retries a
//! rejected word at ρ·(1 − 1e-12), which turns such a rounding-level negative p² positive
//! while changing the radius by one part in 10¹².

use dubins_paths::PathType;
use dubins_paths::f64::{DubinsPath, PosRot};
use glam::DVec2;
use sortie_engine::components::Pose;

/// The paper's four words (turn directions ξ_s, ξ_g ∈ {−1, 1} at each end).
pub const CSC: [PathType; 4] = [PathType::LSL, PathType::LSR, PathType::RSL, PathType::RSR];

/// Relative shrink of ρ for the retry of a rejected word.
const RETRY_SHRINK: f64 = 1e-12;

fn pr(q: Pose) -> PosRot {
    PosRot::from_floats(q.position.x, q.position.y, q.heading_rad)
}

/// The word from ξ_s, ξ_g (+1 = left, −1 = right), eq. for the circle centres of §3.3.
pub fn word_from_turns(xi_s: f64, xi_g: f64) -> PathType {
    match (xi_s >= 0.0, xi_g >= 0.0) {
        (true, true) => PathType::LSL,
        (true, false) => PathType::LSR,
        (false, true) => PathType::RSL,
        (false, false) => PathType::RSR,
    }
}

/// One word from `q0` to `q1` with radius `rho`, or `None` when the word is infeasible.
pub fn word(q0: Pose, q1: Pose, rho: f64, w: PathType) -> Option<DubinsPath> {
    DubinsPath::new(pr(q0), pr(q1), rho, w)
        .or_else(|_| DubinsPath::new(pr(q0), pr(q1), rho * (1.0 - RETRY_SHRINK), w))
        .ok()
}

/// The shortest of `words`.
pub fn shortest(q0: Pose, q1: Pose, rho: f64, words: &[PathType]) -> Option<DubinsPath> {
    words.iter().filter_map(|w| word(q0, q1, rho, *w)).min_by(|a, b| a.length().total_cmp(&b.length()))
}

/// The pose at arc length `s` along `path` (clamped to its length).
pub fn pose_at(path: &DubinsPath, s: f64) -> Pose {
    let q = path.sample(s.clamp(0.0, path.length()));
    Pose { position: DVec2::new(q.x(), q.y()), heading_rad: q.rot() }
}

/// Signed curvature at arc length `s`: +1/ρ on left arcs, −1/ρ on right arcs, 0 on straights.
pub fn curvature_at(path: &DubinsPath, s: f64) -> f64 {
    let seg = path.path_type.to_segment_types();
    let mut acc = 0.0;
    for (i, t) in seg.iter().enumerate() {
        acc += path.segment_length(i);
        if s <= acc || i == 2 {
            return match t {
                dubins_paths::SegmentType::L => 1.0 / path.rho,
                dubins_paths::SegmentType::R => -1.0 / path.rho,
                dubins_paths::SegmentType::S => 0.0,
            };
        }
    }
    0.0
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use super::*;

    fn q(x: f64, y: f64, h: f64) -> Pose {
        Pose { position: DVec2::new(x, y), heading_rad: h }
    }

    /// The library pitfall's case (docs/library_pitfalls.md): the quarter circle is LSL with p = 0, length πρ/2 = 157.08.
    #[test]
    fn quarter_circle_is_not_lost_to_rounding() {
        let (a, b) = (q(0.0, 0.0, 0.0), q(100.0, 100.0, FRAC_PI_2));
        let path = shortest(a, b, 100.0, &CSC).unwrap();
        assert_eq!(path.path_type, PathType::LSL);
        // 1e-4: the crate's angle arithmetic leaves ~1e-8 relative; the trap is 785.40.
        assert!((path.length() - 50.0 * PI).abs() < 1e-4, "{}", path.length());
        // The trap is real in the pinned crate: unwrapped, it answers RSL. If this starts
        // failing, the crate has fixed it and the retry in `word` can go.
        let raw = DubinsPath::shortest_in(pr(a), pr(b), 100.0, &CSC).unwrap();
        assert_eq!(raw.path_type, PathType::RSL, "dubins_paths no longer loses the quarter circle");
        assert!((raw.length() - 785.398).abs() < 0.01);
    }

    /// Hand-computed from the LSL/RSR formulas: collinear poses give a straight segment of
    /// length d; a U-turn (0,0,0) → (0,2ρ,π) is a half circle (LSL, p = 0) of length πρ.
    #[test]
    fn lengths_match_hand_computed_cases() {
        let straight = shortest(q(0.0, 0.0, 0.0), q(250.0, 0.0, 0.0), 40.0, &CSC).unwrap();
        assert!((straight.length() - 250.0).abs() < 1e-9);
        let uturn = shortest(q(0.0, 0.0, 0.0), q(0.0, 60.0, PI), 30.0, &CSC).unwrap();
        assert!((uturn.length() - 30.0 * PI).abs() < 1e-6, "{}", uturn.length());
        // RSR by hand: (0,0,0) → (100,−100,−π/2), ρ = 50. Right-turn centres (§3.3,
        // ξ = −1) at (0,−50) and (50,−100); the straight is parallel to the centre line, of
        // its length √(50²+50²), heading −π/4; each arc turns π/4: 50·π/4 + √5000 + 50·π/4.
        let rsr = word(q(0.0, 0.0, 0.0), q(100.0, -100.0, -FRAC_PI_2), 50.0, PathType::RSR).unwrap();
        let expect = 50.0 * PI / 4.0 + (50.0f64 * 50.0 * 2.0).sqrt() + 50.0 * PI / 4.0;
        assert!((rsr.length() - expect).abs() < 1e-6, "{} vs {expect}", rsr.length());
    }

    #[test]
    fn sampling_ends_at_the_goal_pose_and_curvature_matches_the_word() {
        let (a, b) = (q(10.0, 20.0, 0.3), q(300.0, 150.0, -1.0));
        let path = shortest(a, b, 35.0, &CSC).unwrap();
        let end = pose_at(&path, path.length());
        assert!((end.position - b.position).length() < 1e-6);
        assert!(crate::kinematics::wrap_angle(end.heading_rad - b.heading_rad).abs() < 1e-9);
        for i in 0..100 {
            let s = path.length() * f64::from(i) / 100.0;
            assert!(curvature_at(&path, s).abs() <= 1.0 / 35.0 + 1e-12);
        }
    }
}
