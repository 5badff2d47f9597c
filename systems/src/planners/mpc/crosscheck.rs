//! Fixed NMPC problems for checking the SQP against an independent solver (CasADi + IPOPT,
//! `tools/mpc_ipopt_check.py`) and for the `mpc_step` benchmark: one UAV among ten obstacles,
//! and four UAVs crossing among ten obstacles solved as one centralized problem. Each is
//! exported as JSON with sortie's solution, so the script solves the same data.

use glam::DVec2;
use serde::Serialize;
use sortie_engine::components::{Control, Pose};

use super::nmpc::{Agent, Extension, InputBounds, Problem, SqpSettings, Weights, cost_and_violation, solve};
use crate::perception::Circle;
use crate::wall_time::Stopwatch;

/// Paper 000 Table 6 at Δt = 0.1 s.
fn table6() -> InputBounds {
    InputBounds { v_min: 10.0, v_max: 80.0, w_max: 0.6, dv_max: 2.0, dw_max: 0.03 }
}

/// Ten circles around (cx, cy): on a ring of radius `ring` to `ring` + 90 m, radius 25–43 m,
/// placed by a fixed rule (no randomness), so some bind and some do not.
fn ten_circles(cx: f64, cy: f64, ring: f64) -> Vec<Circle> {
    (0..10)
        .map(|i| {
            let a = 0.7 + i as f64 * 0.63;
            let ring = ring + 10.0 * i as f64;
            Circle { center: DVec2::new(cx + ring * libm::cos(a), cy + ring * libm::sin(a)), radius: 25.0 + 2.0 * i as f64 }
        })
        .collect()
}

fn agent(id: u32, start: Pose, speed: f64, target: Pose, obstacles: Vec<Circle>, steps: usize) -> Agent {
    let previous = Control { speed_mps: speed, turn_rate_radps: 0.0 };
    Agent { id, start, previous, target, obstacles, guess: vec![previous; steps] }
}

fn pose(x: f64, y: f64, h: f64) -> Pose {
    Pose { position: DVec2::new(x, y), heading_rad: h }
}

/// One UAV, N_p = 15, ten obstacles (two of them beside the line to the target).
pub fn single_uav_problem() -> Problem {
    let mut obstacles = ten_circles(0.0, 0.0, 170.0);
    obstacles[0] = Circle { center: DVec2::new(160.0, 32.0), radius: 25.0 };
    obstacles[1] = Circle { center: DVec2::new(110.0, -45.0), radius: 25.0 };
    let a = agent(1, pose(0.0, 0.0, 0.0), 60.0, pose(200.0, 20.0, 0.1), obstacles, 15);
    problem(vec![a])
}

/// Four UAVs crossing at the centre, one centralized problem, N_p = 15, ten obstacles each.
pub fn four_uav_problem() -> Problem {
    let c = DVec2::new(500.0, 500.0);
    let agents = (0..4)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as f64 + std::f64::consts::FRAC_PI_4;
            let dir = DVec2::new(libm::cos(a), libm::sin(a));
            let start = c - dir * 280.0;
            let target = c + dir * 150.0;
            agent(i + 1, pose(start.x, start.y, a), 40.0, pose(target.x, target.y, a), ten_circles(c.x, c.y, 380.0), 15)
        })
        .collect();
    problem(agents)
}

