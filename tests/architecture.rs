//! The architecture invariants ARCHITECTURE.md states, checked against the source text (as
//! rust-analyzer's tidy tests do), so the document cannot drift from the code unnoticed.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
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
fn only_wall_time_rs_reads_the_wall_clock() {
    let mut found = violations("systems/src", &["Instant", "SystemTime"], |_| false);
    found.extend(violations("algorithms/src", &["Instant", "SystemTime"], |p| {
        p.ends_with("algorithms/src/wall_time.rs")
    }));
    assert!(found.is_empty(), "read the wall clock through sortie_algorithms::wall_time:\n{found:#?}");
}

/// The shared algorithms cannot see an ECS: `sortie-algorithms` depends on no bevy crate and
/// not on `sortie-engine` (which depends on bevy), so the compiler keeps bevy out of them.
#[test]
fn the_algorithms_crate_depends_on_no_bevy_and_no_engine() {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["tree", "-p", "sortie-algorithms", "-e", "normal", "--prefix", "none"])
        .current_dir(root())
        .output()
        .expect("cargo tree runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "cargo tree failed:\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        text.lines().any(|l| l.starts_with("sortie-algorithms ")),
        "cargo tree printed no sortie-algorithms:\n{text}"
    );
    let found: Vec<&str> = text.lines().filter(|l| l.starts_with("bevy") || l.starts_with("sortie-engine")).collect();
    assert!(found.is_empty(), "sortie-algorithms must not depend on bevy or sortie-engine:\n{found:#?}");
}

