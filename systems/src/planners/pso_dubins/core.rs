//! The bake of paper 000 §3: RRT → greedy pruning → Dubins curves → PSO, and the baselines.
//! Pure: no bevy; the free space comes in through [`FreeSpace`].

use dubins_paths::PathType;
use dubins_paths::f64::DubinsPath;
use glam::DVec2;
use sortie_engine::rng::RandomStream;

use super::bspline::{REPAIR, control_points, sample_clamped_cubic};
use super::dubins::{CSC, shortest, word, word_from_turns};
use sortie_engine::components::Pose;
use super::params::{Method, PsoDubinsParams, WordChoice};
use super::rrt::{RrtSettings, TreeOutcome, length, prune, rrt, rrt_star};
use super::track::Track;
use crate::kinematics::wrap_angle;
use crate::optim::{BoxProblem, Budget, OptimStatus, Optimiser, Pso};
use crate::space::{Clearance, FreeSpace};


/// Everything the bake produced.
#[derive(Debug, Clone)]
pub struct Baked {
    pub rrt: Vec<DVec2>,
    pub pruned: Vec<DVec2>,
    /// The path flown.
    pub track: Track,
    /// Dense samples of the flown path, for recording.
    pub flown_preview: Vec<DVec2>,
    /// PSO's global best per iteration (DubinsPso only).
    pub convergence: Vec<f64>,
    pub evaluations: u64,
}

/// A bake that could not produce a path: data for the replay, not a panic.
#[derive(Debug, Clone, PartialEq)]
pub struct BakeFailure {
    pub stage: &'static str,
    pub detail: String,
}

/// Infeasible fitness values start here, above any feasible length (paper 000 §3.4 says the
/// fitness is L_total "provided the path remains collision-free"; sortie's penalty keeps every
/// infeasible particle worse than every feasible one: `PENALTY + violations`).
pub const PENALTY: f64 = 1e12;

/// Arc chords are checked with the margin grown by their sagitta; this angle bounds it.
const CHORD_ANGLE: f64 = 0.25;

/// The bake. `r_min` is the UAV's minimum turning radius at cruise speed.
pub fn bake(
    space: &(impl FreeSpace + Clearance),
    start: Pose,
    goal: Pose,
    r_min: f64,
    params: &PsoDubinsParams,
    rng: &mut RandomStream,
) -> Result<Baked, BakeFailure> {
    let settings = RrtSettings {
        step: params.rrt_step,
        goal_bias: params.rrt_goal_bias,
        max_samples: params.rrt_max_samples,
        goal_tolerance: params.rrt_goal_tolerance,
    };
    let tree = match params.method {
        Method::RrtStar | Method::RrtStarRaw => {
            rrt_star(space, start.position, goal.position, &settings, params.rrt_star_radius, rng)
        }
        _ => rrt(space, start.position, goal.position, &settings, rng),
    };
    let raw = match tree {
        TreeOutcome::Found { path, .. } => path,
        TreeOutcome::NoPath { samples, nodes } => {
            return Err(BakeFailure {
                stage: "rrt",
                detail: format!("no path to the goal within {samples} samples ({nodes} tree nodes)"),
            });
        }
    };
    let pruned = prune(space, &raw);
    let (track, convergence, evaluations) = match params.method {
        Method::Rrt => (Track::polyline(raw.clone()), Vec::new(), 0),
        Method::Pruned => (Track::polyline(pruned.clone()), Vec::new(), 0),
        Method::BSpline | Method::RrtStar => (bspline_track(space, &pruned, start, goal, r_min)?, Vec::new(), 0),
        Method::BSplineRaw | Method::RrtStarRaw => (bspline_track(space, &raw, start, goal, r_min)?, Vec::new(), 0),
        Method::DubinsPso => {
            let (segments, history, evals) = dubins_pso(space, &pruned, start, goal, r_min, params, rng)?;
            (Track::Dubins(segments), history, evals)
        }
    };
    let flown_preview = track.sample(5.0).into_iter().map(|q| q.position).collect();
    Ok(Baked { rrt: raw, pruned, track, flown_preview, convergence, evaluations })
}

