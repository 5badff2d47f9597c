//! Paper 000 §4.3: the nonlinear MPC problem of one group of UAVs over the horizon, and its
//! solution by sequential convex programming: each iteration linearises the unicycle of
//! eq. (3) about the current guess, turns every distance constraint into the half-plane
//! tangent to its circle (conservative: the half-plane lies outside the circle), bounds the
//! step by a trust region, and solves the resulting QP with Clarabel. Constraints are soft in
//! the QP (one slack per constraint source and tier, L1 penalty ρ: the exact-penalty
//! "elastic" SQP), so every QP is
//! feasible and an infeasible NMPC shows as a positive violation, never as a solver failure.
//! Pure: no bevy.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use sortie_engine::components::{Control, Pose};

use crate::kinematics::wrap_angle;
use crate::optim::qp::{QpBackend, QpStatus, QuadraticProgram};
use crate::perception::Circle;

/// Input bounds per step: v ∈ [v_min, v_max], |ω| ≤ ω_max, and the acceleration limits as
/// the largest change per step, |v_k − v_{k−1}| ≤ a_v·Δt, |ω_k − ω_{k−1}| ≤ a_ω·Δt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputBounds {
    pub v_min: f64,
    pub v_max: f64,
    pub w_max: f64,
    pub dv_max: f64,
    pub dw_max: f64,
}

/// The weights of J (paper 000 §4.3 gives none; these are ours, documented in `params.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// w₁ on ‖p_N − p_trans‖² / L² (L: the horizon's reach at v_max).
    pub terminal: f64,
    /// w₁'s heading part, on wrap(θ_N − θ_trans)² (rad²).
    pub heading: f64,
    /// w₂ on Δv = (v_k − v_max) / v_max, squared, averaged over the horizon.
    pub speed: f64,
    /// w₃ on Δω = ω_k / ω_max, squared, averaged over the horizon.
    pub turn: f64,
    /// w₄ on ‖u_k − u_{k−1}‖² with each part scaled by its per-step limit, averaged.
    pub smooth: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self { terminal: 10.0, heading: 0.5, speed: 1.0, turn: 0.2, smooth: 0.1 }
    }
}

/// One UAV of the group.
#[derive(Debug, Clone, PartialEq)]
pub struct Agent {
    pub id: u32,
    pub start: Pose,
    /// The control applied last tick: u_{−1} of the input-change terms.
    pub previous: Control,
    /// The transition pose (§4.2), the temporary goal of this step.
    pub target: Pose,
    /// The obstacles this UAV believes in (its own estimates).
    pub obstacles: Vec<Circle>,
    /// The starting guess of the controls (the shifted previous solution), N long.
    pub guess: Vec<Control>,
}

/// One MPC step of a group: its UAVs, and the predicted positions (k = 0..=N) of UAVs
/// outside the group, which the group must keep d_safe from.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub dt: f64,
    pub steps: usize,
    pub bounds: InputBounds,
    pub weights: Weights,
    pub r_safe: f64,
    pub d_safe: f64,
    pub agents: Vec<Agent>,
    pub others: Vec<Vec<DVec2>>,
    /// The world rectangle (min, max) the UAVs must stay inside (leaving it is a crash).
    pub arena: Option<(DVec2, DVec2)>,
    /// Distance constraints also hold at this many points beyond the horizon, `stride` steps
    /// apart, each UAV flying on at its last speed while its turn unwinds (others
    /// extrapolated from their last two points): see [`Extension`].
    pub extension: Extension,
}

/// The terminal extension (ours, not the paper's): with Table 6's N_p Δt = 1.5 s, two UAVs
/// closing at 160 m/s see each other's d_safe only 240 m out, and a rate of turn of
/// 0.3 rad/s² cannot move them 100 m apart in time; checking the distance constraints on
/// each plan's continuation with its last input held for a few more seconds (a feasible
/// continuation: the unicycle keeps flying that arc) makes the MPC slow down or turn early
/// instead. `samples: 0` is the paper's formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Extension {
    /// Points checked on the continuation (0: none, the paper's formulation).
    pub samples: u32,
    /// Steps of `dt` between those points.
    pub stride: u32,
}

impl Default for Extension {
    fn default() -> Self {
        Self { samples: 4, stride: 5 }
    }
}

/// How the SQP iterates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SqpSettings {
    /// SQP iterations (QPs) per step at most (default 16: 88–98 % of Table 7's steps
    /// converge, against 55–78 % at 4; `docs/planners/mpc.md`, "The iteration budget").
    pub max_iterations: u32,
    /// Initial trust-region half-width on each v_k, m/s.
    pub trust_speed: f64,
    /// Initial trust-region half-width on each ω_k, rad/s.
    pub trust_turn: f64,
    /// Converged when the model predicts less than this decrease of the merit function.
    pub tolerance: f64,
    /// A solution whose largest constraint violation exceeds this is `Infeasible`, m.
    pub feasibility_tolerance: f64,
    /// ρ: the L1 penalty per metre of violation of d_safe (must exceed the multipliers: J
    /// is O(10)).
    pub penalty: f64,
    /// The penalty per metre inside r_obs + r_safe or outside the world, as a multiple of ρ:
    /// when not everything can hold, a UAV gives up separation before clearance.
    pub obstacle_penalty_factor: f64,
    /// How each QP is solved (see [`QpMethod`]; default `Auto`).
    pub method: QpMethod,
}

/// The QP method of each SQP iteration. Both solve the same QP (the tests hold them to the
/// same optima on feasible problems); they differ in how they use its structure, and on an
/// infeasible step (the elastic QP, whose optimum is nearly flat along the violated rows)
/// in which of the near-optimal points they return: a vertex (active set) or a central one
/// (interior point). The default is `Auto` (with 16 SQP iterations: issue 32's convergence
/// experiment, `docs/planners/mpc.md`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum QpMethod {
    /// `ActiveSet` when the group's condensed QP has at most 120 ([`AUTO_ACTIVE_SET_INPUTS`])
    /// inputs (2 N_p × UAVs: 4 UAVs at N_p = 15), else `InteriorPoint`: a dense step
    /// costs O(n²) and a QP takes about n steps, so past a few UAVs the sparse method wins.
    /// The default.
    #[default]
    Auto,
    /// Condensed (states eliminated, 2 N_p inputs a UAV) and solved by the dense dual
    /// active-set method of Goldfarb & Idnani (`optim::active_set`).
    ActiveSet,
    /// Multiple shooting (inputs and states, dynamics as equality rows) solved by Clarabel's
    /// sparse interior point: the reference.
    InteriorPoint,
}

/// `Auto`'s limit on a group's inputs for the active-set method.
pub const AUTO_ACTIVE_SET_INPUTS: usize = 120;

impl QpMethod {
    /// The method a group of `agents` UAVs with an N-step horizon gets.
    pub fn resolve(self, steps: usize, agents: usize) -> QpMethod {
        match self {
            QpMethod::Auto if 2 * steps * agents <= AUTO_ACTIVE_SET_INPUTS => QpMethod::ActiveSet,
            QpMethod::Auto => QpMethod::InteriorPoint,
            other => other,
        }
    }
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 16,
            trust_speed: 4.0,
            trust_turn: 0.08,
            tolerance: 1e-4,
            feasibility_tolerance: 0.5,
            penalty: 100.0,
            obstacle_penalty_factor: 100.0,
            method: QpMethod::Auto,
        }
    }
}

/// How one step's SQP ended, as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SqpStatus {
    /// The predicted decrease fell below the tolerance, constraints met.
    Converged,
    /// The iteration budget ran out first (the last accepted iterate is returned).
    IterationLimit,
    /// The best iterate still violates a constraint by more than the tolerance.
    Infeasible,
    /// The first QP failed: nothing better than the guess is known.
    SolverFailed,
}

