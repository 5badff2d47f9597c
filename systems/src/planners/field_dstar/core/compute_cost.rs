//! Algorithm 2 (ComputeCost) and the monotone edge cost built on it.

/// Algorithm 2 (ComputeCost), square roots restored (paper 004's eqs. 2.12–2.13 drop them;
/// Ferguson & Stentz 2006 have them): the cost of reaching the edge s₁–s₂ from s, where s₁
/// is the axis neighbour and s₂ the diagonal one, `c` the cost of the cell with corners s,
/// s₁, s₂ and `b` of the cell across the edge s–s₁. Returns v_s, exactly as the algorithm
/// writes it (the planner uses [`edge_cost`]).
pub fn compute_cost(g1: f64, g2: f64, c: f64, b: f64) -> f64 {
    const SQRT2: f64 = std::f64::consts::SQRT_2;
    if c.min(b).is_infinite() {
        return f64::INFINITY; // Alg. 2, line 10
    }
    if g1 <= g2 {
        return c.min(b) + g1; // line 13
    }
    let f = g1 - g2; // line 15
    if f <= b {
        if c <= f {
            c * SQRT2 + g2 // line 18
        } else {
            let y = (f / (c * c - f * f).sqrt()).min(1.0); // line 20
            c * (1.0 + y * y).sqrt() + f * (1.0 - y) + g2 // line 21
        }
    } else if c <= b {
        c * SQRT2 + g2 // line 25
    } else {
        let x = 1.0 - (b / (c * c - b * b).sqrt()).min(1.0); // line 27
        c * (1.0 + (1.0 - x) * (1.0 - x)).sqrt() + b * x + g2 // line 28
    }
}

/// The interpolated cost the planner uses: Algorithm 2's value, never worse than the two
/// node-to-node moves of the same pair (along s–s₁ at min(c, b), or the diagonal at c√2).
///
/// Algorithm 2 alone is not monotone in the g-values. With b < c and g(s₁) just above g(s₂)
/// it takes line 21 (through cell c, ≈ c + g(s₁)) where line 13 gave b + g(s₁) a moment
/// before: lowering g(s₂) *raises* v. D* Lite's bookkeeping assumes the opposite, so every such
/// raise turned a node under-consistent and reset it to ∞; beside obstacles and buffer zones
/// (where b ≠ c) this cascaded (801 551 expansions for a 1 027-node grid with one wall). Every
/// candidate is a real path of the same family, so the minimum is still an upper bound on the
/// true cost, is monotone, and equals Algorithm 2 wherever Algorithm 2 picked the best of them.
/// With c = ∞ it also keeps the edge move at cost b that Algorithm 2 returns ∞ for.
pub fn edge_cost(g1: f64, g2: f64, c: f64, b: f64) -> f64 {
    let along = c.min(b) + g1;
    let diagonal = c * std::f64::consts::SQRT_2 + g2;
    let interpolated = if c.is_finite() { compute_cost(g1, g2, c, b) } else { f64::INFINITY };
    along.min(diagonal).min(interpolated)
}

#[cfg(test)]
mod tests {
    use super::*;

    const S2: f64 = std::f64::consts::SQRT_2;

    /// One hand-computed case per branch of Algorithm 2.
    #[test]
    fn compute_cost_branches_by_hand() {
        // Line 10: both cells impassable.
        assert_eq!(compute_cost(0.0, 0.0, f64::INFINITY, f64::INFINITY), f64::INFINITY);
        // Line 13: g(s₁) ≤ g(s₂): go along the edge at the cheaper cell: min(2, 3) + 5.
        assert_eq!(compute_cost(5.0, 6.0, 2.0, 3.0), 7.0);
        // Line 18: f ≤ b and c ≤ f: the diagonal, c√2 + g₂ = 1·√2 + 3.
        assert!((compute_cost(5.0, 3.0, 1.0, 4.0) - (S2 + 3.0)).abs() < 1e-12);
        // Line 21: f ≤ b, c > f: y = f/√(c²−f²) = 1/√3; v = c√(1+y²) + f(1−y) + g₂.
        let (c, f, g2) = (2.0f64, 1.0f64, 3.0);
        let y = f / (c * c - f * f).sqrt();
        let want = c * (1.0 + y * y).sqrt() + f * (1.0 - y) + g2;
        assert!((compute_cost(g2 + f, g2, c, 5.0) - want).abs() < 1e-12);
        assert!((want - (2.0 * (4.0f64 / 3.0).sqrt() + 1.0 - 1.0 / 3.0f64.sqrt() + 3.0)).abs() < 1e-12);
        // Line 25: f > b and c ≤ b: the diagonal again.
        assert!((compute_cost(10.0, 3.0, 1.0, 2.0) - (S2 + 3.0)).abs() < 1e-12);
        // Line 28: f > b, c > b: x = 1 − b/√(c²−b²) with c = 2, b = 1: x = 1 − 1/√3.
        let (c, b, g2) = (2.0f64, 1.0f64, 0.0);
        let x = 1.0 - b / (c * c - b * b).sqrt();
        let want = c * (1.0 + (1.0 - x) * (1.0 - x)).sqrt() + b * x + g2;
        assert!((compute_cost(5.0, g2, c, b) - want).abs() < 1e-12);
    }

    /// The planner's edge cost is monotone in g(s₂) where Algorithm 2 is not (b < c, g(s₁)
    /// just above g(s₂)), and agrees with Algorithm 2 where Algorithm 2 chose well.
    #[test]
    fn edge_cost_is_monotone_where_algorithm_2_is_not() {
        let (c, b) = (4.0, 1.0);
        // Algorithm 2 at g₁ = g₂ = 5 (line 13) and at g₂ slightly lower (line 21).
        let (at, below) = (compute_cost(5.0, 5.0, c, b), compute_cost(5.0, 4.99, c, b));
        assert!(below > at + 2.0, "Algorithm 2 jumps: {at} → {below}");
        assert_eq!(edge_cost(5.0, 5.0, c, b), 6.0);
        assert_eq!(edge_cost(5.0, 4.99, c, b), 6.0, "the edge move along s–s₁ at b is still there");
        // An impassable c leaves the edge move at b.
        assert_eq!(edge_cost(5.0, 1.0, f64::INFINITY, 2.0), 7.0);
        // Where Algorithm 2's pick is the best candidate, the two agree.
        for (g1, g2, c, b) in [(4.0, 3.0, 2.0, 5.0), (5.0, 3.0, 1.0, 4.0), (5.0, 0.0, 2.0, 1.0)] {
            assert_eq!(edge_cost(g1, g2, c, b), compute_cost(g1, g2, c, b));
        }
        // Monotone on a sweep of g₂.
        let mut last = f64::NEG_INFINITY;
        for i in 0..=400 {
            let g2 = 3.0 + i as f64 * 0.01;
            let v = edge_cost(5.0, g2, c, b);
            assert!(v >= last - 1e-12, "g₂ = {g2}: {v} < {last}");
            last = v;
        }
    }
}
