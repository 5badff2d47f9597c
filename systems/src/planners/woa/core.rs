//! Paper 002: multi-UAV search for an unknown target on a grid by the adaptive whale
//! algorithm (ASWOA, §2.2, Algorithm 1) and the baselines WOA, PSO and GWO on the same grid
//! and fitness. Pure: no bevy. One call of [`Search::step`] is one iteration t of Algorithm 1:
//! every UAV still searching, in id order, updates its position once.
//!
//! Readings (each in docs/planners/woa.md):
//! - Cells are 2R wide (R = h tan θ, "R is half of the cell"), so Definition 3 (eq. 6: the
//!   target within R) means "in the target cell". A UAV that finds the target leaves the
//!   search (it has arrived), so the next can find it too (Table 2 counts up to 6 finders).
//! - The whale update (eqs. 9–11) runs in continuous cell coordinates, per component as in
//!   Mirjalili's WOA (D = |C·X* − X| per axis; the paper writes a norm); the spiral is about
//!   the UAV itself, as eq. (9) writes it. The result is mapped to one of the 8 neighbours
//!   (Fig. 2) inside the area and not occupied by another UAV: the nearest to the continuous
//!   point (WOA, PSO, GWO), or for ASWOA the one whose fitness (eq. 7) after the move is
//!   lowest (its map's η there, and RP/SN as the move leaves them), then the nearest.
//! - Eq. (4): a move onto an obstacle cell is refused and the UAV stays where it was (it only
//!   learns of an obstacle by trying).
//! - Definition 2: with R half a cell no two UAVs (in different cells) are ever within R; ours
//!   repels UAVs in adjacent cells (within √2 cells): the one with fewer searched cells SN
//!   moves to its lowest-η neighbour (eq. 5).
//! - η (eq. 1) is per UAV and shared at every step within the groups the radio links (all
//!   UAVs when `Complete`); plain WOA and the baselines use no map in their moves.
//! - Fitness (eq. 7): λ₁ ω e^{η + 1} + λ₂ log₂(RP/(SN + 1) + 1) with ω = 2τ/(t + 1) (eq. 8),
//!   ω = 1 for the baselines; UAV_best is the lowest fitness (lowest id on ties). A UAV on
//!   the target has fitness 0, the lowest there is, so a finder is UAV_best (X*) for every
//!   UAV its radio reaches ("after the first UAV finds the target, the other UAVs can also
//!   find the target in a short time"): it has left the search, but leads those it links to.

use sortie_engine::rng::RandomStream;

use super::params::{Fitness, PsoMemory, SearchMethod, WoaParams};

/// A cell (column, row).
pub type Cell = (i32, i32);

/// Fig. 2's eight moves, ① … ⑧.
pub const MOVES: [(i32, i32); 8] = [(-1, 1), (0, 1), (1, 1), (-1, 0), (1, 0), (-1, -1), (0, -1), (1, -1)];

/// The cells a `Target::Drawn` target may be drawn from, in row-major order: free, no
/// UAV's start cell, and within `within_moves` moves of the nearest start cell when set.
pub fn target_candidates(w: i32, h: i32, blocked: &[bool], starts: &[Cell], within_moves: Option<u32>) -> Vec<Cell> {
    let moves = |c: Cell| starts.iter().map(|s| (c.0 - s.0).abs().max((c.1 - s.1).abs())).min().unwrap_or(0);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&c| !blocked[(c.1 * w + c.0) as usize] && !starts.contains(&c))
        .filter(|&c| within_moves.is_none_or(|k| i64::from(moves(c)) <= i64::from(k)))
        .collect()
}

/// The mission area: w × h cells, the obstacle cells, the target.
#[derive(Debug, Clone)]
pub struct Area {
    pub w: i32,
    pub h: i32,
    pub blocked: Vec<bool>,
    pub target: Cell,
}

impl Area {
    pub fn inside(&self, c: Cell) -> bool {
        c.0 >= 0 && c.1 >= 0 && c.0 < self.w && c.1 < self.h
    }

    fn index(&self, c: Cell) -> usize {
        (c.1 * self.w + c.0) as usize
    }

