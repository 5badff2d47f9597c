//! The free space over the world: [`InflatedObstacles`], the one implementation of
//! `sortie_algorithms::space`'s [`FreeSpace`] and [`Clearance`] (re-exported here), wraps
//! the physics world's static obstacle queries. Planner cores take `&impl FreeSpace`.

use glam::DVec2;
pub use sortie_algorithms::space::{Clearance, FreeSpace};

use sortie_algorithms::geometry::boxes_meet;
use sortie_algorithms::regions::distance_to_segment;

use crate::physics::{Footprint, ObstacleQuery};

/// The world's obstacles inflated by `margin` (e.g. safety distance + body radius), inside
/// `lo`–`hi` (the bounds shrunk by the body radius).
pub struct InflatedObstacles<'a> {
    obstacles: ObstacleQuery<'a>,
    margin: f64,
    lo: DVec2,
    hi: DVec2,
    /// The obstacles' footprints when there are few (at most [`PREFILTER_MAX`]): a segment
    /// whose swept box meets none of them, or only circles it keeps clear of, is clear
    /// without the BVH walk.
    footprints: Option<Vec<Footprint>>,
}

/// Up to this many obstacles, [`InflatedObstacles::segment_clear`] scans their footprints first.
pub const PREFILTER_MAX: usize = 64;

impl<'a> InflatedObstacles<'a> {
    pub fn new(obstacles: ObstacleQuery<'a>, margin: f64, lo: DVec2, hi: DVec2) -> Self {
        let footprints = obstacles.footprints_if_at_most(PREFILTER_MAX);
        Self { obstacles, margin, lo, hi, footprints }
    }

    /// Whether `p` is at least `extra` inside the bounds.
    fn inside(&self, p: DVec2, extra: f64) -> bool {
        p.x >= self.lo.x + extra && p.y >= self.lo.y + extra && p.x <= self.hi.x - extra && p.y <= self.hi.y - extra
    }

    /// Whether the disc of radius `r` swept from `a` to `b` touches no obstacle, from the
    /// footprints: `Some(true)` clear, `Some(false)` it touches a circle, `None` when only
    /// the BVH query can tell (a polygon's box is in reach, or no footprints are kept). A
    /// circle is touched when the segment comes within r + its radius of the centre, as the
    /// swept disc's exact test has it.
    fn quick_answer(&self, a: DVec2, b: DVec2, r: f64) -> Option<bool> {
        let swept = (a.min(b) - DVec2::splat(r), a.max(b) + DVec2::splat(r));
        let mut unsure = false;
        for f in self.footprints.as_ref()?.iter().filter(|f| boxes_meet(swept, (f.lo, f.hi))) {
            match f.disc {
                Some(d) if distance_to_segment(d.center, a, b) <= r + d.radius => return Some(false),
                Some(_) => {}
                None => unsure = true,
            }
        }
        (!unsure).then_some(true)
    }
}

impl FreeSpace for InflatedObstacles<'_> {
    fn segment_free(&self, a: DVec2, b: DVec2) -> bool {
        self.segment_clear(a, b, 0.0)
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }
}

impl Clearance for InflatedObstacles<'_> {
    fn clearance(&self, p: DVec2) -> f64 {
        self.obstacles.nearest(p, f64::MAX).map_or(f64::INFINITY, |(_, d, _)| d)
    }
    fn segment_clear(&self, a: DVec2, b: DVec2, extra: f64) -> bool {
        // `extra` (an arc chord's sagitta) widens the check on both sides: the arc may bulge
        // past its chord's ends toward the bounds as toward an obstacle.
        let r = self.margin + extra;
        self.inside(a, extra)
            && self.inside(b, extra)
            && self.quick_answer(a, b, r).unwrap_or_else(|| self.obstacles.segment_clear(a, b, r))
    }

    /// From the footprints: the disc's box, grown by `extra`, inside the bounds, and every
    /// obstacle beyond reach: a circle's centre farther than `reach` + margin + `extra` + its
    /// radius (so [`quick_answer`](Self::quick_answer)'s distance test is false for every
    /// such segment), a polygon's box apart from the disc's box grown by margin + `extra`
    /// (so it meets no such segment's swept box). Both with [`DISC_SLACK`] to spare.
    fn disc_clear(&self, centre: DVec2, reach: f64, extra: f64) -> bool {
        let Some(footprints) = self.footprints.as_ref() else { return false };
        let reach = reach * (1.0 + DISC_SLACK) + DISC_SLACK;
        let r = self.margin + extra;
        let (lo, hi) = (centre - DVec2::splat(reach), centre + DVec2::splat(reach));
        if !(self.inside(lo, extra) && self.inside(hi, extra)) {
            return false;
        }
        let grown = (lo - DVec2::splat(r), hi + DVec2::splat(r));
        footprints.iter().all(|f| match f.disc {
            Some(d) => centre.distance(d.center) > (reach + r + d.radius) * (1.0 + DISC_SLACK),
            None => !boxes_meet(grown, (f.lo, f.hi)),
        })
    }
}

