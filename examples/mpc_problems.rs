//! Writes the MPC cross-check problems (with sortie's solutions and solve times) as JSON, for
//! `tools/mpc_ipopt_check.py`:
//!
//! ```sh
//! cargo run --release --example mpc_problems -- target/mpc_problems.json
//! python3 -m venv target/mpc-ipopt-venv && target/mpc-ipopt-venv/bin/pip install -r tools/requirements-mpc.txt
//! target/mpc-ipopt-venv/bin/python tools/mpc_ipopt_check.py target/mpc_problems.json --repeats 50
//! ```

use sortie_systems::planners::mpc::crosscheck::{export, four_uav_problem, single_uav_problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "target/mpc_problems.json".to_owned());
    let problems = vec![export("single", &single_uav_problem(), 200), export("four", &four_uav_problem(), 50)];
    for p in &problems {
        println!(
            "{:<7} J = {:.6}  violation {:.1e} m  {} SQP iterations  median {:.3} ms  p95 {:.3} ms ({} solves)",
            p.name,
            p.sortie.cost,
            p.sortie.violation,
            p.sortie.iterations,
            p.sortie.solve_ms_median,
            p.sortie.solve_ms_p95,
            p.sortie.repeats
        );
    }
    std::fs::write(&path, serde_json::to_vec_pretty(&problems)?)?;
    println!("wrote {path}");
    Ok(())
}
