//! Population optimisers behind one interface (and, in [`qp`], the convex QP solver the
//! sequential convex programs use), shared by the planners that search a box of
//! decision variables (paper 000's PSO today; paper 001's CACHHO and its baselines, paper
//! 002's WOA next). Pure: no bevy. Every optimiser draws only from the caller's seeded
//! [`RandomStream`], in a fixed order, so a run is a function of (objective, box, budget,
//! stream). The outcome is data ([`OptimStatus`], like Clarabel's `SolverStatus`), with the
//! best value after every iteration for convergence plots. [`active_set`] is the dense QP
//! method of the condensed MPC.

mod abc;
mod aco;
pub mod active_set;
pub mod benchmarks;
pub mod comparison;
mod gwo;
mod hho;
mod pso;
pub mod qp;
mod woa;
mod wpa;

use crate::rng::RandomStream;

pub use abc::Abc;
pub use aco::AcoR;
pub use gwo::Gwo;
pub use hho::{EscapeEnergy, Hho, Initialisation};
pub use pso::Pso;
pub use woa::Woa;
pub use wpa::Wpa;

/// The population optimisers by name: what a scenario's `optimiser:` and the benchmark
/// command's `--optimisers` choose from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// CACHHO, paper 001's chaotic adaptive cycle variant of HHO (the paper's method).
    Cachho,
    /// Harris hawks optimisation as Heidari et al. give it.
    Hho,
    /// Artificial bee colony.
    Abc,
    /// Wolf pack algorithm.
    Wpa,
    /// Particle swarm optimisation.
    Pso,
    /// ACO_R: ant colony optimisation for continuous domains.
    Aco,
    /// Whale optimisation algorithm.
    Woa,
    /// Grey wolf optimiser.
    Gwo,
    /// Ablation (ours): CACHHO without eq. (23)'s inertia (ω ≡ 1), Tent start and periodic
    /// energy kept.
    CachhoNoInertia,
    /// Ablation (ours): HHO with CACHHO's Tent initialisation only.
    HhoTent,
}

impl Method {
    pub const ALL: [Method; 8] =
        [Method::Cachho, Method::Hho, Method::Abc, Method::Wpa, Method::Pso, Method::Aco, Method::Woa, Method::Gwo];
    /// The ablations of CACHHO's parts (not in [`Method::ALL`]: they are not the papers').
    pub const ABLATIONS: [Method; 2] = [Method::CachhoNoInertia, Method::HhoTent];

    /// The method with its papers' default coefficients.
    pub fn optimiser(self) -> Box<dyn Optimiser + Send + Sync> {
        match self {
            Method::Cachho => Box::new(Hho::cachho()),
            Method::Hho => Box::new(Hho::standard()),
            Method::Abc => Box::new(Abc::default()),
            Method::Wpa => Box::new(Wpa::default()),
            Method::Pso => Box::new(Pso::default()),
            Method::Aco => Box::new(AcoR::default()),
            Method::Woa => Box::new(Woa::default()),
            Method::Gwo => Box::new(Gwo),
            Method::CachhoNoInertia => Box::new(Hho { adaptive_inertia: false, ..Hho::cachho() }),
            Method::HhoTent => Box::new(Hho { initialisation: Hho::cachho().initialisation, ..Hho::standard() }),
        }
    }

    /// The most objective evaluations a run of `population` members over `iterations`
    /// iterations can spend, with the method's default coefficients: the initial population,
    /// then per iteration what the update evaluates at most (checked against each swarm's own
    /// counter in the tests below). An f64, so absurd sizes cannot overflow the estimate.
    pub fn max_evaluations(self, population: u32, iterations: u32) -> f64 {
        let n = f64::from(population);
        let per_iteration = match self {
            // A soft or hard besiege with progressive rapid dives evaluates Y, then Z if Y
            // did not improve; the other moves evaluate once.
            Method::Cachho | Method::Hho | Method::CachhoNoInertia | Method::HhoTent => 2.0 * n,
            // Every employed bee, n onlookers, and at most one scout.
            Method::Abc => 2.0 * n + 1.0,
            // Scouts (h tries each) or summoned wolves (one try each), the siege of all but
            // the lead, and at most n − 1 renewed wolves.
            Method::Wpa => (n - 1.0).max(0.0) * (f64::from(Wpa::default().directions.max(1)) + 2.0),
            Method::Pso | Method::Aco | Method::Woa | Method::Gwo => n,
        };
        n + f64::from(iterations) * per_iteration
    }

    pub fn label(self) -> &'static str {
        ["cachho", "hho", "abc", "wpa", "pso", "aco", "woa", "gwo", "cachho-no-omega", "hho-tent"][self as usize]
    }

    pub fn parse(label: &str) -> Option<Self> {
        Self::ALL.into_iter().chain(Self::ABLATIONS).find(|m| m.label().eq_ignore_ascii_case(label))
    }
}

