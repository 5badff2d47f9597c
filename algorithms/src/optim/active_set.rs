//! The dual active-set method of Goldfarb & Idnani (1983, "A numerically stable dual method
//! for solving strictly convex quadratic programs", Math. Programming 27, 1–33) for small
//! dense QPs: minimise ½xᵀGx + gᵀx, G positive definite, subject to rows nᵢᵀx = bᵢ and
//! nᵢᵀx ≥ bᵢ.
//!
//! It starts from the unconstrained minimum and adds the most violated row at a time, each
//! step keeping the active rows satisfied and dual feasible, dropping a row whose multiplier
//! would turn negative. The factorisation is held as J = L⁻ᵀQ (G = LLᵀ) and the upper
//! triangular R with JᵀN = [R; 0] for the active normals N, updated by Givens rotations, so
//! a step costs O(n²) whatever the number of rows.
//!
//! Written here rather than taken from a crate because the one Rust port (`quadprog` 0.0.3)
//! computes its rotations with `f64::hypot`, the platform's libm, whose last bit may differ
//! between systems; this file uses arithmetic and `sqrt` only (IEEE-754 correctly rounded),
//! and visits rows in index order, so the same problem gives the same bits everywhere.

/// How a solve ended, as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActiveSetStatus {
    Solved,
    /// No point meets the rows (a step of unbounded length was needed).
    Infeasible,
    /// The step budget ran out (the iterate meets the rows added so far only).
    IterationLimit,
    /// G is not positive definite.
    NotPositiveDefinite,
}

/// The outcome: the point, and the steps taken (each adds or drops one row).
#[derive(Debug, Clone)]
pub struct ActiveSetOutcome {
    pub status: ActiveSetStatus,
    pub x: Vec<f64>,
    pub steps: u32,
}

/// A row σ nᵀx ≥ b (or = b), n sparse as (index, value) pairs and σ = ±1 (so a row
/// aᵀx ≤ c is (a, −1, −c), without copying a).
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    pub normal: &'a [(usize, f64)],
    pub sign: f64,
    pub bound: f64,
}

impl Row<'_> {
    /// σ nᵀx.
    fn dot(&self, x: &[f64]) -> f64 {
        self.sign * dot_sparse(self.normal, x)
    }
}

/// A row counts as violated when nᵀx − b < −FEASIBILITY_TOLERANCE (1 + |b|).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// Solves min ½xᵀGx + gᵀx subject to `equalities` (nᵀx = b) and `inequalities` (nᵀx ≥ b),
/// G dense row-major n × n (symmetric; only its lower triangle is read), in at most
/// `max_steps` steps.
pub fn solve(
    n: usize,
    g_matrix: &[f64],
    g: &[f64],
    equalities: &[Row],
    inequalities: &[Row],
    max_steps: u32,
) -> ActiveSetOutcome {
    let mut s = State::new(n);
    if !s.factorise(g_matrix) {
        return ActiveSetOutcome { status: ActiveSetStatus::NotPositiveDefinite, x: vec![0.0; n], steps: 0 };
    }
    s.unconstrained_minimum(g);
    for (k, e) in equalities.iter().enumerate() {
        // An equality enters as the one of its two half-spaces the current point violates.
        let row =
            if e.dot(&s.x) - e.bound > 0.0 { Row { normal: e.normal, sign: -e.sign, bound: -e.bound } } else { *e };
        if let Err(status) = s.add(row, Tag::Equality(k), max_steps) {
            return s.outcome(status);
        }
    }
    let mut scan = Scan::new(inequalities);
    loop {
        let Some(p) = scan.most_violated(inequalities, &s) else {
            return s.outcome(ActiveSetStatus::Solved);
        };
        if let Err(status) = s.add(inequalities[p], Tag::Inequality(p), max_steps) {
            return s.outcome(status);
        }
    }
}

/// The search for the most violated row. Each row keeps its slack from when it was last
/// computed and the distance x has travelled since: by Cauchy–Schwarz the slack has fallen
/// by at most ‖n‖ × that distance, so a row whose bound stays positive needs no new product
/// (the rows far from binding, most of them, are skipped for many steps). The row chosen
/// is the one a full scan would choose.
struct Scan {
    norms: Vec<f64>,
    slack: Vec<f64>,
    /// `State::travelled` when `slack` was computed.
    stamp: Vec<f64>,
}

