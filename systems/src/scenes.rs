//! Generated scenes shared by the benchmarks and tests: one definition, so a figure in a
//! benchmark and a determinism check talk about the same world.

use sortie_engine::scenario::*;

use crate::planners::PlannerConfig;
use crate::planners::direct::DirectParams;
use crate::sim::Source;

/// `uavs` UAVs on a 100 m grid, all flying +x with the `direct` planner and a 100 m range
/// disc, through `obstacles` seeded circles (20–40 m) in a world sized to the fleet. UAV–UAV
/// collisions are on; the grid spacing keeps the fleet apart, so the cost measured is the
/// engine's, not a pile-up's. Recorded in the default layout (`Auto`).
pub fn benchmark_fleet(uavs: u32, obstacles: u32, seed: u64, max_ticks: u64) -> Source {
    benchmark_fleet_recorded(uavs, obstacles, seed, max_ticks, RecordingLayout::Auto)
}

/// [`benchmark_fleet`] recorded in `layout`, to time one replay layout against the other.
pub fn benchmark_fleet_recorded(
    uavs: u32,
    obstacles: u32,
    seed: u64,
    max_ticks: u64,
    layout: RecordingLayout,
) -> Source {
    let side = f64::from(uavs).sqrt().ceil().max(1.0) as u32;
    let spacing = 100.0;
    let width = f64::from(side) * spacing + 2000.0;
    let height = f64::from(side) * spacing + 200.0;
    let fleet = (0..uavs)
        .map(|i| {
            let (col, row) = (i % side, i / side);
            let (x, y) = (100.0 + f64::from(col) * spacing, 100.0 + f64::from(row) * spacing);
            UavSpec {
                id: i,
                start: PoseSpec { x, y, heading: 0.0 },
                goal: PoseSpec { x: width - 50.0, y, heading: 0.0 },
                goal_tolerance: 10.0,
                radius: 1.0,
                initial_speed: Some(20.0),
                limits: LimitsSpec::default(),
                sensors: vec![SensorSpec::RangeDisc { range: 100.0 }],
                planner: PlannerConfig::Direct(DirectParams::default()),
            }
        })
        .collect();
    let scenario = Scenario {
        name: format!("fleet_{uavs}"),
        description: format!("{uavs} direct UAVs, range discs, {obstacles} circles"),
        seed,
        dt: 0.1,
        end: EndCondition { max_ticks, when_all_done: true, on_first_crash: false },
        world: WorldSpec { min: (0.0, 0.0), max: (width, height), length_unit: "m".into(), uav_collisions: true },
        obstacles: Vec::new(),
        random_obstacles: (obstacles > 0).then_some(RandomObstacles {
            count: obstacles,
            radius: (20.0, 40.0),
            clearance: 5.0,
            attempts_per_obstacle: 1000,
            on_line: 0,
        }),
        obstacle_jitter: None,
        uavs: fleet,
        radio: Default::default(),
        recording: RecordingSpec { layout, ..RecordingSpec::default() },
    };
    let config = ron::ser::PrettyConfig::default()
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    let text = ron::ser::to_string_pretty(&scenario, config).expect("scenario serialises");
    // A benchmark scene is large on purpose: validated as `--allow-large` would.
    Source::from_text_with(scenario.name.clone(), text, Limits::large())
        .unwrap_or_else(|e| panic!("generated scene is invalid: {}", e.report()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{RunOptions, simulate};

    #[test]
    fn generated_fleet_round_trips_and_runs() {
        let src = benchmark_fleet(25, 10, 3, 30);
        assert_eq!(src.scenario.uavs.len(), 25);
        let r = simulate(&src, &RunOptions::default(), &mut |_, _| {}).unwrap();
        assert_eq!(r.report.ticks, 30);
        // 30 ticks of 0.1 s at 20 m/s, straight ahead: 60 m, unless a seeded circle stopped it.
        for u in &r.report.uavs {
            assert!(
                u.metrics.crashes == 1 || (u.metrics.path_length - 60.0).abs() < 1e-9,
                "UAV {}: {:?}",
                u.id,
                u.metrics
            );
        }
    }
}
