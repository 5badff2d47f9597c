//! `sortie export`: a batch's results as flat files a data tool reads with no normalisation.
//!
//! - `runs.csv`: one row per run: its key, status, error and whose failure it was (`run` or
//!   `environment`), then every run metric (one column each, empty where undefined).
//! - `uavs.csv`: one row per run and UAV: the key, the UAV's id, planner and status, its flight
//!   metrics, then every planner figure (`pm.<name>` columns).
//! - `metrics.csv`: every metric's unit, meaning, direction, aggregation and flight flag.
//! - an SQLite database (rusqlite, bundled SQLite) with the schema in [`SCHEMA`]: the
//!   experiment, runs, run metrics, UAVs, planner figures and curves. It is built in memory.
//!
//! Everything is in run-key order, so the files are a function of the result set. They are
//! one set: `sortie export` writes them into a fresh folder and swaps it in whole
//! ([`crate::output::OutputSet`]), so the export folder never holds files of two exports.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use rusqlite::{Connection, params};
use sortie_engine::metrics::{PlannerMetric, RunReport, UavReport};

use crate::results::ResultLine;

/// The SQLite schema (also the documentation of the database).
pub const SCHEMA: &str = "
-- One row: the experiment the runs belong to.
CREATE TABLE experiment (name TEXT NOT NULL, text TEXT NOT NULL);
-- One row per metric: its unit (SI symbol, empty for counts and ratios), meaning, which way
-- is better (lower | higher | neither), how a run aggregates its UAVs (min | max | mean | sum |
-- count) and whether it is a flight metric (1: NULL for a run that faulted or failed).
CREATE TABLE metrics (
    name TEXT PRIMARY KEY, unit TEXT NOT NULL, meaning TEXT NOT NULL, better TEXT NOT NULL,
    aggregate TEXT NOT NULL, flight INTEGER NOT NULL
);
-- One row per run.
CREATE TABLE runs (
    run_id INTEGER PRIMARY KEY,      -- position in run-key order
    scenario TEXT NOT NULL,          -- path relative to the experiment file
    scenario_name TEXT NOT NULL,
    variant TEXT NOT NULL,           -- `base` or `axis=value,...`; then (added) one column per axis
    seed INTEGER NOT NULL,
    status TEXT NOT NULL,            -- ok | fault | failed
    error TEXT,
    failure TEXT,                    -- run | environment (whose failure it was); NULL when ok
    sortie_version TEXT NOT NULL
);
-- Run-level metrics (see `sortie report`); NULL where undefined.
CREATE TABLE run_metrics (run_id INTEGER NOT NULL REFERENCES runs, metric TEXT NOT NULL, value REAL);
-- One row per UAV of a run, with its flight metrics.
CREATE TABLE uavs (
    run_id INTEGER NOT NULL REFERENCES runs, uav_id INTEGER NOT NULL, planner TEXT NOT NULL,
    status TEXT NOT NULL, arrived INTEGER NOT NULL, path_length REAL, arrival_time_s REAL,
    min_clearance REAL, min_separation REAL, crashes INTEGER, global_smoothness REAL,
    local_smoothness REAL, yaw_rate_changes INTEGER
);
-- Figures planners report per UAV (`pm.<name>` in experiments).
CREATE TABLE planner_metrics (run_id INTEGER NOT NULL REFERENCES runs, uav_id INTEGER NOT NULL, name TEXT NOT NULL, value REAL);
-- Per-iteration series (e.g. PSO's best length); NULL where the iteration has no value.
CREATE TABLE curves (run_id INTEGER NOT NULL REFERENCES runs, uav_id INTEGER NOT NULL, name TEXT NOT NULL, iteration INTEGER NOT NULL, value REAL);
";

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("SQLite: {0}")]
    Sqlite(#[from] rusqlite::Error),
}

/// A CSV field, quoted when it holds a comma, a quote or a newline.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_owned() }
}

