//! `sortie._native`: the Rust side of the `sortie` Python package. Thin: every function here
//! calls what the CLI calls (scenario loading and validation, `--set` overrides, the run,
//! replay reading with its integrity checks, re-simulation), so the package and the CLI
//! cannot disagree. The Python layer (`python/sortie/`) builds the DataFrames and arrays.

use std::path::PathBuf;

use prost::Message;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use sortie::experiment::{SetArg, apply_sets};
use sortie_engine::components::{Pose, RadarScan, RangeReading, Sensor, Uav};
use sortie_engine::replay::integrity::MAX_REPLAY_BYTES;
use sortie_engine::replay::messages::{FleetState, UavStates};
use sortie_engine::replay::read::Replay as ReadReplay;
use sortie_engine::scenario::Limits;
use sortie_systems::comms::Network;
use sortie_systems::planners::external::{ExternalInput, resimulate};
use sortie_systems::{RunOptions, Simulation, Source, simulate};

create_exception!(
    _native,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be loaded, overridden or validated; the message is the CLI's located report."
);
create_exception!(_native, ReplayError, PyValueError, "A replay that cannot be read or fails its integrity checks.");

fn limits(allow_large: bool) -> Limits {
    Limits::new(allow_large)
}

/// A validated scenario: its RON text, where it came from, and the parsed scenario.
#[pyclass(module = "sortie._native", frozen)]
#[derive(Clone)]
struct Scenario {
    source: Source,
    allow_large: bool,
}

#[pymethods]
impl Scenario {
    /// Loads and validates a scenario file (the CLI's `sortie check` on it).
    #[staticmethod]
    #[pyo3(signature = (path, allow_large = false))]
    fn load(path: PathBuf, allow_large: bool) -> PyResult<Self> {
        let source =
            Source::from_file_with(&path, limits(allow_large)).map_err(|e| ScenarioError::new_err(e.report()))?;
        Ok(Self { source, allow_large })
    }

    /// Parses and validates RON text; `origin` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>".to_owned(), allow_large = false))]
    fn from_str(text: String, origin: String, allow_large: bool) -> PyResult<Self> {
        let source = Source::from_text_with(origin, text, limits(allow_large))
            .map_err(|e| ScenarioError::new_err(e.report()))?;
        Ok(Self { source, allow_large })
    }

    /// A copy with `path=value` overrides applied in order (each value RON text), exactly as
    /// `sortie run --set` applies them.
    fn with_sets(&self, sets: Vec<String>) -> PyResult<Self> {
        let parsed: Vec<SetArg> =
            sets.iter().map(|s| s.parse::<SetArg>().map_err(ScenarioError::new_err)).collect::<PyResult<_>>()?;
        let source = apply_sets(&self.source, &parsed, limits(self.allow_large)).map_err(ScenarioError::new_err)?;
        Ok(Self { source, allow_large: self.allow_large })
    }

    /// Validates the text again (a loaded scenario already passed); raises `ScenarioError`.
    fn check(&self) -> PyResult<()> {
        Source::from_text_with(self.source.origin.clone(), self.source.text.clone(), limits(self.allow_large))
            .map(|_| ())
            .map_err(|e| ScenarioError::new_err(e.report()))
    }

    #[getter]
    fn text(&self) -> String {
        self.source.text.clone()
    }

    #[getter]
    fn name(&self) -> String {
        self.source.scenario.name.clone()
    }

    #[getter]
    fn origin(&self) -> String {
        self.source.origin.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.source.scenario.seed
    }

    /// (id, planner name) of every UAV, in scenario order.
    #[getter]
    fn uavs(&self) -> Vec<(u32, &'static str)> {
        use sortie_engine::scenario::PlannerChoice;
        self.source.scenario.uavs.iter().map(|u| (u.id, u.planner.name())).collect()
    }

    /// The whole scenario as JSON text (every field, defaults filled in).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.source.scenario).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} UAVs, from {})",
            self.source.scenario.name,
            self.source.scenario.uavs.len(),
            self.source.origin
        )
    }
}

/// A finished run as Python gets it: the report (JSON text), the run-level metrics (JSON
/// text, as `results.jsonl` has them), the events (JSON text of each `/sortie/events`
/// message) and the replay's bytes.
type Finished<'py> = (String, String, Vec<String>, Option<Bound<'py, PyBytes>>);

