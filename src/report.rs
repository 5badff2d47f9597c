//! `sortie report`: merges result folders (the shards of one experiment, or several runs of
//! it) and tabulates per (scenario, variant): n, mean, std, min, max, success rate, and the
//! paper's number beside sortie's where the experiment gives one.
//!
//! The table is a pure function of the set of result lines: lines are de-duplicated by run
//! key and every sum runs in run-key order, so line order, `--jobs` and sharding cannot move
//! a digit.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::experiment::{Experiment, Reference};
use crate::results::{RUN_METRICS, ResultLine, RunKey, RunStatus, read_results_file};
use crate::results::{event_flag, event_sample};
pub use crate::stats::Summary;
use crate::tables::{LaidOut, PairedRow, lay_out, paired_rows, variant_key};

/// Metrics a report shows when the experiment names none: everything but wall times, which
/// differ from run to run by nature.
pub fn default_metrics() -> Vec<String> {
    RUN_METRICS.iter().filter(|m| !m.name.ends_with("_wall_s")).map(|m| m.name.to_owned()).collect()
}

/// One row: a metric of a group.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    pub scenario: String,
    pub variant: String,
    pub metric: String,
    pub runs: usize,
    pub failed: usize,
    pub success_rate: f64,
    pub stats: Option<Summary>,
    pub paper: Option<f64>,
    pub paper_source: Option<String>,
    /// sortie's mean / the paper's value.
    pub ratio: Option<f64>,
    /// Why the paper's value cannot be reached, when it cannot (a length below the
    /// straight-line distance from start to goal).
    pub paper_unreachable: Option<String>,
}

/// One flight metric of the UAVs that fly one planner, in a group where UAVs fly several.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PlannerRow {
    pub scenario: String,
    pub variant: String,
    pub planner: String,
    pub metric: String,
    /// Over every (run, UAV) of that planner.
    pub stats: Option<Summary>,
}

/// The per-UAV flight metrics a mixed fleet is reported by, planner by planner.
const UAV_METRICS: [&str; 6] =
    ["path_length", "arrival_time_s", "min_clearance", "crashes", "global_smoothness", "yaw_rate_changes"];

/// For every group whose UAVs fly more than one planner, each planner's UAVs summarised apart
/// (a fleet mean over different planners would describe none of them).
fn planner_rows(order: &[&(String, String)], groups: &BTreeMap<(String, String), Vec<&ResultLine>>) -> Vec<PlannerRow> {
    let mut out = Vec::new();
    for &key in order {
        let mut by: BTreeMap<String, BTreeMap<&str, Vec<f64>>> = BTreeMap::new();
        // A run that did not fly has no flight metrics, per UAV either.
        for line in groups[key].iter().filter(|l| l.flew()) {
            let Some(uavs) = line.report.as_ref().and_then(|r| r.get("uavs")).and_then(|u| u.as_array()) else {
                continue;
            };
            for u in uavs {
                let planner = u.get("planner").and_then(|p| p.as_str()).unwrap_or("?").to_owned();
                let values = by.entry(planner).or_default();
                for m in UAV_METRICS {
                    if let Some(v) = u.get(m).and_then(serde_json::Value::as_f64) {
                        values.entry(m).or_default().push(v);
                    }
                }
            }
        }
        if by.len() < 2 {
            continue;
        }
        for (planner, metrics) in by {
            for m in UAV_METRICS {
                out.push(PlannerRow {
                    scenario: key.0.clone(),
                    variant: key.1.clone(),
                    planner: planner.clone(),
                    metric: m.to_owned(),
                    stats: metrics.get(m).and_then(|v| Summary::of(v)),
                });
            }
        }
    }
    out
}

