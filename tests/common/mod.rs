//! Helpers shared by integration tests: the Python checkers' venv, the shipped scenarios.
// Each test binary that includes this module uses only some of its helpers.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// A venv under `target/<name>` with the pinned packages of `requirements` installed (once;
/// the stamp holds the requirements it was made from, so a changed pin rebuilds it); returns
/// its python. Needs `python3` with `venv`, and PyPI the first time.
pub fn venv_python(root: &Path, name: &str, requirements: &Path) -> PathBuf {
    let venv = root.join("target").join(name);
    let python = venv.join("bin/python");
    let wanted = std::fs::read_to_string(requirements).expect("requirements file");
    let stamp = venv.join(".requirements-installed");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        let ok = Command::new("python3").arg("-m").arg("venv").arg(&venv).status().is_ok_and(|s| s.success());
        assert!(ok, "python3 -m venv {} failed: Python 3 with venv is needed for this test", venv.display());
        let ok = Command::new(&python)
            .args(["-m", "pip", "install", "-q", "-r"])
            .arg(requirements)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "pip install -r {} failed", requirements.display());
        std::fs::write(&stamp, &wanted).unwrap();
    }
    python
}

/// Every shipped scenario file under `scenarios/` (recursively), sorted, skipping the folders
/// named in `skip` (`experiments` holds experiments, not scenarios).
pub fn shipped_scenarios(root: &Path, skip: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![root.join("scenarios")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if !skip.iter().any(|s| path.ends_with(s)) {
                    dirs.push(path);
                }
            } else if path.extension().is_some_and(|e| e == "ron") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}
