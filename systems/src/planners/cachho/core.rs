//! Paper 001 §1.3: the cooperative waypoint problem and its penalty objective, and §2.4's
//! cooperative search (Steps 1–4: one population per UAV, each iteration reading the other
//! UAVs' current bests). Pure: no bevy.
//!
//! A UAV's decision vector is its N − 2 free waypoints (x, y), each in the world's box;
//! start and goal are fixed. Its objective, given the other UAVs' paths, is eq. (10):
//! F = ω₁ L / unit + penalty·(ω₂ n_T + ω₃ n_S + ω₄ n_R + ω₅ n_C), with
//! - L the polyline length (eq. 1),
//! - n_T the waypoints turning more than θ_max (eqs. 2–3: the angle between consecutive
//!   segments by arccos of the normalised dot product),
//! - n_S the (instant, other UAV) pairs closer than d_min (eq. 4) at the swarm's shared
//!   instants (N_s division points per segment; every UAV passes waypoint j together),
//!   except the last: every UAV ends at the one search target at the same time (Table 4),
//!   so counting it would make every swarm infeasible,
//! - n_R the risk points inside an obstacle grown by the margin (eq. 5), N_r per segment
//!   (plus one for a segment that cuts a corner between its risk points),
//! - n_C the instants at which the swarm's link graph (path-loss links, LOS or NLOS by the
//!   straight segment between two UAVs, relays allowed) is not connected (eqs. 6–9).
//!
//! Each violation counts once, so an infeasible path's F grows with the number of violations
//! and a feasible one's F is its length (the paper's requirements 1–3 of §1.3).

use glam::DVec2;

use super::params::{CachhoParams, Encoding, Incumbents, Search};
use crate::comms::PathLoss;
use crate::optim::{BoxProblem, Method, Progress, Swarm};
use crate::regions::{Region, clear_path};
use sortie_algorithms::geometry::boxes_meet;
use sortie_engine::rng::RandomStream;

/// The swarm's planning problem.
#[derive(Debug, Clone)]
pub struct CooperativeProblem {
    pub starts: Vec<DVec2>,
    pub goals: Vec<DVec2>,
    /// Obstacles grown by the margin and the UAV radius: risk points must stay outside.
    pub keep_out: Vec<Region>,
    /// Obstacles as they are: what blocks line of sight.
    pub blockers: Vec<Region>,
    pub bounds: (DVec2, DVec2),
    pub params: CachhoParams,
    pub radio: PathLoss,
    /// The bounding boxes of `keep_out` and `blockers`, derived by [`CooperativeProblem::new`]:
    /// the objective tests a region exactly only where a segment's box meets the region's.
    keep_out_boxes: Boxes,
    blocker_boxes: Boxes,
}

impl CooperativeProblem {
    /// The problem of UAVs flying `starts[i]` → `goals[i]` past `keep_out` (risk) and
    /// `blockers` (line of sight) inside `bounds`, with the radio of `params.comm`.
    pub fn new(starts: Vec<DVec2>, goals: Vec<DVec2>, keep_out: Vec<Region>, blockers: Vec<Region>, bounds: (DVec2, DVec2), params: CachhoParams) -> Self {
        let (keep_out_boxes, blocker_boxes) = (Boxes::of(&keep_out), Boxes::of(&blockers));
        let radio = PathLoss::new(params.comm);
        Self { starts, goals, keep_out, blockers, bounds, params, radio, keep_out_boxes, blocker_boxes }
    }
}

/// Regions' bounding boxes, grown by [`BOX_PAD_M`] (far above the rounding of world
/// coordinates), so skipping a region whose box a segment's box misses never changes an
/// answer: a point inside a region lies in its box, and a segment through it meets the box.
#[derive(Debug, Clone, Default, PartialEq)]
struct Boxes(Vec<(DVec2, DVec2)>);

/// The padding of [`Boxes`], m.
const BOX_PAD_M: f64 = 1e-3;

