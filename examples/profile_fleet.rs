//! Runs the benchmark fleet for a while, for profilers: `cargo run --release --example
//! profile_fleet -- 1000 200` (UAVs, ticks). `RECORD=1` records the replay (in memory) in the
//! default layout, `RECORD=per_uav` or `RECORD=fleet` in that one.

use sortie_engine::scenario::RecordingLayout;
use sortie_systems::scenes::benchmark_fleet_recorded;
use sortie_systems::{RunOptions, Simulation};

fn main() {
    let mut args = std::env::args().skip(1);
    let uavs: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let ticks: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(200);
    let recording = std::env::var("RECORD").ok();
    let layout = match recording.as_deref() {
        Some("per_uav") => RecordingLayout::PerUav,
        Some("fleet") => RecordingLayout::Fleet,
        _ => RecordingLayout::Auto,
    };
    let src = benchmark_fleet_recorded(uavs, 100, 1, ticks + 1, layout);
    let record = recording.is_some();
    let mut sim = Simulation::new(&src, &RunOptions { seed: None, threads: 1, record }).expect("builds");
    sim.bake().expect("bakes");
    let t = std::time::Instant::now();
    for _ in 0..ticks {
        sim.step().expect("steps");
    }
    let s = t.elapsed().as_secs_f64();
    println!("{uavs} UAVs × {ticks} ticks in {s:.3} s: {:.0} UAV-ticks/s", f64::from(uavs) * ticks as f64 / s);
}