/// A merged report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub experiment: String,
    pub runs: usize,
    pub failed: usize,
    pub rows: Vec<Row>,
    /// Failure messages, by run.
    pub failures: Vec<(String, String)>,
    /// Per-planner flight metrics, for groups whose UAVs fly more than one planner.
    pub by_planner: Vec<PlannerRow>,
    /// Paired comparisons against the experiment's baseline variant.
    pub paired: Vec<PairedRow>,
    /// The experiment's tables, laid out as the paper prints them.
    pub tables: Vec<LaidOut>,
    /// Censored times to an event (metrics declared `time_to_event`), per group.
    pub survival: Vec<SurvivalRow>,
    /// Lines that repeat an earlier line's run (the first counts); reported, not tabulated.
    #[serde(skip)]
    pub duplicate_lines: usize,
    /// Per-run values behind each (scenario, variant, metric), in run-key order (for plots).
    #[serde(skip)]
    pub samples: BTreeMap<(String, String, String), Vec<f64>>,
    /// Every run's convergence curve per (curve name, scenario, variant), in run-key order;
    /// `None` where that run has no value at that iteration (e.g. still infeasible).
    #[serde(skip)]
    pub curves: BTreeMap<(String, String, String), Vec<Vec<Option<f64>>>>,
}

/// One group's censored time-to-event metric.
#[derive(Debug, Clone, Serialize)]
pub struct SurvivalRow {
    pub scenario: String,
    pub variant: String,
    pub metric: String,
    pub survival: crate::stats::Survival,
}

/// The survival summary of every censored metric of `metrics`, per group in `order`.
fn survival_rows(
    order: &[&(String, String)],
    groups: &BTreeMap<(String, String), Vec<&ResultLine>>,
    metrics: &[String],
) -> Vec<SurvivalRow> {
    let mut out = Vec::new();
    for metric in metrics {
        let Some(flag) = event_flag(metric) else { continue };
        let sample_of = |key: &(String, String)| -> Vec<(f64, bool)> {
            groups[key].iter().filter_map(|l| event_sample(l, metric, &flag)).collect()
        };
        for &key in order {
            let sample = sample_of(key);
            // One τ per scenario, the largest time any of its groups saw: restricted means
            // compare only over a common horizon.
            let tau = order
                .iter()
                .filter(|k| k.0 == key.0)
                .flat_map(|k| sample_of(k))
                .map(|(t, _)| t)
                .fold(f64::NEG_INFINITY, f64::max);
            if let Some(survival) = crate::stats::Survival::of(&sample, Some(tau)) {
                out.push(SurvivalRow {
                    scenario: key.0.clone(),
                    variant: key.1.clone(),
                    metric: metric.clone(),
                    survival,
                });
            }
        }
    }
    out
}

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{0}: no results.jsonl (is this a `sortie batch --out` folder?)")]
    NoResults(PathBuf),
    #[error("{0}: no such folder")]
    NoFolder(PathBuf),
    #[error("{0} and {1} are the same folder: list it once (its runs would count twice)")]
    SameFolder(PathBuf, PathBuf),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("{path}: {message}")]
    Experiment { path: PathBuf, message: String },
}

/// Reads and merges `dirs`.
/// The result lines of several folders, each run once (its first line), with the count of
/// repeats and the experiment (parsed, and its text) from the first folder that has one.
struct Merged {
    lines: BTreeMap<RunKey, ResultLine>,
    duplicate_lines: usize,
    experiment: Option<(Experiment, String)>,
}

