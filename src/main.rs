//! `sortie`: the command line. Parses arguments, reads files, adds context to errors once,
//! prints tables. All simulation lives in the library crates.

use sortie::output;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use sortie_engine::replay::integrity::MAX_REPLAY_BYTES;
use sortie_engine::replay::read::{Replay, first_divergence, sha256_hex};
use sortie_engine::scenario::{Limits, ScenarioError};
use sortie_systems::{RunOptions, Source, simulate};

/// The built-in default scenario, run by `cargo run --release` with no arguments.
const DEMO: &str = include_str!("../scenarios/demo.ron");

#[derive(Parser)]
#[command(
    name = "sortie",
    version,
    about = "Deterministic fixed-step simulation for UAV path-planning research",
    long_about = "Deterministic fixed-step simulation for UAV path-planning research.\n\n\
        A scenario (RON) goes in; a fixed-step bevy_ecs schedule advances the world; an MCAP \
        replay comes out that is byte-identical for the same scenario and seed on any machine. \
        Open replays in Foxglove Studio.\n\n\
        With no command, runs the built-in demo scenario and writes out/demo.mcap.",
    after_help = "Exit codes: 0 success; 1 a run faulted or a replay did not verify; 2 bad input (scenario, file, arguments)."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// `--allow-large`, on the commands that load a scenario (run, check, verify, batch).
const ALLOW_LARGE: &str = "Raise every scenario limit (ticks, UAVs, rays, obstacles, grid cells, optimiser \
    evaluations, RRT samples, …) ×100, for runs meant to be large. Without it, a scenario past a limit is \
    refused before it starts, naming the field and the limit";

