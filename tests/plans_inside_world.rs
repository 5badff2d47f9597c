//! A plan's feasibility includes the world's bounds, for every planner: leaving them is a
//! crash (`out_of_bounds`), so no planner may hand the UAV a path whose points lie outside
//! the world less the UAV's body radius. Checked on every shipped scenario, after the bake
//! and after each of the first ticks (every replan in them), at seeds the scenarios were not
//! tuned on.

use std::path::PathBuf;

mod common;

use sortie_engine::components::{PlannedPath, Uav, WorldBounds};
use sortie_systems::sim::{RunOptions, Simulation, Source};

/// Ticks stepped after the bake: enough for the replanners' first replans.
const TICKS: u64 = 25;
const SEEDS: [u64; 2] = [101, 202];

/// Every point of every UAV's current plan that lies outside the bounds less its radius.
fn outside(sim: &mut Simulation) -> Vec<String> {
    let world = sim.world();
    let bounds = world.resource::<WorldBounds>();
    let mut found = Vec::new();
    let mut paths: Vec<(u32, f64, Vec<glam::DVec2>)> = Vec::new();
    for entity in world.iter_entities() {
        if let (Some(uav), Some(plan)) = (entity.get::<Uav>(), entity.get::<PlannedPath>()) {
            paths.push((uav.id, uav.radius, plan.points.clone()));
        }
    }
    paths.sort_by_key(|p| p.0);
    for (id, radius, points) in paths {
        let lo = bounds.min + glam::DVec2::splat(radius);
        let hi = bounds.max - glam::DVec2::splat(radius);
        let slack = 1e-6;
        if let Some(p) =
            points.iter().find(|p| p.x < lo.x - slack || p.y < lo.y - slack || p.x > hi.x + slack || p.y > hi.y + slack)
        {
            found.push(format!("uav {id}: plan point ({:.2}, {:.2}) outside {lo:?}–{hi:?}", p.x, p.y));
        }
    }
    found
}

#[test]
fn no_planner_plans_outside_the_world() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let files = common::shipped_scenarios(root.parent().unwrap(), &["experiments", "bench"]);
    assert!(files.len() >= 10, "shipped scenarios: {files:?}");
    let mut failures = Vec::new();
    for file in &files {
        let source = Source::from_file(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for seed in SEEDS {
            let opts = RunOptions { seed: Some(seed), record: false, replay_thread: false, ..RunOptions::default() };
            let mut sim = Simulation::new(&source, &opts).unwrap();
            sim.bake().unwrap();
            let mut problems = outside(&mut sim);
            for _ in 0..TICKS.min(source.scenario.end.max_ticks) {
                if !problems.is_empty() || sim.step().unwrap() {
                    break;
                }
                problems = outside(&mut sim);
            }
            let name = file.strip_prefix(&root).unwrap().display();
            failures.extend(problems.into_iter().map(|p| format!("{name} seed {seed}: {p}")));
        }
    }
    assert!(failures.is_empty(), "plans outside the world:\n{}", failures.join("\n"));
}
