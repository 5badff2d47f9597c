//! Results count only what was measured (issue 30): a run whose planner failed is a failure,
//! never a 0 m flight, in reports, paired tests, CSV, SQLite and OMPL logs; a run's minimum
//! planner metric is the least of its UAVs' values, not their mean; every unit comes from the
//! metric's declaration.
//!
//! Regression: a Mpc-vs-PsoDubins experiment whose one failed PSO-Dubins run reported
//! `path_length | n 5 | min 0.000`, and a 4-UAV MPC run whose `pm.centre_clearance_min` was
//! 4.47 m (the mean) while its worst UAV came within 2.95 m.

use std::path::PathBuf;

use sortie::results::{ResultLine, RunStatus, RunTiming, run_metrics};
use sortie_engine::components::FlightStatus;
use sortie_engine::metrics::{FlightMetrics, PlannerMetric, RunReport, UavReport};

fn uav(id: u32, planner: &str, path_length: f64, arrived: bool) -> UavReport {
    let metrics = FlightMetrics { path_length, min_clearance: 3.0, ..FlightMetrics::default() };
    let status = if arrived { FlightStatus::Arrived } else { FlightStatus::Flying };
    UavReport { id, planner: planner.into(), status, arrived, metrics: (&metrics).into() }
}

fn report(uavs: Vec<UavReport>, planner_metrics: Vec<PlannerMetric>) -> RunReport {
    RunReport {
        scenario: "s".into(),
        seed: 1,
        ticks: 10,
        sim_time_s: 1.0,
        outcome: "complete".into(),
        uavs,
        planner_metrics,
    }
}

fn pm(uav_id: u32, name: &str, value: f64) -> PlannerMetric {
    PlannerMetric { uav_id, name: name.into(), value }
}

/// A result line as a batch writes it, with `status`.
fn line(seed: u64, status: RunStatus, r: &RunReport) -> ResultLine {
    let mut l = ResultLine::failed("exp", "s.ron", "s", "base", seed);
    l.status = status;
    l.metrics = run_metrics(r, RunTiming::default());
    l.report = serde_json::to_value(r).ok();
    l
}

#[test]
fn a_minimum_planner_metric_is_the_least_of_the_uavs() {
    let r = report(
        (1..=4).map(|i| uav(i, "mpc", 100.0, true)).collect(),
        vec![
            pm(1, "centre_clearance_min", 5.2),
            pm(2, "centre_clearance_min", 2.95),
            pm(3, "centre_clearance_min", 4.9),
            pm(4, "centre_clearance_min", 4.83),
            pm(1, "status_infeasible", 2.0),
            pm(3, "status_infeasible", 1.0),
        ],
    );
    let m = run_metrics(&r, RunTiming::default());
    assert_eq!(m["pm.centre_clearance_min"], Some(2.95), "the worst UAV, not the mean (4.47)");
    assert_eq!(m["pm.status_infeasible"], Some(3.0), "a count of steps sums over the fleet");
}

fn results_dir(name: &str, lines: &[ResultLine]) -> PathBuf {
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-honest-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text: String = lines.iter().map(|l| serde_json::to_string(l).unwrap() + "\n").collect();
    std::fs::write(dir.join("results.jsonl"), text).unwrap();
    dir
}

/// Four flown runs and one whose planner failed (a fault at the bake): the fault line still
/// carries the 0 m an earlier build wrote, and no statistic may see it.
fn four_flights_and_a_failure() -> Vec<ResultLine> {
    let mut lines: Vec<ResultLine> = (1..=4)
        .map(|seed| {
            let r = report(vec![uav(1, "pso_dubins", 800.0 + seed as f64, true)], vec![pm(1, "final_length", 790.0)]);
            line(seed, RunStatus::Ok, &r)
        })
        .collect();
    let failed = report(
        vec![uav(1, "pso_dubins", 0.0, false)],
        vec![pm(1, "tracking_error_max", 0.0), pm(1, "rrt_waypoints", 0.0)],
    );
    let mut fault = line(5, RunStatus::Fault, &failed);
    // As written before issue 30: the flight metrics of a run that never flew, as zeros.
    fault.metrics = run_metrics(&failed, RunTiming::default());
    fault.error = Some("planner pso_dubins: no collision-free Dubins path".into());
    lines.push(fault);
    lines
}