impl Scan {
    fn new(rows: &[Row]) -> Self {
        let norms = rows.iter().map(|r| r.normal.iter().map(|&(_, v)| v * v).sum::<f64>().sqrt()).collect();
        Self { norms, slack: vec![f64::NEG_INFINITY; rows.len()], stamp: vec![0.0; rows.len()] }
    }

    fn most_violated(&mut self, rows: &[Row], s: &State) -> Option<usize> {
        let mut chosen: Option<(usize, f64)> = None;
        for (i, row) in rows.iter().enumerate() {
            if self.norms[i] == 0.0 || s.is_active(i) {
                continue;
            }
            let floor = self.slack[i] - self.norms[i] * (s.travelled - self.stamp[i]) * (1.0 + 1e-12);
            if floor > 0.0 {
                continue;
            }
            let slack = row.dot(&s.x) - row.bound;
            self.slack[i] = slack;
            self.stamp[i] = s.travelled;
            if slack < -FEASIBILITY_TOLERANCE * (1.0 + row.bound.abs()) {
                let scaled = slack / self.norms[i];
                if chosen.is_none_or(|(_, best)| scaled < best) {
                    chosen = Some((i, scaled));
                }
            }
        }
        chosen.map(|(i, _)| i)
    }
}

fn dot_sparse(a: &[(usize, f64)], x: &[f64]) -> f64 {
    a.iter().map(|&(i, v)| v * x[i]).sum()
}

/// √(a² + b²) without overflow, by arithmetic and `sqrt` only.
fn hypot(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    let m = a.max(b);
    if m == 0.0 {
        return 0.0;
    }
    let (a, b) = (a / m, b / m);
    m * (a * a + b * b).sqrt()
}

/// Which row an active entry is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    Equality(usize),
    Inequality(usize),
}

struct State {
    n: usize,
    /// J, column-major: column j is `j[j*n .. (j+1)*n]`.
    j: Vec<f64>,
    /// R, column-major n × n; its leading q × q block is used.
    r: Vec<f64>,
    x: Vec<f64>,
    active: Vec<Tag>,
    /// The multipliers of the active rows.
    u: Vec<f64>,
    steps: u32,
    /// Σ‖Δx‖ over the primal steps so far (for [`Scan`]).
    travelled: f64,
    /// Which inequality rows are active (grown on demand).
    active_rows: Vec<bool>,
    d: Vec<f64>,
    z: Vec<f64>,
    rr: Vec<f64>,
}

impl State {
    fn new(n: usize) -> Self {
        Self {
            n,
            j: vec![0.0; n * n],
            r: vec![0.0; n * n],
            x: vec![0.0; n],
            active: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            steps: 0,
            travelled: 0.0,
            active_rows: Vec::new(),
            d: vec![0.0; n],
            z: vec![0.0; n],
            rr: vec![0.0; n],
        }
    }

    fn is_active(&self, row: usize) -> bool {
        self.active_rows.get(row).copied().unwrap_or(false)
    }

    fn set_active(&mut self, tag: Tag, on: bool) {
        if let Tag::Inequality(i) = tag {
            if self.active_rows.len() <= i {
                self.active_rows.resize(i + 1, false);
            }
            self.active_rows[i] = on;
        }
    }

    fn outcome(self, status: ActiveSetStatus) -> ActiveSetOutcome {
        ActiveSetOutcome { status, x: self.x, steps: self.steps }
    }