/// The relative (and, on the reach, absolute in metres) slack of
/// [`InflatedObstacles::disc_clear`]: far above the rounding of the chord ends' rotation
/// and of the distance tests, so its `true` never contradicts a chord's own answer.
const DISC_SLACK: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use glam::DVec2;
    use sortie_engine::geometry::ObstacleShape;

    use super::*;
    use crate::physics::PhysicsWorld;

    /// The quick footprint tests never change an answer: segments of every length and
    /// margin, near, through and far from circles, rectangles and a polygon, answer as the
    /// BVH query alone does (`footprints` dropped), and both kinds of answer occur.
    /// A circle, a rotated rectangle and a polygon in a 1 km square.
    fn mixed_world() -> PhysicsWorld {
        PhysicsWorld::new(&[
            ObstacleShape::Circle { center: DVec2::new(300.0, 300.0), radius: 60.0 },
            ObstacleShape::Rect { center: DVec2::new(700.0, 200.0), half_extents: DVec2::new(50.0, 20.0), angle: 0.6 },
            ObstacleShape::Polygon {
                points: vec![DVec2::new(500.0, 600.0), DVec2::new(620.0, 640.0), DVec2::new(540.0, 760.0)],
            },
        ])
    }

    /// The world's free space with a 5 m margin: with its footprints (fast) and without
    /// (exact: the BVH query alone).
    fn fast_and_exact(world: &PhysicsWorld) -> (InflatedObstacles<'_>, InflatedObstacles<'_>) {
        let (lo, hi) = (DVec2::ZERO, DVec2::splat(1000.0));
        let fast = InflatedObstacles::new(world.obstacles(), 5.0, lo, hi);
        let exact = InflatedObstacles { footprints: None, ..InflatedObstacles::new(world.obstacles(), 5.0, lo, hi) };
        (fast, exact)
    }

    #[test]
    fn the_footprint_tests_answer_as_the_exact_query() {
        let world = mixed_world();
        let (fast, exact) = fast_and_exact(&world);
        assert!(fast.footprints.is_some());
        let mut rng = sortie_engine::rng::RandomStream::for_uav(7, 0, "prefilter-test");
        let (mut clear, mut blocked) = (0, 0);
        for _ in 0..20_000 {
            let a = DVec2::new(rng.uniform(0.0, 1000.0), rng.uniform(0.0, 1000.0));
            let reach = rng.uniform(0.0, 300.0);
            let b = a + DVec2::new(rng.uniform(-reach, reach), rng.uniform(-reach, reach));
            let extra = rng.uniform(0.0, 3.0);
            let answer = exact.segment_clear(a, b, extra);
            assert_eq!(fast.segment_clear(a, b, extra), answer, "{a} → {b}, extra {extra}");
            if answer { clear += 1 } else { blocked += 1 }
        }
        assert!(clear > 1000 && blocked > 1000, "{clear} clear, {blocked} blocked");
    }

    /// An arc's one test never contradicts its chords': wherever `disc_clear` says clear,
    /// every chord between points on the circle (and on its rim, the rounding the rotation
    /// leaves) is clear by the exact query, for circles passing near and far from circles,
    /// a rectangle, a polygon and the bounds; and it does say clear for some of them.
    #[test]
    fn a_clear_disc_has_only_clear_chords() {
        let world = mixed_world();
        let (fast, exact) = fast_and_exact(&world);
        assert!(!exact.disc_clear(DVec2::splat(500.0), 1.0, 0.0), "without footprints it says nothing");
        let mut rng = sortie_engine::rng::RandomStream::for_uav(7, 0, "disc-test");
        let (mut said_clear, mut chords) = (0, 0);
        for _ in 0..5_000 {
            let centre = DVec2::new(rng.uniform(-50.0, 1050.0), rng.uniform(-50.0, 1050.0));
            let rho = rng.uniform(1.0, 150.0);
            let extra = rng.uniform(0.0, 3.0);
            if !fast.disc_clear(centre, rho, extra) {
                continue;
            }
            said_clear += 1;
            for _ in 0..8 {
                let at = |t: f64| centre + DVec2::new(libm::cos(t), libm::sin(t)) * rho * (1.0 + 1e-13);
                let (a, b) = (at(rng.uniform(0.0, 6.3)), at(rng.uniform(0.0, 6.3)));
                assert!(exact.segment_clear(a, b, extra), "disc {centre} ρ {rho}: chord {a} → {b} is not clear");
                chords += 1;
            }
        }
        assert!(said_clear > 500, "{said_clear} discs said clear ({chords} chords checked)");
    }
}
