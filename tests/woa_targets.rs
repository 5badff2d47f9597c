//! `woa`'s target drawn per seed (issue 34): `Woa(target: Drawn(within_moves: Some(20)))`
//! puts it on a free cell within 20 moves of a start cell, a different cell on different
//! seeds and the same cell on the same seed, and the UAVs arrive (Definition 3) where it was
//! drawn, not at the scenario's goal.

use sortie_systems::{RunOptions, Source, simulate};

/// Fig. 9's six UAVs with the target drawn within 20 moves (`aswoa_six_near.ron`).
fn near() -> Source {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper002/aswoa_six_near.ron");
    Source::from_text("aswoa_six_near", std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The drawn cell (from the planner's event), and the events' text.
fn drawn(seed: u64) -> ((i32, i32), String) {
    let opts = RunOptions { seed: Some(seed), threads: 1, record: true, replay_thread: false };
    let result = simulate(&near(), &opts, &mut |_, _| {}).unwrap();
    let bytes = result.replay.unwrap();
    let events: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/sortie/events")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    let text = serde_json::to_string(&events).unwrap();
    let detail = events
        .iter()
        .find(|e| e["status"] == "target")
        .and_then(|e| e["detail"].as_str())
        .unwrap_or_else(|| panic!("a target event: {text}"))
        .to_owned();
    let inner = detail.split('(').nth(1).and_then(|s| s.split(')').next()).unwrap();
    let mut xy = inner.split(", ").map(|v| v.parse::<i32>().unwrap());
    ((xy.next().unwrap(), xy.next().unwrap()), text)
}

#[test]
fn the_target_is_drawn_per_seed_within_its_moves() {
    // Start cells: (1..=3, 1..=2).
    let moves =
        |c: (i32, i32)| (1..=3).flat_map(|x| (1..=2).map(move |y| (c.0 - x).abs().max((c.1 - y).abs()))).min().unwrap();
    let cells: Vec<(i32, i32)> = (0..6).map(|s| drawn(s).0).collect();
    for c in &cells {
        assert!(moves(*c) >= 1 && moves(*c) <= 20, "cell {c:?} is {} moves from the nearest start", moves(*c));
    }
    let mut distinct = cells.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() >= 4, "six seeds drew {cells:?}");
    assert_eq!(drawn(3).0, cells[3], "a seed draws one cell");
}

#[test]
fn finders_arrive_at_the_drawn_target() {
    // A seed on which ASWOA finds: the engine's arrival (goal within R) agrees with the search.
    let (_, events) = (0..10).map(drawn).find(|(_, e)| e.contains("\"found\"")).expect("a find on one of ten seeds");
    assert!(events.contains("\"arrived\""), "a finder arrived at the drawn target: {events}");
}

#[test]
fn a_target_zero_moves_from_the_starts_is_refused_before_the_run() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper002/aswoa_six_near.ron"),
    )
    .unwrap();
    assert!(text.contains("within_moves: Some(20)"), "the scenario changed shape");
    let err = match Source::from_text("zero moves", text.replace("within_moves: Some(20)", "within_moves: Some(0)")) {
        Err(sortie_engine::scenario::ScenarioError::Invalid { issues, .. }) => {
            issues.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
        }
        Err(other) => other.to_string(),
        Ok(_) => String::new(),
    };
    assert!(err.contains("target.Drawn.within_moves") && err.contains("at least 1 move"), "{err}");
}
