//! Helpers shared by the integration tests that run Python checkers.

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
