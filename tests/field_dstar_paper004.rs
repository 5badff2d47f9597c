//! `field_dstar` against paper 004's scenarios, through the real pipeline (scenario → ECS →
//! replay): the course is flown without a crash, replanning as the radar finds obstacles;
//! the V reaches the goal with its formation error reported; FloodMax elects the highest id
//! and every state change is a replay event; a follower whose radio is dead falls back to
//! flying to its own goal; a leader whose radio fails is replaced by re-election; the
//! baselines fly the same course; the in-flight and formation experiments run on every seed.

use std::path::PathBuf;

use sortie_engine::replay::read::Replay;
use sortie_systems::{RunOptions, RunResult, Source, simulate};

fn scenario(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper004").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn run(origin: &str, text: &str) -> RunResult {
    let src = Source::from_text(origin, text).unwrap_or_else(|e| panic!("{}", e.report()));
    simulate(&src, &RunOptions::default(), &mut |_, _| {}).expect("runs")
}

/// The V scenario with UAV `id`'s planner given `args` (its first `FieldDStar()` after its id).
fn v_with(id: u32, args: &str) -> String {
    let base = scenario("v_formation.ron");
    let at = base.find(&format!("            id: {id},")).expect("UAV in the scenario");
    let (head, tail) = base.split_at(at);
    let text = format!("{head}{}", tail.replacen("planner: FieldDStar()", &format!("planner: FieldDStar({args})"), 1));
    assert_ne!(text, base);
    text
}

/// Runs `scenarios/experiments/NAME` in process on 2 threads; its results, the folder removed.
fn run_experiment(name: &str) -> Vec<sortie::results::ResultLine> {
    use sortie::batch::{BatchOptions, run_batch};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/experiments").join(name);
    let plan = sortie::experiment::RunList::load(&path).expect("experiment loads");
    let out =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-p004-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_batch(&plan, &BatchOptions::in_process(out.clone(), 2), &mut |_, _, _| {}).expect("batch runs");
    let lines = sortie::results::read_results(&out.join("results.jsonl")).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    lines
}

fn pm(r: &RunResult, uav: u32, name: &str) -> Option<f64> {
    r.report.planner_metrics.iter().find(|m| m.uav_id == uav && m.name == name).map(|m| m.value)
}

/// The replay's events as JSON values.
fn events(r: &RunResult) -> Vec<serde_json::Value> {
    let replay = Replay::parse(r.replay.as_ref().expect("recorded")).unwrap();
    replay
        .messages
        .iter()
        .filter(|m| m.topic == "/sortie/events")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect()
}