fn bspline_track(
    space: &impl Clearance,
    pruned: &[DVec2],
    start: Pose,
    goal: Pose,
    r_min: f64,
) -> Result<Track, BakeFailure> {
    for (multiplicity, spacing) in REPAIR {
        let handle = r_min.min(spacing);
        let c = control_points(pruned, start.heading_rad, goal.heading_rad, handle, multiplicity, spacing);
        let n = ((length(&c) / 2.0).ceil() as usize).max(8);
        let pts = sample_clamped_cubic(&c, n);
        if pts.windows(2).all(|w| space.segment_clear(w[0], w[1], 0.0)) {
            return Ok(Track::polyline(pts));
        }
    }
    Err(BakeFailure {
        stage: "bspline",
        detail: "the smoothed curve stays inside the safety margin even with control points 3 m apart".into(),
    })
}

/// Decision vector layout (paper 000 §3.4): for each intermediate pose i = 2..N'−1, (r, φ, δ):
/// position P_i + r(cos φ, sin φ) with r ≤ R_p,i, heading = direction to the next waypoint
/// plus δ, |δ| ≤ window; then for each curve j, (ξ_s, ξ_g, R): the turn directions (PSO
/// word choice only) and the radius in [lo·r_min, hi·r_min].
struct DecisionLayout {
    inner: usize,
    pso_words: bool,
    /// Inner waypoint i's base heading, toward the next pruned waypoint (the same for
    /// every particle, so computed once).
    headings: Vec<f64>,
}

impl DecisionLayout {
    fn per_curve(&self) -> usize {
        if self.pso_words { 3 } else { 1 }
    }
    fn dims(&self) -> usize {
        3 * self.inner + self.per_curve() * (self.inner + 1)
    }
}

fn heading_to(a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    libm::atan2(d.y, d.x)
}

/// The curves a particle encodes, in order; `None` marks an infeasible word. `poses` is
/// scratch space (reused across particles: the fitness allocates nothing).
fn decode<'a>(
    x: &'a [f64],
    l: &'a DecisionLayout,
    pruned: &[DVec2],
    (start, goal): (Pose, Pose),
    words: &'a [PathType],
    poses: &'a mut Vec<Pose>,
) -> impl Iterator<Item = Option<DubinsPath>> + 'a {
    poses.clear();
    poses.push(start);
    for i in 0..l.inner {
        let (r, phi, delta) = (x[3 * i], x[3 * i + 1], x[3 * i + 2]);
        let base = pruned[i + 1];
        let p = base + DVec2::new(libm::cos(phi), libm::sin(phi)) * r;
        let heading = wrap_angle(l.headings[i] + delta);
        poses.push(Pose { position: p, heading_rad: heading });
    }
    poses.push(goal);
    let off = 3 * l.inner;
    let poses = &*poses;
    (0..=l.inner).map(move |j| {
        let v = &x[off + l.per_curve() * j..off + l.per_curve() * (j + 1)];
        if l.pso_words {
            word(poses[j], poses[j + 1], v[2], word_from_turns(v[0], v[1]))
        } else {
            shortest(poses[j], poses[j + 1], v[0], words)
        }
    })
}

