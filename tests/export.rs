//! `sortie export` through the binary, checked by pandas and sqlite3 (`tools/check_export.py`,
//! in a venv made under `target/` from `tools/requirements-export.txt`): every run once in
//! runs.csv, uavs.csv and the SQLite database, with the values of results.jsonl.

use std::path::PathBuf;
use std::process::Command;

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn venv_python() -> PathBuf {
    common::venv_python(&root(), "export-check-venv", &root().join("tools/requirements-export.txt"))
}

#[test]
fn csv_and_sqlite_exports_agree_with_the_results_file() {
    let work = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    for f in ["demo.ron", "paper000/table3.ron"] {
        std::fs::copy(root().join("scenarios").join(f), work.join(f.replace('/', "_"))).unwrap();
    }
    std::fs::write(
        work.join("exp.ron"),
        r#"(name: "exported", scenarios: ["demo.ron", "paper000_table3.ron"], seeds: List([1, 2]),
            variants: [(path: "uavs[*].radius", name: Some("r"), values: [1.0, -1.0])])"#,
    )
    .unwrap();
    let sortie = |args: &[&std::ffi::OsStr]| Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().unwrap();
    let (exp, out) = (work.join("exp.ron"), work.join("out"));
    let o =
        sortie(&["batch".as_ref(), exp.as_os_str(), "--out".as_ref(), out.as_os_str(), "--run-timeout=600".as_ref()]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the r = -1 runs fail and are recorded: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = sortie(&["export".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let check = Command::new(venv_python())
        .arg(root().join("tools/check_export.py"))
        .arg(&out)
        .arg(out.join("export"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{said}{}", String::from_utf8_lossy(&check.stderr));
    assert!(said.contains("8 runs, 8 UAV rows"), "4 good runs (demo: 3 UAVs, table3: 1) and 4 failed: {said}");
    let log = std::fs::read_to_string(out.join("export/ompl/demo.log")).unwrap();
    let started = log.lines().find_map(|l| l.strip_prefix("Starting at ")).expect("a Starting at line");
    assert!(!started.starts_with("1970") && started.len() == 19, "the batch's real start date: {started}");
    assert!(log.lines().any(|l| l == "600 seconds per run"), "each run's time limit (--run-timeout 600): {log}");
}

/// The OMPL round trip: sortie's benchmark logs through OMPL's own `ompl_benchmark_statistics`
/// (Debian's `ompl-demos`), whose database is what Planner Arena loads: every run is there,
/// under its variant as the planner, with its metrics. CI installs the package and sets
/// `SORTIE_REQUIRE_OMPL=1`; elsewhere a machine without it says so and checks nothing more.
#[test]
fn ompl_benchmark_statistics_reads_the_export_into_a_planner_arena_database() {
    let script = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths).map(|p| p.join("ompl_benchmark_statistics")).find(|p| p.exists())
    });
    let Some(script) = script else {
        assert!(
            std::env::var("SORTIE_REQUIRE_OMPL").as_deref() != Ok("1"),
            "SORTIE_REQUIRE_OMPL=1 but ompl_benchmark_statistics is not installed (apt-get install ompl-demos)"
        );
        eprintln!("ompl_benchmark_statistics not found (apt-get install ompl-demos): the OMPL round trip was not run");
        return;
    };
    let work = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-ompl-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    std::fs::write(
        work.join("exp.ron"),
        r#"(name: "arena", scenarios: ["demo.ron"], seeds: List([1, 2, 3]),
            variants: [(path: "uavs[0].planner.Direct.cruise_speed", name: Some("speed"), values: [15.0, 25.0])])"#,
    )
    .unwrap();
    let sortie = |args: &[&std::ffi::OsStr]| Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().unwrap();
    let (exp, out) = (work.join("exp.ron"), work.join("out"));
    assert!(sortie(&["batch".as_ref(), exp.as_os_str(), "--out".as_ref(), out.as_os_str()]).status.success());
    assert!(sortie(&["export".as_ref(), out.as_os_str()]).status.success());
    let db = work.join("arena.db");
    let o =
        Command::new("python3").arg(&script).arg("-d").arg(&db).arg(out.join("export/ompl/demo.log")).output().unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let query = |sql: &str| {
        let o = Command::new("python3")
            .arg("-c")
            .arg(format!("import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute({sql:?}).fetchone()[0])"))
            .arg(&db)
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).trim().to_owned()
    };
    assert_eq!(query("SELECT count(*) FROM runs"), "6", "every run");
    assert_eq!(query("SELECT count(*) FROM plannerConfigs"), "2", "every variant as a planner");
    assert_eq!(query("SELECT count(*) FROM runs WHERE solved = 1"), "6");
    let lines = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let mean: f64 = lines
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["metrics"]["path_length"].as_f64().unwrap())
        .sum::<f64>()
        / 6.0;
    let arena: f64 = query("SELECT avg(path_length) FROM runs").parse().unwrap();
    assert!((arena - mean).abs() < 1e-6 * mean, "path_length through OMPL: {arena} vs {mean}");
}

