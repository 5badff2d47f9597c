//! `pso_dubins` against paper 000's claims, through the real pipeline: every seed of the
//! Table 5 experiment gives a collision-free path with clearance ≥ d_min, curvature within
//! 1/r_min, continuous heading, and the scenario's end poses; lengths fall stage by stage;
//! a placed flight is the baked curve, a tracked one keeps eq. (3)'s limits on every tick;
//! Dubins + PSO beats the paper's B-spline baseline with a paired 95 % CI; impossible
//! scenarios end with a clear error.

use std::path::{Path, PathBuf};
use std::process::Command;

use sortie::batch::{BatchOptions, run_batch};
use sortie::experiment::RunList;
use sortie::results::{ResultLine, RunStatus, read_results};
use sortie::stats::Paired;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run_experiment(name: &str) -> Vec<ResultLine> {
    let plan = RunList::load(&root().join("scenarios/experiments").join(name)).expect("experiment loads");
    let out =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-p000-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = BatchOptions::in_process(out.clone(), 2);
    run_batch(&plan, &opts, &mut |_, _, _| {}).expect("batch runs");
    read_results(&out.join("results.jsonl")).unwrap()
}

fn metric(l: &ResultLine, name: &str) -> f64 {
    l.metrics.get(name).copied().flatten().unwrap_or_else(|| panic!("{} has no {name}", l.key()))
}

/// ω_max and a_ω of the table-3 UAV (Table 6's defaults: 0.6 rad/s, 0.3 rad/s²).
const TURN_RATE_MAX: f64 = 0.6;
const TURN_ACCEL_MAX: f64 = 0.3;

#[test]
fn table5_dubins_paths_meet_every_constraint_on_every_seed() {
    let lines = run_experiment("paper000_table5.ron");
    assert_eq!(lines.len(), 450, "3 obstacle counts × 5 methods × 30 seeds");
    let dubins: Vec<&ResultLine> = lines.iter().filter(|l| l.variant.ends_with("method=DubinsPso")).collect();
    assert_eq!(dubins.len(), 90);
    // A plan the planner's own checks (bounds, clearance, curvature) pass is flown without
    // a crash; one that crashes was reported `infeasible` with `plan_feasible` 0 (the
    // B-spline and polyline baselines turn tighter than r_min and can overshoot the world).
    for l in &lines {
        if l.status == RunStatus::Ok && metric(l, "success") == 0.0 {
            assert_eq!(metric(l, "pm.plan_feasible"), 0.0, "{}: crashed on a plan reported feasible", l.key());
        }
    }
    assert!(
        lines.iter().any(|l| l.status == RunStatus::Ok && metric(l, "pm.plan_feasible") == 0.0),
        "the baselines' flaws are seen"
    );
    for l in dubins {
        let k = l.key();
        assert_eq!(l.status, RunStatus::Ok, "{k}: {:?}", l.error);
        assert_eq!(metric(l, "success"), 1.0, "{k}: arrived without a crash");
        assert_eq!(metric(l, "pm.plan_feasible"), 1.0, "{k}: the plan passes its own checks");
        assert!(
            metric(l, "pm.path_min_clearance") >= 5.0 - 1e-9,
            "{k}: clearance {}",
            metric(l, "pm.path_min_clearance")
        );
        assert!(metric(l, "pm.max_curvature") <= metric(l, "pm.curvature_limit") * (1.0 + 1e-9), "{k}: curvature");
        // Heading continuity: at 1 m spacing a curve of curvature ≤ 1/r_min turns ≤ 0.03 rad.
        assert!(metric(l, "pm.max_heading_jump") <= metric(l, "pm.curvature_limit") * 1.0 + 1e-6, "{k}: heading jump");
        for end in ["start", "end"] {
            assert!(metric(l, &format!("pm.{end}_position_error")) < 1e-6, "{k}: {end} position");
            assert!(metric(l, &format!("pm.{end}_heading_error")) < 1e-6, "{k}: {end} heading");
        }
        // Flown through eq. (3): every tick within ω_max and the turn-acceleration limit
        // (the figures are the flown poses' heading changes), near the curve all the way.
        assert!(metric(l, "pm.flown_max_turn_rate") <= TURN_RATE_MAX + 1e-9, "{k}: flown turn rate");
        assert!(metric(l, "pm.flown_max_turn_accel") <= TURN_ACCEL_MAX + 1e-9, "{k}: flown turn acceleration");
        let error = metric(l, "pm.tracking_error_max");
        assert!(error > 0.0 && error < 10.0, "{k}: tracking error {error}");
    }
    // The baselines fly too (they are compared, not dropped).
    assert!(lines.iter().all(|l| l.status == RunStatus::Ok), "every baseline run completes");
    // Table 5's direction against the paper's B-spline baseline (smoothing the raw RRT path),
    // at every obstacle count: Dubins + PSO shorter, the paired 95 % CI below zero.
    for count in [5, 10, 15] {
        let pairs: Vec<(f64, f64)> = lines
            .iter()
            .filter(|l| l.variant == format!("obstacles={count},method=DubinsPso"))
            .map(|l| {
                let raw = l.variant.replace("method=DubinsPso", "method=BSplineRaw");
                let b = lines.iter().find(|b| b.variant == raw && b.seed == l.seed).expect("paired run");
                (metric(l, "pm.final_length"), metric(b, "pm.final_length"))
            })
            .collect();
        let paired = Paired::of(&pairs).expect("30 pairs");
        assert_eq!(paired.n, 30);
        let (_, high) = paired.ci95.expect("a CI");
        assert!(high < 0.0 && paired.significant(), "{count} obstacles: {paired:?}");
    }
}