#[test]
fn a_failed_run_is_absent_from_every_flight_statistic_of_a_report() {
    let dir = results_dir("report", &four_flights_and_a_failure());
    let report = sortie::report::build(&[dir]).unwrap();
    assert_eq!((report.runs, report.failed), (5, 1));
    let row = |metric: &str| report.rows.iter().find(|r| r.metric == metric).unwrap();
    let length = row("path_length");
    let stats = length.stats.as_ref().unwrap();
    assert_eq!(stats.n, 4, "the failed run is not a flight");
    assert!(stats.min > 800.0, "no 0 m flight: min {}", stats.min);
    assert_eq!((length.runs, length.failed), (5, 1));
    assert!((length.success_rate - 0.8).abs() < 1e-12, "the failure counts in success as 0");
    assert_eq!(row("success").stats.as_ref().unwrap().n, 5, "success covers every run");
    let md = sortie::report::markdown(&report);
    assert!(md.contains("| path_length † | m | 4 |"), "unit from the declaration, n = flights:\n{md}");
}

#[test]
fn a_failed_run_has_no_flight_values_in_csv_sqlite_or_ompl_logs() {
    let lines =
        sortie::results::read_results(&results_dir("export", &four_flights_and_a_failure()).join("results.jsonl"))
            .unwrap();
    let fault = lines.iter().find(|l| l.status == RunStatus::Fault).unwrap();
    assert_eq!(fault.metrics["path_length"], None, "read honestly whatever build wrote the line");
    assert_eq!(fault.metrics["success"], Some(0.0));

    let runs = sortie::export::runs_csv(&lines);
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "path_length").unwrap();
    let fault_row: Vec<&str> = runs.lines().find(|l| l.contains(",fault,")).unwrap().split(',').collect();
    assert_eq!(fault_row[col], "", "runs.csv: no 0 m flight");

    let uavs = sortie::export::uavs_csv(&lines);
    let header: Vec<&str> = uavs.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = uavs.lines().find(|l| l.starts_with("s.ron,s,base,5,")).unwrap().split(',').collect();
    for name in ["path_length", "crashes", "pm.tracking_error_max"] {
        let i = header.iter().position(|h| *h == name).unwrap();
        assert_eq!(row[i], "", "uavs.csv {name} of the failed run");
    }
    let i = header.iter().position(|h| *h == "pm.rrt_waypoints").unwrap();
    assert_eq!(row[i], "0", "a figure of the bake (not a flight metric) is kept");

    let logs = sortie::export::ompl_logs(&lines, "exp", None);
    let log = &logs[0].1;
    let properties: Vec<&str> =
        log.lines().skip_while(|l| *l != "seed INTEGER").skip(1).take_while(|l| l.ends_with(" REAL")).collect();
    let i = properties.iter().position(|p| *p == "path_length REAL").unwrap();
    let run5: Vec<&str> = log.lines().find(|l| l.split("; ").nth(2) == Some("5")).unwrap().split("; ").collect();
    assert_eq!(run5[1], "0", "OMPL: solved 0");
    assert_eq!(run5[3 + i], "nan", "OMPL: no fake length for the failed run");
    let metrics = sortie::export::metrics_csv();
    assert!(metrics.contains("\npath_length,m,"), "{metrics}");
    assert!(metrics.contains("\npm.centre_clearance_min,m,"));
    assert!(metrics.contains("\npm.separation_violations,,"), "a count has no unit");
    assert!(metrics.contains("\npm.path_length_km,km,"));
}

#[test]
fn units_come_from_the_declarations() {
    use sortie::results::metric_label;
    assert_eq!(metric_label("pm.separation_violations").1, "", "a count, not metres");
    assert_eq!(metric_label("pm.path_length_km").1, "km");
    assert_eq!(metric_label("pm.tracking_error_max").1, "m");
    assert_eq!(metric_label("pm.formation_error_rms").1, "m");
    assert_eq!(metric_label("arrival_time_s").1, "s");
}
