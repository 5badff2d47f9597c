//! The replay writer on its own thread: the simulation hands its messages over and goes on
//! simulating while they are framed, compressed and checksummed.
//!
//! The bytes are the [`ReplayWriter`]'s, unchanged: one thread writes every message, in the
//! order the ticks produced them (a channel keeps order), so the file does not depend on
//! when the writer thread runs. Messages are handed over [`HANDOVER_BYTES`] or
//! [`HANDOVER_SENDS`] ticks at a time, whichever comes first (a hand-over a tick cost a
//! 1 000-UAV fleet more in waking the writer than the writer saved; a run's first hand-overs
//! hold fewer ticks), and at most [`BATCHES_IN_FLIGHT`] hand-overs wait for the writer, so
//! one that falls behind stops the simulation instead of filling memory: what the recording
//! holds beside the file is at most `BATCHES_IN_FLIGHT + 2` hand-overs of
//! `max(HANDOVER_BYTES, one tick's messages)`. A writer that fails stops, and the
//! simulation gets its error at the next hand-over or at the end. [`ReplaySink`] chooses
//! between this and writing on the caller's thread.

use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use super::{OutMessage, ReplayError, ReplayWriter};

/// Message bytes gathered before they are handed to the writer thread: four chunks' worth
/// (the writer's chunks are 256 KiB before compression).
pub const HANDOVER_BYTES: usize = 1 << 20;
/// Sends (a run sends once a tick) gathered at most before a hand-over, so a small fleet's
/// writer works beside the run too instead of all at its end. The first hand-over comes after
/// one send and each next one after twice as many, up to this: a short run (tens of ticks)
/// keeps its writer busy from the start instead of leaving it most of the work at the end.
pub const HANDOVER_SENDS: usize = 32;
/// Hand-overs waiting for the writer thread at most (then the simulation waits).
pub const BATCHES_IN_FLIGHT: usize = 4;

/// A [`ReplayWriter`] running on its own thread.
pub struct ReplayPipe {
    batches: Option<SyncSender<ToWriter>>,
    /// Messages not yet handed over, and their bytes.
    pending: Vec<OutMessage>,
    pending_bytes: usize,
    pending_sends: usize,
    /// Sends gathered before the next hand-over: 1, 2, 4, … up to [`HANDOVER_SENDS`].
    sends_per_handover: usize,
    worker: Option<JoinHandle<Result<ReplayWriter, ReplayError>>>,
}

impl ReplayPipe {
    /// Moves `writer` onto a new thread.
    pub fn spawn(writer: ReplayWriter) -> Result<Self, ReplayError> {
        let (batches, inbox) = mpsc::sync_channel(BATCHES_IN_FLIGHT);
        let worker = std::thread::Builder::new()
            .name("sortie-replay".to_owned())
            .spawn(move || write_batches(writer, inbox))
            .map_err(|e| ReplayError::Writer(format!("could not start the writer thread: {e}")))?;
        Ok(Self {
            batches: Some(batches),
            pending: Vec::new(),
            pending_bytes: 0,
            pending_sends: 0,
            sends_per_handover: 1,
            worker: Some(worker),
        })
    }

    /// Queues `messages` after every earlier one; hands the queue to the writer thread once it
    /// holds [`HANDOVER_BYTES`] or [`HANDOVER_SENDS`] sends, waiting while [`BATCHES_IN_FLIGHT`]
    /// hand-overs are queued. If the writer has stopped on an error, returns that error.
    pub fn send(&mut self, messages: Vec<OutMessage>) -> Result<(), ReplayError> {
        self.pending_bytes += messages.iter().map(|m| m.data.size_hint()).sum::<usize>();
        self.pending.extend(messages);
        self.pending_sends += 1;
        if self.pending_bytes < HANDOVER_BYTES && self.pending_sends < self.sends_per_handover {
            return Ok(());
        }
        self.sends_per_handover = (2 * self.sends_per_handover).min(HANDOVER_SENDS);
        self.hand_over()
    }

    /// Returns once every message sent so far is in the writer (benchmarks time a tick's whole
    /// recording with it; a run never needs it).
    pub fn flush(&mut self) -> Result<(), ReplayError> {
        self.hand_over()?;
        let (done, written) = mpsc::sync_channel(1);
        let sent = self.batches.as_ref().is_some_and(|batches| batches.send(ToWriter::Flush(done)).is_ok());
        if !sent || written.recv().is_err() {
            return Err(self.stop().err().unwrap_or_else(stopped_early));
        }
        Ok(())
    }

    /// Waits for every message to be written, writes `last` and the end record, and returns
    /// the file's bytes (see [`ReplayWriter::finish`]).
    pub fn finish(mut self, last: &[OutMessage], outcome: &str, ticks: u64) -> Result<Vec<u8>, ReplayError> {
        self.hand_over()?;
        let mut writer = self.stop()?;
        for m in last {
            writer.write(m)?;
        }
        writer.finish(outcome, ticks)
    }

    fn hand_over(&mut self) -> Result<(), ReplayError> {
        (self.pending_bytes, self.pending_sends) = (0, 0);
        let batch = std::mem::take(&mut self.pending);
        let Some(batches) = &self.batches else {
            return Err(ReplayError::Writer("the writer thread has already stopped".to_owned()));
        };
        if batches.send(ToWriter::Messages(batch)).is_err() {
            // The writer thread drops its inbox only when it stops: it has an error to give.
            return Err(self.stop().err().unwrap_or_else(stopped_early));
        }
        Ok(())
    }

    /// Closes the channel and waits for the writer thread to write what it holds.
    fn stop(&mut self) -> Result<ReplayWriter, ReplayError> {
        self.batches = None;
        let worker = self.worker.take().ok_or_else(stopped_early)?;
        worker.join().map_err(|_| ReplayError::Writer("the writer thread panicked".to_owned()))?
    }
}

