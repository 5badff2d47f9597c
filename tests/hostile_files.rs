//! Inputs that are not regular files, or lie about their size (issue 31): a FIFO, a link to
//! `/dev/zero`, a directory, a sparse file past the limit, junk in `results.jsonl`. Each is
//! built at run time and handed to the binary, which must exit 2 quickly, naming the path and
//! the reason. A child still running after the timeout is killed and the test fails.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(10);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh folder for one test.
fn work(name: &str) -> PathBuf {
    // Under cargo's per-target scratch folder, not /tmp: the folders of a failed or aborted
    // run stay where `cargo clean` removes them.
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-hostile-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().is_ok_and(|s| s.success());
    assert!(ok, "mkfifo {} failed", path.display());
}

fn link_to_dev_zero(path: &Path) {
    std::os::unix::fs::symlink("/dev/zero", path).unwrap();
}

fn sparse(path: &Path, len: u64) {
    std::fs::File::create(path).unwrap().set_len(len).unwrap();
}

/// Runs `sortie args` in `dir` with a time limit; returns (exit code, stderr).
fn sortie(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`sortie {}` still running after {TIMEOUT:?}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// `sortie args` exits 2 with every one of `expect` in its stderr.
fn refused(dir: &Path, args: &[&str], expect: &[&str]) {
    let (code, err) = sortie(dir, args);
    assert_eq!(code, Some(2), "`sortie {}`: exit {code:?}, stderr:\n{err}", args.join(" "));
    for e in expect {
        assert!(err.contains(e), "`sortie {}`: stderr lacks {e:?}:\n{err}", args.join(" "));
    }
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = work("fifo");
    mkfifo(&dir.join("x.ron"));
    for cmd in ["check", "run", "verify", "info", "batch"] {
        refused(&dir, &[cmd, "x.ron"], &["x.ron", "is a FIFO"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_link_to_dev_zero_is_refused_without_reading_it() {
    let dir = work("zero");
    link_to_dev_zero(&dir.join("x.ron"));
    for cmd in ["check", "run", "verify", "info", "batch"] {
        refused(&dir, &[cmd, "x.ron"], &["x.ron", "is a character device"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_named_like_a_file_is_refused() {
    let dir = work("dir");
    std::fs::create_dir(dir.join("x.ron")).unwrap();
    for cmd in ["check", "run", "verify", "info", "batch"] {
        refused(&dir, &[cmd, "x.ron"], &["x.ron", "is a directory"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sparse_file_past_the_limit_is_refused_naming_the_limit() {
    let dir = work("sparse");
    // Scenarios and experiments: 16 MiB; replays: 1 GiB.
    sparse(&dir.join("x.ron"), (16 << 20) + 1);
    for cmd in ["check", "run", "batch"] {
        refused(&dir, &[cmd, "x.ron"], &["x.ron", "16777216"]);
    }
    sparse(&dir.join("x.mcap"), (1 << 30) + 1);
    for cmd in ["verify", "info"] {
        refused(&dir, &[cmd, "x.mcap"], &["x.mcap", "1073741824-byte limit"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn report_refuses_a_results_file_that_is_not_a_regular_file() {
    let dir = work("report-kinds");
    for (name, make, reason) in [
        ("fifo", mkfifo as fn(&Path), "is a FIFO"),
        ("zero", link_to_dev_zero, "is a character device"),
        ("dir", |p: &Path| std::fs::create_dir(p).unwrap(), "is a directory"),
    ] {
        std::fs::create_dir(dir.join(name)).unwrap();
        make(&dir.join(name).join("results.jsonl"));
        refused(&dir, &["report", name], &[&format!("{name}/results.jsonl"), reason]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A result line as `sortie batch` writes it, from a one-run batch of the demo.
fn good_lines(dir: &Path) -> Vec<u8> {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/demo.ron");
    std::fs::copy(demo, dir.join("demo.ron")).unwrap();
    std::fs::write(dir.join("exp.ron"), r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]))"#).unwrap();
    let (code, err) = sortie(dir, &["batch", "exp.ron", "--out", "good", "--jobs", "1"]);
    assert_eq!(code, Some(0), "{err}");
    std::fs::read(dir.join("good/results.jsonl")).unwrap()
}

#[test]
fn junk_in_results_is_located_and_never_dropped_silently() {
    let dir = work("report-junk");
    let good = good_lines(&dir);
    let lines = good.iter().filter(|&&b| b == b'\n').count();
    let bad_line = (lines + 1).to_string();
    let cases: [(&str, Vec<u8>, &str); 3] = [
        ("utf8", b"{\"scenario\": \"\xff\"}\n".to_vec(), "not UTF-8"),
        ("nul", vec![0; 1 << 20], "NUL byte"),
        ("nulnl", [vec![0; 1 << 20], b"\n".to_vec()].concat(), "NUL byte"),
    ];
    for (name, tail, reason) in cases {
        std::fs::create_dir(dir.join(name)).unwrap();
        std::fs::write(dir.join(name).join("results.jsonl"), [good.clone(), tail].concat()).unwrap();
        let located = format!("{name}/results.jsonl:{bad_line}");
        refused(&dir, &["report", name], &[&located, reason]);
    }
    // Resuming into a folder whose results file is a FIFO or a link to /dev/zero.
    for (name, make, reason) in
        [("bfifo", mkfifo as fn(&Path), "is a FIFO"), ("bzero", link_to_dev_zero, "is a character device")]
    {
        std::fs::create_dir(dir.join(name)).unwrap();
        make(&dir.join(name).join("results.jsonl"));
        refused(&dir, &["batch", "exp.ron", "--out", name, "--resume"], &[&format!("{name}/results.jsonl"), reason]);
    }
    // `--repair` keeps the good lines and says what it dropped.
    std::fs::write(dir.join("good/results.jsonl"), [good.clone(), vec![0; 1000], b"\n".to_vec()].concat()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["batch", "exp.ron", "--out", "good", "--jobs", "1", "--resume", "--repair"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains(&format!("dropped results.jsonl line {bad_line}: 1000 NUL byte(s)")), "{err}");
    assert_eq!(std::fs::read(dir.join("good/results.jsonl")).unwrap(), good);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An output path that is an input (under its own name, another spelling or a hard link),
/// or two outputs that are one file, or a directory: refused before any work, exit 2, the
/// input byte for byte as it was. Before, `run demo.ron --out demo.ron` replaced the
/// scenario with its replay and exited 0.
#[test]
fn outputs_never_overwrite_an_input_or_each_other() {
    let dir = work("aliasing");
    let scenario = std::fs::read(root().join("scenarios/demo.ron")).unwrap();
    std::fs::write(dir.join("demo.ron"), &scenario).unwrap();
    std::fs::hard_link(dir.join("demo.ron"), dir.join("same.ron")).unwrap();
    std::fs::create_dir(dir.join("sub")).unwrap();
    for (args, want) in [
        (vec!["run", "demo.ron", "--out", "demo.ron"], "replay demo.ron is the input demo.ron"),
        (vec!["run", "demo.ron", "--out", "sub/../demo.ron"], "is the input demo.ron"),
        (vec!["run", "demo.ron", "--out", "same.ron"], "replay same.ron is the input demo.ron"),
        (vec!["run", "demo.ron", "--out", "r.mcap", "--metrics", "./r.mcap"], "replay and metrics are the same file"),
        (
            vec!["run", "demo.ron", "--out", "r.mcap", "--metrics", "sub"],
            "metrics sub exists and is not a regular file",
        ),
        (vec!["run", "demo.ron", "--out", "sub"], "replay sub exists and is not a regular file"),
    ] {
        refused(&dir, &args, &[want]);
        assert_eq!(std::fs::read(dir.join("demo.ron")).unwrap(), scenario, "{args:?}: the scenario is untouched");
        assert!(!dir.join("r.mcap").exists(), "{args:?}: nothing written");
    }
    let (code, err) = sortie(&dir, &["run", "demo.ron", "--out", "r.mcap"]);
    assert_eq!(code, Some(0), "{err}");
    let replay = std::fs::read(dir.join("r.mcap")).unwrap();
    refused(&dir, &["plot", "r.mcap", "--out", "r.mcap"], &["figure r.mcap is the input r.mcap"]);
    refused(&dir, &["plot", "r.mcap", "--out", "demo.ron"], &["figure demo.ron exists and is not a figure"]);
    refused(
        &dir,
        &["run", "demo.ron", "--out", "demo2.ron", "--metrics", "demo.ron"],
        &["metrics demo.ron is the input demo.ron"],
    );
    assert_eq!(std::fs::read(dir.join("r.mcap")).unwrap(), replay, "the replay is untouched");
    assert_eq!(std::fs::read(dir.join("demo.ron")).unwrap(), scenario);
    // Replacing its own kind is what a re-run does.
    let (code, err) = sortie(&dir, &["run", "demo.ron", "--out", "r.mcap"]);
    assert_eq!(code, Some(0), "a replay replaces a replay: {err}");
}

/// A scenario an experiment names that is a FIFO is refused as one (not as "matches no
/// file"), and so is a broken experiment by its own error, not a scenario's.
#[test]
fn an_experiment_is_judged_as_an_experiment() {
    let dir = work("experiment-kind");
    mkfifo(&dir.join("x.ron"));
    std::fs::write(dir.join("e.ron"), r#"(name: "e", scenarios: ["x.ron"], seeds: List([1]))"#).unwrap();
    refused(&dir, &["check", "e.ron"], &["x.ron", "is a FIFO"]);
    refused(&dir, &["batch", "e.ron", "--out", "out"], &["x.ron", "is a FIFO"]);
    std::fs::copy(root().join("scenarios/demo.ron"), dir.join("demo.ron")).unwrap();
    for (text, want) in [
        (r#"(name: "e", scenarios: ["demo.ron"], seeds: List([1]), metricz: [])"#, "metricz"),
        (r#"(name: "e", scenarios: ["demo.ron"], seeds: Rnge(start: 0, count: 2))"#, "Rnge"),
        (
            r#"(name: "e", scenarios: ["demo.ron"], seeds: Range(start: 18446744073709551616, count: 2))"#,
            "out of bounds",
        ),
        (r#"(name: "e", scenarios: ["demo.ron"], seeds: List([1])"#, "e.ron:1:"),
    ] {
        std::fs::write(dir.join("e.ron"), text).unwrap();
        let (code, err) = sortie(&dir, &["check", "e.ron"]);
        assert_eq!(code, Some(2), "{text}: {err}");
        assert!(err.contains(want), "{text}: expected {want:?} in\n{err}");
        assert!(!err.contains("in `Scenario`"), "{text}: judged as a scenario:\n{err}");
    }
}

/// `batch --out` naming an existing file is refused as not a folder (it said only "File
/// exists (os error 17)"), and the file is kept.
#[test]
fn a_batch_out_that_is_a_file_is_refused() {
    let dir = work("batch-out-file");
    std::fs::copy(root().join("scenarios/demo.ron"), dir.join("demo.ron")).unwrap();
    std::fs::write(dir.join("e.ron"), r#"(name: "e", scenarios: ["demo.ron"], seeds: List([1]))"#).unwrap();
    std::fs::write(dir.join("taken"), "mine").unwrap();
    refused(&dir, &["batch", "e.ron", "--out", "taken"], &["--out taken exists and is not a folder"]);
    assert_eq!(std::fs::read_to_string(dir.join("taken")).unwrap(), "mine");
}

/// Resuming a folder with a changed experiment under the same name says what changed.
#[test]
fn resuming_with_another_experiment_says_what_differs() {
    let dir = work("resume-differs");
    std::fs::copy(root().join("scenarios/demo.ron"), dir.join("demo.ron")).unwrap();
    std::fs::write(
        dir.join("e.ron"),
        "(\n    name: \"e\",\n    scenarios: [\"demo.ron\"],\n    seeds: List([1]),\n)\n",
    )
    .unwrap();
    let (code, err) = sortie(&dir, &["batch", "e.ron", "--out", "out", "--jobs", "1"]);
    assert_eq!(code, Some(0), "{err}");
    std::fs::write(
        dir.join("e.ron"),
        "(\n    name: \"e\",\n    scenarios: [\"demo.ron\"],\n    seeds: List([1, 2]),\n)\n",
    )
    .unwrap();
    refused(
        &dir,
        &["batch", "e.ron", "--out", "out", "--resume"],
        &["line 4 differs: `seeds: List([1]),` there, `seeds: List([1, 2]),` here"],
    );
}
