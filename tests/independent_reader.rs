//! Every golden replay, and fresh ones, must pass the project's independent MCAP checker
//! (`tools/mcap_check.py`, built on the official Python `mcap` package, none of sortie's
//! code) with Foxglove's published schemas (`tools/foxglove-schemas/`): CRCs, lengths,
//! indexes, summary, every JSON message valid against its channel's schema, every protobuf
//! message decoding with the descriptors the file embeds (Foxglove's compared with the
//! published package), `/sortie/state` agreeing with `/tf`, and in fleet-layout replays the
//! `/fleet` point clouds agreeing with `/sortie/fleet`.
//!
//! The checker's venv is created under `target/mcap-check-venv` on first use, from
//! `tools/requirements.txt`, so `cargo test` needs no set-up beyond Python 3 with venv.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tools() -> PathBuf {
    root().join("tools")
}

/// The venv's python, created (once per process; tests run on parallel threads) with the
/// checker's pinned requirements.
fn checker_python() -> PathBuf {
    static PYTHON: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PYTHON.get_or_init(make_venv).clone()
}

fn make_venv() -> PathBuf {
    common::venv_python(&root(), "mcap-check-venv", &tools().join("requirements.txt"))
}

fn check(file: &Path) {
    if let Err(said) = checker_verdict(file) {
        panic!("{said}");
    }
}

/// The checker's verdict on `file`: `Err` with what it said when it rejects it.
fn checker_verdict(file: &Path) -> Result<(), String> {
    let out = Command::new(checker_python())
        .arg(tools().join("mcap_check.py"))
        .args(["--quiet", "--foxglove-schemas"])
        .arg(tools().join("foxglove-schemas"))
        .arg(file)
        .output()
        .expect("checker runs");
    if out.status.success() {
        return Ok(());
    }
    Err(format!(
        "mcap_check.py rejected {}:\n{}{}",
        file.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    ))
}

/// Writes `text` as `dir/name.ron`, runs it through the binary, returns the replay's path.
fn run_fresh(dir: &Path, name: &str, text: &str) -> PathBuf {
    let scenario = dir.join(format!("{name}.ron"));
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join(format!("{name}.mcap"));
    let status =
        Command::new(env!("CARGO_BIN_EXE_sortie")).arg("run").arg(&scenario).arg("--out").arg(&out).arg("-q").status();
    assert!(status.unwrap().success(), "sortie run {name}");
    out
}

#[test]
fn golden_and_fresh_replays_pass_the_independent_checker() {
    let mut goldens: Vec<PathBuf> = std::fs::read_dir(root().join("replays"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    goldens.sort();
    assert!(!goldens.is_empty(), "replays/ holds no golden replay");
    for g in &goldens {
        check(g);
    }

    // A fresh replay with every recording rate path exercised (k = 3, trails every 2).
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-indep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/demo.ron")).unwrap().replace(
        "end: (max_ticks: 1500),",
        "end: (max_ticks: 1500),\n    recording: (every_k_ticks: 3, trail_every: 2),",
    );
    let out = run_fresh(&dir, "demo_k3", &text);
    check(&out);

    // A radio link model other than Complete adds the /links channel.
    let v = std::fs::read_to_string(root().join("scenarios/paper004/v_formation.ron")).unwrap();
    let v = v.replacen("uavs: [", "radio: (link: Disc(range: 60)),\n    uavs: [", 1);
    let out = run_fresh(&dir, "v_disc", &v);
    let links = sortie_engine::replay::read::Replay::parse(&std::fs::read(&out).unwrap()).unwrap();
    assert!(links.messages.iter().any(|m| m.topic == "/links"), "a Disc link model records /links");
    check(&out);
}

/// The shipped scenarios: `scenarios/*.ron` and `scenarios/paper*/*.ron`, the rule of
/// `golden_scenarios()` in `tests/golden_replays.rs` (experiments and bench workloads are not
/// scenarios a user runs as they are).
fn shipped_scenarios() -> Vec<PathBuf> {
    let ron_files = |dir: &Path| -> Vec<PathBuf> {
        std::fs::read_dir(dir)
            .expect("scenario folder exists")
            .map(|e| e.expect("dir entry").path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "ron"))
            .collect()
    };
    let scenarios = root().join("scenarios");
    let mut v = ron_files(&scenarios);
    for entry in std::fs::read_dir(&scenarios).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() && path.file_name().is_some_and(|n| n.to_string_lossy().starts_with("paper")) {
            v.extend(ron_files(&path));
        }
    }
    v.sort();
    v
}

