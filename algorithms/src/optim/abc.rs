//! The artificial bee colony (Karaboga 2005, "An idea based on honey bee swarm for numerical
//! optimization", TR06, Erciyes Univ.; Karaboga & Basturk 2007, J. Global Optim. 39), on the
//! [`Optimiser`] interface.
//!
//! A colony of `population` bees tends SN = ⌈population / 2⌉ food sources (half employed
//! bees, half onlookers, as in Karaboga's code). Per iteration:
//! - employed phase: each source i tries v = x_i with one random dimension j moved,
//!   v_j = x_ij + φ(x_ij − x_kj), φ ~ U(−1, 1), k ≠ i random; greedy selection, and a trial
//!   counter that grows when v is not better;
//! - onlooker phase: SN further tries, walking the sources cyclically and trying source i
//!   with probability 0.9·fit_i / max fit + 0.1, fit = 1/(1 + f) for f ≥ 0 and 1 + |f|
//!   otherwise (Karaboga's reference code; the papers' fit_i / Σ fit ranks the same way);
//! - scout phase: the source with the most failed trials, if above `limit` (20 in paper 001
//!   Table 2), is abandoned for a uniform random one.

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, first_population, improves, uniform_population};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Abc {
    /// Failed trials after which a source is abandoned.
    pub limit: u32,
}

impl Default for Abc {
    fn default() -> Self {
        Self { limit: 20 }
    }
}

impl Optimiser for Abc {
    fn name(&self) -> &'static str {
        "abc"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let sources = population.max(2).div_ceil(2);
        let (x, fx, best) = first_population(f, problem, sources, 2, rng)?;
        Ok(Box::new(Colony {
            limit: self.limit,
            bounds: problem.bounds.to_vec(),
            best: (x[best].clone(), fx[best]),
            trials: vec![0; sources],
            x,
            fx,
            evaluations: sources as u64,
        }))
    }
}

struct Colony {
    limit: u32,
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    fx: Vec<f64>,
    trials: Vec<u32>,
    best: (Vec<f64>, f64),
    evaluations: u64,
}

impl Colony {
    /// One neighbourhood try around source i, kept if better.
    fn explore(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, i: usize, rng: &mut RandomStream) {
        let n = self.x.len();
        let j = rng.below(self.bounds.len().max(1) as u64) as usize;
        let k = if n > 1 { (i + 1 + rng.below(n as u64 - 1) as usize) % n } else { i };
        let phi = rng.uniform(-1.0, 1.0);
        let mut v = self.x[i].clone();
        if let Some(vj) = v.get_mut(j) {
            let (lo, hi) = self.bounds[j];
            *vj = (*vj + phi * (self.x[i][j] - self.x[k][j])).clamp(lo, hi);
        }
        let value = self.evaluate(f, &v);
        if improves(value, self.fx[i]) {
            self.x[i] = v;
            self.fx[i] = value;
            self.trials[i] = 0;
        } else {
            self.trials[i] += 1;
        }
    }

    fn evaluate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, x: &[f64]) -> f64 {
        self.evaluations += 1;
        let value = f(x);
        if improves(value, self.best.1) {
            self.best = (x.to_vec(), value);
        }
        value
    }
}

/// Karaboga's fitness of an objective value (larger is better).
fn fitness(value: f64) -> f64 {
    if value.is_nan() {
        0.0
    } else if value >= 0.0 {
        1.0 / (1.0 + value)
    } else {
        1.0 + value.abs()
    }
}

impl Swarm for Colony {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, _: Progress, rng: &mut RandomStream) {
        let n = self.x.len();
        for i in 0..n {
            self.explore(f, i, rng);
        }
        let fit: Vec<f64> = self.fx.iter().map(|&v| fitness(v)).collect();
        let top = fit.iter().copied().fold(0.0, f64::max);
        // Karaboga's roulette: p_i = 0.9 fit_i / max fit + 0.1, walking the sources cyclically
        // (every source has p ≥ 0.1, so the walk ends).
        let (mut sent, mut i) = (0, 0);
        while sent < n {
            let p = if top > 0.0 { 0.9 * fit[i] / top + 0.1 } else { 1.0 };
            if rng.unit() < p {
                sent += 1;
                self.explore(f, i, rng);
            }
            i = (i + 1) % n;
        }
        let tired = (0..n).max_by_key(|&i| (self.trials[i], std::cmp::Reverse(i))).unwrap_or(0);
        if self.trials[tired] > self.limit {
            let fresh = uniform_population(BoxProblem { bounds: &self.bounds, seeds: &[] }, 1, rng).remove(0);
            self.fx[tired] = self.evaluate(f, &fresh);
            self.x[tired] = fresh;
            self.trials[tired] = 0;
        }
    }

    fn best(&self) -> (&[f64], f64) {
        (&self.best.0, self.best.1)
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        self.best.1 = value;
    }
}