impl Boxes {
    fn of(regions: &[Region]) -> Self {
        Self(regions.iter().map(|r| r.bounding_box(BOX_PAD_M)).collect())
    }

    /// Whether region `i`'s box meets the box of the segment `a`–`b`.
    fn near(&self, i: usize, a: DVec2, b: DVec2) -> bool {
        self.0.get(i).is_none_or(|region| boxes_meet((a.min(b), a.max(b)), *region))
    }
}

/// One UAV's objective and what it is made of.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Breakdown {
    pub objective: f64,
    pub length_m: f64,
    pub turn: u32,
    pub separation: u32,
    pub risk: u32,
    pub communication: u32,
}

impl Breakdown {
    pub fn feasible(&self) -> bool {
        self.turn + self.separation + self.risk + self.communication == 0
    }
}

impl CooperativeProblem {
    /// Free coordinates per UAV: 2(N − 2).
    pub fn dimensions(&self) -> usize {
        2 * (self.params.waypoints as usize).saturating_sub(2)
    }

    /// Where UAV i's free waypoint k sits when its decision coordinates are 0: the world's
    /// origin (`Absolute`) or the k-th point of its straight line (`Offsets`).
    fn origin(&self, i: usize, k: usize) -> DVec2 {
        match self.params.encoding {
            Encoding::Absolute => DVec2::ZERO,
            Encoding::Offsets => {
                let n = self.params.waypoints as usize;
                self.starts[i].lerp(self.goals[i], (k + 1) as f64 / (n - 1) as f64)
            }
        }
    }

    /// UAV i's decision box: every free waypoint inside the world's rectangle.
    pub fn box_bounds(&self, i: usize) -> Vec<(f64, f64)> {
        (0..self.dimensions())
            .map(|d| {
                let o = self.origin(i, d / 2);
                if d % 2 == 0 { (self.bounds.0.x - o.x, self.bounds.1.x - o.x) } else { (self.bounds.0.y - o.y, self.bounds.1.y - o.y) }
            })
            .collect()
    }

    /// UAV i's polyline: start, the free waypoints of `x`, goal.
    pub fn path(&self, i: usize, x: &[f64]) -> Vec<DVec2> {
        let mut p = Vec::with_capacity(x.len() / 2 + 2);
        p.push(self.starts[i]);
        p.extend(x.chunks_exact(2).enumerate().map(|(k, c)| self.origin(i, k) + DVec2::new(c[0], c[1])));
        p.push(self.goals[i]);
        p
    }

    /// The straight line from start to goal with its free waypoints evenly spaced: where a
    /// UAV is assumed to be before its population exists.
    pub fn straight(&self, i: usize) -> Vec<DVec2> {
        let n = self.params.waypoints as usize;
        (0..n).map(|k| self.starts[i].lerp(self.goals[i], k as f64 / (n - 1) as f64)).collect()
    }

    /// The positions at the swarm's shared instants: per segment, N_s − 1 evenly spaced
    /// points from its start, then the goal.
    pub fn instants(&self, path: &[DVec2]) -> Vec<DVec2> {
        let per = (self.params.division_points as usize).max(2) - 1;
        let mut out: Vec<DVec2> =
            path.windows(2).flat_map(|w| (0..per).map(move |u| w[0].lerp(w[1], u as f64 / per as f64))).collect();
        out.extend(path.last());
        out
    }

    /// What UAV i's objective needs of the others while its population iterates (they do
    /// not move meanwhile): their positions at every instant (`instants[j]`, i's own entry
    /// ignored) and the links among them, so a candidate costs only its own links.
    pub fn others(&self, i: usize, instants: &[Vec<DVec2>]) -> Others {
        let m = instants.len();
        let steps = instants.iter().map(Vec::len).max().unwrap_or(0);
        let at = |j: usize, t: usize| instants[j].get(t).or(instants[j].last()).copied().unwrap_or(DVec2::ZERO);
        let links = (0..steps)
            .map(|t| {
                let mut adjacency = vec![0u64; m];
                for a in (0..m).filter(|&a| a != i) {
                    for b in (a + 1..m).filter(|&b| b != i) {
                        if self.linked(at(a, t), at(b, t)) {
                            adjacency[a] |= 1 << b;
                            adjacency[b] |= 1 << a;
                        }
                    }
                }
                adjacency
            })
            .collect();
        Others { i, positions: (0..steps).map(|t| (0..m).map(|j| at(j, t)).collect()).collect(), links }
    }

