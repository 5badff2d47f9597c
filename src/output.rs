//! What the CLI prints and writes: tables, replay descriptions, atomic files, output sets,
//! progress.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use sortie_engine::metrics::RunReport;
use sortie_engine::replay::read::{Replay, sha256_hex};

/// Writes `bytes` to `path` via a temporary file in the same folder and a rename, so a
/// reader never sees half a file and a failed run leaves no partial output.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The manifest an output set's folder holds: `sortie <kind> set` on its first line, then
/// every file of the set, one relative path a line. It marks the folder as sortie's to replace.
pub const SET_MANIFEST: &str = ".sortie-set";

/// Names of the folders an [`OutputSet`] builds and retires, beside its destination:
/// `.sortie-tmp-<name>-<pid>` (the new set being written; after the swap, the old set being
/// removed) and `.sortie-old-<name>-<pid>` (the old set moved aside where the swap is two
/// renames). Only folders named so, of processes that are gone, are removed as stale.
const TMP_PREFIX: &str = ".sortie-tmp-";
const OLD_PREFIX: &str = ".sortie-old-";

/// A set of output files that belong together (`sortie export`'s CSVs, SQLite database and
/// OMPL logs; `sortie report --plots`' figures), written so that the destination folder
/// holds either the whole old set or the whole new one, never a mix, whenever the process
/// is killed.
///
/// The set is a folder of its own, `dest`, holding nothing but the set and its
/// [`SET_MANIFEST`]. [`OutputSet::begin`]
/// - takes an exclusive lock, `<parent>/.<name>.lock` (a second writer of the same set is
///   refused; the lock file stays, as the batch folder's `.lock` does);
/// - removes what killed earlier runs left beside `dest`: the temporary folders above and the
///   `.<file>.<pid>.tmp` files of [`write_atomically`] (of the kinds of file sortie writes),
///   each only when process `<pid>` is gone;
/// - refuses a `dest` that is not a folder sortie may replace: it must be missing, empty, or
///   hold an earlier set of the same kind and nothing its manifest does not list (so a
///   user's file is never deleted, and `--out` pointing at a batch folder is refused);
/// - makes the fresh folder `<parent>/.sortie-tmp-<name>-<pid>`.
///
/// [`OutputSet::write`] puts each file there as it is made (synced), and
/// [`OutputSet::commit`] writes the manifest last and swaps the folder in: on Linux one
/// `renameat2(RENAME_EXCHANGE)` exchanges the new folder with the old one atomically, then the
/// old set (now under the temporary name) is removed; elsewhere, or on a file system without
/// the exchange, the old folder is renamed aside and the new one renamed in (a reader in
/// between sees no set, never a mixed one). Files of the old set the new one does not have
/// (an OMPL log of a scenario no longer in the results) go with the old folder. Dropped
/// without a commit (an error), the temporary folder is removed.
pub struct OutputSet {
    dest: PathBuf,
    tmp: PathBuf,
    kind: &'static str,
    files: BTreeSet<String>,
    committed: bool,
    _lock: std::fs::File,
}