#[derive(Subcommand)]
enum Command {
    /// Run one scenario, write its replay, print a per-UAV summary.
    Run(RunArgs),
    /// Validate scenario or experiment files without running them.
    #[command(long_about = "Validate scenario or experiment files without running them.\n\n\
        A scenario is parsed and validated (every field, the geometry, and what the run would \
        cost against the limits). An experiment is expanded into its run list (every scenario, \
        variant and seed, with every override applied and validated); `check` prints the run \
        count, as `sortie batch` would run it. An experiment with runs that its overrides make \
        invalid is refused (exit 2) unless --allow-invalid-runs is given.")]
    Check {
        /// Scenario or experiment files (RON).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Accept an experiment some of whose runs its overrides make invalid (`sortie batch`
        /// records each such run as a failed line).
        #[arg(long)]
        allow_invalid_runs: bool,
        #[arg(long, help = ALLOW_LARGE)]
        allow_large: bool,
        /// Override a scenario field first: PATH=VALUE with an experiment's variant paths
        /// (`uavs[*].planner.Direct.cruise_speed=30`, `end.max_ticks=500`,
        /// `uavs[0].planner.Mpc.strategy=Hybrid`); repeat for more (a later one wins). VALUE is
        /// RON; a bare word is a string (an enum variant's name), `Name(field: value)` a variant
        /// with fields (nested variant names quoted: `Mpc(strategy: "Hybrid")`). A path that
        /// matches nothing is refused with the nearest field names.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<sortie::experiment::SetArg>,
    },
    /// Re-simulate a replay from its embedded scenario and seed; exit 0 when the bytes match.
    Verify {
        /// A replay written by `sortie run`.
        replay: PathBuf,
        /// Threads for the re-simulation (the bytes must not depend on it).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        #[arg(long, help = ALLOW_LARGE)]
        allow_large: bool,
    },
    /// Describe a replay: header, run metadata, channels, attachments, digests.
    Info {
        /// A replay written by `sortie run`.
        replay: PathBuf,
    },
    /// Paper 004's random-cost-map comparison: Field D* vs D* Lite vs A*, beside Ferguson & Stentz's ratios.
    #[command(
        name = "grid-maps",
        long_about = "Paper 004's random-cost-map comparison: Field D* vs D* Lite vs A*, beside Ferguson & Stentz's ratios.\n\n\
        Each seed draws a SIZE × SIZE map of random cost patches; the three planners plan from the same start to \
        the same goal, then replan as new patches appear ahead of the start (Field D* and D* Lite incrementally, \
        A* from scratch). Prints a Markdown table (mean path cost, length, expansions, planning time) and the \
        Field D* / D* Lite ratios beside the published 0.96 (cost) and 1.7 (time); writes report.md and \
        results.csv into OUT. Costs and expansions are deterministic; times are wall-clock."
    )]
    GridMaps {
        /// Number of maps (seeds 0..N); maps with no route are skipped and listed.
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..))]
        seeds: u64,
        /// Map edge, cells.
        #[arg(long, default_value_t = 150, value_parser = clap::value_parser!(u64).range(8..=2000))]
        size: u64,
        /// Random cost patches per map.
        #[arg(long, default_value_t = 300)]
        patches: u64,
        /// Replans per map.
        #[arg(long, default_value_t = 10)]
        replans: u64,
        /// Output folder for report.md and results.csv.
        #[arg(long, default_value = "out/grid_maps")]
        out: PathBuf,
    },
    /// Paper 001's Table 3: the population optimisers on the 13 benchmark functions, mean ± std.
    #[command(
        name = "benchmark-functions",
        long_about = "Paper 001's Table 3: the population optimisers on the 13 benchmark functions, mean ± std.\n\n\
        Runs every chosen optimiser (CACHHO, HHO, ABC, WPA, PSO, ACO_R, and paper 002's WOA and GWO) RUNS times on \
        every chosen function of the paper's Table 1 (D dimensions, its search spaces) and prints the final best \
        value's mean ± std beside the paper's (D = 30, population 50, 5 000 iterations, 50 runs: pass \
        `--iterations 5000 --runs 50` for the paper's budget; the default is a tenth of it). Writes report.md and \
        results.csv (one line per run, with its wall time) into OUT. Values are deterministic per --seed whatever \
        --jobs; times are wall-clock."
    )]
    BenchmarkFunctions {
        /// Iterations per run (the paper: 5000).
        #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        iterations: u64,
        /// Independent runs per optimiser and function (the paper: 50).
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
        runs: u64,
        /// Population size.
        #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(2..=10_000))]
        population: u64,
        /// Dimensions D.
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=1000))]
        dimensions: u64,
        /// Functions, comma-separated (f1 … f13) [default: all].
        #[arg(long, value_delimiter = ',')]
        functions: Vec<String>,
        /// Optimisers, comma-separated (cachho, hho, abc, wpa, pso, aco, woa, gwo; the
        /// ablations cachho-no-omega = CACHHO with ω ≡ 1, hho-tent = HHO with CACHHO's Tent
        /// start only) [default: the eight, no ablation].
        #[arg(long, value_delimiter = ',')]
        optimisers: Vec<String>,
        /// Landscapes, comma-separated: original (Table 1 as printed), shifted (each minimum
        /// moved to a seeded point of the box), rotated (shifted, then a seeded rotation; f8
        /// not defined). One table per landscape in report.md.
        #[arg(long, value_delimiter = ',', default_value = "original")]
        landscapes: Vec<String>,
        /// Seed of every run's stream.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Parallel runs, at least 1 [default: number of cores].
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
        jobs: Option<u64>,
        /// Output folder for report.md and results.csv.
        #[arg(long, default_value = "out/benchmark_functions")]
        out: PathBuf,
    },
    /// Run an experiment (scenarios × seeds × variants) headless, in parallel, resumably.
    #[command(long_about = "Run an experiment (scenarios × seeds × variants) headless, in parallel, resumably.\n\n\
        Each finished run appends one line to OUT/results.jsonl; a killed batch resumed with \
        --resume ends with exactly the lines an uninterrupted one would have. Results do not \
        depend on --jobs. --shard K/N runs the runs whose index is K mod N (0 ≤ K < N), for a \
        Slurm array or a Kubernetes Indexed Job; `sortie report` merges the shard folders.")]
    Batch(BatchArgs),
    /// Tabulate batch output folders (merged): mean ± 95 % CI, median, IQR, paper tables, paired tests.
    Report {
        /// Folders written by `sortie batch --out`.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Md)]
        format: Format,
        /// Also write SVG figures (one per metric) as this folder, replaced as a whole [default: <first dir>/plots].
        /// A folder is given with `=`: `--plots=DIR` (a bare `--plots DIR` would read DIR as a results folder).
        #[arg(long, num_args = 0..=1, require_equals = true, value_name = "DIR")]
        plots: Option<Option<PathBuf>>,
    },
    /// Write a batch's results as per-run and per-UAV CSV, an SQLite database and OMPL logs.
    #[command(long_about = "Write a batch's results as flat files for pandas, R or SQL.\n\n\
        OUT (default: <first folder>/export) is one set, replaced as a whole: the files are written \
        into a fresh folder beside it that is swapped in at the end, so OUT never holds parts of \
        two exports; a folder holding anything else is refused. OUT/runs.csv: one row per run \
        (key, status, one column per variant axis, every run metric; the SQLite runs table has \
        the same axis columns); OUT/uavs.csv: one row per \
        run and UAV (flight metrics and every planner figure as pm.<name>); OUT/metrics.csv: \
        every metric's unit, meaning, better direction, aggregation over UAVs and whether it is a \
        flight metric (empty for runs that faulted or failed); OUT/results.sqlite: tables \
        experiment, metrics, runs, run_metrics, uavs, planner_metrics and curves (schema in \
        src/export.rs); OUT/ompl/<scenario>.log: OMPL benchmark logs (each variant a planner, \
        each seed a run) for `ompl_benchmark_statistics`, whose database Planner Arena loads. \
        Several folders (shards) are merged; each run appears once.")]
    Export {
        /// Folders written by `sortie batch --out`.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder, replaced as a whole [default: <first folder>/export].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Internal: one batch run in a child process (a job on stdin, its result line on stdout).
    #[command(name = "run-worker", hide = true)]
    RunWorker,
    /// Draw a replay as SVG: world, obstacles, trails, planned paths, sensor footprints, crashes.
    Plot {
        /// A replay written by `sortie run` or `sortie batch --record`.
        replay: PathBuf,
        /// SVG file to write [default: the replay's path with .svg].
        #[arg(long, value_name = "FILE.svg")]
        out: Option<PathBuf>,
        /// Ticks at which to draw sensor footprints [default: first, middle, last].
        #[arg(long, value_delimiter = ',', value_name = "TICK,...")]
        at: Option<Vec<u64>>,
        /// Write a self-contained HTML page instead, the world under a time slider with play /
        /// pause (no Foxglove needed) [default out: the replay's path with .html].
        #[arg(long, conflicts_with = "at")]
        animate: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    Md,
    Csv,
    Json,
}

#[derive(clap::Args)]
struct BatchArgs {
    /// Experiment file (RON).
    experiment: PathBuf,
    #[arg(long, help = ALLOW_LARGE)]
    allow_large: bool,
    /// Override a field of every run's scenario (after its variant's overrides): PATH=VALUE with an experiment's variant paths
    /// (`uavs[*].planner.Direct.cruise_speed=30`, `end.max_ticks=500`,
    /// `uavs[0].planner.Mpc.strategy=Hybrid`); repeat for more (a later one wins). VALUE is
    /// RON; a bare word is a string (an enum variant's name), `Name(field: value)` a variant
    /// with fields (nested variant names quoted: `Mpc(strategy: "Hybrid")`). A path that
    /// matches nothing is refused with the nearest field names.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<sortie::experiment::SetArg>,
    /// Output folder: results.jsonl, experiment.ron, replays/ [default: out/<experiment file stem>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Parallel runs, at least 1 [default: number of cores].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    jobs: Option<u64>,
    /// Run only slice K of N (0-based), e.g. --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N")]
    shard: Option<sortie::batch::Shard>,
    /// Continue a batch in OUT: skip runs already in results.jsonl, except those that ended in
    /// an environment failure (could not start or be limited, killed from outside, timed out),
    /// which run again.
    #[arg(long)]
    resume: bool,
    /// Like --resume, and also run again every run recorded as failed (run failures too).
    #[arg(long)]
    retry_failed: bool,
    /// Also write every run's replay under OUT/replays/.
    #[arg(long)]
    record: bool,
    /// Rewrite OUT/results.jsonl keeping every good line (each run once), then resume.
    #[arg(long)]
    repair: bool,
    /// Kill a run that takes longer than this, in seconds, and record it as failed.
    #[arg(long, default_value_t = 3600, value_name = "SECONDS", value_parser = clap::value_parser!(u64).range(1..))]
    run_timeout: u64,
    /// Address-space limit of each run's process, MiB; a run past it is recorded as failed.
    /// Lowered to what this process is allowed (`ulimit -v`) when that is less.
    #[arg(long, default_value_t = 8192, value_name = "MIB", value_parser = clap::value_parser!(u64).range(64..))]
    run_memory_mib: u64,
    /// Run in this process instead of one child process per run (a run that aborts then takes
    /// the batch with it; for debugging).
    #[arg(long)]
    in_process: bool,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario file (RON). `demo` runs the built-in demo.
    scenario: PathBuf,
    /// Seed for every random stream (overrides the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Replay file to write [default: out/<scenario name>.mcap].
    #[arg(long, value_name = "FILE.mcap")]
    out: Option<PathBuf>,
    /// Also write the final metrics as JSON.
    #[arg(long, value_name = "FILE.json")]
    metrics: Option<PathBuf>,
    /// Threads for bevy's executor: 1 runs single-threaded. Results never depend on it. (The
    /// replay is written on a thread of its own when the process may use more than one core.)
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    threads: u16,
    /// Do not write a replay.
    #[arg(long)]
    no_replay: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    quiet: bool,
    #[arg(long, help = ALLOW_LARGE)]
    allow_large: bool,
    /// Override a scenario field first: PATH=VALUE with an experiment's variant paths
    /// (`uavs[*].planner.Direct.cruise_speed=30`, `end.max_ticks=500`,
    /// `uavs[0].planner.Mpc.strategy=Hybrid`); repeat for more (a later one wins). VALUE is
    /// RON; a bare word is a string (an enum variant's name), `Name(field: value)` a variant
    /// with fields (nested variant names quoted: `Mpc(strategy: "Hybrid")`). A path that
    /// matches nothing is refused with the nearest field names.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<sortie::experiment::SetArg>,
    /// Stream the run to Foxglove while it runs, over Foxglove's WebSocket protocol on
    /// HOST:PORT (`--live` alone: 127.0.0.1:8765; port 0 picks a free one, printed). In
    /// Foxglove: Open connection → Foxglove WebSocket → ws://HOST:PORT. The run waits for
    /// the first subscription, then runs at `--live-speed`. The replay is written as
    /// without it.
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    live: Option<String>,
    /// With --live: simulated seconds per wall-clock second (0: as fast as it runs).
    #[arg(long, default_value_t = 1.0, value_name = "SPEED", requires = "live", value_parser = live_speed)]
    live_speed: f64,
}

/// `--live-speed`: a finite, non-negative factor.
fn live_speed(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a finite number ≥ 0 (sim seconds per wall second), found `{text}`")),
    }
}

