//! Honest batch accounting (issue 31), through the binary, each case built at run time: a
//! batch under a lowered address-space limit (`ulimit -v`), environment failures that
//! `--resume` and `--repair` run again, `--retry-failed`, the exit code and count of a batch
//! whose results hold failed runs, and workers that die with a `kill -9`ed batch or stop
//! themselves past their time limit.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const SORTIE: &str = env!("CARGO_BIN_EXE_sortie");

fn sortie(args: &[&str]) -> Output {
    Command::new(SORTIE).args(args).output().expect("sortie runs")
}

/// `sortie args…` under `ulimit -v kib` (soft and hard), as a shell would start it.
fn sortie_under_ulimit_v(kib: u64, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\""))
        .arg(SORTIE)
        .args(args)
        .output()
        .expect("sh runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-hostile-batch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A work folder with demo.ron and an experiment of `text`.
fn experiment(name: &str, text: &str) -> (PathBuf, PathBuf) {
    let work = tmp(name);
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    let exp = work.join("exp.ron");
    std::fs::write(&exp, text).unwrap();
    (work, exp)
}

/// A scenario that runs far longer than any test waits: 300 UAVs over 10 000 ticks.
fn write_long_fleet(dir: &Path) {
    let uavs: Vec<String> = (0..300)
        .map(|i| {
            format!("(id: {i}, start: (x: 10, y: {y}), goal: (x: 99000, y: {y}), planner: Direct())", y = 10 + i * 30)
        })
        .collect();
    std::fs::write(
        dir.join("fleet.ron"),
        format!(
            "(name: \"fleet\", end: (max_ticks: 10000), world: (min: (0, 0), max: (100000, 10000), uav_collisions: false), uavs: [{}])",
            uavs.join(", ")
        ),
    )
    .unwrap();
}

fn lines(out: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    text.lines().map(|l| serde_json::from_str(l).expect("complete JSON lines")).collect()
}

fn write_lines(out: &Path, lines: &[serde_json::Value]) {
    let mut text = String::new();
    for l in lines {
        text.push_str(&l.to_string());
        text.push('\n');
    }
    std::fs::write(out.join("results.jsonl"), text).unwrap();
}

/// The result set without wall times (they differ between repeats of a run).
fn result_set(out: &Path) -> BTreeSet<String> {
    lines(out)
        .into_iter()
        .map(|mut v| {
            v["metrics"].as_object_mut().unwrap().retain(|k, _| !k.ends_with("_wall_s"));
            v.to_string()
        })
        .collect()
}

/// Turns the line of `seed` into a failure: `failure` is the field to write (`None`: a line
/// as builds before the field wrote it).
fn fail_line(out: &Path, seed: u64, failure: Option<&str>, error: &str) {
    let mut all = lines(out);
    let l = all.iter_mut().find(|l| l["seed"] == seed).expect("a line for the seed");
    l["status"] = "failed".into();
    l["error"] = error.into();
    l["metrics"] = serde_json::json!({ "success": 0.0 });
    l["report"] = serde_json::Value::Null;
    let obj = l.as_object_mut().unwrap();
    match failure {
        Some(f) => {
            obj.insert("failure".into(), f.into());
        }
        None => {
            obj.remove("failure");
        }
    }
    write_lines(out, &all);
}

/// Regression: under `ulimit -v 4000000` every run failed with "Operation not permitted"
/// (the 8192 MiB run limit is above what the shell allows), and `--resume` then called them
/// done. The run limit is capped at the process's own (said once), so the runs succeed; and
/// environment failures, of this build or as earlier builds wrote them, run again on
/// `--resume` and `--repair`.
#[test]
fn a_batch_under_ulimit_v_caps_the_run_limit_and_resume_retries_environment_failures() {
    let (work, exp) = experiment("ulimit", r#"(name: "capped", scenarios: ["demo.ron"], seeds: List([1, 2, 3]))"#);
    let out = work.join("out");
    let o = sortie_under_ulimit_v(4_000_000, &["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(
        err.matches("run memory limit lowered to 3906 MiB: the shell allows no more").count(),
        1,
        "said once: {err}"
    );
    assert!(lines(&out).iter().all(|l| l["status"] == "ok" && l.get("failure").is_none()));
    let whole = result_set(&out);

    // An environment failure of this build, and one as earlier builds wrote it (no field).
    fail_line(&out, 2, Some("environment"), "cannot start the run's process sortie: Operation not permitted");
    fail_line(&out, 3, None, "cannot start the run's process sortie: Operation not permitted (os error 1)");
    let o = sortie_under_ulimit_v(4_000_000, &["batch", s(&exp), "--out", s(&out), "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 already done, 2 run now"), "{:?}", o);
    assert!(stderr(&o).contains("running 2 run(s) again"), "{}", stderr(&o));
    assert_eq!(lines(&out).len(), 3, "each run keeps one line");
    assert_eq!(result_set(&out), whole);

    // --repair does not call them done either.
    fail_line(&out, 1, Some("environment"), "timed out after 3600 s (--run-timeout)");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--repair"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(lines(&out).len(), 3);
    assert_eq!(result_set(&out), whole);
}

/// A batch whose results still hold failed runs exits 1 and counts them by kind; resuming
/// does not hide them (nothing runs, the count stays) and runs the environment failure (a
/// timeout) again.
#[test]
fn a_batch_with_failed_runs_exits_1_and_counts_them_by_kind() {
    let (work, exp) = experiment(
        "count",
        r#"(name: "count", scenarios: ["demo.ron", "fleet.ron"], seeds: List([1]), variants: [(path: "uavs[0].radius", values: [1.0, -2.0])])"#,
    );
    write_long_fleet(&work);
    let out = work.join("out");
    let results = out.join("results.jsonl");
    let message = format!("3 of 4 runs failed (2 run failures, 1 environment failure); see {}", results.display());
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2", "--run-timeout", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&message), "{}", stderr(&o));
    let all = lines(&out);
    let kinds: Vec<(&str, &str)> =
        all.iter().map(|l| (l["status"].as_str().unwrap(), l["failure"].as_str().unwrap_or("-"))).collect();
    assert_eq!(kinds.iter().filter(|k| **k == ("failed", "run")).count(), 2, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == ("failed", "environment")).count(), 1, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == ("ok", "-")).count(), 1, "{kinds:?}");
    let report = sortie(&["report", s(&out)]);
    let report = String::from_utf8_lossy(&report.stdout);
    assert_eq!(report.matches("(environment failure) timed out after").count(), 1, "{report}");

    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--resume", "--run-timeout", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&message), "{}", stderr(&o));
    assert!(stderr(&o).contains("running 1 run(s) again"), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("3 already done, 1 run now"), "{:?}", o);
    assert_eq!(lines(&out).len(), 4);
    // Bad input keeps exit 2.
    let o = sortie(&["batch", s(&work.join("missing.ron")), "--out", s(&out), "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `--retry-failed` runs a run recorded as a run failure again; `--resume` leaves it.
#[test]
fn retry_failed_runs_a_failed_run_again() {
    let (work, exp) = experiment("retry", r#"(name: "retry", scenarios: ["demo.ron"], seeds: List([1, 2, 3]))"#);
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = result_set(&out);
    fail_line(&out, 2, Some("run"), "panic: injected by the test");

    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--resume"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 of 3 runs failed (1 run failure, 0 environment failures)"), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("3 already done, 0 run now"), "{:?}", o);

    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--retry-failed"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("2 already done, 1 run now"), "{:?}", o);
    assert_eq!(lines(&out).len(), 3, "the failed line was replaced, not repeated");
    assert_eq!(result_set(&out), whole);
}

/// The state letter of `/proc/<pid>/stat` (`None`: no such process).
fn proc_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    stat.rsplit_once(')').and_then(|(_, rest)| rest.trim_start().chars().next())
}

/// The pids whose parent is `parent` and whose command line holds `run-worker`.
fn workers_of(parent: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            ppid == Some(parent) && String::from_utf8_lossy(&cmdline).contains("run-worker")
        })
        .collect()
}

