//! Issue 32's scaling experiment, the curve paper 000's argument for Hybrid rests on: one MPC
//! step of N = 4, 8, 16, 32 UAVs (`crosscheck::ring_problems`), solved Centralized (one
//! problem of N UAVs) and Hybrid (groups of 4), with the per-tick budget (4 SQP iterations)
//! and run to convergence. Hybrid is reported as the sum over its groups (one core) and as
//! the critical path (the slowest group: the groups solved in parallel). Median of `repeats`
//! solves each, on this machine, QP method `Auto`.
//!
//! ```sh
//! cargo run --release --example mpc_scaling -- 4,8,16,32 5
//! ```

use sortie_systems::planners::mpc::crosscheck::{converged_settings, ring_problems};
use sortie_systems::planners::mpc::nmpc::{Problem, QpMethod, SqpSettings, SqpStatus, solve};
use sortie_systems::wall_time::Stopwatch;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let sizes: Vec<usize> =
        args.next().unwrap_or_else(|| "4,8,16,32".to_owned()).split(',').map(str::parse).collect::<Result<_, _>>()?;
    let repeats: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(5);
    println!(
        "| UAVs | budget | Centralized ms (status) | Hybrid sum ms | Hybrid critical path ms | Hybrid / Centralized (sum, path) |"
    );
    println!("| ---: | --- | ---: | ---: | ---: | ---: |");
    for &n in &sizes {
        let (central, groups) = ring_problems(n, 4);
        let auto = |s: SqpSettings| SqpSettings { method: QpMethod::Auto, ..s };
        for (label, settings) in
            [("per tick (16 SQP)", auto(SqpSettings::default())), ("converged", auto(converged_settings()))]
        {
            let (c_ms, c_status) = timed(&central, &settings, repeats);
            let g: Vec<(f64, SqpStatus)> = groups.iter().map(|p| timed(p, &settings, repeats)).collect();
            let sum: f64 = g.iter().map(|x| x.0).sum();
            let path = g.iter().map(|x| x.0).fold(0.0, f64::max);
            println!(
                "| {n} | {label} | {c_ms:.2} ({c_status:?}) | {sum:.2} | {path:.2} | {:.2}, {:.2} |",
                sum / c_ms,
                path / c_ms
            );
        }
    }
    Ok(())
}

/// The median wall time of `repeats` solves, ms, and the status.
fn timed(p: &Problem, settings: &SqpSettings, repeats: usize) -> (f64, SqpStatus) {
    let mut times = Vec::with_capacity(repeats);
    let mut status = SqpStatus::SolverFailed;
    for _ in 0..repeats.max(1) {
        let watch = Stopwatch::start();
        status = solve(p, settings).status;
        times.push(watch.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], status)
}