/// Runs the table-3 scenario over `seeds` seeds, flown one way.
fn run_table3_flown(flight: &str, seeds: u32) -> Vec<ResultLine> {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("sortie-p000-flight-{}-{flight}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = root().join("scenarios/paper000/table3.ron");
    let file = dir.join("experiment.ron");
    std::fs::write(
        &file,
        format!(
            r#"(name: "table3_{flight}", scenarios: [{scenario:?}], seeds: Range(start: 0, count: {seeds}),
               variants: [(path: "uavs[*].planner.PsoDubins.flight", values: ["{flight}"])],
               metrics: ["success", "path_length", "pm.rrt_length", "pm.pruned_length", "pm.final_length",
                         "pm.rrt_waypoints", "pm.pruned_waypoints", "pm.tracking_error_max", "pm.flown_max_turn_accel"])"#
        ),
    )
    .unwrap();
    let plan = RunList::load(&file).expect("experiment loads");
    let out = dir.join("out");
    let _ = std::fs::remove_dir_all(&out);
    run_batch(&plan, &BatchOptions::in_process(out.clone(), 2), &mut |_, _, _| {}).expect("batch runs");
    read_results(&out.join("results.jsonl")).unwrap()
}

#[test]
fn lengths_fall_stage_by_stage_and_a_placed_flight_is_the_bake() {
    for l in run_table3_flown("Placed", 10) {
        let k = l.key();
        assert!(metric(&l, "pm.rrt_length") >= metric(&l, "pm.pruned_length") - 1e-9, "{k}: RRT ≥ pruned");
        assert!(metric(&l, "pm.rrt_waypoints") >= metric(&l, "pm.pruned_waypoints"), "{k}");
        // Placed on the curve, 20 m/s × 0.1 s per tick, arriving within the 5 m tolerance.
        let (flown, baked) = (metric(&l, "path_length"), metric(&l, "pm.final_length"));
        assert!(flown <= baked + 1e-6 && flown >= baked - 5.0 - 2.0, "{k}: flown {flown} vs baked {baked}");
        assert!(metric(&l, "pm.tracking_error_max") < 1e-9, "{k}: placed means on the curve");
        // Placing ignores eq. (3)'s turn-acceleration limit: a Dubins arc starts at full rate.
        assert!(metric(&l, "pm.flown_max_turn_accel") > 10.0 * TURN_ACCEL_MAX, "{k}");
    }
}

#[test]
fn a_tracked_flight_keeps_the_limits_and_stays_near_the_curve() {
    for l in run_table3_flown("Tracked", 10) {
        let k = l.key();
        assert_eq!(metric(&l, "success"), 1.0, "{k}");
        assert!(metric(&l, "pm.flown_max_turn_accel") <= TURN_ACCEL_MAX + 1e-9, "{k}");
        let (flown, baked) = (metric(&l, "path_length"), metric(&l, "pm.final_length"));
        assert!((flown - baked).abs() <= 0.03 * baked, "{k}: flown {flown} vs baked {baked}");
        assert!(metric(&l, "pm.tracking_error_max") < 10.0, "{k}");
    }
}

fn run_scenario(name: &str, text: &str) -> (Option<i32>, String, PathBuf) {
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-impossible-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.ron"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(format!("{name}.mcap"));
    let o = Command::new(env!("CARGO_BIN_EXE_sortie")).arg("run").arg(&file).arg("--out").arg(&out).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned(), out)
}

fn events(replay: &Path) -> Vec<serde_json::Value> {
    let r = sortie_engine::replay::read::Replay::parse(&std::fs::read(replay).unwrap()).unwrap();
    assert!(r.outcome().unwrap().starts_with("fault"), "the replay is marked incomplete");
    r.messages
        .iter()
        .filter(|m| m.topic == "/sortie/events")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect()
}

#[test]
fn an_enclosed_goal_ends_the_bake_with_an_error_event_and_exit_1() {
    let (code, err, out) = run_scenario(
        "enclosed",
        r#"(name: "enclosed", world: (min: (0, 0), max: (1000, 1000)),
            obstacles: [Rect(min: (400, 400), max: (600, 420)), Rect(min: (400, 580), max: (600, 600)),
                        Rect(min: (400, 400), max: (420, 600)), Rect(min: (580, 400), max: (600, 600))],
            uavs: [(id: 1, start: (x: 50, y: 50), goal: (x: 500, y: 500), planner: PsoDubins(rrt_max_samples: 2000))])"#,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("pso_dubins") && err.contains("rrt: no path to the goal within 2000 samples"), "{err}");
    let ev = events(&out);
    assert!(ev.iter().any(|e| e["kind"] == "plan_status" && e["status"] == "failed_rrt"), "{ev:?}");
}

#[test]
fn a_turning_radius_too_large_for_the_corridor_ends_the_bake_with_an_error() {
    // Start and goal face opposite ways in a 200 m corridor; at 0.05 rad/s and 20 m/s the
    // turning radius is 400 m, so no Dubins curve fits inside the bounds.
    let (code, err, out) = run_scenario(
        "corridor",
        r#"(name: "corridor", world: (min: (0, 0), max: (1000, 200)),
            uavs: [(id: 1, start: (x: 100, y: 100, heading: 0), goal: (x: 900, y: 100, heading: 3.14159),
                    limits: (turn_rate_max: 0.05), planner: PsoDubins(particles: 20, iterations: 20))])"#,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("pso: no collision-free Dubins path with radius ≥ r_min = 400.0 m"), "{err}");
    assert!(events(&out).iter().any(|e| e["status"] == "failed_pso"));
}
