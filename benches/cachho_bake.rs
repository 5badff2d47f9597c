//! The `cachho` bake on paper 001's Tables 4–5 scenario: the cooperative search of five UAVs
//! (CACHHO, population 50 × 500 iterations, `search: PerUav`), wall time of `Simulation::bake`.
//! Target (issue 38): under 1 s median on one core.
//!
//! `cargo bench --bench cachho_bake`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use sortie_systems::Source;

fn bake(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper001/cachho.ron");
    let src = Source::from_file(&path).expect("the paper 001 scenario loads");
    let mut group = c.benchmark_group("cachho_bake");
    group.sample_size(10);
    group.bench_function("table4_per_uav", |b| common::bench_bake(b, &src));
    group.finish();
}

criterion_group!(benches, bake);
criterion_main!(benches);
