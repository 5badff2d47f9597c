//! `sortie plot`: one replay's world as SVG (obstacles, cost map, sensor footprints, the
//! recorded layers, trails, plans, crashes, axes and legend).

use super::*;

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
