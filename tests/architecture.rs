//! The architecture invariants ARCHITECTURE.md states, checked against the source text (as
//! rust-analyzer's tidy tests do), so the document cannot drift from the code unnoticed.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, with its text, sorted by path.
fn sources(dir: &str) -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root().join(dir), &mut files);
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.strip_prefix(root()).unwrap().display().to_string(), text)
        })
        .collect()
}

/// Lines of code that mention `needle`, comments left out.
fn code_lines_with<'a>(text: &'a str, needle: &str) -> Vec<&'a str> {
    text.lines().filter(|l| !l.trim_start().starts_with("//") && l.contains(needle)).collect()
}

fn violations(dir: &str, needles: &[&str], allowed: impl Fn(&str) -> bool) -> Vec<String> {
    let mut out = Vec::new();
    for (path, text) in sources(dir) {
        if allowed(&path) {
            continue;
        }
        for needle in needles {
            for line in code_lines_with(&text, needle) {
                out.push(format!("{path}: {}", line.trim()));
            }
        }
    }
    out
}

#[test]
fn the_engine_reads_no_wall_clock_and_knows_no_planner_or_rapier() {
    let found =
        violations("engine/src", &["Instant", "SystemTime", "rapier", "sortie_systems", "planners::"], |_| false);
    assert!(found.is_empty(), "engine/src must not read the wall clock, use rapier or name a planner:\n{found:#?}");
}

#[test]
fn in_systems_only_wall_time_rs_reads_the_wall_clock() {
    let found = violations("systems/src", &["Instant", "SystemTime"], |p| p.ends_with("systems/src/wall_time.rs"));
    assert!(found.is_empty(), "read the wall clock through systems::wall_time:\n{found:#?}");
}

/// Planner cores and the shared algorithm layers are plain Rust: no bevy.
#[test]
fn planner_cores_and_shared_layers_import_no_bevy() {
    let shared = [
        "kinematics.rs",
        "space.rs",
        "wall_time.rs",
        "optim/",
        "grid/",
        "formation/",
        "perception.rs",
        "clustering.rs",
        "regions.rs",
        "risk.rs",
    ];
    let mut found = Vec::new();
    for (path, text) in sources("systems/src") {
        let rel = path.trim_start_matches("systems/src/");
        let in_planner = rel.starts_with("planners/") && rel.matches('/').count() >= 2;
        let is_wrapper = rel.ends_with("/system.rs") || rel.ends_with("/mod.rs") && in_planner;
        let pure = shared.iter().any(|s| rel.starts_with(s)) || (in_planner && !is_wrapper);
        if pure {
            found.extend(code_lines_with(&text, "bevy").iter().map(|l| format!("{path}: {}", l.trim())));
        }
    }
    assert!(found.is_empty(), "planner cores and shared layers must not import bevy:\n{found:#?}");
}

/// Layers: engine ← systems ← the sortie package; inside systems, the shared layers and
/// services never reach up into the planners or the run loop.
#[test]
fn no_import_from_a_lower_layer_to_a_higher_one() {
    let found = violations("systems/src", &["sortie::"], |_| false);
    assert!(found.is_empty(), "systems must not depend on the sortie package:\n{found:#?}");
    let lower = [
        "kinematics.rs",
        "space.rs",
        "optim/",
        "grid/",
        "formation/",
        "perception.rs",
        "clustering.rs",
        "regions.rs",
        "risk.rs",
        "comms.rs",
        "physics.rs",
        "sensing.rs",
    ];
    let mut up = Vec::new();
    for (path, text) in sources("systems/src") {
        let rel = path.trim_start_matches("systems/src/");
        if lower.iter().any(|l| rel.starts_with(l)) {
            for needle in ["crate::planners", "crate::sim"] {
                up.extend(code_lines_with(&text, needle).iter().map(|l| format!("{path}: {}", l.trim())));
            }
        }
    }
    assert!(up.is_empty(), "a shared layer imports a planner or the run loop:\n{up:#?}");
}

/// Only the sortie package writes files: `output.rs` (atomic replacement) and `batch.rs`
/// (the append-only results.jsonl and its folders). The engine and systems only read.
#[test]
fn only_output_rs_and_batch_rs_write_files() {
    let writes = ["fs::write", "File::create", "OpenOptions", "create_dir", "fs::rename", "remove_file"];
    let mut found = violations("engine/src", &writes, |_| false);
    found.extend(violations("systems/src", &writes, |_| false));
    found.extend(violations("src", &writes, |p| p.ends_with("src/output.rs") || p.ends_with("src/batch.rs")));
    assert!(found.is_empty(), "file writes outside src/output.rs and src/batch.rs:\n{found:#?}");
}

/// A fresh clone has nothing beside it: no code may point outside the repo.
#[test]
fn no_code_points_outside_the_repo() {
    let mut found = Vec::new();
    for dir in ["engine", "systems", "src", "tests", "benches", "examples", "tools", ".ci", "scenarios"] {
        let mut stack = vec![root().join(dir)];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_some_and(|e| e == "md" || e == "json" || e == "mcap") {
                    continue;
                }
                let Ok(text) = std::fs::read_to_string(&path) else { continue };
                for (n, line) in text.lines().enumerate() {
                    // The needles are split so that this file does not match itself.
                    if line.contains(concat!("../", "shared")) || line.contains(concat!("PITFALLS", ".md")) {
                        found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(found.is_empty(), "lines pointing outside the repo:\n{found:#?}");
}

/// Adding a planner touches its folder and one line: every folder under `planners/` is named
/// once in the registry list, and nothing outside the planners names a planner module.
#[test]
fn every_planner_folder_is_one_line_of_the_registry() {
    let registry = std::fs::read_to_string(root().join("systems/src/planners/mod.rs")).unwrap();
    let list = registry.split("\nplanners! {").nth(1).expect("the planners! {…} list");
    let mut folders: Vec<String> = std::fs::read_dir(root().join("systems/src/planners"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    folders.sort();
    for folder in &folders {
        let lines = list.lines().filter(|l| l.contains(&format!("=> {folder}::"))).count();
        assert_eq!(lines, 1, "planner folder {folder} must be one line of the planners! list");
    }
    // The run loop, the CLI and the shared layers name no planner.
    let names: Vec<String> = folders.iter().filter(|f| *f != "direct").map(|f| format!("planners::{f}")).collect();
    let needles: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut found = violations("systems/src", &needles, |p| p.contains("systems/src/planners/"));
    found.extend(violations("src", &needles, |p| p.ends_with("src/main.rs")));
    assert!(found.is_empty(), "code outside the planners names a planner:\n{found:#?}");
}