/// Two seeds other than `own`: 3 and 11, with 5 standing in for whichever of them is `own`.
fn other_seeds(own: u64) -> [u64; 2] {
    let mut seeds = [3, 11, 5].into_iter().filter(|&s| s != own);
    [seeds.next().unwrap(), seeds.next().unwrap()]
}

/// Runs `scenario --seed seed` through the binary into `out`. A run that ends in a fault is an
/// outcome, not an error: `sortie run` writes its replay (marked incomplete) and exits 1 with
/// "run stopped: …", so that replay is returned too (with `faulted`); any other exit, or an
/// exit 1 without a replay, is an error.
fn run_at_seed(scenario: &Path, seed: u64, out: &Path) -> Result<bool, String> {
    let what = format!("sortie run {} --seed {seed}", scenario.display());
    let run = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .arg("run")
        .arg(scenario)
        .arg("--seed")
        .arg(seed.to_string())
        .arg("--out")
        .arg(out)
        .arg("-q")
        .output()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    let stderr = String::from_utf8_lossy(&run.stderr);
    let faulted = match run.status.code() {
        Some(0) => false,
        Some(1) if stderr.contains("run stopped:") => true,
        _ => return Err(format!("{what}: exited with {}:\n{stderr}", run.status)),
    };
    if !out.is_file() {
        return Err(format!("{what}: exited with {} but wrote no replay:\n{stderr}", run.status));
    }
    Ok(faulted)
}