    /// The cell of an index.
    pub fn cell(&self, k: usize) -> Cell {
        ((k as i32) % self.w, (k as i32) / self.w)
    }

    pub fn is_blocked(&self, c: Cell) -> bool {
        !self.inside(c) || self.blocked[self.index(c)]
    }
}

/// One UAV's search state.
#[derive(Debug, Clone)]
pub struct Searcher {
    pub cell: Cell,
    pub path: Vec<Cell>,
    /// SN (eq. 2) and RP (eq. 3).
    pub searched: u32,
    pub repeated: u32,
    /// Its map η (eq. 1): searches of each cell that found nothing.
    pub eta: Vec<u32>,
    /// Obstacle cells it knows of (found by trying, eq. 4, or told by its group).
    pub known_blocked: Vec<bool>,
    pub visited: Vec<bool>,
    /// Cells whose η or obstacle knowledge changed in its map during the last step.
    pub changed: Vec<usize>,
    /// The step at which it found the target.
    pub found_at: Option<u32>,
    /// PSO's velocity and personal best (cell, fitness).
    velocity: (f64, f64),
    personal: (Cell, f64),
}

impl Searcher {
    /// Path length in cells (diagonal moves √2).
    pub fn length(&self) -> f64 {
        self.path.windows(2).map(|w| libm::hypot(f64::from(w[1].0 - w[0].0), f64::from(w[1].1 - w[0].1))).sum()
    }
}

/// Invariant counters (must stay 0): two UAVs in one cell, a UAV in an obstacle cell or
/// outside the area.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Invariants {
    pub shared_cells: u32,
    pub obstacle_cells: u32,
    pub outside: u32,
}

/// The whole search.
#[derive(Debug, Clone)]
pub struct Search {
    pub area: Area,
    pub params: WoaParams,
    pub uavs: Vec<Searcher>,
    pub t: u32,
    pub first_found: Option<u32>,
    pub refused_obstacle_moves: u32,
    pub invariants: Invariants,
}

impl Search {
    pub fn new(area: Area, starts: &[Cell], params: WoaParams) -> Self {
        let n = (area.w * area.h) as usize;
        let uavs = starts
            .iter()
            .map(|&c| {
                let mut visited = vec![false; n];
                if area.inside(c) {
                    visited[area.index(c)] = true;
                }
                Searcher { cell: c, path: vec![c], searched: 1, repeated: 0, eta: vec![0; n], known_blocked: vec![false; n], visited, changed: Vec::new(), found_at: None, velocity: (0.0, 0.0), personal: (c, f64::INFINITY) }
            })
            .collect();
        let mut s = Search { area, params, uavs, t: 0, first_found: None, refused_obstacle_moves: 0, invariants: Invariants::default() };
        for i in 0..s.uavs.len() {
            s.mark(i, &[]);
        }
        s
    }

    pub fn active(&self, i: usize) -> bool {
        self.uavs[i].found_at.is_none()
    }

    pub fn done(&self) -> bool {
        self.t >= self.params.horizon || (0..self.uavs.len()).all(|i| !self.active(i))
    }

    /// Eq. (7) for UAV i at its cell.
    pub fn fitness(&self, i: usize) -> f64 {
        let u = &self.uavs[i];
        if u.cell == self.area.target {
            return 0.0;
        }
        let omega = self.omega();
        let eta = if self.area.inside(u.cell) { u.eta[self.area.index(u.cell)] } else { 0 };
        let (l1, l2) = (self.params.lambda1, 1.0 - self.params.lambda1);
        l1 * self.coverage_term(i, omega, eta) + l2 * libm::log2(f64::from(u.repeated) / (f64::from(u.searched) + 1.0) + 1.0)
    }

    /// Eq. (8)'s ω = 2τ/(t + 1) for ASWOA; 1 for the baselines.
    fn omega(&self) -> f64 {
        if self.params.method == SearchMethod::Aswoa { 2.0 * f64::from(self.params.horizon) / (f64::from(self.t) + 1.0) } else { 1.0 }
    }