/// An error with its exit code.
struct Failure {
    code: u8,
    message: String,
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        // Scenario errors carry their own full report; other errors print with their chain.
        match e.downcast_ref::<ScenarioError>() {
            Some(se) => Failure { code: 2, message: se.report() },
            None => Failure { code: 2, message: format!("{e:#}") },
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(
            Limits::default(),
            RunArgs {
                scenario: PathBuf::from("demo"),
                seed: None,
                out: Some(PathBuf::from("out/demo.mcap")),
                metrics: None,
                threads: 1,
                no_replay: false,
                quiet: false,
                allow_large: false,
                set: Vec::new(),
                live: None,
                live_speed: 1.0,
            },
        ),
        Some(Command::Run(args)) => run(Limits::new(args.allow_large), args),
        Some(Command::Check { files, allow_invalid_runs, allow_large, set }) => {
            check(Limits::new(allow_large), &files, allow_invalid_runs, &set)
        }
        Some(Command::Verify { replay, threads, allow_large }) => verify(Limits::new(allow_large), &replay, threads),
        Some(Command::Info { replay }) => info(&replay),
        Some(Command::Batch(args)) => batch(Limits::new(args.allow_large), args),
        Some(Command::Export { dirs, out }) => export(&dirs, out),
        Some(Command::RunWorker) => sortie::worker::serve().map_err(|message| Failure { code: 2, message }),
        Some(Command::Report { dirs, format, plots }) => report(&dirs, format, plots),
        Some(Command::Plot { replay, out, at, animate }) => {
            let out = out.unwrap_or_else(|| replay.with_extension(if animate { "html" } else { "svg" }));
            plot(&replay, &out, at.as_deref(), animate)
        }
        Some(Command::GridMaps { seeds, size, patches, replans, out }) => {
            grid_maps(seeds, size, patches, replans, &out)
        }
        Some(Command::BenchmarkFunctions {
            iterations,
            runs,
            population,
            dimensions,
            functions,
            optimisers,
            landscapes,
            seed,
            jobs,
            out,
        }) => {
            let spec = sortie_systems::optim::comparison::Spec {
                dimensions: dimensions as usize,
                population: population as usize,
                iterations: iterations as usize,
                runs: runs as usize,
                seed,
                landscape: sortie_systems::optim::benchmarks::Landscape::Original,
            };
            benchmark_functions(spec, &functions, &optimisers, &landscapes, jobs.map(|j| j as usize), &out)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message.trim_end());
            ExitCode::from(f.code)
        }
    }
}

