//! UAV-ticks per second of the whole tick (sense → … → record) for 10 to 100 000 UAVs with the
//! `direct` planner, a range disc each and 100 obstacles: recording off, on in the default
//! layout (`Auto`: per-UAV frames up to 64 UAVs, the fleet layout above) and, from 100 UAVs,
//! on in the per-UAV layout (recording up to 10 000 UAVs: a recorded 100 000-UAV tick is
//! megabytes before compression).
//!
//! `cargo bench --bench engine_tick`. Each sample builds the scene and bakes outside the
//! timed region, then times `TICKS` ticks; throughput is reported in UAV-ticks (elements), so
//! ns per UAV-tick is 10⁹ / throughput. Targets (issue 17, one core): ≥ 5 M UAV-ticks/s at
//! 1 000 UAVs; ns per UAV-tick within 1.5× from 1 000 to 100 000; recording overhead ≤ 25 %.
//! `cargo run --release --example engine_scaling` writes the same figures as a table, a CSV
//! and the cost-growth figure in `docs/`.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use sortie_engine::scenario::RecordingLayout;
use sortie_systems::scenes::benchmark_fleet_recorded;
use sortie_systems::{RunOptions, Simulation};

const TICKS: u64 = 20;

fn engine_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_tick");
    group.sample_size(10);
    for uavs in [10u32, 100, 1_000, 10_000, 100_000] {
        let modes = [
            ("no_recording", None),
            ("recording", Some(RecordingLayout::Auto)),
            ("recording_per_uav", Some(RecordingLayout::PerUav)),
        ];
        for (mode, layout) in modes {
            let record = layout.is_some();
            if (record && uavs > 10_000) || (layout == Some(RecordingLayout::PerUav) && uavs < 100) {
                continue;
            }
            let src = benchmark_fleet_recorded(uavs, 100, 1, TICKS + 1, layout.unwrap_or(RecordingLayout::Auto));
            group.throughput(Throughput::Elements(u64::from(uavs) * TICKS));
            let label = format!("{uavs}_uavs/{mode}");
            group.bench_function(label, |b| {
                b.iter_batched(
                    || {
                        let mut sim =
                            Simulation::new(&src, &RunOptions { seed: None, threads: 1, record, replay_thread: true })
                                .unwrap();
                        sim.bake().unwrap();
                        sim.flush_replay().unwrap();
                        sim
                    },
                    |mut sim| {
                        for _ in 0..TICKS {
                            black_box(sim.step().unwrap());
                        }
                        // The replay writer's share, on its own thread, is timed too.
                        sim.flush_replay().unwrap();
                        sim
                    },
                    BatchSize::PerIteration,
                );
            });
        }
    }
    group.finish();
}

criterion_group!(benches, engine_tick);
criterion_main!(benches);