    /// UAV i's objective with path `own` among the `others` (eq. (10); see the module).
    pub fn evaluate(&self, own: &[DVec2], others: &Others) -> Breakdown {
        let (i, p) = (others.i, &self.params);
        let length_m: f64 = own.windows(2).map(|w| w[0].distance(w[1])).sum();
        let turn = turn_violations(own, p.turn_max_deg.to_radians());
        let risk = self.risk_violations(own);
        let mine = self.instants(own);
        let mut separation = 0;
        let mut communication = 0;
        for (t, &q) in mine.iter().enumerate() {
            let (Some(positions), Some(links)) = (others.positions.get(t), others.links.get(t)) else { break };
            let mut adjacency = links.clone();
            for (j, &at) in positions.iter().enumerate() {
                if j == i {
                    continue;
                }
                if t + 1 < mine.len() && at.distance(q) < p.separation_min {
                    separation += 1;
                }
                if self.linked(q, at) {
                    adjacency[i] |= 1 << j;
                    adjacency[j] |= 1 << i;
                }
            }
            if !all_reached(&adjacency) {
                communication += 1;
            }
        }
        let w = &p.weights;
        let violations = w.turn * f64::from(turn) + w.separation * f64::from(separation) + w.risk * f64::from(risk) + w.communication * f64::from(communication);
        let objective = w.length * length_m / p.length_unit + p.penalty * violations;
        Breakdown { objective, length_m, turn, separation, risk, communication }
    }

    fn risk_violations(&self, path: &[DVec2]) -> u32 {
        let per = (self.params.risk_points as usize).max(2) - 1;
        let inside = |q: DVec2| self.keep_out.iter().any(|r| r.contains(q));
        let along: usize = path
            .windows(2)
            .map(|w| {
                let near = || self.keep_out.iter().enumerate().filter(|(i, _)| self.keep_out_boxes.near(*i, w[0], w[1])).map(|(_, r)| r);
                if near().next().is_none() {
                    return 0;
                }
                let hits = (0..per).filter(|&k| near().any(|r| r.contains(w[0].lerp(w[1], k as f64 / per as f64)))).count();
                if hits == 0 && near().any(|r| r.segment_hits(w[0], w[1])) { 1 } else { hits }
            })
            .sum();
        (along + path.last().is_some_and(|g| inside(*g)) as usize) as u32
    }

    /// Whether every UAV reaches every other over path-loss links (relays allowed).
    pub fn connected(&self, positions: &[DVec2]) -> bool {
        let mut adjacency = vec![0u64; positions.len()];
        for a in 0..positions.len() {
            for b in a + 1..positions.len() {
                if self.linked(positions[a], positions[b]) {
                    adjacency[a] |= 1 << b;
                    adjacency[b] |= 1 << a;
                }
            }
        }
        all_reached(&adjacency)
    }

    fn linked(&self, a: DVec2, b: DVec2) -> bool {
        self.radio.linked_between(a, b, || {
            !self.blockers.iter().enumerate().any(|(i, r)| self.blocker_boxes.near(i, a, b) && r.segment_hits(a, b))
        })
    }
}

/// The positions and links of the UAVs other than `i` at every instant (see
/// [`CooperativeProblem::others`]).
#[derive(Debug, Clone)]
pub struct Others {
    i: usize,
    positions: Vec<Vec<DVec2>>,
    links: Vec<Vec<u64>>,
}

