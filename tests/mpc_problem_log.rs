//! The MPC's flight problem log (`MpcProblemLog`, issue 32: the IPOPT cross-check must also
//! run on the problems actually flown) is an observer: inserting it changes nothing in the
//! run, byte for byte, and it holds every group's problem of every tick, with the UAVs
//! outside the group and the world's edge that bind it.

use sortie_systems::planners::mpc::MpcProblemLog;
use sortie_systems::planners::mpc::crosscheck::export_flight;
use sortie_systems::{RunOptions, Simulation, Source};

/// Paper 000's crossing, Distributed (each UAV its own group, so the others are set), 60 ticks.
fn crossing() -> Source {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper000/mpc_cross.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("max_ticks: 1200", "max_ticks: 60").replace("Mpc()", "Mpc(strategy: Distributed)");
    assert!(text.contains("max_ticks: 60") && text.contains("strategy: Distributed"), "the scenario changed shape");
    Source::from_text("mpc_cross (60 ticks, Distributed)", &text).unwrap()
}

fn options() -> RunOptions {
    RunOptions { seed: Some(3), threads: 1, record: true, replay_thread: false }
}

/// The replay of a whole run, with or without the log inserted.
fn replay(source: &Source, log: bool) -> Vec<u8> {
    let mut sim = Simulation::new(source, &options()).unwrap();
    if log {
        sim.insert_observer(MpcProblemLog::default());
    }
    sim.run(&mut |_, _| {}).unwrap().replay.unwrap()
}

/// The log of a run stepped tick by tick.
fn logged(source: &Source) -> MpcProblemLog {
    let mut sim = Simulation::new(source, &options()).unwrap();
    sim.insert_observer(MpcProblemLog::default());
    sim.bake().unwrap();
    for _ in 0..60 {
        if sim.step().unwrap() {
            break;
        }
    }
    sim.take_observer::<MpcProblemLog>().expect("the log comes back")
}

#[test]
fn logging_the_flights_problems_changes_nothing_and_keeps_them_all() {
    let source = crossing();
    assert_eq!(replay(&source, false), replay(&source, true), "the replay changed when the problem log was inserted");
    let log = logged(&source);
    // Four UAVs, each its own group, every tick until they arrive (at most 60 ticks).
    assert!(log.problems.len() >= 4 * 30 && log.problems.len() <= 4 * 60, "{} problems", log.problems.len());
    assert!(log.problems.windows(2).all(|w| w[0].tick <= w[1].tick), "in tick order");
    for p in &log.problems {
        assert_eq!(p.problem.agents.len(), 1, "Distributed: one UAV a problem");
        assert!(p.problem.others.len() <= 3);
        assert!(p.problem.arena.is_some(), "the world's edge binds it");
    }
    // From the radio's first delivery on, the other three UAVs' predictions bind each problem.
    let heard = log.problems.iter().find(|p| p.problem.others.len() == 3).expect("the radio delivers");
    assert!(heard.tick <= 5, "first heard at tick {}", heard.tick);
    let exported = serde_json::to_value(export_flight("tick", &heard.problem, 1)).unwrap();
    assert_eq!(exported["others"].as_array().map(Vec::len), Some(3));
    assert_eq!(exported["must_converge"], serde_json::Value::Bool(false));
    assert_eq!(exported["arena"].as_array().map(Vec::len), Some(4));
}
