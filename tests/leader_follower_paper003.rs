//! `leader_follower` against paper 003's scenarios, through the real pipeline (scenario →
//! ECS → replay): M1 converges with peak risk under ρ and far fewer, smaller yaw-rate changes
//! than M2; scenario (X)'s two dead ends do not hold M1; a threat found mid-arc makes M1
//! plan at once; the planner's PT/GS/LS count planning events as Definitions 1–2 do, and the
//! engine's flown measures agree with them where they must.

use std::path::PathBuf;

use sortie_systems::{RunOptions, RunResult, Source, simulate};

fn scenario(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper003").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn run_with(name: &str, args: &str) -> RunResult {
    let text = scenario(name).replacen("planner: LeaderFollower()", &format!("planner: LeaderFollower({args})"), 1);
    let src = Source::from_text(name, &text).unwrap_or_else(|e| panic!("{}", e.report()));
    simulate(&src, &RunOptions::default(), &mut |_, _| {}).expect("runs")
}

fn pm(r: &RunResult, name: &str) -> f64 {
    r.report.planner_metrics.iter().find(|m| m.uav_id == 1 && m.name == name).map(|m| m.value).expect(name)
}

/// Table II's direction on (I): both converge; M1 plans a handful of times, M2 every 22 s;
/// M1's GS and LS are a fraction of M2's; every peak risk is under ρ = 0.1.
#[test]
fn m1_is_smoother_than_m2_on_scenario_one() {
    let m1 = run_with("s01.ron", "");
    let m2 = run_with("s01.ron", "method: M2");
    for r in [&m1, &m2] {
        assert!(r.report.uavs[0].arrived && r.report.uavs[0].metrics.crashes == 0, "{:?}", r.report.uavs[0]);
        assert!(pm(r, "peak_risk") < 0.1, "peak risk {}", pm(r, "peak_risk"));
    }
    let flight_s = m2.report.uavs[0].metrics.arrival_time_s.expect("arrived");
    assert!((pm(&m2, "planning_times") - (flight_s / 22.0).ceil()).abs() <= 1.0, "M2 plans every 22 s");
    assert!(pm(&m1, "planning_times") * 5.0 < pm(&m2, "planning_times"));
    assert!(pm(&m1, "global_smoothness") * 3.0 < pm(&m2, "global_smoothness"));
    assert!(pm(&m1, "local_smoothness") * 3.0 < pm(&m2, "local_smoothness"));
    assert!(pm(&m1, "local_smoothness") <= std::f64::consts::PI / 30.0 + 1e-12, "|Δω| ≤ 2Ω");
}

/// Scenario (X): two U-shaped dead ends. M1 reaches the target with peak risk under ρ and
/// never falls back to "no admissible decision".
#[test]
fn m1_flies_past_both_dead_ends() {
    let r = run_with("s10.ron", "");
    let u = &r.report.uavs[0];
    assert!(u.arrived && u.metrics.crashes == 0, "{u:?}");
    assert!(pm(&r, "peak_risk") < 0.1);
    assert_eq!(pm(&r, "no_admissible"), 0.0);
    assert!(pm(&r, "planning_times") <= 30.0, "PT {}", pm(&r, "planning_times"));
}

/// §II.C: a threat detected mid-arc that blocks the line to the target makes M1 plan at
/// once (scenario (X)'s first dead end lies beyond the sensor range at the start).
#[test]
fn a_threat_found_mid_arc_triggers_a_planning_event() {
    let r = run_with("s10.ron", "");
    assert!(pm(&r, "threat_replans") >= 1.0);
}

/// Definitions 1–2 against the engine's flown measure: with ω constant between events and
/// changed within one tick, every flown change is a planning event's change (the engine
/// cannot count an event that keeps ω), and the largest change is the same.
#[test]
fn planning_event_smoothness_agrees_with_the_flown_yaw_rate() {
    let r = run_with("s02.ron", "");
    let m = &r.report.uavs[0].metrics;
    assert!(m.yaw_rate_changes as f64 <= pm(&r, "planning_times"));
    assert!(m.yaw_rate_changes >= 1);
    assert!(
        (m.local_smoothness - pm(&r, "local_smoothness")).abs() < 1e-9,
        "{} vs {}",
        m.local_smoothness,
        pm(&r, "local_smoothness")
    );
}

/// The seed moves only each threat's believed position: with the error set to 0, two seeds
/// fly the same flight, decision for decision.
#[test]
fn the_threat_position_error_is_the_only_random_input() {
    let exact = |seed: u64| {
        let text = scenario("s07.ron").replacen(
            "planner: LeaderFollower()",
            "planner: LeaderFollower(threat_position_error: 0)",
            1,
        );
        let src = Source::from_text("s07.ron", &text).unwrap();
        let opts = RunOptions { seed: Some(seed), record: false, ..RunOptions::default() };
        let r = simulate(&src, &opts, &mut |_, _| {}).expect("runs");
        let figures: Vec<(String, f64)> = r.report.planner_metrics.iter().map(|m| (m.name.clone(), m.value)).collect();
        (r.report.uavs[0].metrics.path_length, r.report.uavs[0].metrics.arrival_time_s, figures)
    };
    assert_eq!(exact(3), exact(4));
}

/// Scenario (V)'s cluster: the escaping M2 chooses its way round by flying both sides ahead
/// and arrives on every seed tried; with the fixed nearest-threat side (the ablation) it turns
/// back along the whole cluster at an inner gap and fewer runs arrive before the cap.
#[test]
fn the_escaping_m2_gets_round_scenario_five_s_cluster() {
    let arrived = |side: &str| {
        (0..6)
            .filter(|&seed| {
                let text = scenario("s05.ron").replacen(
                    "planner: LeaderFollower()",
                    &format!("planner: LeaderFollower(method: M2, m2_follow_side: {side})"),
                    1,
                );
                let src = Source::from_text("s05.ron", &text).unwrap_or_else(|e| panic!("{}", e.report()));
                let r = simulate(&src, &RunOptions { seed: Some(seed), ..RunOptions::default() }, &mut |_, _| {})
                    .expect("runs");
                r.report.uavs[0].arrived && r.report.uavs[0].metrics.crashes == 0
            })
            .count()
    };
    let (lookahead, nearest) = (arrived("Lookahead"), arrived("NearestThreat"));
    assert_eq!(lookahead, 6, "every seed arrives");
    assert!(nearest < lookahead, "the fixed side rule arrives on {nearest} of 6");
}