/// Largest fleet the objective's link bitmasks hold.
pub const MAX_UAVS: usize = 64;

/// Whether node 0 reaches every node over the symmetric `adjacency` bitmasks.
fn all_reached(adjacency: &[u64]) -> bool {
    let n = adjacency.len();
    if n <= 1 {
        return true;
    }
    let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let mut reached = 1u64;
    loop {
        let grown = (0..n).filter(|&k| reached & (1 << k) != 0).fold(reached, |r, k| r | adjacency[k]);
        if grown == reached {
            return reached == all;
        }
        reached = grown;
    }
}

/// Waypoints (not the ends) where the path turns by more than `limit` radians.
pub fn turn_violations(path: &[DVec2], limit: f64) -> u32 {
    path.windows(3)
        .filter(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            let den = a.length() * b.length();
            den > 0.0 && libm::acos((a.dot(b) / den).clamp(-1.0, 1.0)) > limit
        })
        .count() as u32
}

/// The swarm's outcome: each UAV's path and breakdown (among the others' final paths), the
/// swarm objective (their mean: the Table 6 value) per iteration, and evaluations spent.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    pub paths: Vec<Vec<DVec2>>,
    /// Each UAV's decision vector of `paths`.
    pub decisions: Vec<Vec<f64>>,
    pub breakdowns: Vec<Breakdown>,
    pub curve: Vec<f64>,
    pub evaluations: u64,
}

impl SearchOutcome {
    /// F_obj of the swarm: the mean of the UAVs' objectives.
    pub fn objective(&self) -> f64 {
        self.breakdowns.iter().map(|b| b.objective).sum::<f64>() / self.breakdowns.len().max(1) as f64
    }

    pub fn feasible(&self) -> bool {
        self.breakdowns.iter().all(Breakdown::feasible)
    }
}

/// The swarm's objectives with every UAV on `paths`.
pub fn judge(problem: &CooperativeProblem, paths: &[Vec<DVec2>]) -> Vec<Breakdown> {
    let instants: Vec<Vec<DVec2>> = paths.iter().map(|p| problem.instants(p)).collect();
    paths.iter().enumerate().map(|(i, p)| problem.evaluate(p, &problem.others(i, &instants))).collect()
}

/// What the feasibility gate (ours; the paper flies whatever the search returns) did with
/// one UAV's searched plan before it is flown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanGate {
    /// No segment enters a keep-out region (an obstacle grown by the margin and the UAV's
    /// radius): flown as searched, turn, separation and radio residues (if any) reported.
    Clear,
    /// A segment entered a keep-out region: replaced by the shortest path clear of every
    /// keep-out region ([`clear_path`]), flown at the same swarm time if its speed allows.
    Rerouted,
    /// A segment entered a keep-out region and no clear path exists: the planner faults.
    NoClearPath,
}

impl PlanGate {
    /// As the `plan_gate` metric: 0 clear, 1 rerouted, 2 no clear path.
    pub fn code(self) -> f64 {
        match self {
            PlanGate::Clear => 0.0,
            PlanGate::Rerouted => 1.0,
            PlanGate::NoClearPath => 2.0,
        }
    }
}

/// The gate for UAV `i`: checks every segment of `path` against every keep-out region
/// exactly (not only at eq. 5's risk points, between which a segment can cut a corner), and
/// returns the path to fly.
pub fn gate_plan(problem: &CooperativeProblem, i: usize, path: &[DVec2]) -> (PlanGate, Vec<DVec2>) {
    let enters = path.windows(2).any(|w| problem.keep_out.iter().any(|r| r.segment_hits(w[0], w[1])))
        || path.iter().any(|p| problem.keep_out.iter().any(|r| r.contains(*p)));
    if !enters {
        return (PlanGate::Clear, path.to_vec());
    }
    match clear_path(problem.starts[i], problem.goals[i], &problem.keep_out, problem.bounds) {
        Some((_, clear)) => (PlanGate::Rerouted, clear),
        None => (PlanGate::NoClearPath, path.to_vec()),
    }
}