fn load(limits: Limits, path: &Path) -> Result<Source> {
    if path.as_os_str() == "demo" && !path.exists() {
        return Ok(Source::from_text_with("<built-in demo>", DEMO, limits)?);
    }
    Ok(Source::from_file_with(path, limits)?)
}

fn run(limits: Limits, args: RunArgs) -> Result<(), Failure> {
    let src = sortie::experiment::apply_sets(&load(limits, &args.scenario)?, &args.set, limits)
        .map_err(|why| Failure { code: 2, message: why })?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(format!("{}.mcap", src.scenario.name)));
    let mut outputs = Vec::new();
    if !args.no_replay {
        outputs.push(("replay", out.as_path(), output::Replaces::Replay));
    }
    if let Some(path) = &args.metrics {
        outputs.push(("metrics", path.as_path(), output::Replaces::AnyFile));
    }
    output::check_outputs(&outputs, &[args.scenario.as_path()]).map_err(|message| Failure { code: 2, message })?;
    let opts = RunOptions {
        seed: args.seed,
        threads: usize::from(args.threads),
        record: !args.no_replay || args.live.is_some(),
        replay_thread: true,
    };
    let max_ticks = src.scenario.end.max_ticks;
    let mut bar = output::LazyProgress::new(max_ticks, !args.quiet && std::io::stderr().is_terminal());
    let mut result = match &args.live {
        None => simulate(&src, &opts, &mut |done, _| bar.update(done)).context("simulation failed")?,
        Some(addr) => run_live(&src, &opts, addr, args.live_speed, &mut bar)?,
    };
    bar.finish();
    if args.no_replay {
        result.replay = None;
    }

    if let Some(bytes) = &result.replay {
        output::write_atomically(&out, bytes).with_context(|| format!("cannot write replay {}", out.display()))?;
    }
    if let Some(path) = &args.metrics {
        let json = serde_json::to_vec_pretty(&result.report).context("metrics to JSON")?;
        output::write_atomically(path, &json).with_context(|| format!("cannot write metrics {}", path.display()))?;
    }
    if !args.quiet {
        println!("{}", output::summary_table(&result.report));
        let wrote = if result.replay.is_some() { format!(", replay {}", out.display()) } else { String::new() };
        println!(
            "{} ticks, {:.1} s simulated, bake {:.1} ms, run {:.1} ms{}{wrote}",
            result.report.ticks,
            result.report.sim_time_s,
            result.bake_wall.as_secs_f64() * 1e3,
            result.run_wall.as_secs_f64() * 1e3,
            {
                let (ms, plans) = (result.plan_wall.as_secs_f64() * 1e3, result.plans);
                if plans > 0 {
                    format!(" (replanning {ms:.1} ms over {plans} plans, {:.3} ms each)", ms / plans as f64)
                } else {
                    String::new()
                }
            },
        );
    }
    match result.fault {
        None => Ok(()),
        Some(f) => Err(Failure { code: 1, message: format!("run stopped: {f} (the replay is marked incomplete)") }),
    }
}

