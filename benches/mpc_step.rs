//! One MPC step on fixed problems (paper 000 §4, Table 6 parameters): a distributed step
//! (one UAV, ten obstacles) and a 4-UAV centralized step, each SQP run to convergence as in
//! the IPOPT cross-check (`tools/mpc_ipopt_check.py`: CasADi 3.8.2 + IPOPT took a median
//! 5.0 ms and 27.3 ms on this machine class), and one per-tick step with the default budget.

use criterion::{Criterion, criterion_group, criterion_main};
use sortie_systems::optim::qp::QpBackend;
use sortie_systems::planners::mpc::crosscheck::{converged_settings, four_uav_problem, single_uav_problem};
use sortie_systems::planners::mpc::nmpc::{SqpSettings, solve, solve_with};

fn mpc_step(c: &mut Criterion) {
    let single = single_uav_problem();
    let four = four_uav_problem();
    let converged = converged_settings();
    c.bench_function("mpc_step/distributed_1_uav_converged", |b| b.iter(|| solve(&single, &converged)));
    c.bench_function("mpc_step/centralized_4_uavs_converged", |b| b.iter(|| solve(&four, &converged)));
    let per_tick = SqpSettings::default();
    c.bench_function("mpc_step/distributed_1_uav_per_tick_budget", |b| b.iter(|| solve(&single, &per_tick)));
    c.bench_function("mpc_step/centralized_4_uavs_per_tick_budget", |b| b.iter(|| solve(&four, &per_tick)));
    // Issue 32's first candidate: the same SQP with each QP solved densely by Goldfarb–Idnani.
    let dense = QpBackend::DenseActiveSet;
    c.bench_function("mpc_step/distributed_1_uav_converged_dense_qp", |b| {
        b.iter(|| solve_with(&single, &converged, dense))
    });
    c.bench_function("mpc_step/centralized_4_uavs_converged_dense_qp", |b| {
        b.iter(|| solve_with(&four, &converged, dense))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = mpc_step
}
criterion_main!(benches);
