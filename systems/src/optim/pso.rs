//! Particle swarm optimisation (paper 000 §3.4, eqs. for v and x) on the [`Optimiser`]
//! interface.

use sortie_engine::rng::RandomStream;

use super::{BoxProblem, Budget, Optimiser, Optimum, population_fits, population_too_large, status_of};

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

    fn minimise(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        budget: Budget,
        rng: &mut RandomStream,
    ) -> Optimum {
        let (bounds, seeds) = (problem.bounds, problem.seeds);
        let dim = bounds.len();
        let n = budget.population.max(1);
        // Positions, velocities and personal bests.
        if !population_fits(n, dim, 3) {
            return population_too_large();
        }
        let mut x: Vec<Vec<f64>> = (0..n)
            .map(|i| match seeds.get(i) {
                Some(seed) => seed.iter().zip(bounds).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect(),
                None => bounds.iter().map(|(lo, hi)| rng.uniform(*lo, *hi)).collect(),
            })
            .collect();
        let mut v: Vec<Vec<f64>> =
            (0..n).map(|_| bounds.iter().map(|(lo, hi)| rng.uniform(-(hi - lo), hi - lo) * 0.1).collect()).collect();
        let mut evaluations = 0;
        let mut fx: Vec<f64> = x
            .iter()
            .map(|xi| {
                evaluations += 1;
                f(xi)
            })
            .collect();
        let mut p = x.clone();
        let mut fp = fx.clone();
        let mut g = 0;
        for i in 1..n {
            if fp[i] < fp[g] {
                g = i;
            }
        }
        let mut curve = Vec::with_capacity(budget.iterations);
        for _ in 0..budget.iterations {
            let gbest = p[g].clone();
            for i in 0..n {
                for d in 0..dim {
                    let (lo, hi) = bounds[d];
                    let (r1, r2) = (rng.unit(), rng.unit());
                    let vmax = hi - lo;
                    v[i][d] = (self.inertia * v[i][d]
                        + self.c1 * r1 * (p[i][d] - x[i][d])
                        + self.c2 * r2 * (gbest[d] - x[i][d]))
                        .clamp(-vmax, vmax);
                    x[i][d] += v[i][d];
                    if x[i][d] < lo || x[i][d] > hi {
                        x[i][d] = x[i][d].clamp(lo, hi);
                        v[i][d] = -v[i][d] * 0.5;
                    }
                }
                fx[i] = f(&x[i]);
                evaluations += 1;
                if fx[i] < fp[i] {
                    fp[i] = fx[i];
                    p[i].clone_from(&x[i]);
                    if fp[i] < fp[g] {
                        g = i;
                    }
                }
            }
            curve.push(fp[g]);
        }
        Optimum { status: status_of(fp[g]), best: p[g].clone(), best_value: fp[g], curve, evaluations }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::optim::OptimStatus;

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
