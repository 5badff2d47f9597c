//! The whale optimisation algorithm (Mirjalili & Lewis 2016, "The Whale Optimization
//! Algorithm", Adv. Eng. Softw. 95), on the [`Optimiser`] interface; paper 002's baseline.
//!
//! Per whale per iteration, a = 2 − 2t/T (eq. 2.3), A = 2a·r₁ − a, C = 2r₂ (eqs. 2.3–2.4),
//! p ~ U(0, 1), l ~ U(−1, 1), b = 1:
//! - p < 0.5, |A| < 1: shrinking encirclement, X ← X* − A·|C·X* − X| (eqs. 2.1–2.2);
//! - p < 0.5, |A| ≥ 1: search toward a random whale, X ← X_rand − A·|C·X_rand − X| (2.7–2.8);
//! - p ≥ 0.5: spiral, X ← |X* − X|·e^{bl}·cos(2πl) + X* (eq. 2.5).
//!
//! A, C, p, l and the random whale are drawn once per whale (the equations are vectorial;
//! the reference code draws the random whale per dimension). New positions are clamped into
//! the box; X* is the best point found so far.

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, clamp_into, first_population, improves};

/// WOA's spiral constant b (1 in the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Woa {
    pub spiral: f64,
}

impl Default for Woa {
    fn default() -> Self {
        Self { spiral: 1.0 }
    }
}

impl Optimiser for Woa {
    fn name(&self) -> &'static str {
        "woa"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let n = population.max(1);
        let (x, fx, best) = first_population(f, problem, n, 2, rng)?;
        Ok(Box::new(Pod {
            spiral: self.spiral,
            bounds: problem.bounds.to_vec(),
            leader: x[best].clone(),
            leader_value: fx[best],
            x,
            evaluations: n as u64,
        }))
    }
}

struct Pod {
    spiral: f64,
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    leader: Vec<f64>,
    leader_value: f64,
    evaluations: u64,
}

impl Swarm for Pod {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, progress: Progress, rng: &mut RandomStream) {
        let n = self.x.len();
        let a = 2.0 - 2.0 * progress.fraction();
        let updated: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let (r1, r2) = (rng.unit(), rng.unit());
                let (big_a, c) = (2.0 * a * r1 - a, 2.0 * r2);
                let p = rng.unit();
                let l = rng.uniform(-1.0, 1.0);
                let xi = &self.x[i];
                let mut next: Vec<f64> = if p < 0.5 {
                    let anchor = if big_a.abs() < 1.0 { &self.leader } else { &self.x[rng.below(n as u64) as usize] };
                    anchor.iter().zip(xi).map(|(s, x)| s - big_a * (c * s - x).abs()).collect()
                } else {
                    let coil = libm::exp(self.spiral * l) * libm::cos(2.0 * core::f64::consts::PI * l);
                    self.leader.iter().zip(xi).map(|(s, x)| (s - x).abs() * coil + s).collect()
                };
                clamp_into(&mut next, &self.bounds);
                next
            })
            .collect();
        self.x = updated;
        for x in &self.x {
            let value = f(x);
            self.evaluations += 1;
            if improves(value, self.leader_value) {
                self.leader_value = value;
                self.leader.clone_from(x);
            }
        }
    }

    fn best(&self) -> (&[f64], f64) {
        (&self.leader, self.leader_value)
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        self.leader_value = value;
    }
}
