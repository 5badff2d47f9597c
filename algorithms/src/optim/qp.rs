//! Convex quadratic programs, solved by Clarabel (a pure-Rust interior-point solver):
//! minimise ½ xᵀPx + qᵀx subject to rows aᵢᵀx = bᵢ and aⱼᵀx ≤ bⱼ. The sequential convex programs of the
//! planners (paper 000 §4's MPC) build one per iteration.
//!
//! Determinism (checked against clarabel 0.11.1's sources, see ARCHITECTURE.md): with only
//! the zero and non-negative cones the solver uses `sqrt` and arithmetic (its `ln` barrier is used by
//! the non-symmetric cones only), factorises with its own single-threaded QDLDL after an AMD
//! ordering, keeps no hash-map state on the path, and reads the wall clock only to compare
//! with `time_limit`, which stays infinite here. Same problem → same bits.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// How a QP ended, as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved to the default tolerances.
    Solved,
    /// Solved to Clarabel's reduced tolerances (usable).
    ReducedAccuracy,
    /// The rows admit no point (or the objective is unbounded below).
    Infeasible,
    /// The interior-point iteration limit was reached.
    IterationLimit,
    /// The solver stopped on a numerical error or lack of progress, or refused the data.
    Failed,
}

impl QpStatus {
    /// Whether `x` is a usable solution.
    pub fn solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::ReducedAccuracy)
    }
}

/// The outcome of one QP.
#[derive(Debug, Clone)]
pub struct QpOutcome {
    pub status: QpStatus,
    pub x: Vec<f64>,
    pub objective: f64,
    pub iterations: u32,
}

/// A QP under construction: P as upper-triangle triplets (duplicates add up), q, and the
/// rows aᵀx ≤ b (sparse).
#[derive(Debug, Clone, Default)]
pub struct QuadraticProgram {
    n: usize,
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    equalities: Vec<(Vec<(usize, f64)>, f64)>,
    rows: Vec<(Vec<(usize, f64)>, f64)>,
}

/// Duality-gap and feasibility tolerance of each QP (Clarabel's default is 1e-8; a step of an
/// SQP needs far less, and each decade saves about two interior-point iterations).
pub const QP_TOLERANCE: f64 = 1e-6;

/// Interior-point iterations allowed per QP (Clarabel's default is 200; these problems take
/// 10–25).
pub const QP_MAX_ITERATIONS: u32 = 100;

impl QuadraticProgram {
    /// A QP in `n` variables with P = 0, q = 0 and no rows.
    pub fn new(n: usize) -> Self {
        Self { n, p: Vec::new(), q: vec![0.0; n], equalities: Vec::new(), rows: Vec::new() }
    }

    pub fn variables(&self) -> usize {
        self.n
    }

    pub fn rows(&self) -> usize {
        self.equalities.len() + self.rows.len()
    }

    /// Adds `v` to P[i][j] and P[j][i] (one entry of the symmetric matrix: call once per
    /// unordered pair; for i ≠ j the term in ½xᵀPx is v·xᵢxⱼ).
    pub fn add_hessian(&mut self, i: usize, j: usize, v: f64) {
        if v != 0.0 {
            self.p.push((i.min(j), i.max(j), v));
        }
    }

    /// Adds `v` to qᵢ.
    pub fn add_linear(&mut self, i: usize, v: f64) {
        self.q[i] += v;
    }

    /// Adds the least-squares term w·(r + aᵀx)² to the objective (½xᵀ(2w aaᵀ)x + 2w r aᵀx).
    pub fn add_square(&mut self, weight: f64, residual: f64, a: &[(usize, f64)]) {
        for (k, &(i, ai)) in a.iter().enumerate() {
            self.add_linear(i, 2.0 * weight * residual * ai);
            for &(j, aj) in &a[k..] {
                let v = 2.0 * weight * ai * aj;
                // A diagonal entry is ½·P_ii·x_i²; an off-diagonal pair appears twice in xᵀPx.
                self.add_hessian(i, j, v);
            }
        }
    }

    /// Adds the row aᵀx = b.
    pub fn equal(&mut self, a: Vec<(usize, f64)>, b: f64) {
        self.equalities.push((a, b));
    }

    /// Adds the row aᵀx ≤ b.
    pub fn less_equal(&mut self, a: Vec<(usize, f64)>, b: f64) {
        self.rows.push((a, b));
    }

    /// ½xᵀPx + qᵀx at `x`.
    pub fn objective_at(&self, x: &[f64]) -> f64 {
        let quad: f64 =
            self.p.iter().map(|&(i, j, v)| if i == j { 0.5 * v * x[i] * x[i] } else { v * x[i] * x[j] }).sum();
        quad + self.q.iter().zip(x).map(|(q, x)| q * x).sum::<f64>()
    }

