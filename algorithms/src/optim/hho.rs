//! Harris hawks optimisation (Heidari et al. 2019, "Harris hawks optimization: Algorithm and
//! applications", FGCS 97) and paper 001's chaotic adaptive cycle variant CACHHO (§2.2–2.3,
//! Algorithm 1), on the [`Optimiser`] interface. One implementation, three switches: the
//! initialisation (uniform, or the Tent map of eq. (18)–(19)), the prey-energy schedule
//! (linear eq. (13), or the periodic nonlinear eq. (20)–(22)) and the adaptive inertia ω of
//! eq. (23) in the position updates (eqs. (24)–(27)).
//!
//! Our readings where the papers leave room, each standard in HHO implementations:
//! - E_r = E₀·E with E₀ ~ U(−1, 1) drawn per hawk per iteration (paper 001 writes
//!   `E_r = E_0 · E_r`, a slip for E₀·E). The siege formulas' "E" is this escape energy E_r,
//!   as in Heidari's reference code.
//! - λ ~ U(0, 1) chooses between the plain and the rapid-dive sieges, J = 2(1 − r₅).
//! - The average position X_m is taken once per iteration, before any hawk moves.
//! - A dive compares with the hawk's value from the last evaluation (the reference code
//!   re-evaluates the unchanged hawk); Y is kept if better, else Z = Y + S·LF(D) if better,
//!   else the hawk stays. Every new position is clamped into the box.
//! - Lévy flight (Mantegna): LF = 0.01·u·σ/|v|^{1/β}, u, v ~ N(0, 1),
//!   σ = (Γ(1+β) sin(πβ/2) / (Γ((1+β)/2) β 2^{(β−1)/2}))^{1/β}, β = 1.5; S ~ U(0, 1)^D.
//! - Tent initialisation: one U(0, 1) draw z per dimension for the first hawk, the map
//!   z ← μz (z < 0.5) or μ(1 − z) applied once per following hawk, Y = lb + z(ub − lb).

use crate::rng::RandomStream;

use super::{
    BoxProblem, OptimStatus, Optimiser, Progress, Swarm, argmin, clamp_into, gaussian, improves, population_fits,
    uniform_population,
};

/// How the initial population is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Initialisation {
    Uniform,
    /// Paper 001 eq. (18)–(19), chaos coefficient μ (1.999).
    Tent {
        mu: f64,
    },
}

/// The prey energy factor E(t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EscapeEnergy {
    /// HHO, paper 001 eq. (13): E = 2(1 − t/T).
    Linear,
    /// CACHHO, eq. (22): E = 2√(1 − (t/T)²)·cos((2k + ½)π t/T), k cycles.
    Periodic { k: u32 },
}

impl EscapeEnergy {
    fn at(self, progress: Progress) -> f64 {
        let s = progress.fraction();
        match self {
            EscapeEnergy::Linear => 2.0 * (1.0 - s),
            EscapeEnergy::Periodic { k } => {
                2.0 * libm::sqrt((1.0 - s * s).max(0.0))
                    * libm::cos((2.0 * f64::from(k) + 0.5) * core::f64::consts::PI * s)
            }
        }
    }
}

/// HHO or CACHHO (see the module).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hho {
    pub initialisation: Initialisation,
    pub energy: EscapeEnergy,
    /// Eq. (23)'s ω = exp(−tan³(π t / 2T)) on X_rabbit in eqs. (24)–(27) (CACHHO), else 1.
    pub adaptive_inertia: bool,
    /// β of the Lévy flight (1.5 in both papers).
    pub levy_beta: f64,
}

impl Hho {
    /// Standard HHO (paper 001 Table 2: β = 1.5, E = 2(1 − t/T)).
    pub fn standard() -> Self {
        Self {
            initialisation: Initialisation::Uniform,
            energy: EscapeEnergy::Linear,
            adaptive_inertia: false,
            levy_beta: 1.5,
        }
    }

    /// CACHHO (paper 001 Table 2: μ = 1.999, β = 1.5, k = 2).
    pub fn cachho() -> Self {
        Self {
            initialisation: Initialisation::Tent { mu: 1.999 },
            energy: EscapeEnergy::Periodic { k: 2 },
            adaptive_inertia: true,
            levy_beta: 1.5,
        }
    }

    /// Eq. (23), ω = exp(−tan³(π t / 2T)) (→ 0 as t → T), or 1 for HHO.
    fn inertia(&self, progress: Progress) -> f64 {
        if !self.adaptive_inertia {
            return 1.0;
        }
        let tan = libm::tan(core::f64::consts::FRAC_PI_2 * progress.fraction());
        libm::exp(-(tan * tan * tan))
    }
}

