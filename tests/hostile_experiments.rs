//! Experiments written as a hostile (or careless) user would, through the binary: one scenario
//! under several names (pseudo-replication), a seed range that wraps past `u64::MAX`, runs that
//! the overrides make invalid, a glob that backtracking would take minutes on, a glob matching
//! more files than the limit. Each case is built at run time in a temp folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-hostile-exp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs sortie, killing it (and failing) if it is still running after `limit`.
fn sortie_within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sortie starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("try_wait").is_some() {
            return child.wait_with_output().expect("sortie output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("sortie {args:?} still running after {limit:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn sortie(args: &[&str]) -> Output {
    sortie_within(args, Duration::from_secs(60))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(o: &Output, want: &str, what: &str) {
    assert_eq!(o.status.code(), Some(2), "{what}: exit 2 expected\n{}", stderr(o));
    assert!(stderr(o).contains(want), "{what}: expected {want:?} in\n{}", stderr(o));
}

fn copy_scenario(name: &str, to: &Path) {
    std::fs::copy(root().join("scenarios").join(name), to).unwrap();
}

/// `random_field.ron`, `./random_field.ron` and `../scenarios/random_field.ron` are one file:
/// three groups of it would triple n and shrink the confidence interval on the same data.
#[test]
fn one_scenario_under_several_names_is_refused() {
    let work = tmp("dup");
    let dir = work.join("scenarios");
    std::fs::create_dir_all(&dir).unwrap();
    copy_scenario("random_field.ron", &dir.join("random_field.ron"));
    let exp = dir.join("exp.ron");
    std::fs::write(
        &exp,
        r#"(name: "dup", scenarios: ["random_field.ron", "../scenarios/random_field.ron"], seeds: Range(start: 0, count: 5))"#,
    )
    .unwrap();
    let want = "scenarios[0] (`random_field.ron`) and scenarios[1] (`../scenarios/random_field.ron`) are the same file";
    refused(&sortie(&["check", s(&exp)]), want, "check, two names");
    refused(&sortie(&["batch", s(&exp), "--out", s(&work.join("out"))]), want, "batch, two names");
    assert!(!work.join("out").join("results.jsonl").exists(), "nothing ran");

    std::fs::write(
        &exp,
        r#"(name: "dup", scenarios: ["random_field.ron", "demo.ron", "./random_field.ron"], seeds: List([1]))"#,
    )
    .unwrap();
    copy_scenario("demo.ron", &dir.join("demo.ron"));
    refused(
        &sortie(&["check", s(&exp)]),
        "scenarios[0] (`random_field.ron`) and scenarios[2] (`./random_field.ron`) are the same file",
        "check, ./",
    );

    // A glob that picks up a link to a file already listed.
    std::os::unix::fs::symlink(dir.join("demo.ron"), dir.join("link.ron")).unwrap();
    std::fs::write(&exp, r#"(name: "dup", scenarios: ["demo.ron", "l*.ron"], seeds: List([1]))"#).unwrap();
    refused(
        &sortie(&["check", s(&exp)]),
        "scenarios[0] (`demo.ron`) and scenarios[1] (`l*.ron` matching `link.ron`) are the same file",
        "check, a link",
    );
    std::fs::remove_file(dir.join("link.ron")).unwrap();

    // A copy is the same scenario too.
    copy_scenario("demo.ron", &dir.join("copy.ron"));
    std::fs::write(&exp, r#"(name: "dup", scenarios: ["demo.ron", "copy.ron"], seeds: List([1]))"#).unwrap();
    refused(
        &sortie(&["check", s(&exp)]),
        "scenarios[0] (`demo.ron`) and scenarios[1] (`copy.ron`) are two files with the same scenario",
        "check, a copy",
    );
    // Another comment, layout and name make no other scenario.
    let text = std::fs::read_to_string(dir.join("demo.ron")).unwrap();
    let edited = format!("// my copy\n{}", text.replacen("name: \"demo\"", "name:   \"demo-copy\"", 1));
    assert_ne!(edited, text);
    std::fs::write(dir.join("copy.ron"), edited).unwrap();
    refused(
        &sortie(&["check", s(&exp)]),
        "are two files with the same scenario, name and comments aside",
        "check, an edited copy",
    );

    // Distinct scenarios still pass.
    std::fs::remove_file(dir.join("copy.ron")).unwrap();
    std::fs::write(&exp, r#"(name: "ok", scenarios: ["demo.ron", "random_field.ron"], seeds: List([1]))"#).unwrap();
    let o = sortie(&["check", s(&exp)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("2 runs"), "{}", stdout(&o));
}

/// `Range(start: u64::MAX, count: 2)` would be seeds [u64::MAX, 0].
#[test]
fn a_seed_range_past_u64_max_is_refused() {
    let work = tmp("range");
    copy_scenario("demo.ron", &work.join("demo.ron"));
    let exp = work.join("exp.ron");
    std::fs::write(
        &exp,
        format!(r#"(name: "wrap", scenarios: ["demo.ron"], seeds: Range(start: {}, count: 2))"#, u64::MAX),
    )
    .unwrap();
    let o = sortie(&["check", s(&exp)]);
    refused(&o, "seeds.count: Range(start: 18446744073709551615, count: 2) goes past the largest seed", "check");
    assert!(stderr(&o).contains("wrap around to 0"), "{}", stderr(&o));
    refused(&sortie(&["batch", s(&exp), "--out", s(&work.join("out"))]), "seeds.count", "batch");

    // The last seed itself is fine.
    std::fs::write(
        &exp,
        format!(r#"(name: "last", scenarios: ["demo.ron"], seeds: Range(start: {}, count: 1))"#, u64::MAX),
    )
    .unwrap();
    let o = sortie(&["check", s(&exp)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `check` on an experiment whose overrides make runs invalid exits 2 unless asked to allow them.
#[test]
fn check_refuses_invalid_runs_unless_allowed() {
    let work = tmp("invalid");
    copy_scenario("demo.ron", &work.join("demo.ron"));
    let exp = work.join("exp.ron");
    std::fs::write(
        &exp,
        r#"(name: "badv", scenarios: ["demo.ron"], seeds: List([1, 2]), variants: [(path: "uavs[0].radius", values: [1.0, -2.0])])"#,
    )
    .unwrap();
    let o = sortie(&["check", s(&exp)]);
    refused(&o, "2 of 4 runs are invalid after overrides", "check");
    assert!(stderr(&o).contains("uavs[0].radius: expected a number > 0"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--allow-invalid-runs"), "{}", stderr(&o));

    let o = sortie(&["check", s(&exp), "--allow-invalid-runs"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("4 runs, 2 of them invalid after overrides"), "{}", stdout(&o));

    let o = sortie(&["check", "--help"]);
    assert!(stdout(&o).contains("--allow-invalid-runs"), "{}", stdout(&o));
}

/// A backtracking matcher takes 27 s on `*a*a*a*a*b` against one 200-character name, and far
/// longer with more stars; a linear matcher answers at once.
#[test]
fn a_pathological_glob_finishes_quickly() {
    let work = tmp("glob");
    std::fs::write(work.join(format!("{}.ron", "a".repeat(196))), "").unwrap();
    let exp = work.join("exp.ron");
    let pattern = format!("{}b", "*a".repeat(12));
    std::fs::write(&exp, format!(r#"(name: "g", scenarios: ["{pattern}"], seeds: List([1]))"#)).unwrap();
    let o = sortie_within(&["check", s(&exp)], Duration::from_secs(10));
    refused(&o, &format!("scenario `{pattern}` matches no file"), "check");

    // Globs still match as before.
    copy_scenario("demo.ron", &work.join("demo.ron"));
    std::fs::write(&exp, r#"(name: "g", scenarios: ["d?m*.ron"], seeds: List([1]))"#).unwrap();
    let o = sortie_within(&["check", s(&exp)], Duration::from_secs(10));
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A glob matching more scenario files than the limit is refused before any is read.
#[test]
fn a_glob_matching_too_many_files_is_refused() {
    let work = tmp("many");
    for i in 0..=sortie::experiment::MAX_SCENARIO_FILES {
        std::fs::write(work.join(format!("s{i:05}.ron")), "not read").unwrap();
    }
    let exp = work.join("exp.ron");
    std::fs::write(&exp, r#"(name: "many", scenarios: ["s*.ron"], seeds: List([1]))"#).unwrap();
    let o = sortie_within(&["check", s(&exp)], Duration::from_secs(10));
    refused(&o, &format!("scenarios[0]: `s*.ron` brings the scenario files past the limit of {}", 1000), "check");
}

/// An override value of `inf` (or `-inf`, `NaN`, nested in a struct value) is refused at
/// its place in the experiment, as not a finite number, before anything runs; before, it
/// reached the scenario as JSON's `null` and every run failed with "invalid type: null".
#[test]
fn a_non_finite_override_value_is_refused_where_it_is_written() {
    let work = tmp("inf");
    copy_scenario("demo.ron", &work.join("demo.ron"));
    let exp = work.join("exp.ron");
    for (values, want) in [
        ("[10.0, inf]", "variants[0].values[1]: expected a finite number, found inf"),
        ("[-inf]", "variants[0].values[0]: expected a finite number, found -inf"),
        ("[20.0, 30.0, NaN]", "variants[0].values[2]: expected a finite number, found NaN"),
    ] {
        let text = format!(
            r#"(name: "inf", scenarios: ["demo.ron"], seeds: List([1]), variants: [(path: "uavs[*].planner.Direct.cruise_speed", values: {values})])"#
        );
        std::fs::write(&exp, text).unwrap();
        refused(&sortie(&["check", s(&exp)]), want, values);
        refused(&sortie(&["batch", s(&exp), "--out", s(&work.join("out"))]), want, values);
        assert!(!work.join("out").join("results.jsonl").exists(), "nothing ran");
    }
    let nested = r#"(name: "inf", scenarios: ["demo.ron"], seeds: List([1]), variants: [(path: "uavs[*].limits", values: [(speed_min: 0.0, speed_max: inf, turn_rate_max: 1.0, accel_max: 1.0, turn_accel_max: 1.0)])])"#;
    std::fs::write(&exp, nested).unwrap();
    refused(&sortie(&["check", s(&exp)]), "variants[0].values[0]: expected a finite number, found inf", "nested");
}

/// `--jobs 0` is refused (it used to run everything on "0 jobs"), and `report --plots DIR`
/// cannot swallow a results folder: the figures' folder is given as `--plots=DIR`.
#[test]
fn zero_jobs_and_an_ambiguous_plots_folder_are_refused() {
    let work = tmp("jobs0");
    copy_scenario("demo.ron", &work.join("demo.ron"));
    let exp = work.join("exp.ron");
    std::fs::write(&exp, r#"(name: "j", scenarios: ["demo.ron"], seeds: List([1]))"#).unwrap();
    let o = sortie(&["batch", s(&exp), "--out", s(&work.join("out")), "--jobs", "0"]);
    refused(&o, "--jobs", "jobs 0");
    assert!(!work.join("out").exists(), "nothing ran");
    let o = sortie(&["batch", s(&exp), "--out", s(&work.join("out")), "--jobs", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sortie(&["report", "--plots", s(&work.join("out"))]);
    assert_eq!(o.status.code(), Some(0), "the folder after a bare --plots is the results folder: {}", stderr(&o));
    assert!(work.join("out").join("plots").is_dir(), "figures in the default <dir>/plots");
    // One folder under two spellings would count its runs twice.
    let again = format!("{}/", work.join("out").display());
    refused(&sortie(&["report", s(&work.join("out")), &again]), "are the same folder", "report, one folder twice");
    refused(&sortie(&["export", s(&work.join("out")), &again]), "are the same folder", "export, one folder twice");
    refused(&sortie(&["report", s(&work.join("nowhere"))]), "no such folder", "report, no folder");
    let figures = work.join("figs");
    let o = sortie(&["report", s(&work.join("out")), &format!("--plots={}", figures.display())]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        figures.join("success.svg").is_file() || std::fs::read_dir(&figures).unwrap().count() > 1,
        "figures written"
    );
}

/// An override of the wrong type fails its runs with the field's type in an author's words,
/// not serde's (`expected f64`).
#[test]
fn an_ill_typed_override_says_what_the_field_takes() {
    let work = tmp("ill-typed");
    copy_scenario("demo.ron", &work.join("demo.ron"));
    let exp = work.join("exp.ron");
    std::fs::write(
        &exp,
        r#"(name: "t", scenarios: ["demo.ron"], seeds: List([1]), variants: [(path: "uavs[*].planner.Direct.cruise_speed", values: ["fast"])])"#,
    )
    .unwrap();
    let o = sortie(&["check", s(&exp)]);
    assert_eq!(o.status.code(), Some(2));
    let all = format!("{}{}", stdout(&o), stderr(&o));
    assert!(all.contains("invalid type: string \"fast\", expected a number"), "{all}");
    assert!(!all.contains("expected f64"), "{all}");
}
