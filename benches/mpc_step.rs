//! One MPC step on fixed problems (paper 000 §4, Table 6 parameters): a distributed step
//! (one UAV, ten obstacles) and a 4-UAV centralized step, each SQP run to convergence as in
//! the IPOPT cross-check (`tools/mpc_ipopt_check.py` times CasADi + IPOPT on the same
//! problems, fairly: built once, only the solve timed), and one per-tick step with the
//! default budget. Each with both QP methods: the condensed active set (the default for
//! groups this size) and the sparse interior point (Clarabel, the reference).

use criterion::{Criterion, criterion_group, criterion_main};
use sortie_systems::planners::mpc::crosscheck::{converged_settings, four_uav_problem, single_uav_problem};
use sortie_systems::planners::mpc::nmpc::{QpMethod, SqpSettings, solve};

fn mpc_step(c: &mut Criterion) {
    let single = single_uav_problem();
    let four = four_uav_problem();
    for (label, method) in [("active_set", QpMethod::ActiveSet), ("interior_point", QpMethod::InteriorPoint)] {
        let converged = SqpSettings { method, ..converged_settings() };
        let per_tick = SqpSettings { method, ..SqpSettings::default() };
        c.bench_function(&format!("mpc_step/distributed_1_uav_converged/{label}"), |b| {
            b.iter(|| solve(&single, &converged))
        });
        c.bench_function(&format!("mpc_step/centralized_4_uavs_converged/{label}"), |b| {
            b.iter(|| solve(&four, &converged))
        });
        c.bench_function(&format!("mpc_step/distributed_1_uav_per_tick_budget/{label}"), |b| {
            b.iter(|| solve(&single, &per_tick))
        });
        c.bench_function(&format!("mpc_step/centralized_4_uavs_per_tick_budget/{label}"), |b| {
            b.iter(|| solve(&four, &per_tick))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = mpc_step
}
criterion_main!(benches);
