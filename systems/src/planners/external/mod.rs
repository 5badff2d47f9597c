//! `external`: a UAV whose (v, ω) command comes from outside the simulation each tick (from
//! Python: `sortie.Sim.step`, the Gymnasium and PettingZoo environments), while the other UAVs
//! fly their own planners.
//!
//! Determinism: the commands are the run's input, so every command given is recorded on
//! `/external/commands` (one message per tick that got one). `sortie verify` reads them back
//! ([`ExternalScript::from_replay`]) and re-simulates such a run without Python, byte for
//! byte. A tick with no new command for a UAV repeats its last one (the params' `speed` and
//! `turn_rate` before the first).

mod params;
mod script;
mod system;

pub use params::ExternalParams;
pub use script::{COMMANDS_TOPIC, CommandRecord, ExternalScript, ScriptError};
pub use system::{External, ExternalInput, ExternalPlanner};

use sortie_engine::replay::read::Replay;

use crate::sim::{RunOptions, RunResult, SimError, Simulation, Source};

/// Why a recorded run could not be re-simulated.
#[derive(Debug, thiserror::Error)]
pub enum ResimulateError {
    #[error(transparent)]
    Script(#[from] ScriptError),
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Re-simulates `src` as `recorded` ran it: with the external commands it recorded, if any
/// (the only recorded input a run can have). What `sortie verify` runs.
pub fn resimulate(src: &Source, opts: &RunOptions, recorded: &Replay) -> Result<RunResult, ResimulateError> {
    let mut sim = Simulation::new(src, opts)?;
    if let Some(script) = ExternalScript::from_replay(recorded)? {
        match sim.input_mut::<ExternalInput>() {
            Some(mut input) => *input = ExternalInput::scripted(script),
            None => {
                return Err(ScriptError::BadMessage {
                    index: 0,
                    why: "the replay records external commands, but its scenario has no `External` UAV".into(),
                }
                .into());
            }
        }
    }
    Ok(sim.run(&mut |_, _| {})?)
}
