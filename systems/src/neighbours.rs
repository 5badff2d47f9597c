//! The fleet's neighbour structure: a uniform grid over the UAVs' positions, rebuilt once per
//! use in O(N) by a counting sort, with exact nearest-neighbour and within-distance queries.
//!
//! Deterministic by construction: cells are visited in a fixed order and each cell lists its
//! UAVs in input order (the caller's order, by UAV id), no hashing; and every answer is an
//! exact minimum or an exact set, so it does not depend on the visiting order at all. The
//! per-pair figure is computed exactly as the brute-force one (`|pᵢ − pⱼ| − rᵢ − rⱼ`, i's
//! radius first), so results are bit-identical to an all-pairs scan.

use glam::DVec2;

/// One UAV as the grid sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub id: u32,
    pub position: DVec2,
    pub radius: f64,
}

/// Cells per body: about one body per cell (0.25, 0.5 and 2 cells per body all cost more
/// instructions per tick on the benchmark fleet).
const CELLS_PER_BODY: f64 = 1.0;
/// The most cells along an axis.
const MAX_CELLS_PER_AXIS: usize = 4096;

/// A uniform grid over bodies. Reuse one value across ticks: `rebuild` keeps its buffers.
#[derive(Debug, Clone, Default)]
pub struct FleetGrid {
    origin: DVec2,
    cell: f64,
    w: usize,
    h: usize,
    /// Cell c's bodies are `sorted[starts[c]..starts[c + 1]]`, each with its input index,
    /// in input order within the cell (a stable counting sort).
    starts: Vec<u32>,
    sorted: Vec<(Body, u32)>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
    len: usize,
    max_radius: f64,
}

impl FleetGrid {
    /// Rebuilds the grid over `bodies` (finite positions; a non-finite one lands in a corner
    /// cell and is still compared exactly).
    pub fn rebuild(&mut self, bodies: &[Body]) {
        self.len = bodies.len();
        self.max_radius = bodies.iter().map(|b| b.radius).fold(0.0, f64::max);
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for b in bodies.iter().filter(|b| b.position.is_finite()) {
            lo = lo.min(b.position);
            hi = hi.max(b.position);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (DVec2::ZERO, DVec2::ZERO);
        }
        // About one body per cell over the fleet's bounding box, and no thinner than twice
        // the largest body, so a contact query looks at one ring.
        let extent = (hi - lo).max(DVec2::splat(1e-9));
        let area_per_body = extent.x * extent.y / (bodies.len().max(1) as f64 * CELLS_PER_BODY);
        let cell =
            area_per_body.sqrt().max(2.0 * self.max_radius).max(extent.max_element() / MAX_CELLS_PER_AXIS as f64);
        let cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
        self.origin = lo;
        self.cell = cell;
        self.w = ((extent.x / cell) as usize + 1).min(MAX_CELLS_PER_AXIS);
        self.h = ((extent.y / cell) as usize + 1).min(MAX_CELLS_PER_AXIS);
        self.starts.clear();
        self.starts.resize(self.w * self.h + 1, 0);
        self.cell_of.clear();
        for b in bodies {
            let (x, y) = self.cell_xy(b.position);
            let c = (y * self.w + x) as u32;
            self.cell_of.push(c);
            self.starts[c as usize + 1] += 1;
        }
        for c in 0..self.w * self.h {
            self.starts[c + 1] += self.starts[c];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.starts);
        self.sorted.clear();
        self.sorted.resize(bodies.len(), (Body { id: 0, position: DVec2::ZERO, radius: 0.0 }, 0));
        for (i, (&c, b)) in self.cell_of.iter().zip(bodies).enumerate() {
            self.sorted[self.fill[c as usize] as usize] = (*b, i as u32);
            self.fill[c as usize] += 1;
        }
    }

    fn cell_xy(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell;
        let clamp = |v: f64, n: usize| if v.is_nan() || v < 0.0 { 0 } else { (v as usize).min(n - 1) };
        (clamp(q.x, self.w), clamp(q.y, self.h))
    }