    /// Eq. (7)'s first term without λ₁: ω e^{η+1} as printed, or normalised to (0, 1] as
    /// e^{η − η_max} (see [`Fitness`]).
    fn coverage_term(&self, i: usize, omega: f64, eta: u32) -> f64 {
        match self.params.fitness {
            Fitness::Printed => omega * libm::exp(f64::from(eta) + 1.0),
            Fitness::Normalised => {
                let most = self.uavs[i].eta.iter().copied().max().unwrap_or(0).max(eta);
                libm::exp(f64::from(eta) - f64::from(most))
            }
        }
    }

    /// Eq. (7) for UAV i were it to move to `c` now: its map's η there, and RP and SN as the
    /// move would leave them (ASWOA's path marking steers by it).
    fn fitness_after(&self, i: usize, c: Cell) -> f64 {
        let u = &self.uavs[i];
        if c == self.area.target {
            return 0.0;
        }
        let k = self.area.index(c);
        let omega = self.omega();
        let (l1, l2) = (self.params.lambda1, 1.0 - self.params.lambda1);
        let repeated = u.repeated + u32::from(u.visited[k]);
        l1 * self.coverage_term(i, omega, u.eta[k]) + l2 * libm::log2(f64::from(repeated) / (f64::from(u.searched + 1) + 1.0) + 1.0)
    }

    /// The active UAVs by fitness, best first; ties broken by `tie_keys` (one draw per UAV per
    /// step from the search's stream), then by id.
    fn ranked(&self, tie_keys: &[u64]) -> Vec<usize> {
        let key = |i: usize| tie_keys.get(i).copied().unwrap_or(0);
        let mut order: Vec<(f64, usize)> = (0..self.uavs.len()).filter(|&i| self.active(i)).map(|i| (self.fitness(i), i)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(key(a.1).cmp(&key(b.1))).then(a.1.cmp(&b.1)));
        order.into_iter().map(|(_, i)| i).collect()
    }

    /// UAV i's search of its current cell: η raised (eq. 1) in the maps of the UAVs it can
    /// talk to (`group`, itself included), SN/RP counted (eqs. 2–3) by `step`.
    fn mark(&mut self, i: usize, group: &[usize]) {
        let c = self.uavs[i].cell;
        if !self.area.inside(c) || c == self.area.target {
            return;
        }
        let k = self.area.index(c);
        for j in std::iter::once(i).chain(group.iter().copied().filter(|&j| j != i)) {
            self.uavs[j].eta[k] += 1;
            self.uavs[j].changed.push(k);
        }
    }

    /// X* this step for a UAV hearing `group`: the target if a finder is in it (fitness 0, eq. 7),
    /// else the best-ranked searching UAV's cell.
    fn leader(&self, ranked: &[usize], group: &[usize]) -> Option<Cell> {
        let finder_heard = group.iter().any(|&j| self.uavs[j].found_at.is_some());
        if finder_heard { Some(self.area.target) } else { ranked.first().map(|&b| self.uavs[b].cell) }
    }

