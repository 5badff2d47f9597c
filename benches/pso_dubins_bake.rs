//! The `pso_dubins` bake on the Table 3 scenario (paper 000 §3.5): wall time of RRT →
//! pruning → Dubins + PSO (50 particles × 100 iterations), and of the baselines' bakes.
//! Target (issue 4): under 100 ms on one core. PSO fitness evaluations per second follow from
//! the 5 050 evaluations a Table 2 bake makes.
//!
//! `cargo bench --bench pso_dubins_bake`.

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sortie_systems::Source;
use sortie_systems::planners::PlannerConfig;
use sortie_systems::planners::pso_dubins::Method;

fn bake(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper000/table3.ron");
    let base = Source::from_file(&path).expect("table3 loads");
    let mut group = c.benchmark_group("pso_dubins_bake");
    group.sample_size(20);
    for method in [Method::DubinsPso, Method::BSpline, Method::RrtStar] {
        let mut src = base.clone();
        let PlannerConfig::PsoDubins(p) = &mut src.scenario.uavs[0].planner else { panic!("table3 flies pso_dubins") };
        p.method = method;
        if method == Method::DubinsPso {
            // Throughput in fitness evaluations: particles × (iterations + 1).
            group.throughput(Throughput::Elements((p.particles * (p.iterations + 1)) as u64));
        } else {
            group.throughput(Throughput::Elements(1));
        }
        group.bench_function(format!("{method:?}"), |b| common::bench_bake(b, &src));
    }
    group.finish();
}

criterion_group!(benches, bake);
criterion_main!(benches);
