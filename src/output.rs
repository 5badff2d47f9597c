//! What the CLI prints and writes: tables, replay descriptions, atomic files, progress.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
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
