//! UAV-ticks per second of the whole tick (sense → … → record) for 10 to 10 000 UAVs with the
//! `direct` planner, a range disc each and 100 obstacles, recording off and on.
//!
//! `cargo bench --bench engine_tick`. Each sample builds the scene and bakes outside the
//! timed region, then times `TICKS` ticks; throughput is reported in UAV-ticks.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use sortie_systems::scenes::benchmark_fleet;
use sortie_systems::{RunOptions, Simulation};

const TICKS: u64 = 20;

fn engine_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_tick");
    group.sample_size(10);
    for uavs in [10u32, 100, 1_000, 10_000] {
        let src = benchmark_fleet(uavs, 100, 1, 10_000);
        for record in [false, true] {
            group.throughput(Throughput::Elements(u64::from(uavs) * TICKS));
            let label = format!("{uavs}_uavs/{}", if record { "recording" } else { "no_recording" });
            group.bench_function(label, |b| {
                b.iter_batched(
                    || {
                        let mut sim = Simulation::new(&src, &RunOptions { seed: None, threads: 1, record }).unwrap();
                        sim.bake().unwrap();
                        sim
                    },
                    |mut sim| {
                        for _ in 0..TICKS {
                            black_box(sim.step().unwrap());
                        }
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
