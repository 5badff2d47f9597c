//! Figures: `sortie plot` (one replay's world, trails, plans, sensor footprints, crashes:
//! `world`), its animation (`animation`) and `sortie report --plots` (per-metric box plots and
//! convergence curves: `report`). The replay reading and the frame they share are here.

use std::collections::BTreeMap;

use glam::DVec2;
use prost::Message as _;
use serde::Deserialize;
use sortie_engine::components::{beam_azimuth, beam_direction};
use sortie_engine::events::{EventKind, SimEvent};
use sortie_engine::geometry::ObstacleShape;
use sortie_engine::replay::foxglove::{LinePrimitive, SceneUpdate};
use sortie_engine::replay::messages::{FleetState, UavStates};
use sortie_engine::replay::read::Replay;
use sortie_engine::scenario::{SensorSpec, resolve_obstacles};
use sortie_systems::Source;
use sortie_systems::sim::ScenarioOf;

use crate::report::Report;
use crate::svg::{Style, Svg};

/// What can go wrong reading a replay for plotting.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error(transparent)]
    Replay(#[from] sortie_engine::replay::ReplayError),
    #[error("embedded scenario: {0}")]
    Scenario(String),
    #[error("--at {tick}: the replay's last recorded tick is {last}")]
    TickOutOfRange { tick: u64, last: u64 },
    #[error("message on {topic} at {log_time} ns is not what sortie writes: {message}")]
    Message { topic: String, log_time: u64, message: String },
}

/// UAV colours: Okabe & Ito's colour-blind-safe palette.
const PALETTE: [&str; 7] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442"];

/// Planner stages, by the stage's index in its planner's list: greys and dashes, so they never
/// read as a UAV's colour.
const STAGE_PALETTE: [(&str, &str); 6] = [
    ("#555555", "none"),
    ("#222222", "10 5"),
    ("#888888", "4 3"),
    ("#444444", "2 4"),
    ("#777777", "12 3 2 3"),
    ("#333333", "6 6"),
];

/// Maps world coordinates into the picture (y up in the world, down in SVG).
struct View {
    min: DVec2,
    max: DVec2,
    scale: f64,
    left: f64,
    top: f64,
}

impl View {
    fn p(&self, w: DVec2) -> (f64, f64) {
        (self.left + (w.x - self.min.x) * self.scale, self.top + (self.max.y - w.y) * self.scale)
    }
    fn pts(&self, ws: &[DVec2]) -> Vec<(f64, f64)> {
        ws.iter().map(|w| self.p(*w)).collect()
    }
}

fn parse<T: for<'de> Deserialize<'de>>(m: &sortie_engine::replay::read::ReadMessage) -> Result<T, PlotError> {
    serde_json::from_slice(&m.data).map_err(|e| PlotError::Message {
        topic: m.topic.clone(),
        log_time: m.log_time,
        message: e.to_string(),
    })
}

/// A `/sortie/state` message (protobuf), or the fleet layout's `/sortie/fleet` (its columns
/// as rows), with every coordinate finite: protobuf carries NaN
/// and infinities where JSON could not, and a hostile file must not reach the drawing.
fn parse_state(m: &sortie_engine::replay::read::ReadMessage) -> Result<UavStates, PlotError> {
    let bad = |message: String| PlotError::Message { topic: m.topic.clone(), log_time: m.log_time, message };
    let st = if m.topic == "/sortie/fleet" {
        let columns = FleetState::decode(m.data.as_slice()).map_err(|e| bad(e.to_string()))?;
        columns.to_rows().ok_or_else(|| bad("its columns differ in length".to_owned()))?
    } else {
        UavStates::decode(m.data.as_slice()).map_err(|e| bad(e.to_string()))?
    };
    if let Some(u) = st.uavs.iter().find(|u| ![u.x, u.y, u.heading].iter().all(|v| v.is_finite())) {
        return Err(bad(format!("UAV {} has a non-finite position or heading", u.id)));
    }
    Ok(st)
}

fn points(line: &LinePrimitive) -> Vec<DVec2> {
    line.points.iter().map(|p| DVec2::new(p.x, p.y)).collect()
}

/// What a replay's messages say, gathered for drawing.
#[derive(Default)]
struct Recorded {
    /// Flown trails by UAV id.
    trails: BTreeMap<u32, Vec<DVec2>>,
    /// (id, position, heading) of every UAV by recorded tick.
    poses: BTreeMap<u64, Vec<(u32, DVec2, f64)>>,
    /// The latest plan by UAV id.
    plans: BTreeMap<u32, Vec<DVec2>>,
    /// Each UAV's latest stages, in its planner's order: (name, points).
    stages: BTreeMap<u32, Vec<(String, Vec<DVec2>)>>,
    /// (tick, UAV id) of every crash.
    crashes: Vec<(u64, u32)>,
    /// Cost-map cells as the planners learned them, the latest shade of each (keyed by the
    /// cell's centre in 1/1000 units, so equal cells meet): (centre, edge, alpha).
    cells: BTreeMap<(i64, i64), (DVec2, f64, f64)>,
    /// Every other scene channel a service or planner records (`/links`, `/beliefs`, …), as
    /// its updates in time order: (log time, deletions, world-frame entities' lines), drawn as
    /// recorded (colours, opacities, widths), so the recorder decides its layer's look and this
    /// file names no planner's channel.
    scenes: BTreeMap<String, Vec<SceneChange>>,
    /// `/plans` the same way, for the animation (the static plot draws the last plan).
    plan_changes: Vec<SceneChange>,
    /// (UAV id, `StatusCode`) of every UAV by recorded tick.
    status: BTreeMap<u64, Vec<(u32, i32)>>,
}