/// A box-bounded minimisation: per-dimension `[lo, hi]`, and points the caller places in
/// the initial population (e.g. a known feasible configuration); the rest start uniformly.
#[derive(Debug, Clone, Copy)]
pub struct BoxProblem<'a> {
    pub bounds: &'a [(f64, f64)],
    pub seeds: &'a [Vec<f64>],
}

/// How much an optimiser may spend: population size and iterations (the initial population
/// is evaluated once more, so `population × (iterations + 1)` evaluations in all).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    pub population: usize,
    pub iterations: usize,
}

/// How a minimisation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptimStatus {
    /// The iteration budget was spent (population optimisers have no convergence test).
    IterationLimit,
    /// No evaluated point had a finite objective value.
    NoFiniteValue,
    /// The population (`population × dimensions` values) could not be allocated; nothing
    /// was evaluated.
    PopulationTooLarge,
}

/// The outcome of a minimisation.
#[derive(Debug, Clone)]
pub struct Optimum {
    pub status: OptimStatus,
    /// The best point found, and its objective value.
    pub best: Vec<f64>,
    pub best_value: f64,
    /// The best value after each iteration (never increasing).
    pub curve: Vec<f64>,
    pub evaluations: u64,
}

/// Where a run is: iteration `t` of `total` (t = 0 is the first update after the initial
/// population), for the schedules that depend on t/T (HHO's escape energy, WOA's and GWO's
/// a, WPA's α).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    pub t: usize,
    pub total: usize,
}

impl Progress {
    /// t / T in [0, 1).
    pub fn fraction(self) -> f64 {
        self.t as f64 / self.total.max(1) as f64
    }
}

/// A population in flight: one [`Optimiser`]'s state between iterations, so callers can
/// interleave several (paper 001's cooperative search: one population per UAV, each
/// iteration reading the others' current bests).
pub trait Swarm {
    /// One iteration: update every member and evaluate it.
    fn iterate(&mut self, objective: &mut dyn FnMut(&[f64]) -> f64, progress: Progress, rng: &mut RandomStream);
    /// The best point found so far, and its value.
    fn best(&self) -> (&[f64], f64);
    /// Objective evaluations so far.
    fn evaluations(&self) -> u64;
    /// The objective has changed (paper 001's per-UAV search: the other UAVs moved): the
    /// best point is now worth `value`, and the best is whichever stored point is now least.
    /// The other stored values are left as they are.
    fn rescore_best(&mut self, value: f64);
}

/// A population optimiser over a box.
pub trait Optimiser {
    /// Its name in reports (`pso`).
    fn name(&self) -> &'static str;

    /// Draws and evaluates the initial population (`budget.population` members), or says
    /// why it cannot ([`OptimStatus::PopulationTooLarge`]).
    fn start(
        &self,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus>;

    /// Minimises `objective` over `problem`'s box within `budget`, drawing from `rng`.
    fn minimise(
        &self,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        budget: Budget,
        rng: &mut RandomStream,
    ) -> Optimum {
        let mut swarm = match self.start(objective, problem, budget.population, rng) {
            Ok(swarm) => swarm,
            Err(_) => return population_too_large(),
        };
        let mut curve = Vec::with_capacity(budget.iterations.min(1 << 20));
        for t in 0..budget.iterations {
            swarm.iterate(objective, Progress { t, total: budget.iterations }, rng);
            curve.push(swarm.best().1);
        }
        let (best, best_value) = swarm.best();
        Optimum {
            status: status_of(best_value),
            best: best.to_vec(),
            best_value,
            curve,
            evaluations: swarm.evaluations(),
        }
    }
}

/// The best of `values` (lowest index on ties; NaN never wins).
fn argmin(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v < values[best] || values[best].is_nan() && !v.is_nan() {
            best = i;
        }
    }
    best
}

/// Whether `value` is better than `best` (a NaN best is beaten by anything that is not NaN).
fn improves(value: f64, best: f64) -> bool {
    value < best || best.is_nan() && !value.is_nan()
}

/// Clamps every coordinate of `x` into the box.
fn clamp_into(x: &mut [f64], bounds: &[(f64, f64)]) {
    for (v, (lo, hi)) in x.iter_mut().zip(bounds) {
        *v = if v.is_nan() { *lo } else { v.clamp(*lo, *hi) };
    }
}