/// Planner cores and the adapters of the shared algorithms to the engine's components are
/// plain Rust: no bevy. (The algorithms themselves are in `sortie-algorithms`, which cannot
/// depend on bevy: `the_algorithms_crate_depends_on_no_bevy_and_no_engine`.)
#[test]
fn planner_cores_and_shared_layers_import_no_bevy() {
    let shared = ["kinematics.rs", "space.rs", "formation.rs"];
    let mut found = Vec::new();
    for (path, text) in sources("systems/src") {
        let rel = path.trim_start_matches("systems/src/");
        let in_planner = rel.starts_with("planners/") && rel.matches('/').count() >= 2;
        // A planner's ECS wrapper is its `system.rs`, plus `record.rs` for the recorders of its
        // own channels.
        let is_wrapper =
            (rel.ends_with("/system.rs") || rel.ends_with("/record.rs") || rel.ends_with("/mod.rs")) && in_planner;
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
    let lower = ["kinematics.rs", "space.rs", "formation.rs", "comms.rs", "physics.rs", "sensing.rs"];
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
/// (the append-only results.jsonl and its folders). The algorithms, engine and systems only
/// read. (A module's unit tests, after its `#[cfg(test)]`, may make the files they read.)
#[test]
fn only_output_rs_and_batch_rs_write_files() {
    let writes = ["fs::write", "File::create", "OpenOptions", "create_dir", "fs::rename", "remove_file"];
    let mut found = Vec::new();
    for dir in ["engine/src", "algorithms/src", "systems/src", "src"] {
        for (path, text) in sources(dir) {
            if dir == "src" && (path.ends_with("src/output.rs") || path.ends_with("src/batch.rs")) {
                continue;
            }
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for needle in writes {
                found.extend(code_lines_with(code, needle).iter().map(|l| format!("{path}: {}", l.trim())));
            }
        }
    }
    assert!(found.is_empty(), "file writes outside src/output.rs and src/batch.rs:\n{found:#?}");
}

/// A fresh clone has nothing beside it: no code may point outside the repo.
#[test]
fn no_code_points_outside_the_repo() {
    let mut found = Vec::new();
    for dir in ["algorithms", "engine", "systems", "src", "tests", "benches", "examples", "tools", ".ci", "scenarios"] {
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

/// The module a file under a crate's `src/` is: `planners/mpc/mod.rs` and `planners/mpc.rs`
/// are `["planners", "mpc"]`, `lib.rs` and `main.rs` the crate root `[]`.
fn module_of(rel: &str) -> Vec<String> {
    let mut path: Vec<String> = rel.trim_end_matches(".rs").split('/').map(str::to_owned).collect();
    if path.last().is_some_and(|last| ["mod", "lib", "main"].contains(&last.as_str())) {
        path.pop();
    }
    path
}

/// The code lines of a file without its comments and its `#[cfg(test)] mod … { … }` blocks
/// (a test may use what the module it tests is below).
fn non_test_code(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if t == "#[cfg(test)]" && lines.peek().is_some_and(|next| next.starts_with("mod ") && next.ends_with('{')) {
            lines.by_ref().take_while(|l| *l != "}").for_each(drop);
            continue;
        }
        if !t.starts_with("//") {
            out.push(line);
        }
    }
    out
}

/// The modules `line`, in module `here`, names by `crate::…` or `super::…` paths: for each
/// path, the longest prefix that is a module of `modules`.
fn named_modules(line: &str, here: &[String], modules: &BTreeSet<Vec<String>>) -> Vec<Vec<String>> {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut out = Vec::new();
    for (start, _) in line.match_indices("::") {
        let before = &line[..start];
        let head_start = before.rfind(|c: char| !ident(c)).map_or(0, |i| i + 1);
        let head = &before[head_start..];
        // Only the first `::` of a path: `crate::` or `super::` with no path before it.
        if !(head == "crate" || head == "super") || before[..head_start].ends_with("::") {
            continue;
        }
        let mut path: Vec<String> =
            if head == "crate" { Vec::new() } else { here[..here.len().saturating_sub(1)].to_vec() };
        let mut rest = &line[start + 2..];
        loop {
            let end = rest.find(|c: char| !ident(c)).unwrap_or(rest.len());
            match &rest[..end] {
                "" => break,
                "super" => {
                    path.pop();
                }
                segment => path.push(segment.to_owned()),
            }
            if !rest[end..].starts_with("::") {
                break;
            }
            rest = &rest[end + 2..];
        }
        while !path.is_empty() && !modules.contains(&path) {
            path.pop();
        }
        out.push(path);
    }
    out
}

/// No import loop between modules: inside each crate, no module reaches itself through the
/// `crate::`/`super::` paths of the modules it names (a module naming its ancestors or its
/// own submodules is not an edge; tests are left out). Two modules that need each other
/// share a type that belongs in a third, or in one of them.
#[test]
fn no_import_loop_between_modules() {
    let mut loops = Vec::new();
    for dir in ["src", "engine/src", "systems/src", "algorithms/src"] {
        let files: Vec<(Vec<String>, String)> = sources(dir)
            .into_iter()
            .map(|(path, text)| (module_of(path.trim_start_matches(dir).trim_start_matches('/')), text))
            .collect();
        let modules: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
        let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
        for (here, text) in &files {
            let named = non_test_code(text).into_iter().flat_map(|l| named_modules(l, here, &modules));
            let related = |a: &[String], b: &[String]| a.starts_with(b) || b.starts_with(a);
            edges.entry(here.clone()).or_default().extend(named.filter(|m| !related(m, here)));
        }
        // A loop through `start`: the shortest way back to it, found breadth first.
        for start in &modules {
            let mut came_from: BTreeMap<&Vec<String>, &Vec<String>> = BTreeMap::new();
            let mut queue = VecDeque::from([start]);
            while let Some(at) = queue.pop_front() {
                for next in edges.get(at).into_iter().flatten() {
                    if next == start {
                        let mut cycle = vec![start.join("::")];
                        let mut back = at;
                        while back != start {
                            cycle.push(back.join("::"));
                            back = came_from[back];
                        }
                        cycle.push(start.join("::"));
                        cycle.reverse();
                        loops.push(format!("{dir}: {}", cycle.join(" -> ")));
                        queue.clear();
                        break;
                    }
                    if !came_from.contains_key(next) {
                        came_from.insert(next, at);
                        queue.push_back(next);
                    }
                }
            }
        }
    }
    assert!(loops.is_empty(), "modules that import each other (each loop once per module on it):\n{loops:#?}");
}

/// The files adding planner `name` may touch: its folder, the registry list, its scenarios,
/// goldens and doc, and the generated scenario reference.
fn belongs_to_planner(name: &str, path: &str) -> bool {
    let stem = path.rsplit('/').next().unwrap_or(path);
    path.starts_with(&format!("systems/src/planners/{name}/"))
        || path == "systems/src/planners/mod.rs"
        || (path.starts_with("scenarios/") && stem.starts_with(name) && stem.ends_with(".ron"))
        || (path.starts_with("replays/") && stem.starts_with(name))
        || path == "replays/manifest.json"
        || path == format!("docs/planners/{name}.md")
        || path == "scenarios/REFERENCE.md"
}

/// Proof that a planner is its folder plus one registry line: `potential_field` (Khatib 1986)
/// was added as a user would add one. Nothing else in the code names it, and where the
/// checkout has its history, the commit that added its folder touched only its folder, one
/// line of the registry list, its scenario, golden, doc and the generated reference.
#[test]
fn adding_the_potential_field_planner_touched_nothing_else() {
    let name = "potential_field";
    if !root().join("systems/src/planners").join(name).is_dir() {
        return; // not added yet
    }
    let mut found = Vec::new();
    for dir in ["engine/src", "algorithms/src", "systems/src", "src", "tests", "benches", "examples"] {
        if !root().join(dir).is_dir() {
            continue;
        }
        for needle in [name, "PotentialField"] {
            found.extend(violations(dir, &[needle], |p| {
                let rel = p.trim_start_matches(&format!("{}/", root().display()));
                belongs_to_planner(name, rel) || rel == "tests/architecture.rs"
            }));
        }
    }
    assert!(found.is_empty(), "code outside the planner's folder names it:\n{found:#?}");

    let git = |args: &[&str]| {
        std::process::Command::new("git").arg("-C").arg(root()).args(args).output().ok().filter(|o| o.status.success())
    };
    let shallow =
        git(&["rev-parse", "--is-shallow-repository"]).map(|o| String::from_utf8_lossy(&o.stdout).trim() == "true");
    if shallow != Some(false) {
        eprintln!("not a git checkout with its whole history: the commit that added {name} was not checked");
        return;
    }
    let folder = format!("systems/src/planners/{name}/mod.rs");
    let Some(added) = git(&["log", "--diff-filter=A", "--format=%H", "--", &folder]) else {
        eprintln!("not a git checkout with history: the commit that added {name} was not checked");
        return;
    };
    let added = String::from_utf8_lossy(&added.stdout);
    let Some(commit) = added.lines().last() else {
        eprintln!("{folder} is not committed yet: the commit that adds it is checked once it is");
        return;
    };
    let files = git(&["show", "--name-only", "--format=", commit]).expect("git show");
    let touched: Vec<String> = String::from_utf8_lossy(&files.stdout).lines().map(str::to_owned).collect();
    let others: Vec<&String> = touched.iter().filter(|p| !p.is_empty() && !belongs_to_planner(name, p)).collect();
    assert!(others.is_empty(), "commit {commit} adding {name} touched other files: {others:?}");
    let registry =
        git(&["show", "--format=", "--unified=0", commit, "--", "systems/src/planners/mod.rs"]).expect("git show");
    let diff = String::from_utf8_lossy(&registry.stdout);
    let changed: Vec<&str> = diff
        .lines()
        .filter(|l| (l.starts_with('+') || l.starts_with('-')) && !l.starts_with("+++") && !l.starts_with("---"))
        .collect();
    let code: Vec<&&str> = changed.iter().filter(|l| !l[1..].trim_start().starts_with("///")).collect();
    assert_eq!(code.len(), 1, "the registry changed by one line of code (plus its doc comment): {changed:?}");
}