fn merge(dirs: &[PathBuf]) -> Result<Merged, ReportError> {
    let mut merged = Merged { lines: BTreeMap::new(), duplicate_lines: 0, experiment: None };
    let mut seen: Vec<(PathBuf, &PathBuf)> = Vec::new();
    for dir in dirs {
        if !dir.exists() {
            return Err(ReportError::NoFolder(dir.clone()));
        }
        let canonical = std::fs::canonicalize(dir)?;
        if let Some((_, first)) = seen.iter().find(|(c, _)| *c == canonical) {
            return Err(ReportError::SameFolder((*first).clone(), dir.clone()));
        }
        seen.push((canonical, dir));
        let results = dir.join("results.jsonl");
        if !results.exists() {
            return Err(ReportError::NoResults(dir.clone()));
        }
        let file = read_results_file(&results)?;
        if let Some((n, bytes)) = file.torn {
            eprintln!("note: {}:{n}: skipped a torn last line ({bytes} bytes, no newline)", results.display());
        }
        for line in file.lines {
            match merged.lines.entry(line.key()) {
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(line);
                }
                std::collections::btree_map::Entry::Occupied(_) => merged.duplicate_lines += 1,
            }
        }
        if merged.experiment.is_none() {
            merged.experiment = load_experiment(&dir.join("experiment.ron"))?;
        }
    }
    Ok(merged)
}

/// The merged result lines in run-key order, and the experiment's (name, text) if known.
pub fn merged_lines(dirs: &[PathBuf]) -> Result<(Vec<ResultLine>, Option<(String, String)>), ReportError> {
    let m = merge(dirs)?;
    Ok((m.lines.into_values().collect(), m.experiment.map(|(e, text)| (e.name, text))))
}

pub fn build(dirs: &[PathBuf]) -> Result<Report, ReportError> {
    let Merged { lines, duplicate_lines, experiment } = merge(dirs)?;
    let experiment = experiment.map(|(e, _)| e);
    let metrics =
        experiment.as_ref().map(|e| e.metrics.clone()).filter(|m| !m.is_empty()).unwrap_or_else(default_metrics);
    let references: Vec<Reference> = experiment.as_ref().map(|e| e.reference.clone()).unwrap_or_default();
    let name = experiment
        .as_ref()
        .map(|e| e.name.clone())
        .or_else(|| lines.values().next().map(|l| l.experiment.clone()))
        .unwrap_or_default();

    // Group in run-key order; BTreeMap keys sort the groups.
    let mut groups: BTreeMap<(String, String), Vec<&ResultLine>> = BTreeMap::new();
    for line in lines.values() {
        groups.entry((line.scenario_name.clone(), line.variant.clone())).or_default().push(line);
    }
    // Rows in the order a reader expects: by scenario, then the variant axes (numbers as
    // numbers, other values in the experiment's order).
    let mut order: Vec<&(String, String)> = groups.keys().collect();
    order.sort_by(|a, b| {
        a.0.cmp(&b.0).then_with(|| {
            let (ka, kb) = (variant_key(experiment.as_ref(), &a.1), variant_key(experiment.as_ref(), &b.1));
            ka.iter().zip(&kb).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(a.1.cmp(&b.1))
        })
    });
    let paired = experiment.as_ref().map_or_else(Vec::new, |e| paired_rows(e, &groups, &order, &metrics));
    let by_planner = planner_rows(&order, &groups);
    let survival = survival_rows(&order, &groups, &metrics);
    let tables: Vec<LaidOut> = experiment
        .as_ref()
        .map(|e| e.tables.iter().flat_map(|t| lay_out(e, t, &groups, &references)).collect())
        .unwrap_or_default();
    let mut rows = Vec::new();
    let mut samples = BTreeMap::new();
    for &key in &order {
        let (scenario, variant) = key;
        let runs = &groups[key];
        let failed = runs.iter().filter(|l| l.status != RunStatus::Ok).count();
        let successes: f64 = runs.iter().map(|l| l.metrics.get("success").copied().flatten().unwrap_or(0.0)).sum();
        for metric in &metrics {
            let values: Vec<f64> = runs.iter().filter_map(|l| l.metrics.get(metric).copied().flatten()).collect();
            let paper =
                references.iter().find(|r| &r.scenario == scenario && &r.variant == variant && &r.metric == metric);
            let stats = Summary::of(&values);
            let straight = runs
                .iter()
                .filter_map(|l| l.metrics.get("straight_line_length").copied().flatten())
                .fold(f64::INFINITY, f64::min);
            let paper_unreachable = paper.filter(|p| metric.ends_with("length") && p.value < straight - 1e-9).map(|p| {
                format!(
                    "the paper's {} is below the straight-line distance {} from start to goal: no path is that short",
                    num(p.value),
                    num(straight)
                )
            });
            rows.push(Row {
                scenario: scenario.clone(),
                variant: variant.clone(),
                metric: metric.clone(),
                runs: runs.len(),
                failed,
                success_rate: successes / runs.len() as f64,
                ratio: match (&stats, paper) {
                    (Some(s), Some(p)) if p.value != 0.0 => Some(s.mean / p.value),
                    _ => None,
                },
                stats,
                paper: paper.map(|p| p.value),
                paper_source: paper.map(|p| p.source.clone()).filter(|s| !s.is_empty()),
                paper_unreachable,
            });
            samples.insert((scenario.clone(), variant.clone(), metric.clone()), values);
        }
    }
    // Every run's curve, by (curve name, scenario, variant), in run-key order.
    let mut curves: BTreeMap<(String, String, String), Vec<Vec<Option<f64>>>> = BTreeMap::new();
    for line in lines.values() {
        for c in &line.curves {
            curves
                .entry((c.name.clone(), line.scenario_name.clone(), line.variant.clone()))
                .or_default()
                .push(c.values.clone());
        }
    }
    let failures = lines
        .values()
        .filter(|l| l.status != RunStatus::Ok)
        .map(|l| {
            let error = l.error.clone().unwrap_or_else(|| format!("{:?}", l.status));
            // Say which failures `--resume` would run again.
            let error = match l.failure_kind() {
                Some(crate::results::FailureKind::Environment) => format!("(environment failure) {error}"),
                _ => error,
            };
            (l.key().to_string(), error)
        })
        .collect::<Vec<_>>();
    Ok(Report {
        experiment: name,
        runs: lines.len(),
        failed: failures.len(),
        rows,
        failures,
        by_planner,
        paired,
        tables,
        survival,
        duplicate_lines,
        samples,
        curves,
    })
}