/// Counts the places a curve comes closer than the margin: straights by one swept segment,
/// arcs by chords with the margin grown by the chord's sagitta. The curve is walked from its
/// start pose segment by segment: a straight moves along the heading, an arc rotates the
/// radius vector about its centre by the chord's angle (one sine and cosine an arc) and
/// leaves the heading perpendicular to it, so the whole curve costs three sine–cosine pairs
/// instead of a curve sample per chord.
fn violations(space: &impl Clearance, path: &DubinsPath) -> u32 {
    let rho = path.rho;
    let mut bad = 0;
    let mut p = DVec2::new(path.qi.x(), path.qi.y());
    let mut dir = DVec2::new(libm::cos(path.qi.rot()), libm::sin(path.qi.rot()));
    for (i, seg) in path.path_type.to_segment_types().iter().enumerate() {
        let len = path.segment_length(i);
        let side = match seg {
            dubins_paths::SegmentType::S => {
                let end = p + dir * len;
                bad += u32::from(!space.segment_clear(p, end, 0.0));
                p = end;
                continue;
            }
            dubins_paths::SegmentType::L => 1.0,
            dubins_paths::SegmentType::R => -1.0,
        };
        let angle = len / rho;
        let n = (angle / CHORD_ANGLE).ceil().max(1.0);
        let (r_sin, r_cos) = (libm::sin(side * angle / n), libm::cos(side * angle / n));
        // ρ(1 − cos(step/2)), cos(step/2) = √((1 + cos step) / 2) for a step ≤ CHORD_ANGLE < π.
        let sagitta = rho * (1.0 - ((1.0 + r_cos) * 0.5).sqrt());
        // The centre lies ρ to the left (L) or right (R) of the heading.
        let centre = p + dir.perp() * (side * rho);
        let mut radial = p - centre;
        // Every chord's ends lie on the circle: one test for all of them when nothing is near.
        let all_clear = space.disc_clear(centre, rho, sagitta);
        for _ in 0..n as usize {
            radial = DVec2::new(r_cos * radial.x - r_sin * radial.y, r_sin * radial.x + r_cos * radial.y);
            let b = centre + radial;
            bad += u32::from(!all_clear && !space.segment_clear(p, b, sagitta));
            p = b;
        }
        dir = radial.perp() * (side / rho);
    }
    bad
}

type DubinsOutcome = (Vec<DubinsPath>, Vec<f64>, u64);