    /// The continuous point UAV i aims for this step.
    fn aim(&mut self, i: usize, ranked: &[usize], group: &[usize], rng: &mut RandomStream) -> (f64, f64) {
        let x = self.uavs[i].cell;
        let xf = (f64::from(x.0), f64::from(x.1));
        let best = self.leader(ranked, group).unwrap_or(x);
        let s = f64::from(self.t) / f64::from(self.params.horizon.max(1));
        let beta = 2.0 - 2.0 * s;
        match self.params.method {
            SearchMethod::Aswoa | SearchMethod::Woa => {
                let (a1, a2, a3) = (rng.unit(), rng.unit(), rng.unit());
                let l = rng.uniform(-1.0, 1.0);
                let (big_a, c) = (2.0 * beta * a2 - beta, 2.0 * a3);
                let toward = |target: Cell| {
                    let (tx, ty) = (f64::from(target.0), f64::from(target.1));
                    (tx - big_a * (c * tx - xf.0).abs(), ty - big_a * (c * ty - xf.1).abs())
                };
                if a1 < 0.5 {
                    if big_a.abs() < 1.0 {
                        toward(best)
                    } else {
                        let others: Vec<usize> = (0..self.uavs.len()).filter(|&j| j != i && self.active(j)).collect();
                        let pick = if others.is_empty() { x } else { self.uavs[others[rng.below(others.len() as u64) as usize]].cell };
                        toward(pick)
                    }
                } else {
                    let coil = libm::exp(self.params.spiral * l) * libm::cos(2.0 * core::f64::consts::PI * l);
                    let (bx, by) = (f64::from(best.0), f64::from(best.1));
                    ((bx - xf.0).abs() * coil + xf.0, (by - xf.1).abs() * coil + xf.1)
                }
            }
            SearchMethod::Pso => {
                let (w, c1, c2) = (0.8, 2.0, 2.0);
                let u = &self.uavs[i];
                let (p, g) = (u.personal.0, best);
                let (r1, r2, r3, r4) = (rng.unit(), rng.unit(), rng.unit(), rng.unit());
                let vx = (w * u.velocity.0 + c1 * r1 * f64::from(p.0 - x.0) + c2 * r2 * f64::from(g.0 - x.0)).clamp(-2.0, 2.0);
                let vy = (w * u.velocity.1 + c1 * r3 * f64::from(p.1 - x.1) + c2 * r4 * f64::from(g.1 - x.1)).clamp(-2.0, 2.0);
                self.uavs[i].velocity = (vx, vy);
                (xf.0 + vx, xf.1 + vy)
            }
            SearchMethod::Gwo => {
                // α, β, δ: a heard finder (the target) first, then the best searchers.
                let mut leaders: Vec<Cell> = Vec::with_capacity(3);
                leaders.extend(self.leader(ranked, group).filter(|&c| c == self.area.target));
                leaders.extend(ranked.iter().map(|&k| self.uavs[k].cell).take(3 - leaders.len()));
                let mut sum = (0.0, 0.0);
                for k in 0..3 {
                    let l = leaders.get(k).or(leaders.last()).copied().unwrap_or(x);
                    let (lx, ly) = (f64::from(l.0), f64::from(l.1));
                    let (r1, r2, r3, r4) = (rng.unit(), rng.unit(), rng.unit(), rng.unit());
                    let (ax, cx, ay, cy) = (2.0 * beta * r1 - beta, 2.0 * r2, 2.0 * beta * r3 - beta, 2.0 * r4);
                    sum.0 += lx - ax * (cx * lx - xf.0).abs();
                    sum.1 += ly - ay * (cy * ly - xf.1).abs();
                }
                (sum.0 / 3.0, sum.1 / 3.0)
            }
        }
    }

    /// Whether `c` is free of every other active UAV.
    fn unoccupied(&self, i: usize, c: Cell) -> bool {
        !(0..self.uavs.len()).any(|j| j != i && self.active(j) && self.uavs[j].cell == c)
    }

    /// The neighbours UAV i may move to: inside, not occupied, not an obstacle it knows of
    /// (obstacles are unknown until tried, eq. 4).
    fn candidates(&self, i: usize) -> Vec<Cell> {
        let c = self.uavs[i].cell;
        MOVES
            .iter()
            .map(|(dx, dy)| (c.0 + dx, c.1 + dy))
            .filter(|&n| self.area.inside(n) && self.unoccupied(i, n) && !self.uavs[i].known_blocked[self.area.index(n)])
            .collect()
    }