/// The scaling experiment's fleet (issue 32): `n` UAVs evenly on a ring (radius 280 m, or
/// larger so that neighbours start 150 m apart), each flying at 40 m/s toward the centre and
/// on to the far side, among the ten circles of [`four_uav_problem`]. Returns the
/// centralized problem (all `n` in one group) and the hybrid split into groups of `group`
/// consecutive UAVs (the sectors K-means finds on a ring), each group keeping d_safe from
/// the others' predictions (their straight lines at the current speed, as the radio would
/// carry them).
pub fn ring_problems(n: usize, group: usize) -> (Problem, Vec<Problem>) {
    let c = DVec2::new(1000.0, 1000.0);
    let radius = (n as f64 * 150.0 / std::f64::consts::TAU).max(280.0);
    let steps = 15;
    let agents: Vec<Agent> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64 + std::f64::consts::FRAC_PI_4;
            let dir = DVec2::new(libm::cos(a), libm::sin(a));
            let start = c - dir * radius;
            let target = c + dir * 150.0;
            let heading = libm::atan2(dir.y, dir.x);
            agent(i as u32 + 1, pose(start.x, start.y, heading), 40.0, pose(target.x, target.y, heading), ten_circles(c.x, c.y, radius + 100.0), steps)
        })
        .collect();
    let straight = |a: &Agent| -> Vec<DVec2> {
        let dir = DVec2::new(libm::cos(a.start.heading_rad), libm::sin(a.start.heading_rad));
        (0..=steps).map(|k| a.start.position + dir * (a.previous.speed_mps * 0.1 * k as f64)).collect()
    };
    let groups = agents
        .chunks(group.max(1))
        .enumerate()
        .map(|(g, members)| {
            let mut p = problem(members.to_vec());
            p.others = agents.iter().enumerate().filter(|(i, _)| i / group.max(1) != g).map(|(_, a)| straight(a)).collect();
            p
        })
        .collect();
    (problem(agents), groups)
}

fn problem(agents: Vec<Agent>) -> Problem {
    Problem {
        dt: 0.1,
        steps: 15,
        bounds: table6(),
        weights: Weights::default(),
        r_safe: 5.0,
        d_safe: 100.0,
        agents,
        others: vec![],
        arena: None,
        extension: Extension::default(),
    }
}

/// The SQP settings of the cross-check: run to convergence, each QP by the active set (the
/// fast method; the interior point reaches the same optima:
/// `the_active_set_and_interior_point_methods_reach_the_same_optimum`).
pub fn converged_settings() -> SqpSettings {
    SqpSettings { max_iterations: 60, tolerance: 1e-6, method: super::nmpc::QpMethod::ActiveSet, ..SqpSettings::default() }
}

/// A problem and sortie's solution of it, as the script reads them.
#[derive(Debug, Serialize)]
pub struct ExportedProblem {
    pub name: String,
    pub dt: f64,
    pub steps: usize,
    pub bounds: InputBounds,
    pub weights: Weights,
    pub r_safe: f64,
    pub d_safe: f64,
    pub extension: Extension,
    /// Per agent: start [x, y, θ], previous [v, ω], target [x, y, θ], obstacles [[x, y, r]],
    /// the projected guess [[v, ω]].
    pub agents: Vec<ExportedAgent>,
    /// The predicted positions (k = 0..) of the UAVs outside the group, to keep d_safe from.
    pub others: Vec<Vec<[f64; 2]>>,
    /// The world rectangle [x_min, y_min, x_max, y_max] the horizon must stay inside.
    pub arena: Option<[f64; 4]>,
    /// Whether both solvers must reach a feasible optimum (the fixed problems); a problem
    /// logged in flight may be infeasible, and is then reported but not compared.
    pub must_converge: bool,
    pub sortie: SortieSolution,
}

#[derive(Debug, Serialize)]
pub struct ExportedAgent {
    pub start: [f64; 3],
    pub previous: [f64; 2],
    pub target: [f64; 3],
    pub obstacles: Vec<[f64; 3]>,
    pub guess: Vec<[f64; 2]>,
}

#[derive(Debug, Serialize)]
pub struct SortieSolution {
    pub status: String,
    pub cost: f64,
    pub violation: f64,
    pub iterations: u32,
    pub controls: Vec<Vec<[f64; 2]>>,
    /// Wall time of one solve over `repeats` repeats: median and 95th percentile, ms.
    pub solve_ms_median: f64,
    pub solve_ms_p95: f64,
    pub repeats: usize,
}

/// Solves `problem` `repeats` times (timing each) and exports it with the solution; both
/// solvers must converge on it.
pub fn export(name: &str, problem: &Problem, repeats: usize) -> ExportedProblem {
    export_with(name, problem, repeats, true)
}

