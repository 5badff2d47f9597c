//! Logs the MPC problems of real flights and writes some of them, with sortie's solutions and
//! solve times, as JSON for `tools/mpc_ipopt_check.py` (issue 32: the cross-check must cover
//! the problems actually flown, including those that hit the per-tick budget or are
//! infeasible, not only hand-made ones):
//!
//! ```sh
//! cargo run --release --example mpc_flight_problems -- target/mpc_flight_problems.json 12 \
//!     scenarios/paper000/mpc_cross.ron scenarios/paper000/mpc_swap.ron
//! target/mpc-ipopt-venv/bin/python tools/mpc_ipopt_check.py target/mpc_flight_problems.json
//! ```
//!
//! Per scenario (seed 1000, outside the shipped seeds), `count` problems: every solve that did
//! not converge in flight first (up to half), then problems spread evenly over the flight.
//! Each is re-solved to convergence (as IPOPT is run to convergence) and timed.

use sortie_systems::planners::mpc::crosscheck::export_flight;
use sortie_systems::planners::mpc::nmpc::SqpStatus;
use sortie_systems::planners::mpc::{LoggedProblem, MpcProblemLog};
use sortie_systems::{RunOptions, Simulation, Source};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "target/mpc_flight_problems.json".to_owned());
    let count: usize = args.next().map(|c| c.parse()).transpose()?.unwrap_or(8);
    let scenarios: Vec<String> = args.collect();
    let mut exported = Vec::new();
    for path in &scenarios {
        let logged = flight_problems(path)?;
        let name = std::path::Path::new(path).file_stem().and_then(|s| s.to_str()).unwrap_or("scenario");
        for p in pick(&logged, count) {
            let label = format!("{name}@{}/{}uav/{:?}", p.tick, p.problem.agents.len(), p.status);
            exported.push(export_flight(&label, &p.problem, 20));
        }
        println!("{path}: {} problems logged, {} exported", logged.len(), count.min(logged.len()));
    }
    std::fs::write(&out, serde_json::to_vec_pretty(&exported)?)?;
    println!("wrote {out}");
    Ok(())
}

fn flight_problems(path: &str) -> Result<Vec<LoggedProblem>, Box<dyn std::error::Error>> {
    let source = Source::from_file(std::path::Path::new(path))?;
    let opts = RunOptions { seed: Some(1000), threads: 1, record: false, replay_thread: false };
    let mut sim = Simulation::new(&source, &opts)?;
    sim.insert_observer(MpcProblemLog::default());
    sim.bake()?;
    while !sim.step()? {}
    Ok(sim.take_observer::<MpcProblemLog>().map(|l| l.problems).unwrap_or_default())
}

/// Up to half the budget from the solves that did not converge, the rest evenly spread.
fn pick(logged: &[LoggedProblem], count: usize) -> Vec<&LoggedProblem> {
    let mut chosen: Vec<&LoggedProblem> = Vec::new();
    let troubled: Vec<&LoggedProblem> = logged.iter().filter(|p| p.status != SqpStatus::Converged).collect();
    let stride = (troubled.len() / (count / 2).max(1)).max(1);
    chosen.extend(troubled.iter().step_by(stride).take(count / 2));
    let rest = count.saturating_sub(chosen.len());
    let stride = (logged.len() / rest.max(1)).max(1);
    chosen.extend(logged.iter().step_by(stride).filter(|p| p.status == SqpStatus::Converged).take(rest));
    chosen.sort_by_key(|p| p.tick);
    chosen
}
