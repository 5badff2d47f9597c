//! Golden replays: every scenario in `scenarios/*.ron` is re-simulated and its replay
//! compared byte for byte with `replays/<name>.mcap`.
//!
//! On mismatch the test names the first diverging channel and tick. `SORTIE_BLESS=1 cargo
//! test --test golden_replays` rewrites the goldens, their summaries and the manifest; do it
//! only deliberately, with the reason in the commit message. A missing golden fails.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use sortie_engine::replay::read::{Replay, first_divergence, golden_summary, sha256_hex};
use sortie_systems::{RunOptions, Source, simulate};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `scenarios/*.ron` and `scenarios/paper*/*.ron` (experiments and bench workloads are not
/// goldens).
fn golden_scenarios() -> Vec<PathBuf> {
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

fn simulate_file(path: &Path) -> (String, Vec<u8>) {
    let src = Source::from_file(path).unwrap_or_else(|e| panic!("{}", e.report()));
    let r = simulate(&src, &RunOptions::default(), &mut |_, _| {}).expect("simulation runs");
    (src.scenario.name.clone(), r.replay.expect("recorded"))
}

#[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
struct Entry {
    scenario: String,
    bytes: usize,
    sha256: String,
    records_sha256: String,
}

#[test]
fn golden_replays_match() {
    let bless = std::env::var("SORTIE_BLESS").is_ok_and(|v| v == "1");
    let replays = root().join("replays");
    let manifest_path = replays.join("manifest.json");
    let manifest: BTreeMap<String, Entry> =
        std::fs::read(&manifest_path).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default();
    let mut fresh_manifest = BTreeMap::new();
    let mut failures = Vec::new();

    for scenario in golden_scenarios() {
        let (name, bytes) = simulate_file(&scenario);
        assert!(
            bytes.len() < 1024 * 1024,
            "{name}: a golden replay must stay under 1 MiB, this one is {} bytes",
            bytes.len()
        );
        let fresh = Replay::parse(&bytes).expect("fresh replay parses");
        let golden_path = replays.join(format!("{name}.mcap"));
        let entry = Entry {
            scenario: scenario.strip_prefix(root()).unwrap_or(&scenario).display().to_string(),
            bytes: bytes.len(),
            sha256: sha256_hex(&bytes),
            records_sha256: fresh.records_digest(),
        };
        if bless {
            std::fs::create_dir_all(&replays).unwrap();
            std::fs::write(&golden_path, &bytes).unwrap();
            std::fs::write(replays.join(format!("{name}.summary.txt")), golden_summary(&name, &bytes, &fresh)).unwrap();
            fresh_manifest.insert(name, entry);
            continue;
        }
        let Ok(golden) = std::fs::read(&golden_path) else {
            failures.push(format!("{name}: no golden replay at {} (bless with SORTIE_BLESS=1)", golden_path.display()));
            continue;
        };
        if manifest.get(&name) != Some(&entry) && golden == bytes {
            failures.push(format!("{name}: replay matches but replays/manifest.json is stale (re-bless)"));
        }
        if golden != bytes {
            let old = Replay::parse(&golden).expect("golden parses");
            let why = first_divergence(&old, &fresh, fresh.dt_ns().ok())
                .map_or("decoded records identical; only the file encoding differs".to_owned(), |d| d.to_string());
            failures.push(format!(
                "{name}: replay differs from the golden ({} vs {} bytes; records {} vs {}): {why}",
                golden.len(),
                bytes.len(),
                old.records_digest(),
                fresh.records_digest()
            ));
        }
    }
    if bless {
        let json = serde_json::to_string_pretty(&fresh_manifest).unwrap();
        std::fs::write(&manifest_path, json + "\n").unwrap();
        return;
    }
    assert!(failures.is_empty(), "golden replay mismatches:\n  {}", failures.join("\n  "));
}