/// Regression: after `kill -9` of a batch started with `--run-timeout 5`, its worker was
/// still running 14 s later. The worker now dies with its parent (PR_SET_PDEATHSIG) and
/// carries its own CPU-time limit of the timeout plus a margin.
#[cfg(target_os = "linux")]
#[test]
fn a_killed_batch_takes_its_worker_with_it() {
    let (work, exp) = experiment("orphan", r#"(name: "orphan", scenarios: ["fleet.ron"], seeds: List([1, 2]))"#);
    write_long_fleet(&work);
    let out = work.join("out");
    let mut batch = Command::new(SORTIE)
        .args(["batch", s(&exp), "--out", s(&out), "--jobs", "1", "--run-timeout", "600"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let worker = loop {
        if let Some(&pid) = workers_of(batch.id()).first() {
            break pid;
        }
        assert!(batch.try_wait().unwrap().is_none(), "the batch ended before its worker was seen");
        assert!(Instant::now() < deadline, "no worker started");
        std::thread::sleep(Duration::from_millis(10));
    };
    // Its own time limit: 600 s + the 2 s margin of CPU time, then SIGXCPU.
    let limits = std::fs::read_to_string(format!("/proc/{worker}/limits")).unwrap();
    let cpu = limits.lines().find(|l| l.starts_with("Max cpu time")).unwrap();
    assert_eq!(cpu.split_whitespace().nth(3), Some("602"), "{cpu}");

    batch.kill().unwrap(); // SIGKILL
    batch.wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    // Gone, or a zombie waiting for a reaper: either way it runs no more.
    while !matches!(proc_state(worker), None | Some('Z' | 'X')) {
        assert!(Instant::now() < deadline, "the worker {worker} outlived its killed batch by 5 s");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A worker whose parent does not kill it stops itself at its timeout plus the margin: no
/// run outlives --run-timeout even when its batch is gone.
#[test]
fn a_worker_stops_itself_past_its_timeout() {
    let work = tmp("selftimer");
    write_long_fleet(&work);
    let text = std::fs::read_to_string(work.join("fleet.ron")).unwrap();
    let job = serde_json::json!({
        "experiment": "selftimer",
        "scenario_path": "fleet.ron",
        "scenario_name": "fleet",
        "variant": "base",
        "seed": 1,
        "source": { "Ok": ["fleet.ron", text] },
        "record_dir": null,
        "allow_large": false,
        "timeout_s": 1,
    });
    let started = Instant::now();
    let mut worker = Command::new(SORTIE)
        .arg("run-worker")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    worker.stdin.take().unwrap().write_all(job.to_string().as_bytes()).unwrap();
    let deadline = started + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = worker.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = worker.kill();
            panic!("the worker ran past 30 s with a 1 s timeout");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let o = worker.wait_with_output().unwrap();
    assert_eq!(status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("stopped itself"), "{}", stderr(&o));
    assert!(started.elapsed() >= Duration::from_secs(3), "not before the timeout and its margin");
}