/// The outcome of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub status: SqpStatus,
    /// Per agent, the N controls and the N + 1 predicted poses.
    pub controls: Vec<Vec<Control>>,
    pub poses: Vec<Vec<Pose>>,
    /// J at the solution, and the largest constraint violation (m).
    pub cost: f64,
    pub violation: f64,
    pub iterations: u32,
    pub qp_iterations: u32,
    /// The SQP stopped because its active-set step budget ([`qp_step_budget`]) was spent
    /// (status `IterationLimit` or, if still violating, `Infeasible`).
    pub step_budget_spent: bool,
}

/// The horizon of one agent under a control sequence: poses and the position Jacobians
/// ∂p_n/∂(v_k, ω_k), n = 1..=N, each 2N columns (v₀, ω₀, v₁, …).
struct Rollout {
    poses: Vec<Pose>,
    /// The constraint samples: steps 1..=N, then the extension. `points[s]` is at step
    /// `steps[s]`, and `jac[s][2k + c]` = ∂points[s] / ∂u_k[c].
    points: Vec<DVec2>,
    steps: Vec<usize>,
    jac: Vec<Vec<DVec2>>,
    /// Each sample's differential in the sparse QP's variables: δpoint = δp_k + c_v δv_{N−1}
    /// + c_θ δθ_N + c_ω δω_{N−1}, as (k, c_v, c_θ, c_ω).
    forms: Vec<(usize, DVec2, DVec2, DVec2)>,
    /// Unwrapped θ_0 … θ_N.
    thetas: Vec<f64>,
    /// Unwrapped θ_N.
    theta_end: f64,
    /// Per sample, half the longer chord to its neighbours on the path it lies on (the
    /// horizon, then the extension; p_N, then the stopping samples): see [`chord_halves`].
    half_chord: Vec<f64>,
}

/// Eq. (3) over the horizon: θ_{k+1} = θ_k + ω_k Δt, p_{k+1} = p_k + Δt v_k (cos θ_{k+1},
/// sin θ_{k+1}); the Jacobians follow by the chain rule, ∂p_n/∂v_k = Δt (cos θ_{k+1},
/// sin θ_{k+1}) and ∂p_n/∂ω_j = Σ_{k=j}^{n−1} Δt² v_k (−sin θ_{k+1}, cos θ_{k+1}).
/// The extension points continue the unicycle from the horizon's end at v_{N−1}, its turn
/// rate unwinding to zero as fast as the rate limit allows (`unwind` per step).
///
/// With `stop`, [`STOP_SAMPLES`] more samples, at step [`STOP`], evenly spaced along the line
/// to where the UAV would be after braking from p_N at full deceleration to v_min and turning
/// a quarter circle at v_min, straight ahead: p_N + f (max(v² − v_min², 0) / 2a + v_min/ω_max)
/// (cos θ_N, sin θ_N), f = 1/8 … 1, v = v_{N−1}. Obstacles and the world's edge bind them
/// ("can it still get clear?"); other UAVs do not.
fn roll_out(start: Pose, controls: &[Control], dt: f64, ext: Extension, unwind: f64, stop: Option<StopModel>) -> Rollout {
    let n = controls.len();
    let mut poses = Vec::with_capacity(n + 1);
    let mut jac: Vec<Vec<DVec2>> = Vec::with_capacity(n);
    poses.push(start);
    let (mut p, mut theta) = (start.position, start.heading_rad);
    let mut row = vec![DVec2::ZERO; 2 * n];
    let mut thetas = Vec::with_capacity(n + 1);
    thetas.push(theta);
    for (k, u) in controls.iter().enumerate() {
        theta += u.turn_rate_radps * dt;
        thetas.push(theta);
        let (s, c) = (libm::sin(theta), libm::cos(theta));
        p += DVec2::new(c, s) * (dt * u.speed_mps);
        row[2 * k] = DVec2::new(c, s) * dt;
        let turn = DVec2::new(-s, c) * (dt * dt * u.speed_mps);
        for j in 0..=k {
            row[2 * j + 1] += turn;
        }
        jac.push(row.clone());
        poses.push(Pose { position: p, heading_rad: wrap_angle(theta) });
    }
    let mut points: Vec<DVec2> = poses[1..].iter().map(|q| q.position).collect();
    let mut steps: Vec<usize> = (1..=n).collect();
    let mut forms: Vec<(usize, DVec2, DVec2, DVec2)> = (1..=n).map(|k| (k, DVec2::ZERO, DVec2::ZERO, DVec2::ZERO)).collect();
    if let Some(last) = controls.last() {
        // v_{N−1} held and ω_{N−1} unwound to 0 at the largest rate change per step (`unwind`):
        // ω_j = ω − sgn(ω) min(|ω|, j·unwind), θ_{N+j} = θ_{N+j−1} + Δt ω_j,
        // p_{N+j} = p_{N+j−1} + Δt v dir(θ_{N+j}). Sensitivities of each point: to v
        // Σ Δt dir(θ), to θ_N Σ Δt v perp(θ), to ω (beyond its effect through θ_N)
        // Σ Δt v perp(θ) ∂θ/∂ω, where ∂θ_{N+j}/∂ω grows by Δt for every step still turning.
        let (v, w) = (last.speed_mps, last.turn_rate_radps);
        let (mut q, mut th, mut dth_dw) = (p, theta, 0.0);
        let (mut c_v, mut c_theta, mut c_w) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
        let mut held = 0usize;
        for m in 1..=ext.samples as usize {
            let k = m * ext.stride as usize;
            while held < k {
                held += 1;
                let left = (w.abs() - held as f64 * unwind).max(0.0);
                let w_j = left * w.signum();
                th += dt * w_j;
                if left > 0.0 {
                    dth_dw += dt;
                }
                let (dir, perp) = (DVec2::new(libm::cos(th), libm::sin(th)), DVec2::new(-libm::sin(th), libm::cos(th)));
                q += dir * (dt * v);
                c_v += dir * dt;
                c_theta += perp * (dt * v);
                c_w += perp * (dt * v * dth_dw);
            }
            points.push(q);
            steps.push(n + k);
            forms.push((n, c_v, c_theta, c_w));
            let mut r = row.clone();
            r[2 * (n - 1)] += c_v;
            r[2 * (n - 1) + 1] += c_w;
            for j in 0..n {
                r[2 * j + 1] += c_theta * dt;
            }
            jac.push(r);
        }
    }
    if let (Some(stop), Some(last)) = (stop, controls.last()) {
        let (dir, perp) = (DVec2::new(libm::cos(theta), libm::sin(theta)), DVec2::new(-libm::sin(theta), libm::cos(theta)));
        let v = last.speed_mps;
        let brake = (v * v - stop.v_min * stop.v_min).max(0.0) / (2.0 * stop.decel);
        let dist = brake + stop.tail;
        let d_dist_dv = if v > stop.v_min { v / stop.decel } else { 0.0 };
        for j in 1..=STOP_SAMPLES {
            let f = j as f64 / STOP_SAMPLES as f64;
            points.push(p + dir * (dist * f));
            steps.push(STOP);
            let dv = dir * (d_dist_dv * f);
            forms.push((n, dv, perp * (dist * f), DVec2::ZERO));
            let mut r = row.clone();
            r[2 * (n - 1)] += dv;
            for k in 0..n {
                r[2 * k + 1] += perp * (dist * f * dt);
            }
            jac.push(r);
        }
    }
    let half_chord = chord_halves(start.position, &points, &steps, n);
    Rollout { poses, points, steps, jac, forms, thetas, theta_end: theta, half_chord }
}

/// The stopping line is checked at this many points, evenly spaced from p_N to its end.
const STOP_SAMPLES: usize = 8;

