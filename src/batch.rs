//! `sortie batch`: runs an experiment's run list in parallel, one line per finished run in
//! `results.jsonl`, resumable and shardable.
//!
//! Crash safety: only the main thread writes `results.jsonl`; each line is one `write` of a
//! complete JSON object and its newline, followed by `sync_data`. A `kill -9` can therefore
//! leave at most a final line without its newline; readers ignore such a line and `--resume`
//! cuts it off before appending, so a resumed batch ends with exactly the uninterrupted set.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;

use crate::experiment::{RunList, RunSpec};
use crate::job::{WorkerJob, execute};
use crate::results::{FailureCounts, FailureKind, ResultLine, RunKey, RunStatus, read_results};
use crate::worker::{ProcessLimits, run_in_child};

/// Which part of the run list this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 0/4")?;
        let index: usize = k.trim().parse().map_err(|_| format!("K in K/N must be a whole number, found `{k}`"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("N in K/N must be a whole number, found `{n}`"))?;
        if count == 0 || index >= count {
            return Err(format!("expected 0 ≤ K < N, found {index}/{count}"));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Run `i` of the canonical order belongs to shard `i mod N`: stable for a given
    /// experiment, whatever the shards' timing.
    pub fn owns(&self, run: &RunSpec) -> bool {
        run.index % self.count == self.index
    }
}

/// Options of `sortie batch`.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    pub out: PathBuf,
    pub jobs: usize,
    pub shard: Option<Shard>,
    pub resume: bool,
    pub record: bool,
    /// Rewrite `results.jsonl` with its good lines first (implies resuming).
    pub repair: bool,
    /// Run again every run whose line records a failure, of either kind (implies resuming).
    /// Resuming alone runs again only environment failures.
    pub retry_failed: bool,
    /// Scenario limits are ×100 (`--allow-large`).
    pub allow_large: bool,
    pub isolation: Isolation,
}

impl BatchOptions {
    /// A fresh batch into `out` on `jobs` threads in this process (tests, benchmarks).
    pub fn in_process(out: PathBuf, jobs: usize) -> Self {
        Self {
            out,
            jobs,
            shard: None,
            resume: false,
            record: false,
            repair: false,
            retry_failed: false,
            allow_large: false,
            isolation: Isolation::InProcess,
        }
    }
}

/// Where runs execute.
#[derive(Debug, Clone)]
pub enum Isolation {
    /// On this process's worker threads: for tests and benchmarks of the run itself. A run
    /// that aborts the process takes the batch with it.
    InProcess,
    /// Each run in a child process under memory and time limits: what `sortie batch` does.
    Process(ProcessLimits),
}

/// How a batch went.
#[derive(Debug, Default)]
pub struct BatchSummary {
    pub total: usize,
    pub skipped: usize,
    pub ran: usize,
    pub failed: usize,
    pub wall_s: f64,
    /// Complete lines that repeat an earlier line's run (the first of each counts).
    pub duplicates: usize,
    /// What `--repair` dropped: (line number, why).
    pub repaired: Vec<(usize, String)>,
    /// Runs recorded as failed that ran again (environment failures on resume; every failure
    /// with `--retry-failed`); their old lines were removed first.
    pub retried: usize,
    /// The slice's runs whose line in `results.jsonl` records a failure after the batch, by
    /// kind (the batch exits 1 when there are any).
    pub failures: FailureCounts,
}

/// Rewrites `results.jsonl` with every good line, each run once (its first line), dropping
/// lines that do not parse and repeats; returns what was dropped.
fn repair_results(path: &Path) -> std::io::Result<Vec<(usize, String)>> {
    let (kept, dropped) = crate::results::salvage(path)?;
    if !dropped.is_empty() {
        let mut text = String::new();
        for line in &kept {
            text.push_str(&serde_json::to_string(line).expect("result lines serialise"));
            text.push('\n');
        }
        crate::output::write_atomically(path, text.as_bytes())?;
    }
    Ok(dropped)
}

