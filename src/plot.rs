//! Figures: `sortie plot` (one replay's world, trails, plans, sensor footprints, crashes) and
//! `sortie report --plots` (per-metric bars across variants).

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

/// `sortie plot --animate`: one self-contained HTML file (no network, no Foxglove) with the
/// replay's world plot under a time slider: each UAV's position and its trail up to the
/// chosen recorded tick, with play / pause. The data are the replay's own poses.
pub fn animate_replay(replay: &Replay) -> Result<String, PlotError> {
    let background = plot_replay(replay, None)?;
    let src =
        Source::from_text("scenario.ron", replay.scenario_text()?).map_err(|e| PlotError::Scenario(e.report()))?;
    let s = &src.scenario;
    let rec = Recorded::read(replay)?;
    let frame = Frame::of(s);
    let ticks: Vec<u64> = rec.poses.keys().copied().collect();
    let dt_ns = replay.dt_ns()?;
    let dt_s = dt_ns as f64 * 1e-9;
    let px = |p: DVec2| {
        let (x, y) = frame.v.p(p);
        [(x * 10.0).round() / 10.0, (y * 10.0).round() / 10.0]
    };
    let mut uavs = Vec::new();
    for (i, u) in s.uavs.iter().enumerate() {
        let mut last = None;
        let mut status = 0;
        let (mut pts, mut states) = (Vec::new(), Vec::new());
        for t in &ticks {
            if let Some((_, p, _)) = rec.poses[t].iter().find(|(id, ..)| *id == u.id) {
                last = Some(px(*p));
            }
            if let Some((_, code)) = rec.status.get(t).and_then(|row| row.iter().find(|(id, _)| *id == u.id)) {
                status = *code;
            }
            pts.push(last.unwrap_or([f64::NAN, f64::NAN]));
            states.push(status);
        }
        uavs.push(serde_json::json!({ "id": u.id, "color": PALETTE[i % PALETTE.len()], "pts": pts, "status": states }));
    }
    // Every layer over time (plans, radio links, believed obstacles, …): each change at the
    // index of the first recorded tick at or after it, its entities as pixel polylines.
    let index_of = |time_ns: u64| ticks.partition_point(|&t| t * dt_ns < time_ns);
    let layers: Vec<serde_json::Value> = rec
        .scenes
        .iter()
        .chain(std::iter::once((&"/plans".to_owned(), &rec.plan_changes)))
        .map(|(topic, changes)| {
            let changes: Vec<serde_json::Value> = changes
                .iter()
                .map(|c| {
                    let entities: Vec<serde_json::Value> = c
                        .entities
                        .iter()
                        .map(|(id, lines)| {
                            let lines: Vec<serde_json::Value> = lines
                                .iter()
                                .map(|l| {
                                    let mut pts: Vec<[f64; 2]> = l.points.iter().map(|p| px(*p)).collect();
                                    if l.closed && pts.len() > 2 {
                                        pts.push(pts[0]);
                                    }
                                    serde_json::json!({ "pts": pts, "colour": l.colour, "opacity": l.opacity, "width": l.width })
                                })
                                .collect();
                            serde_json::json!([id, lines])
                        })
                        .collect();
                    serde_json::json!({ "k": index_of(c.time_ns), "clear": c.deletions.iter().any(Option::is_none),
                                        "deleted": c.deletions.iter().flatten().collect::<Vec<_>>(), "entities": entities })
                })
                .collect();
            serde_json::json!({ "topic": topic, "changes": changes })
        })
        .collect();
    let data = serde_json::json!({ "ticks": ticks, "dt_s": dt_s, "uavs": uavs, "layers": layers });
    let (w, h) = (frame.width, frame.height);
    Ok(format!(
        r##"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{name} — sortie replay</title>
<style>body{{font-family:sans-serif;margin:12px}} #stage{{position:relative;width:{w}px;height:{h}px}}
#stage > svg{{position:absolute;left:0;top:0}} #base{{opacity:0.35}} #controls{{margin:8px 0}}</style></head>
<body><div id="controls"><button id="play">▶ play</button>
<select id="speed"><option value="0.25">¼×</option><option value="1" selected>1×</option><option value="4">4×</option><option value="16">16×</option></select>
<input id="tick" type="range" min="0" max="{max}" value="0" style="width:600px"> <span id="label"></span>
<span style="color:#666;font-size:12px">(open at a time with #t=SECONDS)</span></div>
<div id="stage"><div id="base">{background}</div>
<svg id="live" width="{w}" height="{h}" viewBox="0 0 {w} {h}" xmlns="http://www.w3.org/2000/svg"></svg></div>
<script>
const data = {data};
const ns = "http://www.w3.org/2000/svg", live = document.getElementById("live");
const layerGroups = data.layers.map(layer => {{
  const g = document.createElementNS(ns, "g"); g.setAttribute("class", "layer"); g.dataset.topic = layer.topic;
  live.appendChild(g); return {{layer, g}};
}});
const parts = data.uavs.map(u => {{
  const trail = document.createElementNS(ns, "polyline");
  trail.setAttribute("fill", "none"); trail.setAttribute("stroke", u.color); trail.setAttribute("stroke-width", "2.5");
  const dot = document.createElementNS(ns, "circle");
  dot.setAttribute("r", "5"); dot.setAttribute("fill", u.color); dot.setAttribute("stroke", "#000");
  const cross = document.createElementNS(ns, "text");
  cross.textContent = "✕"; cross.setAttribute("fill", "#c0392b"); cross.setAttribute("font-size", "18");
  cross.setAttribute("text-anchor", "middle"); cross.setAttribute("class", "crashed"); cross.dataset.uav = u.id;
  live.appendChild(trail); live.appendChild(dot); live.appendChild(cross); return {{u, trail, dot, cross}};
}});
// A layer's entities as they stand at recorded tick index k: applied forward from the last
// call while playing (each change once), from the start only when the slider goes back.
function layerAt(layer, k) {{
  if (!layer.cache || layer.cache.k > k) layer.cache = {{k: -1, next: 0, state: new Map()}};
  const c = layer.cache;
  while (c.next < layer.changes.length && layer.changes[c.next].k <= k) {{
    const change = layer.changes[c.next++];
    if (change.clear) c.state.clear();
    for (const id of change.deleted) c.state.delete(id);
    for (const [id, lines] of change.entities) c.state.set(id, lines);
  }}
  c.k = k;
  return c.state;
}}
const slider = document.getElementById("tick"), label = document.getElementById("label");
function show(k) {{
  for (const {{layer, g}} of layerGroups) {{
    g.replaceChildren();
    for (const lines of layerAt(layer, k).values()) for (const l of lines) {{
      const e = document.createElementNS(ns, "polyline");
      e.setAttribute("points", l.pts.map(q => q.join(",")).join(" ")); e.setAttribute("fill", "none");
      e.setAttribute("stroke", l.colour); e.setAttribute("stroke-width", l.width); e.setAttribute("opacity", l.opacity);
      if (layer.topic !== "/plans") e.setAttribute("stroke-dasharray", "5 3");
      g.appendChild(e);
    }}
  }}
  for (const p of parts) {{
    const pts = p.u.pts.slice(0, k + 1).filter(q => q[0] === q[0]);
    p.trail.setAttribute("points", pts.map(q => q.join(",")).join(" "));
    const q = pts[pts.length - 1], status = p.u.status[k];
    // 0 flying: a filled dot; 1 arrived: a hollow one; 2 crashed: a red cross, no dot.
    p.dot.setAttribute("visibility", q && status !== 2 ? "visible" : "hidden");
    p.dot.setAttribute("fill", status === 1 ? "none" : p.u.color);
    p.cross.setAttribute("visibility", q && status === 2 ? "visible" : "hidden");
    if (q) {{ p.dot.setAttribute("cx", q[0]); p.dot.setAttribute("cy", q[1]); p.cross.setAttribute("x", q[0]); p.cross.setAttribute("y", q[1] + 6); }}
  }}
  const t = data.ticks[k] * data.dt_s;
  label.textContent = "tick " + data.ticks[k] + "  (t = " + t.toFixed(1) + " s)";
  history.replaceState(null, "", "#t=" + t.toFixed(1));
}}
slider.oninput = () => show(+slider.value);
let timer = null;
const speed = document.getElementById("speed");
function play() {{
  if (timer) clearInterval(timer);
  const step = Math.max(1, Math.round(+speed.value * 0.04 / data.dt_s));
  timer = setInterval(() => {{
    const k = Math.min(+slider.value + step, data.ticks.length - 1); slider.value = k; show(k);
    if (k === data.ticks.length - 1) {{ clearInterval(timer); timer = null; }}
  }}, 40);
}}
document.getElementById("play").onclick = () => {{ if (timer) {{ clearInterval(timer); timer = null; }} else play(); }};
speed.onchange = () => {{ if (timer) play(); }};
// #t=SECONDS opens the page at the last recorded tick at or before that time.
const wanted = parseFloat((location.hash.match(/t=([0-9.]+)/) || [])[1]);
let start = 0;
if (wanted === wanted) while (start + 1 < data.ticks.length && data.ticks[start + 1] * data.dt_s <= wanted + 1e-9) start++;
slider.value = start; show(start);
</script></body></html>
"##,
        name = s.name,
        max = ticks.len().saturating_sub(1),
    ))
}

/// Draws a replay. `at_ticks`: where to draw sensor footprints (default: first, middle, last).
pub fn plot_replay(replay: &Replay, at_ticks: Option<&[u64]>) -> Result<String, PlotError> {
    let src =
        Source::from_text("scenario.ron", replay.scenario_text()?).map_err(|e| PlotError::Scenario(e.report()))?;
    let seed = replay.seed()?;
    let s = &src.scenario;
    let obstacles = resolve_obstacles(s, seed).map_err(|e| PlotError::Scenario(e.to_string()))?;
    let rec = Recorded::read(replay)?;

    let (wmin, wmax) = (DVec2::new(s.world.min.0, s.world.min.1), DVec2::new(s.world.max.0, s.world.max.1));
    let Frame { v, plot_w, plot_h, width, height, margin, axis, .. } = Frame::of(s);
    let mut svg = Svg::new(width, height);
    svg.text((margin, 30.0), 16.0, "start", "#222", &format!("{} — seed {}", s.name, seed));
    svg.polygon(
        &v.pts(&[wmin, DVec2::new(wmax.x, wmin.y), wmax, DVec2::new(wmin.x, wmax.y)]),
        Style::stroke("#444", 1.5),
    );
    let color = |id: u32| {
        let i = s.uavs.iter().position(|u| u.id == id).unwrap_or(0);
        PALETTE[i % PALETTE.len()]
    };
    let last = rec.poses.keys().next_back().copied().unwrap_or(0);
    let ticks: Vec<u64> = match at_ticks {
        Some(t) => {
            if let Some(&tick) = t.iter().find(|&&tick| tick > last) {
                return Err(PlotError::TickOutOfRange { tick, last });
            }
            t.to_vec()
        }
        None => vec![0, last / 2, last],
    };
    // Everything in the world is clipped to its bounds (sensor footprints reach past them).
    svg.begin_clip("world", v.left, v.top, plot_w, plot_h);
    draw_obstacles(&mut svg, &v, &obstacles);
    draw_cost_map(&mut svg, &v, &rec);
    draw_footprints(&mut svg, &v, s, &rec, &ticks, &color);
    let dt_ns = replay.dt_ns()?;
    let times_ns: Vec<u64> = ticks.iter().map(|t| t * dt_ns).collect();
    draw_scene_layers(&mut svg, &v, &rec, &times_ns);
    draw_flights(&mut svg, &v, s, &rec, &color);
    svg.end_group();
    draw_axes(&mut svg, &v, (plot_w, plot_h), &s.world.length_unit);
    let last_row = draw_legend(&mut svg, (margin, width), v.top + plot_h + axis, s, &rec, &ticks, &color);
    // A legend of many UAVs takes more rows than the frame planned: the picture grows to hold it.
    svg.fit_height(last_row + margin + 16.0);
    Ok(svg.finish())
}

/// World coordinates on both axes at round values, their unit, and a scale bar of a round
/// length in the lower right corner.
fn draw_axes(svg: &mut Svg, v: &View, (plot_w, plot_h): (f64, f64), unit: &str) {
    // A world past 10 km in metres is labelled in km (`100`, not `100000`).
    let (factor, unit) =
        if unit == "m" && (v.max.x - v.min.x).max(v.max.y - v.min.y) > 10_000.0 { (1000.0, "km") } else { (1.0, unit) };
    let bottom = v.top + plot_h;
    let xs = nice_ticks(v.min.x, v.max.x, 8);
    let ys = nice_ticks(v.min.y, v.max.y, 8);
    let xspan = xs.last().copied().unwrap_or(v.max.x) - xs.first().copied().unwrap_or(v.min.x);
    let yspan = ys.last().copied().unwrap_or(v.max.y) - ys.first().copied().unwrap_or(v.min.y);
    for &x in &xs {
        let (px, _) = v.p(DVec2::new(x, v.min.y));
        svg.line((px, bottom), (px, bottom + 5.0), Style::stroke("#444", 1.0));
        svg.text((px, bottom + 17.0), 10.0, "middle", "#444", &axis_label(x / factor, xspan / factor));
    }
    for &y in &ys {
        let (_, py) = v.p(DVec2::new(v.min.x, y));
        svg.line((v.left - 5.0, py), (v.left, py), Style::stroke("#444", 1.0));
        svg.text((v.left - 7.0, py + 4.0), 10.0, "end", "#444", &axis_label(y / factor, yspan / factor));
    }
    svg.text((v.left + plot_w / 2.0, bottom + 30.0), 11.0, "middle", "#333", &format!("x ({unit})"));
    svg.text_rotated((v.left - 42.0, v.top + plot_h / 2.0), 11.0, -90.0, &format!("y ({unit})"));
    // A scale bar about a fifth of the width, of a round length.
    let width = v.max.x - v.min.x;
    let bar = nice_ticks(0.0, width / 5.0, 1).get(1).copied().unwrap_or(width / 5.0).min(width / 2.0);
    let (x1, y1) = (v.left + plot_w - 20.0, bottom - 18.0);
    let x0 = x1 - bar * v.scale;
    svg.rect(x0 - 6.0, y1 - 18.0, bar * v.scale + 12.0, 26.0, Style::fill("#ffffff").opacity(0.8));
    svg.line((x0, y1), (x1, y1), Style::stroke("#111", 3.0));
    for x in [x0, x1] {
        svg.line((x, y1 - 5.0), (x, y1 + 5.0), Style::stroke("#111", 1.5));
    }
    svg.text(((x0 + x1) / 2.0, y1 - 7.0), 10.0, "middle", "#111", &{
        let bar = bar / factor;
        format!("{} {unit}", if bar.fract() == 0.0 { format!("{bar:.0}") } else { axis_label(bar, bar) })
    });
}

/// Each layer channel as it stood at each of `times_ns` (the ticks the sensor footprints are
/// drawn at), dashed (solid lines are the flights and plans), in the recorded colours: `/links`
/// the radio's live links then, `/beliefs` each UAV's believed obstacles, and whatever else a
/// planner records. Earlier states are fainter.
fn draw_scene_layers(svg: &mut Svg, v: &View, rec: &Recorded, times_ns: &[u64]) {
    for (topic, changes) in &rec.scenes {
        svg.begin_group(&format!("layer {topic}"));
        for (k, &t) in times_ns.iter().enumerate() {
            let fade = (k + 1) as f64 / times_ns.len() as f64;
            for line in Recorded::layer_at(changes, t).values().flat_map(|lines| lines.iter()) {
                let mut pts = v.pts(&line.points);
                if line.closed && pts.len() > 2 {
                    pts.push(pts[0]);
                }
                svg.polyline(&pts, Style::stroke(&line.colour, line.width).opacity(line.opacity * fade).dashed("5 3"));
            }
        }
        svg.end_group();
    }
}

fn draw_obstacles(svg: &mut Svg, v: &View, obstacles: &[ObstacleShape]) {
    for o in obstacles {
        match o {
            ObstacleShape::Circle { center, radius } => {
                svg.circle(v.p(*center), radius * v.scale, Style::stroke("#555", 1.0).with_fill("#bbbbc4"));
            }
            _ => svg.polygon(&v.pts(&o.outline(4)), Style::stroke("#555", 1.0).with_fill("#bbbbc4")),
        }
    }
}

/// What the planners learned, over the true obstacles.
fn draw_cost_map(svg: &mut Svg, v: &View, rec: &Recorded) {
    for (centre, size, alpha) in rec.cells.values() {
        let h = DVec2::splat(size / 2.0);
        let corners = [*centre - h, *centre + DVec2::new(h.x, -h.y), *centre + h, *centre + DVec2::new(-h.x, h.y)];
        svg.polygon(&v.pts(&corners), Style::fill("#d9822b").opacity(alpha * 0.6));
    }
}

/// Sensor footprints at the chosen ticks.
fn draw_footprints(
    svg: &mut Svg,
    v: &View,
    s: &ScenarioOf,
    rec: &Recorded,
    ticks: &[u64],
    color: &dyn Fn(u32) -> &'static str,
) {
    for t in ticks {
        let Some((_, row)) = rec.poses.range(..=*t).next_back() else { continue };
        for (id, p, heading) in row {
            let Some(spec) = s.uavs.iter().find(|u| u.id == *id) else { continue };
            for sensor in &spec.sensors {
                let style = Style::stroke(color(*id), 0.8).with_fill(color(*id)).opacity(0.15);
                match *sensor {
                    SensorSpec::RangeDisc { range } => svg.circle(v.p(*p), range * v.scale, style),
                    SensorSpec::Radar { range, fov, .. } | SensorSpec::RayFan { range, fov, .. } => {
                        let mut w = vec![*p];
                        w.extend((0..=24).map(|i| *p + beam_direction(*heading, beam_azimuth(i, 25, fov)) * range));
                        svg.polygon(&v.pts(&w), style);
                    }
                }
            }
        }
    }
}

/// Every planner stage (under the flown path), plans, starts and goals, trails, crashes.
fn draw_flights(svg: &mut Svg, v: &View, s: &ScenarioOf, rec: &Recorded, color: &dyn Fn(u32) -> &'static str) {
    let names = rec.stage_names();
    for (name, pts) in rec.stages.values().flatten() {
        let index = names.iter().position(|n| n == name).unwrap_or(0);
        svg.polyline(&v.pts(pts), stage_style(index));
    }
    for (id, plan) in &rec.plans {
        svg.polyline(&v.pts(plan), Style::stroke(color(*id), 1.2).dashed("6 4").opacity(0.8));
    }
    for u in &s.uavs {
        let goal = DVec2::new(u.goal.x, u.goal.y);
        svg.circle(v.p(goal), (u.goal_tolerance * v.scale).max(3.0), Style::stroke(color(u.id), 1.5));
        svg.circle(v.p(DVec2::new(u.start.x, u.start.y)), 3.5, Style::fill(color(u.id)));
    }
    for (id, trail) in &rec.trails {
        svg.polyline(&v.pts(trail), Style::stroke(color(*id), 2.0));
    }
    for (tick, id) in &rec.crashes {
        let Some((_, row)) = rec.poses.range(..=*tick + 1).next_back() else { continue };
        if let Some((_, p, _)) = row.iter().find(|(i, ..)| i == id) {
            let (x, y) = v.p(*p);
            let st = Style::stroke("#d00", 2.5);
            svg.line((x - 7.0, y - 7.0), (x + 7.0, y + 7.0), st);
            svg.line((x - 7.0, y + 7.0), (x + 7.0, y - 7.0), st);
        }
    }
}

/// UAVs a legend names one by one; a larger fleet gets one entry (its colours repeat every
/// `PALETTE.len()` UAVs, and a legend of thousands of rows would outgrow the picture).
const LEGEND_UAVS: usize = 100;

/// Below the plot, in as many rows as it takes: each UAV's colour (or, past [`LEGEND_UAVS`],
/// one entry for the fleet), then only the marks this figure draws (trail, plan, each
/// recorded stage by name, cost map, sensor footprints, crash). Returns the baseline of the
/// last row.
fn draw_legend(
    svg: &mut Svg,
    (left, width): (f64, f64),
    top: f64,
    s: &ScenarioOf,
    rec: &Recorded,
    ticks: &[u64],
    color: &dyn Fn(u32) -> &'static str,
) -> f64 {
    let (mut x, mut y) = (left, top + 24.0);
    let mut entry = |svg: &mut Svg, style: Option<Style>, text: &str| {
        let w = 34.0 + 6.2 * text.chars().count() as f64;
        if x + w > width - left {
            (x, y) = (left, y + 18.0);
        }
        if let Some(style) = style {
            svg.line((x, y - 4.0), (x + 22.0, y - 4.0), style);
        }
        svg.text((x + if style.is_some() { 26.0 } else { 0.0 }, y), 11.0, "start", "#333", text);
        x += w + 12.0;
    };
    if s.uavs.len() <= LEGEND_UAVS {
        for u in &s.uavs {
            entry(svg, Some(Style::stroke(color(u.id), 2.5)), &format!("UAV {}", u.id));
        }
    } else {
        let ids = s.uavs.iter().map(|u| u.id);
        let (first, last) = (ids.clone().min().unwrap_or(0), ids.max().unwrap_or(0));
        let fleet = format!("{} UAVs, ids {first}–{last} (colours repeat every {})", s.uavs.len(), PALETTE.len());
        entry(svg, Some(Style::stroke(PALETTE[0], 2.5)), &fleet);
    }
    if !rec.trails.is_empty() {
        entry(svg, Some(Style::stroke("#333", 2.0)), "trail (flown)");
    }
    if !rec.plans.is_empty() {
        entry(svg, Some(Style::stroke("#333", 1.2).dashed("6 4")), "plan (last)");
    }
    for (index, name) in rec.stage_names().iter().enumerate() {
        entry(svg, Some(stage_style(index)), &format!("stage: {name}"));
    }
    if !rec.cells.is_empty() {
        entry(svg, Some(Style::stroke("#d9822b", 6.0).opacity(0.5)), "cost map (as learned)");
    }
    if s.uavs.iter().any(|u| !u.sensors.is_empty()) {
        let at = ticks.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
        entry(svg, Some(Style::stroke("#888", 6.0).opacity(0.3)), &format!("sensors at ticks {at}"));
    }
    for topic in rec.scenes.iter().filter(|(_, c)| c.iter().any(|c| !c.entities.is_empty())).map(|(t, _)| t) {
        entry(svg, Some(Style::stroke("#555", 1.5).dashed("5 3")), &format!("{topic} at the same ticks"));
    }
    if !rec.crashes.is_empty() {
        entry(svg, None, "✕ crash");
    }
    y
}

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

/// Okabe & Ito's colour-blind-safe palette (black left out: it is the ink).
const OKABE_ITO: [&str; 7] = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442"];

/// Ticks at round values (1, 2 or 5 × 10^k) covering [lo, hi], about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
    let raw = span / n.max(1) as f64;
    let mag = libm::pow(10.0, libm::floor(libm::log10(raw)));
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw * 0.7).unwrap_or(10.0 * mag);
    let first = libm::ceil(lo / step) * step;
    (0..).map(|k| first + step * f64::from(k)).take_while(|v| *v <= hi + step * 1e-9).take(50).collect()
}