    /// Solves with Clarabel, quietly and with no time limit.
    pub fn solve(&self) -> QpOutcome {
        let failed =
            || QpOutcome { status: QpStatus::Failed, x: vec![0.0; self.n], objective: f64::NAN, iterations: 0 };
        let p = upper_csc(self.n, &self.p);
        let all: Vec<(Vec<(usize, f64)>, f64)> = self.equalities.iter().chain(&self.rows).cloned().collect();
        let a = rows_csc(self.n, &all);
        let b: Vec<f64> = all.iter().map(|r| r.1).collect();
        let cones =
            [SupportedConeT::ZeroConeT(self.equalities.len()), SupportedConeT::NonnegativeConeT(self.rows.len())];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: QP_MAX_ITERATIONS,
            tol_gap_abs: QP_TOLERANCE,
            tol_gap_rel: QP_TOLERANCE,
            tol_feas: QP_TOLERANCE,
            // Refinement of each KKT solve: its defaults (10 passes to 1e-13) cost more than
            // the factorisation on these sparse problems, for accuracy an SQP step never uses.
            iterative_refinement_max_iter: 3,
            iterative_refinement_reltol: 1e-10,
            iterative_refinement_abstol: 1e-10,
            ..DefaultSettings::default()
        };
        let Ok(mut solver) = DefaultSolver::new(&p, &self.q, &a, &b, &cones, settings) else {
            return failed();
        };
        solver.solve();
        let status = match solver.solution.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::ReducedAccuracy,
            SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible => QpStatus::Infeasible,
            SolverStatus::MaxIterations => QpStatus::IterationLimit,
            _ => QpStatus::Failed,
        };
        let x = solver.solution.x.clone();
        if status.solved() && !x.iter().all(|v| v.is_finite()) {
            return failed();
        }
        QpOutcome { status, objective: solver.solution.obj_val, iterations: solver.solution.iterations, x }
    }
}

/// Which solver a [`QuadraticProgram`] goes to.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum QpBackend {
    /// Clarabel's sparse interior point (the reference).
    #[default]
    Clarabel,
    /// The dense Goldfarb–Idnani dual active-set method ([`super::active_set`]), for the
    /// small dense QPs of a condensed MPC (30 inputs a UAV): the MPC's default for groups
    /// of up to 4 UAVs.
    DenseActiveSet,
}

impl QpBackend {
    pub fn solve(self, qp: &QuadraticProgram) -> QpOutcome {
        self.solve_within(qp, u32::MAX)
    }

    /// [`QpBackend::solve`] with the active-set method held to at most `max_steps` steps (and
    /// [`dense_max_steps`]); Clarabel keeps its own iteration cap.
    pub fn solve_within(self, qp: &QuadraticProgram, max_steps: u32) -> QpOutcome {
        match self {
            QpBackend::Clarabel => qp.solve(),
            QpBackend::DenseActiveSet => qp.solve_dense_within(max_steps),
        }
    }
}

/// The regularisation the dense solver adds to P's diagonal, relative to its largest entry:
/// Goldfarb–Idnani needs P positive definite, and the SQP's slack variables enter the
/// objective linearly (P = 0 on them).
pub const DENSE_REGULARISATION: f64 = 1e-9;

impl QuadraticProgram {
    /// Solves with the dense Goldfarb–Idnani dual active-set method
    /// ([`super::active_set`]: arithmetic and `sqrt` only, so the same problem gives the
    /// same bits). P gets [`DENSE_REGULARISATION`] × its largest diagonal entry (at least 1)
    /// on the diagonal; the objective reported is the unregularised one at the solution.
    /// `iterations` counts the active-set steps (each adds or drops a row), at most
    /// [`dense_max_steps`].
    pub fn solve_dense(&self) -> QpOutcome {
        self.solve_dense_within(u32::MAX)
    }

