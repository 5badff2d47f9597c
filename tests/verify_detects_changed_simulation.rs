//! `sortie verify` must fail on a replay whose simulation does not follow from its embedded
//! scenario, and name the first diverging channel and tick.
//!
//! The altered replay is made the way a changed simulation would make it: the scenario text
//! embedded is the original, but the run flew a different cruise speed.

use std::process::Command;

use sortie_engine::replay::read::{Replay, first_divergence};
use sortie_systems::planners::PlannerConfig;
use sortie_systems::{RunOptions, Source, simulate};

#[test]
fn verify_names_channel_and_tick_of_a_changed_simulation() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/crash_wall.ron");
    let original = Source::from_file(&path).expect("scenario loads");
    let mut changed = original.clone();
    let PlannerConfig::Direct(p) = &mut changed.scenario.uavs[0].planner else { panic!("crash_wall flies `direct`") };
    p.cruise_speed += 1.0;
    let bytes = simulate(&changed, &RunOptions::default(), &mut |_, _| {}).unwrap().replay.unwrap();

    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-verify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("changed.mcap");
    std::fs::write(&file, &bytes).unwrap();

    let out = Command::new(env!("CARGO_BIN_EXE_sortie")).arg("verify").arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "verify must fail: {stderr}");
    assert!(stderr.contains("first diverging message"), "{stderr}");
    assert!(stderr.contains("on channel /"), "names the channel: {stderr}");
    assert!(stderr.contains("at tick "), "names the tick: {stderr}");

    // The library agrees on where. Both runs start at 10 m/s and accelerate at the 20 m/s²
    // limit (+2 m/s a tick), identically until the old cruise of 30 m/s at tick 10; cruise
    // 31 first shows in the state after tick 11.
    let good = simulate(&original, &RunOptions::default(), &mut |_, _| {}).unwrap().replay.unwrap();
    let d = first_divergence(&Replay::parse(&good).unwrap(), &Replay::parse(&bytes).unwrap(), Some(100_000_000));
    match d {
        Some(sortie_engine::replay::read::Divergence::Message { tick, .. }) => assert_eq!(tick, Some(11)),
        other => panic!("expected a message divergence, got {other:?}"),
    }
}
