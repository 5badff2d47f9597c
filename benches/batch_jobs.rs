//! Batch scaling: runs/s of `scenarios/experiments/cpu_bound.ron` (24 CPU-bound runs) with 1
//! and 2 jobs. Target (issue 3): on 2 cores, 2 jobs ≥ 1.7× the runs/s of 1 job.
//!
//! `cargo bench --bench batch_jobs`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sortie::batch::{BatchOptions, run_batch};
use sortie::experiment::RunList;

fn batch_jobs(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let plan = RunList::load(&root.join("scenarios/experiments/cpu_bound.ron")).expect("experiment loads");
    let mut group = c.benchmark_group("batch_jobs");
    group.sample_size(10);
    group.throughput(Throughput::Elements(plan.runs.len() as u64));
    for jobs in [1usize, 2] {
        group.bench_function(format!("{jobs}_jobs"), |b| {
            let mut n = 0;
            b.iter(|| {
                n += 1;
                let out = std::env::temp_dir().join(format!("sortie-bench-batch-{}-{jobs}-{n}", std::process::id()));
                let _ = std::fs::remove_dir_all(&out);
                let opts = BatchOptions::in_process(out.clone(), jobs);
                let s = run_batch(&plan, &opts, &mut |_, _, _| {}).expect("batch runs");
                assert_eq!(s.failed, 0);
                let _ = std::fs::remove_dir_all(&out);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, batch_jobs);
criterion_main!(benches);
