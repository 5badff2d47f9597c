//! `results.jsonl`: one line per finished run. The line type and its status, the run's
//! identity, the run-level metrics every line carries, and the one reader (which ignores a
//! torn last line, so a batch killed mid-write reads as the runs it finished).

use std::collections::BTreeMap;
use std::fmt;
use std::io::BufRead;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sortie_engine::metrics::{Aggregate, MetricDecl, PlannerCurve, RunReport, UavReport, find_decl};

/// What identifies a run across resumes and shards.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RunKey {
    pub scenario: String,
    pub variant: String,
    pub seed: u64,
}

impl fmt::Display for RunKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} [{}] seed {}", self.scenario, self.variant, self.seed)
    }
}

/// Run-level metrics every result line carries, each declared once (unit, meaning, which way
/// is better, how the run aggregates its UAVs, whether it describes a flight).
pub const RUN_METRICS: &[MetricDecl] = &[
    MetricDecl::new("success", "", "1 when every UAV arrived and none crashed, else 0 (0 for a run that failed)")
        .higher(),
    MetricDecl::new("arrived_fraction", "", "share of the UAVs that arrived").higher(),
    MetricDecl::new("path_length", "m", "distance flown, mean over the UAVs").lower().flight(),
    MetricDecl::new("arrival_time_s", "s", "sim time of arrival, mean over the UAVs that arrived").lower().flight(),
    MetricDecl::new("min_clearance", "m", "least distance from a body to an obstacle surface, over the UAVs")
        .higher()
        .min()
        .flight(),
    MetricDecl::new("min_separation", "m", "least distance between two bodies in flight").higher().min().flight(),
    MetricDecl::new("crashes", "", "crashes of the fleet").lower().sum().flight(),
    MetricDecl::new("global_smoothness", "rad/s", "paper 003 Definition 1 on the flown yaw rate, mean over the UAVs")
        .lower()
        .flight(),
    MetricDecl::new("local_smoothness", "rad/s", "paper 003 Definition 2 on the flown yaw rate, largest of the UAVs")
        .lower()
        .max()
        .flight(),
    MetricDecl::new("yaw_rate_changes", "", "paper 003's PT on the flown yaw rate, mean over the UAVs")
        .lower()
        .flight(),
    MetricDecl::new("sim_time_s", "s", "simulated time the run lasted"),
    MetricDecl::new("bake_wall_s", "s", "wall time of the planners' bake before tick 0").lower(),
    MetricDecl::new("run_wall_s", "s", "wall time of the ticks").lower(),
    MetricDecl::new("plan_wall_s", "s", "wall time planners spent planning during the ticks").lower(),
    MetricDecl::new(
        "plan_wall_critical_s",
        "s",
        "per tick the longest plan, summed: the planning time had each tick's plans (MPC groups, UAVs) run in parallel",
    )
    .lower(),
    MetricDecl::new("replan_mean_wall_s", "s", "wall time of one plan during the ticks, mean").lower(),
    MetricDecl::new("plan_wall_median_s", "s", "wall time of one plan during the ticks, median").lower(),
    MetricDecl::new("plan_wall_p95_s", "s", "wall time of one plan during the ticks, 95th percentile").lower(),
    MetricDecl::new("plan_wall_max_s", "s", "wall time of the longest plan during the ticks").lower(),
    MetricDecl::new("straight_line_length", "m", "start-to-goal distance, mean over the UAVs"),
];

/// The declaration of a metric an experiment names: a run metric, or `pm.<figure>`.
pub fn metric_decl(metric: &str) -> Option<&'static MetricDecl> {
    match metric.strip_prefix("pm.") {
        Some(figure) => sortie_systems::planners::all_metric_decls().into_iter().find(|d| d.name == figure),
        None => find_decl(RUN_METRICS, metric),
    }
}