/// Steps 1–4 (paper 001 §2.4). UAV i's population draws from `streams[i]`. Initial
/// populations are drawn in id order, each scored among the bests known so far (a UAV
/// without a population yet is taken on its straight line); then, every iteration, each UAV
/// in turn runs one iteration of `method` on its objective among the others' current bests,
/// and its best becomes the one the UAVs after it read (Gauss–Seidel order, deterministic).
/// Before each iteration a population's stored best is re-scored among the others' current
/// bests (`incumbents: Rescored`, one evaluation), or keeps the value it had when found
/// (`Kept`, the paper's scheme read literally); the outcome re-scores the final bests
/// together.
pub fn cooperative_search(problem: &CooperativeProblem, method: Method, streams: &mut [RandomStream]) -> Result<SearchOutcome, crate::optim::OptimStatus> {
    let m = problem.starts.len();
    let params = &problem.params;
    let optimiser = method.optimiser();
    let mut bests: Vec<Vec<DVec2>> = (0..m).map(|i| problem.straight(i)).collect();
    let mut instants: Vec<Vec<DVec2>> = bests.iter().map(|p| problem.instants(p)).collect();
    let mut swarms: Vec<Box<dyn Swarm>> = Vec::with_capacity(m);
    for (i, stream) in streams.iter_mut().enumerate().take(m) {
        let others = problem.others(i, &instants);
        let mut f = |x: &[f64]| problem.evaluate(&problem.path(i, x), &others).objective;
        let bounds = problem.box_bounds(i);
        let swarm = optimiser.start(&mut f, BoxProblem { bounds: &bounds, seeds: &[] }, params.population as usize, stream)?;
        bests[i] = problem.path(i, swarm.best().0);
        instants[i] = problem.instants(&bests[i]);
        swarms.push(swarm);
    }
    let total = params.iterations as usize;
    let mut curve = Vec::with_capacity(total);
    let mut rescored = 0u64;
    for t in 0..total {
        for (i, swarm) in swarms.iter_mut().enumerate() {
            let others = problem.others(i, &instants);
            let mut f = |x: &[f64]| problem.evaluate(&problem.path(i, x), &others).objective;
            if params.incumbents == Incumbents::Rescored {
                let value = f(swarm.best().0);
                swarm.rescore_best(value);
                rescored += 1;
            }
            swarm.iterate(&mut f, Progress { t, total }, &mut streams[i]);
            bests[i] = problem.path(i, swarm.best().0);
            instants[i] = problem.instants(&bests[i]);
        }
        let scores = judge(problem, &bests);
        curve.push(scores.iter().map(|b| b.objective).sum::<f64>() / m.max(1) as f64);
    }
    let breakdowns = judge(problem, &bests);
    let evaluations = swarms.iter().map(|s| s.evaluations()).sum::<u64>() + rescored;
    let decisions = swarms.iter().map(|s| s.best().0.to_vec()).collect();
    Ok(SearchOutcome { paths: bests, decisions, breakdowns, curve, evaluations })
}

/// The search `problem.params.search` names: [`joint_search`] on `joint`, or
/// [`cooperative_search`] on the per-UAV `streams`.
pub fn search(problem: &CooperativeProblem, method: Method, joint: &mut RandomStream, streams: &mut [RandomStream]) -> Result<SearchOutcome, crate::optim::OptimStatus> {
    match problem.params.search {
        Search::Joint => joint_search(problem, method, joint, None),
        Search::PerUav => cooperative_search(problem, method, streams),
        Search::Staged => {
            let half = problem.params.iterations / 2;
            let mut first = problem.clone();
            first.params.iterations = half;
            let per_uav = cooperative_search(&first, method, streams)?;
            let mut second = problem.clone();
            second.params.iterations = problem.params.iterations - half;
            let mut outcome = joint_search(&second, method, joint, Some(&per_uav.decisions.concat()))?;
            outcome.evaluations += per_uav.evaluations;
            let mut curve = per_uav.curve;
            curve.append(&mut outcome.curve);
            outcome.curve = curve;
            Ok(outcome)
        }
    }
}

