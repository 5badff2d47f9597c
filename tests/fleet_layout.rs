//! The fleet replay layout (`recording.layout`): what `Auto` chooses, and that the fleet
//! layout records the same state as the per-UAV layout, tick for tick, in its own channels.

use std::collections::BTreeMap;

use prost::Message as _;
use sortie_engine::replay::messages::{FleetState, UavState, UavStates};
use sortie_engine::replay::read::{ReadMessage, Replay};
use sortie_engine::scenario::PER_UAV_LAYOUT_MAX_UAVS;
use sortie_systems::scenes::benchmark_fleet;
use sortie_systems::{RunOptions, Source, simulate};

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn replay_of(src: &Source) -> Replay {
    let r = simulate(src, &RunOptions::default(), &mut |_, _| {}).expect("runs");
    Replay::parse(&r.replay.expect("recorded")).expect("parses")
}

fn count(replay: &Replay, topic: &str) -> usize {
    replay.messages.iter().filter(|m| m.topic == topic).count()
}

fn on<'a>(replay: &'a Replay, topic: &'a str) -> impl Iterator<Item = &'a ReadMessage> + 'a {
    replay.messages.iter().filter(move |m| m.topic == topic)
}

/// `fleet_grid` (72 UAVs, three circles that crash some) with `recording` set as given.
fn fleet_grid(recording: &str) -> Source {
    let text = std::fs::read_to_string(root().join("scenarios/fleet_grid.ron")).unwrap();
    let text = text.replacen("    dt: 0.1,", &format!("    dt: 0.1,\n    recording: {recording},"), 1);
    Source::from_text("fleet_grid", text).unwrap_or_else(|e| panic!("{}", e.report()))
}

#[test]
fn auto_records_per_uav_frames_up_to_64_uavs_and_the_fleet_above() {
    for (uavs, fleet) in [(PER_UAV_LAYOUT_MAX_UAVS as u32, false), (PER_UAV_LAYOUT_MAX_UAVS as u32 + 1, true)] {
        let replay = replay_of(&benchmark_fleet(uavs, 0, 1, 12));
        let per_uav = ["/tf", "/sortie/state"].map(|t| count(&replay, t));
        let columns = ["/sortie/fleet", "/fleet"].map(|t| count(&replay, t));
        if fleet {
            assert_eq!(per_uav, [0, 0], "{uavs} UAVs: no per-UAV frames or rows");
            // The initial state and 12 ticks; the view at ticks 0 and 10, and the last one.
            assert_eq!(columns, [13, 3], "{uavs} UAVs");
        } else {
            assert_eq!(per_uav, [13, 13], "{uavs} UAVs");
            assert_eq!(columns, [0, 0], "{uavs} UAVs: no fleet channels");
        }
    }
}

/// Both layouts of one run: the same numbers for every UAV at every recorded time, crashes
/// and arrivals included (`every_k_ticks: 3` makes status changes fall between recorded
/// ticks, when both layouts write the state at once).
#[test]
fn the_fleet_layout_records_the_per_uav_layouts_state_tick_for_tick() {
    let rows = |m: &ReadMessage| -> UavStates {
        if m.topic == "/sortie/fleet" {
            FleetState::decode(m.data.as_slice()).unwrap().to_rows().expect("columns of one length")
        } else {
            UavStates::decode(m.data.as_slice()).unwrap()
        }
    };
    let states = |replay: &Replay, topic: &str| -> BTreeMap<u64, (u64, Vec<UavState>)> {
        on(replay, topic).map(|m| (m.log_time, rows(m))).map(|(t, s)| (t, (s.tick, s.uavs))).collect()
    };
    let per_uav = replay_of(&fleet_grid("(layout: PerUav, every_k_ticks: 3)"));
    let fleet = replay_of(&fleet_grid("(layout: Fleet, every_k_ticks: 3)"));
    let (a, b) = (states(&per_uav, "/sortie/state"), states(&fleet, "/sortie/fleet"));
    assert!(a.len() > 50, "{} recorded states", a.len());
    assert!(a.keys().any(|t| (t / 100_000_000) % 3 != 0), "a status change off the recording rate is recorded");
    assert_eq!(a, b, "the layouts disagree about the state");
    for topic in ["/tf", "/trails", "/sortie/state"] {
        assert_eq!(count(&fleet, topic), 0, "the fleet layout writes nothing on {topic}");
    }
    // Same simulation: the same events and the same metrics, byte for byte.
    for topic in ["/sortie/events", "/sortie/metrics"] {
        let data = |r: &Replay| on(r, topic).map(|m| m.data.clone()).collect::<Vec<_>>();
        assert_eq!(data(&per_uav), data(&fleet), "{topic}");
    }
}

/// The view is the state it shows: every `/fleet` cloud is the `/sortie/fleet` state at its
/// time (x, y as f32, the status byte), published at the first recorded tick, every
/// `trail_every`-th after it and at the end.
#[test]
fn every_fleet_point_cloud_shows_the_fleet_state_at_its_time() {
    let replay = replay_of(&fleet_grid("(layout: Fleet, trail_every: 4)"));
    let states: BTreeMap<u64, FleetState> =
        on(&replay, "/sortie/fleet").map(|m| (m.log_time, FleetState::decode(m.data.as_slice()).unwrap())).collect();
    let mut times = Vec::new();
    for m in on(&replay, "/fleet") {
        let cloud = foxglove::messages::PointCloud::decode(m.data.as_slice()).unwrap();
        let state = &states[&m.log_time];
        assert_eq!(cloud.point_stride, 9);
        assert_eq!(cloud.data.len(), 9 * state.id.len());
        for (i, point) in cloud.data.chunks_exact(9).enumerate() {
            let f = |k: usize| f32::from_le_bytes(point[k..k + 4].try_into().unwrap());
            assert_eq!((f(0), f(4)), (state.x[i] as f32, state.y[i] as f32), "point {i} at {} ns", m.log_time);
            assert_eq!(i32::from(point[8]), state.status[i], "status of point {i}");
        }
        times.push(m.log_time / 100_000_000);
    }
    let last = *states.keys().last().unwrap() / 100_000_000;
    let mut expected: Vec<u64> = (0..=last).step_by(4).collect();
    if expected.last() != Some(&last) {
        expected.push(last);
    }
    assert_eq!(times, expected, "the view's ticks");
}
