//! One 30-D run of each population optimiser, population 50, 500 iterations, on Sphere (f1)
//! and Rastrigin (f9): the setting the issue times mealpy 3.0.3 in (WOA 0.81–0.96 s, HHO
//! 1.36–1.59 s, PSO 0.99–1.21 s, GWO 1.17–1.34 s per run on this machine class).
//! `tools/mealpy_compare.sh` runs mealpy itself beside `sortie benchmark-functions`.

use criterion::{Criterion, criterion_group, criterion_main};
use sortie_engine::rng::RandomStream;
use sortie_systems::optim::benchmarks::Benchmark;
use sortie_systems::optim::{BoxProblem, Budget, Method};

fn optimisers(c: &mut Criterion) {
    let budget = Budget { population: 50, iterations: 500 };
    for function in [Benchmark::F1, Benchmark::F9] {
        let bounds = function.bounds(30);
        for method in Method::ALL {
            let name = format!("optimisers/{}/{}_d30_pop50_500it", method.label(), function.label());
            c.bench_function(&name, |b| {
                b.iter(|| {
                    let mut rng = RandomStream::new(1, "bench/optimisers");
                    let mut noise = RandomStream::new(1, "bench/noise");
                    let problem = BoxProblem { bounds: &bounds, seeds: &[] };
                    method.optimiser().minimise(&mut |x| function.evaluate(x, &mut noise), problem, budget, &mut rng)
                })
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = optimisers
}
criterion_main!(benches);