/// A CSV number; empty when undefined.
pub(crate) fn csv_value(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// The run's key columns: scenario, scenario_name, variant, seed.
fn key_fields(l: &ResultLine) -> String {
    format!("{},{},{},{}", csv_field(&l.scenario), csv_field(&l.scenario_name), csv_field(&l.variant), l.seed)
}

fn report_of(line: &ResultLine) -> Option<RunReport> {
    line.report.as_ref().and_then(|r| serde_json::from_value(r.clone()).ok())
}

fn status_name(line: &ResultLine) -> String {
    serde_json::to_value(line.status).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// A UAV's flight metrics as exported: undefined (empty, NULL) for a run that did not fly,
/// and where the value is not finite (it never came near anything).
struct FlightFields {
    path_length: Option<f64>,
    arrival_time_s: Option<f64>,
    min_clearance: Option<f64>,
    min_separation: Option<f64>,
    crashes: Option<f64>,
    global_smoothness: Option<f64>,
    local_smoothness: Option<f64>,
    yaw_rate_changes: Option<f64>,
}

impl FlightFields {
    fn of(line: &ResultLine, u: &UavReport) -> Self {
        let flew = line.flew();
        let m = &u.metrics;
        let f = |v: Option<f64>| v.filter(|x| flew && x.is_finite());
        Self {
            path_length: f(Some(m.path_length)),
            arrival_time_s: f(m.arrival_time_s),
            min_clearance: f(m.min_clearance),
            min_separation: f(m.min_separation),
            crashes: f(Some(f64::from(m.crashes))),
            global_smoothness: f(Some(m.global_smoothness)),
            local_smoothness: f(Some(m.local_smoothness)),
            yaw_rate_changes: f(Some(m.yaw_rate_changes as f64)),
        }
    }
}

/// The planner figures of a run's report that exist for it: a run that did not fly has
/// none of the figures declared `flight`.
fn planner_figures<'a>(line: &ResultLine, r: &'a RunReport) -> impl Iterator<Item = &'a PlannerMetric> {
    let flew = line.flew();
    r.planner_metrics.iter().filter(move |p| flew || !crate::results::is_flight_metric(&format!("pm.{}", p.name)))
}

/// `metrics.csv`: every metric the results can hold, with its unit, meaning, which way is
/// better, how a run aggregates its UAVs and whether it is a flight metric (undefined for a
/// run that did not fly).
pub fn metrics_csv() -> String {
    let mut s = String::from("metric,unit,meaning,better,aggregate,flight\n");
    for (name, d) in crate::results::all_decls() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            csv_field(&name),
            csv_field(d.unit),
            csv_field(d.meaning),
            d.better.as_str(),
            d.aggregate.as_str(),
            u8::from(d.flight)
        );
    }
    s
}

/// The variant axes of `lines`, in first-seen order, each with the column it gets in
/// `runs.csv` and the SQLite `runs` table: its own name, or `axis.<name>` where that name is
/// already a column (`seed`, a metric).
pub fn axis_columns(lines: &[ResultLine], taken: &BTreeSet<&str>) -> Vec<(String, String)> {
    let mut axes: Vec<(String, String)> = Vec::new();
    for l in lines {
        for (axis, _) in crate::tables::parse_variant(&l.variant) {
            if !axes.iter().any(|(a, _)| *a == axis) {
                let column = if taken.contains(axis.as_str()) { format!("axis.{axis}") } else { axis.clone() };
                axes.push((axis, column));
            }
        }
    }
    axes
}

/// The fixed columns of `runs.csv` before the axes.
const RUN_COLUMNS: [&str; 7] = ["scenario", "scenario_name", "variant", "seed", "status", "error", "failure"];

/// `runs.csv`: the run's key and status, one column per variant axis (its value in the
/// run's label; empty where the run's variant has no such axis), then one per metric.
pub fn runs_csv(lines: &[ResultLine]) -> String {
    let metrics: BTreeSet<&String> = lines.iter().flat_map(|l| l.metrics.keys()).collect();
    let taken: BTreeSet<&str> = RUN_COLUMNS.iter().copied().chain(metrics.iter().map(|m| m.as_str())).collect();
    let axes = axis_columns(lines, &taken);
    let mut s = RUN_COLUMNS.join(",");
    for (_, column) in &axes {
        let _ = write!(s, ",{}", csv_field(column));
    }
    for m in &metrics {
        let _ = write!(s, ",{}", csv_field(m));
    }
    s.push('\n');
    for l in lines {
        let failure = l.failure_kind().map(|k| k.to_string()).unwrap_or_default();
        let _ =
            write!(s, "{},{},{},{failure}", key_fields(l), status_name(l), csv_field(l.error.as_deref().unwrap_or("")));
        let values = crate::tables::parse_variant(&l.variant);
        for (axis, _) in &axes {
            let v = values.iter().find(|(a, _)| a == axis).map_or("", |(_, v)| v.as_str());
            let _ = write!(s, ",{}", csv_field(v));
        }
        for m in &metrics {
            let _ = write!(s, ",{}", csv_value(l.metrics.get(*m).copied().flatten()));
        }
        s.push('\n');
    }
    s
}