/// §1.3's problem as one decision: a single population of `params.population` over the
/// concatenated decision vectors of every UAV (UAV i's coordinates at i·D), minimising the
/// swarm's F_obj, the mean of the UAVs' objectives each among the others' candidate paths
/// (every incumbent is scored with the swarm it was found in: no stale values).
pub fn joint_search(problem: &CooperativeProblem, method: Method, stream: &mut RandomStream, seed: Option<&[f64]>) -> Result<SearchOutcome, crate::optim::OptimStatus> {
    let m = problem.starts.len();
    let d = problem.dimensions();
    let paths_of = |x: &[f64]| -> Vec<Vec<DVec2>> { (0..m).map(|i| problem.path(i, &x[i * d..(i + 1) * d])).collect() };
    let swarm_objective = |x: &[f64]| judge(problem, &paths_of(x)).iter().map(|b| b.objective).sum::<f64>() / m.max(1) as f64;
    let mut f = |x: &[f64]| swarm_objective(x);
    let bounds: Vec<(f64, f64)> = (0..m).flat_map(|i| problem.box_bounds(i)).collect();
    let params = &problem.params;
    let seeds: Vec<Vec<f64>> = seed.map(|x| vec![x.to_vec()]).unwrap_or_default();
    let mut swarm = method.optimiser().start(&mut f, BoxProblem { bounds: &bounds, seeds: &seeds }, params.population as usize, stream)?;
    let total = params.iterations as usize;
    let mut curve = Vec::with_capacity(total);
    for t in 0..total {
        swarm.iterate(&mut f, Progress { t, total }, stream);
        curve.push(swarm.best().1);
    }
    let best = swarm.best().0;
    let paths = paths_of(best);
    let breakdowns = judge(problem, &paths);
    let decisions = best.chunks(d.max(1)).map(<[f64]>::to_vec).collect();
    Ok(SearchOutcome { paths, decisions, breakdowns, curve, evaluations: swarm.evaluations() })
}

#[cfg(test)]
mod tests {
    use super::*;

    use sortie_algorithms::Disc;

    fn problem(starts: Vec<DVec2>, goals: Vec<DVec2>, keep_out: Vec<Region>) -> CooperativeProblem {
        let params = CachhoParams { waypoints: 4, ..CachhoParams::default() };
        CooperativeProblem::new(starts, goals, keep_out.clone(), keep_out, (DVec2::ZERO, DVec2::splat(100_000.0)), params)
    }

    /// The gate passes a clear plan untouched; a plan whose segment cuts a zone between its
    /// waypoints (no risk point needed) is replaced by a path that stays clear and ends at the
    /// goal; a start inside a zone has no clear path.
    #[test]
    fn the_gate_passes_clear_plans_and_reroutes_the_rest_clear_of_every_zone() {
        let zone = Region::Disc(Disc::new(DVec2::new(50_000.0, 50_000.0), 10_000.0));
        let p = problem(vec![DVec2::new(10_000.0, 50_000.0)], vec![DVec2::new(90_000.0, 50_000.0)], vec![zone.clone()]);
        let detour = vec![p.starts[0], DVec2::new(50_000.0, 70_000.0), p.goals[0]];
        assert_eq!(gate_plan(&p, 0, &detour), (PlanGate::Clear, detour.clone()));
        let through = p.straight(0);
        let (gate, flown) = gate_plan(&p, 0, &through);
        assert_eq!(gate, PlanGate::Rerouted);
        assert_eq!((flown[0], *flown.last().unwrap()), (p.starts[0], p.goals[0]));
        assert!(flown.windows(2).all(|w| !zone.segment_hits(w[0], w[1])), "{flown:?}");
        let inside = problem(vec![DVec2::new(45_000.0, 50_000.0)], vec![DVec2::new(90_000.0, 50_000.0)], vec![zone]);
        assert_eq!(gate_plan(&inside, 0, &inside.straight(0)).0, PlanGate::NoClearPath);
    }