fn load_experiment(path: &Path) -> Result<Option<(Experiment, String)>, ReportError> {
    let text =
        match sortie_engine::input::read_bounded(path, crate::experiment::experiment_bytes_max(), "an experiment") {
            Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
            Err(e) if e.is_not_found() => return Ok(None),
            Err(e) => return Err(std::io::Error::from(e).into()),
        };
    sortie_engine::scenario::parse_ron::<Experiment>(&path.display().to_string(), &text)
        .map(|e| Some((e, text)))
        .map_err(|e| ReportError::Experiment { path: path.to_owned(), message: e.report() })
}

/// A table value: 3 decimals, exponent form beyond 10⁶ or below 0.01. Magnitudes below 10⁻⁹
/// are rounding residue of sums (the spread of constant data comes out as 5.6·10⁻¹⁷, a
/// clearance of exactly 0 as 7.1·10⁻¹⁵), no metric's resolution: they print as 0.
fn num(v: f64) -> String {
    let v = if v.abs() < 1e-9 { 0.0 } else { v };
    if v == 0.0 || (v.abs() >= 0.01 && v.abs() < 1e6) { format!("{:.3}", v + 0.0) } else { format!("{v:.3e}") }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), num)
}

/// A merged report: the paper-shaped tables, the paired comparisons, then one table per
/// (scenario, variant) group.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {} — {} runs, {} failed\n", r.experiment, r.runs, r.failed);
    for t in &r.tables {
        laid_out_markdown(&mut s, t);
    }
    if !r.survival.is_empty() {
        survival_markdown(&mut s, &r.survival);
    }
    if !r.paired.is_empty() {
        paired_markdown(&mut s, &r.paired);
    }
    overview_markdown(&mut s, &r.rows);
    if !r.by_planner.is_empty() {
        let _ = writeln!(s, "\n## By planner (groups whose UAVs fly several planners; over every run and UAV)\n");
        let _ = writeln!(s, "| scenario | variant | planner | metric | n | mean ± 95 % CI | median [IQR] |");
        let _ = writeln!(s, "| --- | --- | --- | --- | ---: | ---: | ---: |");
        for row in &r.by_planner {
            let st = row.stats.as_ref();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                row.scenario,
                row.variant,
                row.planner,
                row.metric,
                st.map_or(0, |x| x.n),
                st.map_or_else(|| "—".to_owned(), mean_ci),
                st.map_or_else(|| "—".to_owned(), |x| format!("{} [{}, {}]", num(x.median), num(x.q1), num(x.q3)))
            );
        }
    }
    let mut current = None;
    for row in &r.rows {
        let group = (&row.scenario, &row.variant);
        if current != Some(group) {
            current = Some(group);
            let _ = writeln!(
                s,
                "\n## {} [{}] — {} runs, {} failed, success {:.0} %\n",
                row.scenario,
                row.variant,
                row.runs,
                row.failed,
                row.success_rate * 100.0
            );
            let _ = writeln!(
                s,
                "Flight metrics (†) cover the runs that flew: a run that faulted or failed counts in \
                 `success` and `failed` only; n is the runs each statistic covers.\n"
            );
            let _ = writeln!(
                s,
                "| metric | unit | n | mean ± 95 % CI | std | median [IQR] | min | max | paper | sortie / paper |"
            );
            let _ = writeln!(s, "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
        }
        let st = row.stats.as_ref();
        let paper = match (&row.paper, &row.paper_source) {
            (Some(v), Some(src)) => format!("{} ({src})", num(*v)),
            (Some(v), None) => num(*v),
            _ => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row.metric,
            if crate::results::is_flight_metric(&row.metric) { " †" } else { "" },
            crate::results::metric_label(&row.metric).1,
            st.map_or(0, |x| x.n),
            st.map_or_else(|| "—".to_owned(), mean_ci),
            opt(st.map(|x| x.std)),
            st.map_or_else(|| "—".to_owned(), |x| format!("{} [{}, {}]", num(x.median), num(x.q1), num(x.q3))),
            opt(st.map(|x| x.min)),
            opt(st.map(|x| x.max)),
            paper,
            opt(row.ratio)
        );
    }
    let impossible: Vec<&Row> = r.rows.iter().filter(|row| row.paper_unreachable.is_some()).collect();
    if !impossible.is_empty() {
        let _ = writeln!(s, "\n## References that no run can reach\n");
        for row in impossible {
            let why = row.paper_unreachable.as_deref().unwrap_or_default();
            let _ = writeln!(s, "- {} [{}] {}: {why}", row.scenario, row.variant, row.metric);
        }
    }
    if !r.failures.is_empty() {
        let _ = writeln!(s, "\n## Failures\n");
        for (run, why) in &r.failures {
            let _ = writeln!(s, "- {run}: {}", why.lines().next().unwrap_or(""));
        }
    }
    s
}