fn finished<'py>(py: Python<'py>, result: sortie_systems::RunResult) -> PyResult<Finished<'py>> {
    let timing = sortie::results::RunTiming::of(&result);
    let metrics = sortie::results::run_metrics(&result.report, timing);
    let events = match &result.replay {
        Some(bytes) => ReadReplay::parse(bytes)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .messages
            .iter()
            .filter(|m| m.topic == "/sortie/events")
            .map(|m| String::from_utf8_lossy(&m.data).into_owned())
            .collect(),
        None => Vec::new(),
    };
    Ok((json(&result.report)?, json(&metrics)?, events, result.replay.map(|b| PyBytes::new(py, &b))))
}

/// `value` as JSON text.
fn json(value: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Runs a scenario to its end, as `sortie run` does (the replay is always built: the events
/// come from it).
#[pyfunction]
#[pyo3(signature = (scenario, seed = None))]
fn run<'py>(py: Python<'py>, scenario: &Scenario, seed: Option<u64>) -> PyResult<Finished<'py>> {
    let opts = RunOptions { seed, threads: 1, record: true, replay_thread: false };
    let result = py
        .detach(|| simulate(&scenario.source, &opts, &mut |_, _| {}))
        .map_err(|e| PyRuntimeError::new_err(format!("simulation failed: {e}")))?;
    finished(py, result)
}

/// Writes bytes to `path` atomically (a temporary file renamed over it), as the CLI writes.
#[pyfunction]
fn write_atomically(path: PathBuf, data: &[u8]) -> PyResult<()> {
    sortie::output::write_atomically(&path, data)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot write {}: {e}", path.display())))
}

/// Reads a replay through the same integrity checks as `sortie verify`.
fn read_checked(path: &std::path::Path) -> PyResult<(Vec<u8>, ReadReplay)> {
    let bytes = sortie_engine::input::read_bounded(path, MAX_REPLAY_BYTES as u64, "a replay")
        .map_err(|e| ReplayError::new_err(e.to_string()))?;
    let replay = ReadReplay::parse(&bytes)
        .map_err(|e| ReplayError::new_err(format!("{} is not a readable sortie replay: {e}", path.display())))?;
    Ok((bytes, replay))
}

/// One UAV at one recorded tick: (tick, id, x, y, heading, speed, turn_rate, status).
type StateRow = (u64, u32, f64, f64, f64, f64, f64, i32);

/// A replay's contents: metadata, attachments, channels and every message, plus the state
/// channel decoded to rows `(tick, id, x, y, heading, speed, turn_rate, status)`.
#[pyfunction]
fn read_replay<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let (_, r) = read_checked(&path)?;
    let out = PyDict::new(py);
    out.set_item("library", &r.library)?;
    out.set_item("metadata", r.metadata.clone())?;
    out.set_item("channels", r.channels.clone())?;
    out.set_item("encodings", r.encodings.clone())?;
    let attachments = PyDict::new(py);
    for (name, _, data) in &r.attachments {
        attachments.set_item(name, PyBytes::new(py, data))?;
    }
    out.set_item("attachments", attachments)?;
    let messages = PyList::empty(py);
    let mut states: Vec<StateRow> = Vec::new();
    for m in &r.messages {
        messages.append((m.topic.as_str(), m.log_time, PyBytes::new(py, &m.data)))?;
        let decoded = match m.topic.as_str() {
            "/sortie/state" => UavStates::decode(m.data.as_slice()).ok(),
            "/sortie/fleet" => FleetState::decode(m.data.as_slice()).ok().and_then(|f| f.to_rows()),
            _ => continue,
        };
        let st = decoded.ok_or_else(|| {
            ReplayError::new_err(format!("{}: a state message at {} ns does not decode", path.display(), m.log_time))
        })?;
        states.extend(st.uavs.iter().map(|u| (st.tick, u.id, u.x, u.y, u.heading, u.speed, u.turn_rate, u.status)));
    }
    out.set_item("messages", messages)?;
    out.set_item("states", states)?;
    Ok(out)
}

