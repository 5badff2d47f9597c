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

use sortie_systems::{RunOptions, simulate};

use crate::experiment::{RunList, RunSpec};
use crate::results::{ResultLine, RunKey, RunStatus, RunTiming, read_results, run_metrics};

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
}

/// How a batch went.
#[derive(Debug, Default)]
pub struct BatchSummary {
    pub total: usize,
    pub skipped: usize,
    pub ran: usize,
    pub failed: usize,
    pub wall_s: f64,
}

/// Cuts a torn final line (no newline) off `path`.
fn truncate_torn_tail(path: &Path) -> std::io::Result<()> {
    let Ok(bytes) = std::fs::read(path) else { return Ok(()) };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if complete < bytes.len() {
        let f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.set_len(complete as u64)?;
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

/// Executes one run (never panics outward: a panic is a failed run).
fn execute(experiment: &str, run: &RunSpec, record_dir: Option<&Path>) -> ResultLine {
    let mut line = ResultLine {
        experiment: experiment.to_owned(),
        scenario: run.scenario_path.clone(),
        scenario_name: run.scenario_name.clone(),
        variant: run.variant.clone(),
        seed: run.seed,
        sortie_version: env!("CARGO_PKG_VERSION").to_owned(),
        status: RunStatus::Failed,
        error: None,
        metrics: BTreeMap::new(),
        report: None,
        curves: Vec::new(),
    };
    let src = match &run.source {
        Ok(s) => s,
        Err(e) => {
            line.error = Some(format!("invalid override: {e}"));
            return line;
        }
    };
    let opts = RunOptions { seed: Some(run.seed), threads: 1, record: record_dir.is_some() };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| simulate(src, &opts, &mut |_, _| {})));
    match outcome {
        Err(panic) => {
            let msg =
                panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
            line.error = Some(format!("panic: {}", msg.unwrap_or_else(|| "unknown".into())));
        }
        Ok(Err(e)) => line.error = Some(e.to_string()),
        Ok(Ok(result)) => {
            let timing = RunTiming {
                bake_wall_s: result.bake_wall.as_secs_f64(),
                run_wall_s: result.run_wall.as_secs_f64(),
                plan_wall_s: result.plan_wall.as_secs_f64(),
                plans: result.plans,
            };
            line.metrics = run_metrics(&result.report, timing);
            line.report = serde_json::to_value(&result.report).ok();
            line.curves = result.curves.clone();
            line.status = if result.fault.is_some() { RunStatus::Fault } else { RunStatus::Ok };
            line.error = result.fault.map(|f| f.to_string());
            if let (Some(dir), Some(bytes)) = (record_dir, result.replay) {
                let path = dir.join(format!("{}.mcap", file_stem(run)));
                if let Err(e) = crate::output::write_atomically(&path, &bytes) {
                    line.status = RunStatus::Failed;
                    line.error = Some(format!("cannot write replay {}: {e}", path.display()));
                }
            }
        }
    }
    line
}

/// Runs the batch. `progress(done, total, failed)` is called on the main thread.
pub fn run_batch(
    runs: &RunList,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(usize, usize, usize),
) -> std::io::Result<BatchSummary> {
    let started = Instant::now();
    std::fs::create_dir_all(&opts.out)?;
    let results = opts.out.join("results.jsonl");
    if results.exists() && !opts.resume {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{} exists: pass --resume to continue it, or choose another --out", results.display()),
        ));
    }
    crate::output::write_atomically(&opts.out.join("experiment.ron"), runs.text.as_bytes())?;
    truncate_torn_tail(&results)?;
    let done: BTreeSet<RunKey> = read_results(&results)?.iter().map(ResultLine::key).collect();
    let record_dir = opts.record.then(|| opts.out.join("replays"));
    if let Some(d) = &record_dir {
        std::fs::create_dir_all(d)?;
    }

    let mine: Vec<&RunSpec> = runs.runs.iter().filter(|r| opts.shard.is_none_or(|s| s.owns(r))).collect();
    let todo: Vec<&RunSpec> = mine.iter().copied().filter(|r| !done.contains(&r.key())).collect();
    let mut summary = BatchSummary { total: mine.len(), skipped: mine.len() - todo.len(), ..Default::default() };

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
                    let _ = tx.send(execute(experiment, run, record_dir));
                });
            });
        });
        for line in rx {
            summary.ran += 1;
            if line.status != RunStatus::Ok {
                summary.failed += 1;
            }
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
    summary.wall_s = started.elapsed().as_secs_f64();
    Ok(summary)
}