    /// One iteration of Algorithm 1 for every active UAV; `groups[i]` are the UAVs i can talk
    /// to this step (itself included).
    pub fn step(&mut self, groups: &[Vec<usize>], rng: &mut RandomStream) {
        if self.done() {
            return;
        }
        let tie_keys: Vec<u64> = (0..self.uavs.len()).map(|_| rng.next_u64()).collect();
        let ranked = self.ranked(&tie_keys);
        for u in &mut self.uavs {
            u.changed.clear();
        }
        for i in 0..self.uavs.len() {
            if !self.active(i) {
                continue;
            }
            let group = groups.get(i).cloned().unwrap_or_default();
            let aim = self.aim(i, &ranked, &group, rng);
            let candidates = self.candidates(i);
            if candidates.is_empty() {
                continue;
            }
            let eta = |c: Cell| self.uavs[i].eta[self.area.index(c)];
            let dist = |c: Cell| (f64::from(c.0) - aim.0) * (f64::from(c.0) - aim.0) + (f64::from(c.1) - aim.1) * (f64::from(c.1) - aim.1);
            let repelled = self.params.method == SearchMethod::Aswoa && self.repelled(i);
            let next = if repelled {
                candidates.iter().copied().min_by_key(|&c| eta(c))
            } else if self.params.method == SearchMethod::Aswoa {
                let score = |c: Cell| self.fitness_after(i, c);
                candidates.iter().copied().min_by(|&a, &b| score(a).total_cmp(&score(b)).then(dist(a).total_cmp(&dist(b))))
            } else {
                candidates.iter().copied().min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
            };
            let Some(next) = next else { continue };
            if self.area.is_blocked(next) {
                // Eq. (4): an obstacle ahead, back to (stay at) the previous position; the UAV
                // and its group now know the cell.
                self.refused_obstacle_moves += 1;
                let k = self.area.index(next);
                for &j in groups.get(i).map_or(&[][..], |g| g.as_slice()).iter().chain([&i]) {
                    self.uavs[j].known_blocked[k] = true;
                    self.uavs[j].changed.push(k);
                }
                continue;
            }
            self.move_to(i, next, groups.get(i).map_or(&[][..], |g| g.as_slice()));
        }
        self.t += 1;
        self.check_invariants();
    }

    /// Definition 2 (ours: adjacent cells): another active UAV next to i with more searched
    /// cells pushes i away.
    fn repelled(&self, i: usize) -> bool {
        let c = self.uavs[i].cell;
        (0..self.uavs.len()).any(|k| {
            let o = self.uavs[k].cell;
            k != i && self.active(k) && (o.0 - c.0).abs() <= 1 && (o.1 - c.1).abs() <= 1 && self.uavs[i].searched < self.uavs[k].searched
        })
    }

    fn move_to(&mut self, i: usize, next: Cell, group: &[usize]) {
        let k = self.area.index(next);
        let u = &mut self.uavs[i];
        u.cell = next;
        u.path.push(next);
        u.searched += 1;
        if u.visited[k] {
            u.repeated += 1;
        }
        u.visited[k] = true;
        if next == self.area.target {
            u.found_at = Some(self.t + 1);
            self.first_found.get_or_insert(self.t + 1);
            return;
        }
        self.mark(i, group);
        let f = self.fitness(i);
        if self.params.method == SearchMethod::Pso && self.params.pso_memory == PsoMemory::Reevaluated {
            let p = self.uavs[i].personal.0;
            self.uavs[i].personal.1 = if p == next { f } else { self.fitness_after(i, p) };
        }
        let u = &mut self.uavs[i];
        if f < u.personal.1 {
            u.personal = (next, f);
        }
    }

    fn check_invariants(&mut self) {
        for i in 0..self.uavs.len() {
            let c = self.uavs[i].cell;
            if !self.area.inside(c) {
                self.invariants.outside += 1;
            } else if self.area.is_blocked(c) {
                self.invariants.obstacle_cells += 1;
            }
            if self.active(i) && !self.unoccupied(i, c) {
                self.invariants.shared_cells += 1;
            }
        }
    }

