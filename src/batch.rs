//! `sortie batch`: runs an experiment's run list in parallel, one line per finished run in
//! `results.jsonl`, resumable and shardable.
//!
//! Crash safety: only the main thread writes `results.jsonl`; each line is one `write` of a
//! complete JSON object and its newline, followed by `sync_data`. A `kill -9` can therefore
//! leave at most a final line without its newline; readers ignore such a line and `--resume`
//! cuts it off before appending, so a resumed batch ends with exactly the uninterrupted set.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use sortie_engine::metrics::RunReport;
use sortie_systems::{RunOptions, simulate};

use crate::experiment::{Plan, RunKey, RunSpec};

/// Run-level metrics every result line carries (aggregated over the run's UAVs).
pub const RUN_METRICS: &[&str] = &[
    "success",
    "arrived_fraction",
    "path_length",
    "arrival_time_s",
    "min_clearance",
    "min_separation",
    "crashes",
    "global_smoothness",
    "local_smoothness",
    "yaw_rate_changes",
    "sim_time_s",
    "bake_wall_s",
    "run_wall_s",
    "plan_wall_s",
    "replan_mean_wall_s",
];

/// Whether `name` is a metric a report can tabulate.
pub fn is_known_metric(name: &str) -> bool {
    RUN_METRICS.contains(&name) || name.strip_prefix("pm.").is_some_and(|s| !s.is_empty())
}

/// One line of `results.jsonl`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ResultLine {
    pub experiment: String,
    pub scenario: String,
    pub scenario_name: String,
    pub variant: String,
    pub seed: u64,
    pub sortie_version: String,
    /// `ok`, `fault` (the run stopped early) or `failed` (it could not run).
    pub status: String,
    #[serde(default)]
    pub error: Option<String>,
    /// Run-level metrics by name (sorted); `null` where undefined (no UAV arrived, …).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The full report (per UAV), for anything the table does not show.
    #[serde(default)]
    pub report: Option<serde_json::Value>,
    /// Per-iteration series planners reported (e.g. `pso_best_length`), for convergence plots.
    #[serde(default)]
    pub curves: Vec<sortie_engine::metrics::PlannerCurve>,
}

impl ResultLine {
    pub fn key(&self) -> RunKey {
        RunKey { scenario: self.scenario.clone(), variant: self.variant.clone(), seed: self.seed }
    }
}

/// Aggregates a run's report into the run-level metrics.
/// Wall times (`*_wall_s`) are measured, not simulated: they differ between runs of a run.
pub fn run_metrics(
    r: &RunReport,
    bake_wall_s: f64,
    run_wall_s: f64,
    plan_wall_s: f64,
) -> BTreeMap<String, Option<f64>> {
    let n = r.uavs.len().max(1) as f64;
    let mean = |f: &dyn Fn(&sortie_engine::metrics::UavReport) -> Option<f64>| {
        let v: Vec<f64> = r.uavs.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let fold = |f: &dyn Fn(&sortie_engine::metrics::UavReport) -> Option<f64>, pick: fn(f64, f64) -> f64| {
        r.uavs.iter().filter_map(f).reduce(pick)
    };
    let arrived = r.uavs.iter().filter(|u| u.arrived).count() as f64;
    let crashes: u32 = r.uavs.iter().map(|u| u.metrics.crashes).sum();
    let mut m = BTreeMap::new();
    m.insert("success".into(), Some(if arrived == n && crashes == 0 { 1.0 } else { 0.0 }));
    m.insert("arrived_fraction".into(), Some(arrived / n));
    m.insert("path_length".into(), mean(&|u| Some(u.metrics.path_length)));
    m.insert("arrival_time_s".into(), mean(&|u| u.metrics.arrival_time_s));
    m.insert("min_clearance".into(), fold(&|u| u.metrics.min_clearance, f64::min));
    m.insert("min_separation".into(), fold(&|u| u.metrics.min_separation, f64::min));
    m.insert("crashes".into(), Some(f64::from(crashes)));
    m.insert("global_smoothness".into(), mean(&|u| Some(u.metrics.global_smoothness)));
    m.insert("local_smoothness".into(), fold(&|u| Some(u.metrics.local_smoothness), f64::max));
    m.insert("yaw_rate_changes".into(), mean(&|u| Some(u.metrics.yaw_rate_changes as f64)));
    m.insert("sim_time_s".into(), Some(r.sim_time_s));
    m.insert("bake_wall_s".into(), Some(bake_wall_s));
    m.insert("run_wall_s".into(), Some(run_wall_s));
    m.insert("plan_wall_s".into(), Some(plan_wall_s));
    // Per replan, for planners that report `replans` (summed over the fleet).
    let replans: f64 = r.planner_metrics.iter().filter(|p| p.name == "replans").map(|p| p.value).sum();
    m.insert("replan_mean_wall_s".into(), (replans > 0.0).then(|| plan_wall_s / replans));
    let mut planner: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for pm in &r.planner_metrics {
        planner.entry(pm.name.as_str()).or_default().push(pm.value);
    }
    for (name, v) in planner {
        m.insert(format!("pm.{name}"), Some(v.iter().sum::<f64>() / v.len() as f64));
    }
    m
}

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

/// Reads the complete lines of a results file (a torn last line is ignored).
pub fn read_results(path: &Path) -> std::io::Result<Vec<ResultLine>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut out = Vec::new();
    for (n, line) in bytes[..complete].lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let parsed: ResultLine = serde_json::from_str(&line).map_err(|e| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("{}:{}: not a result line: {e}", path.display(), n + 1),
            )
        })?;
        out.push(parsed);
    }
    Ok(out)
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
        status: "failed".into(),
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
            line.metrics = run_metrics(
                &result.report,
                result.bake_wall.as_secs_f64(),
                result.run_wall.as_secs_f64(),
                result.plan_wall.as_secs_f64(),
            );
            line.report = serde_json::to_value(&result.report).ok();
            line.curves = result.curves.clone();
            line.status = if result.fault.is_some() { "fault".into() } else { "ok".into() };
            line.error = result.fault.map(|f| f.to_string());
            if let (Some(dir), Some(bytes)) = (record_dir, result.replay) {
                let path = dir.join(format!("{}.mcap", file_stem(run)));
                if let Err(e) = crate::output::write_atomically(&path, &bytes) {
                    line.status = "failed".into();
                    line.error = Some(format!("cannot write replay {}: {e}", path.display()));
                }
            }
        }
    }
    line
}

/// Runs the batch. `progress(done, total, failed)` is called on the main thread.
pub fn run_batch(
    plan: &Plan,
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
    crate::output::write_atomically(&opts.out.join("experiment.ron"), plan.text.as_bytes())?;
    truncate_torn_tail(&results)?;
    let done: BTreeSet<RunKey> = read_results(&results)?.iter().map(ResultLine::key).collect();
    let record_dir = opts.record.then(|| opts.out.join("replays"));
    if let Some(d) = &record_dir {
        std::fs::create_dir_all(d)?;
    }

    let mine: Vec<&RunSpec> = plan.runs.iter().filter(|r| opts.shard.is_none_or(|s| s.owns(r))).collect();
    let todo: Vec<&RunSpec> = mine.iter().copied().filter(|r| !done.contains(&r.key())).collect();
    let mut summary = BatchSummary { total: mine.len(), skipped: mine.len() - todo.len(), ..Default::default() };

    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&results)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| std::io::Error::other(format!("thread pool: {e}")))?;
    let (tx, rx) = mpsc::channel::<ResultLine>();
    let experiment = plan.experiment.name.clone();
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
            if line.status != "ok" {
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