/// `run --live`: the simulation with its messages streamed to Foxglove (see `sortie::live`).
fn run_live(
    src: &Source,
    opts: &RunOptions,
    addr: &str,
    speed: f64,
    bar: &mut output::LazyProgress,
) -> Result<sortie_systems::RunResult, Failure> {
    let mut sim = sortie_systems::Simulation::new(src, opts).context("simulation failed")?;
    let stream =
        sortie::live::LiveStream::start(addr, sim.topics()).map_err(|e| Failure { code: 2, message: e.to_string() })?;
    let host = addr.rsplit_once(':').map_or(addr, |(h, _)| h);
    eprintln!(
        "streaming on ws://{host}:{}: in Foxglove, Open connection → Foxglove WebSocket → that URL; the run starts at the first subscription",
        stream.port()
    );
    stream.wait_for_viewer();
    let stream = std::rc::Rc::new(std::cell::RefCell::new(stream));
    let publisher = stream.clone();
    sim.observe_messages(Box::new(move |messages| publisher.borrow_mut().publish(messages)));
    let pacer = sortie::live::Pacer::new(speed);
    let dt_s = src.scenario.dt;
    let result = sim
        .run(&mut |done, _| {
            bar.update(done);
            pacer.wait_until(done as f64 * dt_s);
        })
        .context("simulation failed")?;
    if let Ok(stream) = std::rc::Rc::try_unwrap(stream) {
        stream.into_inner().stop();
    }
    Ok(result)
}

fn check(
    limits: Limits,
    paths: &[PathBuf],
    allow_invalid_runs: bool,
    sets: &[sortie::experiment::SetArg],
) -> Result<(), Failure> {
    let mut bad = 0;
    for p in paths {
        if sortie::experiment::is_experiment_file(p, limits.scenario_bytes) {
            match sortie::experiment::RunList::load_with(p, limits) {
                Ok(list) => {
                    let list = match list.with_sets(sets, limits) {
                        Ok(list) => list,
                        Err(why) => {
                            bad += 1;
                            eprintln!("error: {}: {why}", p.display());
                            continue;
                        }
                    };
                    let failing = list.runs.iter().filter(|r| r.source.is_err()).count();
                    if failing > 0 && !allow_invalid_runs {
                        bad += 1;
                        let first = list.runs.iter().find_map(|r| r.source.as_ref().err().map(|e| (r, e)));
                        let (r, why) = first.expect("a failing run");
                        eprintln!(
                            "{}: {failing} of {} runs are invalid after overrides (the first: {} {} seed {}: {why}); \
                             pass --allow-invalid-runs to accept them (`sortie batch` records them as failed)",
                            p.display(),
                            list.runs.len(),
                            r.scenario_path,
                            r.variant,
                            r.seed
                        );
                        continue;
                    }
                    let note = if failing > 0 {
                        format!(", {failing} of them invalid after overrides")
                    } else {
                        String::new()
                    };
                    println!(
                        "ok   {} (experiment {}, {} runs{note})",
                        p.display(),
                        list.experiment.name,
                        list.runs.len()
                    );
                }
                Err(e) => {
                    bad += 1;
                    eprintln!("{}", e.report().trim_end());
                }
            }
            continue;
        }
        let loaded = Source::from_file_with(p, limits).map_err(|e| e.report().trim_end().to_owned());
        match loaded
            .and_then(|src| sortie::experiment::apply_sets(&src, sets, limits).map_err(|why| format!("error: {why}")))
        {
            Ok(src) => {
                let n = src.scenario.uavs.len();
                println!("ok   {} ({}, {n} UAV{})", p.display(), src.scenario.name, if n == 1 { "" } else { "s" });
            }
            Err(message) => {
                bad += 1;
                eprintln!("{message}");
            }
        }
    }
    if bad > 0 {
        return Err(Failure { code: 2, message: format!("{bad} of {} file(s) invalid", paths.len()) });
    }
    Ok(())
}

fn read_replay(path: &Path) -> Result<(Vec<u8>, Replay)> {
    let bytes = sortie_engine::input::read_bounded(path, MAX_REPLAY_BYTES as u64, "a replay")?;
    let replay =
        Replay::parse(&bytes).with_context(|| format!("{} is not a readable sortie replay", path.display()))?;
    Ok((bytes, replay))
}