    /// How far `p` is inside its cell `home`: a body in ring k ≥ 1 is at least
    /// edge + (k − 1) cells away (along the axis where its cell is k away).
    fn edge_distance(&self, p: DVec2, home: (usize, usize)) -> f64 {
        let corner = self.origin + DVec2::new(home.0 as f64, home.1 as f64) * self.cell;
        let inside = p - corner;
        inside.x.min(self.cell - inside.x).min(inside.y).min(self.cell - inside.y).max(0.0)
    }

    /// The bodies of the cells at Chebyshev distance exactly `ring` from cell (cx, cy).
    fn ring(&self, (cx, cy): (usize, usize), ring: usize, mut visit: impl FnMut(&(Body, u32))) {
        let (x0, x1) = (cx as i64 - ring as i64, cx as i64 + ring as i64);
        let (y0, y1) = (cy as i64 - ring as i64, cy as i64 + ring as i64);
        let mut cell = |x: i64, y: i64| self.cell_bodies(x, y).iter().for_each(&mut visit);
        for y in y0.max(0)..=y1.min(self.h as i64 - 1) {
            if y == y0 || y == y1 {
                for x in x0..=x1 {
                    cell(x, y);
                }
            } else {
                cell(x0, y);
                cell(x1, y);
            }
        }
    }