/// Per sample, h = half the longer of the chords joining it to its neighbours along its
/// path: the horizon from the start through p_N and on along the extension, and the stopping
/// line from p_N. A distance constraint ‖q − c‖² − h² ≥ ρ² at both ends of a chord of length
/// 2h keeps the whole chord at ρ or more from c (the foot of the perpendicular from c lies
/// within h of one end), so an obstacle cannot slip between two samples: at 80 m/s the
/// extension's samples lie 40 m apart, and a chord skimming an inflated circle of radius 45 m
/// dips 4.2 m into it at points that are each outside (issue 32: the `mpc_swap` trap).
fn chord_halves(start: DVec2, points: &[DVec2], steps: &[usize], n: usize) -> Vec<f64> {
    let mut half = vec![0.0f64; points.len()];
    for b in 0..points.len() {
        // The sample before b on its path: none for the first (the start), p_N for the first
        // stopping sample.
        let a = match steps[b] {
            _ if b == 0 => None,
            STOP if steps[b - 1] != STOP => n.checked_sub(1),
            _ => Some(b - 1),
        };
        let h = 0.5 * a.map_or(start, |a| points[a]).distance(points[b]);
        if let Some(a) = a {
            half[a] = half[a].max(h);
        }
        half[b] = half[b].max(h);
    }
    half
}

/// The step index of the stopping line's samples (see [`roll_out`]).
const STOP: usize = usize::MAX;

/// How a UAV gets clear from the end of its horizon: decelerating at `decel` to `v_min`, then
/// `tail` metres (its turning radius at v_min).
#[derive(Debug, Clone, Copy)]
struct StopModel {
    v_min: f64,
    decel: f64,
    tail: f64,
}

fn stop_model(p: &Problem) -> Option<StopModel> {
    let b = &p.bounds;
    (p.extension.samples > 0 && b.dv_max > 0.0 && b.w_max > 0.0).then(|| StopModel {
        v_min: b.v_min,
        decel: b.dv_max / p.dt,
        tail: b.v_min / b.w_max,
    })
}

/// The poses eq. (3) gives from `start` under `controls` (N + 1 of them).
pub fn predict(start: Pose, controls: &[Control], dt: f64) -> Vec<Pose> {
    roll_out(start, controls, dt, Extension { samples: 0, stride: 1 }, 0.0, None).poses
}

/// Paper 000 §4.3's J for one agent (see [`Weights`]).
fn agent_cost(p: &Problem, a: &Agent, controls: &[Control], end: Pose) -> f64 {
    let (b, w) = (&p.bounds, &p.weights);
    let reach = reach(p);
    let terminal = end.position.distance_squared(a.target.position) / (reach * reach);
    let heading = wrap_angle(end.heading_rad - a.target.heading_rad);
    let mut prev = effective_previous(a.previous, b);
    let mut running = 0.0;
    for u in controls {
        let dv = (u.speed_mps - b.v_max) / b.v_max;
        let dw = u.turn_rate_radps / b.w_max;
        let sv = (u.speed_mps - prev.speed_mps) / b.dv_max;
        let sw = (u.turn_rate_radps - prev.turn_rate_radps) / b.dw_max;
        running += w.speed * dv * dv + w.turn * dw * dw + w.smooth * (sv * sv + sw * sw);
        prev = *u;
    }
    w.terminal * terminal + w.heading * heading * heading + running / controls.len().max(1) as f64
}

/// L: how far a UAV can fly over the horizon at v_max.
fn reach(p: &Problem) -> f64 {
    (p.bounds.v_max * p.dt * p.steps as f64).max(1e-9)
}

/// u_{−1} as the constraints see it: inside the bounds (the engine's clamp makes it so
/// before any other limit).
fn effective_previous(u: Control, b: &InputBounds) -> Control {
    Control { speed_mps: u.speed_mps.clamp(b.v_min, b.v_max), turn_rate_radps: u.turn_rate_radps.clamp(-b.w_max, b.w_max) }
}

/// The guess made feasible for the input constraints: a forward pass clamping each input to
/// its bounds and to the allowed change from the one before (always possible: each interval
/// holds the previous value).
fn project(guess: &[Control], previous: Control, steps: usize, b: &InputBounds) -> Vec<Control> {
    let mut prev = effective_previous(previous, b);
    (0..steps)
        .map(|k| {
            let g = guess.get(k).or(guess.last()).copied().unwrap_or(prev);
            let v = g.speed_mps.clamp((prev.speed_mps - b.dv_max).max(b.v_min), (prev.speed_mps + b.dv_max).min(b.v_max));
            let w = g
                .turn_rate_radps
                .clamp((prev.turn_rate_radps - b.dw_max).max(-b.w_max), (prev.turn_rate_radps + b.dw_max).min(b.w_max));
            let w = if w.is_finite() { w } else { prev.turn_rate_radps };
            let v = if v.is_finite() { v } else { prev.speed_mps };
            prev = Control { speed_mps: v, turn_rate_radps: w };
            prev
        })
        .collect()
}

/// J summed over the agents, and the largest violation of any distance constraint
/// (obstacles over their estimates, pairs inside the group, and the UAVs outside it).
/// Returns (J, largest violation, penalised total violation with obstacle and arena
/// violations weighted by `hard`).
fn evaluate(p: &Problem, controls: &[Vec<Control>], rolls: &[Rollout], hard: f64) -> (f64, f64, f64) {
    let cost: f64 = p.agents.iter().zip(controls).zip(rolls).map(|((a, u), r)| agent_cost(p, a, u, r.poses[p.steps])).sum();
    // The largest violation of each source (agent, kind, index), as the QP's shared slacks
    // see it.
    let mut by_source: std::collections::BTreeMap<Source, f64> = std::collections::BTreeMap::new();
    let mut add = |key: Source, v: f64| {
        if v > 0.0 {
            let e = by_source.entry(key).or_insert(0.0);
            *e = e.max(v);
        }
    };
    for (i, (a, r)) in p.agents.iter().zip(rolls).enumerate() {
        let gaps = obstacle_gaps(p, a, r);
        for (s, (&pos, &n)) in r.points.iter().zip(&r.steps).enumerate() {
            let beyond = n > p.steps;
            for (m, &(_, g)) in gaps[s].iter().enumerate() {
                add((i, SourceKind::Obstacle, m, beyond), -g);
            }
            // The world's edge binds the horizon only: near a goal by the edge the
            // continuation would leave the world though the UAV is about to slow and arrive.
            if let Some((lo, hi)) = p.arena.filter(|_| n <= p.steps || n == STOP) {
                for (side, v) in [lo.x - pos.x, pos.x - hi.x, lo.y - pos.y, pos.y - hi.y].into_iter().enumerate() {
                    add((i, SourceKind::Arena, side, beyond), v);
                }
            }
            if n == STOP {
                continue;
            }
            for (j, other) in p.others.iter().enumerate() {
                if let Some(q) = position_at(other, n) {
                    add((i, SourceKind::Other, j, beyond), p.d_safe - pos.distance(q));
                }
            }
            for (j, r2) in rolls.iter().enumerate().skip(i + 1) {
                add((i, SourceKind::Pair, j, beyond), p.d_safe - pos.distance(r2.points[s]));
            }
        }
    }
    let worst = by_source.values().copied().fold(0.0, f64::max);
    let total = by_source.iter().map(|(k, v)| if k.1.hard() { hard * v } else { *v }).sum();
    (cost, worst, total)
}

/// A predicted trajectory at step n; beyond its end, extrapolated from its last two points.
fn position_at(trajectory: &[DVec2], n: usize) -> Option<DVec2> {
    if let Some(q) = trajectory.get(n) {
        return Some(*q);
    }
    let last = *trajectory.last()?;
    let before = trajectory.len().checked_sub(2).map_or(last, |i| trajectory[i]);
    Some(last + (last - before) * (n + 1 - trajectory.len()) as f64)
}