impl Optimiser for Hho {
    fn name(&self) -> &'static str {
        if *self == Hho::cachho() { "cachho" } else { "hho" }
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
        let x = match self.initialisation {
            Initialisation::Uniform => uniform_population(problem, n, rng),
            Initialisation::Tent { mu } => tent_population(problem, n, mu, rng),
        };
        let fx: Vec<f64> = x.iter().map(|xi| f(xi)).collect();
        let best = argmin(&fx);
        let sigma = levy_sigma(self.levy_beta);
        Ok(Box::new(Hawks {
            method: *self,
            bounds: problem.bounds.to_vec(),
            rabbit: x[best].clone(),
            rabbit_value: fx[best],
            x,
            fx,
            sigma,
            evaluations: n as u64,
        }))
    }
}

/// Eq. (18)–(19): seeds first, then the Tent sequence down the population (see the module).
fn tent_population(problem: BoxProblem, n: usize, mu: f64, rng: &mut RandomStream) -> Vec<Vec<f64>> {
    let mut z: Vec<f64> = problem.bounds.iter().map(|_| rng.unit()).collect();
    (0..n)
        .map(|i| {
            if i > 0 {
                for v in &mut z {
                    *v = if *v < 0.5 { mu * *v } else { mu * (1.0 - *v) };
                }
            }
            match problem.seeds.get(i) {
                Some(seed) => {
                    let mut x = seed.clone();
                    x.resize(problem.bounds.len(), 0.0);
                    clamp_into(&mut x, problem.bounds);
                    x
                }
                None => problem.bounds.iter().zip(&z).map(|((lo, hi), v)| lo + v * (hi - lo)).collect(),
            }
        })
        .collect()
}

/// Mantegna's σ for the Lévy flight.
fn levy_sigma(beta: f64) -> f64 {
    let pi = core::f64::consts::PI;
    let num = libm::tgamma(1.0 + beta) * libm::sin(pi * beta / 2.0);
    let den = libm::tgamma((1.0 + beta) / 2.0) * beta * libm::pow(2.0, (beta - 1.0) / 2.0);
    libm::pow(num / den, 1.0 / beta)
}

struct Hawks {
    method: Hho,
    bounds: Vec<(f64, f64)>,
    x: Vec<Vec<f64>>,
    fx: Vec<f64>,
    rabbit: Vec<f64>,
    rabbit_value: f64,
    sigma: f64,
    evaluations: u64,
}

impl Hawks {
    fn evaluate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, x: &[f64]) -> f64 {
        self.evaluations += 1;
        let value = f(x);
        if improves(value, self.rabbit_value) {
            self.rabbit_value = value;
            self.rabbit = x.to_vec();
        }
        value
    }

    /// One Lévy step per dimension, times S ~ U(0, 1).
    fn levy(&self, rng: &mut RandomStream) -> Vec<f64> {
        let beta = self.method.levy_beta;
        (0..self.bounds.len())
            .map(|_| {
                let s = rng.unit();
                let u = gaussian(rng) * self.sigma;
                let v = gaussian(rng);
                s * 0.01 * u / libm::pow(v.abs().max(1e-300), 1.0 / beta)
            })
            .collect()
    }
}

