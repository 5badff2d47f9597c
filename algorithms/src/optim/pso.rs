//! Particle swarm optimisation (paper 000 §3.4, eqs. for v and x) on the [`Optimiser`]
//! interface.

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, argmin, population_fits, uniform_population};

/// PSO's coefficients (paper 000 Table 2: ω = 0.8, c₁ = c₂ = 2; paper 001 uses the same).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pso {
    /// Inertia weight ω.
    pub inertia: f64,
    /// Cognitive coefficient c₁.
    pub c1: f64,
    /// Social coefficient c₂.
    pub c2: f64,
}

impl Default for Pso {
    fn default() -> Self {
        Self { inertia: 0.8, c1: 2.0, c2: 2.0 }
    }
}

/// Paper 000 §3.4: v ← ω v + c₁ r₁ (p − x) + c₂ r₂ (g − x); x ← x + v, with r₁, r₂ ~ U(0,1)
/// drawn per dimension. Not in the paper, and standard practice: velocities are clamped to
/// the box's width and positions to the box (reflecting the velocity), so a particle cannot
/// leave the search space the paper defines. Initial velocities are U(−w, w)·0.1 for box
/// width w.
impl Optimiser for Pso {
    fn name(&self) -> &'static str {
        "pso"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let bounds = problem.bounds.to_vec();
        let n = population.max(1);
        // Positions, velocities and personal bests.
        if !population_fits(n, bounds.len(), 3) {
            return Err(OptimStatus::PopulationTooLarge);
        }
        let x = uniform_population(problem, n, rng);
        let v: Vec<Vec<f64>> =
            (0..n).map(|_| bounds.iter().map(|(lo, hi)| rng.uniform(-(hi - lo), hi - lo) * 0.1).collect()).collect();
        let fx: Vec<f64> = x.iter().map(|xi| f(xi)).collect();
        let g = argmin(&fx);
        Ok(Box::new(PsoSwarm { coefficients: *self, bounds, p: x.clone(), fp: fx, x, v, g, evaluations: n as u64 }))
    }
}

struct PsoSwarm {
    coefficients: Pso,
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    /// Personal bests and their values; `g` indexes the global best.
    p: Vec<Vec<f64>>,
    fp: Vec<f64>,
    g: usize,
    evaluations: u64,
}

impl Swarm for PsoSwarm {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, _: Progress, rng: &mut RandomStream) {
        let Pso { inertia, c1, c2 } = self.coefficients;
        let gbest = self.p[self.g].clone();
        for i in 0..self.x.len() {
            for (d, &(lo, hi)) in self.bounds.iter().enumerate() {
                let (r1, r2) = (rng.unit(), rng.unit());
                let vmax = hi - lo;
                let (x, v) = (&mut self.x[i][d], &mut self.v[i][d]);
                *v = (inertia * *v + c1 * r1 * (self.p[i][d] - *x) + c2 * r2 * (gbest[d] - *x)).clamp(-vmax, vmax);
                *x += *v;
                if *x < lo || *x > hi {
                    *x = x.clamp(lo, hi);
                    *v = -*v * 0.5;
                }
            }
            let value = f(&self.x[i]);
            self.evaluations += 1;
            if value < self.fp[i] {
                self.fp[i] = value;
                self.p[i].clone_from(&self.x[i]);
                if value < self.fp[self.g] {
                    self.g = i;
                }
            }
        }
    }

    fn best(&self) -> (&[f64], f64) {
        (&self.p[self.g], self.fp[self.g])
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        self.fp[self.g] = value;
        self.g = argmin(&self.fp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::optim::Budget;

    const BUDGET: Budget = Budget { population: 50, iterations: 100 };

    fn boxed(bounds: &[(f64, f64)]) -> BoxProblem<'_> {
        BoxProblem { bounds, seeds: &[] }
    }

    #[test]
    fn converges_on_a_shifted_sphere() {
        let mut rng = RandomStream::new(11, "test/pso");
        let target = [3.0, -2.0, 0.5, 7.0];
        let mut f = |x: &[f64]| x.iter().zip(&target).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        let pso = Pso { inertia: 0.7, c1: 1.5, c2: 1.5 };
        let r = pso.minimise(&mut f, boxed(&[(-10.0, 10.0); 4]), BUDGET, &mut rng);
        assert!(r.best_value < 1e-6, "{}", r.best_value);
        assert_eq!(r.status, OptimStatus::IterationLimit);
        assert!(r.curve.windows(2).all(|w| w[1] <= w[0]), "the global best never gets worse");
        assert_eq!(r.curve.len(), 100);
        assert_eq!(r.evaluations, 50 * 101);
    }

    /// With the paper's own Table 2 settings (ω = 0.8, c₁ = c₂ = 2, a swarm known to wander),
    /// PSO still makes steady progress on a smooth 2-D function.
    #[test]
    fn table2_settings_improve_a_smooth_function() {
        let mut rng = RandomStream::new(5, "test/pso");
        let mut f = |x: &[f64]| (x[0] - 1.0) * (x[0] - 1.0) + 10.0 * (x[1] + 0.5) * (x[1] + 0.5);
        let r = Pso::default().minimise(&mut f, boxed(&[(-5.0, 5.0); 2]), BUDGET, &mut rng);
        assert!(r.best_value < 1e-2, "{}", r.best_value);
        let mut g = |x: &[f64]| x[0] * x[0];
        let seeded = BoxProblem { bounds: &[(-5.0, 5.0)], seeds: &[vec![0.0]] };
        let kept = Pso::default().minimise(&mut g, seeded, BUDGET, &mut rng);
        assert_eq!(kept.best_value, 0.0, "a seeded optimum is kept");
    }

    #[test]
    fn a_population_too_large_to_allocate_is_an_outcome_not_an_abort() {
        let mut rng = RandomStream::new(5, "test/pso");
        let bounds = vec![(0.0, 1.0); 1 << 20];
        let problem = BoxProblem { bounds: &bounds, seeds: &[] };
        let huge = Budget { population: usize::MAX / 2, iterations: 1 };
        let r = Pso::default().minimise(&mut |_| 0.0, problem, huge, &mut rng);
        assert_eq!((r.status, r.evaluations), (OptimStatus::PopulationTooLarge, 0));
    }

    #[test]
    fn an_objective_with_no_finite_value_says_so() {
        let mut rng = RandomStream::new(5, "test/pso");
        let r = Pso::default().minimise(&mut |_| f64::NAN, boxed(&[(0.0, 1.0)]), BUDGET, &mut rng);
        assert_eq!(r.status, OptimStatus::NoFiniteValue);
    }
}