impl Drop for ReplayPipe {
    /// A run abandoned before [`ReplayPipe::finish`] (an error in a tick) still joins its
    /// writer thread, so no thread outlives its run; the unfinished replay is dropped.
    fn drop(&mut self) {
        if self.worker.is_some() {
            let _unfinished = self.stop();
        }
    }
}

/// Where a run's replay is written: on the run's own thread, or on a writer thread of its own
/// (a [`ReplayPipe`]). The same bytes either way; the thread is worth it when a core would
/// otherwise idle, and costs a little more CPU in all (the messages cross between cores).
pub enum ReplaySink {
    Here(Box<ReplayWriter>),
    Thread(ReplayPipe),
}

impl ReplaySink {
    /// A writer on its own thread if `own_thread` and this process may run on more than one
    /// core (`available_parallelism`: the affinity mask or a cgroup's CPU limit, as under
    /// Slurm), else on the caller's: on one core the thread only adds switching (measured:
    /// +34 % against +28 % at 1 000 UAVs pinned to one core).
    pub fn new(writer: ReplayWriter, own_thread: bool) -> Result<Self, ReplayError> {
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        Ok(if own_thread && cores > 1 {
            Self::Thread(ReplayPipe::spawn(writer)?)
        } else {
            Self::Here(Box::new(writer))
        })
    }

    /// Writes `messages` after every earlier one (or hands them to the writer thread).
    pub fn send(&mut self, messages: Vec<OutMessage>) -> Result<(), ReplayError> {
        match self {
            Self::Here(writer) => messages.iter().try_for_each(|m| writer.write(m)),
            Self::Thread(pipe) => pipe.send(messages),
        }
    }

    /// Returns once every message sent so far is in the writer (see [`ReplayPipe::flush`]).
    pub fn flush(&mut self) -> Result<(), ReplayError> {
        match self {
            Self::Here(_) => Ok(()),
            Self::Thread(pipe) => pipe.flush(),
        }
    }

    /// Writes `last` and the end record and returns the file's bytes.
    pub fn finish(self, last: &[OutMessage], outcome: &str, ticks: u64) -> Result<Vec<u8>, ReplayError> {
        match self {
            Self::Here(mut writer) => {
                last.iter().try_for_each(|m| writer.write(m))?;
                writer.finish(outcome, ticks)
            }
            Self::Thread(pipe) => pipe.finish(last, outcome, ticks),
        }
    }
}

/// What the writer thread is sent.
enum ToWriter {
    Messages(Vec<OutMessage>),
    /// Answer on this once everything before it is written.
    Flush(SyncSender<()>),
}

fn write_batches(mut writer: ReplayWriter, inbox: Receiver<ToWriter>) -> Result<ReplayWriter, ReplayError> {
    for item in inbox {
        match item {
            ToWriter::Messages(batch) => {
                for m in &batch {
                    writer.write(m)?;
                }
            }
            // The sender waits on the answer; if it has gone, there is no one to tell.
            ToWriter::Flush(done) => _ = done.send(()),
        }
    }
    Ok(writer)
}

fn stopped_early() -> ReplayError {
    ReplayError::Writer("the writer thread stopped without an error".to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::{ReplayLayout, RunInfo, Topic};

    fn info() -> RunInfo {
        RunInfo {
            scenario_name: "pipe".to_owned(),
            scenario_text: "()".to_owned(),
            seed: 7,
            dt_ns: 100_000_000,
            channels: Vec::new(),
            layout: ReplayLayout::PerUav,
        }
    }

    fn batches() -> Vec<Vec<OutMessage>> {
        (0..40u64)
            .map(|tick| {
                (0..3u8)
                    .map(|k| {
                        let pad = "x".repeat(usize::from(k) * 20_000);
                        let json = format!("{{\"tick\":{tick},\"k\":{k},\"pad\":\"{pad}\"}}");
                        OutMessage::bytes(Topic::Events, tick * 100_000_000, json.into_bytes())
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn writes_the_same_bytes_on_either_thread_as_the_writer_itself() {
        let mut inline = ReplayWriter::new(&info()).unwrap();
        for m in batches().iter().flatten() {
            inline.write(m).unwrap();
        }
        let last = [OutMessage::bytes(Topic::Metrics, 4_000_000_000, b"{}".to_vec())];
        inline.write(&last[0]).unwrap();
        let expected = inline.finish("complete", 40).unwrap();

        for own_thread in [false, true] {
            let mut sink = ReplaySink::new(ReplayWriter::new(&info()).unwrap(), own_thread).unwrap();
            for (tick, batch) in batches().into_iter().enumerate() {
                sink.send(batch).unwrap();
                if tick % 7 == 0 {
                    sink.flush().unwrap();
                }
            }
            sink.send(Vec::new()).unwrap();
            assert!(sink.finish(&last, "complete", 40).unwrap() == expected, "own thread: {own_thread}");
        }
    }

    #[test]
    fn a_failed_write_reaches_the_sender() {
        let mut pipe = ReplayPipe::spawn(ReplayWriter::new(&info()).unwrap()).unwrap();
        // /fleet is not registered in a per-UAV replay: the writer thread stops on it.
        let mut error = None;
        for _ in 0..(BATCHES_IN_FLIGHT + 3) {
            let big = OutMessage::bytes(Topic::FleetPoints, 0, vec![b' '; HANDOVER_BYTES]);
            if let Err(e) = pipe.send(vec![big]) {
                error = Some(e);
                break;
            }
        }
        let error = match error {
            Some(e) => e,
            None => pipe.flush().unwrap_err(),
        };
        assert!(error.to_string().contains("/fleet"), "{error}");
    }
}
