//! `sortie batch` and `sortie report` through the binary: results independent of --jobs,
//! shards that merge to the unsharded report, a SIGKILLed batch resumed to the same result
//! set, failures recorded while other runs are kept, recorded replays that verify.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sortie(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().expect("sortie runs")
}

fn tmp(name: &str) -> PathBuf {
    let d =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-batch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The result set without what legitimately differs between two runs of a run (wall times),
/// as sorted JSON lines.
fn result_set(dir: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    assert!(text.ends_with('\n'), "no torn last line");
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("every line is complete JSON");
            let m = v["metrics"].as_object_mut().unwrap();
            m.retain(|k, _| !k.ends_with("_wall_s"));
            v.to_string()
        })
        .collect()
}

fn line_count(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("results.jsonl")).map_or(0, |t| t.lines().count())
}

fn report(dirs: &[&Path]) -> String {
    let mut args = vec!["report"];
    args.extend(dirs.iter().map(|d| s(d)));
    let o = sortie(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

const SMOKE: &str = "scenarios/experiments/engine_smoke.ron";

#[test]
fn jobs_do_not_change_results_or_report() {
    let exp = root().join(SMOKE);
    let (a, b) = (tmp("jobs1"), tmp("jobs2"));
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        let o = sortie(&["batch", s(&exp), "--out", s(dir), "--jobs", jobs]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // 3 scenarios × 10 seeds × 2 variants.
    assert_eq!(line_count(&a), 60);
    assert_eq!(result_set(&a), result_set(&b));
    assert_eq!(report(&[&a]), report(&[&b]));
}

#[test]
fn two_shards_merge_to_the_unsharded_report() {
    let exp = root().join(SMOKE);
    let (all, s0, s1) = (tmp("all"), tmp("shard0"), tmp("shard1"));
    let o = sortie(&["batch", s(&exp), "--out", s(&all), "--jobs", "2"]);
    assert!(o.status.success());
    // Two separate processes, as two array tasks would be.
    let mut c0 = Command::new(env!("CARGO_BIN_EXE_sortie"));
    let mut c1 = Command::new(env!("CARGO_BIN_EXE_sortie"));
    let p0 = c0.args(["batch", s(&exp), "--out", s(&s0), "--jobs", "1", "--shard", "0/2"]).spawn().unwrap();
    let p1 = c1.args(["batch", s(&exp), "--out", s(&s1), "--jobs", "1", "--shard", "1/2"]).spawn().unwrap();
    assert!(p0.wait_with_output().unwrap().status.success());
    assert!(p1.wait_with_output().unwrap().status.success());
    let (r0, r1) = (result_set(&s0), result_set(&s1));
    assert_eq!(r0.len() + r1.len(), 60);
    assert!(r0.is_disjoint(&r1), "shards overlap");
    assert_eq!(r0.union(&r1).cloned().collect::<BTreeSet<_>>(), result_set(&all));
    assert_eq!(report(&[&s0, &s1]), report(&[&all]));
}

/// A scenario slow enough (a long flight) that a batch of it can be killed mid-way.
fn slow_experiment(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("long_flight.ron"),
        r#"(
    name: "long_flight",
    dt: 0.1,
    end: (max_ticks: 20000),
    world: (min: (0, 0), max: (30000, 400)),
    random_obstacles: (count: 6, radius: (10, 30), clearance: 60),
    uavs: [(id: 1, start: (x: 10, y: 200), goal: (x: 29990, y: 200), sensors: [RangeDisc(range: 80)], planner: Direct(cruise_speed: 20))],
)"#,
    )
    .unwrap();
    let exp = dir.join("slow.ron");
    std::fs::write(&exp, r#"(name: "slow", scenarios: ["long_flight.ron"], seeds: Range(start: 0, count: 24))"#)
        .unwrap();
    exp
}

#[test]
fn a_killed_batch_resumes_to_the_uninterrupted_result_set() {
    let work = tmp("kill");
    let exp = slow_experiment(&work);
    let (killed, whole) = (work.join("killed"), work.join("whole"));

    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["batch", s(&exp), "--out", s(&killed), "--jobs", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while line_count(&killed) < 6 {
        assert!(Instant::now() < deadline, "batch made no progress");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch finished before it could be killed; make the scenario slower"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = line_count(&killed);
    assert!(partial < 24, "killed halfway, not at the end ({partial} lines)");

    // Without --resume the folder is refused, not overwritten.
    let o = sortie(&["batch", s(&exp), "--out", s(&killed)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));

    let o = sortie(&["batch", s(&exp), "--out", s(&killed), "--jobs", "2", "--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = sortie(&["batch", s(&exp), "--out", s(&whole), "--jobs", "2"]);
    assert!(o.status.success());
    assert_eq!(line_count(&killed), 24, "no duplicated lines");
    assert_eq!(result_set(&killed), result_set(&whole));
}

#[test]
fn a_torn_last_line_is_cut_off_by_resume() {
    let work = tmp("torn");
    let exp = slow_experiment(&work);
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert!(o.status.success());
    let full = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    // Simulate a crash mid-write: drop the last two lines and leave half of one.
    let lines: Vec<&str> = full.lines().collect();
    let mut torn = lines[..lines.len() - 2].join("\n");
    torn.push('\n');
    torn.push_str(&lines[lines.len() - 2][..40]);
    std::fs::write(out.join("results.jsonl"), torn).unwrap();
    // The report ignores the torn line; resume removes it and re-runs both missing runs.
    assert!(report(&[&out]).contains("22 runs"));
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(line_count(&out), 24);
}

#[test]
fn failing_runs_are_recorded_and_the_batch_goes_on() {
    let work = tmp("fail");
    for f in ["demo.ron", "crash_wall.ron"] {
        std::fs::copy(root().join("scenarios").join(f), work.join(f)).unwrap();
    }
    let exp = work.join("exp.ron");
    std::fs::write(
        &exp,
        r#"(name: "badv", scenarios: ["*.ron"], seeds: List([1, 2]), variants: [(path: "uavs[0].radius", values: [1.0, -2.0])])"#,
    )
    .unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert_eq!(o.status.code(), Some(1), "a failed run makes the batch exit non-zero");
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 8, "every run has its line");
    let failed: Vec<_> = lines.iter().filter(|l| l["status"] == "failed").collect();
    assert_eq!(failed.len(), 4);
    assert!(failed.iter().all(|l| l["error"].as_str().unwrap().contains("uavs[0].radius: expected a number > 0")));
    assert!(failed.iter().all(|l| l["failure"] == "run"), "an invalid override is the run's failure");
    assert!(report(&[&out]).contains("## Failures"));
}

#[test]
fn bad_experiments_are_refused_with_the_place() {
    let work = tmp("badexp");
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    let cases = [
        (
            r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), variants: [(path: "uavs[*].planner.Nope.x", values: [1])])"#,
            "variants[0].path `uavs[*].planner.Nope.x` matches nothing in demo.ron",
        ),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]) )  junk"#, "exp.ron:1:"),
        (r#"(name: "x", scenarios: ["missing*.ron"], seeds: List([1]))"#, "matches no file"),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), metrics: ["speed_of_light"])"#, "metrics[0]"),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([]))"#, "seeds"),
    ];
    for (text, expect) in cases {
        std::fs::write(work.join("exp.ron"), text).unwrap();
        let out = work.join("out");
        let o = sortie(&["batch", s(&work.join("exp.ron")), "--out", s(&out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}\n{err}");
        assert!(err.contains(expect), "expected {expect:?} in {err}");
        assert!(!out.join("results.jsonl").exists(), "nothing written for a bad experiment");
    }
}

#[test]
fn recorded_replays_verify_and_plot() {
    let work = tmp("record");
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    let exp = work.join("exp.ron");
    std::fs::write(
        &exp,
        r#"(name: "rec", scenarios: ["demo.ron"], seeds: List([3]), variants: [(path: "uavs[0].planner.Direct.cruise_speed", values: [15.0])])"#,
    )
    .unwrap();
    let out = work.join("out");
    assert!(sortie(&["batch", s(&exp), "--out", s(&out), "--record"]).status.success());
    let replay = out.join("replays/demo__cruise_speed_15.0__seed3.mcap");
    let o = sortie(&["verify", s(&replay)]);
    assert!(
        o.status.success(),
        "a batch replay embeds its overridden scenario: {}",
        String::from_utf8_lossy(&o.stderr)
    );

    let svg = work.join("demo.svg");
    let o = sortie(&["plot", s(&replay), "--out", s(&svg), "--at", "0,200"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    // 1 circle obstacle, 3 other obstacle polygons, 3 trails, 3 planned paths, sensor footprints.
    assert!(text.matches("<polyline").count() >= 6, "trails and plans");
    assert!(text.matches("<polygon").count() >= 4, "bounds and obstacles");
    assert!(text.contains("demo — seed 3"));
}

/// A work folder with demo.ron and an experiment of `text`.
fn experiment(name: &str, text: &str) -> (PathBuf, PathBuf) {
    let work = tmp(name);
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    let exp = work.join("exp.ron");
    std::fs::write(&exp, text).unwrap();
    (work, exp)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Regression: a variant whose run would exhaust memory aborted the whole batch, and every
/// resume aborted again. The limits refuse it as that run's failure; the others complete.
#[test]
fn a_run_past_the_limits_is_a_failed_line_and_the_batch_finishes() {
    let paper = root().join("scenarios/paper000/table3.ron");
    let (work, exp) = experiment("oom", "");
    std::fs::copy(&paper, work.join("table3.ron")).unwrap();
    std::fs::write(
        &exp,
        r#"(name: "oom", scenarios: ["table3.ron"], seeds: List([1]), variants: [(path: "uavs[0].planner.PsoDubins.particles", values: [5, 1000000000, 6])])"#,
    )
    .unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    let failed: Vec<_> = lines.iter().filter(|l| l["status"] == "failed").collect();
    assert_eq!(failed.len(), 1);
    assert!(failed[0]["error"].as_str().unwrap().contains("PSO evaluations"), "{}", failed[0]["error"]);
    assert_eq!(failed[0]["failure"], "run");
}

/// Each run is its own process: one that overruns `--run-timeout` is killed and recorded
/// as a failed line saying so, and the batch still finishes (a run that dies of its memory
/// limit takes the same path: the parent records how its child ended).
#[test]
fn a_run_killed_for_its_time_is_recorded_and_the_batch_goes_on() {
    let uavs: Vec<String> = (0..300)
        .map(|i| {
            format!("(id: {i}, start: (x: 10, y: {y}), goal: (x: 99000, y: {y}), planner: Direct())", y = 10 + i * 30)
        })
        .collect();
    let (work, exp) = experiment("timeout", r#"(name: "slow", scenarios: ["fleet.ron"], seeds: List([1, 2]))"#);
    std::fs::write(
        work.join("fleet.ron"),
        format!(
            "(name: \"fleet\", end: (max_ticks: 10000), world: (min: (0, 0), max: (100000, 10000), uav_collisions: false), uavs: [{}])",
            uavs.join(", ")
        ),
    )
    .unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--run-timeout", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert_eq!(text.lines().count(), 2);
    for l in text.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["status"], "failed");
        assert!(v["error"].as_str().unwrap().contains("timed out after"), "{}", v["error"]);
        assert_eq!(v["failure"], "environment", "a timeout says nothing about the run");
    }
}

#[test]
fn a_second_writer_to_the_same_folder_is_refused() {
    let (work, exp) = experiment("lock", r#"(name: "lock", scenarios: ["demo.ron"], seeds: List([1]))"#);
    let out = work.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let held = std::fs::File::create(out.join(".lock")).unwrap();
    held.lock().unwrap();
    let o = sortie(&["batch", s(&exp), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another `sortie batch` is writing to"), "{}", stderr(&o));
    assert!(!out.join("results.jsonl").exists());
    drop(held);
    assert!(sortie(&["batch", s(&exp), "--out", s(&out)]).status.success(), "free once the lock is released");
}

#[test]
fn resuming_a_folder_with_another_experiment_is_refused_naming_both() {
    let (work, exp) = experiment("other", r#"(name: "first", scenarios: ["demo.ron"], seeds: List([1]))"#);
    let out = work.join("out");
    assert!(sortie(&["batch", s(&exp), "--out", s(&out)]).status.success());
    std::fs::write(&exp, r#"(name: "second", scenarios: ["demo.ron"], seeds: List([2]))"#).unwrap();
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--resume"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("experiment `first`") && err.contains("experiment `second`"), "{err}");
    assert_eq!(line_count(&out), 1, "nothing mixed in");
}

#[test]
fn experiments_whose_run_grid_is_unbounded_or_repeats_seeds_are_refused() {
    let axes: Vec<String> = (0..12)
        .map(|i| format!(r#"(path: "uavs[0].radius", name: Some("a{i}"), values: [1, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9])"#))
        .collect();
    let cases = [
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1, 1, 2]))"#.to_owned(), "seed 1 is listed twice"),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: Range(start: 0, count: 1000000000000000000))"#.to_owned(), "more than the limit of 1000000 runs"),
        (format!(r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), variants: [{}])"#, axes.join(", ")), "more than the limit of 1000000 runs"),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), metrics: ["pm.final_lenght"])"#.to_owned(), "did you mean `pm.final_length`"),
        (r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), reference: [(scenario: "demoo", metric: "path_length", value: 1)])"#.to_owned(), "unknown scenario `demoo`; did you mean `demo`"),
    ];
    for (text, want) in cases {
        let (work, exp) = experiment("grid", &text);
        let out = work.join("out");
        let o = sortie(&["batch", s(&exp), "--out", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{text}\n{}", stderr(&o));
        assert!(stderr(&o).contains(want), "expected {want:?} in {}", stderr(&o));
        let o = sortie(&["check", s(&exp)]);
        assert_eq!(o.status.code(), Some(2), "check refuses it too: {text}");
    }
}

#[test]
fn check_validates_an_experiment_and_prints_its_run_count() {
    let (_, exp) = experiment(
        "check",
        r#"(name: "counted", scenarios: ["demo.ron"], seeds: Range(start: 0, count: 3), variants: [(path: "uavs[0].radius", values: [1.0, 2.0])])"#,
    );
    let o = sortie(&["check", s(&exp)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("experiment counted, 6 runs"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn a_garbage_line_names_its_place_and_repair_keeps_every_good_line() {
    let (work, exp) = experiment("repair", r#"(name: "rep", scenarios: ["demo.ron"], seeds: List([1, 2, 3]))"#);
    let out = work.join("out");
    assert!(sortie(&["batch", s(&exp), "--out", s(&out)]).status.success());
    let path = out.join("results.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // A duplicated complete line, then garbage in the middle.
    std::fs::write(&path, format!("{}\n{}\n{}\n{}\n", lines[0], lines[0], lines[1], lines[2])).unwrap();
    let o = sortie(&["report", s(&out)]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("1 result line(s) repeat an earlier run"), "a duplicate is reported: {}", stderr(&o));
    std::fs::write(&path, format!("{}\n{}\nnot json\n{}\n{}\n", lines[0], lines[0], lines[1], lines[2])).unwrap();
    let o = sortie(&["report", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("results.jsonl:3: not a result line") && stderr(&o).contains("--repair"),
        "{}",
        stderr(&o)
    );
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--repair"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("dropped results.jsonl line 2: repeats run"), "{}", stderr(&o));
    assert!(stderr(&o).contains("dropped results.jsonl line 3: not a result line"), "{}", stderr(&o));
    assert_eq!(line_count(&out), 3, "every good line kept, nothing re-run twice");
    let mut again: Vec<String> = std::fs::read_to_string(&path).unwrap().lines().map(str::to_owned).collect();
    again.sort();
    let mut want: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    want.sort();
    assert_eq!(again, want);
}

/// A table laid out by two variant axes (numbers sort as numbers: 5 before 10) and paired
/// comparisons against a baseline on the same seeds, with CIs and a Wilcoxon p-value.
#[test]
fn reports_lay_out_paper_tables_and_pair_variants_with_a_baseline() {
    let (work, exp) = experiment(
        "tables",
        r#"(name: "laid", scenarios: ["demo.ron"], seeds: Range(start: 0, count: 6),
            variants: [(path: "uavs[0].planner.Direct.cruise_speed", name: Some("speed"), values: [20.0, 15.0, 25.0]),
                       (path: "uavs[*].radius", name: Some("r"), values: [1.0, 2.0])],
            metrics: ["path_length", "arrival_time_s"],
            tables: [(title: "Table X", metric: "arrival_time_s", rows: "speed", columns: "r")],
            compare: (baseline: "speed=20.0"))"#,
    );
    let out = work.join("out");
    assert!(sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]).status.success());
    let md = report(&[&out]);
    assert!(md.contains("## Table X — arrival_time_s (demo)"), "{md}");
    assert!(md.contains("| speed \\ r | 1.0 | 2.0 |"), "{md}");
    let (i15, i20, i25) = (md.find("| 15.0 |").unwrap(), md.find("| 20.0 |").unwrap(), md.find("| 25.0 |").unwrap());
    assert!(i15 < i20 && i20 < i25, "rows sort numerically");
    assert!(md.contains("## Paired against speed=20.0 (same seeds)"), "{md}");
    let paired: Vec<&str> =
        md.lines().filter(|l| l.contains("| speed=25.0,r=1.0 | speed=20.0,r=1.0 | arrival_time_s | 6 |")).collect();
    assert_eq!(paired.len(), 1, "{md}");
    assert!(
        paired[0].contains("0 / 0 / 6") || paired[0].contains("6 / 0 / 0"),
        "faster flight, every seed: {}",
        paired[0]
    );
    // The demo scenario draws nothing from its seed: every seed flies the same, so six pairs
    // of one sign are one comparison, not six trials. No test (a p of 2/64 would claim
    // evidence the seeds do not give); the exact Wilcoxon p is unit-tested in `stats`.
    assert!(paired[0].contains("| — | deterministic: one value on every seed each side, no test |"), "{}", paired[0]);
    // The experiment names axes and values that exist.
    std::fs::write(&exp, r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]), variants: [(path: "uavs[0].radius", name: Some("r"), values: [1.0])], compare: (baseline: "speed=20.0"))"#).unwrap();
    let o = sortie(&["check", s(&exp)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("compare.baseline: unknown axis `speed`"), "{}", stderr(&o));
}

/// Paper 003's Table II shape: one table with a row per scenario and a column per method,
/// the other axis pinned by `only`; an `only` naming no value of its axis is refused.
#[test]
fn a_table_can_run_down_the_scenarios_with_other_axes_pinned() {
    let (work, exp) = experiment(
        "scenario_rows",
        r#"(name: "rows", scenarios: ["demo.ron", "demo2.ron"], seeds: Range(start: 0, count: 2),
            variants: [(path: "uavs[0].planner.Direct.cruise_speed", name: Some("speed"), values: [20.0, 25.0]),
                       (path: "uavs[*].radius", name: Some("r"), values: [1.0, 2.0])],
            metrics: ["arrival_time_s"],
            tables: [(title: "Across", metric: "arrival_time_s", rows: "scenario", columns: "speed", only: ["r=2.0"])])"#,
    );
    let demo = std::fs::read_to_string(work.join("demo.ron")).unwrap();
    // Another scenario (a smaller circle), not a renamed copy: a copy is refused as one.
    let other = demo.replacen("name: \"demo\"", "name: \"demo2\"", 1).replacen("radius: 45", "radius: 40", 1);
    std::fs::write(work.join("demo2.ron"), other).unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = report(&[&out]);
    assert!(md.contains("## Across — arrival_time_s (all scenarios)"), "{md}");
    assert!(md.contains("| scenario \\ speed | 20.0 | 25.0 |"), "{md}");
    let (a, b) = (md.find("| demo |").expect("a row for demo"), md.find("| demo2 |").expect("a row for demo2"));
    assert!(a < b);
    std::fs::write(&exp, std::fs::read_to_string(&exp).unwrap().replace("only: [\"r=2.0\"]", "only: [\"r=3.0\"]"))
        .unwrap();
    let o = sortie(&["check", s(&exp)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("tables[0].only[0]: unknown value of r `3.0`"), "{}", stderr(&o));
}

/// A reference no run could reach is flagged (paper 000 reports 1237 m where the straight
/// line is 1272.8 m): here a path length far below the start-to-goal distance.
#[test]
fn a_reference_below_the_straight_line_is_flagged() {
    let (work, exp) = experiment(
        "unreachable",
        r#"(name: "u", scenarios: ["demo.ron"], seeds: List([1]), metrics: ["path_length"],
            reference: [(scenario: "demo", metric: "path_length", value: 100, source: "a paper")])"#,
    );
    let out = work.join("out");
    assert!(sortie(&["batch", s(&exp), "--out", s(&out)]).status.success());
    let md = report(&[&out]);
    assert!(md.contains("## References that no run can reach"), "{md}");
    assert!(md.contains("the paper's 100.000 is below the straight-line distance"), "{md}");
}

/// A fleet whose UAVs fly different planners is reported planner by planner, not averaged.
#[test]
fn a_mixed_fleet_is_reported_per_planner() {
    let (work, exp) = experiment(
        "mixed",
        r#"(name: "mixed", scenarios: ["mixed.ron"], seeds: List([1, 2]), metrics: ["path_length"])"#,
    );
    std::fs::write(
        work.join("mixed.ron"),
        r#"(name: "mixed", world: (min: (0, 0), max: (1000, 1000)),
            uavs: [(id: 1, start: (x: 50, y: 50), goal: (x: 900, y: 900), planner: Direct()),
                   (id: 2, start: (x: 50, y: 900), goal: (x: 900, y: 50, heading: -0.78), planner: PsoDubins())])"#,
    )
    .unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = report(&[&out]);
    assert!(md.contains("## By planner"), "{md}");
    assert!(md.contains("| mixed | base | direct | path_length | 2 |"), "{md}");
    assert!(md.contains("| mixed | base | pso_dubins | path_length | 2 |"), "{md}");
}

/// A laid-out table of a censored time to an event (woa's first find, censored at τ when no
/// UAV finds) gives the Kaplan–Meier median and the runs that saw the event, never a mean
/// over censored values: WOA from one start never finds within τ = 300 here.
#[test]
fn a_table_of_a_censored_metric_shows_medians_and_events_not_means() {
    let (work, exp) = experiment(
        "censored_table",
        r#"(name: "km", scenarios: ["aswoa.ron"], seeds: Range(start: 0, count: 4),
            variants: [(path: "uavs[*].planner.Woa.method", name: Some("method"), values: ["Aswoa", "Woa"])],
            metrics: ["pm.n_iteration"],
            tables: [(title: "First find", metric: "pm.n_iteration", rows: "scenario", columns: "method")])"#,
    );
    std::fs::copy(root().join("scenarios/paper002/aswoa.ron"), work.join("aswoa.ron")).unwrap();
    let out = work.join("out");
    let o = sortie(&["batch", s(&exp), "--out", s(&out), "--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = report(&[&out]);
    let at = md.find("## First find — pm.n_iteration (all scenarios)").expect("the table");
    assert!(md[at..].lines().nth(2).is_some_and(|l| l.contains("Kaplan–Meier median")), "{md}");
    let row = md[at..].lines().find(|l| l.starts_with("| paper002_aswoa |")).expect("a row");
    let cells: Vec<&str> = row.split(" | ").collect();
    assert!(cells[2].starts_with("> 300") && cells[2].contains("(0 of 4)"), "WOA never finds: {row}");
    assert!(cells[1].contains(" of 4)") && !row.contains('±'), "no mean over censored values: {row}");
}