/// Index of agent a's input c (0: v, 1: ω) at step k among the QP's variables. Each agent
/// has 5N: its N inputs, then its N states (x, y, θ) at steps 1..=N.
fn var(p: &Problem, a: usize, k: usize, c: usize) -> usize {
    Layout::Sparse.input(p.steps, a, k, c)
}

/// Index of agent a's state component d (0: x, 1: y, 2: θ) at step k ∈ 1..=N.
fn state_var(p: &Problem, a: usize, k: usize, d: usize) -> usize {
    5 * p.steps * a + 2 * p.steps + 3 * (k - 1) + d
}

/// How far agent a's position at step n can move inside the trust region (an L1 bound of
/// the Jacobian times the box), so constraints that cannot bind are left out of the QP.
fn reach_in_trust(jac: &[DVec2], trust: (f64, f64)) -> f64 {
    jac.chunks(2).map(|c| c[0].length() * trust.0 + c.get(1).map_or(0.0, |j| j.length()) * trust.1).sum()
}

/// What a distance constraint keeps a UAV from: its rows (one per sample) share one slack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum SourceKind {
    Obstacle,
    Arena,
    Other,
    Pair,
}

impl SourceKind {
    /// Obstacles and the world's edge are penalised `obstacle_penalty_factor` times harder.
    fn hard(self) -> bool {
        matches!(self, SourceKind::Obstacle | SourceKind::Arena)
    }
}

/// (agent, kind, index of the obstacle / side / other / partner, beyond the horizon). The
/// samples of the terminal extension and the stopping point have their own slack: one
/// slack per source would let an unavoidable violation far ahead (a stopping point inside an
/// obstacle) excuse a violation just as deep within the horizon, which the UAV then flies.
type Source = (usize, SourceKind, usize, bool);

/// One linearised distance row: value g at the guess, unit normal, and the agents' terms.
struct DistanceRow {
    g: f64,
    source: Source,
    /// (agent, normal as seen by that agent, constraint sample).
    terms: Vec<(usize, DVec2, usize)>,
}

fn unit_or_x(d: DVec2) -> DVec2 {
    let l = d.length();
    if l > 1e-9 { d / l } else { DVec2::X }
}

/// Per sample and believed obstacle of agent `a`: the outward normal of the half-plane that
/// stands for the circle, and the gap g = nᵀ(p − c) − √(ρ² + h²), ρ = r + r_safe, h the
/// sample's half chord ([`chord_halves`]; violated when negative).
/// Outside, or inside on the near side, n is the sample's own direction from the centre (the
/// tangent half-plane: g is the distance to the inflated circle). Inside and past the centre,
/// n is the direction at the last sample outside (the side the path came from): the
/// sample's own tangent would push it on through, against the samples before it, and the
/// SQP stalled with the path through the obstacle. The merit measures the same g, so pulling
/// such a sample back counts as progress (through the centre the true distance first shrinks).
fn obstacle_gaps(p: &Problem, a: &Agent, r: &Rollout) -> Vec<Vec<(DVec2, f64)>> {
    let mut approach: Vec<Option<DVec2>> = a
        .obstacles
        .iter()
        .map(|c| (a.start.position.distance(c.center) > c.radius + p.r_safe).then(|| unit_or_x(a.start.position - c.center)))
        .collect();
    r.points
        .iter()
        .zip(&r.half_chord)
        .map(|(&pos, &h)| {
            a.obstacles
                .iter()
                .zip(approach.iter_mut())
                .map(|(c, approach)| {
                    let rho = c.radius + p.r_safe;
                    let (d, limit) = (pos - c.center, (rho * rho + h * h).sqrt());
                    let own = unit_or_x(d);
                    let normal = if d.length() >= limit {
                        *approach = Some(own);
                        own
                    } else {
                        approach.filter(|n| n.dot(own) < 0.0).unwrap_or(own)
                    };
                    (normal, normal.dot(d) - limit)
                })
                .collect()
        })
        .collect()
}

/// The distance rows that could bind within the trust region.
fn distance_rows(p: &Problem, rolls: &[Rollout], trust: (f64, f64)) -> Vec<DistanceRow> {
    let mut rows = Vec::new();
    let shift: Vec<Vec<f64>> = rolls.iter().map(|r| r.jac.iter().map(|j| reach_in_trust(j, trust)).collect()).collect();
    for (i, (a, r)) in p.agents.iter().zip(rolls).enumerate() {
        let gaps = obstacle_gaps(p, a, r);
        for (k, (&pos, &n)) in r.points.iter().zip(&r.steps).enumerate() {
            let s = shift[i][k];
            let beyond = n > p.steps;
            for (m, &(normal, g)) in gaps[k].iter().enumerate() {
                if g <= s {
                    rows.push(DistanceRow { g, source: (i, SourceKind::Obstacle, m, beyond), terms: vec![(i, normal, k)] });
                }
            }
            if let Some((lo, hi)) = p.arena.filter(|_| n <= p.steps || n == STOP) {
                // Inside the world: nᵀp ≥ nᵀ(edge point) for each inward normal n.
                let sides = [(pos.x - lo.x, DVec2::X), (hi.x - pos.x, -DVec2::X), (pos.y - lo.y, DVec2::Y), (hi.y - pos.y, -DVec2::Y)];
                for (side, (g, normal)) in sides.into_iter().enumerate() {
                    if g <= s {
                        rows.push(DistanceRow { g, source: (i, SourceKind::Arena, side, beyond), terms: vec![(i, normal, k)] });
                    }
                }
            }
            if n == STOP {
                continue;
            }
            for (j, other) in p.others.iter().enumerate() {
                if let Some(q) = position_at(other, n) {
                    let d = pos - q;
                    let g = d.length() - p.d_safe;
                    if g <= s {
                        rows.push(DistanceRow { g, source: (i, SourceKind::Other, j, beyond), terms: vec![(i, unit_or_x(d), k)] });
                    }
                }
            }
            for (j, r2) in rolls.iter().enumerate().skip(i + 1) {
                let d = pos - r2.points[k];
                let g = d.length() - p.d_safe;
                if g <= s + shift[j][k] {
                    let normal = unit_or_x(d);
                    rows.push(DistanceRow { g, source: (i, SourceKind::Pair, j, beyond), terms: vec![(i, normal, k), (j, -normal, k)] });
                }
            }
        }
    }
    rows
}

/// How the QP of an SQP iteration lays out its variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layout {
    /// Multiple shooting: each agent's N inputs then its N states (x, y, θ) at steps 1..=N,
    /// tied by the linearised dynamics as equality rows. Sparse: Clarabel's KKT system
    /// factorises in O(N).
    Sparse,
    /// Condensed: the states are eliminated through the rollout's Jacobians, leaving each
    /// agent's 2N inputs (30 at N_p = 15) in a small dense QP for an active-set method.
    Condensed,
}

impl Layout {
    /// Variables per agent before the slacks.
    fn per_agent(self, steps: usize) -> usize {
        match self {
            Layout::Sparse => 5 * steps,
            Layout::Condensed => 2 * steps,
        }
    }

    /// Index of agent a's input c (0: v, 1: ω) at step k.
    fn input(self, steps: usize, a: usize, k: usize, c: usize) -> usize {
        self.per_agent(steps) * a + 2 * k + c
    }
}

