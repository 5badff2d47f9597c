//! Batch scaling: runs/s of `scenarios/experiments/cpu_bound.ron` (24 CPU-bound runs) with 1
//! and 2 jobs, then the ratio of the two, printed against the goal (issue 17: ≥ 0.85 × the
//! cores, i.e. ≥ 1.7 on 2 cores).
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
    // The ratio, from best-of-3 timings of whole batches outside criterion's sampling.
    let best = |jobs: usize| {
        (0..3)
            .map(|n| {
                let out = std::env::temp_dir().join(format!("sortie-bench-ratio-{}-{jobs}-{n}", std::process::id()));
                let _ = std::fs::remove_dir_all(&out);
                let t = std::time::Instant::now();
                run_batch(&plan, &BatchOptions::in_process(out.clone(), jobs), &mut |_, _, _| {}).expect("batch runs");
                let s = t.elapsed().as_secs_f64();
                let _ = std::fs::remove_dir_all(&out);
                s
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (one, two) = (best(1), best(2));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "batch_jobs: {:.2} runs/s with 1 job, {:.2} with 2: ratio {:.2} (goal ≥ {:.2} = 0.85 × {} cores, capped at 2 jobs)",
        plan.runs.len() as f64 / one,
        plan.runs.len() as f64 / two,
        one / two,
        0.85 * cores.min(2) as f64,
        cores
    );
}

criterion_group!(benches, batch_jobs);
criterion_main!(benches);
