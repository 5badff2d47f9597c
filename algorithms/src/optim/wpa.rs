//! The wolf pack algorithm (Wu, Zhang & Wu 2013, "New swarm intelligence algorithm — wolf
//! pack algorithm", Syst. Eng. Electron. 35(11); Wu & Zhang 2014, "Wolf pack algorithm for
//! unconstrained global optimization", Math. Probl. Eng. 465082), on the [`Optimiser`]
//! interface.
//!
//! Per iteration, with the lead wolf G the best point so far and per-dimension steps
//! step_a = (ub − lb)/S and step_b = 2 step_a (S = 1000):
//! - scouting: the S_num best wolves after G, S_num drawn in [n/(a + 1), n/a] (a = 4), each
//!   try h = 4 directions x + sin(2πp/h)·step_a, p = 1..h, and move to the best try if it
//!   improves them;
//! - summoning: the other wolves run one step_b toward G per dimension,
//!   x_d ← x_d + step_b (G_d − x_d)/|G_d − x_d|, kept if better;
//! - besieging: every wolf but G tries x_d ← x_d + λ·α(t)·|G_d − x_d|, λ ~ U(−1, 1), kept
//!   if better;
//! - renewal: the R worst wolves, R drawn in [n/(2β), n/β] (β = 6), are re-drawn uniformly.
//!
//! Paper 001's Table 2 gives WPA only "α = 2 − 2t/T"; the 2014 paper's besieging step is a
//! constant. Ours (a reading, not a quotation): α(t) = 2 − 2t/T scales the besieging move, so
//! the siege tightens as the run ends. One scouting round and one summoning step per
//! iteration, so an iteration costs about 2.8 n evaluations (n = pack size).

use crate::rng::RandomStream;

use super::{BoxProblem, OptimStatus, Optimiser, Progress, Swarm, first_population, improves, uniform_population};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wpa {
    /// S: the step factor (steps are the box width / S).
    pub step_factor: f64,
    /// a: the scouting proportion factor.
    pub scout_factor: f64,
    /// h: scouting directions.
    pub directions: u32,
    /// β: the renewal factor.
    pub renewal_factor: f64,
}

impl Default for Wpa {
    fn default() -> Self {
        Self { step_factor: 1000.0, scout_factor: 4.0, directions: 4, renewal_factor: 6.0 }
    }
}

impl Optimiser for Wpa {
    fn name(&self) -> &'static str {
        "wpa"
    }

    fn start(
        &self,
        f: &mut dyn FnMut(&[f64]) -> f64,
        problem: BoxProblem,
        population: usize,
        rng: &mut RandomStream,
    ) -> Result<Box<dyn Swarm>, OptimStatus> {
        let n = population.max(2);
        let (x, fx, lead) = first_population(f, problem, n, 2, rng)?;
        Ok(Box::new(Pack {
            params: *self,
            bounds: problem.bounds.to_vec(),
            best: (x[lead].clone(), fx[lead]),
            x,
            fx,
            evaluations: n as u64,
        }))
    }
}

struct Pack {
    params: Wpa,
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    fx: Vec<f64>,
    best: (Vec<f64>, f64),
    evaluations: u64,
}

impl Pack {
    fn evaluate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, x: &[f64]) -> f64 {
        self.evaluations += 1;
        let value = f(x);
        if improves(value, self.best.1) {
            self.best = (x.to_vec(), value);
        }
        value
    }

    /// Moves wolf i to `candidate` if it is better.
    fn try_move(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, i: usize, mut candidate: Vec<f64>) {
        for (v, (lo, hi)) in candidate.iter_mut().zip(&self.bounds) {
            *v = v.clamp(*lo, *hi);
        }
        let value = self.evaluate(f, &candidate);
        if improves(value, self.fx[i]) {
            self.x[i] = candidate;
            self.fx[i] = value;
        }
    }

    /// Wolf indices best first (NaN last, lower index on ties).
    fn ranked(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.x.len()).collect();
        order.sort_by(|&a, &b| match (self.fx[a].is_nan(), self.fx[b].is_nan()) {
            (false, false) => self.fx[a].total_cmp(&self.fx[b]),
            (p, q) => p.cmp(&q),
        });
        order
    }

    /// A count drawn uniformly in [n/wide, n/narrow] (at least 1).
    fn share(n: usize, wide: f64, narrow: f64, rng: &mut RandomStream) -> usize {
        let lo = (n as f64 / wide).floor() as u64;
        let hi = (n as f64 / narrow).floor() as u64;
        (lo + rng.below(hi.saturating_sub(lo) + 1)).max(1) as usize
    }
}

impl Swarm for Pack {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, progress: Progress, rng: &mut RandomStream) {
        let n = self.x.len();
        let p = self.params;
        let step_a: Vec<f64> = self.bounds.iter().map(|(lo, hi)| (hi - lo) / p.step_factor).collect();
        let order = self.ranked();
        let lead = order[0];
        let scouts = Self::share(n, p.scout_factor + 1.0, p.scout_factor, rng).min(n - 1);
        for &i in &order[1..=scouts] {
            let tries: Vec<Vec<f64>> = (1..=p.directions)
                .map(|k| {
                    let s = libm::sin(2.0 * core::f64::consts::PI * f64::from(k) / f64::from(p.directions.max(1)));
                    self.x[i].iter().zip(&step_a).map(|(x, a)| x + s * a).collect()
                })
                .collect();
            for t in tries {
                self.try_move(f, i, t);
            }
        }
        let g = self.best.0.clone();
        for &i in &order[scouts + 1..] {
            let run: Vec<f64> = self.x[i]
                .iter()
                .zip(&g)
                .zip(&step_a)
                .map(|((x, g), a)| if g == x { *x } else { x + 2.0 * a * (g - x).signum() })
                .collect();
            self.try_move(f, i, run);
        }
        let alpha = 2.0 - 2.0 * progress.fraction();
        let g = self.best.0.clone();
        for i in (0..n).filter(|&i| i != lead) {
            let siege: Vec<f64> =
                self.x[i].iter().zip(&g).map(|(x, g)| x + rng.uniform(-1.0, 1.0) * alpha * (g - x).abs()).collect();
            self.try_move(f, i, siege);
        }
        let renew = Self::share(n, 2.0 * p.renewal_factor, p.renewal_factor, rng).min(n - 1);
        let order = self.ranked();
        for &i in order.iter().rev().take(renew) {
            let fresh = uniform_population(BoxProblem { bounds: &self.bounds, seeds: &[] }, 1, rng).remove(0);
            self.fx[i] = self.evaluate(f, &fresh);
            self.x[i] = fresh;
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