fn dubins_pso(
    space: &(impl FreeSpace + Clearance),
    pruned: &[DVec2],
    start: Pose,
    goal: Pose,
    r_min: f64,
    params: &PsoDubinsParams,
    rng: &mut RandomStream,
) -> Result<DubinsOutcome, BakeFailure> {
    let words: Vec<PathType> = if params.allow_ccc { PathType::ALL.to_vec() } else { CSC.to_vec() };
    let inner = pruned.len().saturating_sub(2);
    let headings = (0..inner).map(|i| heading_to(pruned[i + 1], pruned[i + 2])).collect();
    let l = DecisionLayout { inner, pso_words: params.word_choice == WordChoice::Pso, headings };
    let (rlo, rhi) = (params.radius_range.0 * r_min, params.radius_range.1 * r_min);
    let mut bounds = Vec::with_capacity(l.dims());
    for _ in 0..l.inner {
        bounds.extend([
            (0.0, params.position_radius),
            (-std::f64::consts::PI, std::f64::consts::PI),
            (-params.heading_window, params.heading_window),
        ]);
    }
    for _ in 0..=l.inner {
        if l.pso_words {
            bounds.extend([(-1.0, 1.0), (-1.0, 1.0)]);
        }
        bounds.push((rlo, rhi));
    }
    let mut poses = Vec::with_capacity(l.inner + 2);
    let mut fitness = |x: &[f64]| -> f64 {
        let mut bad = 0u32;
        let mut total = 0.0;
        for c in decode(x, &l, pruned, (start, goal), &words, &mut poses) {
            match c {
                None => bad += 1_000,
                Some(c) => {
                    total += c.length();
                    bad += violations(space, &c);
                }
            }
        }
        if bad > 0 { PENALTY + f64::from(bad) } else { total }
    };
    // Seed particle: the pruned waypoints unmoved, headings toward the next waypoint,
    // radius r_min, and (for PSO words) the turn directions of the shortest word.
    let mut seed = Vec::with_capacity(l.dims());
    for _ in 0..l.inner {
        seed.extend([0.0, 0.0, 0.0]);
    }
    let seed_poses: Vec<Pose> = std::iter::once(start)
        .chain((0..l.inner).map(|i| Pose { position: pruned[i + 1], heading_rad: l.headings[i] }))
        .chain(std::iter::once(goal))
        .collect();
    for j in 0..=l.inner {
        if l.pso_words {
            let w = shortest(seed_poses[j], seed_poses[j + 1], rlo, &words).map_or(PathType::LSL, |c| c.path_type);
            let (xs, xg) = match w {
                PathType::LSL => (1.0, 1.0),
                PathType::LSR => (1.0, -1.0),
                PathType::RSL => (-1.0, 1.0),
                _ => (-1.0, -1.0),
            };
            seed.extend([xs, xg]);
        }
        seed.push(rlo);
    }
    let pso = Pso { inertia: params.inertia, c1: params.c1, c2: params.c2 };
    let budget = Budget { population: params.particles, iterations: params.iterations };
    let result = pso.minimise(&mut fitness, BoxProblem { bounds: &bounds, seeds: &[seed] }, budget, rng);
    if result.status == OptimStatus::PopulationTooLarge {
        return Err(BakeFailure {
            stage: "pso",
            detail: format!(
                "{} particles × {} dimensions cannot be allocated: lower `particles`",
                params.particles,
                bounds.len()
            ),
        });
    }
    if result.best_value >= PENALTY {
        return Err(BakeFailure {
            stage: "pso",
            detail: format!(
                "no collision-free Dubins path with radius ≥ r_min = {r_min:.1} m after {} evaluations (best has {} violations): the corridor may be too narrow for the turning radius",
                result.evaluations,
                result.best_value - PENALTY
            ),
        });
    }
    let mut poses = Vec::new();
    let curves: Vec<DubinsPath> = decode(&result.best, &l, pruned, (start, goal), &words, &mut poses)
        .map(|c| c.expect("best particle is feasible"))
        .collect();
    Ok((curves, result.curve, result.evaluations))
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;

    use super::*;
    use crate::planners::pso_dubins::dubins::pose_at;

    /// A space with no obstacles that records every segment it is asked about.
    #[derive(Default)]
    struct Recorder {
        segments: RefCell<Vec<(DVec2, DVec2, f64)>>,
    }

    impl Clearance for Recorder {
        fn clearance(&self, _: DVec2) -> f64 {
            f64::INFINITY
        }
        fn segment_clear(&self, a: DVec2, b: DVec2, extra: f64) -> bool {
            self.segments.borrow_mut().push((a, b, extra));
            true
        }
    }

    /// The chords `violations` checks join points of the curve itself, in order from its
    /// start to its end, CHORD_ANGLE or less of turn apart, each widened by its sagitta: for
    /// every word, left and right turns, short and long arcs.
    #[test]
    fn the_checked_chords_lie_on_the_curve() {
        let q = |x: f64, y: f64, h: f64| Pose { position: DVec2::new(x, y), heading_rad: h };
        let cases = [
            (q(0.0, 0.0, 0.0), q(300.0, 40.0, 2.5), PathType::LSL),
            (q(0.0, 0.0, 0.3), q(-50.0, 20.0, -2.0), PathType::RSR),
            (q(10.0, -20.0, 1.0), q(200.0, 150.0, -1.2), PathType::LSR),
            (q(10.0, -20.0, -1.0), q(90.0, 10.0, 3.0), PathType::RSL),
        ];
        for (a, b, w) in cases {
            let path = word(a, b, 35.0, w).expect("the word exists");
            let space = Recorder::default();
            assert_eq!(violations(&space, &path), 0);
            let segments = space.segments.into_inner();
            assert!(segments.len() >= 3, "{w:?}: {} segments", segments.len());
            assert!(segments[0].0.distance(a.position) < 1e-9);
            assert!(segments.last().unwrap().1.distance(b.position) < 1e-6, "{w:?} ends at the goal");
            for pair in segments.windows(2) {
                assert!(pair[0].1.distance(pair[1].0) < 1e-6, "{w:?}: consecutive chords meet");
            }
            for (from, to, sagitta) in &segments {
                // Each end is on the curve: the nearest of 20 000 samples lies within 0.02 m.
                let nearest = |p: DVec2| {
                    (0..=20_000).map(|k| pose_at(&path, path.length() * f64::from(k) / 20_000.0).position.distance(p)).fold(f64::MAX, f64::min)
                };
                assert!(nearest(*from) < 0.02 && nearest(*to) < 0.02, "{w:?}: {from} → {to}");
                if *sagitta > 0.0 {
                    let chord = from.distance(*to);
                    let turn = 2.0 * libm::asin((chord / 70.0).min(1.0));
                    assert!(turn <= CHORD_ANGLE + 1e-9, "{w:?}: a chord turns {turn}");
                    assert!((sagitta - 35.0 * (1.0 - libm::cos(turn / 2.0))).abs() < 1e-9);
                }
            }
        }
    }
}