    #[test]
    fn a_clear_straight_path_scores_its_length_in_km() {
        let p = problem(vec![DVec2::new(10_000.0, 10_000.0)], vec![DVec2::new(40_000.0, 50_000.0)], vec![]);
        let path = p.straight(0);
        let b = p.evaluate(&path, &p.others(0, &[p.instants(&path)]));
        assert!(b.feasible(), "{b:?}");
        assert!((b.objective - 50.0).abs() < 1e-9, "3-4-5: 50 km, {}", b.objective);
    }

    #[test]
    fn each_violation_adds_the_penalty() {
        let rock = Region::Disc(Disc::new(DVec2::new(50_000.0, 50_000.0), 6_000.0));
        let p = problem(vec![DVec2::new(10_000.0, 50_000.0)], vec![DVec2::new(90_000.0, 50_000.0)], vec![rock]);
        let through = p.straight(0);
        let b = p.evaluate(&through, &p.others(0, &[p.instants(&through)]));
        // Segment 2 of 3 (26.7–53.3 km… 53.3–80 km): risk points every 1/19 of 26.7 km inside the 12 km chord.
        assert!(b.risk >= 8, "{b:?}");
        assert!((b.objective - (80.0 + 10.0 * f64::from(b.risk))).abs() < 1e-9);
        // A hairpin turns by 180° > 45° at both inner waypoints.
        let hairpin = vec![DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0), DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0)];
        assert_eq!(turn_violations(&hairpin, 45f64.to_radians()), 2);
    }

    /// Two UAVs 60 km apart in the open cannot talk (39.7 km); a third between them relays.
    #[test]
    fn connectivity_allows_relays_and_sees_obstacles() {
        let p = problem(vec![DVec2::ZERO; 3], vec![DVec2::ZERO; 3], vec![]);
        let (a, b, mid) = (DVec2::new(20_000.0, 50_000.0), DVec2::new(80_000.0, 50_000.0), DVec2::new(50_000.0, 50_000.0));
        assert!(!p.connected(&[a, b]));
        assert!(p.connected(&[a, b, mid]));
        let wall = Region::Convex { vertices: vec![DVec2::new(49_000.0, 0.0), DVec2::new(51_000.0, 0.0), DVec2::new(51_000.0, 100_000.0), DVec2::new(49_000.0, 100_000.0)] };
        let walled = problem(vec![], vec![], vec![wall]);
        let (c, d) = (DVec2::new(40_000.0, 50_000.0), DVec2::new(60_000.0, 50_000.0));
        assert!(p.connected(&[c, d]) && !walled.connected(&[c, d]), "20 km: LOS yes, behind the wall no (12.55 km)");
    }

    /// The search is a function of its streams, and it improves on the straight lines
    /// through an obstacle.
    #[test]
    fn the_cooperative_search_is_deterministic_and_finds_a_way_round() {
        let rock = Region::Disc(Disc::new(DVec2::new(50_000.0, 50_000.0), 6_000.0));
        let mut p = problem(
            vec![DVec2::new(10_000.0, 48_000.0), DVec2::new(10_000.0, 56_000.0)],
            vec![DVec2::new(90_000.0, 50_000.0), DVec2::new(90_000.0, 54_000.0)],
            vec![rock],
        );
        p.params.iterations = 60;
        p.params.population = 20;
        let streams = || (0..2).map(|i| RandomStream::new(5, &format!("test/{i}"))).collect::<Vec<_>>();
        let a = cooperative_search(&p, Method::Cachho, &mut streams()).unwrap();
        let b = cooperative_search(&p, Method::Cachho, &mut streams()).unwrap();
        assert_eq!(a.paths, b.paths);
        assert!(a.feasible(), "{:?}", a.breakdowns);
        assert!(a.objective() < 100.0, "{}", a.objective());
        assert_eq!(a.curve.len(), 60);
    }

    /// Every search is a function of its streams; the joint one scores its result as the
    /// swarm it was found in (its breakdowns are the judge's of its paths), its curve never
    /// rises, and the staged one spends both phases' evaluations. All within the work counted.
    #[test]
    fn the_joint_and_staged_searches_are_deterministic_and_judged_together() {
        let rock = Region::Disc(Disc::new(DVec2::new(50_000.0, 50_000.0), 6_000.0));
        let mut p = problem(
            vec![DVec2::new(10_000.0, 48_000.0), DVec2::new(10_000.0, 56_000.0)],
            vec![DVec2::new(90_000.0, 50_000.0), DVec2::new(90_000.0, 54_000.0)],
            vec![rock],
        );
        p.params.iterations = 12;
        p.params.population = 10;
        for kind in [Search::Joint, Search::Staged] {
            p.params.search = kind;
            let run = || {
                let mut streams: Vec<_> = (0..2).map(|i| RandomStream::new(5, &format!("test/{i}"))).collect();
                search(&p, Method::Cachho, &mut RandomStream::new(5, "test/joint"), &mut streams).unwrap()
            };
            let (a, b) = (run(), run());
            assert_eq!(a.paths, b.paths, "{kind:?}");
            assert_eq!(a.breakdowns, judge(&p, &a.paths), "{kind:?}");
            assert_eq!(a.decisions.len(), 2);
            assert_eq!(a.curve.len(), 12, "{kind:?}");
            let joint_part = if kind == Search::Joint { &a.curve[..] } else { &a.curve[6..] };
            assert!(joint_part.windows(2).all(|w| w[1] <= w[0]), "{kind:?}: {:?}", a.curve);
            let counted = p.params.search_work(2.0, 1.0);
            let per_eval_floor = 2.0 * (20.0 * 2.0);
            assert!(a.evaluations as f64 * per_eval_floor <= counted, "{kind:?}: {} evaluations against {counted} units", a.evaluations);
        }
    }

    /// `check`'s work budget ([`CachhoParams::search_work`]) counts each UAV's evaluations
    /// as its optimiser's most plus the rescored bests: the search's own counter never
    /// exceeds it, for any method.
    #[test]
    fn the_search_spends_no_more_evaluations_than_its_work_estimate_counts() {
        let rock = Region::Disc(Disc::new(DVec2::new(50_000.0, 50_000.0), 6_000.0));
        let mut p = problem(
            vec![DVec2::new(10_000.0, 48_000.0), DVec2::new(10_000.0, 56_000.0), DVec2::new(12_000.0, 52_000.0)],
            vec![DVec2::new(90_000.0, 50_000.0), DVec2::new(90_000.0, 54_000.0), DVec2::new(88_000.0, 52_000.0)],
            vec![rock],
        );
        p.params.iterations = 7;
        p.params.population = 6;
        for method in Method::ALL {
            let mut streams: Vec<_> = (0..3).map(|i| RandomStream::new(11, &format!("test/{i}"))).collect();
            let outcome = cooperative_search(&p, method, &mut streams).unwrap();
            // The optimiser's most, and one rescoring of the stored best per iteration.
            let counted = 3.0 * (method.max_evaluations(p.params.population, p.params.iterations) + f64::from(p.params.iterations));
            assert!(outcome.evaluations as f64 <= counted, "{}: {} evaluations, the estimate counts {counted}", method.label(), outcome.evaluations);
            let params = CachhoParams { optimiser: method, ..p.params.clone() };
            let per_evaluation = params.search_work(3.0, 1.0) / counted;
            assert!(per_evaluation >= 3.0 * (20.0 * 2.0 + 5.0 * 3.0 * 4.0), "an evaluation's tests are all counted: {per_evaluation}");
        }
    }
}
