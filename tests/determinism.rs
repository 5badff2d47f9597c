//! Determinism contract, end to end through the `sortie` binary: the same scenario and seed
//! give the same bytes on 1, 2 and 4 executor threads and on repeated runs; a different seed
//! changes the bytes where randomness is used. (Debug vs release: the golden replays are
//! blessed by this debug test build and `.ci/run` verifies them with the release binary.)

use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

fn sortie() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sortie"))
}

fn run_to(scenario: &str, out: &Path, extra: &[&str]) -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let status = sortie()
        .arg("run")
        .arg(root.join(scenario))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .status()
        .expect("sortie runs");
    assert!(status.success(), "sortie run {scenario} {extra:?} failed: {status}");
    let bytes = std::fs::read(out).expect("replay written");
    format!("{:x}", Sha256::digest(&bytes))
}

fn tmp(name: &str) -> PathBuf {
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn thread_count_does_not_change_the_bytes() {
    let one = run_to("scenarios/demo.ron", &tmp("t1.mcap"), &["--threads", "1"]);
    let two = run_to("scenarios/demo.ron", &tmp("t2.mcap"), &["--threads", "2"]);
    let four = run_to("scenarios/demo.ron", &tmp("t4.mcap"), &["--threads", "4"]);
    assert_eq!(one, two, "1 vs 2 threads: a mismatch means some system's result depends on scheduling");
    assert_eq!(one, four, "1 vs 4 threads");
}

#[test]
fn same_seed_same_bytes_different_seed_different_bytes() {
    let a = run_to("scenarios/random_field.ron", &tmp("s5a.mcap"), &["--seed", "5"]);
    let b = run_to("scenarios/random_field.ron", &tmp("s5b.mcap"), &["--seed", "5", "--threads", "2"]);
    let c = run_to("scenarios/random_field.ron", &tmp("s6.mcap"), &["--seed", "6"]);
    assert_eq!(a, b, "same seed twice (and on 2 threads) must give the same bytes");
    assert_ne!(a, c, "random_field places obstacles from the seed, so seeds 5 and 6 must differ");
}

#[test]
fn verify_accepts_a_fresh_replay() {
    let out = tmp("fresh.mcap");
    run_to("scenarios/crash_wall.ron", &out, &[]);
    let o = sortie().arg("verify").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("re-simulates byte for byte"));
}

#[test]
fn a_fleet_layout_replay_is_the_same_on_any_thread_count_and_verifies() {
    let one = tmp("fleet1.mcap");
    let a = run_to("scenarios/fleet_grid.ron", &one, &["--threads", "1"]);
    let b = run_to("scenarios/fleet_grid.ron", &tmp("fleet2.mcap"), &["--threads", "2"]);
    assert_eq!(a, b, "fleet layout, 1 vs 2 threads");
    let o = sortie().arg("verify").arg(&one).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
