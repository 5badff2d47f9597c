//! One planning event of paper 003's planner on scenario (X)'s threats, all 25 known (the
//! heaviest event of the ten scenarios: the UAV 10 km before the first dead end, its line to
//! the target blocked): M1's full leader-follower solve (201 ω values × 80 t values, eq. 14
//! checked every 250 m, the loiter test, the way round the threats) and M2's greedy step
//! over its 22 s interval. Paper 003 gives no planning times to compare against; the ratio
//! that matters is per flight: M1 plans 10–20 times, M2 every 22 s.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use sortie_engine::components::Pose;
use sortie_systems::planners::leader_follower::core::{Escape, Setup, Situation};
use sortie_systems::planners::leader_follower::{LeaderFollowerParams, Method};
use sortie_systems::risk::Threat;

/// Scenario (X)'s threats (`scenarios/paper003/s10.ron`), km → m.
fn threats() -> Vec<Threat> {
    let mut t = Vec::new();
    for (cx, cy) in [(75.0, 0.0), (190.0, 22.0)] {
        for k in 0..=4 {
            t.push((cx, cy - 14.0 + 7.0 * f64::from(k)));
        }
        for k in 1..=3 {
            t.push((cx - 8.0 * f64::from(k), cy - 14.0));
            t.push((cx - 8.0 * f64::from(k), cy + 14.0));
        }
    }
    let mut threats: Vec<Threat> =
        t.into_iter().map(|(x, y)| Threat { center: DVec2::new(x, y) * 1000.0, purview: 6000.0 }).collect();
    for (x, y) in [(130.0, -30.0), (140.0, 45.0), (235.0, -25.0)] {
        threats.push(Threat { center: DVec2::new(x, y) * 1000.0, purview: 12_000.0 });
    }
    threats
}

fn leader_follower_event(c: &mut Criterion) {
    let threats = threats();
    let situation = Situation {
        pose: Pose { position: DVec2::new(40_000.0, 0.0), heading_rad: 0.0 },
        target: DVec2::new(270_000.0, 0.0),
        threats: &threats,
    };
    let m1 = Setup::m1(&LeaderFollowerParams::default(), 40_000.0, 50.0);
    let m2 = Setup::m2(&LeaderFollowerParams { method: Method::M2, ..Default::default() }, 40_000.0, 50.0);
    c.bench_function("leader_follower/m1_event_25_threats", |b| b.iter(|| m1.decide_m1(&situation)));
    c.bench_function("leader_follower/m2_event_25_threats", |b| {
        b.iter(|| m2.decide_m2(&situation, &mut Escape::default()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = leader_follower_event
}
criterion_main!(benches);