/// One update of a layer channel.
struct SceneChange {
    time_ns: u64,
    /// `None`: delete every entity; `Some(id)`: that one.
    deletions: Vec<Option<String>>,
    entities: Vec<(String, Vec<SceneLine>)>,
}

impl SceneChange {
    /// A recorded update's deletions and its world-frame entities' finite lines.
    fn of(time_ns: u64, scene: SceneUpdate) -> Self {
        let deletions = scene.deletions.iter().map(|d| (d.kind != 1).then(|| d.id.clone())).collect();
        let entities = scene
            .entities
            .into_iter()
            .filter(|e| e.frame_id == sortie_engine::replay::record::WORLD_FRAME)
            .map(|e| {
                let lines = e
                    .lines
                    .iter()
                    .filter(|l| l.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()))
                    .map(|l| {
                        let c = &l.color;
                        let byte = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                        SceneLine {
                            points: points(l),
                            closed: l.kind == sortie_engine::replay::foxglove::LineType::Loop,
                            colour: format!("rgb({},{},{})", byte(c.r), byte(c.g), byte(c.b)),
                            opacity: if c.a.is_finite() { c.a.clamp(0.05, 1.0) } else { 1.0 },
                            width: if l.thickness.is_finite() { l.thickness.clamp(0.5, 4.0) } else { 1.0 },
                        }
                    })
                    .collect();
                (e.id, lines)
            })
            .collect();
        Self { time_ns, deletions, entities }
    }
}

/// One recorded line of a scene channel, in world coordinates.
struct SceneLine {
    points: Vec<DVec2>,
    closed: bool,
    /// `rgb(…)` and the opacity, from the recorded colour.
    colour: String,
    opacity: f64,
    /// Pixels (the recorders' thicknesses are scale-invariant pixels).
    width: f64,
}

/// The scene channels this file draws itself (the engine's own); any other is a layer.
const OWN_SCENES: [&str; 7] = ["/world", "/uavs", "/plans", "/plans/stages", "/maps", "/trails", "/detections"];

impl Recorded {
    fn read(replay: &Replay) -> Result<Self, PlotError> {
        replay.ensure_current_format()?;
        let mut r = Recorded::default();
        for m in &replay.messages {
            match m.topic.as_str() {
                "/sortie/state" | "/sortie/fleet" => r.add_state(parse_state(m)?),
                "/plans" => {
                    let scene: SceneUpdate = parse(m)?;
                    r.plan_changes.push(SceneChange::of(m.log_time, scene.clone()));
                    for e in scene.entities {
                        if let (Some(id), Some(line)) =
                            (e.id.strip_prefix("plan/").and_then(|i| i.parse().ok()), e.lines.first())
                        {
                            r.plans.insert(id, points(line));
                        }
                    }
                }
                "/plans/stages" => r.add_stages(parse(m)?),
                "/maps" => {
                    let scene: SceneUpdate = parse(m)?;
                    for c in scene.entities.iter().flat_map(|e| &e.cubes) {
                        let centre = DVec2::new(c.pose.position.x, c.pose.position.y);
                        let key = ((centre.x * 1e3).round() as i64, (centre.y * 1e3).round() as i64);
                        r.cells.insert(key, (centre, c.size.x, c.color.a));
                    }
                }
                "/sortie/events" => {
                    let ev: SimEvent = parse(m)?;
                    if matches!(ev.kind, EventKind::Crash { .. }) {
                        r.crashes.push((ev.tick, ev.uav_id));
                    }
                }
                topic
                    if !OWN_SCENES.contains(&topic)
                        && replay.channels.get(topic).is_some_and(|s| s == "foxglove.SceneUpdate")
                        && replay.encodings.get(topic).is_some_and(|e| e == "json") =>
                {
                    r.add_scene(topic, m.log_time, parse(m)?)
                }
                _ => {}
            }
        }
        Ok(r)
    }

    fn add_state(&mut self, st: UavStates) {
        self.status.insert(st.tick, st.uavs.iter().map(|u| (u.id, u.status)).collect());
        let row = self.poses.entry(st.tick).or_default();
        for u in st.uavs {
            let p = DVec2::new(u.x, u.y);
            let trail = self.trails.entry(u.id).or_default();
            if trail.last() != Some(&p) {
                trail.push(p);
            }
            row.push((u.id, p, u.heading));
        }
    }