/// Re-simulates a replay from its embedded scenario, seed and recorded external commands;
/// returns (whether the bytes match, a message), as `sortie verify` does.
#[pyfunction]
#[pyo3(signature = (path, allow_large = false))]
fn verify(py: Python<'_>, path: PathBuf, allow_large: bool) -> PyResult<(bool, String)> {
    let (bytes, recorded) = read_checked(&path)?;
    recorded.ensure_current_format().map_err(|e| ReplayError::new_err(e.to_string()))?;
    let text = recorded.scenario_text().map_err(|e| ReplayError::new_err(e.to_string()))?;
    let seed = recorded.seed().map_err(|e| ReplayError::new_err(e.to_string()))?;
    let origin = format!("{}#scenario.ron", path.display());
    let src =
        Source::from_text_with(origin, text, limits(allow_large)).map_err(|e| ScenarioError::new_err(e.report()))?;
    let opts = RunOptions { seed: Some(seed), threads: 1, record: true, replay_thread: false };
    let result = py
        .detach(|| resimulate(&src, &opts, &recorded))
        .map_err(|e| PyRuntimeError::new_err(format!("re-simulation failed: {e}")))?;
    let fresh = result.replay.unwrap_or_default();
    if fresh == bytes {
        Ok((true, format!("{} re-simulates byte for byte ({} bytes)", path.display(), bytes.len())))
    } else {
        let again = ReadReplay::parse(&fresh).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let why = sortie_engine::replay::read::first_divergence(&recorded, &again, recorded.dt_ns().ok())
            .map_or_else(|| "the encoding differs".to_owned(), |d| d.to_string());
        Ok((false, format!("{} does not verify: {why}", path.display())))
    }
}

/// A simulation stepped from Python: UAVs with an `External` planner fly the commands given
/// to `step`, the others their own planners.
#[pyclass(module = "sortie._native", unsendable)]
struct Sim {
    sim: Option<Simulation>,
    started: std::time::Instant,
    done: bool,
    fault: Option<sortie_engine::components::FaultKind>,
}

#[pymethods]
impl Sim {
    #[new]
    #[pyo3(signature = (scenario, seed = None, record = true))]
    fn new(scenario: &Scenario, seed: Option<u64>, record: bool) -> PyResult<Self> {
        let opts = RunOptions { seed, threads: 1, record, replay_thread: false };
        let mut sim = Simulation::new(&scenario.source, &opts).map_err(|e| ScenarioError::new_err(e.to_string()))?;
        sim.bake().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let fault = sim.take_fault();
        let done = fault.is_some();
        Ok(Self { sim: Some(sim), started: std::time::Instant::now(), done, fault })
    }

    /// One tick with `commands` {uav id: (speed m/s, turn rate rad/s)} for the external UAVs
    /// (a UAV left out keeps its last command). Returns whether the run has ended (the end
    /// condition, a fault, or the scenario's `max_ticks`).
    fn step(&mut self, commands: std::collections::BTreeMap<u32, (f64, f64)>) -> PyResult<bool> {
        if self.done {
            return Err(PyRuntimeError::new_err("the run has ended: call finish() (or reset the environment)"));
        }
        if let Some((id, _)) = commands.iter().find(|(_, (v, w))| !(v.is_finite() && w.is_finite())) {
            return Err(PyValueError::new_err(format!("UAV {id}: a command must be finite")));
        }
        let sim = self.sim.as_mut().ok_or_else(|| PyRuntimeError::new_err("finished"))?;
        if !commands.is_empty() {
            let mut input = sim
                .input_mut::<ExternalInput>()
                .ok_or_else(|| PyValueError::new_err("commands given, but the scenario has no `External` UAV"))?;
            input.given = commands;
        }
        let finished = sim.step().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        self.fault = sim.take_fault();
        let (ticks, max) = sim.ticks();
        self.done = finished || self.fault.is_some() || ticks >= max;
        Ok(self.done)
    }

    /// Ticks run so far.
    #[getter]
    fn tick(&self) -> u64 {
        self.sim.as_ref().map_or(0, |s| s.ticks().0)
    }

    #[getter]
    fn max_ticks(&self) -> u64 {
        self.sim.as_ref().map_or(0, |s| s.ticks().1)
    }

    #[getter]
    fn done(&self) -> bool {
        self.done
    }