/// `uavs.csv`.
pub fn uavs_csv(lines: &[ResultLine]) -> String {
    let reports: Vec<Option<RunReport>> = lines.iter().map(report_of).collect();
    let figures: BTreeSet<&str> =
        reports.iter().flatten().flat_map(|r| r.planner_metrics.iter().map(|p| p.name.as_str())).collect();
    let mut s = String::from(
        "scenario,scenario_name,variant,seed,uav_id,planner,status,arrived,path_length,arrival_time_s,min_clearance,\
         min_separation,crashes,global_smoothness,local_smoothness,yaw_rate_changes",
    );
    for f in &figures {
        let _ = write!(s, ",pm.{f}");
    }
    s.push('\n');
    for (l, r) in lines.iter().zip(&reports) {
        let Some(r) = r else { continue };
        for u in &r.uavs {
            let m = FlightFields::of(l, u);
            let status = serde_json::to_value(u.status).ok().and_then(|v| v.as_str().map(str::to_owned));
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                key_fields(l),
                u.id,
                u.planner,
                status.unwrap_or_default(),
                u8::from(u.arrived),
                csv_value(m.path_length),
                csv_value(m.arrival_time_s),
                csv_value(m.min_clearance),
                csv_value(m.min_separation),
                csv_value(m.crashes),
                csv_value(m.global_smoothness),
                csv_value(m.local_smoothness),
                csv_value(m.yaw_rate_changes)
            );
            for f in &figures {
                let v = planner_figures(l, r).find(|p| p.uav_id == u.id && p.name == *f).map(|p| p.value);
                let _ = write!(s, ",{}", csv_value(v));
            }
            s.push('\n');
        }
    }
    s
}

/// The SQLite database's bytes.
pub fn sqlite(lines: &[ResultLine], experiment_name: &str, experiment_text: &str) -> Result<Vec<u8>, ExportError> {
    let mut db = Connection::open_in_memory()?;
    db.execute_batch(SCHEMA)?;
    let tx = db.transaction()?;
    tx.execute("INSERT INTO experiment VALUES (?1, ?2)", params![experiment_name, experiment_text])?;
    // One column per variant axis, as in runs.csv: a number where the label's value is one.
    let fixed: BTreeSet<&str> =
        ["run_id", "scenario", "scenario_name", "variant", "seed", "status", "error", "failure", "sortie_version"]
            .into();
    let axes = axis_columns(lines, &fixed);
    for (_, column) in &axes {
        tx.execute(&format!("ALTER TABLE runs ADD COLUMN \"{}\"", column.replace('"', "\"\"")), [])?;
    }
    for (name, d) in crate::results::all_decls() {
        tx.execute(
            "INSERT INTO metrics VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![name, d.unit, d.meaning, d.better.as_str(), d.aggregate.as_str(), d.flight],
        )?;
    }
    for (run_id, l) in lines.iter().enumerate() {
        let run_id = run_id as i64;
        tx.execute(
            "INSERT INTO runs (run_id, scenario, scenario_name, variant, seed, status, error, failure, sortie_version) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
            params![
                run_id,
                l.scenario,
                l.scenario_name,
                l.variant,
                l.seed as i64,
                status_name(l),
                l.error,
                l.failure_kind().map(|k| k.to_string()),
                l.sortie_version
            ],
        )?;
        let values = crate::tables::parse_variant(&l.variant);
        for (axis, column) in &axes {
            let Some((_, v)) = values.iter().find(|(a, _)| a == axis) else { continue };
            let sql = format!("UPDATE runs SET \"{}\" = ?1 WHERE run_id = ?2", column.replace('"', "\"\""));
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => tx.execute(&sql, params![x, run_id])?,
                _ => tx.execute(&sql, params![v, run_id])?,
            };
        }
        for (metric, value) in &l.metrics {
            tx.execute("INSERT INTO run_metrics VALUES (?1, ?2, ?3)", params![run_id, metric, value])?;
        }
        let Some(r) = report_of(l) else { continue };
        for u in &r.uavs {
            let m = FlightFields::of(l, u);
            let status = serde_json::to_value(u.status).ok().and_then(|v| v.as_str().map(str::to_owned));
            tx.execute(
                "INSERT INTO uavs VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)",
                params![
                    run_id,
                    u.id,
                    u.planner,
                    status,
                    u.arrived,
                    m.path_length,
                    m.arrival_time_s,
                    m.min_clearance,
                    m.min_separation,
                    m.crashes,
                    m.global_smoothness,
                    m.local_smoothness,
                    m.yaw_rate_changes
                ],
            )?;
        }
        for p in planner_figures(l, &r) {
            tx.execute(
                "INSERT INTO planner_metrics VALUES (?1, ?2, ?3, ?4)",
                params![run_id, p.uav_id, p.name, p.value],
            )?;
        }
        for c in &l.curves {
            for (i, v) in c.values.iter().enumerate() {
                tx.execute(
                    "INSERT INTO curves VALUES (?1, ?2, ?3, ?4, ?5)",
                    params![run_id, c.uav_id, c.name, i as i64, v],
                )?;
            }
        }
    }
    tx.commit()?;
    Ok(db.serialize(rusqlite::MAIN_DB)?.to_vec())
}