    /// Table 2's columns: N_iteration (τ if never found), N_UAVs, N_repeat, L_average,
    /// L_shortest (of the finders; NaN if none), in cells.
    pub fn table2(&self) -> (u32, u32, u32, f64, f64) {
        let n_found = self.uavs.iter().filter(|u| u.found_at.is_some()).count() as u32;
        let repeats = self.uavs.iter().map(|u| u.repeated).sum();
        let mean = self.uavs.iter().map(Searcher::length).sum::<f64>() / self.uavs.len().max(1) as f64;
        let shortest = self.uavs.iter().filter(|u| u.found_at.is_some()).map(Searcher::length).fold(f64::NAN, f64::min);
        (self.first_found.unwrap_or(self.params.horizon), n_found, repeats, mean, shortest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 50 × 50 area with a wall of obstacle cells and the target behind it.
    fn area() -> Area {
        let (w, h) = (50, 50);
        let mut blocked = vec![false; (w * h) as usize];
        for y in 10..40 {
            blocked[(y * w + 25) as usize] = true;
        }
        Area { w, h, blocked, target: (40, 25) }
    }

    fn run(method: SearchMethod, seed: u64, starts: &[Cell]) -> Search {
        let params = WoaParams { method, ..WoaParams::default() };
        let mut s = Search::new(area(), starts, params);
        let all: Vec<usize> = (0..starts.len()).collect();
        let groups = vec![all; starts.len()];
        let mut rng = RandomStream::new(seed, "test/woa");
        while !s.done() {
            s.step(&groups, &mut rng);
        }
        s
    }

    /// No two UAVs in one cell, none in an obstacle cell or outside, at any step of any
    /// method, over several seeds and both dispatches.
    #[test]
    fn the_invariants_hold_at_every_step() {
        let same = [(2, 2); 1];
        let different: Vec<Cell> = (0..10).map(|i| (2 + 4 * i, 2)).collect();
        for method in [SearchMethod::Aswoa, SearchMethod::Woa, SearchMethod::Pso, SearchMethod::Gwo] {
            for seed in 0..5 {
                for starts in [&same[..], &different[..]] {
                    let s = run(method, seed, starts);
                    assert_eq!(s.invariants, Invariants::default(), "{method:?} seed {seed}");
                    for u in &s.uavs {
                        assert!(u.path.windows(2).all(|w| (w[1].0 - w[0].0).abs() <= 1 && (w[1].1 - w[0].1).abs() <= 1), "one cell per step");
                    }
                }
            }
        }
    }

    /// Eq. (7) gives a finder fitness 0: it is X* for the UAVs whose radio group holds it
    /// (they aim at the target), not for the others (they follow the best searcher).
    #[test]
    fn a_finder_leads_the_uavs_that_hear_it() {
        let mut s = Search::new(area(), &[(40, 24), (10, 10), (30, 30)], WoaParams::default());
        s.uavs[0].cell = s.area.target;
        s.uavs[0].found_at = Some(1);
        let ranked = s.ranked(&[]);
        assert!(!ranked.contains(&0), "a finder has left the search");
        assert_eq!(s.leader(&ranked, &[1, 0]), Some(s.area.target));
        assert_eq!(s.leader(&ranked, &[1]), Some(s.uavs[ranked[0]].cell));
        let mut rng = RandomStream::new(1, "test/woa");
        let toward: Vec<(f64, f64)> = (0..200).map(|_| s.aim(2, &ranked, &[2, 0], &mut rng)).collect();
        let mean = toward.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0 / 200.0, a.1 + p.1 / 200.0));
        let (tx, ty) = (f64::from(s.area.target.0), f64::from(s.area.target.1));
        assert!((mean.0 - tx).abs() + (mean.1 - ty).abs() < (30.0 - tx).abs() + (30.0 - ty).abs(), "aims toward the target on average: {mean:?}");
    }

    /// With eq. (7) as printed the η term decides between a cell searched less but revisited
    /// and one searched more but new, whatever λ₁; normalised, λ₁ decides (0.1: avoid the
    /// revisit, 0.9: the lower η), and the fitness stays in [0, 1].
    #[test]
    fn lambda1_acts_only_on_the_normalised_fitness() {
        let choice = |fitness: Fitness, lambda1: f64| {
            let params = WoaParams { fitness, lambda1, ..WoaParams::default() };
            let mut s = Search::new(area(), &[(5, 5)], params);
            s.t = 150;
            let (revisit, fresh) = ((6, 5), (4, 5));
            let (kr, kf) = (s.area.index(revisit), s.area.index(fresh));
            s.uavs[0].eta[kr] = 1;
            s.uavs[0].visited[kr] = true;
            s.uavs[0].eta[kf] = 2;
            s.uavs[0].repeated = 3;
            s.uavs[0].searched = 4;
            if fitness == Fitness::Normalised {
                for c in [revisit, fresh] {
                    let f = s.fitness_after(0, c);
                    assert!((0.0..=1.0).contains(&f), "{f}");
                }
            }
            if s.fitness_after(0, revisit) < s.fitness_after(0, fresh) { "revisit" } else { "fresh" }
        };
        assert_eq!((choice(Fitness::Printed, 0.1), choice(Fitness::Printed, 0.9)), ("revisit", "revisit"));
        assert_eq!((choice(Fitness::Normalised, 0.1), choice(Fitness::Normalised, 0.9)), ("fresh", "revisit"));
    }

