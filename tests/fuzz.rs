//! A fuzz harness that runs on stable, in the normal test command, for a bounded number of
//! cases (`SORTIE_FUZZ_CASES` raises it for a longer hunt by hand). Its seed corpus is the
//! repo's own: every shipped scenario, every hostile scenario under `tests/hostile/`, every
//! golden replay. Mutations are drawn from a seeded stream, so a failure is reproducible from
//! the case number it prints (the failing input is also written under `target/fuzz-failures/`).
//!
//! - Scenarios: numbers swapped for extremes, spans deleted or duplicated, bytes flipped; then
//!   parse + validate, and for a valid result a bounded run (bake and at most 30 ticks)
//!   against tight limits, so every accepted case is cheap.
//! - Replays: bit flips, overwritten length fields, truncations; then the reader, and
//!   `sortie plot`'s drawing for whatever it accepts.
//!
//! Nothing may panic.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use sortie_engine::replay::read::Replay;
use sortie_engine::rng::RandomStream;
use sortie_engine::scenario::Limits;
use sortie_systems::{RunOptions, Simulation, Source};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cases(default: u64) -> u64 {
    std::env::var("SORTIE_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn corpus(dirs: &[&str], ext: &str) -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = dirs
        .iter()
        .flat_map(|d| std::fs::read_dir(root().join(d)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// Limits small enough that any accepted case runs in milliseconds.
fn tight() -> Limits {
    Limits {
        max_ticks: 100_000,
        uavs: 50,
        uav_ticks: 2_000_000,
        recorded_uav_ticks: 200_000,
        rays: 2_000_000,
        obstacles: 500,
        placement_candidates: 200_000,
        grid_cells: 200_000,
        evaluations: 20_000,
        budget_overrides: &[("pso_dubins.rrt_samples", 6_000)],
        ..Limits::default()
    }
}

const EXTREMES: [&str; 14] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "4294967295",
    "18446744073709551615",
    "1e-300",
    "0.000000001",
    "1000000000",
    "255",
    "3.14159",
    "-0",
];

fn mutate_text(text: &[u8], rng: &mut RandomStream) -> Vec<u8> {
    let mut out = text.to_vec();
    for _ in 0..1 + rng.below(2) {
        let n = out.len().max(1) as u64;
        match rng.below(5) {
            0 | 1 => {
                // Replace the number at a random place with an extreme.
                let at = rng.below(n) as usize;
                let digits = |b: u8| b.is_ascii_digit() || b == b'.' || b == b'e' || b == b'-';
                if let Some(start) = (at..out.len()).find(|&i| out[i].is_ascii_digit()) {
                    let end = (start..out.len()).find(|&i| !digits(out[i])).unwrap_or(out.len());
                    let value = EXTREMES[rng.below(EXTREMES.len() as u64) as usize].as_bytes();
                    out.splice(start..end, value.iter().copied());
                }
            }
            2 => {
                let (a, len) = (rng.below(n) as usize, 1 + rng.below(40) as usize);
                out.drain(a.min(out.len())..(a + len).min(out.len()));
            }
            3 => {
                let (a, len) = (rng.below(n) as usize, 1 + rng.below(80) as usize);
                let span: Vec<u8> = out[a.min(out.len())..(a + len).min(out.len())].to_vec();
                let at = rng.below(out.len() as u64 + 1) as usize;
                out.splice(at..at, span);
            }
            _ => {
                if !out.is_empty() {
                    let at = rng.below(out.len() as u64) as usize;
                    out[at] = rng.below(256) as u8;
                }
            }
        }
    }
    out
}

fn save_failure(kind: &str, case: u64, bytes: &[u8]) -> PathBuf {
    let dir = root().join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{kind}-{case}"));
    let _ = std::fs::write(&path, bytes);
    path
}

/// How far a case got.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Reached {
    Refused,
    Ran,
}

/// Parse + validate, and for a valid case the bake and up to 30 ticks.
fn exercise_scenario(bytes: &[u8]) -> Reached {
    let Ok(text) = String::from_utf8(bytes.to_vec()) else { return Reached::Refused };
    let Ok(src) = Source::from_text_with("fuzz.ron", text, tight()) else { return Reached::Refused };
    let opts = RunOptions { record: true, ..RunOptions::default() };
    let Ok(mut sim) = Simulation::new(&src, &opts) else { return Reached::Refused };
    if sim.bake().is_ok() {
        for _ in 0..30 {
            if !matches!(sim.step(), Ok(false)) {
                break;
            }
        }
    }
    Reached::Ran
}

#[test]
fn mutated_scenarios_never_panic() {
    let shipped = corpus(&["scenarios", "scenarios/paper000", "scenarios/paper004"], "ron");
    let hostile = corpus(&["tests/hostile/scenarios"], "ron");
    let mut rng = RandomStream::new(2026, "fuzz/scenarios");
    let total = cases(400);
    let mut ran = 0;
    for case in 0..total {
        // Mostly shipped scenarios (valid, so mutations reach the run), some hostile ones.
        let pool = if rng.below(4) == 0 { &hostile } else { &shipped };
        let bytes = mutate_text(&pool[rng.below(pool.len() as u64) as usize], &mut rng);
        match catch_unwind(AssertUnwindSafe(|| exercise_scenario(&bytes))) {
            Ok(Reached::Ran) => ran += 1,
            Ok(Reached::Refused) => {}
            Err(_) => {
                panic!(
                    "scenario case {case} panicked; input saved at {}",
                    save_failure("scenario", case, &bytes).display()
                )
            }
        }
    }
    // Mutations that never produce a runnable scenario would leave the run untested.
    assert!(ran * 10 >= total, "only {ran} of {total} mutated scenarios reached a run");
}

fn mutate_replay(bytes: &[u8], rng: &mut RandomStream) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let n = out.len() as u64;
    match rng.below(4) {
        0 => {
            for _ in 0..1 + rng.below(8) {
                let at = rng.below(n) as usize;
                out[at] ^= 1 << rng.below(8);
            }
        }
        1 => {
            // Overwrite 8 bytes with a large length-like value.
            let at = rng.below(n.saturating_sub(8)) as usize;
            let v = [u64::MAX, 1 << 40, n * 2, 0][rng.below(4) as usize];
            out[at..at + 8].copy_from_slice(&v.to_le_bytes());
        }
        2 => out.truncate(rng.below(n) as usize),
        _ => {
            let at = rng.below(n) as usize;
            out[at] = rng.below(256) as u8;
        }
    }
    out
}

#[test]
fn mutated_replays_never_panic_the_reader_or_the_plot() {
    let goldens = corpus(&["replays", "tests/hostile/replays"], "mcap");
    let mut rng = RandomStream::new(2026, "fuzz/replays");
    for case in 0..cases(300) {
        let golden = &goldens[rng.below(goldens.len() as u64) as usize];
        if golden.is_empty() {
            continue;
        }
        let bytes = mutate_replay(golden, &mut rng);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            if let Ok(replay) = Replay::parse(&bytes) {
                let _ = sortie::plot::plot_replay(&replay, None);
            }
        }));
        if outcome.is_err() {
            panic!("replay case {case} panicked; input saved at {}", save_failure("replay", case, &bytes).display());
        }
    }
}

/// The harness would be worthless if its mutations never reached the reader's checks: most
/// mutated goldens must be refused, and every untouched one read.
#[test]
fn the_replay_mutations_are_caught_by_the_integrity_checks() {
    let goldens = corpus(&["replays"], "mcap");
    for g in &goldens {
        assert!(Replay::parse(g).is_ok());
    }
    let mut rng = RandomStream::new(7, "fuzz/check");
    let refused = (0..100).filter(|_| Replay::parse(&mutate_replay(&goldens[0], &mut rng)).is_err()).count();
    assert!(refused >= 90, "only {refused} of 100 mutated replays were refused");
}