/// One box plot per metric: per (scenario, variant) group a box from the first to the third
/// quartile with the median, whiskers to min and max, every run as a point, the paper's value
/// as a diamond. Groups in the report's order (variant values as numbers where they are), the
/// colour by the last variant axis's value, the y axis fitted to the data (not forced to 0)
/// with round ticks and the metric's name and unit.
pub fn plot_report(report: &Report) -> Vec<(String, String)> {
    let mut metrics: Vec<&str> = report.rows.iter().map(|r| r.metric.as_str()).collect();
    let mut seen = std::collections::BTreeSet::new();
    metrics.retain(|m| seen.insert(*m));
    let mut out = Vec::new();
    for metric in metrics {
        let rows: Vec<_> = report.rows.iter().filter(|r| r.metric == metric && r.stats.is_some()).collect();
        if !rows.is_empty() {
            out.push((format!("{}.svg", metric.replace(['.', '/'], "_")), box_plot(report, metric, &rows)));
        }
    }
    out.extend(plot_curves(report));
    out
}

fn box_plot(report: &Report, metric: &str, rows: &[&crate::report::Row]) -> String {
    let one_scenario = rows.iter().all(|r| r.scenario == rows[0].scenario);
    let label = |r: &crate::report::Row| {
        if one_scenario { r.variant.clone() } else { format!("{} [{}]", r.scenario, r.variant) }
    };
    let samples = |r: &crate::report::Row| {
        report.samples.get(&(r.scenario.clone(), r.variant.clone(), metric.to_owned())).cloned().unwrap_or_default()
    };
    // Colour by the last axis's value, so a method keeps its colour across obstacle counts.
    let last_value = |r: &crate::report::Row| r.variant.rsplit(',').next().unwrap_or("").to_owned();
    let mut keys: Vec<String> = Vec::new();
    for r in rows {
        let k = last_value(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let colour = |r: &crate::report::Row| {
        OKABE_ITO[keys.iter().position(|k| *k == last_value(r)).unwrap_or(0) % OKABE_ITO.len()]
    };
    let values: Vec<f64> = rows.iter().flat_map(|r| samples(r)).chain(rows.iter().filter_map(|r| r.paper)).collect();
    let (mut lo, mut hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let pad = if hi > lo { (hi - lo) * 0.08 } else { lo.abs().max(1.0) * 0.1 };
    (lo, hi) = (lo - pad, hi + pad);
    let ticks = nice_ticks(lo, hi, 6);
    let tick_label = |r: &crate::report::Row| {
        let n = r.stats.as_ref().map_or(0, |s| s.n);
        let failed = if r.failed > 0 { format!(", {} failed", r.failed) } else { String::new() };
        let success =
            if r.success_rate < 1.0 { format!(", success {:.0} %", r.success_rate * 100.0) } else { String::new() };
        format!("{}  (n={n}{failed}{success})", label(r))
    };
    let label_px = rows.iter().map(|r| tick_label(r).chars().count()).max().unwrap_or(0) as f64 * 6.0;
    let (sin, cos) = (0.574, 0.819);
    let (left, top, slot) = (90.0, 64.0, 70.0);
    // The colour legend (one entry per value of the last axis) gets its own rows below the labels.
    let coloured = keys.len() > 1;
    let legend_rows = if coloured { keys.len().div_ceil(4) } else { 0 };
    let bottom = 40.0 + label_px * sin + 18.0 * legend_rows as f64;
    let (human, unit) = crate::results::metric_label(metric);
    let title = if one_scenario { format!("{} — {}", rows[0].scenario, human) } else { human.clone() };
    let has_paper = rows.iter().any(|r| r.paper.is_some());
    let subtitle = format!(
        "{} · box: quartiles and median, whiskers: min–max, ○: runs{}",
        report.experiment,
        if has_paper { ", ◆: paper" } else { "" }
    );
    // Wide enough for the title, the subtitle, every slot, the last rotated label and the legend.
    let w = (left + 30.0 + slot * rows.len() as f64 + (label_px * cos - slot * 0.5).max(0.0))
        .max(title.chars().count() as f64 * 9.0 + 60.0)
        .max(subtitle.chars().count() as f64 * 6.0 + 40.0)
        .max(if coloured { left + 4.0 * 150.0 } else { 0.0 });
    let h = 320.0 + top + bottom;
    let y = |v: f64| top + (h - top - bottom) * (1.0 - (v - lo) / (hi - lo));
    let mut svg = Svg::new(w, h);
    svg.text((w / 2.0, 24.0), 15.0, "middle", "#222", &title);
    svg.text((w / 2.0, 42.0), 10.0, "middle", "#555", &subtitle);
    if coloured {
        let axis = rows[0].variant.rsplit(',').next().and_then(|v| v.split_once('=')).map_or("", |(a, _)| a).to_owned();
        for (k, key) in keys.iter().enumerate() {
            let (col, row) = ((k % 4) as f64, (k / 4) as f64);
            let (x, ly) = (left + col * 150.0, h - 18.0 * (legend_rows as f64 - row) + 4.0);
            svg.rect(
                x,
                ly - 9.0,
                12.0,
                10.0,
                Style::stroke("#333", 0.8).with_fill(OKABE_ITO[k % OKABE_ITO.len()]).opacity(0.55),
            );
            let text = if axis.is_empty() {
                key.clone()
            } else {
                format!("{axis}={}", key.split_once('=').map_or(key.as_str(), |(_, v)| v))
            };
            svg.text((x + 16.0, ly), 10.0, "start", "#333", &text);
        }
    }
    svg.line((left, top), (left, h - bottom), Style::stroke("#333", 1.0));
    svg.line((left, h - bottom), (w - 20.0, h - bottom), Style::stroke("#333", 1.0));
    let span = ticks.last().copied().unwrap_or(hi) - ticks.first().copied().unwrap_or(lo);
    for &t in &ticks {
        svg.line((left - 4.0, y(t)), (w - 20.0, y(t)), Style::stroke("#e3e3e3", 0.8));
        svg.line((left - 4.0, y(t)), (left, y(t)), Style::stroke("#333", 1.0));
        svg.text((left - 6.0, y(t) + 4.0), 10.0, "end", "#333", &axis_label(t, span));
    }
    let axis_title = if unit.is_empty() { human.clone() } else { format!("{human} ({unit})") };
    svg.text_rotated((20.0, (top + h - bottom) / 2.0), 12.0, -90.0, &axis_title);
    for (i, r) in rows.iter().enumerate() {
        let st = r.stats.as_ref().expect("filtered on stats");
        let cx = left + slot * (i as f64 + 0.5);
        let c = colour(r);
        svg.line((cx, y(st.min)), (cx, y(st.q1)), Style::stroke("#333", 1.0));
        svg.line((cx, y(st.q3)), (cx, y(st.max)), Style::stroke("#333", 1.0));
        for v in [st.min, st.max] {
            svg.line((cx - 8.0, y(v)), (cx + 8.0, y(v)), Style::stroke("#333", 1.0));
        }
        svg.rect(
            cx - 18.0,
            y(st.q3),
            36.0,
            (y(st.q1) - y(st.q3)).max(1.0),
            Style::stroke("#333", 1.0).with_fill(c).opacity(0.55),
        );
        svg.line((cx - 18.0, y(st.median)), (cx + 18.0, y(st.median)), Style::stroke("#111", 2.0));
        for (k, v) in samples(r).iter().enumerate() {
            // A fixed spread by run index, so the points do not hide each other.
            let dx = (k % 7) as f64 * 3.0 - 9.0;
            svg.circle((cx + dx, y(*v)), 2.2, Style::stroke("#222", 0.7).with_fill("#ffffff"));
        }
        if let Some(p) = r.paper {
            let py = y(p);
            svg.polygon(
                &[(cx + 24.0, py - 6.0), (cx + 30.0, py), (cx + 24.0, py + 6.0), (cx + 18.0, py)],
                Style::stroke("#000", 1.0).with_fill("#000000"),
            );
        }
        if r.failed > 0 || r.success_rate < 1.0 {
            // Runs that failed, faulted or did not succeed (a crash, no arrival): said at the slot.
            svg.text((cx, h - bottom - 6.0), 11.0, "middle", "#c0392b", "✕");
        }
        svg.text_rotated_at((cx - 4.0, h - bottom + 14.0), 10.0, 35.0, "start", &tick_label(r));
    }
    svg.finish()
}

/// One chart per reported curve name: for each (scenario, variant), the median of the best
/// value so far over *all* its runs, with the interquartile band. A run still infeasible at an
/// iteration counts as worse than every feasible one (so the median is undefined until half
/// the runs are feasible, and the curve never rises as runs join); the share still infeasible
/// is printed in the legend at the first iteration where every run is feasible.
fn plot_curves(report: &Report) -> Vec<(String, String)> {
    let mut names: Vec<&str> = report.curves.keys().map(|(n, _, _)| n.as_str()).collect();
    names.dedup();
    let mut out = Vec::new();
    for name in names {
        let mut groups: Vec<(&(String, String, String), &Vec<Vec<Option<f64>>>)> =
            report.curves.iter().filter(|((n, _, _), _)| n == name).collect();
        // In the report's group order (variant values as numbers where they are).
        let rank =
            |s: &str, v: &str| report.rows.iter().position(|r| r.scenario == s && r.variant == v).unwrap_or(usize::MAX);
        groups.sort_by_key(|((_, s, v), _)| rank(s, v));
        let one_scenario = groups.iter().map(|((_, s, _), _)| s).collect::<std::collections::BTreeSet<_>>().len() == 1;
        let bands: Vec<(String, Vec<Quartiles>, usize)> = groups
            .iter()
            .map(|((_, s, v), runs)| {
                let label = if one_scenario { v.clone() } else { format!("{s} [{v}]") };
                let (band, all_feasible) = quartile_band(runs);
                (label, band, all_feasible)
            })
            .collect();
        let values = || {
            bands.iter().flat_map(|(_, b, _)| {
                b.iter().flat_map(|q| [q.median, q.iqr.map(|r| r.0), q.iqr.map(|r| r.1)]).flatten()
            })
        };
        let (lo, hi) = values().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            continue;
        }
        let pad = if hi > lo { (hi - lo) * 0.05 } else { lo.abs().max(1.0) * 0.05 };
        let (lo, hi) = (lo - pad, hi + pad);
        let longest = bands.iter().map(|(l, ..)| l.chars().count()).max().unwrap_or(0) as f64;
        let right = (longest + 26.0) * 6.0 + 50.0;
        let (w, h, left, top, bottom) = (620.0 + right, 470.0, 90.0, 50.0, 56.0);
        let len = bands.iter().map(|(_, b, _)| b.len()).max().unwrap_or(1).max(2);
        let px = |i: f64| left + (w - left - right) * i / (len - 1) as f64;
        let py = |v: f64| top + (h - top - bottom) * (1.0 - (v - lo) / (hi - lo));
        let mut svg = Svg::new(w, h);
        let (human, unit) = crate::results::metric_label(name);
        svg.text((w / 2.0, 24.0), 15.0, "middle", "#222", &format!("{} — {human}", report.experiment));
        svg.text(
            (w / 2.0, 40.0),
            10.0,
            "middle",
            "#555",
            "median of the best so far over all runs, band: interquartile range",
        );
        svg.line((left, top), (left, h - bottom), Style::stroke("#333", 1.0));
        svg.line((left, h - bottom), (w - right, h - bottom), Style::stroke("#333", 1.0));
        let yticks = nice_ticks(lo, hi, 6);
        let span = yticks.last().copied().unwrap_or(hi) - yticks.first().copied().unwrap_or(lo);
        for &t in &yticks {
            svg.line((left, py(t)), (w - right, py(t)), Style::stroke("#e3e3e3", 0.8));
            svg.text((left - 6.0, py(t) + 4.0), 10.0, "end", "#333", &axis_label(t, span));
        }
        for t in nice_ticks(0.0, (len - 1) as f64, 8) {
            svg.line((px(t), h - bottom), (px(t), h - bottom + 4.0), Style::stroke("#333", 1.0));
            svg.text((px(t), h - bottom + 16.0), 10.0, "middle", "#333", &format!("{t:.0}"));
        }
        svg.text((left + (w - left - right) / 2.0, h - 12.0), 11.0, "middle", "#333", "iteration");
        let axis_title = if unit.is_empty() { human.clone() } else { format!("{human} ({unit})") };
        svg.text_rotated((20.0, (top + h - bottom) / 2.0), 12.0, -90.0, &axis_title);
        for (i, (label, band, all_feasible)) in bands.iter().enumerate() {
            let c = OKABE_ITO[i % OKABE_ITO.len()];
            let iqr: Vec<(usize, (f64, f64))> =
                band.iter().enumerate().filter_map(|(k, q)| q.iqr.map(|r| (k, r))).collect();
            if iqr.len() > 1 {
                let mut poly: Vec<(f64, f64)> = iqr.iter().map(|(k, r)| (px(*k as f64), py(r.1))).collect();
                poly.extend(iqr.iter().rev().map(|(k, r)| (px(*k as f64), py(r.0))));
                svg.polygon(&poly, Style::fill(c).opacity(0.18));
            }
            let median: Vec<(f64, f64)> =
                band.iter().enumerate().filter_map(|(k, q)| q.median.map(|m| (px(k as f64), py(m)))).collect();
            svg.polyline(&median, Style::stroke(c, 2.0));
            let ly = top + 18.0 * i as f64;
            svg.line((w - right + 12.0, ly), (w - right + 30.0, ly), Style::stroke(c, 2.5));
            let note = if *all_feasible < band.len() {
                format!(" (all feasible from {all_feasible})")
            } else {
                " (some never feasible)".to_owned()
            };
            svg.text((w - right + 34.0, ly + 4.0), 10.0, "start", "#222", &format!("{label}{note}"));
        }
        out.push((format!("curve_{}.svg", name.replace(['.', '/'], "_")), svg.finish()));
    }
    out
}

/// The median and interquartile range of the runs' best-so-far values at one iteration; each
/// is `None` until enough runs are feasible for it to be finite.
struct Quartiles {
    median: Option<f64>,
    iqr: Option<(f64, f64)>,
}

/// Per iteration, the quartiles of the runs' best-so-far values (an infeasible run counts as
/// +∞), and the first iteration at which every run is feasible (the length when never).
fn quartile_band(runs: &[Vec<Option<f64>>]) -> (Vec<Quartiles>, usize) {
    let len = runs.iter().map(Vec::len).max().unwrap_or(0);
    let mut best: Vec<f64> = vec![f64::INFINITY; runs.len()];
    let mut band = Vec::with_capacity(len);
    let mut all_feasible = len;
    for k in 0..len {
        for (b, run) in best.iter_mut().zip(runs) {
            if let Some(Some(v)) = run.get(k) {
                *b = b.min(*v);
            }
        }
        if all_feasible == len && best.iter().all(|b| b.is_finite()) {
            all_feasible = k;
        }
        let mut sorted = best.clone();
        sorted.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = (sorted.len() - 1) as f64 * p;
            let (i, f) = (h.floor() as usize, h - h.floor());
            let (a, b) = (sorted[i], sorted[(i + 1).min(sorted.len() - 1)]);
            if f == 0.0 { a } else { a + f * (b - a) }
        };
        let (q1, m, q3) = (q(0.25), q(0.5), q(0.75));
        band.push(Quartiles { median: m.is_finite().then_some(m), iqr: q3.is_finite().then_some((q1, q3)) });
    }
    (band, all_feasible)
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
