//! What the bake benchmarks share: one bake of a fresh simulation per iteration.

use sortie_systems::{RunOptions, Simulation, Source};

/// Times `Simulation::bake` of `src` on one thread, a fresh simulation built (untimed) for
/// every iteration.
pub fn bench_bake(b: &mut criterion::Bencher, src: &Source) {
    b.iter_batched(
        || Simulation::new(src, &RunOptions { seed: None, threads: 1, record: false, replay_thread: false }).unwrap(),
        |mut sim| sim.bake().unwrap(),
        criterion::BatchSize::PerIteration,
    );
}
