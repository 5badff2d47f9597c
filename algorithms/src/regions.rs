//! Obstacles as plain convex regions (discs and convex polygons) for queries that run
//! millions of times in an optimiser's objective, where building parry shapes per query
//! would dominate: point inside, segment through the interior, and the shortest path around
//! them (a visibility graph). Pure: no bevy, no parry. Paper 001's penalties and its
//! line-of-sight test use the first two; the third is the lower bound its report lacks.

use glam::DVec2;

use crate::geometry::{Disc, Outline, signed_area};

/// A convex obstacle region.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    Disc(Disc),
    /// Counter-clockwise vertices.
    Convex {
        vertices: Vec<DVec2>,
    },
}

impl Region {
    /// The region of a world obstacle grown by `margin` (a disc's radius grows; a polygon's
    /// edges move out by `margin` along their normals, corners stay sharp: a superset of the
    /// rounded offset, so "outside the region" still keeps the margin).
    pub fn from_shape(shape: &(impl Outline + ?Sized), margin: f64) -> Self {
        match shape.as_disc() {
            Some(disc) => Region::Disc(disc.grown(margin)),
            None => {
                let mut vertices = shape.outline(4);
                if signed_area(&vertices) < 0.0 {
                    vertices.reverse();
                }
                Region::Convex { vertices: grow(&vertices, margin) }
            }
        }
    }

    /// The closed axis-aligned box around the region, grown by `pad` on every side: a point
    /// or segment outside it cannot touch the region (a cheap test before the exact one).
    pub fn bounding_box(&self, pad: f64) -> (DVec2, DVec2) {
        let (lo, hi) = match self {
            Region::Disc(Disc { center, radius }) => (*center - DVec2::splat(*radius), *center + DVec2::splat(*radius)),
            Region::Convex { vertices } => {
                vertices.iter().fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                })
            }
        };
        (lo - DVec2::splat(pad), hi + DVec2::splat(pad))
    }

    /// Whether `p` lies strictly inside.
    pub fn contains(&self, p: DVec2) -> bool {
        match self {
            Region::Disc(Disc { center, radius }) => p.distance_squared(*center) < radius * radius,
            Region::Convex { vertices } => edges(vertices).all(|(a, b)| (b - a).perp_dot(p - a) > 0.0),
        }
    }

    /// Whether the segment `a`–`b` passes through the interior (touching the boundary does
    /// not count).
    pub fn segment_hits(&self, a: DVec2, b: DVec2) -> bool {
        match self {
            Region::Disc(Disc { center, radius }) => distance_to_segment(*center, a, b) < *radius,
            Region::Convex { vertices } => {
                // Cyrus–Beck against the open half-planes of the edges: the segment meets the
                // interior iff the parameter interval left is non-empty.
                let d = b - a;
                let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
                for (p, q) in edges(vertices) {
                    let edge = q - p;
                    // Inside: edge × (x − p) > 0; along the segment: num + t·den.
                    let num = edge.perp_dot(a - p);
                    let den = edge.perp_dot(d);
                    let eps = 1e-9 * edge.length() * (1.0 + d.length());
                    if den.abs() <= eps {
                        if num <= eps {
                            return false;
                        }
                    } else {
                        let t = -num / den;
                        if den > 0.0 { lo = lo.max(t) } else { hi = hi.min(t) }
                    }
                }
                hi - lo > 1e-12
            }
        }
    }

    /// Vertices for the visibility graph: a polygon's own, a disc's regular n-gon inscribed
    /// in it (inside the disc, so paths around it are never longer than around the disc).
    fn corners(&self, sides: usize) -> Vec<DVec2> {
        match self {
            Region::Disc(Disc { center, radius }) => (0..sides)
                .map(|i| {
                    let a = core::f64::consts::TAU * i as f64 / sides as f64;
                    *center + DVec2::new(libm::cos(a), libm::sin(a)) * *radius
                })
                .collect(),
            Region::Convex { vertices } => vertices.clone(),
        }
    }

    /// This region as the inscribed polygon the visibility graph avoids.
    fn inscribed(&self, sides: usize) -> Region {
        match self {
            Region::Disc(_) => Region::Convex { vertices: self.corners(sides) },
            convex => convex.clone(),
        }
    }

    /// This region inside a polygon: a disc's regular n-gon circumscribed about it (corners at
    /// r / cos(π/n), and 10⁻⁹ r further, so rounding never puts an edge, tangent to the disc,
    /// inside it), a polygon itself. A path outside it is outside the region.
    fn circumscribed(&self, sides: usize) -> Region {
        match self {
            Region::Disc(Disc { center, radius }) => {
                let grown = Region::Disc(Disc {
                    center: *center,
                    radius: radius * (1.0 + 1e-9) / libm::cos(core::f64::consts::PI / sides as f64),
                });
                Region::Convex { vertices: grown.corners(sides) }
            }
            convex => convex.clone(),
        }
    }
}