fn verify(limits: Limits, path: &Path, threads: usize) -> Result<(), Failure> {
    let (bytes, recorded) = read_replay(path)?;
    // Another format's bytes cannot come out of this build: say so before re-simulating.
    recorded.ensure_current_format().with_context(|| format!("{} cannot be verified", path.display()))?;
    let text = recorded.scenario_text().context("cannot re-simulate")?;
    let seed = recorded.seed().context("cannot re-simulate")?;
    let origin = format!("{}#scenario.ron", path.display());
    // The embedded scenario is untrusted too: validated with the same limits before it runs.
    let src = Source::from_text_with(origin, text, limits).map_err(anyhow::Error::from)?;
    let started = Instant::now();
    let opts = RunOptions { seed: Some(seed), threads, record: true, replay_thread: true };
    let result =
        sortie_systems::planners::external::resimulate(&src, &opts, &recorded).context("re-simulation failed")?;
    let fresh = result.replay.expect("recording was requested");
    if fresh == bytes {
        println!(
            "ok: {} re-simulates byte for byte ({} bytes, sha256 {}, {:.2} s)",
            path.display(),
            bytes.len(),
            sha256_hex(&bytes),
            started.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let again = Replay::parse(&fresh).context("re-simulated replay unreadable")?;
    let why = first_divergence(&recorded, &again, recorded.dt_ns().ok())
        .map_or_else(|| sortie_engine::replay::read::Divergence::Encoding.to_string(), |d| d.to_string());
    Err(Failure { code: 1, message: format!("{} does not verify: {why}", path.display()) })
}

fn info(path: &Path) -> Result<(), Failure> {
    let (bytes, r) = read_replay(path)?;
    print!("{}", output::replay_info(path, &bytes, &r));
    if r.outcome().is_none() {
        return Err(Failure { code: 1, message: "the replay has no end record: the run did not finish".to_owned() });
    }
    Ok(())
}

fn batch(limits: Limits, args: BatchArgs) -> Result<(), Failure> {
    let plan = sortie::experiment::RunList::load_with(&args.experiment, limits)
        .map_err(|e| Failure { code: 2, message: e.report() })?
        .with_sets(&args.set, limits)
        .map_err(|why| Failure { code: 2, message: format!("{}: {why}", args.experiment.display()) })?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(args.experiment.file_stem().unwrap_or_else(|| std::ffi::OsStr::new("batch")))
    });
    if out.exists() && !out.is_dir() {
        return Err(Failure {
            code: 2,
            message: format!(
                "--out {} exists and is not a folder: a batch writes a folder (choose another path)",
                out.display()
            ),
        });
    }
    let jobs = args.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), |j| j as usize);
    let isolation = if args.in_process {
        sortie::batch::Isolation::InProcess
    } else {
        let exe = std::env::current_exe().context("cannot find the sortie binary to run workers")?;
        let (memory_bytes, lowered) = sortie::worker::cap_to_allowed(args.run_memory_mib << 20);
        if let Some(allowed) = lowered {
            eprintln!(
                "note: run memory limit lowered to {} MiB: the shell allows no more (--run-memory-mib {})",
                allowed >> 20,
                args.run_memory_mib
            );
        }
        sortie::batch::Isolation::Process(sortie::worker::ProcessLimits {
            exe,
            memory_bytes: Some(memory_bytes),
            timeout: Some(std::time::Duration::from_secs(args.run_timeout)),
        })
    };
    let opts = sortie::batch::BatchOptions {
        out: out.clone(),
        jobs,
        shard: args.shard,
        resume: args.resume,
        record: args.record,
        repair: args.repair,
        retry_failed: args.retry_failed,
        allow_large: limits != Limits::default(),
        isolation,
    };
    let mut progress = output::BatchProgress::new(std::io::stderr().is_terminal());
    let summary = sortie::batch::run_batch(&plan, &opts, &mut |d, t, f| progress.update(d, t, f))
        .with_context(|| format!("batch into {}", out.display()))?;
    progress.finish();
    for (line, why) in &summary.repaired {
        eprintln!("repaired: dropped results.jsonl line {line}: {why}");
    }
    if summary.duplicates > 0 {
        eprintln!(
            "warning: results.jsonl has {} line(s) repeating an earlier run; the first of each counts (--repair removes them)",
            summary.duplicates
        );
    }
    if summary.retried > 0 {
        eprintln!(
            "note: running {} run(s) again that results.jsonl recorded as failed{}",
            summary.retried,
            if args.retry_failed { "" } else { " by the environment" }
        );
    }
    let results = out.join("results.jsonl");
    println!(
        "{}: {} runs in this slice, {} already done, {} run now in {:.1} s ({} jobs), {} failed; results in {}",
        plan.experiment.name,
        summary.total,
        summary.skipped,
        summary.ran,
        summary.wall_s,
        jobs,
        summary.failed,
        results.display()
    );
    let failures = summary.failures;
    if failures.total() > 0 {
        let hint = if failures.environment > 0 {
            "--resume runs the environment failures again, --retry-failed every failure"
        } else {
            "--retry-failed runs them again"
        };
        return Err(Failure {
            code: 1,
            message: format!(
                "{} of {} runs failed ({}); see {} (`sortie report` lists them; {hint})",
                failures.total(),
                summary.total,
                failures.describe(),
                results.display()
            ),
        });
    }
    Ok(())
}