impl OutputSet {
    /// Starts a set of `kind` (a word: `export`, `plots`) to replace the folder `dest`.
    pub fn begin(dest: &Path, kind: &'static str) -> std::io::Result<Self> {
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "." && n != "..")
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("{}: an output folder needs a name of its own (not `.` or `..`)", dest.display()),
                )
            })?;
        let parent = dest.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)?;
        let lock_path = parent.join(format!(".{name}.lock"));
        let lock = std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(&lock_path)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::WouldBlock,
                    format!(
                        "another sortie is writing {} (it holds {}); wait for it or choose another folder",
                        dest.display(),
                        lock_path.display()
                    ),
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e),
        }
        remove_stale_temporaries(parent)?;
        check_replaceable(dest, kind)?;
        let tmp = parent.join(format!("{TMP_PREFIX}{name}-{}", std::process::id()));
        // Ours by name; under the lock, only a dead process with our pid can have left it.
        if tmp.symlink_metadata().is_ok() {
            std::fs::remove_dir_all(&tmp)?;
        }
        std::fs::create_dir(&tmp)?;
        Ok(Self { dest: dest.to_owned(), tmp, kind, files: BTreeSet::new(), committed: false, _lock: lock })
    }

    /// Writes `rel` (a relative path of plain names, e.g. `ompl/demo.log`) into the new set.
    pub fn write(&mut self, rel: &str, bytes: &[u8]) -> std::io::Result<()> {
        let path = Path::new(rel);
        let plain = path.components().all(|c| matches!(c, Component::Normal(_)));
        if !plain || rel.is_empty() || rel == SET_MANIFEST || rel.contains('\n') {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{rel:?} is not a plain relative file name for an output set"),
            ));
        }
        if !self.files.insert(rel.to_owned()) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!("{rel} twice in one output set"),
            ));
        }
        let target = self.tmp.join(path);
        if let Some(dir) = target.parent() {
            std::fs::create_dir_all(dir)?;
        }
        write_synced(&target, bytes)
    }

    /// Writes the manifest and moves the set into place as a whole.
    pub fn commit(mut self) -> std::io::Result<()> {
        let mut manifest = format!("sortie {} set\n", self.kind);
        for f in &self.files {
            manifest.push_str(f);
            manifest.push('\n');
        }
        write_synced(&self.tmp.join(SET_MANIFEST), manifest.as_bytes())?;
        let mut dirs: BTreeSet<PathBuf> = BTreeSet::new();
        for f in &self.files {
            dirs.extend(
                Path::new(f).ancestors().skip(1).filter(|a| !a.as_os_str().is_empty()).map(|a| self.tmp.join(a)),
            );
        }
        dirs.insert(self.tmp.clone());
        for d in dirs.iter().rev() {
            sync_dir(d)?;
        }
        let parent = self.tmp.parent().unwrap_or(Path::new(".")).to_owned();
        let old = swap_in(&self.tmp, &self.dest, true)?;
        self.committed = true;
        if let Some(old) = old {
            remove_old_set(&old);
        }
        sync_dir(&parent)
    }
}

/// Puts the folder `new` in the place of `dest`: a rename when `dest` is missing; else an
/// atomic exchange where the system has one (and `exchange_first`), or `dest` renamed aside
/// and `new` renamed in. Returns the folder that now holds the old set, to be removed.
fn swap_in(new: &Path, dest: &Path, exchange_first: bool) -> std::io::Result<Option<PathBuf>> {
    if dest.symlink_metadata().is_err() {
        std::fs::rename(new, dest)?;
        return Ok(None);
    }
    if exchange_first && exchange(new, dest)? {
        return Ok(Some(new.to_owned()));
    }
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let parent = dest.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let aside = parent.join(format!("{OLD_PREFIX}{name}-{}", std::process::id()));
    if aside.symlink_metadata().is_ok() {
        std::fs::remove_dir_all(&aside)?;
    }
    std::fs::rename(dest, &aside)?;
    if let Err(e) = std::fs::rename(new, dest) {
        // Put the old set back: better the old one than none.
        let _ = std::fs::rename(&aside, dest);
        return Err(e);
    }
    Ok(Some(aside))
}

