//! `sortie report --plots`: per-metric box plots across variants and convergence curves.

use super::*;

/// Okabe & Ito's colour-blind-safe palette (black left out: it is the ink).
const OKABE_ITO: [&str; 7] = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442"];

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