    /// [`QuadraticProgram::solve_dense`] stopping after `max_steps` active-set steps if
    /// that is fewer than [`dense_max_steps`] (status `IterationLimit`).
    pub fn solve_dense_within(&self, max_steps: u32) -> QpOutcome {
        use super::active_set::{ActiveSetStatus, Row, solve};
        let n = self.n;
        let mut p = vec![0.0; n * n];
        for &(i, j, v) in &self.p {
            p[i * n + j] += v;
            if i != j {
                p[j * n + i] += v;
            }
        }
        let largest = (0..n).map(|i| p[i * n + i].abs()).fold(1.0, f64::max);
        for i in 0..n {
            // A variable with a linear cost only (the SQP's slacks) gets the curvature that puts
            // the unconstrained minimum at −1/DENSE_SLACK_CURVATURE = −10⁶ (not −10¹²: from there
            // a bound would bring it back to zero only to within 10⁻⁴).
            let flat = if p[i * n + i] == 0.0 { DENSE_SLACK_CURVATURE * self.q[i].abs() } else { 0.0 };
            p[i * n + i] += (DENSE_REGULARISATION * largest).max(flat);
        }
        // aᵀx ≤ b is −aᵀx ≥ −b.
        let inequalities: Vec<Row> =
            self.rows.iter().map(|(normal, b)| Row { normal, sign: -1.0, bound: -b }).collect();
        let equalities: Vec<Row> =
            self.equalities.iter().map(|(normal, b)| Row { normal, sign: 1.0, bound: *b }).collect();
        let out = solve(n, &p, &self.q, &equalities, &inequalities, dense_max_steps(n).min(max_steps));
        let status = match out.status {
            ActiveSetStatus::Solved if out.x.iter().all(|v| v.is_finite()) => QpStatus::Solved,
            ActiveSetStatus::Solved | ActiveSetStatus::NotPositiveDefinite => QpStatus::Failed,
            ActiveSetStatus::Infeasible => QpStatus::Infeasible,
            ActiveSetStatus::IterationLimit => QpStatus::IterationLimit,
        };
        let objective = if status.solved() { self.objective_at(&out.x) } else { f64::NAN };
        QpOutcome { status, objective, iterations: out.steps, x: out.x }
    }
}

/// The curvature given to a variable that has only a linear cost q, as a multiple of |q|: its
/// quadratic term then changes the optimum by 10⁻⁶ of the variable's value (a slack of 10 m
/// costs 10⁻⁵ of its linear penalty more).
pub const DENSE_SLACK_CURVATURE: f64 = 1e-6;

/// Active-set steps allowed per dense QP of n variables: 10n + 50. The MPC's QPs take about
/// n (measured: 30 steps at n ≈ 35, 110 at n ≈ 130), and the work estimate of `check`
/// (`mpc.solver_work`) counts this many.
pub fn dense_max_steps(n: usize) -> u32 {
    u32::try_from(10 * n + 50).unwrap_or(u32::MAX)
}

/// The upper triangle of P in compressed-column form, duplicates summed.
fn upper_csc(n: usize, triplets: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    // Column j holds rows i ≤ j.
    csc(n, n, triplets.iter().map(|&(i, j, v)| (j, i, v)).collect())
}

/// The rows as an m × n compressed-column matrix.
fn rows_csc(n: usize, rows: &[(Vec<(usize, f64)>, f64)]) -> CscMatrix<f64> {
    let entries = rows.iter().enumerate().flat_map(|(r, (a, _))| a.iter().map(move |&(c, v)| (c, r, v))).collect();
    csc(rows.len(), n, entries)
}