/// Every metric the results can hold, by the name experiments use (run metrics, then
/// `pm.<figure>` sorted).
pub fn all_decls() -> Vec<(String, &'static MetricDecl)> {
    let run = RUN_METRICS.iter().map(|d| (d.name.to_owned(), d));
    run.chain(sortie_systems::planners::all_metric_decls().into_iter().map(|d| (format!("pm.{}", d.name), d))).collect()
}

/// A metric's name for people and its unit ("" for counts and ratios), from its declaration.
pub fn metric_label(metric: &str) -> (String, &'static str) {
    let unit = metric_decl(metric).map_or("", |d| d.unit);
    let base = metric.strip_prefix("pm.").unwrap_or(metric);
    let mut human = base.replace('_', " ");
    for suffix in [" wall s", " time s"] {
        if let Some(h) = human.strip_suffix(suffix) {
            human = format!("{h}{}", if suffix == " wall s" { " wall time" } else { " time" });
        }
    }
    if metric.starts_with("pm.") {
        human = format!("{human} (planner)");
    }
    (human, unit)
}

/// Whether a run with this status flew: a run that faulted or failed has no flight metrics.
pub fn flew(status: RunStatus) -> bool {
    status == RunStatus::Ok
}

/// Whether `metric` describes a flight (undefined for a run that did not fly).
pub fn is_flight_metric(metric: &str) -> bool {
    metric_decl(metric).is_some_and(|d| d.flight)
}

/// Whether `name` is a metric a report can tabulate: a run metric, or `pm.<figure>` for a
/// figure some registered planner reports.
pub fn is_known_metric(name: &str) -> bool {
    metric_decl(name).is_some()
}

/// Every metric name an experiment may use.
pub fn known_metrics() -> Vec<String> {
    let mut names: Vec<String> = RUN_METRICS.iter().map(|m| m.name.to_owned()).collect();
    names.extend(sortie_systems::planners::metric_names().iter().map(|m| format!("pm.{m}")));
    names
}

/// Every metric's unit (empty for counts and ratios), by its name in results (`pm.<name>`
/// for a planner's figures): what `sortie.load_results` attaches to its columns.
pub fn metric_units() -> std::collections::BTreeMap<String, String> {
    let mut units: std::collections::BTreeMap<String, String> =
        RUN_METRICS.iter().map(|m| (m.name.to_owned(), m.unit.to_owned())).collect();
    for d in sortie_systems::planners::all_metric_decls() {
        units.insert(format!("pm.{}", d.name), d.unit.to_owned());
    }
    units
}

/// "unknown metric `pm.final_lenght`; did you mean `pm.final_length`? …".
pub fn unknown_metric_message(name: &str) -> String {
    let known = known_metrics();
    let refs: Vec<&str> = known.iter().map(String::as_str).collect();
    format!("unknown metric `{name}`; did you mean {}? (known: {})", nearest(name, &refs), refs.join(", "))
}

/// The (up to three) names nearest `name` by edit distance, quoted: "`a`, `b` or `c`".
pub fn nearest(name: &str, known: &[&str]) -> String {
    let mut scored: Vec<(usize, &str)> = known.iter().map(|k| (edit_distance(name, k), *k)).collect();
    scored.sort();
    let best: Vec<String> = scored.iter().take(3).map(|(_, k)| format!("`{k}`")).collect();
    match best.len() {
        0 => "nothing".to_owned(),
        1 => best[0].clone(),
        n => format!("{} or {}", best[..n - 1].join(", "), best[n - 1]),
    }
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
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
    pub status: RunStatus,
    #[serde(default)]
    pub error: Option<String>,
    /// Whose failure a run that did not end `ok` was: `run` (the simulation failed, faulted,
    /// panicked or passed its memory limit: re-running gives the same) or `environment` (its
    /// process could not start or be limited, was killed from outside, or ran out of time:
    /// `--resume` runs it again). Absent on `ok` lines; lines of earlier builds lack it, and
    /// [`ResultLine::failure_kind`] reads their message instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<FailureKind>,
    /// Run-level metrics by name (sorted); `null` where undefined (no UAV arrived, …).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The full report (per UAV), for anything the table does not show.
    #[serde(default)]
    pub report: Option<serde_json::Value>,
    /// Per-iteration series planners reported (e.g. `pso_best_length`), for convergence plots.
    #[serde(default)]
    pub curves: Vec<PlannerCurve>,
    /// The wall-time limit the run had (`sortie batch --run-timeout`), s; absent for runs
    /// without one (`--in-process`) and on lines of earlier builds. OMPL's logs print it as
    /// "seconds per run".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
}