/// One table per metric across every group (scenario × variant), in the report's order: the
/// comparison a reader looks for first, which the per-group tables below spread over
/// sections. Only with two groups or more.
fn overview_markdown(s: &mut String, rows: &[Row]) {
    let groups: std::collections::BTreeSet<(&str, &str)> =
        rows.iter().map(|r| (r.scenario.as_str(), r.variant.as_str())).collect();
    if groups.len() < 2 {
        return;
    }
    let mut metrics: Vec<&str> = Vec::new();
    for row in rows {
        if !metrics.contains(&row.metric.as_str()) {
            metrics.push(&row.metric);
        }
    }
    let _ = writeln!(s, "\n## Overview: each metric across the groups");
    for metric in metrics {
        let unit = crate::results::metric_label(metric).1;
        let flight = if crate::results::is_flight_metric(metric) { " †" } else { "" };
        let unit = if unit.is_empty() { String::new() } else { format!(", {unit}") };
        let _ = writeln!(s, "\n### {metric}{flight}{unit}\n");
        let _ = writeln!(s, "| scenario | variant | n | mean ± 95 % CI | median [IQR] |");
        let _ = writeln!(s, "| --- | --- | ---: | ---: | ---: |");
        for row in rows.iter().filter(|r| r.metric == metric) {
            let st = row.stats.as_ref();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                row.scenario,
                row.variant,
                st.map_or(0, |x| x.n),
                st.map_or_else(|| "—".to_owned(), mean_ci),
                st.map_or_else(|| "—".to_owned(), |x| format!("{} [{}, {}]", num(x.median), num(x.q1), num(x.q3)))
            );
        }
    }
}

