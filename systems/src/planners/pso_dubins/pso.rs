//! Particle swarm optimisation (paper 000 §3.4, eqs. for v and x): a plain minimiser over a
//! box, with draws from the caller's seeded stream.

use sortie_engine::rng::RandomStream;

/// PSO settings (paper 000 Table 2 defaults live in `PsoParams`).
#[derive(Debug, Clone, Copy)]
pub struct PsoSettings {
    pub particles: usize,
    pub iterations: usize,
    /// Inertia weight ω.
    pub inertia: f64,
    /// Cognitive coefficient c₁.
    pub c1: f64,
    /// Social coefficient c₂.
    pub c2: f64,
}

/// The result of a minimisation.
#[derive(Debug, Clone)]
pub struct PsoResult {
    pub best: Vec<f64>,
    pub best_fitness: f64,
    /// Global best after each iteration (a convergence curve).
    pub history: Vec<f64>,
    pub evaluations: u64,
}

/// Minimises `f` over the box `bounds` (per dimension [lo, hi]). `seeds` are particles placed
/// by the caller (e.g. the unperturbed configuration); the rest start uniformly in the box.
///
/// Paper 000 §3.4: v ← ω v + c₁ r₁ (p − x) + c₂ r₂ (g − x); x ← x + v, with r₁, r₂ ~ U(0,1)
/// drawn per dimension. Not in the paper, and standard practice: velocities are clamped to
/// the box's width and positions to the box (reflecting the velocity), so a particle cannot
/// leave the search space the paper defines.
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    bounds: &[(f64, f64)],
    seeds: &[Vec<f64>],
    s: &PsoSettings,
    rng: &mut RandomStream,
) -> PsoResult {
    let dim = bounds.len();
    let n = s.particles.max(1);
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
    let mut history = Vec::with_capacity(s.iterations);
    for _ in 0..s.iterations {
        let gbest = p[g].clone();
        for i in 0..n {
            for d in 0..dim {
                let (lo, hi) = bounds[d];
                let (r1, r2) = (rng.unit(), rng.unit());
                let vmax = hi - lo;
                v[i][d] = (s.inertia * v[i][d] + s.c1 * r1 * (p[i][d] - x[i][d]) + s.c2 * r2 * (gbest[d] - x[i][d]))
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
        history.push(fp[g]);
    }
    PsoResult { best: p[g].clone(), best_fitness: fp[g], history, evaluations }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE2: PsoSettings = PsoSettings { particles: 50, iterations: 100, inertia: 0.8, c1: 2.0, c2: 2.0 };

    #[test]
    fn converges_on_a_shifted_sphere() {
        let mut rng = RandomStream::new(11, "test/pso");
        let target = [3.0, -2.0, 0.5, 7.0];
        let mut f = |x: &[f64]| x.iter().zip(&target).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        let r = minimize(
            &mut f,
            &[(-10.0, 10.0); 4],
            &[],
            &PsoSettings { inertia: 0.7, c1: 1.5, c2: 1.5, ..TABLE2 },
            &mut rng,
        );
        assert!(r.best_fitness < 1e-6, "{}", r.best_fitness);
        assert!(r.history.windows(2).all(|w| w[1] <= w[0]), "the global best never gets worse");
        assert_eq!(r.evaluations, 50 * 101);
    }

    /// With the paper's own Table 2 settings (ω = 0.8, c₁ = c₂ = 2, a swarm known to wander),
    /// PSO still makes steady progress on a smooth 2-D function.
    #[test]
    fn table2_settings_improve_a_smooth_function() {
        let mut rng = RandomStream::new(5, "test/pso");
        let mut f = |x: &[f64]| (x[0] - 1.0) * (x[0] - 1.0) + 10.0 * (x[1] + 0.5) * (x[1] + 0.5);
        let r = minimize(&mut f, &[(-5.0, 5.0); 2], &[], &TABLE2, &mut rng);
        assert!(r.best_fitness < 1e-2, "{}", r.best_fitness);
        let mut g = |x: &[f64]| x[0] * x[0];
        let seeded = minimize(&mut g, &[(-5.0, 5.0)], &[vec![0.0]], &TABLE2, &mut rng);
        assert_eq!(seeded.best_fitness, 0.0, "a seeded optimum is kept");
    }
}