impl ResultLine {
    /// A line for a run that produced nothing (yet): status `failed`, `success` 0 and no
    /// other metric.
    pub fn failed(experiment: &str, scenario: &str, scenario_name: &str, variant: &str, seed: u64) -> Self {
        Self {
            experiment: experiment.to_owned(),
            scenario: scenario.to_owned(),
            scenario_name: scenario_name.to_owned(),
            variant: variant.to_owned(),
            seed,
            sortie_version: env!("CARGO_PKG_VERSION").to_owned(),
            status: RunStatus::Failed,
            error: None,
            failure: Some(FailureKind::Run),
            metrics: BTreeMap::from([("success".to_owned(), Some(0.0))]),
            report: None,
            curves: Vec::new(),
            time_limit_s: None,
        }
    }

    pub fn key(&self) -> RunKey {
        RunKey { scenario: self.scenario.clone(), variant: self.variant.clone(), seed: self.seed }
    }

    /// Whether the run flew (its status is `ok`): only such a run has flight metrics.
    pub fn flew(&self) -> bool {
        flew(self.status)
    }

    /// Whose failure this line records: `None` for an `ok` line. A line without the
    /// `failure` field (written before it existed) is classified by its message: the
    /// messages earlier builds wrote for a process that could not start (a memory limit above
    /// what the shell allows failed with "Operation not permitted"), a timeout, a lost process
    /// or a kill from outside are environment failures; anything else is the run's.
    pub fn failure_kind(&self) -> Option<FailureKind> {
        if self.status == RunStatus::Ok {
            return None;
        }
        if let Some(kind) = self.failure {
            return Some(kind);
        }
        let error = self.error.as_deref().unwrap_or("");
        let environment = [
            "cannot start the run's process",
            "timed out after",
            "lost the run's process",
            "the run's process died: killed (signal 9)",
            "cannot write replay",
        ];
        Some(if environment.iter().any(|m| error.starts_with(m)) { FailureKind::Environment } else { FailureKind::Run })
    }

    /// Makes the line honest about a run that did not fly: its flight metrics (run-level and
    /// planner figures declared `flight`) become undefined, and `success` is 0. Lines written
    /// by earlier builds are read through this too.
    pub fn drop_flight_metrics(&mut self) {
        if self.flew() {
            return;
        }
        for (name, value) in self.metrics.iter_mut() {
            if is_flight_metric(name) {
                *value = None;
            }
        }
        self.metrics.insert("success".into(), Some(0.0));
    }
}

/// Whose failure a run's failure was (`results.jsonl` spells it `run` or `environment`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FailureKind {
    /// The simulation itself: an invalid scenario, a fault, a panic, its memory limit.
    Run,
    /// Where it ran: the process could not start or be limited, a signal from outside, the
    /// time limit (`--run-timeout`), a replay that could not be written.
    Environment,
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FailureKind::Run => "run",
            FailureKind::Environment => "environment",
        })
    }
}

/// How many runs (each run's first line counts) did not end `ok`, by kind.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct FailureCounts {
    pub run: usize,
    pub environment: usize,
}

impl FailureCounts {
    pub fn total(&self) -> usize {
        self.run + self.environment
    }

    pub fn add(&mut self, kind: FailureKind) {
        match kind {
            FailureKind::Run => self.run += 1,
            FailureKind::Environment => self.environment += 1,
        }
    }