/// `mean ± half-width` of the 95 % CI (the mean alone for one run), both to the precision
/// the CI supports: the half-width to two significant digits and the mean to the same
/// decimal place (`70.99 ± 0.26`, `836.9 ± 51.7`, `1470 ± 120`); a CI of zero width (every
/// run the same) prints `± 0`.
fn mean_ci(x: &Summary) -> String {
    match x.ci95_half() {
        Some(h) if h.is_finite() && h > 1e-9 * x.mean.abs().max(1.0) => {
            let decimals = (1.0 - libm::floor(libm::log10(h))).clamp(0.0, 6.0) as usize;
            if x.mean.abs() >= 1e6 || (decimals == 6 && h < 1e-5) {
                format!("{} ± {}", num(x.mean), num(h))
            } else {
                format!("{:.decimals$} ± {:.decimals$}", x.mean + 0.0, h)
            }
        }
        Some(_) => format!("{} ± 0", num(x.mean)),
        None => num(x.mean),
    }
}

fn laid_out_markdown(s: &mut String, t: &LaidOut) {
    let title = if t.title.is_empty() { t.metric.clone() } else { format!("{} — {}", t.title, t.metric) };
    let _ = writeln!(s, "\n## {title} ({})\n", t.scenario);
    let censored = t.cells.iter().flatten().any(|c| c.survival.is_some());
    if censored {
        let _ = writeln!(
            s,
            "A censored time to an event: each cell is the Kaplan–Meier median [95 % CI] (\"> τ\" beyond the last time \
             seen) and how many of the runs saw the event, never a mean over censored values; beneath, the \
             paper's value and sortie's median / paper.\n"
        );
    } else {
        let _ =
            writeln!(s, "Each cell: mean ± 95 % CI half-width (n); beneath, the paper's value and sortie / paper.\n");
    }
    let _ = write!(s, "| {} \\ {} |", t.row_axis, t.column_axis);
    for c in &t.columns {
        let _ = write!(s, " {c} |");
    }
    let _ = writeln!(s, "\n|---|{}", "---:|".repeat(t.columns.len()));
    for (r, cells) in t.rows.iter().zip(&t.cells) {
        let _ = write!(s, "| {r} |");
        for cell in cells {
            let (ours, central) = match (&cell.survival, &cell.summary) {
                (Some(v), _) => {
                    let at = |t: Option<f64>| t.map_or_else(|| format!("> {}", num(v.tau)), num);
                    let text = format!(
                        "{} [{}, {}] ({} of {})",
                        at(v.median),
                        at(v.median_ci95.0),
                        at(v.median_ci95.1),
                        v.events,
                        v.n
                    );
                    (text, v.median)
                }
                (None, Some(x)) => (format!("{} (n = {})", mean_ci(x), x.n), Some(x.mean)),
                (None, None) => ("—".to_owned(), None),
            };
            let paper = match (cell.paper, central) {
                (Some(p), Some(x)) if p != 0.0 => format!("<br>paper {}, ×{:.3}", num(p), x / p),
                (Some(p), _) => format!("<br>paper {}", num(p)),
                _ => String::new(),
            };
            let _ = write!(s, " {ours}{paper} |");
        }
        let _ = writeln!(s);
    }
}