    /// For each body (in input order), its least separation `|pᵢ − pⱼ| − rᵢ − rⱼ` to any
    /// other body (∞ when alone), written into `out`.
    ///
    /// Two passes: every pair of bodies in the same or neighbouring cells once (each unordered
    /// pair of cells once, both bodies' figures from one distance), then, for a body whose
    /// best so far a body two or more cells away could still beat, the rings beyond.
    pub fn nearest_separations(&self, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.len, f64::INFINITY);
        let mut offer = |(a, ia): &(Body, u32), (b, ib): &(Body, u32)| {
            let d2 = (a.position - b.position).length_squared();
            offer_side(&mut out[*ia as usize], d2, a.radius, b.radius);
            offer_side(&mut out[*ib as usize], d2, b.radius, a.radius);
        };
        self.each_pair_within_rings(1, &mut offer);
        for (bi, i) in &self.sorted {
            out[*i as usize] = self.nearest_beyond_ring_one(bi, *i, out[*i as usize]);
        }
    }

    /// `best` lowered by any body two or more rings from `bi`'s cell (rings outward until
    /// no farther ring can beat it).
    fn nearest_beyond_ring_one(&self, bi: &Body, i: u32, best: f64) -> f64 {
        let home = self.cell_xy(bi.position);
        let edge = self.edge_distance(bi.position, home);
        let best = std::cell::Cell::new(best);
        for ring in 2..=self.w.max(self.h) {
            if edge + (ring - 1) as f64 * self.cell - bi.radius - self.max_radius >= best.get() {
                break;
            }
            self.ring(home, ring, |(bj, j)| {
                if *j != i {
                    let mut b = best.get();
                    offer_side(&mut b, (bi.position - bj.position).length_squared(), bi.radius, bj.radius);
                    best.set(b);
                }
            });
        }
        best.get()
    }

    /// The pairs (i, j), i < j (input indices), whose separation is below `gap`
    /// (`|pᵢ − pⱼ| − rᵢ − rⱼ < gap`), sorted.
    pub fn pairs_closer_than(&self, gap: f64, out: &mut Vec<(usize, usize)>) {
        out.clear();
        let reach = gap + 2.0 * self.max_radius;
        let axis_reach = reach * (1.0 + 1e-9);
        let rings = (if reach <= self.cell { 1 } else { (reach / self.cell).ceil() as usize }).min(self.w.max(self.h));
        let rings = rings as i64;
        let mut test = |(a, ia): &(Body, u32), (b, ib): &(Body, u32)| {
            // The pair from its lower input index's side, as an all-pairs scan computes it.
            let ((p, i), (q, j)) = if ia < ib { ((a, *ia), (b, *ib)) } else { ((b, *ib), (a, *ia)) };
            let d = p.position - q.position;
            // |d| ≥ |dx|, |dy| (with rounding to spare): farther than `reach` along an axis is
            // no pair.
            if d.x.abs() <= axis_reach
                && d.y.abs() <= axis_reach
                && p.position.distance(q.position) - p.radius - q.radius < gap
            {
                out.push((i as usize, j as usize));
            }
        };
        self.each_pair_within_rings(rings, &mut test);
        out.sort_unstable();
    }

    /// Every unordered pair of bodies whose cells are at most `rings` apart (Chebyshev), once:
    /// each cell with itself, then with the cells after it (later row, or the same row to the
    /// right) within `rings`.
    fn each_pair_within_rings(&self, rings: i64, mut visit: impl FnMut(&(Body, u32), &(Body, u32))) {
        for y in 0..self.h as i64 {
            for x in 0..self.w as i64 {
                let here = self.cell_bodies(x, y);
                for (k, a) in here.iter().enumerate() {
                    for b in &here[k + 1..] {
                        visit(a, b);
                    }
                }
                if here.is_empty() {
                    continue;
                }
                for dy in 0..=rings {
                    for dx in -rings..=rings {
                        if dy == 0 && dx <= 0 {
                            continue;
                        }
                        for b in self.cell_bodies(x + dx, y + dy) {
                            for a in here {
                                visit(a, b);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The bodies of cell (x, y); none outside the grid.
    fn cell_bodies(&self, x: i64, y: i64) -> &[(Body, u32)] {
        if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 {
            return &[];
        }
        let c = y as usize * self.w + x as usize;
        &self.sorted[self.starts[c] as usize..self.starts[c + 1] as usize]
    }
}

/// Exact nearest separations tick after tick, cheaply: Verlet neighbour lists.
///
/// A rebuild runs the grid's exact nearest-neighbour search and keeps, for each body i,
/// every body whose separation was within `nnᵢ + 2s` (s, the skin). While no body has moved
/// more than s/2 from where it stood then, no separation has changed by more than s, so
/// each body's nearest neighbour is still on its list: the answer is the exact minimum over
/// the list, with the same per-pair figure as the grid and the brute-force scan (own radius
/// first), so it is bit-identical to both. A new body set (an arrival, another order), a body
/// past s/2, or lists that would exceed [`Self::MAX_PAIRS_PER_BODY`] pairs a body on average
/// (a dense knot) means a rebuild; while lists would be too long the grid answers each call,
/// and gathering lists is retried after a back-off (1, 4, 9, … calls, at most 64).
#[derive(Debug, Clone, Default)]
pub struct NearestSeparations {
    grid: FleetGrid,
    /// The bodies the lists are for, as (id, radius), in input order.
    members: Vec<(u32, f64)>,
    built_at: Vec<DVec2>,
    /// The pairs (i < j, input indices) whose separation was within the larger of the two
    /// bodies' reaches `nn + 2s`: each body's list is the pairs it is in, and each pair's
    /// distance serves both bodies.
    pairs: Vec<(u32, u32)>,
    reach: Vec<f64>,
    skin: f64,
    /// The largest distance a body moved per call, as last measured (sizes the skin).
    speed: f64,
    lists_valid: bool,
    ticks_since_build: u32,
    /// Lists that grew too long in a row, and calls left before trying lists again: a
    /// dense knot costs the grid search each call, not a failed gathering as well.
    failed_gathers: u32,
    gather_in: u32,
    /// How many times the lists were (re)built: for tests and benchmarks.
    pub rebuilds: u64,
}

impl NearestSeparations {
    /// Above this many pairs per body on average, the lists are not kept.
    pub const MAX_PAIRS_PER_BODY: usize = 12;
    /// The rings of cells the symmetric gathering pass covers; a body reaching farther walks
    /// the rings beyond on its own.
    const GATHER_RINGS: i64 = 2;
    /// The skin is sized so that the fleet's recent speed takes this many calls to use it up.
    const TICKS_PER_BUILD: f64 = 12.0;

    /// For each body (in input order), its least separation `|pᵢ − pⱼ| − rᵢ − rⱼ` to any
    /// other body (∞ when alone), written into `out`: the same bits as
    /// [`FleetGrid::nearest_separations`].
    pub fn update(&mut self, bodies: &[Body], out: &mut Vec<f64>) {
        self.ticks_since_build = self.ticks_since_build.saturating_add(1);
        let drift = self.drift(bodies);
        // Rounding in the drift itself: a hair of the skin is kept back.
        if self.lists_valid && drift <= 0.5 * self.skin * (1.0 - 1e-9) {
            self.nearest_from_lists(bodies, out);
            return;
        }
        if drift.is_finite() {
            self.speed = drift / f64::from(self.ticks_since_build);
        }
        self.rebuild(bodies, out);
    }

    /// The largest distance a body has moved since the lists were built (∞: another body set).
    fn drift(&self, bodies: &[Body]) -> f64 {
        if bodies.len() != self.members.len()
            || bodies.iter().zip(&self.members).any(|(b, &(id, r))| b.id != id || b.radius.to_bits() != r.to_bits())
        {
            return f64::INFINITY;
        }
        let most =
            bodies.iter().zip(&self.built_at).map(|(b, at)| b.position.distance_squared(*at)).fold(0.0, f64::max);
        if most.is_nan() { f64::INFINITY } else { most.sqrt() }
    }

    fn nearest_from_lists(&self, bodies: &[Body], out: &mut Vec<f64>) {
        out.clear();
        out.resize(bodies.len(), f64::INFINITY);
        for &(i, j) in &self.pairs {
            let (a, b) = (&bodies[i as usize], &bodies[j as usize]);
            // The brute-force figure from each side, own radius first.
            let d = (a.position - b.position).length_squared().sqrt();
            out[i as usize] = out[i as usize].min(d - a.radius - b.radius);
            out[j as usize] = out[j as usize].min(d - b.radius - a.radius);
        }
    }

    /// The exact answer through the grid, then lists for the calls after it.
    fn rebuild(&mut self, bodies: &[Body], out: &mut Vec<f64>) {
        self.rebuilds += 1;
        self.ticks_since_build = 0;
        self.grid.rebuild(bodies);
        self.grid.nearest_separations(out);
        self.members.clear();
        self.members.extend(bodies.iter().map(|b| (b.id, b.radius)));
        self.built_at.clear();
        self.built_at.extend(bodies.iter().map(|b| b.position));
        // Never thinner than a thousandth of a cell (a fleet at rest keeps its lists anyway).
        self.skin = (2.0 * self.speed * Self::TICKS_PER_BUILD).max(1e-3 * self.grid.cell);
        if self.gather_in > 0 {
            self.gather_in -= 1;
            self.lists_valid = false;
            return;
        }
        self.lists_valid = self.skin.is_finite() && self.gather_pairs(bodies, out);
        if self.lists_valid {
            self.failed_gathers = 0;
        } else {
            // Back off: 1, 4, 9, … calls (at most 64) before the next try.
            self.failed_gathers = self.failed_gathers.saturating_add(1);
            self.gather_in = self.failed_gathers.saturating_mul(self.failed_gathers).min(64);
        }
    }

    /// The pairs within either body's reach `nnᵢ + 2s` of separation (a margin for rounding):
    /// one pass over every pair of cells at most `GATHER_RINGS` apart, then the rings beyond
    /// for a body whose reach goes past them. False when a reach is not finite or the pairs
    /// grow too many.
    fn gather_pairs(&mut self, bodies: &[Body], nearest: &[f64]) -> bool {
        let cap = Self::MAX_PAIRS_PER_BODY * bodies.len();
        self.pairs.clear();
        self.reach.clear();
        for (b, &nn) in bodies.iter().zip(nearest) {
            let reach = (nn + 2.0 * self.skin) * (1.0 + 1e-9) + 1e-9;
            if !(reach.is_finite() && b.position.is_finite()) {
                return false;
            }
            self.reach.push(reach);
        }
        let (grid, reach, pairs) = (&self.grid, &self.reach, &mut self.pairs);
        let mut overflow = false;
        grid.each_pair_within_rings(Self::GATHER_RINGS, |(a, ia), (b, ib)| {
            let lim = reach[*ia as usize].max(reach[*ib as usize]) + a.radius + b.radius;
            if (a.position - b.position).length_squared() <= lim * lim {
                overflow |= pairs.len() == cap;
                if !overflow {
                    pairs.push((*ia.min(ib), *ia.max(ib)));
                }
            }
        });
        // A body in a ring past GATHER_RINGS is at least edge + GATHER_RINGS cells away.
        for (bi, i) in &grid.sorted {
            if overflow {
                return false;
            }
            let centre_reach = reach[*i as usize] + bi.radius + grid.max_radius;
            let home = grid.cell_xy(bi.position);
            let edge = grid.edge_distance(bi.position, home);
            for ring in Self::GATHER_RINGS as usize + 1..=grid.w.max(grid.h) {
                if overflow || edge + (ring - 1) as f64 * grid.cell > centre_reach {
                    break;
                }
                grid.ring(home, ring, |(bj, j)| {
                    let lim = reach[*i as usize] + bi.radius + bj.radius;
                    if (bi.position - bj.position).length_squared() <= lim * lim {
                        overflow |= pairs.len() == cap;
                        if !overflow {
                            pairs.push((*i.min(j), *i.max(j)));
                        }
                    }
                });
            }
        }
        !overflow
    }
}

/// Lowers `best` to `√d2 − r_self − r_other` (the brute-force figure, own radius first) when
/// that is smaller. The square root only for a body that may beat `best`: the bound is
/// conservative, and the value kept is exact.
fn offer_side(best: &mut f64, d2: f64, r_self: f64, r_other: f64) {
    let lim = *best + r_self + r_other;
    if d2 <= lim * lim * (1.0 + 1e-9) || lim.is_nan() {
        *best = best.min(d2.sqrt() - r_self - r_other);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sortie_engine::rng::RandomStream;

    fn scatter(n: u32, side: f64, seed: u64) -> Vec<Body> {
        let mut rng = RandomStream::new(seed, "test/neighbours");
        (0..n)
            .map(|id| Body {
                id,
                position: DVec2::new(rng.uniform(0.0, side), rng.uniform(0.0, side)),
                radius: rng.uniform(0.5, 3.0),
            })
            .collect()
    }

    fn brute(bodies: &[Body], i: usize) -> f64 {
        let a = &bodies[i];
        bodies
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, b)| a.position.distance(b.position) - a.radius - b.radius)
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn nearest_separations_equal_brute_force_bit_for_bit() {
        let mut grid = FleetGrid::default();
        let mut out = Vec::new();
        // Spread out, clustered (a big box with a tight knot), a line, two bodies, one.
        let mut clustered = scatter(200, 10_000.0, 1);
        clustered.extend(scatter(100, 20.0, 2).into_iter().map(|b| Body { id: b.id + 1000, ..b }));
        let line: Vec<Body> =
            (0..50).map(|i| Body { id: i, position: DVec2::new(f64::from(i) * 7.5, 3.0), radius: 1.0 }).collect();
        for bodies in [scatter(300, 1000.0, 3), clustered, line, scatter(2, 100.0, 4), scatter(1, 1.0, 5)] {
            grid.rebuild(&bodies);
            grid.nearest_separations(&mut out);
            assert_eq!(out.len(), bodies.len());
            for (i, got) in out.iter().enumerate() {
                assert_eq!(got.to_bits(), brute(&bodies, i).to_bits(), "body {i} of {}", bodies.len());
            }
        }
    }

    /// `measure_separation` hands the grid the fleet in query order, not by id: each body's
    /// answer must not depend on where the others are in the input.
    #[test]
    fn nearest_separations_do_not_depend_on_input_order() {
        let mut grid = FleetGrid::default();
        let bodies = scatter(300, 800.0, 8);
        let mut by_id = Vec::new();
        grid.rebuild(&bodies);
        grid.nearest_separations(&mut by_id);
        let mut shuffled = bodies.clone();
        shuffled.reverse();
        shuffled.rotate_left(117);
        let mut out = Vec::new();
        grid.rebuild(&shuffled);
        grid.nearest_separations(&mut out);
        for (b, got) in shuffled.iter().zip(&out) {
            assert_eq!(got.to_bits(), by_id[b.id as usize].to_bits(), "body {}", b.id);
        }
    }

    /// Neighbour lists give the grid's bits call after call: a fleet drifting at mixed
    /// speeds, an arrival (a body leaves), a reordering, and a dense knot (lists too long).
    #[test]
    fn neighbour_lists_equal_the_grid_bit_for_bit_as_bodies_move() {
        let mut lists = NearestSeparations::default();
        let (mut grid, mut want, mut got) = (FleetGrid::default(), Vec::new(), Vec::new());
        let mut rng = RandomStream::new(11, "test/neighbour-lists");
        let mut bodies = scatter(400, 2000.0, 9);
        let velocity: Vec<DVec2> =
            bodies.iter().map(|_| DVec2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0))).collect();
        for call in 0..120 {
            if call == 40 {
                bodies.remove(17);
            }
            if call == 70 {
                bodies.reverse();
            }
            if call == 90 {
                // Everyone into a 5 m knot: far more than 24 neighbours each within nn + 2s.
                bodies = scatter(400, 5.0, 10);
            }
            for (b, v) in bodies.iter_mut().zip(velocity.iter().cycle()) {
                b.position += *v * (1.0 + f64::from(call % 7));
            }
            lists.update(&bodies, &mut got);
            grid.rebuild(&bodies);
            grid.nearest_separations(&mut want);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "call {call}");
        }
    }

    /// A spread-out fleet flying in step keeps its lists for many ticks.
    #[test]
    fn a_fleet_in_step_rebuilds_its_lists_rarely() {
        let mut lists = NearestSeparations::default();
        let mut out = Vec::new();
        let mut bodies: Vec<Body> = (0..900u32)
            .map(|i| Body { id: i, position: DVec2::new(f64::from(i % 30), f64::from(i / 30)) * 100.0, radius: 1.0 })
            .collect();
        for _ in 0..120 {
            lists.update(&bodies, &mut out);
            bodies.iter_mut().for_each(|b| b.position.x += 2.0);
        }
        assert!(out.iter().all(|&s| s == 98.0), "{:?}", &out[..4]);
        assert!(lists.rebuilds <= 120 / 8, "{} rebuilds in 120 calls", lists.rebuilds);
    }

    #[test]
    fn close_pairs_equal_brute_force() {
        let mut grid = FleetGrid::default();
        let bodies = scatter(400, 300.0, 6);
        grid.rebuild(&bodies);
        let mut got = Vec::new();
        for gap in [0.0, 2.0, 25.0] {
            grid.pairs_closer_than(gap, &mut got);
            let mut want = Vec::new();
            for i in 0..bodies.len() {
                for j in i + 1..bodies.len() {
                    let (a, b) = (&bodies[i], &bodies[j]);
                    if a.position.distance(b.position) - a.radius - b.radius < gap {
                        want.push((i, j));
                    }
                }
            }
            assert_eq!(got, want, "gap {gap}");
        }
    }
}
