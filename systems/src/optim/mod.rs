//! Population optimisers behind one interface (and, in [`qp`], the convex QP solver the
//! sequential convex programs use), shared by the planners that search a box of
//! decision variables (paper 000's PSO today; paper 001's CACHHO and its baselines, paper
//! 002's WOA next). Pure: no bevy. Every optimiser draws only from the caller's seeded
//! [`RandomStream`], in a fixed order, so a run is a function of (objective, box, budget,
//! stream). The outcome is data ([`OptimStatus`], like Clarabel's `SolverStatus`), with the
//! best value after every iteration for convergence plots.

mod pso;
pub mod qp;

use sortie_engine::rng::RandomStream;

pub use pso::Pso;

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

/// A population optimiser over a box.
pub trait Optimiser {
    /// Its name in reports (`pso`).
    fn name(&self) -> &'static str;
    /// Minimises `objective` over `problem`'s box within `budget`, drawing from `rng`.
    fn minimise(
        &self,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        budget: Budget,
        rng: &mut RandomStream,
    ) -> Optimum;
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
