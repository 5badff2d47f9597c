//! `sortie plot --animate`: one replay as a self-contained HTML page, every layer under a
//! time slider.

use super::*;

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