impl Swarm for Hawks {
    fn iterate(&mut self, f: &mut dyn FnMut(&[f64]) -> f64, progress: Progress, rng: &mut RandomStream) {
        let n = self.x.len();
        let e = self.method.energy.at(progress);
        let w = self.method.inertia(progress);
        let dim = self.bounds.len();
        let mean: Vec<f64> = (0..dim).map(|d| self.x.iter().map(|x| x[d]).sum::<f64>() / n as f64).collect();
        for i in 0..n {
            let escape = e * (2.0 * rng.unit() - 1.0);
            let rabbit = self.rabbit.clone();
            let xi = self.x[i].clone();
            let next: Vec<f64> = if escape.abs() >= 1.0 {
                // Exploration, eq. (24) (eq. (12) with ω = 1).
                let q = rng.unit();
                if q >= 0.5 {
                    let other = self.x[rng.below(n as u64) as usize].clone();
                    let (r1, r2) = (rng.unit(), rng.unit());
                    other.iter().zip(&xi).map(|(xr, x)| xr - r1 * (xr - 2.0 * r2 * x).abs()).collect()
                } else {
                    let (r3, r4) = (rng.unit(), rng.unit());
                    (0..dim)
                        .map(|d| {
                            let (lo, hi) = self.bounds[d];
                            (w * rabbit[d] - mean[d]) - r3 * (lo + r4 * (hi - lo))
                        })
                        .collect()
                }
            } else {
                let lambda = rng.unit();
                let jump = 2.0 * (1.0 - rng.unit());
                let soft = escape.abs() >= 0.5;
                if lambda >= 0.5 {
                    if soft {
                        // Soft siege, eq. (25) (eq. (14) with ω = 1).
                        (0..dim).map(|d| w * rabbit[d] - xi[d] - escape * (jump * rabbit[d] - xi[d]).abs()).collect()
                    } else {
                        // Hard siege, eq. (15).
                        (0..dim).map(|d| rabbit[d] - escape * (rabbit[d] - xi[d]).abs()).collect()
                    }
                } else {
                    // Rapid dives, eqs. (26)–(27): around X (soft) or X_m (hard).
                    let anchor = if soft { &xi } else { &mean };
                    let mut y: Vec<f64> =
                        (0..dim).map(|d| w * rabbit[d] - escape * (jump * rabbit[d] - anchor[d]).abs()).collect();
                    clamp_into(&mut y, &self.bounds);
                    let fy = self.evaluate(f, &y);
                    if improves(fy, self.fx[i]) {
                        self.x[i] = y;
                        self.fx[i] = fy;
                        continue;
                    }
                    let step = self.levy(rng);
                    let mut z: Vec<f64> = y.iter().zip(&step).map(|(y, s)| y + s).collect();
                    clamp_into(&mut z, &self.bounds);
                    let fz = self.evaluate(f, &z);
                    if improves(fz, self.fx[i]) {
                        self.x[i] = z;
                        self.fx[i] = fz;
                    }
                    continue;
                }
            };
            let mut next = next;
            clamp_into(&mut next, &self.bounds);
            self.fx[i] = self.evaluate(f, &next);
            self.x[i] = next;
        }
    }

    fn best(&self) -> (&[f64], f64) {
        (&self.rabbit, self.rabbit_value)
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn rescore_best(&mut self, value: f64) {
        self.rabbit_value = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_energy_schedules_follow_their_equations() {
        let at = |t, total| Progress { t, total };
        assert_eq!(EscapeEnergy::Linear.at(at(0, 100)), 2.0);
        assert!((EscapeEnergy::Linear.at(at(75, 100)) - 0.5).abs() < 1e-15);
        let periodic = EscapeEnergy::Periodic { k: 2 };
        assert_eq!(periodic.at(at(0, 100)), 2.0);
        // cos((2k + ½)π s) = 0 where (2k + ½)s = ½: s = 1/(4k + 1) = 1/9 for k = 2.
        assert!(periodic.at(at(10, 90)).abs() < 1e-12);
        // At s = 0.4: 2√(1 − 0.16)·cos(1.8π) = 2·0.9165·0.8090.
        assert!(
            (periodic.at(at(40, 100)) - 2.0 * libm::sqrt(0.84) * libm::cos(1.8 * core::f64::consts::PI)).abs() < 1e-12
        );
    }

    #[test]
    fn the_adaptive_inertia_falls_from_one_to_zero() {
        let c = Hho::cachho();
        assert_eq!(c.inertia(Progress { t: 0, total: 10 }), 1.0);
        // t/T = 0.5: tan(π/4) = 1, ω = e^{-1}.
        assert!((c.inertia(Progress { t: 5, total: 10 }) - libm::exp(-1.0)).abs() < 1e-12);
        assert!(c.inertia(Progress { t: 99, total: 100 }) < 1e-100);
        assert_eq!(Hho::standard().inertia(Progress { t: 5, total: 10 }), 1.0);
    }

    /// Mantegna's σ for β = 1.5 is 0.6966 (the value every HHO implementation prints).
    #[test]
    fn levy_sigma_matches_the_known_value() {
        assert!((levy_sigma(1.5) - 0.696_574_502_557_696).abs() < 1e-9, "{}", levy_sigma(1.5));
    }

    /// μ = 1.999 keeps the Tent sequence inside (0, 1) and spread over it.
    #[test]
    fn tent_initialisation_stays_in_the_box_and_spreads() {
        let bounds = [(-5.0, 5.0); 3];
        let mut rng = RandomStream::new(3, "test/tent");
        let pop = tent_population(BoxProblem { bounds: &bounds, seeds: &[] }, 200, 1.999, &mut rng);
        for x in &pop {
            assert!(x.iter().all(|v| (-5.0..=5.0).contains(v)));
        }
        let below = pop.iter().filter(|x| x[0] < 0.0).count();
        assert!((60..=140).contains(&below), "{below} of 200 below the centre");
    }
}
