//! `--set path=value` on `run`, `check` and `batch` (issue 36, part 2): the override reaches
//! the run and its replay (which then verifies on its own), a typo is refused with the
//! nearest field names and nothing written, and a batch folder resumed with other sets is
//! refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sortie(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sortie")).current_dir(root()).args(args).output().expect("sortie runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-set-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn metrics(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn a_set_reaches_the_run_and_its_replay_verifies_alone() {
    let dir = tmp("run");
    let (plain, fast) = (dir.join("plain.mcap"), dir.join("fast.mcap"));
    let (plain_m, fast_m) = (dir.join("plain.json"), dir.join("fast.json"));
    let demo = "scenarios/demo.ron";
    let o = sortie(&[
        "run",
        demo,
        "--seed",
        "1",
        "-q",
        "--out",
        plain.to_str().unwrap(),
        "--metrics",
        plain_m.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let set = "uavs[*].planner.Direct.cruise_speed=30";
    let o = sortie(&[
        "run",
        demo,
        "--seed",
        "1",
        "-q",
        "--set",
        set,
        "--out",
        fast.to_str().unwrap(),
        "--metrics",
        fast_m.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (metrics(&plain_m), metrics(&fast_m));
    assert_ne!(a["sim_time_s"], b["sim_time_s"], "a faster cruise changes when the run ends");
    assert_ne!(std::fs::read(&plain).unwrap(), std::fs::read(&fast).unwrap());
    let o = sortie(&["verify", fast.to_str().unwrap()]);
    assert!(o.status.success(), "the replay carries the overridden scenario: {}", text(&o));
    let embedded = String::from_utf8_lossy(&std::fs::read(&fast).unwrap()).into_owned();
    assert!(embedded.contains("cruise_speed: 30"), "the replay's scenario attachment holds the set value");
}

#[test]
fn a_mistyped_path_is_refused_with_a_suggestion_and_nothing_written() {
    let dir = tmp("typo");
    let out = dir.join("x.mcap");
    let o = sortie(&[
        "run",
        "scenarios/demo.ron",
        "--set",
        "uavs[*].planner.Direct.cruise_sped=30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("cruise_sped") && t.contains("did you mean `cruise_speed`"), "{t}");
    assert!(!out.exists(), "nothing written");
    for (arg, expect) in [
        ("uavs[*].planner.Direct.cruise_speed=fast", "expected a number"),
        ("uavs[*].planner.Direct.cruise_speed=-5", "uavs[0].planner.Direct.cruise_speed"),
        ("uavs[*].planner.Direct.cruise_speed=inf", "not a finite number"),
        ("cruise_speed", "not path=value"),
        ("uavs[x].planner=1", "neither an index nor `*`"),
    ] {
        let o = sortie(&["check", "scenarios/demo.ron", "--set", arg]);
        assert_eq!(o.status.code(), Some(2), "{arg}: {}", text(&o));
        assert!(text(&o).contains(expect), "{arg}: expected `{expect}` in\n{}", text(&o));
    }
    let o = sortie(&[
        "check",
        "scenarios/demo.ron",
        "--set",
        "end.max_ticks=200",
        "--set",
        "uavs[0].planner.Direct.cruise_speed=25",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_batch_applies_sets_to_every_run_and_refuses_to_mix_results() {
    let dir = tmp("batch");
    let out = dir.join("out");
    let exp = "scenarios/experiments/engine_smoke.ron";
    let base = ["batch", exp, "--out", out.to_str().unwrap(), "--jobs", "1"];
    let o = sortie(&[&base[..], &["--set", "end.max_ticks=50"]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert!(!results.is_empty());
    for line in results.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert!(
            v["metrics"]["sim_time_s"].as_f64().unwrap() <= 50.0 * 0.1 + 1e-9,
            "every run capped at 50 ticks: {line}"
        );
    }
    let o = sortie(&[&base[..], &["--resume", "--set", "end.max_ticks=50"]].concat());
    assert!(o.status.success(), "the same sets resume: {}", text(&o));
    let kept = std::fs::read_to_string(out.join("experiment.ron")).unwrap();
    assert!(kept.contains("--set 'end.max_ticks=50'"), "the sets are kept beside the results");
    let o = sortie(&[&base[..], &["--resume", "--set", "end.max_ticks=60"]].concat());
    assert_eq!(o.status.code(), Some(2), "other sets, same folder: {}", text(&o));
    assert!(text(&o).contains("would mix"), "{}", text(&o));
}
