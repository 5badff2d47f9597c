//! Ant colony optimisation for continuous domains: ACO_R (Socha & Dorigo 2008, "Ant colony
//! optimization for continuous domains", EJOR 185), on the [`Optimiser`] interface.
//!
//! Paper 001's Table 2 gives discrete-ACO parameters (α = 1, β = 2, ρ = 0.1, Q = 1: pheromone
//! and heuristic exponents, evaporation, deposit) without saying how it made ACO continuous.
//! ACO_R is the standard continuous ACO and has none of them: its "pheromone" is an archive of
//! the k best solutions. Ours: k = population, `population` ants per iteration, locality
//! q = 0.5 and pheromone spread ξ = 1 (mealpy's `OriginalACOR` defaults, the peer we time
//! against). Per ant: pick archive member l with probability ∝ w_l = exp(−(l − 1)² / (2q²k²))
//! (rank l, best first; eq. 8); per dimension d sample N(s_l,d, σ_d),
//! σ_d = ξ Σ_e |s_e,d − s_l,d| / (k − 1) (eq. 9), clamped into the box. The archive keeps the
//! best k of itself and the new ants.

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, gaussian, population_fits, uniform_population};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcoR {
    /// q: how strongly the best-ranked solutions are preferred (smaller: greedier).
    pub locality: f64,
    /// ξ: the spread of the sampling Gaussians (larger: slower convergence).
    pub spread: f64,
}

impl Default for AcoR {
    fn default() -> Self {
        Self { locality: 0.5, spread: 1.0 }
    }
}

impl Optimiser for AcoR {
    fn name(&self) -> &'static str {
        "aco"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let k = population.max(2);
        if !population_fits(k, problem.bounds.len(), 3) {
            return Err(OptimStatus::PopulationTooLarge);
        }
        let mut archive: Vec<(Vec<f64>, f64)> = uniform_population(problem, k, rng)
            .into_iter()
            .map(|x| {
                let v = f(&x);
                (x, v)
            })
            .collect();
        sort_archive(&mut archive);
        let q = self.locality * k as f64;
        let weights: Vec<f64> = (0..k).map(|l| libm::exp(-((l * l) as f64) / (2.0 * q * q))).collect();
        Ok(Box::new(Archive {
            spread: self.spread,
            bounds: problem.bounds.to_vec(),
            archive,
            weights,
            evaluations: k as u64,
        }))
    }
}

/// Best first; NaN last; ties keep their order (a stable sort).
fn sort_archive(archive: &mut [(Vec<f64>, f64)]) {
    archive.sort_by(|a, b| match (a.1.is_nan(), b.1.is_nan()) {
        (false, false) => a.1.total_cmp(&b.1),
        (x, y) => x.cmp(&y),
    });
}

struct Archive {
    spread: f64,
    bounds: Vec<(f64, f64)>,
    archive: Vec<(Vec<f64>, f64)>,
    weights: Vec<f64>,
    evaluations: u64,
}

impl Archive {
    /// Rank l drawn with probability ∝ w_l.
    fn pick(&self, rng: &mut RandomStream) -> usize {
        let total: f64 = self.weights.iter().sum();
        let mut r = rng.unit() * total;
        for (l, w) in self.weights.iter().enumerate() {
            if r < *w {
                return l;
            }
            r -= w;
        }
        self.weights.len() - 1
    }
}

impl Swarm for Archive {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, _: Progress, rng: &mut RandomStream) {
        let k = self.archive.len();
        let ants: Vec<Vec<f64>> = (0..k)
            .map(|_| {
                let l = self.pick(rng);
                let guide = &self.archive[l].0;
                (0..self.bounds.len())
                    .map(|d| {
                        let spread: f64 = self.archive.iter().map(|(s, _)| (s[d] - guide[d]).abs()).sum::<f64>();
                        let sigma = self.spread * spread / (k - 1) as f64;
                        let (lo, hi) = self.bounds[d];
                        (guide[d] + sigma * gaussian(rng)).clamp(lo, hi)
                    })
                    .collect()
            })
            .collect();
        for ant in ants {
            let value = f(&ant);
            self.evaluations += 1;
            self.archive.push((ant, value));
        }
        sort_archive(&mut self.archive);
        self.archive.truncate(k);
    }

    fn best(&self) -> (&[f64], f64) {
        (&self.archive[0].0, self.archive[0].1)
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        if let Some(best) = self.archive.first_mut() {
            best.1 = value;
        }
        sort_archive(&mut self.archive);
    }
}