fn notes(r: &RunResult, uav: u32) -> Vec<String> {
    events(r)
        .into_iter()
        .filter(|e| e["uav_id"] == uav && e["kind"] == "note")
        .map(|e| e["text"].as_str().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn the_course_is_flown_without_a_crash_replanning_as_obstacles_appear() {
    let r = run("course.ron", &scenario("course.ron"));
    let u = &r.report.uavs[0];
    assert!(u.arrived && u.metrics.crashes == 0, "{:?}", r.report.outcome);
    let replans = pm(&r, 1, "replans").unwrap();
    assert!(replans >= 5.0, "the radar keeps finding obstacles: {replans} replans");
    let replan_events = events(&r).iter().filter(|e| e["kind"] == "replanned").count();
    assert_eq!(replan_events as f64, replans, "every replan is an event");
    assert!(pm(&r, 1, "expanded_nodes").unwrap() > 0.0);
    // The flown track's cost over the map is at least its length in cells (free cells cost
    // 1) and more where it cut through buffer zones (c/2 = 25 a cell).
    let cells = u.metrics.path_length / 5.0;
    let cost = pm(&r, 1, "path_cost").unwrap();
    assert!(cost >= cells - 1e-6 && cost.is_finite(), "cost {cost} for {cells} cells");
    // Expansions per plan are a planner curve, one value per plan; planning wall time is
    // measured outside the replay.
    let per_plan = r.curves.iter().find(|c| c.name == "expanded_per_plan").expect("expansions per plan");
    assert_eq!(per_plan.values.len() as f64, replans);
    let total: f64 = per_plan.values.iter().flatten().sum();
    assert_eq!(total, pm(&r, 1, "expanded_nodes").unwrap());
    assert!(r.plan_wall > std::time::Duration::ZERO && r.plan_wall <= r.run_wall);
}

#[test]
fn the_baselines_and_extraction_options_fly_the_same_course() {
    let base = scenario("course.ron");
    for search in ["search: DStarLite", "search: AStar", "extraction: StraightToS2", "extraction: Continuous"] {
        let text = base.replace("planner: FieldDStar()", &format!("planner: FieldDStar({search})"));
        assert_ne!(text, base);
        let r = run(search, &text);
        let u = &r.report.uavs[0];
        assert!(u.arrived && u.metrics.crashes == 0, "{search}: {:?}", r.report.outcome);
        assert!(pm(&r, 1, "replans").unwrap() >= 5.0, "{search}");
    }
}

#[test]
fn the_v_reaches_the_goal_and_reports_its_formation_error() {
    let r = run("v_formation.ron", &scenario("v_formation.ron"));
    for u in &r.report.uavs {
        assert!(u.arrived && u.metrics.crashes == 0, "UAV {}: {:?}", u.id, r.report.outcome);
    }
    for follower in [1, 2] {
        let rms = pm(&r, follower, "formation_error_rms").expect("formation error");
        let max = pm(&r, follower, "formation_error_max").unwrap();
        assert!(rms > 0.0 && rms <= max && max < 40.0, "UAV {follower}: rms {rms}, max {max}");
        assert_eq!(pm(&r, follower, "replans"), Some(0.0), "followers do not plan");
    }
    assert_eq!(pm(&r, 3, "formation_error_rms"), None, "the leader has no slot");
    // FloodMax over the complete network (D = 1): the highest id leads, decided at tick 1.
    assert_eq!(notes(&r, 3).first().map(String::as_str), Some("INIT → RUN (elected leader)"));
    for follower in [1, 2] {
        let n = notes(&r, follower);
        assert_eq!(n.first().map(String::as_str), Some("INIT → F_WAIT (leader is UAV 3)"));
        assert!(n.iter().any(|t| t == "F_WAIT → F_RUN"), "UAV {follower} got waypoints");
        assert!(n.iter().any(|t| t == "F_RUN → F_WAIT"), "UAV {follower} reached waypoints");
        assert!(n.iter().any(|t| t.ends_with("→ END")), "UAV {follower} ended");
    }
    assert!(pm(&r, 3, "replans").unwrap() >= 1.0);
}

#[test]
fn a_follower_that_never_hears_its_leader_flies_to_its_own_goal() {
    // UAV 1's receiver is dead: it hears neither the election nor any waypoint.
    let r = run("deaf follower", &v_with(1, "deaf: true"));
    for u in &r.report.uavs {
        assert!(u.arrived && u.metrics.crashes == 0, "UAV {}: {:?}", u.id, r.report.outcome);
    }
    // Hearing nobody, UAV 1 elects itself (FloodMax cannot tell a dead radio from being
    // alone), so it plans with its own radar map from the start.
    let n = notes(&r, 1);
    assert_eq!(n.first().map(String::as_str), Some("INIT → RUN (elected leader)"), "{n:?}");
    assert!(pm(&r, 1, "replans").unwrap() >= 1.0);
    // The others still hear UAV 1's election packets: 3 leads, 2 follows it.
    assert_eq!(notes(&r, 3).first().map(String::as_str), Some("INIT → RUN (elected leader)"));
    assert_eq!(notes(&r, 2).first().map(String::as_str), Some("INIT → F_WAIT (leader is UAV 3)"));
}

#[test]
fn a_follower_whose_leader_falls_silent_times_out_and_flies_alone() {
    // UAV 1 follows, but with a timeout shorter than the gaps between the leader's waypoint
    // packets: it gives up on the leader and takes the documented fallback.
    let r = run("impatient follower", &v_with(1, "leader_timeout: 0.05"));
    let n = notes(&r, 1);
    assert!(n.iter().any(|t| t.contains("flying to own goal")), "{n:?}");
    let u = r.report.uavs.iter().find(|u| u.id == 1).unwrap();
    assert!(u.arrived && u.metrics.crashes == 0, "{:?}", r.report.outcome);
}

#[test]
fn a_leader_whose_radio_fails_is_replaced_by_re_election() {
    // UAV 3 leads until its radio fails at 12 s; the followers re-elect.
    let base = scenario("v_formation.ron");
    let text = base
        .replace("planner: FieldDStar(buffer_cells: 3),", "planner: FieldDStar(buffer_cells: 3, radio_fails_at: 12.0),")
        .replace("planner: FieldDStar(),", "planner: FieldDStar(leader_loss: Reelect),");
    assert_eq!(text.matches("radio_fails_at").count(), 1);
    assert_eq!(text.matches("Reelect").count(), 2);
    let r = run("re-election", &text);
    for u in &r.report.uavs {
        assert!(u.arrived && u.metrics.crashes == 0, "UAV {}: {:?}", u.id, r.report.outcome);
    }
    assert!(notes(&r, 3).iter().any(|t| t.starts_with("radio failed")));
    // Both followers time out together, FloodMax runs again without UAV 3: 2 is the highest id.
    let n2 = notes(&r, 2);
    let n1 = notes(&r, 1);
    assert!(n2.iter().any(|t| t.ends_with("re-electing")) && n1.iter().any(|t| t.ends_with("re-electing")));
    assert!(n2.iter().any(|t| t == "INIT → RUN (elected leader)"), "{n2:?}");
    assert!(n1.iter().any(|t| t == "INIT → F_WAIT (leader is UAV 2)"), "{n1:?}");
    assert_eq!(pm(&r, 2, "elections"), Some(2.0));
    assert!(pm(&r, 2, "replans").unwrap() >= 1.0, "the new leader plans");
    // From the last word of UAV 3 to the new election: the 3 s timeout and two ticks.
    let gap = pm(&r, 2, "time_without_leader_s").unwrap();
    assert!((3.0..=3.5).contains(&gap), "{gap}");
    // UAV 1 is measured against its new leader's slot, so it has formation samples throughout.
    assert!(pm(&r, 1, "formation_error_rms").unwrap() > 0.0);
}

#[test]
fn the_formation_experiment_measures_drop_out_and_re_election_on_every_seed() {
    let lines = run_experiment("paper004_formation.ron");
    assert_eq!(lines.len(), 120, "2 drop-outs × 2 responses × 30 seeds");
    let value = |l: &sortie::results::ResultLine, m: &str| l.metrics.get(m).copied().flatten();
    for l in &lines {
        let k = l.key();
        assert!(value(l, "pm.formation_error_rms").is_some_and(|e| e > 0.0), "{k}: formation error measured");
        if l.variant == "dropout=leader_at_15s,on_loss=Reelect" {
            // Leader 1 election; each follower 2 (the start and the re-election), at least.
            assert!(value(l, "pm.elections").unwrap() >= 5.0 / 3.0 - 1e-9, "{k}");
            assert!(value(l, "pm.time_without_leader_s").unwrap() >= 3.0, "{k}: the timeout passes first");
        }
        if l.variant.ends_with("FlyAlone") {
            assert_eq!(value(l, "pm.elections"), Some(1.0), "{k}: nobody re-elects");
        }
    }
}

#[test]
fn the_in_flight_comparison_runs_every_search_on_every_seed() {
    let lines = run_experiment("paper004_searches.ron");
    assert_eq!(lines.len(), 150);
    let value = |l: &sortie::results::ResultLine, m: &str| l.metrics.get(m).copied().flatten();
    let planners = ["FieldDStar/Exact", "FieldDStar/StraightToS2", "FieldDStar/Continuous", "DStarLite", "AStar"];
    for planner in planners {
        let runs: Vec<_> = lines.iter().filter(|l| l.variant == format!("planner={planner}")).collect();
        assert_eq!(runs.len(), 30, "{planner}");
        for l in runs {
            assert_eq!(value(l, "success"), Some(1.0), "{}: {:?}", l.key(), l.error);
            assert!(value(l, "pm.replans").unwrap_or(0.0) >= 1.0, "{}", l.key());
            // The true map knows every cell the radar marked (a radar return lies on a
            // surface, in a cell the obstacle overlaps): the flight costs at least as much.
            let (truth, own) = (value(l, "pm.true_path_cost").unwrap(), value(l, "pm.path_cost").unwrap());
            assert!(truth >= own - 1e-9, "{}: true {truth} < own-map {own}", l.key());
        }
    }
    // Scored on the true map, the continuous extraction is cheaper than Algorithm 5's seed by
    // seed (paired over the 30 courses).
    let cost = |planner: &str| -> Vec<f64> {
        let mut runs: Vec<_> = lines.iter().filter(|l| l.variant == format!("planner={planner}")).collect();
        runs.sort_by_key(|l| l.seed);
        runs.iter().map(|l| value(l, "pm.true_path_cost").unwrap()).collect()
    };
    let pairs: Vec<(f64, f64)> = cost("FieldDStar/Continuous").into_iter().zip(cost("FieldDStar/Exact")).collect();
    let paired = sortie::stats::Paired::of(&pairs).unwrap();
    assert!(paired.ci95.unwrap().1 < 0.0 && paired.significant(), "{paired:?}");
}

#[test]
fn a_goal_at_the_start_node_is_one_leg_not_a_panic() {
    // Start (20, 100) and goal (22, 101) share the grid node (20, 100).
    let text = scenario("course.ron")
        .replace("goal: (x: 280, y: 100),", "goal: (x: 22, y: 101),")
        .replace("goal_tolerance: 4,", "goal_tolerance: 1,");
    let r = run("goal at the start node", &text);
    assert!(r.report.uavs[0].arrived, "{:?}", r.report.outcome);
}