    /// "2 run failures, 1 environment failure".
    pub fn describe(&self) -> String {
        let plural = |n: usize, what: &str| format!("{n} {what} failure{}", if n == 1 { "" } else { "s" });
        format!("{}, {}", plural(self.run, "run"), plural(self.environment, "environment"))
    }
}

/// How a run went, as `results.jsonl` spells it (`ok`, `fault`, `failed`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// The run reached its end condition.
    Ok,
    /// A fault stopped the run early (non-finite state, a planner that could not plan).
    Fault,
    /// The run could not run (an override made the scenario invalid, a panic, a write error).
    Failed,
}

/// Wall-clock figures of a run: measured, not simulated, so they differ between repeats.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunTiming {
    pub bake_wall_s: f64,
    pub run_wall_s: f64,
    /// Time planners spent planning during the ticks, and how many plans that was.
    pub plan_wall_s: f64,
    pub plans: u64,
    /// Single plans' median, 95th percentile and maximum wall time, s.
    pub plan_quantiles_s: Option<(f64, f64, f64)>,
    /// Per tick the longest plan, summed, s (every plan of a tick in parallel).
    pub plan_critical_s: f64,
}

impl RunTiming {
    /// A finished run's wall times.
    pub fn of(result: &sortie_systems::RunResult) -> Self {
        Self {
            bake_wall_s: result.bake_wall.as_secs_f64(),
            run_wall_s: result.run_wall.as_secs_f64(),
            plan_wall_s: result.plan_wall.as_secs_f64(),
            plans: result.plans,
            plan_quantiles_s: result.plan_wall_quantiles,
            plan_critical_s: result.plan_critical.as_secs_f64(),
        }
    }
}

/// Aggregates a run's report into the run-level metrics.
pub fn run_metrics(r: &RunReport, timing: RunTiming) -> BTreeMap<String, Option<f64>> {
    let RunTiming { bake_wall_s, run_wall_s, plan_wall_s, plans, plan_quantiles_s, plan_critical_s } = timing;
    let n = r.uavs.len().max(1) as f64;
    let mean = |f: &dyn Fn(&UavReport) -> Option<f64>| {
        let v: Vec<f64> = r.uavs.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let fold =
        |f: &dyn Fn(&UavReport) -> Option<f64>, pick: fn(f64, f64) -> f64| r.uavs.iter().filter_map(f).reduce(pick);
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
    m.insert("plan_wall_critical_s".into(), Some(plan_critical_s));
    // Per plan timed during the ticks (summed over the fleet), for planners that replan.
    m.insert("replan_mean_wall_s".into(), (plans > 0).then(|| plan_wall_s / plans as f64));
    m.insert("plan_wall_median_s".into(), plan_quantiles_s.map(|q| q.0));
    m.insert("plan_wall_p95_s".into(), plan_quantiles_s.map(|q| q.1));
    m.insert("plan_wall_max_s".into(), plan_quantiles_s.map(|q| q.2));
    let mut planner: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for pm in &r.planner_metrics {
        planner.entry(pm.name.as_str()).or_default().push(pm.value);
    }
    // Each figure aggregates its UAVs as declared (a minimum stays a minimum); a name no
    // planner declares cannot be set (the debug build's report refuses it).
    let decls = sortie_systems::planners::all_metric_decls();
    for (name, v) in planner {
        let how = decls.iter().find(|d| d.name == name).map_or(Aggregate::Mean, |d| d.aggregate);
        m.insert(format!("pm.{name}"), how.of(v.iter().copied()));
    }
    m
}

/// The most bytes sortie reads from one results file: 10⁶ runs (the experiment limit,
/// `experiment::MAX_RUNS`) of 16 KiB each. Read line by line, so memory follows the lines kept.
pub const MAX_RESULTS_BYTES: u64 = 16 << 30;

/// The longest line of a results file (a run's line is a few KiB; its per-UAV metrics grow it).
pub const MAX_RESULT_LINE_BYTES: u64 = 16 << 20;

/// One line of a results file as read: its 1-based number and bytes (without the newline),
/// whether it ended with a newline, whether it was longer than [`MAX_RESULT_LINE_BYTES`] (then
/// `bytes` holds only its start) and its full length.
struct RawLine {
    number: usize,
    bytes: Vec<u8>,
    complete: bool,
    too_long: bool,
    len: u64,
}

/// A results file read line by line through the one opener (`sortie_engine::input`): a
/// regular file, at most [`MAX_RESULTS_BYTES`], no line held past [`MAX_RESULT_LINE_BYTES`].
struct ResultsReader<'a> {
    path: &'a Path,
    reader: std::io::BufReader<std::io::Take<std::fs::File>>,
    number: usize,
    total: u64,
}