/// A batch folder under `CARGO_TARGET_TMPDIR` with one real run of `demo.ron` (seed 1); its
/// line is the template [`grow`] copies.
fn one_run(tag: &str) -> (PathBuf, PathBuf) {
    let work = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    std::fs::write(work.join("exp.ron"), r#"(name: "sets", scenarios: ["demo.ron"], seeds: List([1]))"#).unwrap();
    let out = work.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["batch".as_ref(), work.join("exp.ron").as_os_str(), "--out".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (work, out)
}

/// Rewrites `out/results.jsonl` as `runs` copies of its first line, seeds 1, 2, …, spread
/// over the scenario names given (each its own OMPL log).
fn grow(out: &std::path::Path, runs: u64, scenarios: &[&str]) {
    let path = out.join("results.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let template: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let mut s = String::new();
    for seed in 1..=runs {
        let mut line = template.clone();
        let name = scenarios[(seed as usize) % scenarios.len()];
        line["seed"] = seed.into();
        line["scenario"] = format!("{name}.ron").into();
        line["scenario_name"] = name.into();
        s.push_str(&serde_json::to_string(&line).unwrap());
        s.push('\n');
    }
    std::fs::write(&path, s).unwrap();
}

/// Every file under `dir`, by relative path, with its bytes.
fn snapshot(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                files.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

fn export(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sortie")).arg("export").arg(out).args(extra).output().unwrap()
}

/// Issue 31, outputs as a set: `kill -9` of an export after it wrote runs.csv (into its
/// temporary folder) leaves the earlier export whole, byte for byte; the next export removes
/// the killed one's folder and replaces the set, OMPL logs of scenarios gone included.
#[test]
fn a_killed_export_leaves_the_earlier_set_whole_and_the_next_removes_its_leftovers() {
    let (_work, out) = one_run("export-kill");
    grow(&out, 40, &["demo", "demo_b"]);
    let o = export(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let set = out.join("export");
    let old = snapshot(&set);
    let names: Vec<&str> = old.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [".sortie-set", "metrics.csv", "ompl/demo.log", "ompl/demo_b.log", "results.sqlite", "runs.csv", "uavs.csv"]
    );

    // Large enough that building the SQLite database takes a while after runs.csv is written.
    grow(&out, 20_000, &["demo"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .arg("export")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let tmp = out.join(format!(".sortie-tmp-export-{}", child.id()));
    let started = std::time::Instant::now();
    while !tmp.join("runs.csv").exists() {
        assert!(child.try_wait().unwrap().is_none(), "the export ended before it could be killed: grow the results");
        assert!(started.elapsed().as_secs() < 120, "no temporary folder after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(tmp.exists(), "the killed export's folder is left (to be removed by the next run)");
    assert!(old == snapshot(&set), "after the kill the destination holds the earlier set, whole");

    let o = export(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("removed"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!tmp.exists(), "the stale temporary folder is removed");
    let new = snapshot(&set);
    let names: Vec<&str> = new.keys().map(String::as_str).collect();
    assert_eq!(names, [".sortie-set", "metrics.csv", "ompl/demo.log", "results.sqlite", "runs.csv", "uavs.csv"]);
    let lines = |f: &str| new[f].iter().filter(|&&b| b == b'\n').count();
    assert_eq!(lines("runs.csv"), 20_001, "every run of the new results");
    assert_eq!(lines("uavs.csv"), 3 * 20_000 + 1, "demo has 3 UAVs");
    let leftovers: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".sortie-") || n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A new export replaces the old set entirely: no OMPL log of a scenario the results no
/// longer hold survives; a folder holding anything sortie did not write is refused, and the
/// file kept; so is a batch folder given as `--out`.
#[test]
fn an_export_replaces_the_earlier_set_entirely_and_never_a_users_folder() {
    let (_work, out) = one_run("export-set");
    grow(&out, 6, &["a", "b", "c"]);
    assert!(export(&out, &[]).status.success());
    let set = out.join("export");
    assert!(set.join("ompl/c.log").exists());
    grow(&out, 4, &["a"]);
    assert!(export(&out, &[]).status.success());
    let logs: Vec<String> = std::fs::read_dir(set.join("ompl"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(logs, ["a.log"], "the logs of b and c went with the old set");

    std::fs::write(set.join("notes.txt"), "mine").unwrap();
    let o = export(&out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("notes.txt"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(set.join("notes.txt")).unwrap(), "mine");
    assert!(set.join("runs.csv").exists(), "the refused export changed nothing");

    let o = export(&out, &["--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "the batch folder itself is no export set");
    assert!(String::from_utf8_lossy(&o.stderr).contains("results.jsonl"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("results.jsonl").exists());
}

/// `grid-maps` and `benchmark-functions` write report.md and results.csv as one set too: a
/// second run replaces the first whole, and a folder holding a user's file is refused.
#[test]
fn the_paper_tables_commands_write_their_files_as_one_set() {
    let work =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-tables-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let sortie = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().unwrap();
    let cases: [(&str, Vec<&str>); 2] = [
        ("grid", vec!["grid-maps", "--seeds", "1", "--size", "16", "--patches", "3", "--replans", "1"]),
        (
            "bench",
            vec![
                "benchmark-functions",
                "--iterations",
                "2",
                "--runs",
                "1",
                "--population",
                "4",
                "--dimensions",
                "2",
                "--functions",
                "f1",
                "--optimisers",
                "pso",
                "--jobs",
                "1",
            ],
        ),
    ];
    for (name, args) in cases {
        let out = work.join(name);
        let out_s = out.to_str().unwrap();
        for _ in 0..2 {
            let o = sortie(&[args.as_slice(), &["--out", out_s]].concat());
            assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        }
        let mut files: Vec<String> =
            std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        files.sort();
        assert_eq!(files, [".sortie-set", "report.md", "results.csv"], "{name}");
        let leftovers: Vec<_> = std::fs::read_dir(&work)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".sortie-tmp") || n.starts_with(".sortie-old"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let o = sortie(&[args.as_slice(), &["--out", out_s]].concat());
        assert_eq!(
            o.status.code(),
            Some(2),
            "{name}: a user's file is not replaced: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    }
}