fn edges(vertices: &[DVec2]) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    vertices.iter().zip(vertices.iter().cycle().skip(1)).map(|(a, b)| (*a, *b))
}

/// Each edge moved out by `margin`; the new corners where neighbouring moved edges meet.
fn grow(vertices: &[DVec2], margin: f64) -> Vec<DVec2> {
    if margin == 0.0 || vertices.len() < 3 {
        return vertices.to_vec();
    }
    let n = vertices.len();
    let out = |i: usize| {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let normal = (b - a).perp().normalize_or_zero() * -1.0;
        (a + normal * margin, b - a)
    };
    (0..n)
        .map(|i| {
            let (p0, d0) = out((i + n - 1) % n);
            let (p1, d1) = out(i);
            let den = d0.perp_dot(d1);
            if den.abs() < 1e-12 { p1 } else { p0 + d0 * ((p1 - p0).perp_dot(d1) / den) }
        })
        .collect()
}

/// Distance from `p` to the segment `a`–`b`.
pub fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + d * t)
}

/// Sides of the polygon inscribed in each disc for [`shortest_path`]: its perimeter is
/// 0.16 % shorter than the circle's.
pub const INSCRIBED_SIDES: usize = 64;

/// The shortest path from `start` to `goal` around `regions` inside `bounds`, ignoring
/// turning limits: Dijkstra on the visibility graph of the regions' corners (discs as
/// inscribed 64-gons). A lower bound on any path that avoids the true regions and stays in
/// the bounds: the inscribed polygons lie inside the discs. `None` when no path exists
/// (e.g. the start is inside a region).
pub fn shortest_path(
    start: DVec2,
    goal: DVec2,
    regions: &[Region],
    bounds: (DVec2, DVec2),
) -> Option<(f64, Vec<DVec2>)> {
    let blockers: Vec<Region> = regions.iter().map(|r| r.inscribed(INSCRIBED_SIDES)).collect();
    visibility_path(start, goal, &blockers, bounds)
}

/// The shortest path from `start` to `goal` that never enters `regions` (touching a boundary
/// allowed) inside `bounds`: [`shortest_path`]'s graph on polygons circumscribed about the
/// discs instead of inscribed in them, so every segment of the result is clear of the true
/// regions (at most 0.12 % longer than the bound for 64 sides). `None` when no such path
/// exists (the start or the goal inside a polygon, or no way through).
pub fn clear_path(start: DVec2, goal: DVec2, regions: &[Region], bounds: (DVec2, DVec2)) -> Option<(f64, Vec<DVec2>)> {
    let blockers: Vec<Region> = regions.iter().map(|r| r.circumscribed(INSCRIBED_SIDES)).collect();
    visibility_path(start, goal, &blockers, bounds)
}