/// The initial population: the caller's seed points (clamped), then uniform draws, member
/// by member, dimension by dimension.
fn uniform_population(problem: BoxProblem, n: usize, rng: &mut RandomStream) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| match problem.seeds.get(i) {
            Some(seed) => {
                let mut x = seed.clone();
                x.resize(problem.bounds.len(), 0.0);
                clamp_into(&mut x, problem.bounds);
                x
            }
            None => problem.bounds.iter().map(|(lo, hi)| rng.uniform(*lo, *hi)).collect(),
        })
        .collect()
}

/// The first population of most optimisers: `n` members (`copies` vectors of them must fit),
/// drawn by [`uniform_population`] and evaluated in order; with the index of the best.
#[allow(clippy::type_complexity)]
fn first_population(
    f: &mut dyn FnMut(&[f64]) -> f64,
    problem: BoxProblem,
    n: usize,
    copies: usize,
    rng: &mut RandomStream,
) -> Result<(Vec<Vec<f64>>, Vec<f64>, usize), OptimStatus> {
    if !population_fits(n, problem.bounds.len(), copies) {
        return Err(OptimStatus::PopulationTooLarge);
    }
    let x = uniform_population(problem, n, rng);
    let fx: Vec<f64> = x.iter().map(|xi| f(xi)).collect();
    let best = argmin(&fx);
    Ok((x, fx, best))
}

/// A standard normal draw (Box–Muller on two uniforms; `libm` for the transcendentals).
fn gaussian(rng: &mut RandomStream) -> f64 {
    let u1 = 1.0 - rng.unit();
    let u2 = rng.unit();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2)
}

/// Whether `population × dimensions` values, `copies` times over, can be allocated; checked
/// before an optimiser allocates, so an absurd request is an outcome, not an abort.
fn population_fits(population: usize, dimensions: usize, copies: usize) -> bool {
    let entries = population.checked_mul(dimensions.max(1)).and_then(|e| e.checked_mul(copies));
    entries.is_some_and(|e| Vec::<f64>::new().try_reserve_exact(e).is_ok())
}

/// What an optimiser returns when its population cannot be allocated.
fn population_too_large() -> Optimum {
    Optimum {
        status: OptimStatus::PopulationTooLarge,
        best: Vec::new(),
        best_value: f64::INFINITY,
        curve: Vec::new(),
        evaluations: 0,
    }
}

/// The status of a finished run, from its best value.
fn status_of(best_value: f64) -> OptimStatus {
    if best_value.is_finite() { OptimStatus::IterationLimit } else { OptimStatus::NoFiniteValue }
}

#[cfg(test)]
mod suite {
    //! Every optimiser against Table 1's functions: deterministic per seed, the curve never
    //! rises, and the easy unimodal functions reach their optimum.

    use super::benchmarks::Benchmark;
    use super::*;

    fn run(method: Method, function: Benchmark, dimensions: usize, budget: Budget, seed: u64) -> Optimum {
        let mut rng = RandomStream::new(seed, "test/suite");
        let mut noise = RandomStream::new(seed, "test/noise");
        let bounds = function.bounds(dimensions);
        method.optimiser().minimise(
            &mut |x| function.evaluate(x, &mut noise),
            BoxProblem { bounds: &bounds, seeds: &[] },
            budget,
            &mut rng,
        )
    }

    /// The work budgets (cachho's search, pso_dubins' evaluations) trust
    /// [`Method::max_evaluations`]: it must bound what each swarm's own counter measures, on
    /// every function (their acceptance rules differ) and at small and large populations.
    #[test]
    fn max_evaluations_bounds_every_optimisers_measured_count() {
        for method in Method::ALL.into_iter().chain(Method::ABLATIONS) {
            for function in Benchmark::ALL {
                for (population, iterations) in [(2, 1), (3, 9), (12, 15), (40, 6)] {
                    let budget = Budget { population, iterations };
                    let o = run(method, function, 4, budget, 17);
                    let bound = method.max_evaluations(population as u32, iterations as u32);
                    assert!(
                        o.evaluations as f64 <= bound,
                        "{} on {} (n {population}, T {iterations}): {} evaluations, bound {bound}",
                        method.label(),
                        function.label(),
                        o.evaluations
                    );
                    assert!(o.evaluations as f64 >= (population * (iterations + 1)) as f64 * 0.5, "the counter counts");
                }
            }
        }
    }

