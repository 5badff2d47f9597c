//! `obstacle_jitter` (issue 35, part 3): the run seed moves every hand-placed obstacle within
//! ±position on each axis and scales a circle's radius within 1 ± radius, the same way for the
//! same seed, differently for different seeds, never over a UAV's start or goal; out-of-range
//! values are refused by field.

use glam::DVec2;
use sortie_engine::geometry::ObstacleShape;
use sortie_engine::scenario::{ScenarioError, resolve_obstacles};
use sortie_systems::Source;

fn s01_with(jitter: &str) -> Result<Source, String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper003/s01.ron");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("    obstacles: ["), "the scenario changed shape");
    let text = text.replacen("    obstacles: [", &format!("    obstacle_jitter: {jitter},\n    obstacles: ["), 1);
    Source::from_text("s01 jittered", text).map_err(|e| match e {
        ScenarioError::Invalid { issues, .. } => issues.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "),
        other => other.to_string(),
    })
}

fn circles(shapes: &[ObstacleShape]) -> Vec<(DVec2, f64)> {
    shapes
        .iter()
        .map(|s| match s {
            ObstacleShape::Circle { center, radius } => (*center, *radius),
            other => panic!("paper 003's threats are circles: {other:?}"),
        })
        .collect()
}

#[test]
fn each_seed_moves_the_threats_within_the_jitter() {
    let fixed = s01_with("None").unwrap();
    let jittered = s01_with("(position: 2000, radius: 0.1)").unwrap();
    let base = circles(&resolve_obstacles(&fixed.scenario, 0).unwrap());
    assert_eq!(circles(&resolve_obstacles(&fixed.scenario, 7).unwrap()), base, "no jitter: every seed the same layout");
    let mut layouts = Vec::new();
    for seed in 0..6 {
        let moved = circles(&resolve_obstacles(&jittered.scenario, seed).unwrap());
        assert_eq!(moved.len(), base.len());
        for ((c, r), (c0, r0)) in moved.iter().zip(&base) {
            let d = *c - *c0;
            assert!(d.x.abs() <= 2000.0 && d.y.abs() <= 2000.0, "moved by {d:?}");
            assert!((r / r0 - 1.0).abs() <= 0.1 + 1e-12, "radius {r0} became {r}");
            let uav = &jittered.scenario.uavs[0];
            for end in [DVec2::new(uav.start.x, uav.start.y), DVec2::new(uav.goal.x, uav.goal.y)] {
                assert!(end.distance(*c) >= *r + uav.radius, "a threat covers a start or goal");
            }
        }
        assert_ne!(moved, base, "seed {seed} moved nothing");
        layouts.push(moved);
    }
    assert!(layouts.windows(2).all(|w| w[0] != w[1]), "consecutive seeds give different layouts");
    assert_eq!(circles(&resolve_obstacles(&jittered.scenario, 3).unwrap()), layouts[3], "a seed gives one layout");
}

#[test]
fn absurd_jitters_are_refused_by_field() {
    let err = s01_with("(position: 1e300)").unwrap_err();
    assert!(err.contains("obstacle_jitter.position") && err.contains("1e300"), "{err}");
    let err = s01_with("(radius: 0.95)").unwrap_err();
    assert!(err.contains("obstacle_jitter.radius") && err.contains("[0, 0.9)"), "{err}");
    let err = s01_with("(position: -1)").unwrap_err();
    assert!(err.contains("obstacle_jitter.position"), "{err}");
}