impl<'a> ResultsReader<'a> {
    /// `None`: there is no such file.
    fn open(path: &'a Path) -> std::io::Result<Option<Self>> {
        match sortie_engine::input::open_bounded(path, MAX_RESULTS_BYTES, "a results file") {
            Ok(f) => Ok(Some(Self { path, reader: std::io::BufReader::new(f), number: 0, total: 0 })),
            Err(e) if e.is_not_found() => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    fn error(&self, line: usize, message: impl fmt::Display) -> std::io::Error {
        located(self.path, line, message)
    }

    fn next_line(&mut self) -> std::io::Result<Option<RawLine>> {
        use std::io::Read;
        let number = self.number + 1;
        let mut bytes = Vec::new();
        let n = (&mut self.reader)
            .take(MAX_RESULT_LINE_BYTES + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|e| self.error(number, e))? as u64;
        if n == 0 {
            return Ok(None);
        }
        let mut len = n;
        let mut complete = bytes.last() == Some(&b'\n');
        let too_long = !complete && n > MAX_RESULT_LINE_BYTES;
        if complete {
            bytes.pop();
            len -= 1;
        } else if too_long {
            // Skip the rest of the line without holding it.
            loop {
                let path = self.path;
                let buf = self.reader.fill_buf().map_err(|e| located(path, number, e))?;
                if buf.is_empty() {
                    break;
                }
                let (used, found) = match buf.iter().position(|&b| b == b'\n') {
                    Some(i) => (i + 1, true),
                    None => (buf.len(), false),
                };
                self.reader.consume(used);
                self.total += used as u64;
                len += used as u64 - u64::from(found);
                if found {
                    complete = true;
                    break;
                }
                if self.total > MAX_RESULTS_BYTES {
                    break;
                }
            }
        }
        self.total += n;
        if self.total > MAX_RESULTS_BYTES {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("{}: more than the {MAX_RESULTS_BYTES}-byte limit for a results file", self.path.display()),
            ));
        }
        self.number = number;
        Ok(Some(RawLine { number, bytes, complete, too_long, len }))
    }
}

/// An error at `path:line`.
fn located(path: &Path, line: usize, message: impl fmt::Display) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{}:{line}: {message}", path.display()))
}

/// What is wrong with a line's bytes before JSON sees them: too long, not UTF-8 (where), NUL bytes.
fn junk(line: &RawLine) -> Option<String> {
    if line.too_long {
        return Some(format!("a line of {} bytes, more than the {MAX_RESULT_LINE_BYTES}-byte limit", line.len));
    }
    if let Err(e) = std::str::from_utf8(&line.bytes) {
        // A torn line may end inside a character: only a bad byte before the end is junk.
        if line.complete || e.error_len().is_some() {
            let at = e.valid_up_to();
            return Some(format!("not UTF-8 text: invalid byte 0x{:02x} at byte {}", line.bytes[at], at + 1));
        }
    }
    let nuls = line.bytes.iter().filter(|&&b| b == 0).count();
    (nuls > 0).then(|| format!("{nuls} NUL byte(s) in a line of {} bytes", line.len))
}