/// An m × n compressed-column matrix from (column, row, value) entries, duplicates summed.
fn csc(m: usize, n: usize, mut entries: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    entries.sort_by_key(|e| (e.0, e.1));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(entries.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(entries.len());
    let mut last: Option<(usize, usize)> = None;
    for (col, row, v) in entries {
        if last == Some((col, row)) {
            if let Some(x) = nzval.last_mut() {
                *x += v;
            }
            continue;
        }
        last = Some((col, row));
        colptr[col + 1] += 1;
        rowval.push(row);
        nzval.push(v);
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clarabel's own example: min ½(6x² + 4y²) − x − 4y, x − 2y = 0 (two rows), |x|,|y| ≤ 1
    /// → x = y = 0.4 (by hand: on x = 2y… here with x − 2y ≤ 0 and ≥ 0).
    #[test]
    fn solves_a_small_qp_to_the_known_optimum() {
        let mut qp = QuadraticProgram::new(2);
        qp.add_hessian(0, 0, 6.0);
        qp.add_hessian(1, 1, 4.0);
        qp.add_linear(0, -1.0);
        qp.add_linear(1, -4.0);
        qp.less_equal(vec![(0, 1.0), (1, -2.0)], 0.0);
        qp.less_equal(vec![(0, -1.0), (1, 2.0)], 0.0);
        for i in 0..2 {
            qp.less_equal(vec![(i, 1.0)], 1.0);
            qp.less_equal(vec![(i, -1.0)], 1.0);
        }
        let out = qp.solve();
        assert_eq!(out.status, QpStatus::Solved);
        // On x = 2y: f = ½(24y² + 4y²) − 6y → y = 6/28, x = 12/28.
        assert!((out.x[1] - 6.0 / 28.0).abs() < 1e-6, "{:?}", out.x);
        assert!((out.x[0] - 12.0 / 28.0).abs() < 1e-6, "{:?}", out.x);
        assert!((out.objective - qp.objective_at(&out.x)).abs() < 1e-6);
    }

    /// min x² + y² subject to x + y = 2 → (1, 1).
    #[test]
    fn equality_rows_hold_at_the_optimum() {
        let mut qp = QuadraticProgram::new(2);
        qp.add_hessian(0, 0, 2.0);
        qp.add_hessian(1, 1, 2.0);
        qp.equal(vec![(0, 1.0), (1, 1.0)], 2.0);
        qp.less_equal(vec![(0, 1.0)], 5.0);
        let out = qp.solve();
        assert_eq!(out.status, QpStatus::Solved);
        assert!((out.x[0] - 1.0).abs() < 1e-6 && (out.x[1] - 1.0).abs() < 1e-6, "{:?}", out.x);
    }

    #[test]
    fn squares_expand_to_the_right_objective() {
        let mut qp = QuadraticProgram::new(2);
        qp.add_square(3.0, 1.5, &[(0, 2.0), (1, -1.0)]);
        let x = [0.3, -0.7];
        let direct = 3.0 * (1.5 + 2.0 * 0.3 + 0.7) * (1.5 + 2.0 * 0.3 + 0.7) - 3.0 * 1.5 * 1.5;
        assert!((qp.objective_at(&x) - direct).abs() < 1e-12);
    }

    #[test]
    fn contradictory_rows_are_reported_infeasible() {
        let mut qp = QuadraticProgram::new(1);
        qp.add_hessian(0, 0, 1.0);
        qp.less_equal(vec![(0, 1.0)], -1.0);
        qp.less_equal(vec![(0, -1.0)], -1.0);
        assert_eq!(qp.solve().status, QpStatus::Infeasible);
    }

    #[test]
    fn the_dense_backend_agrees_with_clarabel() {
        // min (x−1)² + (y−2)² s.t. x + y ≤ 2, x − y = −0.5, plus a slack-like variable with
        // only a linear cost and a bound (P = 0 on it: the case the regularisation is for).
        let mut qp = QuadraticProgram::new(3);
        qp.add_square(1.0, -1.0, &[(0, 1.0)]);
        qp.add_square(1.0, -2.0, &[(1, 1.0)]);
        qp.add_linear(2, 5.0);
        qp.less_equal(vec![(0, 1.0), (1, 1.0)], 2.0);
        qp.equal(vec![(0, 1.0), (1, -1.0)], -0.5);
        qp.less_equal(vec![(2, -1.0)], 0.0);
        let (sparse, dense) = (qp.solve(), qp.solve_dense());
        assert!(sparse.status.solved() && dense.status.solved(), "{sparse:?} {dense:?}");
        for (a, b) in sparse.x.iter().zip(&dense.x) {
            assert!((a - b).abs() < 1e-5, "{:?} vs {:?}", sparse.x, dense.x);
        }
        assert!((sparse.objective - dense.objective).abs() < 1e-5);
        let mut contradictory = QuadraticProgram::new(1);
        contradictory.add_square(1.0, 0.0, &[(0, 1.0)]);
        contradictory.less_equal(vec![(0, 1.0)], -1.0);
        contradictory.less_equal(vec![(0, -1.0)], -1.0);
        assert_eq!(contradictory.solve_dense().status, QpStatus::Infeasible);
        let again = qp.solve_dense();
        assert_eq!(
            again.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            dense.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }

    /// The step cap stops the active set early, as `IterationLimit`, and only then.
    #[test]
    fn a_step_cap_below_the_steps_needed_stops_the_dense_solve() {
        // min (x−1)² + (y−1)² s.t. x ≤ 0, y ≤ 0: two rows to add, so two steps.
        let mut qp = QuadraticProgram::new(2);
        qp.add_square(1.0, -1.0, &[(0, 1.0)]);
        qp.add_square(1.0, -1.0, &[(1, 1.0)]);
        qp.less_equal(vec![(0, 1.0)], 0.0);
        qp.less_equal(vec![(1, 1.0)], 0.0);
        let full = qp.solve_dense();
        assert_eq!((full.status, full.iterations), (QpStatus::Solved, 2));
        assert_eq!(qp.solve_dense_within(1).status, QpStatus::IterationLimit);
        assert_eq!(qp.solve_dense_within(2).status, QpStatus::Solved);
        assert_eq!(QpBackend::DenseActiveSet.solve_within(&qp, 1).status, QpStatus::IterationLimit);
    }

    #[test]
    fn the_same_problem_gives_the_same_bits() {
        let mut qp = QuadraticProgram::new(3);
        for i in 0..3 {
            qp.add_square(1.0 + i as f64, 0.3 * i as f64 - 1.0, &[(i, 1.0), ((i + 1) % 3, 0.5)]);
            qp.less_equal(vec![(i, 1.0)], 0.2);
        }
        let a = qp.solve();
        let b = qp.solve();
        assert_eq!(
            a.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