fn report(dirs: &[PathBuf], format: Format, plots: Option<Option<PathBuf>>) -> Result<(), Failure> {
    let r = sortie::report::build(dirs).map_err(|e| Failure { code: 2, message: e.to_string() })?;
    if r.duplicate_lines > 0 {
        eprintln!(
            "warning: {} result line(s) repeat an earlier run and are left out (within one folder, `sortie batch … --repair` removes them; across folders, their batches ran the same runs: list each run's folder once)",
            r.duplicate_lines
        );
    }
    match format {
        Format::Md => print!("{}", sortie::report::markdown(&r)),
        Format::Csv => print!("{}", sortie::report::csv(&r)),
        Format::Json => println!("{}", serde_json::to_string_pretty(&r).context("report to JSON")?),
    }
    if let Some(dir) = plots {
        // The figures are one set: the folder is replaced as a whole (output::OutputSet).
        let dir = dir.unwrap_or_else(|| dirs[0].join("plots"));
        let cannot = || format!("cannot write the figures to {}", dir.display());
        let mut set = output::OutputSet::begin(&dir, "plots").with_context(cannot)?;
        let figures = sortie::plot::plot_report(&r);
        for (name, svg) in &figures {
            set.write(name, svg.as_bytes()).with_context(|| format!("cannot write {}", dir.join(name).display()))?;
        }
        set.commit().with_context(cannot)?;
        eprintln!("wrote {} figure(s) to {}", figures.len(), dir.display());
    }
    Ok(())
}