/// The QP of one SQP iteration at `controls`, in the step δ (then one slack per constraint
/// source). Returns the QP and the model's merit at δ = 0 (ρ × the linearised violations).
/// Both layouts describe the same QP: the condensed one substitutes the linearised
/// dynamics the sparse one keeps as rows.
fn build_qp(p: &Problem, controls: &[Vec<Control>], rolls: &[Rollout], trust: (f64, f64), rho: (f64, f64), layout: Layout) -> (QuadraticProgram, f64) {
    let rows = distance_rows(p, rolls, trust);
    let n_inputs = layout.per_agent(p.steps) * p.agents.len();
    // One slack per source, numbered in source order.
    let sources: std::collections::BTreeMap<Source, usize> = {
        let mut keys: Vec<Source> = rows.iter().map(|r| r.source).collect();
        keys.sort_unstable();
        keys.dedup();
        keys.into_iter().enumerate().map(|(i, k)| (k, n_inputs + i)).collect()
    };
    let mut qp = QuadraticProgram::new(n_inputs + sources.len());
    for (a, ((agent, u), r)) in p.agents.iter().zip(controls).zip(rolls).enumerate() {
        match layout {
            Layout::Sparse => add_sparse_terminal_and_dynamics(&mut qp, p, a, agent, u, r),
            Layout::Condensed => add_condensed_terminal(&mut qp, p, a, agent, r),
        }
        add_input_terms(&mut qp, p, a, agent, u, trust, layout);
    }
    // Distance rows: g + Σ nᵀ δpoint + s ≥ 0 with the source's slack s ≥ 0, cost ρ s.
    let mut worst: std::collections::BTreeMap<Source, f64> = std::collections::BTreeMap::new();
    for row in &rows {
        let mut coeffs: Vec<(usize, f64)> = vec![(sources[&row.source], -1.0)];
        for &(a, normal, sample) in &row.terms {
            match layout {
                Layout::Sparse => sparse_point_terms(&mut coeffs, p, a, normal, rolls[a].forms[sample]),
                Layout::Condensed => {
                    for (c, j) in rolls[a].jac[sample].iter().enumerate() {
                        let v = -normal.dot(*j);
                        if v != 0.0 {
                            coeffs.push((layout.input(p.steps, a, c / 2, c % 2), v));
                        }
                    }
                }
            }
        }
        let margin = if layout == Layout::Condensed { ROW_MARGIN_M } else { 0.0 };
        qp.less_equal(coeffs, row.g - margin);
        let w = worst.entry(row.source).or_insert(0.0);
        *w = w.max(-row.g);
    }
    let mut base_violation = 0.0;
    for (source, &slack) in &sources {
        qp.less_equal(vec![(slack, -1.0)], 0.0);
        let rho = if source.1.hard() { rho.1 } else { rho.0 };
        qp.add_linear(slack, rho);
        base_violation += rho * worst[source].max(0.0);
    }
    (qp, base_violation)
}

/// How far inside each linearised distance row the condensed QP's solution must lie, m (the
/// interior point's solutions lie inside by themselves). An active-set method puts an
/// active row's point exactly on the line, where the curvature the
/// linearisation leaves out (the extension's arcs) can put the true point a fraction of a
/// micrometre outside: × the obstacle penalty that is a merit increase larger than the
/// predicted decrease near the optimum, and the SQP rejected its own converging steps.
const ROW_MARGIN_M: f64 = 1e-6;

/// −nᵀ δpoint in the sparse layout's variables, for a sample whose differential is
/// δp_k + c_v δv_{N−1} + c_θ δθ_N + c_ω δω_{N−1}.
fn sparse_point_terms(coeffs: &mut Vec<(usize, f64)>, p: &Problem, a: usize, normal: DVec2, form: (usize, DVec2, DVec2, DVec2)) {
    let (k, c_v, c_theta, c_w) = form;
    coeffs.push((state_var(p, a, k, 0), -normal.x));
    coeffs.push((state_var(p, a, k, 1), -normal.y));
    let (dv, dth, dw) = (-normal.dot(c_v), -normal.dot(c_theta), -normal.dot(c_w));
    if dv != 0.0 {
        coeffs.push((var(p, a, p.steps - 1, 0), dv));
    }
    if dw != 0.0 {
        coeffs.push((var(p, a, p.steps - 1, 1), dw));
    }
    if dth != 0.0 {
        coeffs.push((state_var(p, a, p.steps, 2), dth));
    }
}

/// The terminal terms on the state variables, and eq. (3) linearised about the rollout
/// (whose defects are zero) as equality rows: for k = 0..N−1, δθ_{k+1} = δθ_k + Δt δω_k and
/// δp_{k+1} = δp_k + Δt dir(θ̄_{k+1}) δv_k + Δt v̄_k perp(θ̄_{k+1}) δθ_{k+1}, with δx_0 = 0.
fn add_sparse_terminal_and_dynamics(qp: &mut QuadraticProgram, p: &Problem, a: usize, agent: &Agent, u: &[Control], r: &Rollout) {
    let w = &p.weights;
    let reach = reach(p);
    // Terminal position: w₁/L² ‖p̄_N + δp_N − p_t‖², one square per axis.
    let res = r.poses[p.steps].position - agent.target.position;
    let scale = w.terminal / (reach * reach);
    qp.add_square(scale, res.x, &[(state_var(p, a, p.steps, 0), 1.0)]);
    qp.add_square(scale, res.y, &[(state_var(p, a, p.steps, 1), 1.0)]);
    // Terminal heading: wrap(θ̄_N − θ_t) + δθ_N.
    let e = wrap_angle(r.theta_end - agent.target.heading_rad);
    qp.add_square(w.heading, e, &[(state_var(p, a, p.steps, 2), 1.0)]);
    for (k, (uk, &th)) in u.iter().zip(&r.thetas[1..]).enumerate() {
        let (c, sn) = (libm::cos(th), libm::sin(th));
        let v = uk.speed_mps;
        let (tx, ty, tt) = (state_var(p, a, k + 1, 0), state_var(p, a, k + 1, 1), state_var(p, a, k + 1, 2));
        let mut theta_row = vec![(tt, 1.0), (var(p, a, k, 1), -p.dt)];
        let mut x_row = vec![(tx, 1.0), (var(p, a, k, 0), -p.dt * c), (tt, p.dt * v * sn)];
        let mut y_row = vec![(ty, 1.0), (var(p, a, k, 0), -p.dt * sn), (tt, -p.dt * v * c)];
        if k > 0 {
            theta_row.push((state_var(p, a, k, 2), -1.0));
            x_row.push((state_var(p, a, k, 0), -1.0));
            y_row.push((state_var(p, a, k, 1), -1.0));
        }
        qp.equal(theta_row, 0.0);
        qp.equal(x_row, 0.0);
        qp.equal(y_row, 0.0);
    }
}

/// The terminal terms in the condensed layout: δp_N = Σ_k ∂p_N/∂u_k δu_k (the rollout's
/// Jacobian) and δθ_N = Δt Σ_k δω_k.
fn add_condensed_terminal(qp: &mut QuadraticProgram, p: &Problem, a: usize, agent: &Agent, r: &Rollout) {
    let w = &p.weights;
    let reach = reach(p);
    let layout = Layout::Condensed;
    let res = r.poses[p.steps].position - agent.target.position;
    let scale = w.terminal / (reach * reach);
    let end = &r.jac[p.steps - 1];
    let along = |axis: fn(DVec2) -> f64| -> Vec<(usize, f64)> {
        end.iter().enumerate().map(|(c, j)| (layout.input(p.steps, a, c / 2, c % 2), axis(*j))).filter(|t| t.1 != 0.0).collect()
    };
    qp.add_square(scale, res.x, &along(|j| j.x));
    qp.add_square(scale, res.y, &along(|j| j.y));
    let e = wrap_angle(r.theta_end - agent.target.heading_rad);
    let turns: Vec<(usize, f64)> = (0..p.steps).map(|k| (layout.input(p.steps, a, k, 1), p.dt)).collect();
    qp.add_square(w.heading, e, &turns);
}

