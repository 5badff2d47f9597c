//! One run of a batch as a job: what it needs ([`WorkerJob`], serialisable for a child
//! process) and how it becomes its results line ([`execute`]), the same in process and in a
//! child. `batch` and `worker` both use this; neither imports the other's internals.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use sortie_systems::{RunOptions, Source, simulate};

use crate::results::{FailureKind, ResultLine, RunStatus, RunTiming, run_metrics};

/// One run, as the child needs it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WorkerJob {
    pub experiment: String,
    pub scenario_path: String,
    pub scenario_name: String,
    pub variant: String,
    pub seed: u64,
    /// The overridden scenario (origin, RON text), or why the overrides made it invalid.
    pub source: Result<(String, String), String>,
    pub record_dir: Option<PathBuf>,
    pub allow_large: bool,
    /// `--run-timeout`, s: the worker stops itself past it (and a margin) even when its
    /// parent is gone. Never reaches the simulation.
    #[serde(default)]
    pub timeout_s: Option<u64>,
}

impl WorkerJob {
    /// The line recorded when the run could not produce one, through its own fault.
    pub fn failed(&self, error: String) -> ResultLine {
        self.failed_as(FailureKind::Run, error)
    }

    /// The line recorded when the run could not produce one, saying whose failure it was.
    pub fn failed_as(&self, kind: FailureKind, error: String) -> ResultLine {
        let mut line =
            ResultLine::failed(&self.experiment, &self.scenario_path, &self.scenario_name, &self.variant, self.seed);
        line.error = Some(error);
        line.failure = Some(kind);
        line
    }
}

/// Executes one run of a validated scenario (never panics outward: a panic is a failed run).
/// `job.record_dir` is the replay file to write, when recording.
pub fn execute(job: &WorkerJob, src: &Source) -> ResultLine {
    let mut line = job.failed(String::new());
    line.error = None;
    let record = job.record_dir.as_deref();
    // The jobs fill the cores: a writer thread per run would only add the messages' crossing.
    let opts = RunOptions { seed: Some(job.seed), threads: 1, record: record.is_some(), replay_thread: false };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| simulate(src, &opts, &mut |_, _| {})));
    match outcome {
        Err(panic) => {
            let msg =
                panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
            line.error = Some(format!("panic: {}", msg.unwrap_or_else(|| "unknown".into())));
        }
        Ok(Err(e)) => line.error = Some(e.to_string()),
        Ok(Ok(result)) => {
            let timing = RunTiming::of(&result);
            line.metrics = run_metrics(&result.report, timing);
            // The floor every path length has: the mean start-to-goal distance of the fleet.
            let uavs = &src.scenario.uavs;
            let straight: f64 =
                uavs.iter().map(|u| libm::hypot(u.goal.x - u.start.x, u.goal.y - u.start.y)).sum::<f64>()
                    / uavs.len().max(1) as f64;
            line.metrics.insert("straight_line_length".into(), Some(straight));
            line.report = serde_json::to_value(&result.report).ok();
            line.curves = result.curves.clone();
            line.status = if result.fault.is_some() { RunStatus::Fault } else { RunStatus::Ok };
            line.failure = result.fault.is_some().then_some(FailureKind::Run);
            line.error = result.fault.map(|f| f.to_string());
            if let (Some(path), Some(bytes)) = (record, result.replay)
                && let Err(e) = crate::output::write_atomically(path, &bytes)
            {
                line.status = RunStatus::Failed;
                line.failure = Some(FailureKind::Environment);
                line.error = Some(format!("cannot write replay {}: {e}", path.display()));
            }
            line.drop_flight_metrics();
        }
    }
    line
}
