//! Batch runs in child processes, so that no run can take the batch down with it: a run that
//! exhausts its memory (an allocation failure aborts a process; `catch_unwind` cannot see it),
//! overruns its time or crashes is recorded as that run's failure and the batch goes on. This
//! is what OMPL's benchmark does. The parent sends one [`WorkerJob`] as JSON on the child's
//! stdin; the child (`sortie run-worker`, hidden) runs it exactly as an in-process batch would
//! and prints the [`ResultLine`] as JSON on stdout.
//!
//! A worker dies with its batch: on Linux it asks for SIGKILL when its parent dies
//! (`PR_SET_PDEATHSIG`, set between fork and exec, then a check that the parent is still
//! there). It also enforces its time limit itself, twice: a CPU-time limit (`RLIMIT_CPU`,
//! `--run-timeout` + [`SELF_LIMIT_MARGIN_S`] s, then SIGXCPU) and a timer thread of the same
//! length that exits the worker; the parent kills it at `--run-timeout` before either fires.
//! A line without a result says whose failure it was ([`FailureKind`]).

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sortie_engine::scenario::Limits;
use sortie_systems::Source;

use crate::job::{WorkerJob, execute};
use crate::results::{FailureKind, ResultLine, RunStatus};

/// The child's resources.
#[derive(Debug, Clone)]
pub struct ProcessLimits {
    /// The `sortie` binary to run as the worker.
    pub exe: PathBuf,
    /// Address-space limit of the child (`RLIMIT_AS`), bytes. [`cap_to_allowed`] keeps it
    /// within what this process may give.
    pub memory_bytes: Option<u64>,
    /// Wall time after which the child is killed. The child also stops itself: its CPU time
    /// is limited (`RLIMIT_CPU`) to this plus [`SELF_LIMIT_MARGIN_S`], rounded up, and the
    /// worker runs a timer of the same length (see [`serve`]).
    pub timeout: Option<Duration>,
}

/// Seconds past `--run-timeout` after which a worker stops itself (CPU-time limit and its own
/// timer): the parent kills it at the timeout; this is for a worker whose parent is gone.
pub const SELF_LIMIT_MARGIN_S: u64 = 2;

/// The type of `getrlimit`'s resource argument.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
type Resource = libc::__rlimit_resource_t;
#[cfg(all(unix, not(all(target_os = "linux", target_env = "gnu"))))]
type Resource = libc::c_int;

/// This process's soft limit of `resource` (`None`: unlimited).
#[cfg(unix)]
#[allow(clippy::useless_conversion)] // rlim_t is u64 here, not on every Unix
fn soft_limit(resource: Resource) -> Option<u64> {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes the struct it is given and nothing else.
    let ok = unsafe { libc::getrlimit(resource, &mut limit) } == 0;
    (ok && limit.rlim_cur != libc::RLIM_INFINITY).then(|| u64::try_from(limit.rlim_cur).unwrap_or(u64::MAX))
}

/// The address-space limit a child may be given: `requested`, or this process's own soft
/// `RLIMIT_AS` where that is lower (a child can never be allowed more than its parent; asking
/// makes `setrlimit` fail with "Operation not permitted" for every run). `Some(limit)` when it
/// had to be lowered.
pub fn cap_to_allowed(requested: u64) -> (u64, Option<u64>) {
    #[cfg(unix)]
    if let Some(allowed) = soft_limit(libc::RLIMIT_AS)
        && allowed < requested
    {
        return (allowed, Some(allowed));
    }
    (requested, None)
}

/// Runs `job` in a child process under `limits`; whatever happens to the child, a line,
/// saying whose failure it was when there is no result ([`FailureKind`]).
pub fn run_in_child(job: &WorkerJob, limits: &ProcessLimits) -> ResultLine {
    let mut cmd = Command::new(&limits.exe);
    cmd.arg("run-worker").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
    configure_child(&mut cmd, limits);
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => {
            return job.failed_as(
                FailureKind::Environment,
                format!("cannot start the run's process {}: {e}", limits.exe.display()),
            );
        }
    };
    let mut job = job.clone();
    job.timeout_s = limits.timeout.map(|t| t.as_secs_f64().ceil() as u64);
    let json = serde_json::to_vec(&job).expect("jobs serialise");
    if let Some(mut stdin) = child.stdin.take() {
        // A child that died at once closes the pipe; its exit status says why.
        let _ = stdin.write_all(&json);
    }
    // Read both pipes on their own threads, so a child with a large line never blocks.
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut out = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut out);
            }
            out
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Ok(status),
            Ok(None) if limits.timeout.is_some_and(|t| started.elapsed() > t) => {
                let _ = child.kill();
                let _ = child.wait();
                break Err(format!("timed out after {:.0} s (--run-timeout)", started.elapsed().as_secs_f64()));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => break Err(format!("lost the run's process: {e}")),
        }
    };
    let out = stdout.join().unwrap_or_default();
    let err = stderr.join().unwrap_or_default();
    match status {
        Err(why) => job.failed_as(FailureKind::Environment, why),
        Ok(status) => match serde_json::from_slice::<ResultLine>(&out) {
            Ok(line) if status.success() => line,
            _ => {
                let (kind, why) = death(status, &err, limits.memory_bytes);
                job.failed_as(kind, why)
            }
        },
    }
}