/// Dijkstra on the visibility graph of `blockers`' corners (inside `bounds`) plus start and
/// goal.
fn visibility_path(
    start: DVec2,
    goal: DVec2,
    blockers: &[Region],
    bounds: (DVec2, DVec2),
) -> Option<(f64, Vec<DVec2>)> {
    let inside = |p: DVec2| p.x >= bounds.0.x && p.y >= bounds.0.y && p.x <= bounds.1.x && p.y <= bounds.1.y;
    let mut nodes = vec![start, goal];
    nodes.extend(blockers.iter().flat_map(|r| r.corners(0)).filter(|p| inside(*p)));
    let visible = |a: DVec2, b: DVec2| !blockers.iter().any(|r| r.segment_hits(a, b));
    if blockers.iter().any(|r| r.contains(start) || r.contains(goal)) {
        return None;
    }
    let n = nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut done = vec![false; n];
    dist[0] = 0.0;
    // O(n²) Dijkstra: n is a few hundred at most here.
    while let Some(u) = (0..n).filter(|&i| !done[i] && dist[i].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
    {
        if u == 1 {
            break;
        }
        done[u] = true;
        for v in 0..n {
            if !done[v] && v != u {
                let d = dist[u] + nodes[u].distance(nodes[v]);
                if d < dist[v] && visible(nodes[u], nodes[v]) {
                    dist[v] = d;
                    prev[v] = u;
                }
            }
        }
    }
    if !dist[1].is_finite() {
        return None;
    }
    let mut path = vec![goal];
    let mut at = 1;
    while prev[at] != usize::MAX {
        at = prev[at];
        path.push(nodes[at]);
    }
    path.reverse();
    Some((dist[1], path))
}

/// Shortest distances to one goal around discs, from any point: Dijkstra from the goal on
/// the visibility graph of the corners of a polygon circumscribed about each disc (so every
/// edge between neighbouring corners stays outside its disc). Built once, then queried for
/// many points (paper 003's candidate waypoints): a query is the best visible corner's
/// distance plus the straight line to it. Ignores turning limits; a point inside a disc, or
/// one no corner sees, is at infinity.
#[derive(Debug, Clone)]
pub struct CostToGo {
    goal: DVec2,
    discs: Vec<Disc>,
    corners: Vec<DVec2>,
    distance: Vec<f64>,
}

impl CostToGo {
    /// `sides` corners per disc (≥ 3).
    pub fn new(goal: DVec2, discs: &[Disc], sides: usize) -> Self {
        let sides = sides.max(3);
        let out = 1.0 / libm::cos(std::f64::consts::PI / sides as f64) * (1.0 + 1e-9);
        let discs: Vec<Disc> = discs.to_vec();
        let inside_any = |p: DVec2| discs.iter().any(|&Disc { center: c, radius: r }| p.distance(c) < r);
        let corners: Vec<DVec2> = discs
            .iter()
            .flat_map(|&Disc { center: c, radius: r }| {
                (0..sides).map(move |k| {
                    let a = std::f64::consts::TAU * k as f64 / sides as f64;
                    c + DVec2::new(libm::cos(a), libm::sin(a)) * (r * out)
                })
            })
            .filter(|&p| !inside_any(p))
            .collect();
        let mut field = Self { goal, discs, corners, distance: Vec::new() };
        field.distance = field.dijkstra();
        field
    }

    fn clear(&self, a: DVec2, b: DVec2) -> bool {
        self.discs.iter().all(|&Disc { center: c, radius: r }| distance_to_segment(c, a, b) >= r)
    }

    /// O(n²) Dijkstra over the corners, seeded by those that see the goal.
    fn dijkstra(&self) -> Vec<f64> {
        let n = self.corners.len();
        let mut dist: Vec<f64> = self
            .corners
            .iter()
            .map(|&p| if self.clear(p, self.goal) { p.distance(self.goal) } else { f64::INFINITY })
            .collect();
        let mut done = vec![false; n];
        while let Some(u) =
            (0..n).filter(|&i| !done[i] && dist[i].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        {
            done[u] = true;
            for v in 0..n {
                let d = dist[u] + self.corners[u].distance(self.corners[v]);
                if !done[v] && d < dist[v] && self.clear(self.corners[u], self.corners[v]) {
                    dist[v] = d;
                }
            }
        }
        dist
    }

    /// The shortest distance from `p` to the goal around the discs.
    pub fn from(&self, p: DVec2) -> f64 {
        if self.discs.iter().any(|&Disc { center: c, radius: r }| p.distance(c) < r) {
            return f64::INFINITY;
        }
        if self.clear(p, self.goal) {
            return p.distance(self.goal);
        }
        // Only a corner that would beat the best so far is worth its visibility test.
        let mut best = f64::INFINITY;
        for (&c, &d) in self.corners.iter().zip(&self.distance) {
            let total = d + p.distance(c);
            if total < best && self.clear(p, c) {
                best = total;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(c: DVec2, h: f64) -> Region {
        Region::Convex {
            vertices: vec![c + DVec2::new(-h, -h), c + DVec2::new(h, -h), c + DVec2::new(h, h), c + DVec2::new(-h, h)],
        }
    }

    #[test]
    fn inside_and_through_follow_the_geometry() {
        let s = square(DVec2::ZERO, 1.0);
        assert!(
            s.contains(DVec2::new(0.5, -0.5)) && !s.contains(DVec2::new(1.5, 0.0)) && !s.contains(DVec2::new(1.0, 0.0))
        );
        assert!(s.segment_hits(DVec2::new(-2.0, 0.0), DVec2::new(2.0, 0.3)));
        assert!(!s.segment_hits(DVec2::new(-2.0, 1.0), DVec2::new(2.0, 1.0)), "along an edge is not through");
        assert!(!s.segment_hits(DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0)));
        assert!(s.segment_hits(DVec2::new(-1.0, -1.0), DVec2::new(1.0, 1.0)), "a diagonal is");
        assert!(!s.segment_hits(DVec2::new(2.0, 2.0), DVec2::new(3.0, -5.0)));
        let d = Region::Disc(Disc::new(DVec2::ZERO, 1.0));
        assert!(
            d.segment_hits(DVec2::new(-2.0, 0.9), DVec2::new(2.0, 0.9))
                && !d.segment_hits(DVec2::new(-2.0, 1.1), DVec2::new(2.0, 1.1))
        );
    }

    #[test]
    fn a_grown_rectangle_keeps_its_margin() {
        // The engine's 4 × 2 rectangle obstacle, as its outline.
        struct Rect;
        impl Outline for Rect {
            fn as_disc(&self) -> Option<Disc> {
                None
            }
            fn outline(&self, _segments: usize) -> Vec<DVec2> {
                [(-2.0, -1.0), (2.0, -1.0), (2.0, 1.0), (-2.0, 1.0)].map(|(x, y)| DVec2::new(x, y)).to_vec()
            }
        }
        let grown = Region::from_shape(&Rect, 0.5);
        assert!(grown.contains(DVec2::new(2.4, 1.4)) && !grown.contains(DVec2::new(2.6, 0.0)));
        let disc = Region::from_shape(&Disc::new(DVec2::ZERO, 1.0), 0.5);
        assert_eq!(disc, Region::Disc(Disc::new(DVec2::ZERO, 1.5)));
    }

    /// Around one disc of radius 1 from (−2, 0) to (2, 0): two tangents and an arc,
    /// 2√3 + π/3 = 4.511; the bound on the inscribed 64-gon is at most that and within 0.2 %.
    #[test]
    fn the_visibility_bound_is_just_below_the_true_detour() {
        let disc = Region::Disc(Disc::new(DVec2::ZERO, 1.0));
        let bounds = (DVec2::splat(-10.0), DVec2::splat(10.0));
        let (len, path) = shortest_path(DVec2::new(-2.0, 0.0), DVec2::new(2.0, 0.0), &[disc], bounds).unwrap();
        let exact = 2.0 * libm::sqrt(3.0) + core::f64::consts::PI / 3.0;
        assert!(len <= exact && len > exact * 0.998, "{len} vs {exact}");
        assert!(path.len() > 2);
        let free =
            shortest_path(DVec2::new(-2.0, 5.0), DVec2::new(2.0, 5.0), &[square(DVec2::ZERO, 1.0)], bounds).unwrap();
        assert!((free.0 - 4.0).abs() < 1e-12, "a clear line is the straight line");
        let around =
            shortest_path(DVec2::new(-3.0, 0.0), DVec2::new(3.0, 0.0), &[square(DVec2::ZERO, 1.0)], bounds).unwrap();
        assert!((around.0 - (2.0 * libm::sqrt(5.0) + 2.0)).abs() < 1e-9, "over two corners: {}", around.0);
    }

    /// The clear path round the unit disc is just above the exact detour 2√3 + π/3 (an upper
    /// bound, within 0.2 %), and no segment of it enters the disc (the bound's does).
    #[test]
    fn the_clear_path_stays_outside_and_just_above_the_true_detour() {
        let disc = Region::Disc(Disc::new(DVec2::ZERO, 1.0));
        let bounds = (DVec2::splat(-10.0), DVec2::splat(10.0));
        let (start, goal) = (DVec2::new(-2.0, 0.0), DVec2::new(2.0, 0.0));
        let (len, path) = clear_path(start, goal, std::slice::from_ref(&disc), bounds).unwrap();
        let exact = 2.0 * libm::sqrt(3.0) + core::f64::consts::PI / 3.0;
        assert!(len >= exact && len < exact * 1.002, "{len} vs {exact}");
        assert!(path.windows(2).all(|w| !disc.segment_hits(w[0], w[1])), "{path:?}");
        let (_, bound) = shortest_path(start, goal, std::slice::from_ref(&disc), bounds).unwrap();
        assert!(bound.windows(2).any(|w| disc.segment_hits(w[0], w[1])), "the inscribed bound cuts the disc");
        assert!(clear_path(DVec2::new(0.5, 0.0), goal, &[disc], bounds).is_none(), "a start inside has no clear path");
    }

    /// Around one disc of radius 1 from (−2, 0) to (2, 0): 2√3 + π/3 = 4.511 exactly; the
    /// circumscribed 32-gon's detour is a little longer (an upper bound), straight when clear.
    #[test]
    fn cost_to_go_goes_round_a_disc_and_straight_when_clear() {
        let field = CostToGo::new(DVec2::new(2.0, 0.0), &[Disc::new(DVec2::ZERO, 1.0)], 32);
        let exact = 2.0 * 3f64.sqrt() + std::f64::consts::PI / 3.0;
        let got = field.from(DVec2::new(-2.0, 0.0));
        assert!(got >= exact - 1e-9 && got < exact * 1.01, "{got} vs {exact}");
        assert!(
            (field.from(DVec2::new(-2.0, 3.0)) - DVec2::new(-2.0, 3.0).distance(DVec2::new(2.0, 0.0))).abs() < 1e-12
        );
        assert_eq!(field.from(DVec2::new(0.5, 0.0)), f64::INFINITY, "inside");
    }

    /// A U of discs opening away from the goal: from inside it the way out of the mouth and
    /// round is far longer than from beside it.
    #[test]
    fn cost_to_go_sees_a_dead_end() {
        let mut discs = Vec::new();
        for k in -3..=3 {
            discs.push(Disc::new(DVec2::new(10.0, f64::from(k) * 1.5), 1.0)); // the bottom, facing the goal
        }
        for k in 1..=4 {
            discs.push(Disc::new(DVec2::new(10.0 - f64::from(k) * 1.5, 4.5), 1.0));
            discs.push(Disc::new(DVec2::new(10.0 - f64::from(k) * 1.5, -4.5), 1.0));
        }
        let field = CostToGo::new(DVec2::new(20.0, 0.0), &discs, 16);
        let inside = field.from(DVec2::new(8.0, 0.0));
        let beside = field.from(DVec2::new(8.0, 7.0));
        assert!(inside.is_finite() && beside.is_finite());
        assert!(inside > beside + 8.0, "inside {inside}, beside {beside}");
    }
}