/// The running terms (exact quadratics in δ), the input bounds ∩ the trust region, and the
/// change limits, in either layout's input variables.
fn add_input_terms(qp: &mut QuadraticProgram, p: &Problem, a: usize, agent: &Agent, u: &[Control], trust: (f64, f64), layout: Layout) {
    let (b, w) = (&p.bounds, &p.weights);
    let per_step = 1.0 / p.steps.max(1) as f64;
    let var = |k: usize, c: usize| layout.input(p.steps, a, k, c);
    let prev = effective_previous(agent.previous, b);
    for k in 0..p.steps {
        let (iv, iw) = (var(k, 0), var(k, 1));
        qp.add_square(w.speed * per_step / (b.v_max * b.v_max), u[k].speed_mps - b.v_max, &[(iv, 1.0)]);
        qp.add_square(w.turn * per_step / (b.w_max * b.w_max), u[k].turn_rate_radps, &[(iw, 1.0)]);
        let (pv, pw) = if k == 0 { (prev.speed_mps, prev.turn_rate_radps) } else { (u[k - 1].speed_mps, u[k - 1].turn_rate_radps) };
        let sv = w.smooth * per_step / (b.dv_max * b.dv_max);
        let sw = w.smooth * per_step / (b.dw_max * b.dw_max);
        if k == 0 {
            qp.add_square(sv, u[k].speed_mps - pv, &[(iv, 1.0)]);
            qp.add_square(sw, u[k].turn_rate_radps - pw, &[(iw, 1.0)]);
        } else {
            let (jv, jw) = (var(k - 1, 0), var(k - 1, 1));
            qp.add_square(sv, u[k].speed_mps - pv, &[(iv, 1.0), (jv, -1.0)]);
            qp.add_square(sw, u[k].turn_rate_radps - pw, &[(iw, 1.0), (jw, -1.0)]);
        }
        // Bounds ∩ trust region on δ, then the change limits.
        let lo_v = (b.v_min - u[k].speed_mps).max(-trust.0);
        let hi_v = (b.v_max - u[k].speed_mps).min(trust.0);
        let lo_w = (-b.w_max - u[k].turn_rate_radps).max(-trust.1);
        let hi_w = (b.w_max - u[k].turn_rate_radps).min(trust.1);
        qp.less_equal(vec![(iv, 1.0)], hi_v.max(0.0));
        qp.less_equal(vec![(iv, -1.0)], (-lo_v).max(0.0));
        qp.less_equal(vec![(iw, 1.0)], hi_w.max(0.0));
        qp.less_equal(vec![(iw, -1.0)], (-lo_w).max(0.0));
        let (dv, dw) = (u[k].speed_mps - pv, u[k].turn_rate_radps - pw);
        let (cv, cw): (Vec<(usize, f64)>, Vec<(usize, f64)>) = if k == 0 {
            (vec![(iv, 1.0)], vec![(iw, 1.0)])
        } else {
            (vec![(iv, 1.0), (var(k - 1, 0), -1.0)], vec![(iw, 1.0), (var(k - 1, 1), -1.0)])
        };
        let neg = |t: &[(usize, f64)]| t.iter().map(|&(i, v)| (i, -v)).collect::<Vec<_>>();
        qp.less_equal(cv.clone(), (b.dv_max - dv).max(0.0));
        qp.less_equal(neg(&cv), (b.dv_max + dv).max(0.0));
        qp.less_equal(cw.clone(), (b.dw_max - dw).max(0.0));
        qp.less_equal(neg(&cw), (b.dw_max + dw).max(0.0));
    }
}

/// Solves one step: SQP from the (projected) guesses, at most `settings.max_iterations` QPs,
/// each by `settings.method`.
pub fn solve(p: &Problem, settings: &SqpSettings) -> Solution {
    let (layout, backend) = match settings.method.resolve(p.steps, p.agents.len()) {
        QpMethod::InteriorPoint => (Layout::Sparse, QpBackend::Clarabel),
        _ => (Layout::Condensed, QpBackend::DenseActiveSet),
    };
    sqp(p, settings, layout, backend)
}

fn sqp(p: &Problem, settings: &SqpSettings, layout: Layout, backend: QpBackend) -> Solution {
    let b = p.bounds;
    let mut controls: Vec<Vec<Control>> = p.agents.iter().map(|a| project(&a.guess, a.previous, p.steps, &b)).collect();
    let mut rolls: Vec<Rollout> = p.agents.iter().zip(&controls).map(|(a, u)| roll_out(a.start, u, p.dt, p.extension, p.bounds.dw_max, stop_model(p))).collect();
    let hard = settings.obstacle_penalty_factor;
    let rho = (settings.penalty, settings.penalty * hard);
    let (mut cost, mut worst, total) = evaluate(p, &controls, &rolls, hard);
    let mut merit = cost + settings.penalty * total;
    let mut trust = (settings.trust_speed, settings.trust_turn);
    let (mut iterations, mut qp_iterations) = (0u32, 0u32);
    let mut status = SqpStatus::IterationLimit;
    let mut steps_left = qp_step_budget(p, settings, backend);
    let mut step_budget_spent = false;
    while iterations < settings.max_iterations {
        if steps_left == 0 {
            step_budget_spent = true;
            break;
        }
        iterations += 1;
        let (qp, base) = build_qp(p, &controls, &rolls, trust, rho, layout);
        let out = backend.solve_within(&qp, steps_left);
        qp_iterations += out.iterations;
        steps_left = steps_left.saturating_sub(out.iterations);
        if !out.status.solved() {
            if iterations == 1 && out.status != QpStatus::IterationLimit {
                status = SqpStatus::SolverFailed;
            }
            step_budget_spent = out.status == QpStatus::IterationLimit && steps_left == 0;
            break;
        }
        let predicted = base - out.objective;
        if predicted <= settings.tolerance * (1.0 + merit.abs()) {
            status = SqpStatus::Converged;
            break;
        }
        let candidate: Vec<Vec<Control>> = controls
            .iter()
            .enumerate()
            .map(|(a, u)| {
                let step = |k: usize| Control {
                    speed_mps: u[k].speed_mps + out.x[layout.input(p.steps, a, k, 0)],
                    turn_rate_radps: u[k].turn_rate_radps + out.x[layout.input(p.steps, a, k, 1)],
                };
                // Re-project: the QP meets the bounds only to its tolerance.
                project(&(0..p.steps).map(step).collect::<Vec<_>>(), p.agents[a].previous, p.steps, &b)
            })
            .collect();
        let c_rolls: Vec<Rollout> = p.agents.iter().zip(&candidate).map(|(a, u)| roll_out(a.start, u, p.dt, p.extension, p.bounds.dw_max, stop_model(p))).collect();
        let (c_cost, c_worst, c_total) = evaluate(p, &candidate, &c_rolls, hard);
        let c_merit = c_cost + settings.penalty * c_total;
        let actual = merit - c_merit;
        if actual >= 0.1 * predicted {
            (controls, rolls, cost, worst, merit) = (candidate, c_rolls, c_cost, c_worst, c_merit);
            if actual >= 0.75 * predicted {
                trust = ((trust.0 * 2.0).min(4.0 * settings.trust_speed), (trust.1 * 2.0).min(4.0 * settings.trust_turn));
            }
        } else {
            trust = (trust.0 * 0.25, trust.1 * 0.25);
        }
    }
    if status != SqpStatus::SolverFailed && worst > settings.feasibility_tolerance {
        status = SqpStatus::Infeasible;
    }
    let poses = rolls.into_iter().map(|r| r.poses).collect();
    Solution { status, controls, poses, cost, violation: worst, iterations, qp_iterations, step_budget_spent }
}

