//! The MPC's SQP against an independent solver: the fixed problems of
//! `planners::mpc::crosscheck` (one UAV among ten obstacles; four UAVs crossing, centralized)
//! are exported as JSON and solved again by CasADi + IPOPT (`tools/mpc_ipopt_check.py`, in a
//! venv with `tools/requirements-mpc.txt`); the optimum costs must agree within 1 % and both
//! solutions must meet every constraint. The script also prints both solvers' times (not
//! asserted: speed lives in `benches/mpc_step.rs`).

mod common;

use std::path::Path;
use std::process::Command;

use sortie_systems::planners::mpc::crosscheck::{export, four_uav_problem, single_uav_problem};

#[test]
fn sqp_optima_match_ipopt_on_the_exported_problems() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = common::venv_python(root, "mpc-ipopt-venv", &root.join("tools/requirements-mpc.txt"));
    let problems = vec![export("single", &single_uav_problem(), 20), export("four", &four_uav_problem(), 5)];
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-mpc-ipopt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("problems.json");
    std::fs::write(&file, serde_json::to_vec_pretty(&problems).unwrap()).unwrap();
    let out = Command::new(&python)
        .arg(root.join("tools/mpc_ipopt_check.py"))
        .arg(&file)
        .args(["--repeats", "5"])
        .output()
        .expect("run the IPOPT cross-check");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the IPOPT cross-check failed:\n{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("single") || l.starts_with("four")).count(), 2, "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}