/// Cuts a torn final line (no newline) off `path`, saying how much it cut. The file is read
/// through the one opener (a regular file, at most `MAX_RESULTS_BYTES`), in blocks.
fn truncate_torn_tail(path: &Path) -> std::io::Result<()> {
    use std::io::Read;
    let mut reader = match sortie_engine::input::open_bounded(path, crate::results::MAX_RESULTS_BYTES, "a results file")
    {
        Ok(r) => r,
        Err(e) if e.is_not_found() => return Ok(()),
        Err(e) => return Err(e.into()),
    };
    let (mut len, mut complete) = (0u64, 0u64);
    let mut block = vec![0u8; 1 << 16];
    loop {
        let n =
            reader.read(&mut block).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        if n == 0 {
            break;
        }
        if let Some(i) = block[..n].iter().rposition(|&b| b == b'\n') {
            complete = len + i as u64 + 1;
        }
        len += n as u64;
    }
    if len > crate::results::MAX_RESULTS_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{}: more than the {}-byte limit for a results file",
                path.display(),
                crate::results::MAX_RESULTS_BYTES
            ),
        ));
    }
    if complete < len {
        eprintln!("note: {}: cut a torn last line ({} bytes, no newline)", path.display(), len - complete);
        let f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.set_len(complete)?;
        f.sync_all()?;
    }
    Ok(())
}

fn file_stem(run: &RunSpec) -> String {
    let clean = |s: &str| {
        s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect::<String>()
    };
    format!("{}__{}__seed{}", clean(&run.scenario_name), clean(&run.variant), run.seed)
}

/// The job a run becomes, in process or in a child.
fn job_of(experiment: &str, run: &RunSpec, record_dir: Option<&Path>, allow_large: bool) -> WorkerJob {
    WorkerJob {
        experiment: experiment.to_owned(),
        scenario_path: run.scenario_path.clone(),
        scenario_name: run.scenario_name.clone(),
        variant: run.variant.clone(),
        seed: run.seed,
        source: run.source.as_ref().map(|s| (s.origin.clone(), s.text.clone())).map_err(Clone::clone),
        record_dir: record_dir.map(|d| d.join(format!("{}.mcap", file_stem(run)))),
        allow_large,
        timeout_s: None,
    }
}

/// One run, where the options say: in this process, or in a child under limits.
fn run_one(experiment: &str, run: &RunSpec, record_dir: Option<&Path>, opts: &BatchOptions) -> ResultLine {
    let job = job_of(experiment, run, record_dir, opts.allow_large);
    let mut line = match (&opts.isolation, &run.source) {
        (_, Err(e)) => job.failed(format!("invalid override: {e}")),
        (Isolation::InProcess, Ok(src)) => execute(&job, src),
        (Isolation::Process(limits), Ok(_)) => run_in_child(&job, limits),
    };
    line.time_limit_s = match &opts.isolation {
        Isolation::Process(limits) => limits.timeout.map(|t| t.as_secs_f64()),
        Isolation::InProcess => None,
    };
    line
}

