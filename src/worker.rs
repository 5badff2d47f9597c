//! Batch runs in child processes, so that no run can take the batch down with it: a run that
//! exhausts its memory (an allocation failure aborts a process; `catch_unwind` cannot see it),
//! overruns its time or crashes is recorded as that run's failure and the batch goes on. This
//! is what OMPL's benchmark does. The parent sends one [`WorkerJob`] as JSON on the child's
//! stdin; the child (`sortie run-worker`, hidden) runs it exactly as an in-process batch would
//! and prints the [`ResultLine`] as JSON on stdout.

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sortie_engine::scenario::Limits;
use sortie_systems::Source;

use crate::job::{WorkerJob, execute};
use crate::results::{ResultLine, RunStatus};

/// The child's resources.
#[derive(Debug, Clone)]
pub struct ProcessLimits {
    /// The `sortie` binary to run as the worker.
    pub exe: PathBuf,
    /// Address-space limit of the child (`RLIMIT_AS`), bytes.
    pub memory_bytes: Option<u64>,
    /// Wall time after which the child is killed.
    pub timeout: Option<Duration>,
}

/// Runs `job` in a child process under `limits`; whatever happens to the child, a line.
pub fn run_in_child(job: &WorkerJob, limits: &ProcessLimits) -> ResultLine {
    let mut cmd = Command::new(&limits.exe);
    cmd.arg("run-worker").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
    if let Some(bytes) = limits.memory_bytes {
        limit_address_space(&mut cmd, bytes);
    }
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return job.failed(format!("cannot start the run's process {}: {e}", limits.exe.display())),
    };
    let json = serde_json::to_vec(job).expect("jobs serialise");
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
        Err(why) => job.failed(why),
        Ok(status) => match serde_json::from_slice::<ResultLine>(&out) {
            Ok(line) if status.success() => line,
            _ => job.failed(death(status, &err, limits.memory_bytes)),
        },
    }
}

/// Why a child ended without a line, in words.
fn death(status: std::process::ExitStatus, stderr: &[u8], memory: Option<u64>) -> String {
    let tail: String = String::from_utf8_lossy(stderr).lines().rev().take(3).collect::<Vec<_>>().join(" | ");
    let cause = match signal_of(status) {
        Some(6) => {
            let limit = memory.map_or(String::new(), |b| format!(" (the limit is {} MiB, --run-memory-mib)", b >> 20));
            format!("aborted (signal 6): most often an allocation beyond the run's memory{limit}")
        }
        Some(9) => "killed (signal 9): out of memory or killed from outside".to_owned(),
        Some(s) => format!("killed by signal {s}"),
        None => format!("exited with {status} without a result"),
    };
    if tail.is_empty() {
        format!("the run's process died: {cause}")
    } else {
        format!("the run's process died: {cause}: {tail}")
    }
}

#[cfg(unix)]
fn signal_of(status: std::process::ExitStatus) -> Option<i32> {
    std::os::unix::process::ExitStatusExt::signal(&status)
}

#[cfg(not(unix))]
fn signal_of(_status: std::process::ExitStatus) -> Option<i32> {
    None
}

#[cfg(unix)]
fn limit_address_space(cmd: &mut Command, bytes: u64) {
    use std::os::unix::process::CommandExt;
    let limit = libc::rlimit { rlim_cur: bytes as libc::rlim_t, rlim_max: bytes as libc::rlim_t };
    // SAFETY: between fork and exec the closure only calls setrlimit, which is
    // async-signal-safe, and touches no memory the parent shares.
    unsafe {
        cmd.pre_exec(move || {
            if libc::setrlimit(libc::RLIMIT_AS, &limit) == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
        });
    }
}

#[cfg(not(unix))]
fn limit_address_space(_cmd: &mut Command, _bytes: u64) {}

/// `sortie run-worker`: reads one job from stdin, runs it, prints its line on stdout.
pub fn serve() -> Result<(), String> {
    let mut input = Vec::new();
    std::io::stdin().read_to_end(&mut input).map_err(|e| format!("reading the job: {e}"))?;
    let job: WorkerJob = serde_json::from_slice(&input).map_err(|e| format!("not a job: {e}"))?;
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