/// Every line of a results file that parses, each run's first line only, and the lines
/// dropped: (1-based line number, why). A torn last line is dropped too. A missing file has
/// no lines; a file that is not a regular file, or past [`MAX_RESULTS_BYTES`], is an error.
pub fn salvage(path: &Path) -> std::io::Result<(Vec<ResultLine>, Vec<(usize, String)>)> {
    let (mut kept, mut dropped) = (Vec::new(), Vec::new());
    let Some(mut reader) = ResultsReader::open(path)? else { return Ok((kept, dropped)) };
    let mut seen = std::collections::BTreeSet::new();
    while let Some(raw) = reader.next_line()? {
        if let Some(why) = junk(&raw) {
            dropped.push((raw.number, why));
            continue;
        }
        if !raw.complete {
            dropped.push((raw.number, format!("torn last line ({} bytes, no newline)", raw.len)));
            continue;
        }
        if raw.bytes.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        match serde_json::from_slice::<ResultLine>(&raw.bytes) {
            Ok(mut line) if seen.insert(line.key()) => {
                line.drop_flight_metrics();
                kept.push(line);
            }
            Ok(line) => dropped.push((raw.number, format!("repeats run {}", line.key()))),
            Err(e) => dropped.push((raw.number, format!("not a result line: {e}"))),
        }
    }
    Ok((kept, dropped))
}

/// A results file's complete lines, and the torn last line skipped (its number and length),
/// if there was one.
#[derive(Debug, Default)]
pub struct ResultsFile {
    pub lines: Vec<ResultLine>,
    pub torn: Option<(usize, u64)>,
}

/// Reads the complete lines of a results file (a torn last line is ignored).
pub fn read_results(path: &Path) -> std::io::Result<Vec<ResultLine>> {
    Ok(read_results_file(path)?.lines)
}

/// Reads a results file: every complete line must be a result line (an error names
/// `file:line`); a torn last line (a batch killed mid-write: text, no newline) is skipped and
/// returned in [`ResultsFile::torn`]; a last line of junk (NUL bytes, not UTF-8, past
/// [`MAX_RESULT_LINE_BYTES`]) is an error. A missing file has no lines.
pub fn read_results_file(path: &Path) -> std::io::Result<ResultsFile> {
    let mut out = ResultsFile::default();
    let Some(mut reader) = ResultsReader::open(path)? else { return Ok(out) };
    const REPAIR: &str = "(`sortie batch EXPERIMENT --out DIR --repair` keeps every good line)";
    while let Some(raw) = reader.next_line()? {
        if let Some(why) = junk(&raw) {
            let place = if raw.complete { "" } else { " (the last line, no newline)" };
            return Err(reader.error(raw.number, format!("{why}{place} {REPAIR}")));
        }
        if !raw.complete {
            out.torn = Some((raw.number, raw.len));
            break;
        }
        if raw.bytes.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let mut parsed: ResultLine = serde_json::from_slice(&raw.bytes)
            .map_err(|e| reader.error(raw.number, format!("not a result line: {e} {REPAIR}")))?;
        parsed.drop_flight_metrics();
        out.lines.push(parsed);
    }
    Ok(out)
}

/// Whether `metric` is a censored time to an event, and then the metric that says a run saw
/// it, as the results name it: a planner metric's flag is its planner's (`pm.<flag>`) or, if
/// the run has none, the run metric `<flag>` (e.g. `success`).
pub fn event_flag(metric: &str) -> Option<Vec<String>> {
    let flag = metric_decl(metric)?.event?;
    Some(if metric.starts_with("pm.") { vec![format!("pm.{flag}"), flag.to_owned()] } else { vec![flag.to_owned()] })
}

/// One run's (time, event seen) for a censored `metric` whose event `flag` is [`event_flag`]'s.
pub fn event_sample(line: &ResultLine, metric: &str, flag: &[String]) -> Option<(f64, bool)> {
    let t = line.metrics.get(metric).copied().flatten()?;
    let seen = flag.iter().find_map(|f| line.metrics.get(f).copied().flatten());
    Some((t, seen.is_some_and(|v| v > 0.0)))
}