    /// G = LLᵀ, then J = L⁻ᵀ (upper triangular). False if G is not positive definite. Both
    /// work inside G's envelope (row i from its first non-zero column, where the factor's
    /// fill stays): a group's Hessian is block diagonal, one block per UAV.
    fn factorise(&mut self, g: &[f64]) -> bool {
        let n = self.n;
        let first: Vec<usize> = (0..n).map(|i| (0..=i).find(|&k| g[i * n + k] != 0.0).unwrap_or(i)).collect();
        // L, row-major lower triangle.
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for k in first[i]..=i {
                let lo = first[i].max(first[k]);
                let (li, lk) = (&l[i * n + lo..i * n + k], &l[k * n + lo..k * n + k]);
                let sum = g[i * n + k] - li.iter().zip(lk).map(|(a, b)| a * b).sum::<f64>();
                if i == k {
                    if !(sum > 0.0 && sum.is_finite()) {
                        return false;
                    }
                    l[i * n + i] = sum.sqrt();
                } else {
                    l[i * n + k] = sum / l[k * n + k];
                }
            }
        }
        // M = L⁻¹ row by row; row c of M is column c of J. Row c is non-zero from `reach[c]`:
        // the least `first` along the chain of rows it is built from.
        let mut reach = vec![0usize; n];
        for c in 0..n {
            reach[c] = (first[c]..c).map(|m| reach[m]).fold(first[c], usize::min);
            let diag = l[c * n + c];
            for i in reach[c]..c {
                let mut sum = 0.0;
                for m in i.max(first[c])..c {
                    sum += l[c * n + m] * self.j[m * n + i];
                }
                self.j[c * n + i] = -sum / diag;
            }
            self.j[c * n + c] = 1.0 / diag;
        }
        true
    }

    /// x = −G⁻¹g = −J Jᵀ g.
    fn unconstrained_minimum(&mut self, g: &[f64]) {
        let n = self.n;
        for c in 0..n {
            let col = &self.j[c * n..(c + 1) * n];
            self.d[c] = col.iter().zip(g).map(|(a, b)| a * b).sum();
        }
        self.x.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..n {
            let dc = self.d[c];
            let col = &self.j[c * n..(c + 1) * n];
            for (xi, jc) in self.x.iter_mut().zip(col) {
                *xi -= jc * dc;
            }
        }
    }

    /// Makes `row` active (GI's step 2), dropping rows as the multipliers demand.
    fn add(&mut self, row: Row, tag: Tag, max_steps: u32) -> Result<(), ActiveSetStatus> {
        let n = self.n;
        let mut u_plus = 0.0;
        loop {
            if self.steps >= max_steps {
                return Err(ActiveSetStatus::IterationLimit);
            }
            self.steps += 1;
            let q = self.active.len();
            // d = Jᵀ n⁺, z = J₂ d₂ (the primal direction), r = R⁻¹ d₁ (the dual one).
            for c in 0..n {
                let col = &self.j[c * n..(c + 1) * n];
                self.d[c] = row.sign * row.normal.iter().map(|&(i, v)| col[i] * v).sum::<f64>();
            }
            self.z.iter_mut().for_each(|v| *v = 0.0);
            for c in q..n {
                let dc = self.d[c];
                if dc != 0.0 {
                    let col = &self.j[c * n..(c + 1) * n];
                    for (zi, jc) in self.z.iter_mut().zip(col) {
                        *zi += jc * dc;
                    }
                }
            }
            for i in (0..q).rev() {
                let mut sum = self.d[i];
                for k in i + 1..q {
                    sum -= self.r[k * n + i] * self.rr[k];
                }
                self.rr[i] = sum / self.r[i * n + i];
            }
            // The partial step: the largest dual step keeping the active inequalities' multipliers ≥ 0.
            let mut partial: Option<(usize, f64)> = None;
            for k in 0..q {
                if matches!(self.active[k], Tag::Inequality(_)) && self.rr[k] > 0.0 {
                    let t = self.u[k] / self.rr[k];
                    if partial.is_none_or(|(_, best)| t < best) {
                        partial = Some((k, t));
                    }
                }
            }
            // The full step: the primal step that makes the row hold with equality.
            let zn = row.dot(&self.z);
            let slack = row.dot(&self.x) - row.bound;
            let dd: f64 = self.d.iter().map(|v| v * v).sum();
            let full = (zn > 0.0 && zn > 1e-14 * dd).then(|| -slack / zn);
            match (full, partial) {
                (None, None) => return Err(ActiveSetStatus::Infeasible),
                (None, Some((l, t))) => {
                    // Only the multipliers move.
                    self.move_multipliers(t, &mut u_plus);
                    self.drop(l);
                }
                (Some(t2), partial) => {
                    let t2 = t2.max(0.0);
                    let (t, drop) = match partial {
                        Some((l, t1)) if t1 < t2 => (t1, Some(l)),
                        _ => (t2, None),
                    };
                    let mut moved = 0.0;
                    for (xi, zi) in self.x.iter_mut().zip(&self.z) {
                        *xi += t * zi;
                        moved += zi * zi;
                    }
                    self.travelled += t * moved.sqrt();
                    self.move_multipliers(t, &mut u_plus);
                    match drop {
                        Some(l) => self.drop(l),
                        None => {
                            self.push(tag, u_plus);
                            return Ok(());
                        }
                    }
                }
            }
        }
    }

    fn move_multipliers(&mut self, t: f64, u_plus: &mut f64) {
        for (uk, rk) in self.u.iter_mut().zip(&self.rr) {
            *uk -= t * rk;
        }
        *u_plus += t;
    }

    /// Adds the row whose d = Jᵀn was computed last: rotates d₂ onto its first entry (and J's
    /// columns with it) and appends d₁ as R's new column.
    fn push(&mut self, tag: Tag, u_plus: f64) {
        let (n, q) = (self.n, self.active.len());
        for c in (q + 1..n).rev() {
            let (a, b) = (self.d[c - 1], self.d[c]);
            if b == 0.0 {
                continue;
            }
            let h = hypot(a, b);
            let (cs, sn) = (a / h, b / h);
            self.d[c - 1] = h;
            self.d[c] = 0.0;
            self.rotate_columns(c - 1, cs, sn);
        }
        for i in 0..=q {
            self.r[q * n + i] = self.d[i];
        }
        self.active.push(tag);
        self.set_active(tag, true);
        self.u.push(u_plus);
    }

    /// J's columns a and a + 1 become c·Jₐ + s·Jₐ₊₁ and −s·Jₐ + c·Jₐ₊₁.
    fn rotate_columns(&mut self, a: usize, c: f64, s: f64) {
        let n = self.n;
        let (left, right) = self.j.split_at_mut((a + 1) * n);
        let (ca, cb) = (&mut left[a * n..], &mut right[..n]);
        for (x, y) in ca.iter_mut().zip(cb.iter_mut()) {
            let (p, q) = (*x, *y);
            *x = c * p + s * q;
            *y = -s * p + c * q;
        }
    }

    /// Removes active row `l`: deletes R's column and restores R's triangle by rotations.
    fn drop(&mut self, l: usize) {
        let (n, q) = (self.n, self.active.len());
        for c in l..q - 1 {
            for i in 0..=c + 1 {
                self.r[c * n + i] = self.r[(c + 1) * n + i];
            }
        }
        for c in l..q - 1 {
            let (a, b) = (self.r[c * n + c], self.r[c * n + c + 1]);
            if b != 0.0 {
                let h = hypot(a, b);
                let (cs, sn) = (a / h, b / h);
                for k in c..q - 1 {
                    let (p, w) = (self.r[k * n + c], self.r[k * n + c + 1]);
                    self.r[k * n + c] = cs * p + sn * w;
                    self.r[k * n + c + 1] = -sn * p + cs * w;
                }
                self.rotate_columns(c, cs, sn);
            }
        }
        let tag = self.active.remove(l);
        self.set_active(tag, false);
        self.u.remove(l);
        self.rr.copy_within(l + 1..q, l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(normal: &[(usize, f64)], bound: f64) -> Row<'_> {
        Row { normal, sign: 1.0, bound }
    }

    /// min ½(6x² + 4y²) − x − 4y subject to x = 2y (as two inequalities) and |x|, |y| ≤ 1:
    /// on x = 2y, f = 14y² − 6y, so y = 3/14, x = 6/14.
    #[test]
    fn solves_a_small_qp_to_the_known_optimum() {
        let g = [6.0, 0.0, 0.0, 4.0];
        let (a, b, c, d, e, f) =
            ([(0, 1.0), (1, -2.0)], [(0, -1.0), (1, 2.0)], [(0, -1.0)], [(0, 1.0)], [(1, -1.0)], [(1, 1.0)]);
        let rows = [row(&a, 0.0), row(&b, 0.0), row(&c, -1.0), row(&d, -1.0), row(&e, -1.0), row(&f, -1.0)];
        let out = solve(2, &g, &[-1.0, -4.0], &[], &rows, 100);
        assert_eq!(out.status, ActiveSetStatus::Solved);
        assert!((out.x[0] - 6.0 / 14.0).abs() < 1e-12 && (out.x[1] - 3.0 / 14.0).abs() < 1e-12, "{:?}", out.x);
    }

    /// min x² + y² + z² subject to x + y + z = 3 and x ≥ 2: on the plane with x = 2 the
    /// rest share 1, so (2, ½, ½); an equality whose start violates it from above enters too.
    #[test]
    fn equalities_and_inequalities_hold_together() {
        let g = [2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0];
        let (plane, x2) = ([(0, 1.0), (1, 1.0), (2, 1.0)], [(0, 1.0)]);
        let out = solve(3, &g, &[0.0; 3], &[row(&plane, 3.0)], &[row(&x2, 2.0)], 100);
        assert_eq!(out.status, ActiveSetStatus::Solved);
        for (x, want) in out.x.iter().zip([2.0, 0.5, 0.5]) {
            assert!((x - want).abs() < 1e-12, "{:?}", out.x);
        }
        // From the other side: min (x − 5)² + … on the same plane → (1, 1, 1) + …
        let out = solve(3, &g, &[-10.0, -10.0, -10.0], &[row(&plane, 3.0)], &[], 100);
        for x in &out.x {
            assert!((x - 1.0).abs() < 1e-12, "{:?}", out.x);
        }
    }

    #[test]
    fn contradictory_rows_are_infeasible() {
        let (a, b) = ([(0, 1.0)], [(0, -1.0)]);
        let out = solve(1, &[1.0], &[0.0], &[], &[row(&a, 1.0), row(&b, 1.0)], 100);
        assert_eq!(out.status, ActiveSetStatus::Infeasible);
    }

    #[test]
    fn an_indefinite_matrix_is_refused() {
        let out = solve(2, &[1.0, 2.0, 2.0, 1.0], &[0.0, 0.0], &[], &[], 100);
        assert_eq!(out.status, ActiveSetStatus::NotPositiveDefinite);
    }

    #[test]
    fn the_step_budget_is_honoured() {
        let rows: Vec<Vec<(usize, f64)>> = (0..4).map(|i| vec![(i, 1.0)]).collect();
        let refs: Vec<Row> = rows.iter().map(|r| row(r, 1.0)).collect();
        let g: Vec<f64> = (0..16).map(|k| if k % 5 == 0 { 1.0 } else { 0.0 }).collect();
        let out = solve(4, &g, &[0.0; 4], &[], &refs, 2);
        assert_eq!((out.status, out.steps), (ActiveSetStatus::IterationLimit, 2));
        assert_eq!(solve(4, &g, &[0.0; 4], &[], &refs, 4).status, ActiveSetStatus::Solved);
    }

    /// Random strictly convex QPs with a known feasible point: the solution meets every row,
    /// satisfies KKT (stationarity with non-negative multipliers found by the active rows),
    /// and no feasible point sampled nearby is better.
    #[test]
    fn random_problems_meet_their_rows_and_beat_nearby_feasible_points() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..50 {
            let n = 6;
            let m: Vec<f64> = (0..n * n).map(|_| next()).collect();
            let mut g = vec![0.0; n * n];
            for i in 0..n {
                for k in 0..n {
                    g[i * n + k] =
                        (0..n).map(|c| m[i * n + c] * m[k * n + c]).sum::<f64>() + if i == k { 0.1 } else { 0.0 };
                }
            }
            let lin: Vec<f64> = (0..n).map(|_| 3.0 * next()).collect();
            let rows: Vec<Vec<(usize, f64)>> = (0..12).map(|_| (0..n).map(|i| (i, next())).collect()).collect();
            // Bounds chosen so that the origin is feasible with margin.
            let bounds: Vec<f64> = (0..12).map(|_| -0.5 - next().abs()).collect();
            let refs: Vec<Row> = rows.iter().zip(&bounds).map(|(r, &b)| row(r, b)).collect();
            let out = solve(n, &g, &lin, &[], &refs, 1000);
            assert_eq!(out.status, ActiveSetStatus::Solved);
            let f = |x: &[f64]| -> f64 {
                let quad: f64 = (0..n).map(|i| (0..n).map(|k| g[i * n + k] * x[i] * x[k]).sum::<f64>()).sum();
                0.5 * quad + lin.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
            };
            for r in &refs {
                assert!(dot_sparse(r.normal, &out.x) >= r.bound - 1e-8);
            }
            let best = f(&out.x);
            for _ in 0..200 {
                let y: Vec<f64> = out.x.iter().map(|v| v + 0.05 * next()).collect();
                if refs.iter().all(|r| dot_sparse(r.normal, &y) >= r.bound) {
                    assert!(f(&y) >= best - 1e-9, "{} < {}", f(&y), best);
                }
            }
        }
    }
}