fn export(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<(), Failure> {
    if out.is_none() && dirs[0].join("runs.csv").is_file() {
        eprintln!(
            "note: {} holds runs.csv and the rest of an export by an earlier sortie, which wrote them beside \
             results.jsonl; exports now go to {} (remove the old files)",
            dirs[0].display(),
            dirs[0].join("export").display()
        );
    }
    let out = out.unwrap_or_else(|| dirs[0].join("export"));
    let (lines, experiment) =
        sortie::report::merged_lines(dirs).map_err(|e| Failure { code: 2, message: e.to_string() })?;
    let (name, text) = experiment.unwrap_or_default();
    // The files are one set, written as they are made into a fresh folder that replaces `out`
    // as a whole (output::OutputSet): a reader never sees runs.csv of one export beside
    // uavs.csv of another, and nothing of an earlier export (an OMPL log) is left over.
    let cannot = || format!("cannot write the export to {}", out.display());
    let mut set = output::OutputSet::begin(&out, "export").with_context(cannot)?;
    let mut put = |file: &str, bytes: &[u8]| {
        set.write(file, bytes).with_context(|| format!("cannot write {}", out.join(file).display()))
    };
    put("runs.csv", sortie::export::runs_csv(&lines).as_bytes())?;
    put("uavs.csv", sortie::export::uavs_csv(&lines).as_bytes())?;
    put("metrics.csv", sortie::export::metrics_csv().as_bytes())?;
    let db = sortie::export::sqlite(&lines, &name, &text).context("building the SQLite database")?;
    put("results.sqlite", &db)?;
    // When the batch began: its folder's experiment.ron is written before its first run (the
    // earliest of the merged folders'; a file's time, not the clock).
    let started = dirs
        .iter()
        .filter_map(|d| std::fs::metadata(d.join("experiment.ron")).and_then(|m| m.modified()).ok())
        .filter_map(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .min()
        .map(|d| sortie::export::utc_timestamp(d.as_secs()));
    let logs = sortie::export::ompl_logs(&lines, &name, started.as_deref());
    for (file, log) in &logs {
        put(&format!("ompl/{file}"), log.as_bytes())?;
    }
    set.commit().with_context(cannot)?;
    println!(
        "wrote {}: runs.csv, uavs.csv, metrics.csv, results.sqlite and {} OMPL log(s) in ompl/",
        out.display(),
        logs.len()
    );
    Ok(())
}

fn plot(path: &Path, out: &Path, at: Option<&[u64]>, animate: bool) -> Result<(), Failure> {
    output::check_outputs(&[("figure", out, output::Replaces::Figure)], &[path])
        .map_err(|message| Failure { code: 2, message })?;
    let (_, replay) = read_replay(path)?;
    let drawn = if animate { sortie::plot::animate_replay(&replay) } else { sortie::plot::plot_replay(&replay, at) };
    let svg = drawn.with_context(|| format!("cannot plot {}", path.display()))?;
    output::write_atomically(out, svg.as_bytes()).with_context(|| format!("cannot write {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Writes `files` as one output set of `kind` replacing the folder `out`.
fn write_set(out: &Path, kind: &'static str, files: &[(&str, &[u8])]) -> Result<(), Failure> {
    let cannot = || format!("cannot write {}", out.display());
    let mut set = output::OutputSet::begin(out, kind).with_context(cannot)?;
    for (name, bytes) in files {
        set.write(name, bytes).with_context(|| format!("cannot write {}", out.join(name).display()))?;
    }
    set.commit().with_context(cannot)?;
    Ok(())
}

fn grid_maps(seeds: u64, size: u64, patches: u64, replans: u64, out: &Path) -> Result<(), Failure> {
    use sortie_systems::planners::field_dstar::grid_maps::compare;
    use sortie_systems::planners::field_dstar::random_maps::MapSpec;
    let spec = MapSpec { size: size as usize, patches: patches as usize, replans: replans as usize };
    let seeds: Vec<u64> = (0..seeds).collect();
    let mut progress = output::BatchProgress::new(std::io::IsTerminal::is_terminal(&std::io::stderr()));
    let n = seeds.len();
    let cmp = compare(spec, &seeds, |done| progress.update(done, n, 0));
    progress.finish();
    if cmp.results.is_empty() {
        return Err(Failure { code: 1, message: "no map had a route; try fewer --patches".into() });
    }
    let md = cmp.markdown();
    // report.md and results.csv are one set: written into a fresh folder that replaces
    // `out` as a whole (output::OutputSet), never one file of this run beside one of another.
    write_set(out, "grid-maps", &[("report.md", md.as_bytes()), ("results.csv", cmp.csv().as_bytes())])?;
    println!("{md}\nwrote {} and {}", out.join("report.md").display(), out.join("results.csv").display());
    Ok(())
}

fn benchmark_functions(
    spec: sortie_systems::optim::comparison::Spec,
    functions: &[String],
    optimisers: &[String],
    landscapes: &[String],
    jobs: Option<usize>,
    out: &Path,
) -> Result<(), Failure> {
    use sortie_systems::optim::Method;
    use sortie_systems::optim::benchmarks::{Benchmark, Landscape};
    let bad = |what: &str, name: &str, known: String| Failure {
        code: 2,
        message: format!("unknown {what} `{name}`: expected one of {known}"),
    };
    let functions = if functions.is_empty() {
        Benchmark::ALL.to_vec()
    } else {
        let known = || Benchmark::ALL.map(|b| b.label()).join(", ");
        functions
            .iter()
            .map(|f| Benchmark::parse(f).ok_or_else(|| bad("function", f, known())))
            .collect::<Result<Vec<_>, _>>()?
    };
    let methods = if optimisers.is_empty() {
        Method::ALL.to_vec()
    } else {
        let known =
            || Method::ALL.into_iter().chain(Method::ABLATIONS).map(|m| m.label()).collect::<Vec<_>>().join(", ");
        optimisers
            .iter()
            .map(|m| Method::parse(m).ok_or_else(|| bad("optimiser", m, known())))
            .collect::<Result<Vec<_>, _>>()?
    };
    let known = || Landscape::ALL.map(|l| l.label()).join(", ");
    let landscapes = landscapes
        .iter()
        .map(|l| Landscape::parse(l).ok_or_else(|| bad("landscape", l, known())))
        .collect::<Result<Vec<_>, _>>()?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    // Runs per landscape: those of its defined instances only (no rotated f8).
    let runs_of =
        |landscape: Landscape| functions.iter().filter(|&&f| landscape.defines(f)).count() * methods.len() * spec.runs;
    let total: usize = landscapes.iter().map(|&l| runs_of(l)).sum();
    let progress =
        std::sync::Mutex::new(output::BatchProgress::new(std::io::IsTerminal::is_terminal(&std::io::stderr())));
    let (mut md, mut csv) = (String::new(), String::new());
    let mut before = 0;
    for landscape in landscapes {
        let spec = sortie_systems::optim::comparison::Spec { landscape, ..spec };
        let cmp = sortie_systems::optim::comparison::compare(spec, &methods, &functions, jobs, &|done| {
            if let Ok(mut p) = progress.lock() {
                p.update(before + done, total, 0);
            }
        });
        before += runs_of(landscape);
        md.push_str(&cmp.markdown());
        md.push('\n');
        let table = cmp.csv();
        // One header for the whole file.
        csv.push_str(if csv.is_empty() { &table } else { table.split_once('\n').map_or("", |(_, rows)| rows) });
    }
    if let Ok(mut p) = progress.lock() {
        p.finish();
    }
    // report.md and results.csv are one set: written into a fresh folder that replaces
    // `out` as a whole (output::OutputSet), never one file of this run beside one of another.
    write_set(out, "benchmark-functions", &[("report.md", md.as_bytes()), ("results.csv", csv.as_bytes())])?;
    println!("{md}\nwrote {} and {}", out.join("report.md").display(), out.join("results.csv").display());
    Ok(())
}