    /// PSO's personal best goes stale as the map changes: kept, it stays on the first fresh
    /// cell (nothing later is strictly lower); re-evaluated, it moves on to each fresh cell,
    /// because coming back to a visited cell would add a repeat (RP) at an η no lower.
    #[test]
    fn pso_re_evaluates_its_personal_best_on_the_current_map() {
        let personal_after = |pso_memory: PsoMemory| {
            let params = WoaParams { method: SearchMethod::Pso, pso_memory, ..WoaParams::default() };
            let mut s = Search::new(area(), &[(5, 5)], params);
            for next in [(6, 5), (7, 5), (8, 5)] {
                s.move_to(0, next, &[]);
            }
            let stale = s.fitness_after(0, s.uavs[0].personal.0) > s.uavs[0].personal.1;
            (s.uavs[0].personal.0, stale)
        };
        assert_eq!(personal_after(PsoMemory::Kept), ((6, 5), true), "kept: the first fresh cell, its value stale");
        assert_eq!(personal_after(PsoMemory::Reevaluated).0, (8, 5), "re-evaluated: the latest fresh cell");
    }

    #[test]
    fn the_fitness_follows_eq_7() {
        let mut s = Search::new(area(), &[(1, 1)], WoaParams::default());
        // t = 0, ω = 2·300/1 = 600, η(start) = 1 after its own search, RP = 0, SN = 1.
        let expected = 0.6 * 600.0 * libm::exp(2.0) + 0.4 * libm::log2(0.0 / 2.0 + 1.0);
        assert!((s.fitness(0) - expected).abs() < 1e-9);
        s.uavs[0].cell = (40, 25);
        assert_eq!(s.fitness(0), 0.0, "at the target");
    }

    /// ASWOA with ten UAVs finds the target behind the wall within τ on at least 4 of 24 seeds
    /// (5 with the seeded tie-break of UAV_best; 4 of 8 with the lowest id, when this test was
    /// first written: on this toy wall the tie-break costs finds, on the paper's scenarios it
    /// gains them), sooner than plain WOA on the same seeds, and a run is a function of its seed.
    #[test]
    fn aswoa_finds_the_target_sooner_than_woa_and_is_deterministic() {
        let starts: Vec<Cell> = (0..10).map(|i| (2 + 2 * i, 2)).collect();
        let a = run(SearchMethod::Aswoa, 3, &starts);
        let b = run(SearchMethod::Aswoa, 3, &starts);
        assert_eq!(a.uavs.iter().map(|u| u.path.clone()).collect::<Vec<_>>(), b.uavs.iter().map(|u| u.path.clone()).collect::<Vec<_>>());
        let first = |m: SearchMethod| (0..24).map(|seed| run(m, seed, &starts).table2().0).collect::<Vec<u32>>();
        let (aswoa, woa) = (first(SearchMethod::Aswoa), first(SearchMethod::Woa));
        assert!(aswoa.iter().filter(|&&t| t < 300).count() >= 4, "ASWOA found it on too few seeds: {aswoa:?}");
        assert!(aswoa.iter().sum::<u32>() < woa.iter().sum::<u32>(), "{aswoa:?} vs WOA {woa:?}");
    }

    #[test]
    fn drawn_targets_are_free_cells_off_the_starts_within_the_moves() {
        // 6 × 4 area, column 2 blocked, starts at (0, 0) and (1, 0).
        let (w, h) = (6, 4);
        let blocked: Vec<bool> = (0..h).flat_map(|_| (0..w).map(|x| x == 2)).collect();
        let starts = [(0, 0), (1, 0)];
        let anywhere = target_candidates(w, h, &blocked, &starts, None);
        assert_eq!(anywhere.len(), 6 * 4 - 4 - 2, "free cells less the starts");
        assert!(anywhere.iter().all(|c| c.0 != 2 && !starts.contains(c)));
        let near = target_candidates(w, h, &blocked, &starts, Some(1));
        assert_eq!(near, vec![(0, 1), (1, 1)], "one move from a start, (2, ·) blocked");
        assert!(target_candidates(w, h, &blocked, &starts, Some(0)).is_empty());
    }
}
