//! The MPC's planning groups as data (issue 32: a Table 7 cell is evidence about Hybrid only
//! if Hybrid really groups): `group_count_mean` and `multi_group_fraction` per run, and the
//! `/mpc/groups` channel (`{"count", "groups"}` at the recording rate, for Foxglove's Plot
//! panel), agree with the strategy that made them; `/mpc/group_links` draws each group of two
//! or more (a line from its centre to each member), what `sortie plot` shows.

use sortie_systems::{RunOptions, Source, simulate};

/// Paper 000's crossing under `strategy`, 60 ticks.
fn crossing(strategy: &str) -> Source {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper000/mpc_cross.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("max_ticks: 1200", "max_ticks: 60").replace("Mpc()", &format!("Mpc(strategy: {strategy})"));
    assert!(text.contains("max_ticks: 60") && text.contains(strategy), "the scenario changed shape");
    Source::from_text("mpc_cross (60 ticks)", &text).unwrap()
}

/// The run's group metrics (equal for every UAV), the counts the channel carried and, per
/// `/mpc/group_links` update, its entities' line counts.
fn groups_of(strategy: &str) -> (f64, f64, Vec<u64>, Vec<Vec<usize>>) {
    let opts = RunOptions { seed: Some(5), threads: 1, record: true, replay_thread: false };
    let result = simulate(&crossing(strategy), &opts, &mut |_, _| {}).unwrap();
    let metric = |name: &str| -> f64 {
        let values: Vec<f64> =
            result.report.planner_metrics.iter().filter(|m| m.name == name).map(|m| m.value).collect();
        assert_eq!(values.len(), 4, "{name} for each of the four UAVs");
        assert!(values.iter().all(|v| *v == values[0]), "{name} is the fleet's: {values:?}");
        values[0]
    };
    let bytes = result.replay.unwrap();
    let links = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/mpc/group_links")
        .map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            assert_eq!(v["deletions"][0]["type"], 1, "each update replaces every group");
            v["entities"].as_array().unwrap().iter().map(|e| e["lines"].as_array().unwrap().len()).collect()
        })
        .collect();
    let counts = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/mpc/groups")
        .map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let count = v["count"].as_u64().unwrap();
            assert_eq!(v["groups"].as_array().map(|g| g.len() as u64), Some(count));
            count
        })
        .collect();
    (metric("group_count_mean"), metric("multi_group_fraction"), counts, links)
}

#[test]
fn the_group_metrics_and_channel_follow_the_strategy() {
    let (mean, multi, counts, links) = groups_of("Centralized");
    assert_eq!((mean, multi), (1.0, 0.0));
    assert!(!counts.is_empty() && counts.iter().all(|&c| c == 1), "{counts:?}");
    assert_eq!(links.len(), counts.len(), "one drawing per groups message");
    assert!(links.iter().all(|l| l == &vec![4]), "one group, a line to each of its four: {links:?}");
    let (mean, multi, counts, links) = groups_of("Distributed");
    assert_eq!((mean, multi), (4.0, 1.0), "every UAV its own group while all four fly");
    assert!(!counts.is_empty() && counts.iter().all(|&c| c == 4), "{counts:?}");
    assert!(links.iter().all(Vec::is_empty), "singletons draw nothing: {links:?}");
    let (mean, multi, counts, _) = groups_of("Hybrid");
    assert!((1.0..=4.0).contains(&mean) && (0.0..=1.0).contains(&multi), "{mean} {multi}");
    let channel_mean = counts.iter().sum::<u64>() as f64 / counts.len() as f64;
    assert!((channel_mean - mean).abs() <= 1.0, "channel {channel_mean} vs metric {mean}");
}
