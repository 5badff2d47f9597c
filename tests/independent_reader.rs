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
    let out = Command::new(checker_python())
        .arg(tools().join("mcap_check.py"))
        .args(["--quiet", "--foxglove-schemas"])
        .arg(tools().join("foxglove-schemas"))
        .arg(file)
        .output()
        .expect("checker runs");
    assert!(
        out.status.success(),
        "mcap_check.py rejected {}:\n{}{}",
        file.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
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