/// Every shipped scenario at two seeds other than its own (3 and 11; 5 for a scenario whose
/// own seed is one of them) must record a replay the independent checker accepts. The goldens
/// only cover each scenario's own seed, and a seed changes layouts and outcomes:
/// `scenarios/paper002/aswoa_six.ron --seed 3` once recorded `l_shortest: null` in
/// `/sortie/metrics` (no shortest path found), which the metrics schema rejects; that case is
/// in this set (and asserted to be). A run ending in a fault still writes its replay, which
/// must pass too; a run that writes none fails. The runs share two threads (the test machine
/// has two cores) to keep the debug build's wall time modest.
#[test]
fn every_shipped_scenario_at_other_seeds_passes_the_independent_checker() {
    let scenarios = shipped_scenarios();
    assert!(!scenarios.is_empty(), "scenarios/ holds no scenario");
    let mut jobs = Vec::new();
    for s in &scenarios {
        let own = sortie_systems::Source::from_file(s).unwrap_or_else(|e| panic!("{}", e.report())).scenario.seed;
        jobs.extend(other_seeds(own).map(|seed| (s.clone(), seed)));
    }
    let aswoa_six = root().join("scenarios/paper002/aswoa_six.ron");
    assert!(jobs.contains(&(aswoa_six, 3)), "aswoa_six at seed 3 (the l_shortest: null regression) is not run");

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-indep-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let faulted = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((scenario, seed)) = jobs.get(i) else { break };
                    let rel = scenario.strip_prefix(root()).unwrap_or(scenario).display().to_string();
                    let out = dir.join(format!("{}_seed{seed}.mcap", rel.trim_end_matches(".ron").replace('/', "_")));
                    let verdict = run_at_seed(scenario, *seed, &out).and_then(|f| {
                        if f {
                            faulted.lock().unwrap().push(format!("{rel} --seed {seed}"));
                        }
                        checker_verdict(&out)
                    });
                    if let Err(e) = verdict {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
    let mut faulted = faulted.into_inner().unwrap();
    faulted.sort();
    println!(
        "{} replays ({} scenarios x 2 seeds) checked; runs ending in a fault: {}",
        jobs.len(),
        scenarios.len(),
        if faulted.is_empty() { "none".to_owned() } else { faulted.join(", ") }
    );
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{} of {} runs failed:\n{}", failures.len(), jobs.len(), failures.join("\n"));
}

/// A checker that accepted anything would make the test above worthless: a replay with a
/// flipped byte inside a chunk must be rejected.
#[test]
fn the_checker_rejects_a_corrupted_replay() {
    let bytes = std::fs::read(root().join("replays/crash_wall.mcap")).unwrap();
    let mut bad = bytes.clone();
    let i = bad.len() / 3;
    bad[i] ^= 0x55;
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-indep-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("corrupt.mcap");
    std::fs::write(&file, bad).unwrap();
    let out = Command::new(checker_python())
        .arg(tools().join("mcap_check.py"))
        .args(["--quiet"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(!out.status.success(), "a corrupted replay passed the checker");
}

/// The protobuf checks must bite too: a replay whose `sortie.UavStates` descriptor swaps the
/// names of `x` and `y` still decodes, so only the checker's `/sortie/state`-against-`/tf`
/// comparison can catch it, and it must.
#[test]
fn the_checker_rejects_a_state_schema_that_mislabels_its_fields() {
    use prost::Message as _;
    use prost_types::FileDescriptorSet;

    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-indep-schema-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let demo = std::fs::read_to_string(root().join("scenarios/demo.ron")).unwrap();
    let bytes = std::fs::read(run_fresh(&dir, "demo", &demo)).unwrap();
    let mut set = FileDescriptorSet::decode(sortie_engine::replay::messages::uav_states_schema()).unwrap();
    let state = set.file[0].message_type.iter_mut().find(|m| m.name() == "UavState").unwrap();
    for f in &mut state.field {
        let swapped = match f.name() {
            "x" => "y",
            "y" => "x",
            _ => continue,
        };
        f.name = Some(swapped.to_owned());
        f.json_name = Some(swapped.to_owned());
    }
    let mislabelled = set.encode_to_vec();

    let rewritten = rewrite(
        &bytes,
        |schema| if schema.name == "sortie.UavStates" { mislabelled.clone() } else { schema.data.to_vec() },
        |_, data| data.to_vec(),
    );
    let said = refused_by_the_checker(&dir.join("mislabelled.mcap"), &rewritten, "a mislabelled state schema");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(said.contains("is not where /tf puts"), "rejected for the wrong reason:\n{said}");
}

/// The fleet layout's cross-check bites: a `/fleet` point cloud whose first point is moved
/// (still a valid message, CRCs recomputed) no longer shows the `/sortie/fleet` state.
#[test]
fn the_checker_rejects_a_fleet_view_that_is_not_the_fleet_state() {
    use prost::Message as _;

    let bytes = std::fs::read(root().join("replays/fleet_grid.mcap")).unwrap();
    let moved = rewrite(
        &bytes,
        |schema| schema.data.to_vec(),
        |topic, data| {
            if topic != "/fleet" {
                return data.to_vec();
            }
            let mut cloud = foxglove::messages::PointCloud::decode(data).unwrap();
            let mut points = cloud.data.to_vec();
            points[0] ^= 0x10; // x of the first point, a low mantissa bit
            cloud.data = points.into();
            cloud.encode_to_vec()
        },
    );
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-indep-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let said = refused_by_the_checker(&dir.join("moved.mcap"), &moved, "a moved fleet point");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(said.contains("point 0 is not UAV 0 of /sortie/fleet"), "rejected for the wrong reason:\n{said}");
}

/// Writes `bytes` to `file` and runs the checker on it, which must fail; returns what it said.
fn refused_by_the_checker(file: &Path, bytes: &[u8], what: &str) -> String {
    std::fs::write(file, bytes).unwrap();
    let out =
        Command::new(checker_python()).arg(tools().join("mcap_check.py")).arg("--quiet").arg(file).output().unwrap();
    assert!(!out.status.success(), "{what} passed the checker");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `bytes` re-written message by message with the mcap crate (a valid file: its own CRCs),
/// each schema's data replaced by `schema_data` and each message's by `data(topic, data)`.
fn rewrite(
    bytes: &[u8],
    schema_data: impl Fn(&mcap::Schema) -> Vec<u8>,
    data: impl Fn(&str, &[u8]) -> Vec<u8>,
) -> Vec<u8> {
    let mut out = mcap::WriteOptions::new().create(std::io::Cursor::new(Vec::new())).unwrap();
    let mut channels = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let id = *channels.entry(m.channel.topic.clone()).or_insert_with(|| {
            let schema = m.channel.schema.as_ref().unwrap();
            let schema_id = out.add_schema(&schema.name, &schema.encoding, &schema_data(schema)).unwrap();
            out.add_channel(schema_id, &m.channel.topic, &m.channel.message_encoding, &m.channel.metadata).unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        out.write_to_known_channel(&header, &data(&m.channel.topic, &m.data)).unwrap();
    }
    out.finish().unwrap();
    out.into_inner().into_inner()
}