    #[test]
    fn every_optimiser_is_byte_deterministic_and_monotone_on_every_function() {
        let budget = Budget { population: 12, iterations: 15 };
        for method in Method::ALL.into_iter().chain(Method::ABLATIONS) {
            for function in Benchmark::ALL {
                let a = run(method, function, 6, budget, 9);
                let b = run(method, function, 6, budget, 9);
                let bits = |o: &Optimum| {
                    (o.best.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), o.best_value.to_bits(), o.evaluations)
                };
                assert_eq!(bits(&a), bits(&b), "{} on {}", method.label(), function.label());
                assert_eq!(a.status, OptimStatus::IterationLimit);
                assert_eq!(a.curve.len(), 15);
                assert!(
                    a.curve.windows(2).all(|w| w[1] <= w[0]),
                    "{} on {}: the best got worse",
                    method.label(),
                    function.label()
                );
                let bounds = function.bounds(6);
                assert!(
                    a.best.iter().zip(&bounds).all(|(v, (lo, hi))| (lo..=hi).contains(&v)),
                    "{} left the box",
                    method.label()
                );
                assert!(a.evaluations >= 12 * 16 / 2, "{}: {} evaluations", method.label(), a.evaluations);
                let c = run(method, function, 6, budget, 10);
                assert_ne!(a.best, c.best, "{} on {}: another seed, another run", method.label(), function.label());
            }
        }
    }

    /// Sphere (f1), Schwefel 2.22 (f3) and De Jong (f5) in 10 dimensions, population 50, 300
    /// iterations: each optimiser gets within its stated tolerance of 0. The tolerances are
    /// what each method reaches with its papers' coefficients, an order of magnitude or more
    /// below what it reached on seed 0: HHO, CACHHO and WOA 1e-30, GWO 1e-15, ABC 1e-4, ACO_R
    /// and WPA (fixed steps of 1/1000 of the box) 1e-3. PSO with Table 2's ω = 0.8,
    /// c₁ = c₂ = 2 converges slowly (paper 001's own Table 3 has it at 12.4 on f1 after 5 000
    /// iterations): within 1 % of D·h² (h the box's half-width).
    #[test]
    fn the_easy_unimodal_functions_reach_their_optimum() {
        let budget = Budget { population: 50, iterations: 300 };
        for method in Method::ALL.into_iter().chain(Method::ABLATIONS) {
            for function in [Benchmark::F1, Benchmark::F3, Benchmark::F5] {
                let h = function.half_width();
                let tolerance = match method {
                    Method::Cachho | Method::Hho | Method::Woa | Method::CachhoNoInertia | Method::HhoTent => 1e-30,
                    Method::Gwo => 1e-15,
                    Method::Abc => 1e-4,
                    Method::Aco | Method::Wpa => 1e-3,
                    Method::Pso => 1e-2 * 10.0 * h * h,
                };
                let got = run(method, function, 10, budget, 1).best_value;
                assert!(got <= tolerance, "{} on {}: {got:e} > {tolerance:e}", method.label(), function.label());
            }
        }
    }

    /// When the objective moves (paper 001's per-UAV search: the other UAVs moved), a best
    /// kept at its old value blocks every candidate that does not beat that value; rescored,
    /// the best is whatever the swarm holds that is least under the new objective. The sphere
    /// shifts by 3 in every coordinate after 3 iterations: with the best's value rescored
    /// every iteration, the swarm's best value stays the true value of its best point and
    /// the swarm gets near the new optimum; a kept stale value (here the old optimum's, 0)
    /// holds the old point.
    #[test]
    fn a_rescored_best_follows_a_moving_objective_and_a_kept_one_does_not() {
        let bounds = vec![(-10.0, 10.0); 4];
        let shifted = |x: &[f64]| x.iter().map(|v| (v - 3.0) * (v - 3.0)).sum::<f64>();
        for method in Method::ALL.into_iter().chain(Method::ABLATIONS) {
            let mut rescored_near = false;
            for rescore in [true, false] {
                let mut rng = RandomStream::new(7, "test/rescore");
                let problem = BoxProblem { bounds: &bounds, seeds: &[] };
                let mut sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
                let mut swarm =
                    method.optimiser().start(&mut sphere, problem, 30, &mut rng).expect("a population of 30 fits");
                for t in 0..3 {
                    swarm.iterate(&mut sphere, Progress { t, total: 200 }, &mut rng);
                }
                swarm.rescore_best(0.0);
                let mut moved = |x: &[f64]| shifted(x);
                for t in 3..200 {
                    if rescore {
                        let value = shifted(swarm.best().0);
                        swarm.rescore_best(value);
                    }
                    swarm.iterate(&mut moved, Progress { t, total: 200 }, &mut rng);
                }
                let (best, value) = swarm.best();
                if rescore {
                    assert_eq!(value, shifted(best), "{}: the best's value is its value now", method.label());
                    rescored_near = shifted(best) < 1.0;
                } else {
                    assert_eq!(value, 0.0, "{}: the kept stale value is never beaten", method.label());
                }
            }
            assert!(rescored_near, "{}: rescored, the swarm reaches the moved optimum", method.label());
        }
    }
}