/// Removes the replaced set; the new one is in place whatever happens here, and a folder left
/// behind is stale by name, removed by the next run.
fn remove_old_set(dir: &Path) {
    if let Err(e) = std::fs::remove_dir_all(dir) {
        eprintln!("warning: cannot remove the replaced set {}: {e}", dir.display());
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Makes a folder's entries durable (on Unix; elsewhere opening a folder fails and nothing is
/// done).
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    match std::fs::File::open(dir) {
        Ok(f) if cfg!(unix) => f.sync_all(),
        _ => Ok(()),
    }
}

/// Exchanges two folders atomically; `false` where the system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::os::unix::ffi::OsStrExt as _;
    let c = |p: &Path| std::ffi::CString::new(p.as_os_str().as_bytes()).map_err(std::io::Error::other);
    let (a, b) = (c(a)?, c(b)?);
    // SAFETY: both are valid NUL-terminated paths that outlive the call.
    let r = unsafe { libc::renameat2(libc::AT_FDCWD, a.as_ptr(), libc::AT_FDCWD, b.as_ptr(), libc::RENAME_EXCHANGE) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL | libc::ENOSYS | libc::EOPNOTSUPP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// Whether process `pid` may still be running (when in doubt, yes: its files are kept).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return true };
        if pid <= 0 {
            return true;
        }
        // SAFETY: signal 0 only checks whether the process exists.
        if unsafe { libc::kill(pid, 0) } == 0 {
            return true;
        }
        std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// The pid a name sortie gave a temporary folder or file ends with, if it is one.
fn stale_pid(name: &str) -> Option<(u32, bool)> {
    if let Some(rest) = name.strip_prefix(TMP_PREFIX).or_else(|| name.strip_prefix(OLD_PREFIX)) {
        let (_, pid) = rest.rsplit_once('-')?;
        return pid.parse().ok().map(|p| (p, true));
    }
    // `.<file>.<pid>.tmp`, from write_atomically.
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (file, pid) = rest.rsplit_once('.')?;
    let ext = file.rsplit_once('.').map_or("", |(_, e)| e);
    let ours = ["csv", "sqlite", "log", "svg", "md", "json", "mcap", "ron", "html"].contains(&ext);
    (ours && pid.bytes().all(|b| b.is_ascii_digit())).then_some(())?;
    pid.parse().ok().map(|p| (p, false))
}

/// Removes, in `dir`, the temporary folders and files sortie's killed runs left there.
fn remove_stale_temporaries(dir: &Path) -> std::io::Result<()> {
    let own = std::process::id();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some((pid, is_folder)) = stale_pid(&name) else { continue };
        if pid == own || process_alive(pid) {
            continue;
        }
        let kind = entry.file_type()?;
        let removed = if is_folder && kind.is_dir() {
            std::fs::remove_dir_all(entry.path())
        } else if !is_folder && kind.is_file() {
            std::fs::remove_file(entry.path())
        } else {
            continue;
        };
        match removed {
            Ok(()) => eprintln!("removed {}, left by an earlier sortie that was stopped", entry.path().display()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Refuses to replace `dest` unless it is missing, empty, or an earlier set of `kind` with
/// nothing its manifest does not list.
fn check_replaceable(dest: &Path, kind: &str) -> std::io::Result<()> {
    let refuse = |why: String| {
        Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{}: {why}; sortie replaces this folder as a whole, so choose a new or empty one", dest.display()),
        ))
    };
    let meta = match dest.symlink_metadata() {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    if !meta.is_dir() {
        return refuse("not a folder".into());
    }
    let manifest = dest.join(SET_MANIFEST);
    let listed: BTreeSet<PathBuf> =
        match sortie_engine::input::read_bounded(&manifest, 1 << 24, "an output set manifest") {
            Ok(bytes) => {
                let text = String::from_utf8_lossy(&bytes);
                let mut lines = text.lines();
                if lines.next() != Some(&format!("sortie {kind} set")) {
                    return refuse(format!("its {SET_MANIFEST} is not that of a sortie {kind} set"));
                }
                lines.map(PathBuf::from).collect()
            }
            Err(e) if e.is_not_found() => {
                if std::fs::read_dir(dest)?.next().is_none() {
                    return Ok(());
                }
                BTreeSet::new()
            }
            Err(e) => return Err(e.into()),
        };
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        for entry in std::fs::read_dir(dest.join(&rel))? {
            let entry = entry?;
            let path = rel.join(entry.file_name());
            let kind = entry.file_type()?;
            let ok = if kind.is_dir() {
                stack.push(path.clone());
                listed.iter().any(|l| l.starts_with(&path))
            } else {
                kind.is_file() && (listed.contains(&path) || path.as_os_str() == SET_MANIFEST)
            };
            if !ok {
                return refuse(format!("it holds {}, which is not part of an earlier sortie set", path.display()));
            }
        }
    }
    Ok(())
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.prec$}"))
}

/// The per-UAV summary printed after a run.
pub fn summary_table(r: &RunReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{} (seed {}): {}", r.scenario, r.seed, r.outcome);
    let _ = writeln!(
        s,
        "{:>5}  {:<10} {:<8} {:>9} {:>10} {:>11} {:>11} {:>7} {:>8} {:>8} {:>6}",
        "uav", "planner", "arrived", "time_s", "length", "clearance", "separation", "crashes", "GS", "LS", "PT"
    );
    for u in &r.uavs {
        let m = &u.metrics;
        let _ = writeln!(
            s,
            "{:>5}  {:<10} {:<8} {:>9} {:>10.1} {:>11} {:>11} {:>7} {:>8.4} {:>8.4} {:>6}",
            u.id,
            u.planner,
            if u.arrived { "yes" } else { "no" },
            opt(m.arrival_time_s, 1),
            m.path_length,
            opt(m.min_clearance, 2),
            opt(m.min_separation, 2),
            m.crashes,
            m.global_smoothness,
            m.local_smoothness,
            m.yaw_rate_changes
        );
    }
    s.trim_end().to_owned()
}

/// `sortie info`.
pub fn replay_info(path: &Path, bytes: &[u8], r: &Replay) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", path.display());
    let _ = writeln!(s, "  size        {} bytes", bytes.len());
    let _ = writeln!(s, "  sha256      {}", sha256_hex(bytes));
    let _ = writeln!(s, "  records     {} (digest of decoded records)", r.records_digest());
    let _ = writeln!(s, "  library     {}", r.library);
    let _ = writeln!(s, "  outcome     {}", r.outcome().unwrap_or("missing: the run did not finish"));
    for (name, kv) in &r.metadata {
        let _ = writeln!(s, "  metadata    {name}");
        for (k, v) in kv {
            let _ = writeln!(s, "                {k} = {v}");
        }
    }
    for (name, media, data) in &r.attachments {
        let _ = writeln!(s, "  attachment  {name} ({media}, {} bytes)", data.len());
    }
    let mut per: BTreeMap<&str, (u64, u64, u64, usize)> = BTreeMap::new();
    for m in &r.messages {
        let e = per.entry(m.topic.as_str()).or_insert((0, u64::MAX, 0, 0));
        e.0 += 1;
        e.1 = e.1.min(m.log_time);
        e.2 = e.2.max(m.log_time);
        e.3 += m.data.len();
    }
    let _ = writeln!(s, "  channels");
    for (topic, schema) in &r.channels {
        let encoding = r.encodings.get(topic).map_or("", String::as_str);
        match per.get(topic.as_str()) {
            Some((n, first, last, size)) => {
                let _ = writeln!(
                    s,
                    "    {topic:<16} {schema:<26} {encoding:<9} {n:>6} msgs  {:>9.2} s … {:>9.2} s  {size} bytes",
                    *first as f64 * 1e-9,
                    *last as f64 * 1e-9
                );
            }
            None => {
                let _ = writeln!(s, "    {topic:<16} {schema:<26} {encoding:<9}      0 msgs");
            }
        }
    }
    s
}

/// A progress bar that appears only on a terminal and only once a run has taken longer
/// than a moment, so quick runs and pipes stay clean.
pub struct LazyProgress {
    total: u64,
    enabled: bool,
    started: Instant,
    bar: Option<ProgressBar>,
}

impl LazyProgress {
    const DELAY: Duration = Duration::from_millis(400);

    pub fn new(total: u64, enabled: bool) -> Self {
        Self { total, enabled, started: Instant::now(), bar: None }
    }

    pub fn update(&mut self, done: u64) {
        if !self.enabled || (!done.is_multiple_of(64) && self.bar.is_none()) {
            return;
        }
        if self.bar.is_none() && self.started.elapsed() >= Self::DELAY {
            let bar = ProgressBar::new(self.total);
            bar.set_style(
                ProgressStyle::with_template("{spinner} {bar:40} {pos}/{len} ticks  {per_sec}  eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            self.bar = Some(bar);
        }
        if let Some(b) = &self.bar {
            b.set_position(done);
        }
    }

    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

/// Batch progress: a bar with runs, failures and ETA on a terminal; a plain line every few
/// seconds otherwise (logs of cluster jobs).
pub struct BatchProgress {
    bar: Option<ProgressBar>,
    last_line: Instant,
}

impl BatchProgress {
    pub fn new(terminal: bool) -> Self {
        let bar = terminal.then(|| {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {msg}  {per_sec}  eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        Self { bar, last_line: Instant::now() }
    }

    pub fn update(&mut self, done: usize, total: usize, failed: usize) {
        match &self.bar {
            Some(b) => {
                b.set_length(total as u64);
                b.set_position(done as u64);
                b.set_message(format!("{failed} failed"));
            }
            None if done == total || self.last_line.elapsed() >= Duration::from_secs(5) => {
                self.last_line = Instant::now();
                eprintln!("progress: {done}/{total} runs, {failed} failed");
            }
            None => {}
        }
    }

    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{OutputSet, stale_pid, swap_in};
    use std::path::{Path, PathBuf};

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sortie-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        n.sort();
        n
    }

    /// Both ways of swapping (the atomic exchange and the two renames) leave the new set in
    /// place and hand back the old one.
    #[test]
    fn either_swap_puts_the_new_set_in_place_and_returns_the_old() {
        for exchange_first in [true, false] {
            let dir = scratch(&format!("swap-{exchange_first}"));
            let (new, dest) = (dir.join("new"), dir.join("dest"));
            for (d, f) in [(&new, "b"), (&dest, "a")] {
                std::fs::create_dir(d).unwrap();
                std::fs::write(d.join(f), f).unwrap();
            }
            let old = swap_in(&new, &dest, exchange_first).unwrap().unwrap();
            assert_eq!(names(&dest), ["b"]);
            assert_eq!(names(&old), ["a"]);
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A set replaces only a folder that is missing, empty or an earlier set of its kind with
    /// nothing else in it, down to its subfolders.
    #[test]
    fn a_set_replaces_only_its_own_folder() {
        let dir = scratch("replace");
        let dest = dir.join("export");
        let mut set = OutputSet::begin(&dest, "export").unwrap();
        set.write("ompl/a.log", b"a").unwrap();
        assert!(set.write("../escape", b"x").is_err());
        assert!(set.write("ompl/a.log", b"again").is_err());
        set.commit().unwrap();
        assert!(OutputSet::begin(&dest, "plots").is_err(), "another kind of set");
        std::fs::write(dest.join("ompl/mine.txt"), "mine").unwrap();
        let e = OutputSet::begin(&dest, "export").err().unwrap();
        assert!(e.to_string().contains("mine.txt"), "{e}");
        std::fs::remove_file(dest.join("ompl/mine.txt")).unwrap();
        let set = OutputSet::begin(&dest, "export").unwrap();
        let e = OutputSet::begin(&dest, "export").err().unwrap();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock, "a second writer of the same set: {e}");
        drop(set);
        assert_eq!(names(&dir), [".export.lock", "export"], "a set dropped unfinished leaves no folder");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_names_sortie_gives_its_temporaries_are_taken_for_stale() {
        assert_eq!(stale_pid(".sortie-tmp-export-123"), Some((123, true)));
        assert_eq!(stale_pid(".sortie-tmp-my-plots-9"), Some((9, true)));
        assert_eq!(stale_pid(".sortie-old-export-77"), Some((77, true)));
        assert_eq!(stale_pid(".uavs.csv.4242.tmp"), Some((4242, false)));
        for name in [
            "export",
            ".lock",
            ".export.lock",
            "results.jsonl",
            ".sortie-tmp-export",
            ".x.tmp",
            "..1.tmp",
            ".a.b.tmp",
            ".notes.txt.12.tmp",
        ] {
            assert_eq!(stale_pid(name), None, "{name}");
        }
    }
}

/// What an existing file at a single-file output path must look like to be replaced: the
/// kind of file the command writes there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replaces {
    /// An MCAP replay (its magic bytes).
    Replay,
    /// A figure sortie drew (SVG or its HTML page).
    Figure,
    /// Any regular file (a metrics JSON the user named).
    AnyFile,
}

/// Checks the single-file outputs of one command before any work: none names the same file
/// as one of `inputs` or as another output (links and `..` followed: same device and inode,
/// or the same canonical path), none is a directory or another file that is not regular, and
/// an existing file is of the kind the command writes there. So `run demo.ron --out
/// demo.ron` or `plot r.mcap --out r.mcap` is refused, exit 2, with nothing written.
pub fn check_outputs(outputs: &[(&str, &Path, Replaces)], inputs: &[&Path]) -> Result<(), String> {
    use std::os::unix::fs::MetadataExt;
    let identity = |p: &Path| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let canonical = |p: &Path| {
        let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::canonicalize(parent).ok().map(|d| d.join(p.file_name().unwrap_or_default()))
    };
    for (k, &(what, out, kind)) in outputs.iter().enumerate() {
        if let Some(id) = identity(out) {
            if let Some(input) = inputs.iter().find(|i| identity(i) == Some(id)) {
                return Err(format!(
                    "{what} {} is the input {}: refusing to overwrite it (choose another path)",
                    out.display(),
                    input.display()
                ));
            }
            let meta = std::fs::metadata(out).map_err(|e| format!("{what} {}: {e}", out.display()))?;
            if !meta.is_file() {
                return Err(format!(
                    "{what} {} exists and is not a regular file (a directory or a special file)",
                    out.display()
                ));
            }
            let mut head = [0u8; 16];
            let n = std::fs::File::open(out).and_then(|mut f| std::io::Read::read(&mut f, &mut head)).unwrap_or(0);
            let head = &head[..n];
            let fits = match kind {
                Replaces::AnyFile => true,
                Replaces::Replay => n == 0 || head.starts_with(b"\x89MCAP"),
                Replaces::Figure => {
                    n == 0 || head.starts_with(b"<svg") || head.starts_with(b"<?xml") || head.starts_with(b"<!DOCTYPE")
                }
            };
            if !fits {
                let expected = if kind == Replaces::Replay { "a replay" } else { "a figure" };
                return Err(format!(
                    "{what} {} exists and is not {expected}: refusing to overwrite it (choose another path or remove it)",
                    out.display()
                ));
            }
        }
        for &(other, path, _) in &outputs[k + 1..] {
            if canonical(out).is_some() && canonical(out) == canonical(path) {
                return Err(format!("{what} and {other} are the same file {}: give each its own path", out.display()));
            }
        }
    }
    Ok(())
}