fn survival_markdown(s: &mut String, rows: &[SurvivalRow]) {
    let _ = writeln!(s, "\n## Times to an event (censored)\n");
    let _ = writeln!(
        s,
        "A run that never sees the event is censored at the time it stopped watching (τ), so a mean or a ratio of \
         these times would count τ as a time: the figures are the success rate (Wilson 95 % interval), the \
         Kaplan–Meier median (Brookmeyer–Crowley 95 % interval; \"> τ\" where the median or a bound is beyond the \
         last time seen) and the restricted mean up to τ (∫₀^τ S(t) dt).\n"
    );
    let _ = writeln!(
        s,
        "| scenario | variant | metric | runs | events | success [95 % CI] | KM median [95 % CI] | restricted mean (τ) |"
    );
    let _ = writeln!(s, "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |");
    for row in rows {
        let v = &row.survival;
        let beyond = || format!("> {}", num(v.tau));
        let at = |t: Option<f64>| t.map_or_else(beyond, num);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.0} % [{:.0}, {:.0}] | {} [{}, {}] | {} ({}) |",
            row.scenario,
            row.variant,
            row.metric,
            v.n,
            v.events,
            100.0 * v.success_rate,
            100.0 * v.success_ci95.0,
            100.0 * v.success_ci95.1,
            at(v.median),
            at(v.median_ci95.0),
            at(v.median_ci95.1),
            num(v.restricted_mean),
            num(v.tau)
        );
    }
}

fn paired_markdown(s: &mut String, rows: &[PairedRow]) {
    let _ = writeln!(s, "\n## Paired against {} (same seeds)\n", rows[0].baseline_axis_value());
    let _ = writeln!(
        s,
        "Difference = variant − baseline, seed by seed. Wilcoxon signed-rank test, two-sided (exact up to {} \
         non-zero pairs); a difference with p ≥ 0.05 is not significant.\n",
        crate::stats::EXACT_MAX
    );
    let _ = writeln!(
        s,
        "| scenario | variant | baseline | metric | pairs | mean difference [95 % CI] | below / equal / above | p | verdict | variant / baseline |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | --- | ---: |");
    for row in rows {
        let p = &row.paired;
        let diff = match p.ci95 {
            Some((lo, hi)) => format!("{} [{}, {}]", num(p.mean_diff), num(lo), num(hi)),
            None => num(p.mean_diff),
        };
        let verdict = match p.p_value {
            None if p.variant_constant && p.baseline_constant && p.mean_diff != 0.0 => {
                "deterministic: one value on every seed each side, no test".to_owned()
            }
            None => "no difference (every pair equal)".to_owned(),
            Some(_) if !p.significant() => "not significant".to_owned(),
            Some(_) if p.mean_diff < 0.0 => "significantly lower".to_owned(),
            Some(_) => "significantly higher".to_owned(),
        };
        let verdict = match (p.p_value.is_some(), p.variant_constant, p.baseline_constant) {
            (true, true, false) => {
                format!("{verdict} (the variant is the same on every seed: a test of the baseline's spread only)")
            }
            (true, false, true) => {
                format!("{verdict} (the baseline is the same on every seed: a test of the variant's spread only)")
            }
            _ => verdict,
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} / {} / {} | {} | {} | {} |",
            row.scenario,
            row.variant,
            row.baseline,
            row.metric,
            p.n,
            diff,
            p.below,
            p.equal,
            p.above,
            p.p_value.map_or_else(|| "—".to_owned(), |v| if v < 1e-3 { format!("{v:.1e}") } else { format!("{v:.3}") }),
            verdict,
            if event_flag(&row.metric).is_some() {
                "— (censored: see above)".to_owned()
            } else {
                p.ratio.map_or_else(|| "—".to_owned(), |r| format!("{r:.3}"))
            }
        );
    }
}