    /// A stage update replaces each named UAV's stages; entity ids are `stage/<uav>/<name>`.
    fn add_stages(&mut self, scene: SceneUpdate) {
        let mut fresh: BTreeMap<u32, Vec<(String, Vec<DVec2>)>> = BTreeMap::new();
        for e in scene.entities {
            let mut parts = e.id.splitn(3, '/').skip(1);
            if let (Some(Ok(id)), Some(name), Some(line)) =
                (parts.next().map(str::parse), parts.next(), e.lines.first())
            {
                fresh.entry(id).or_default().push((name.to_owned(), points(line)));
            }
        }
        self.stages.extend(fresh);
    }

    /// A scene update on a layer channel, kept for [`Recorded::layer_at`].
    fn add_scene(&mut self, topic: &str, time_ns: u64, scene: SceneUpdate) {
        self.scenes.entry(topic.to_owned()).or_default().push(SceneChange::of(time_ns, scene));
    }

    /// A layer's entities as they stood at `time_ns` (every update up to it applied).
    fn layer_at(changes: &[SceneChange], time_ns: u64) -> BTreeMap<&str, &[SceneLine]> {
        let mut state: BTreeMap<&str, &[SceneLine]> = BTreeMap::new();
        for change in changes.iter().take_while(|c| c.time_ns <= time_ns) {
            for d in &change.deletions {
                match d {
                    None => state.clear(),
                    Some(id) => {
                        state.remove(id.as_str());
                    }
                }
            }
            for (id, lines) in &change.entities {
                state.insert(id, lines);
            }
        }
        state
    }

    /// Stage names in the order planners list them (first appearance), for styles and legend.
    fn stage_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for (name, _) in self.stages.values().flatten() {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
        names
    }
}

fn stage_style(index: usize) -> Style<'static> {
    let (colour, dash) = STAGE_PALETTE[index % STAGE_PALETTE.len()];
    let style = Style::stroke(colour, 1.2).opacity(0.8);
    if dash == "none" { style } else { style.dashed(dash) }
}

/// Where a world plot puts the world: the view and the picture's sizes.
struct Frame {
    v: View,
    plot_w: f64,
    plot_h: f64,
    width: f64,
    height: f64,
    margin: f64,
    axis: f64,
}

impl Frame {
    fn of(s: &ScenarioOf) -> Self {
        let (wmin, wmax) = (DVec2::new(s.world.min.0, s.world.min.1), DVec2::new(s.world.max.0, s.world.max.1));
        let (margin, title, axis) = (40.0, 30.0, 30.0);
        let scale = 1000.0 / (wmax.x - wmin.x).max(wmax.y - wmin.y);
        let (plot_w, plot_h) = ((wmax.x - wmin.x) * scale, (wmax.y - wmin.y) * scale);
        let (width, height) = (plot_w + 2.0 * margin + axis, plot_h + 2.0 * margin + title + axis + 40.0);
        let v = View { min: wmin, max: wmax, scale, left: margin + axis, top: margin + title };
        Self { v, plot_w, plot_h, width, height, margin, axis }
    }
}

mod animation;
mod report;
mod world;

pub use animation::animate_replay;
pub use report::plot_report;
pub use world::plot_replay;

/// A tick label with as many decimals as the axis span needs (scientific below 0.01).
fn axis_label(v: f64, span: f64) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if span < 0.01 {
        return format!("{v:.2e}");
    }
    // Enough decimals that the span shows three significant digits.
    let (mut digits, mut scaled) = (0usize, span);
    while scaled < 100.0 && digits < 6 {
        scaled *= 10.0;
        digits += 1;
    }
    format!("{v:.digits$}")
}

/// Ticks at round values (1, 2 or 5 × 10^k) covering [lo, hi], about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
    let raw = span / n.max(1) as f64;
    let mag = libm::pow(10.0, libm::floor(libm::log10(raw)));
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw * 0.7).unwrap_or(10.0 * mag);
    let first = libm::ceil(lo / step) * step;
    (0..).map(|k| first + step * f64::from(k)).take_while(|v| *v <= hi + step * 1e-9).take(50).collect()
}

#[cfg(test)]
mod tests {
    use super::axis_label;

    /// Tick labels keep three significant digits of the axis span (they printed 0.0001 for
    /// every tick of a 0.0002-wide axis).
    #[test]
    fn tick_labels_resolve_the_axis() {
        assert_eq!(axis_label(0.0, 1.0), "0");
        assert_eq!(axis_label(250.0, 500.0), "250");
        assert_eq!(axis_label(5.0, 10.0), "5.0");
        assert_eq!(axis_label(0.25, 1.0), "0.25");
        let (a, b) = (axis_label(4.37e-5, 1.75e-4), axis_label(8.75e-5, 1.75e-4));
        assert_ne!(a, b);
        assert_eq!(a, "4.37e-5");
    }
}
