//! Runs the benchmark fleet for a while, for profilers: `cargo run --release --example
//! profile_fleet -- 1000 200` (UAVs, ticks). `RECORD=1` records the replay (in memory) in the
//! default layout, `RECORD=per_uav` or `RECORD=fleet` in that one; its writer has a thread of
//! its own unless `REPLAY_THREAD=0`. Prints the throughput, the CPU time of every thread and
//! the process's peak resident set (`docs/benchmarks.md`, "Memory per UAV").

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
    // `REPLAY_THREAD=0` writes the replay on the simulation's thread, as a batch does.
    let replay_thread = std::env::var("REPLAY_THREAD").map_or(true, |v| v != "0");
    let mut sim = Simulation::new(&src, &RunOptions { seed: None, threads: 1, record, replay_thread }).expect("builds");
    sim.bake().expect("bakes");
    sim.flush_replay().expect("records");
    let (t, cpu) = (std::time::Instant::now(), cpu_time_s());
    for _ in 0..ticks {
        sim.step().expect("steps");
    }
    sim.flush_replay().expect("records");
    let (s, cpu) = (t.elapsed().as_secs_f64(), cpu_time_s().zip(cpu).map(|(after, before)| after - before));
    let cpu = cpu.map_or_else(String::new, |c| format!(", {c:.6} s on CPU (every thread)"));
    let peak = peak_rss_kib().map_or_else(String::new, |kib| format!(", peak RSS {:.1} MiB", kib as f64 / 1024.0));
    println!(
        "{uavs} UAVs × {ticks} ticks in {s:.6} s{cpu}: {:.0} UAV-ticks/s{peak}",
        f64::from(uavs) * ticks as f64 / s
    );
}

/// The process's peak resident set (`VmHWM` of Linux's `/proc/self/status`), KiB; `None`
/// where that is not readable.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Time this process's threads have run, from Linux's `/proc/self/task/*/schedstat` (the
/// replay writer has its own thread); `None` where that is not readable.
fn cpu_time_s() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}