/// One CSV line per row.
pub fn csv(r: &Report) -> String {
    let mut s = String::from(
        "scenario,variant,metric,runs,failed,success_rate,n,mean,std,ci95_lo,ci95_hi,median,q1,q3,min,max,paper,ratio\n",
    );
    let (q, o) = (crate::export::csv_field, crate::export::csv_value);
    for row in &r.rows {
        let st = row.stats.as_ref();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            q(&row.scenario),
            q(&row.variant),
            q(&row.metric),
            row.runs,
            row.failed,
            row.success_rate,
            st.map_or(0, |x| x.n),
            o(st.map(|x| x.mean)),
            o(st.map(|x| x.std)),
            o(st.and_then(|x| x.ci95.map(|c| c.0))),
            o(st.and_then(|x| x.ci95.map(|c| c.1))),
            o(st.map(|x| x.median)),
            o(st.map(|x| x.q1)),
            o(st.map(|x| x.q3)),
            o(st.map(|x| x.min)),
            o(st.map(|x| x.max)),
            o(row.paper),
            o(row.ratio)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{Row, mean_ci, overview_markdown};
    use crate::stats::Summary;

    fn row(scenario: &str, variant: &str, metric: &str, values: &[f64]) -> Row {
        Row {
            scenario: scenario.into(),
            variant: variant.into(),
            metric: metric.into(),
            runs: values.len(),
            failed: 0,
            success_rate: 1.0,
            stats: Summary::of(values),
            paper: None,
            paper_source: None,
            ratio: None,
            paper_unreachable: None,
        }
    }

    /// The overview has one table per metric, each listing every group with its statistics;
    /// a single group gets none (its own table says it all).
    #[test]
    fn the_overview_has_one_table_per_metric_across_the_groups() {
        let rows = vec![
            row("a", "x=1", "success", &[1.0, 1.0]),
            row("a", "x=1", "path_length", &[10.0, 12.0]),
            row("a", "x=2", "success", &[0.0, 1.0]),
            row("a", "x=2", "path_length", &[20.0, 22.0]),
        ];
        let mut s = String::new();
        overview_markdown(&mut s, &rows);
        let success = s.find("### success").expect("a success table");
        let length = s.find("### path_length").expect("a path_length table");
        assert!(success < length, "in the report's order: {s}");
        let (first, second) = s.split_at(length);
        assert!(first.contains("| a | x=1 | 2 |") && first.contains("| a | x=2 | 2 |"), "{first}");
        assert!(
            second.contains("| a | x=1 | 2 | 11 ± 13 |") && second.contains("| a | x=2 | 2 | 21 ± 13 |"),
            "{second}"
        );
        let mut one = String::new();
        overview_markdown(&mut one, &rows[..2]);
        assert!(one.is_empty(), "one group: no overview");
    }

    /// The mean is printed to the decimal place of the CI's second significant digit, and a
    /// zero-width CI (float noise of equal values) as `± 0`, never `± 3.553e-15`.
    #[test]
    fn a_mean_is_printed_to_the_precision_its_interval_supports() {
        let of = |v: &[f64]| mean_ci(&Summary::of(v).expect("values"));
        assert_eq!(of(&[30.0; 30]), "30.000 ± 0");
        assert_eq!(of(&[0.1 + 0.2, 0.3, 0.30000000000000004]), "0.300 ± 0");
        assert_eq!(of(&[70.0, 71.0, 72.0, 71.5]), "71.1 ± 1.4", "t(3) · 0.854 / 2 = 1.36");
        assert_eq!(of(&[0.0101, 0.0102, 0.0103]), "0.01020 ± 0.00025");
        assert_eq!(of(&[1000.0, 1400.0, 1800.0]), "1400 ± 994", "no decimals past the units");
        assert_eq!(of(&[5.0]), "5.000");
    }
}