/// Seconds since the Unix epoch as a UTC `YYYY-MM-DD HH:MM:SS` (the proleptic Gregorian
/// calendar; Howard Hinnant's days-to-civil algorithm).
pub fn utc_timestamp(unix_s: u64) -> String {
    let (days, secs) = ((unix_s / 86_400) as i64, unix_s % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02}", secs / 3600, secs / 60 % 60, secs % 60)
}

/// The experiment as OMPL benchmark logs, one per scenario (an OMPL "experiment"), each
/// variant a planner configuration and each seed a run, so that OMPL's own
/// `ompl_benchmark_statistics` turns them into the database Planner Arena loads. Every run
/// metric is a REAL property (dots become underscores); `time` is the planning wall time
/// (bake + replans) and `solved` is `success`. Undefined values are written `nan`, which the
/// script stores as NULL.
/// `started`: when the batch began (UTC, `YYYY-MM-DD HH:MM:SS`), for the logs' "Starting at"
/// line; unknown, the epoch.
pub fn ompl_logs(lines: &[ResultLine], experiment: &str, started: Option<&str>) -> Vec<(String, String)> {
    let mut scenarios: Vec<&str> = lines.iter().map(|l| l.scenario_name.as_str()).collect();
    scenarios.sort_unstable();
    scenarios.dedup();
    let token = |s: &str| s.chars().map(|c| if c.is_whitespace() { '_' } else { c }).collect::<String>();
    let mut out = Vec::new();
    for scenario in scenarios {
        let runs: Vec<&ResultLine> = lines.iter().filter(|l| l.scenario_name == scenario).collect();
        let metrics: BTreeSet<&String> = runs.iter().flat_map(|l| l.metrics.keys()).collect();
        let mut variants: Vec<&str> = runs.iter().map(|l| l.variant.as_str()).collect();
        variants.sort_unstable();
        variants.dedup();
        let mut s = String::new();
        let _ = writeln!(s, "sortie version {}", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(s, "Experiment {}", token(&format!("{experiment}/{scenario}")));
        let _ = writeln!(s, "Running on sortie");
        let _ = writeln!(s, "Starting at {}", started.unwrap_or("1970-01-01 00:00:00"));
        let _ = writeln!(s, "<<<|\nsortie experiment {experiment}, scenario {scenario}\n|>>>");
        let _ = writeln!(s, "0 is the random seed");
        // The runs' wall-time limit (`--run-timeout`); 0 where none is known (in-process runs,
        // lines of earlier builds).
        let limit = runs.iter().filter_map(|l| l.time_limit_s).fold(0.0, f64::max);
        let _ = writeln!(s, "{limit} seconds per run");
        let _ = writeln!(s, "0 MB per run");
        let total: f64 = runs
            .iter()
            .map(|l| {
                ["bake_wall_s", "run_wall_s"].iter().filter_map(|m| l.metrics.get(*m).copied().flatten()).sum::<f64>()
            })
            .sum();
        let _ = writeln!(s, "{total} seconds spent to collect the data");
        let _ = writeln!(s, "0 enum types");
        let _ = writeln!(s, "{} planners", variants.len());
        for variant in variants {
            let vr: Vec<&&ResultLine> = runs.iter().filter(|l| l.variant == variant).collect();
            let _ = writeln!(s, "{}", token(variant));
            let _ = writeln!(s, "0 common properties");
            let _ = writeln!(s, "{} properties for each run", metrics.len() + 3);
            let _ = writeln!(s, "time REAL\nsolved BOOLEAN\nseed INTEGER");
            for m in &metrics {
                let _ = writeln!(s, "{} REAL", m.replace('.', "_"));
            }
            let _ = writeln!(s, "{} runs", vr.len());
            for l in vr {
                let get = |m: &str| l.metrics.get(m).copied().flatten();
                let time = get("bake_wall_s").unwrap_or(0.0) + get("plan_wall_s").unwrap_or(0.0);
                let solved = u8::from(get("success") == Some(1.0));
                let _ = write!(s, "{time}; {solved}; {}; ", l.seed);
                for m in &metrics {
                    match get(m) {
                        Some(v) => {
                            let _ = write!(s, "{v}; ");
                        }
                        None => s.push_str("nan; "),
                    }
                }
                s.push('\n');
            }
            s.push_str(".\n");
        }
        out.push((format!("{}.log", token(scenario)), s));
    }
    out
}

#[cfg(test)]
mod timestamp_tests {
    use super::utc_timestamp;

    #[test]
    fn unix_seconds_become_utc_dates() {
        assert_eq!(utc_timestamp(0), "1970-01-01 00:00:00");
        assert_eq!(utc_timestamp(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(utc_timestamp(1_700_000_000), "2023-11-14 22:13:20");
        assert_eq!(utc_timestamp(4_107_542_399), "2100-02-28 23:59:59");
    }
}