/// Active-set steps one SQP solve may take over all its QPs, on average
/// [`QP_STEPS_PER_INPUT`] per input per iteration allowed: 3 × 2 N_p × UAVs ×
/// `sqp.max_iterations`. A QP takes about n steps in flight (n = the inputs; p99 ≤ 4.2 n), so
/// this rarely binds, but it makes the run's work bound (`mpc.solver_work`) a bound on what
/// the solver can do rather than on what each QP's own cap (10 n + 50) would allow. Counted
/// in steps, not time: the same problem stops at the same step on every machine. The
/// interior point has no such budget (its QPs' iterations are capped one by one).
pub fn qp_step_budget(p: &Problem, settings: &SqpSettings, backend: QpBackend) -> u32 {
    match backend {
        QpBackend::DenseActiveSet => {
            let inputs = 2 * p.steps * p.agents.len();
            u32::try_from(QP_STEPS_PER_INPUT as usize * inputs).unwrap_or(u32::MAX).saturating_mul(settings.max_iterations)
        }
        QpBackend::Clarabel => u32::MAX,
    }
}

/// See [`qp_step_budget`].
pub const QP_STEPS_PER_INPUT: u32 = 3;

/// The problem's objective J and largest violation at given controls (for cross-checks).
pub fn cost_and_violation(p: &Problem, controls: &[Vec<Control>]) -> (f64, f64) {
    let rolls: Vec<Rollout> = p.agents.iter().zip(controls).map(|(a, u)| roll_out(a.start, u, p.dt, p.extension, p.bounds.dw_max, stop_model(p))).collect();
    let (cost, worst, _) = evaluate(p, controls, &rolls, 1.0);
    (cost, worst)
}

