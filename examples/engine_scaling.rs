//! The engine's cost growth: ns per UAV-tick of the whole tick (sense → … → record) for 10 to
//! 100 000 UAVs of the benchmark fleet (`scenes::benchmark_fleet`: a range disc each, 100
//! circles, the `direct` planner, the simulation on one core and the replay writer on its own
//! thread), recording off, on in the default layout (`Auto`:
//! per-UAV frames up to 64 UAVs, the fleet layout above) and on in the per-UAV layout at every
//! size, written as a table, a CSV and a figure (ns per UAV-tick against N, log axes).
//!
//! `cargo run --release --example engine_scaling -- [OUT_DIR]` (default `docs/`): writes
//! `engine_scaling.csv` and `engine_scaling.svg`. Each figure is the best of 5 timings of
//! enough ticks for ~2 M UAV-ticks (0.4 M recording; at least 10, and before any UAV can
//! arrive) after 10 ticks of warm-up; the scene is built, baked and warmed up outside the
//! timing, which ends when the replay writer (its own thread) has written the timed ticks.
//! The five timings of a figure are taken in five sweeps over every size and mode, so a
//! burst of load on the machine spoils one sample of each instead of all of one. The
//! overhead printed is the median over the sweeps of each sweep's own ratio of recording on
//! to off (timed seconds apart, so a stretch of load slows both); the CSV and the figure
//! hold the best times. Wall-clock: the numbers are this machine's.

use std::fmt::Write as _;
use std::time::Instant;

use sortie::svg::{Style, Svg};
use sortie_engine::scenario::RecordingLayout;
use sortie_systems::scenes::benchmark_fleet_recorded;
use sortie_systems::{RunOptions, Simulation};

const FLEETS: [u32; 5] = [10, 100, 1_000, 10_000, 100_000];
const REPEATS: usize = 5;
/// The fleet's right-most UAVs are 1 950 m from their goals at 2 m a tick.
const MAX_TICKS: u64 = 900;
/// Ticks run before the timing: the first ticks do once-per-UAV work (each UAV's first
/// clearance and range searches, the first neighbour lists) that a 20-tick timing of a
/// 100 000-UAV fleet would spread over 20 ticks and a 900-tick one over 900; the figure is
/// the steady tick.
const WARM_UP_TICKS: u64 = 10;

/// What is timed: recording off, or on in a layout.
const MODES: [(&str, Option<RecordingLayout>); 3] =
    [("off", None), ("auto", Some(RecordingLayout::Auto)), ("per_uav", Some(RecordingLayout::PerUav))];

/// One timing: seconds per tick for `uavs` UAVs, and the ticks timed.
fn seconds_per_tick(uavs: u32, layout: Option<RecordingLayout>) -> (f64, u64) {
    let record = layout.is_some();
    let budget = if record { 400_000.0 } else { 2_000_000.0 };
    let ticks = ((budget / f64::from(uavs)) as u64).clamp(10, MAX_TICKS);
    let layout = layout.unwrap_or(RecordingLayout::Auto);
    let src = benchmark_fleet_recorded(uavs, 100, 1, WARM_UP_TICKS + ticks + 1, layout);
    let mut sim =
        Simulation::new(&src, &RunOptions { seed: None, threads: 1, record, replay_thread: true }).expect("builds");
    sim.bake().expect("bakes");
    for _ in 0..WARM_UP_TICKS {
        sim.step().expect("steps");
    }
    sim.flush_replay().expect("records");
    let t = Instant::now();
    for _ in 0..ticks {
        sim.step().expect("steps");
    }
    // Until the replay writer (its own thread) has written the timed ticks.
    sim.flush_replay().expect("records");
    (t.elapsed().as_secs_f64() / ticks as f64, ticks)
}

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs".into()));
    std::fs::create_dir_all(&out).expect("output folder");
    let mut csv = String::from("uavs,recording,ticks,ns_per_uav_tick,uav_ticks_per_s\n");
    let mut rows: Vec<(u32, [f64; 3])> = Vec::new();
    println!(
        "| UAVs | off: ns / UAV-tick | M UAV-ticks/s | default layout: ns / UAV-tick | overhead | per-UAV layout: ns / UAV-tick | overhead |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    // Best of REPEATS sweeps: ns per UAV-tick and ticks timed, per fleet and mode; and each
    // sweep's own ratio of recording on to off (timed seconds apart, so a stretch of load on
    // the machine slows both), whose median is the overhead printed.
    let mut best = [[(f64::INFINITY, 0u64); 3]; FLEETS.len()];
    let mut ratios = [[[0.0; REPEATS]; 2]; FLEETS.len()];
    for sweep in 0..REPEATS {
        for ((cells, fleet_ratios), uavs) in best.iter_mut().zip(&mut ratios).zip(FLEETS) {
            let mut sweep_ns = [0.0; 3];
            for ((cell, ns), (_, layout)) in cells.iter_mut().zip(&mut sweep_ns).zip(MODES) {
                let (s, ticks) = seconds_per_tick(uavs, layout);
                *ns = s * 1e9 / f64::from(uavs);
                *cell = (cell.0.min(*ns), ticks);
            }
            for (mode_ratios, on) in fleet_ratios.iter_mut().zip(&sweep_ns[1..]) {
                mode_ratios[sweep] = on / sweep_ns[0];
            }
        }
    }
    for ((cells, fleet_ratios), uavs) in best.iter().zip(&ratios).zip(FLEETS) {
        let ns = cells.map(|(ns, _)| ns);
        for ((name, _), (ns, ticks)) in MODES.iter().zip(cells) {
            let _ = writeln!(csv, "{uavs},{name},{ticks},{ns:.1},{:.0}", 1e9 / ns);
        }
        let overhead = |mode: usize| (median(fleet_ratios[mode]) - 1.0) * 100.0;
        println!(
            "| {uavs} | {:.0} | {:.2} | {:.0} | {:+.0} % | {:.0} | {:+.0} % |",
            ns[0],
            1e3 / ns[0],
            ns[1],
            overhead(0),
            ns[2],
            overhead(1)
        );
        rows.push((uavs, ns));
    }
    std::fs::write(out.join("engine_scaling.csv"), csv).expect("write csv");
    std::fs::write(out.join("engine_scaling.svg"), figure(&rows)).expect("write svg");
    println!("\nwrote {0}/engine_scaling.csv and {0}/engine_scaling.svg", out.display());
}