/// An exclusive lock on the output folder, held for the batch: a second writer is refused.
fn lock_out_dir(out: &Path) -> std::io::Result<std::fs::File> {
    let path = out.join(".lock");
    let file = std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(&path)?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(std::io::Error::new(
            std::io::ErrorKind::WouldBlock,
            format!(
                "another `sortie batch` is writing to {} (it holds {}); wait for it or choose another --out",
                out.display(),
                path.display()
            ),
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// A folder holds the results of one experiment: resuming it with another is refused.
fn check_same_experiment(out: &Path, runs: &RunList) -> std::io::Result<()> {
    let path = out.join("experiment.ron");
    let old =
        match sortie_engine::input::read_bounded(&path, crate::experiment::experiment_bytes_max(), "an experiment") {
            Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
            Err(e) if e.is_not_found() => return Ok(()),
            Err(e) => return Err(e.into()),
        };
    if old == runs.text {
        return Ok(());
    }
    let old_name = sortie_engine::scenario::parse_ron::<crate::experiment::Experiment>("", &old)
        .map_or_else(|_| "an unreadable experiment".to_owned(), |e| format!("experiment `{}`", e.name));
    // Where the texts part, so a changed seed count under the same name says what changed.
    let differs = old
        .lines()
        .zip(runs.text.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
        .map(|(k, (a, b))| format!("; line {} differs: `{}` there, `{}` here", k + 1, a.trim(), b.trim()))
        .unwrap_or_else(|| "; one text is longer".to_owned());
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!(
            "{} holds {old_name} ({}), not experiment `{}` ({}) as given{differs}: their results would mix; choose another --out",
            out.display(),
            path.display(),
            runs.experiment.name,
            runs.origin
        ),
    ))
}

/// Runs the batch. `progress(done, total, failed)` is called on the main thread.
pub fn run_batch(
    runs: &RunList,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(usize, usize, usize),
) -> std::io::Result<BatchSummary> {
    let started = Instant::now();
    std::fs::create_dir_all(&opts.out)?;
    let _lock = lock_out_dir(&opts.out)?;
    let results = opts.out.join("results.jsonl");
    let resume = opts.resume || opts.repair || opts.retry_failed;
    if results.exists() && !resume {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{} exists: pass --resume to continue it, or choose another --out", results.display()),
        ));
    }
    check_same_experiment(&opts.out, runs)?;
    crate::output::write_atomically(&opts.out.join("experiment.ron"), runs.text.as_bytes())?;
    truncate_torn_tail(&results)?;
    let mut summary = BatchSummary::default();
    if opts.repair {
        summary.repaired = repair_results(&results)?;
    }
    let mut lines = read_results(&results)?;
    // Each run's first line counts (as in reports).
    let mut first: BTreeMap<RunKey, Option<FailureKind>> = BTreeMap::new();
    for line in &lines {
        first.entry(line.key()).or_insert_with(|| line.failure_kind());
    }
    let record_dir = opts.record.then(|| opts.out.join("replays"));
    if let Some(d) = &record_dir {
        std::fs::create_dir_all(d)?;
    }

    let mine: Vec<&RunSpec> = runs.runs.iter().filter(|r| opts.shard.is_none_or(|s| s.owns(r))).collect();
    // A run is done when its line records a result or a failure of the run itself; an
    // environment failure says nothing about the run, so it runs again (and with
    // --retry-failed, every failure does).
    let retry: BTreeSet<RunKey> = mine
        .iter()
        .map(|r| r.key())
        .filter(|k| match first.get(k) {
            Some(Some(FailureKind::Environment)) => true,
            Some(Some(FailureKind::Run)) => opts.retry_failed,
            _ => false,
        })
        .collect();
    if !retry.is_empty() {
        // Their old lines go first (atomically), so each run keeps one line: a batch killed
        // before it ran them again finds them missing, and runs them on the next resume.
        lines.retain(|l| !retry.contains(&l.key()));
        let mut text = String::new();
        for line in &lines {
            text.push_str(&serde_json::to_string(line).expect("result lines serialise"));
            text.push('\n');
        }
        crate::output::write_atomically(&results, text.as_bytes())?;
        first.retain(|k, _| !retry.contains(k));
        summary.retried = retry.len();
    }
    summary.duplicates = lines.len() - first.len();
    drop(lines);
    let todo: Vec<&RunSpec> = mine.iter().copied().filter(|r| !first.contains_key(&r.key())).collect();
    summary.total = mine.len();
    summary.skipped = mine.len() - todo.len();

    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&results)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| std::io::Error::other(format!("thread pool: {e}")))?;
    let (tx, rx) = mpsc::channel::<ResultLine>();
    let experiment = runs.experiment.name.clone();
    progress(summary.skipped, summary.total, 0);
    let mut write_error = None;
    std::thread::scope(|scope| {
        let record_dir = record_dir.as_deref();
        let todo = &todo;
        let experiment = &experiment;
        scope.spawn(move || {
            pool.install(|| {
                use rayon::prelude::*;
                todo.par_iter().for_each_with(tx, |tx, run| {
                    let _ = tx.send(run_one(experiment, run, record_dir, opts));
                });
            });
        });
        for line in rx {
            summary.ran += 1;
            if line.status != RunStatus::Ok {
                summary.failed += 1;
            }
            first.entry(line.key()).or_insert_with(|| line.failure_kind());
            if write_error.is_none() {
                let mut text = serde_json::to_string(&line).expect("result lines serialise");
                text.push('\n');
                if let Err(e) = file.write_all(text.as_bytes()).and_then(|_| file.sync_data()) {
                    write_error = Some(e);
                }
            }
            progress(summary.skipped + summary.ran, summary.total, summary.failed);
        }
    });
    if let Some(e) = write_error {
        return Err(e);
    }
    for run in &mine {
        if let Some(Some(kind)) = first.get(&run.key()) {
            summary.failures.add(*kind);
        }
    }
    summary.wall_s = started.elapsed().as_secs_f64();
    Ok(summary)
}