/// The problem of agent `a` alone, keeping only what it must never give up: its obstacles
/// and the world's edge (no separation), starting from `guess`.
pub fn clearance_only(p: &Problem, a: usize, guess: Vec<Control>) -> Problem {
    let mut agent = p.agents[a].clone();
    agent.guess = guess;
    // Field by field: `..p.clone()` would copy every agent and trajectory only to drop them.
    Problem {
        dt: p.dt,
        steps: p.steps,
        bounds: p.bounds,
        weights: p.weights,
        r_safe: p.r_safe,
        d_safe: p.d_safe,
        agents: vec![agent],
        others: Vec::new(),
        arena: p.arena,
        extension: p.extension,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> InputBounds {
        // Paper 000 Table 6 at Δt = 0.1 s.
        InputBounds { v_min: 10.0, v_max: 80.0, w_max: 0.6, dv_max: 2.0, dw_max: 0.03 }
    }

    fn pose(x: f64, y: f64, h: f64) -> Pose {
        Pose { position: DVec2::new(x, y), heading_rad: h }
    }

    fn agent(id: u32, start: Pose, target: Pose, obstacles: Vec<Circle>) -> Agent {
        let previous = Control { speed_mps: 40.0, turn_rate_radps: 0.0 };
        Agent { id, start, previous, target, obstacles, guess: vec![previous; 15] }
    }

    fn problem(agents: Vec<Agent>) -> Problem {
        Problem {
            dt: 0.1,
            steps: 15,
            bounds: bounds(),
            weights: Weights::default(),
            r_safe: 5.0,
            d_safe: 100.0,
            agents,
            others: vec![],
            arena: None,
            extension: Extension { samples: 0, stride: 1 },
        }
    }

    /// The Jacobians of the rollout agree with central differences.
    #[test]
    fn rollout_jacobians_match_finite_differences() {
        let start = pose(3.0, -2.0, 0.4);
        let u: Vec<Control> = (0..6).map(|k| Control { speed_mps: 20.0 + k as f64, turn_rate_radps: 0.1 * k as f64 - 0.2 }).collect();
        let r = roll_out(start, &u, 0.1, Extension { samples: 3, stride: 2 }, 0.03, Some(StopModel { v_min: 10.0, decel: 20.0, tail: 16.0 }));
        let h = 1e-6;
        for c in 0..12 {
            let mut up = u.clone();
            let mut dn = u.clone();
            if c % 2 == 0 {
                up[c / 2].speed_mps += h;
                dn[c / 2].speed_mps -= h;
            } else {
                up[c / 2].turn_rate_radps += h;
                dn[c / 2].turn_rate_radps -= h;
            }
            let ext = Extension { samples: 3, stride: 2 };
            let stop = Some(StopModel { v_min: 10.0, decel: 20.0, tail: 16.0 });
            let (pu, pd) = (roll_out(start, &up, 0.1, ext, 0.03, stop), roll_out(start, &dn, 0.1, ext, 0.03, stop));
            for s in 0..r.points.len() {
                let fd = (pu.points[s] - pd.points[s]) / (2.0 * h);
                assert!((fd - r.jac[s][c]).length() < 1e-5, "sample {s} c={c}: {fd} vs {}", r.jac[s][c]);
            }
        }
    }

    /// The rollout is eq. (3) step by step, as the engine integrates it.
    #[test]
    fn rollout_is_the_engines_unicycle() {
        let start = pose(0.0, 0.0, 1.0);
        let u = vec![Control { speed_mps: 30.0, turn_rate_radps: 0.5 }; 5];
        let r = roll_out(start, &u, 0.1, Extension { samples: 3, stride: 2 }, 0.03, Some(StopModel { v_min: 10.0, decel: 20.0, tail: 16.0 }));
        let mut p = start;
        for c in &u {
            p = crate::kinematics::unicycle_step(p, *c, 0.1);
        }
        assert!((r.poses[5].position - p.position).length() < 1e-12);
    }

    /// Free space: flies fast toward the target, meets every input constraint, converges.
    #[test]
    fn free_space_step_heads_for_the_target_within_the_limits() {
        let p = problem(vec![agent(1, pose(0.0, 0.0, 0.0), pose(120.0, 40.0, 0.3), vec![])]);
        let s = solve(&p, &SqpSettings { max_iterations: 30, ..SqpSettings::default() });
        assert_eq!(s.status, SqpStatus::Converged, "{s:?}");
        let b = bounds();
        let mut prev = p.agents[0].previous;
        for u in &s.controls[0] {
            assert!(u.speed_mps >= b.v_min - 1e-9 && u.speed_mps <= b.v_max + 1e-9);
            assert!(u.turn_rate_radps.abs() <= b.w_max + 1e-9);
            assert!((u.speed_mps - prev.speed_mps).abs() <= b.dv_max + 1e-9);
            assert!((u.turn_rate_radps - prev.turn_rate_radps).abs() <= b.dw_max + 1e-9);
            prev = *u;
        }
        let end = s.poses[0][15].position;
        assert!(end.y > 5.0, "turned toward the target: {end}");
        assert!(s.controls[0][14].speed_mps > 60.0, "accelerated: {:?}", s.controls[0]);
    }

    /// An obstacle on the way: the predicted horizon keeps r + r_safe from its centre.
    #[test]
    fn the_horizon_keeps_clear_of_a_known_obstacle() {
        let obstacle = Circle { center: DVec2::new(70.0, 2.0), radius: 20.0 };
        let p = problem(vec![agent(1, pose(0.0, 0.0, 0.0), pose(140.0, 0.0, 0.0), vec![obstacle])]);
        let s = solve(&p, &SqpSettings { max_iterations: 40, ..SqpSettings::default() });
        assert!(s.violation <= 1e-3, "{s:?}");
        for q in &s.poses[0] {
            assert!(q.position.distance(obstacle.center) >= 25.0 - 1e-3, "{q:?}");
        }
        assert!(matches!(s.status, SqpStatus::Converged | SqpStatus::IterationLimit));
    }

    /// `check`'s solver budget (`system::step_work`) counts `sqp.max_iterations` QPs a
    /// solve, each at most `QP_MAX_ITERATIONS` interior-point iterations or
    /// `dense_max_steps(n)` active-set steps (n: the inputs and the slacks, here at most 64),
    /// the active set's steps summed over the solve at most `qp_step_budget`:
    /// the solver's own counters never exceed any, on an easy, a crowded and an
    /// impossible problem, at every cap, with either method.
    #[test]
    fn a_solve_spends_no_more_iterations_than_the_work_estimate_counts() {
        let free = problem(vec![agent(1, pose(0.0, 0.0, 0.0), pose(120.0, 40.0, 0.3), vec![])]);
        let a = agent(1, pose(0.0, 0.0, 0.0), pose(300.0, 0.0, 0.0), vec![Circle { center: DVec2::new(150.0, 0.0), radius: 30.0 }]);
        let mut b = agent(2, pose(260.0, 5.0, std::f64::consts::PI), pose(-40.0, 5.0, std::f64::consts::PI), vec![]);
        b.previous.speed_mps = 60.0;
        let crowded = problem(vec![a, b]);
        let mut impossible = problem(vec![agent(1, pose(0.0, 0.0, 0.0), pose(120.0, 0.0, 0.0), vec![])]);
        impossible.others = vec![vec![DVec2::new(10.0, 0.0); 16]];
        for (p, method) in [&free, &crowded, &impossible].into_iter().flat_map(|p| [(p, QpMethod::ActiveSet), (p, QpMethod::InteriorPoint)]) {
            let per_qp = match method {
                QpMethod::InteriorPoint => crate::optim::qp::QP_MAX_ITERATIONS,
                _ => crate::optim::qp::dense_max_steps(2 * p.steps * p.agents.len() + 64),
            };
            for cap in [1, 2, 4, 9] {
                let s = solve(p, &SqpSettings { max_iterations: cap, method, ..SqpSettings::default() });
                assert!(s.iterations <= cap, "{} SQP iterations, cap {cap}", s.iterations);
                assert!(
                    s.qp_iterations <= s.iterations * per_qp,
                    "{} QP iterations over {} QPs",
                    s.qp_iterations,
                    s.iterations
                );
                assert!(s.qp_iterations >= s.iterations, "every QP counts an iteration: {s:?}");
                let settings = SqpSettings { max_iterations: cap, method, ..SqpSettings::default() };
                let backend = match method.resolve(p.steps, p.agents.len()) {
                    QpMethod::InteriorPoint => QpBackend::Clarabel,
                    _ => QpBackend::DenseActiveSet,
                };
                assert!(s.qp_iterations <= qp_step_budget(p, &settings, backend), "{s:?}");
            }
        }
    }

    /// Two UAVs head-on, solved together: they keep d_safe at every step.
    #[test]
    fn a_centralized_pair_keeps_d_safe() {
        let a = agent(1, pose(0.0, 0.0, 0.0), pose(300.0, 0.0, 0.0), vec![]);
        let mut b = agent(2, pose(260.0, 5.0, std::f64::consts::PI), pose(-40.0, 5.0, std::f64::consts::PI), vec![]);
        b.previous.speed_mps = 60.0;
        let p = problem(vec![a, b]);
        let s = solve(&p, &SqpSettings { max_iterations: 40, ..SqpSettings::default() });
        for n in 0..=15 {
            let d = s.poses[0][n].position.distance(s.poses[1][n].position);
            assert!(d >= 100.0 - 0.01, "step {n}: {d}");
        }
    }

    /// A step that cannot be met (starts inside d_safe of a fixed neighbour) is `Infeasible`,
    /// and the violation is what is left, not a solver failure.
    #[test]
    fn an_impossible_step_is_reported_infeasible() {
        let mut p = problem(vec![agent(1, pose(0.0, 0.0, 0.0), pose(120.0, 0.0, 0.0), vec![])]);
        p.others = vec![vec![DVec2::new(20.0, 0.0); 16]];
        let s = solve(&p, &SqpSettings::default());
        assert_eq!(s.status, SqpStatus::Infeasible);
        assert!(s.violation > 0.5);
    }

    /// Flying at v_max straight at a circle whose centre lies inside the terminal extension:
    /// the extension's samples past the centre must not pin the SQP (their own tangents push
    /// them on through while the samples before them are pushed back). It turns or brakes
    /// until the whole continuation is clear.
    #[test]
    fn a_continuation_through_an_obstacle_is_pulled_out_not_stalled() {
        let start = pose(0.0, 0.0, 0.0);
        let rock = Circle { center: DVec2::new(250.0, 0.0), radius: 40.0 };
        let mut a = agent(1, start, pose(600.0, 0.0, 0.0), vec![rock]);
        a.previous = Control { speed_mps: 80.0, turn_rate_radps: 0.0 };
        a.guess = vec![a.previous; 15];
        let mut p = problem(vec![a]);
        p.extension = Extension::default();
        let (_, before) = cost_and_violation(&p, &[p.agents[0].guess.clone()]);
        assert!(before > 30.0, "the guess flies through: {before}");
        let s = solve(&p, &SqpSettings { max_iterations: 60, tolerance: 1e-6, ..SqpSettings::default() });
        assert!(s.violation <= 0.5, "{:?} after {} iterations: violation {}", s.status, s.iterations, s.violation);
    }

    /// Issue 32's `mpc_swap` trap: at 80 m/s the extension's samples lie 40 m apart, and a
    /// continuation skimming an obstacle with every sample outside r + r_safe cut 4 m into
    /// it between two of them. With the chord term the samples' gaps see it.
    #[test]
    fn a_chord_between_two_samples_cannot_cut_into_an_obstacle() {
        let start = pose(0.0, 0.0, 0.0);
        let u = vec![Control { speed_mps: 80.0, turn_rate_radps: 0.0 }; 15];
        let r = roll_out(start, &u, 0.1, Extension::default(), 0.03, None);
        // The horizon ends at x = 120 and the extension's samples lie at x = 160, 200, 240,
        // 280. A circle with r + r_safe = 45 centred 44 m below x = 220: the chord from 200 to
        // 240 passes 1 m inside it, both its ends 48.3 m from the centre.
        let rho = 45.0;
        let centre = DVec2::new(220.0, -44.0);
        let samples: Vec<usize> = (0..r.points.len()).filter(|&s| r.points[s].distance(centre) < rho + 30.0).collect();
        assert!(samples.iter().all(|&s| r.points[s].distance(centre) > rho), "every sample is outside ρ by itself");
        let a = agent(1, start, pose(600.0, 0.0, 0.0), vec![Circle { center: centre, radius: rho - 5.0 }]);
        let mut p = problem(vec![a]);
        p.extension = Extension::default();
        let gaps = obstacle_gaps(&p, &p.agents[0], &r);
        let worst = gaps.iter().map(|g| g[0].1).fold(f64::INFINITY, f64::min);
        assert!(worst < -0.5, "the chord passing 44 m from the centre is seen: least gap {worst}");
    }

    /// The chord bound itself: two ends each with ‖q − c‖² − h² ≥ ρ² (2h their distance)
    /// keep every point between them at ρ or more from c.
    #[test]
    fn ends_that_meet_the_chord_bound_keep_the_chord_clear() {
        let rho = 45.0;
        let mut checked = 0;
        let grid: Vec<DVec2> = (-12..=12).flat_map(|i| (-12..=12).map(move |j| DVec2::new(f64::from(i) * 9.7, f64::from(j) * 10.3))).collect();
        for (k, &a) in grid.iter().enumerate() {
            for &b in grid.iter().skip(k + 1).step_by(7) {
                let h2 = a.distance_squared(b) / 4.0;
                if a.length_squared() - h2 < rho * rho || b.length_squared() - h2 < rho * rho {
                    continue;
                }
                checked += 1;
                for i in 0..=50 {
                    let point = a.lerp(b, f64::from(i) / 50.0);
                    assert!(point.length() >= rho - 1e-9, "{a} → {b} passes {} from the centre", point.length());
                }
            }
        }
        assert!(checked > 1_000, "only {checked} chords met the bound");
    }
}