    /// Every UAV as a dict: id, x, y, heading, speed, turn_rate (commanded), status, goal,
    /// its sensors' detections this tick (obstacle id, distance to its boundary, closest point
    /// x, y: range discs name the obstacle, radar returns give id −1; ray fans are not
    /// included) and the radio neighbours heard this tick (id, link quality).
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        use sortie_engine::components::{ControlCommand, FlightStatus, Goal};
        let sim = self.sim.as_mut().ok_or_else(|| PyRuntimeError::new_err("finished"))?;
        let world = sim.world();
        let links: Vec<(u32, u32, f64)> = world.get_resource::<Network>().map(|n| n.live.clone()).unwrap_or_default();
        let mut readings: std::collections::BTreeMap<u32, Vec<(i64, f64, f64, f64)>> = Default::default();
        let discs = world.try_query::<(&Sensor, &RangeReading)>();
        for (sensor, reading) in discs.iter().flat_map(|q| q.iter_manual(world)) {
            readings.entry(sensor.uav_id).or_default().extend(
                reading.detections.iter().map(|d| (i64::from(d.obstacle_id), d.distance_m, d.closest.x, d.closest.y)),
            );
        }
        let poses: std::collections::BTreeMap<u32, Pose> = world
            .try_query::<(&Uav, &Pose)>()
            .iter()
            .flat_map(|q| q.iter_manual(world))
            .map(|(u, p)| (u.id, *p))
            .collect();
        let radars = world.try_query::<(&Sensor, &RadarScan)>();
        for (sensor, scan) in radars.iter().flat_map(|q| q.iter_manual(world)) {
            let Some(pose) = poses.get(&sensor.uav_id) else { continue };
            // Paper 004's azimuth is clockwise from the heading: the world angle is β − α.
            readings.entry(sensor.uav_id).or_default().extend(scan.returns.iter().map(|r| {
                let angle = pose.heading_rad - r.azimuth_rad;
                (
                    -1,
                    r.range_m,
                    pose.position.x + r.range_m * libm::cos(angle),
                    pose.position.y + r.range_m * libm::sin(angle),
                )
            }));
        }
        let fleet = world.try_query::<(&Uav, &Pose, &ControlCommand, &FlightStatus, &Goal)>();
        let mut uavs: Vec<_> = fleet
            .iter()
            .flat_map(|q| q.iter_manual(world))
            .map(|(u, p, c, s, g)| (u.id, *p, *c, *s, g.position))
            .collect();
        uavs.sort_by_key(|u| u.0);
        let out = PyList::empty(py);
        for (id, pose, cmd, status, goal) in uavs {
            let d = PyDict::new(py);
            d.set_item("id", id)?;
            d.set_item("x", pose.position.x)?;
            d.set_item("y", pose.position.y)?;
            d.set_item("heading", pose.heading_rad)?;
            d.set_item("speed", cmd.speed_mps)?;
            d.set_item("turn_rate", cmd.turn_rate_radps)?;
            d.set_item("status", format!("{status:?}").to_lowercase())?;
            d.set_item("goal", (goal.x, goal.y))?;
            d.set_item("detections", readings.remove(&id).unwrap_or_default())?;
            let heard: Vec<(u32, f64)> = links.iter().filter(|l| l.1 == id).map(|l| (l.0, l.2)).collect();
            d.set_item("neighbours", heard)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Ends the run, as `run` returns it.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Finished<'py>> {
        let sim = self.sim.take().ok_or_else(|| PyRuntimeError::new_err("finish() was called already"))?;
        let fault = self.fault.take();
        let wall = self.started.elapsed();
        let result =
            sim.finish(fault, std::time::Duration::ZERO, wall).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        self.done = true;
        finished(py, result)
    }
}

/// Each metric's unit, by the name `load_results` gives its column (`pm.<name>` for a
/// planner's; engine metrics by name).
#[pyfunction]
fn metric_units() -> std::collections::BTreeMap<String, String> {
    sortie::results::metric_units()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_class::<Sim>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(write_atomically, m)?)?;
    m.add_function(wrap_pyfunction!(read_replay, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(metric_units, m)?)?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("ReplayError", m.py().get_type::<ReplayError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