fn median(mut values: [f64; REPEATS]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[REPEATS / 2]
}

/// ns per UAV-tick against fleet size, both axes logarithmic, one line per recording mode.
fn figure(rows: &[(u32, [f64; 3])]) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 440.0, 80.0, 30.0, 40.0, 60.0);
    let mut svg = Svg::new(w, h);
    let log = |v: f64| libm::log10(v);
    let (x0, x1) = (log(f64::from(rows[0].0)), log(f64::from(rows[rows.len() - 1].0)));
    let ys: Vec<f64> = rows.iter().flat_map(|r| r.1).collect();
    let y_lo = libm::floor(log(ys.iter().copied().fold(f64::INFINITY, f64::min)));
    let y_hi = libm::ceil(log(ys.iter().copied().fold(0.0, f64::max)));
    let (y0, y1) = (y_lo, y_hi.max(y_lo + 1.0));
    let px = |x: f64| left + (log(x) - x0) / (x1 - x0) * (w - left - right);
    let py = |y: f64| top + (y1 - log(y)) / (y1 - y0) * (h - top - bottom);
    svg.text(
        (w / 2.0, 24.0),
        15.0,
        "middle",
        "#222",
        "sortie engine: cost per UAV-tick against fleet size (one core; the replay writer on a second)",
    );
    let axis = Style::stroke("#444", 1.0);
    svg.line((left, h - bottom), (w - right, h - bottom), axis);
    svg.line((left, top), (left, h - bottom), axis);
    for &(n, ..) in rows {
        let x = px(f64::from(n));
        svg.line((x, h - bottom), (x, h - bottom + 5.0), axis);
        svg.text((x, h - bottom + 20.0), 12.0, "middle", "#222", &n.to_string());
    }
    let mut e = y0;
    while e <= y1 + 1e-9 {
        let v = libm::pow(10.0, e);
        let y = py(v);
        svg.line((left, y), (w - right, y), Style::stroke("#ddd", 1.0));
        svg.text((left - 8.0, y + 4.0), 12.0, "end", "#222", &format!("{v:.0}"));
        e += 1.0;
    }
    svg.text((w / 2.0, h - 18.0), 13.0, "middle", "#222", "UAVs (log scale)");
    svg.text_rotated((22.0, (top + h - bottom) / 2.0), 13.0, -90.0, "ns per UAV-tick (log scale)");
    let lines = [
        ("#1f77b4", "recording off"),
        ("#d62728", "recording every tick, default layout (fleet layout above 64 UAVs)"),
        ("#ff7f0e", "recording every tick, per-UAV layout"),
    ];
    for (k, (color, label)) in lines.into_iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows.iter().map(|r| (px(f64::from(r.0)), py(r.1[k]))).collect();
        svg.polyline(&pts, Style::stroke(color, 2.0));
        for &p in &pts {
            svg.circle(p, 3.5, Style::fill(color));
        }
        // Top left: the lines stay below the decade's top there.
        let ly = top + 20.0 + 18.0 * k as f64;
        svg.line((left + 20.0, ly), (left + 45.0, ly), Style::stroke(color, 2.0));
        svg.text((left + 50.0, ly + 4.0), 12.0, "start", "#222", label);
    }
    svg.finish()
}
