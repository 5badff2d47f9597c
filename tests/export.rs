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
    let o = sortie(&["batch".as_ref(), exp.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the r = -1 runs fail and are recorded: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = sortie(&["export".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let check =
        Command::new(venv_python()).arg(root().join("tools/check_export.py")).arg(&out).arg(&out).output().unwrap();
    let said = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{said}{}", String::from_utf8_lossy(&check.stderr));
    assert!(said.contains("8 runs, 8 UAV rows"), "4 good runs (demo: 3 UAVs, table3: 1) and 4 failed: {said}");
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
    let o = Command::new("python3").arg(&script).arg("-d").arg(&db).arg(out.join("ompl/demo.log")).output().unwrap();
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