/// [`export`] for a problem logged in flight, which may be infeasible.
pub fn export_flight(name: &str, problem: &Problem, repeats: usize) -> ExportedProblem {
    export_with(name, problem, repeats, false)
}

fn export_with(name: &str, problem: &Problem, repeats: usize, must_converge: bool) -> ExportedProblem {
    let settings = converged_settings();
    let mut times: Vec<f64> = Vec::with_capacity(repeats.max(1));
    let mut solution = solve(problem, &settings);
    for _ in 0..repeats.max(1) {
        let watch = Stopwatch::start();
        solution = solve(problem, &settings);
        times.push(watch.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let pick = |q: f64| times[((q * (times.len() - 1) as f64).round() as usize).min(times.len() - 1)];
    let (cost, violation) = cost_and_violation(problem, &solution.controls);
    let agents = problem
        .agents
        .iter()
        .map(|a| ExportedAgent {
            start: [a.start.position.x, a.start.position.y, a.start.heading_rad],
            previous: [a.previous.speed_mps, a.previous.turn_rate_radps],
            target: [a.target.position.x, a.target.position.y, a.target.heading_rad],
            obstacles: a.obstacles.iter().map(|c| [c.center.x, c.center.y, c.radius]).collect(),
            guess: a.guess.iter().map(|u| [u.speed_mps, u.turn_rate_radps]).collect(),
        })
        .collect();
    ExportedProblem {
        name: name.to_owned(),
        dt: problem.dt,
        steps: problem.steps,
        bounds: problem.bounds,
        weights: problem.weights,
        r_safe: problem.r_safe,
        d_safe: problem.d_safe,
        extension: problem.extension,
        agents,
        others: problem.others.iter().map(|t| t.iter().map(|q| [q.x, q.y]).collect()).collect(),
        arena: problem.arena.map(|(lo, hi)| [lo.x, lo.y, hi.x, hi.y]),
        must_converge,
        sortie: SortieSolution {
            status: format!("{:?}", solution.status),
            cost,
            violation,
            iterations: solution.iterations,
            controls: solution.controls.iter().map(|u| u.iter().map(|c| [c.speed_mps, c.turn_rate_radps]).collect()).collect(),
            solve_ms_median: pick(0.5),
            solve_ms_p95: pick(0.95),
            repeats: times.len(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planners::mpc::nmpc::SqpStatus;

    /// Both fixed problems solve to a feasible optimum (the cross-check compares optima, so
    /// they must exist): every constraint met to 1 mm.
    #[test]
    fn the_fixed_problems_solve_feasibly() {
        for (name, p) in [("single", single_uav_problem()), ("four", four_uav_problem())] {
            let s = solve(&p, &converged_settings());
            assert_eq!(s.status, SqpStatus::Converged, "{name}: {s:?}");
            assert!(s.violation < 1e-3, "{name}: violation {}", s.violation);
        }
    }

    /// The two QP methods reach the same optimum on both fixed problems: converged,
    /// feasible, equal cost within 1 %.
    #[test]
    fn the_active_set_and_interior_point_methods_reach_the_same_optimum() {
        use crate::planners::mpc::nmpc::QpMethod;
        for (name, p) in [("single", single_uav_problem()), ("four", four_uav_problem())] {
            let run = |method| solve(&p, &SqpSettings { method, ..converged_settings() });
            let (active, interior) = (run(QpMethod::ActiveSet), run(QpMethod::InteriorPoint));
            for s in [&active, &interior] {
                assert_eq!(s.status, SqpStatus::Converged, "{name}: {s:?}");
                assert!(s.violation < 1e-3, "{name}: violation {}", s.violation);
            }
            let (a, b) = (cost_and_violation(&p, &active.controls).0, cost_and_violation(&p, &interior.controls).0);
            assert!((a - b).abs() <= 0.01 * a.abs(), "{name}: active-set J {a}, interior-point J {b}");
        }
    }
}