/// Why a child ended without a line, in words, and whose failure that was: an abort (an
/// allocation past the run's memory limit), a crash signal or a panic outside the run's
/// `catch_unwind` (exit 101) are the run's; SIGKILL (the OOM killer, or someone), SIGXCPU
/// (the CPU-time limit), other signals and other exits are the environment's.
fn death(status: std::process::ExitStatus, stderr: &[u8], memory: Option<u64>) -> (FailureKind, String) {
    let tail: String = String::from_utf8_lossy(stderr).lines().rev().take(3).collect::<Vec<_>>().join(" | ");
    let (kind, cause) = match signal_of(status) {
        Some(6) => {
            let limit = memory.map_or(String::new(), |b| format!(" (the limit is {} MiB, --run-memory-mib)", b >> 20));
            (FailureKind::Run, format!("aborted (signal 6): most often an allocation beyond the run's memory{limit}"))
        }
        Some(9) => (FailureKind::Environment, "killed (signal 9): out of memory or killed from outside".to_owned()),
        Some(24) => (
            FailureKind::Environment,
            format!("killed (signal 24): past its CPU-time limit (--run-timeout + {SELF_LIMIT_MARGIN_S} s)"),
        ),
        Some(s @ (4 | 7 | 8 | 11)) => (FailureKind::Run, format!("crashed (signal {s})")),
        Some(s) => (FailureKind::Environment, format!("killed by signal {s} from outside")),
        None if status.code() == Some(101) => (FailureKind::Run, format!("panicked ({status})")),
        None => (FailureKind::Environment, format!("exited with {status} without a result")),
    };
    let why = if tail.is_empty() {
        format!("the run's process died: {cause}")
    } else {
        format!("the run's process died: {cause}: {tail}")
    };
    (kind, why)
}

#[cfg(unix)]
fn signal_of(status: std::process::ExitStatus) -> Option<i32> {
    std::os::unix::process::ExitStatusExt::signal(&status)
}

#[cfg(not(unix))]
fn signal_of(_status: std::process::ExitStatus) -> Option<i32> {
    None
}

/// What the child does between fork and exec: take its address-space and CPU-time limits,
/// and (Linux) ask to be killed when its parent dies (`PR_SET_PDEATHSIG`), then check that
/// the parent is still the one that forked it: a parent killed before the `prctl` would send
/// no signal, so the child exits at once.
#[cfg(unix)]
fn configure_child(cmd: &mut Command, limits: &ProcessLimits) {
    use std::os::unix::process::CommandExt;
    let rlimit = |soft: u64, hard: u64| libc::rlimit { rlim_cur: soft as libc::rlim_t, rlim_max: hard as libc::rlim_t };
    let memory = limits.memory_bytes.map(|bytes| rlimit(bytes, bytes));
    let cpu = limits.timeout.map(|t| {
        let soft = t.as_secs_f64().ceil() as u64 + SELF_LIMIT_MARGIN_S;
        // Never above what this process may use (`ulimit -t`): SIGXCPU at the soft limit,
        // SIGKILL a second later.
        let soft = soft_limit(libc::RLIMIT_CPU).map_or(soft, |allowed| soft.min(allowed));
        rlimit(soft, soft + 1)
    });
    let parent = std::process::id();
    // SAFETY: between fork and exec the closure only makes system calls that are
    // async-signal-safe (setrlimit, prctl, getppid, _exit) and touches no memory the parent
    // shares.
    unsafe {
        cmd.pre_exec(move || {
            if let Some(limit) = &memory
                && libc::setrlimit(libc::RLIMIT_AS, limit) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            if let Some(limit) = &cpu {
                // A hard limit above the parent's cannot be set: keep the parent's then.
                let mut current = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
                let mut limit = *limit;
                if libc::getrlimit(libc::RLIMIT_CPU, &mut current) == 0
                    && current.rlim_max != libc::RLIM_INFINITY
                    && current.rlim_max < limit.rlim_max
                {
                    limit.rlim_max = current.rlim_max;
                    limit.rlim_cur = limit.rlim_cur.min(current.rlim_max);
                }
                if libc::setrlimit(libc::RLIMIT_CPU, &limit) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
            }
            #[cfg(target_os = "linux")]
            {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong, 0, 0, 0) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                if libc::getppid() as u32 != parent {
                    libc::_exit(1);
                }
            }
            let _ = parent;
            Ok(())
        });
    }
}

#[cfg(not(unix))]
fn configure_child(_cmd: &mut Command, _limits: &ProcessLimits) {}

/// `sortie run-worker`: reads one job from stdin, runs it, prints its line on stdout.
pub fn serve() -> Result<(), String> {
    let mut input = Vec::new();
    std::io::stdin().read_to_end(&mut input).map_err(|e| format!("reading the job: {e}"))?;
    let job: WorkerJob = serde_json::from_slice(&input).map_err(|e| format!("not a job: {e}"))?;
    if let Some(t) = job.timeout_s {
        // The worker's own timer, so that no run outlives --run-timeout even when its parent
        // is gone (the parent kills it at the timeout; this fires a margin later). Wall time
        // only ends the process here; it never reaches the simulation.
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(t + SELF_LIMIT_MARGIN_S));
            eprintln!("the run passed --run-timeout ({t} s) and its worker stopped itself");
            std::process::exit(3);
        });
    }
    let line = match &job.source {
        Err(e) => job.failed(format!("invalid override: {e}")),
        Ok((origin, text)) => {
            match Source::from_text_with(origin.clone(), text.clone(), Limits::new(job.allow_large)) {
                Err(e) => job.failed(format!("invalid scenario: {e}")),
                Ok(src) => execute(&job, &src),
            }
        }
    };
    debug_assert!(line.status != RunStatus::Ok || line.error.is_none());
    let json = serde_json::to_string(&line).map_err(|e| format!("writing the line: {e}"))?;
    println!("{json}");
    Ok(())
}
