//! The grey wolf optimiser (Mirjalili, Mirjalili & Lewis 2014, "Grey Wolf Optimizer", Adv.
//! Eng. Softw. 69), on the [`Optimiser`] interface; paper 002's baseline.
//!
//! a = 2 − 2t/T; per wolf and dimension, for each leader L ∈ {α, β, δ} (the three best points
//! found so far): A = 2a·r₁ − a, C = 2r₂, X_L = L − A·|C·L − X| (eqs. 3.1–3.6), and the wolf
//! moves to (X_α + X_β + X_δ)/3 (eq. 3.7), clamped into the box. The leaders are kept in
//! order: a new α demotes the old α to β and β to δ (the reference code overwrites α alone).

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, clamp_into, population_fits, uniform_population};

/// GWO has no coefficients beyond its schedule.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Gwo;

impl Optimiser for Gwo {
    fn name(&self) -> &'static str {
        "gwo"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let n = population.max(1);
        if !population_fits(n, problem.bounds.len(), 2) {
            return Err(OptimStatus::PopulationTooLarge);
        }
        let x = uniform_population(problem, n, rng);
        let mut pack =
            Pack { bounds: problem.bounds.to_vec(), leaders: Vec::with_capacity(3), x: Vec::new(), evaluations: 0 };
        for xi in &x {
            let value = f(xi);
            pack.consider(xi, value);
        }
        pack.x = x;
        Ok(Box::new(pack))
    }
}

struct Pack {
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    /// α, β, δ: the best three points so far, best first.
    leaders: Vec<(Vec<f64>, f64)>,
    evaluations: u64,
}

impl Pack {
    fn consider(&mut self, x: &[f64], value: f64) {
        self.evaluations += 1;
        if value.is_nan() {
            return;
        }
        let at = self.leaders.iter().position(|(_, v)| value < *v).unwrap_or(self.leaders.len());
        if at < 3 {
            self.leaders.insert(at, (x.to_vec(), value));
            self.leaders.truncate(3);
        }
    }
}

impl Swarm for Pack {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, progress: Progress, rng: &mut RandomStream) {
        if self.leaders.is_empty() {
            // Nothing finite yet: GWO has no one to follow; re-draw the pack.
            self.x = uniform_population(BoxProblem { bounds: &self.bounds, seeds: &[] }, self.x.len(), rng);
        } else {
            let a = 2.0 - 2.0 * progress.fraction();
            for i in 0..self.x.len() {
                for d in 0..self.bounds.len() {
                    let mut sum = 0.0;
                    for k in 0..3 {
                        let leader = self.leaders[k.min(self.leaders.len() - 1)].0[d];
                        let (r1, r2) = (rng.unit(), rng.unit());
                        let (big_a, c) = (2.0 * a * r1 - a, 2.0 * r2);
                        sum += leader - big_a * (c * leader - self.x[i][d]).abs();
                    }
                    self.x[i][d] = sum / 3.0;
                }
                clamp_into(&mut self.x[i], &self.bounds);
            }
        }
        let wolves = std::mem::take(&mut self.x);
        for xi in &wolves {
            let value = f(xi);
            self.consider(xi, value);
        }
        self.x = wolves;
    }

    fn best(&self) -> (&[f64], f64) {
        self.leaders.first().map_or((&[][..], f64::INFINITY), |(x, v)| (x.as_slice(), *v))
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        if let Some(alpha) = self.leaders.first_mut() {
            alpha.1 = value;
        }
        // Stable: equal leaders keep their order; a NaN goes last.
        self.leaders.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
}
