//! Field D* on a 200 × 200 grid: a full plan from scratch vs the incremental replan after a
//! local change (a 6-cell wall appearing on the path, as a radar would report it), and D* Lite
//! and A* for comparison. `cargo bench --bench field_dstar_replan`.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use sortie_systems::grid::{CostGrid, astar};
use sortie_systems::planners::field_dstar::core::{DStar, Interpolation};

fn scene() -> CostGrid {
    let mut g = CostGrid::uniform(200, 200, 1.0);
    // A few cost blobs so the plan is not a straight line.
    let mut s: u64 = 7;
    for _ in 0..60 {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let (cx, cy) = (((s >> 33) % 190) as usize, ((s >> 13) % 190) as usize);
        for y in cy..cy + 8 {
            for x in cx..cx + 8 {
                g.set(x.min(199), y.min(199), 4.0);
            }
        }
    }
    g
}

fn bench(c: &mut Criterion) {
    let grid = scene();
    let wall: Vec<(usize, usize, f64)> = (97..103).map(|y| (100, y, f64::INFINITY)).collect();
    let mut group = c.benchmark_group("field_dstar_200x200");
    group.sample_size(20);
    // The full plan is made on the changed map, from the UAV's new position: the work a
    // planner without memory would redo.
    let mut changed = grid.clone();
    for &(x, y, c) in &wall {
        changed.set(x, y, c);
    }
    for (name, mode) in [("field_dstar", Interpolation::Field), ("dstar_lite", Interpolation::NodeToNode)] {
        group.bench_function(format!("{name}/full_plan"), |b| {
            b.iter(|| {
                let mut d = DStar::new(changed.clone(), (8, 100), (195, 100), mode).unwrap();
                d.compute().unwrap()
            })
        });
        let mut planned = DStar::new(grid.clone(), (5, 100), (195, 100), mode).unwrap();
        planned.compute().unwrap();
        group.bench_function(format!("{name}/replan_after_local_change"), |b| {
            b.iter_batched(
                || planned.clone(),
                |mut d| {
                    d.move_start((8, 100)).unwrap();
                    d.change_cells(&wall);
                    d.compute().unwrap()
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.bench_function("astar/full_plan", |b| b.iter(|| astar(&changed, (8, 100), (195, 100)).unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
