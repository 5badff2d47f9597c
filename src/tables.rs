//! The parts of a report that read the experiment's variant axes: the order of groups
//! (numeric values sort as numbers, others in declaration order), paired comparisons against
//! a baseline variant, and tables laid out as a paper prints them.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::experiment::{Experiment, Reference, SCENARIO_AXIS, TableLayout};
use crate::results::ResultLine;
use crate::stats::{Paired, Summary, Survival};

/// A variant label `a=1,b=x` as (axis, value) pairs; `base` has none.
pub fn parse_variant(label: &str) -> Vec<(String, String)> {
    if label == "base" || label.is_empty() {
        return Vec::new();
    }
    top_level_parts(label)
        .into_iter()
        .filter_map(|part| part.split_once('=').map(|(a, v)| (a.to_owned(), v.to_owned())))
        .collect()
}

/// `label` split at the commas outside brackets and quotes: a value printed as RON
/// (`(samples: 20, stride: 1)`, `{"samples":20,"stride":1}`) keeps its own commas.
fn top_level_parts(label: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut quoted, mut start) = (Vec::new(), 0usize, false, 0);
    let mut chars = label.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '\\' if quoted => {
                chars.next();
            }
            '"' => quoted = !quoted,
            '(' | '[' | '{' if !quoted => depth += 1,
            ')' | ']' | '}' if !quoted => depth = depth.saturating_sub(1),
            ',' if !quoted && depth == 0 => {
                parts.push(&label[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&label[start..]);
    parts
}

fn value_labels(experiment: &Experiment, axis: &str) -> Vec<String> {
    let Some(a) = experiment.variants.iter().find(|a| a.label() == axis) else { return Vec::new() };
    a.value_labels()
}

/// Where a value of `axis` sorts: as a number when every value of the axis is one, else by
/// its position in the experiment's list.
fn value_key(experiment: &Experiment, axis: &str, value: &str) -> f64 {
    let labels = value_labels(experiment, axis);
    let numeric: Option<Vec<f64>> = labels.iter().map(|l| l.parse::<f64>().ok()).collect();
    match numeric {
        Some(_) => value.parse().unwrap_or(f64::INFINITY),
        None => labels.iter().position(|l| l == value).map_or(f64::INFINITY, |i| i as f64),
    }
}

/// The sort key of a variant label, axis by axis in the experiment's order.
pub fn variant_key(experiment: Option<&Experiment>, label: &str) -> Vec<f64> {
    let Some(e) = experiment else { return Vec::new() };
    let values: BTreeMap<String, String> = parse_variant(label).into_iter().collect();
    e.variants.iter().map(|a| values.get(&a.label()).map_or(f64::INFINITY, |v| value_key(e, &a.label(), v))).collect()
}

/// One paired comparison of a variant against its baseline on one metric.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PairedRow {
    pub scenario: String,
    pub variant: String,
    pub baseline: String,
    pub metric: String,
    pub paired: Paired,
}

impl PairedRow {
    /// The baseline as the experiment names it (`method=BSpline`), from the pair's labels.
    pub fn baseline_axis_value(&self) -> String {
        let ours: BTreeMap<String, String> = parse_variant(&self.variant).into_iter().collect();
        parse_variant(&self.baseline)
            .into_iter()
            .find(|(a, v)| ours.get(a) != Some(v))
            .map_or_else(|| self.baseline.clone(), |(a, v)| format!("{a}={v}"))
    }
}

/// `variant` with its value on `axis` replaced by `value`, in the same label form.
fn with_value(variant: &str, axis: &str, value: &str) -> String {
    parse_variant(variant)
        .into_iter()
        .map(|(a, v)| if a == axis { format!("{a}={value}") } else { format!("{a}={v}") })
        .collect::<Vec<_>>()
        .join(",")
}

/// Every (scenario, variant ≠ baseline) paired with its baseline on every metric, over the
/// seeds both ran with a value.
pub fn paired_rows(
    experiment: &Experiment,
    groups: &BTreeMap<(String, String), Vec<&ResultLine>>,
    order: &[&(String, String)],
    metrics: &[String],
) -> Vec<PairedRow> {
    let Some(compare) = &experiment.compare else { return Vec::new() };
    let Some((axis, value)) = compare.baseline.split_once('=') else { return Vec::new() };
    let metrics = if compare.metrics.is_empty() { metrics.to_vec() } else { compare.metrics.clone() };
    let mut out = Vec::new();
    for &key in order {
        let ((scenario, variant), runs) = (key, &groups[key]);
        let baseline = with_value(variant, axis, value);
        if &baseline == variant {
            continue;
        }
        let Some(base_runs) = groups.get(&(scenario.clone(), baseline.clone())) else { continue };
        let by_seed: BTreeMap<u64, &ResultLine> = base_runs.iter().map(|l| (l.seed, *l)).collect();
        for metric in &metrics {
            let pairs: Vec<(f64, f64)> = runs
                .iter()
                .filter_map(|l| {
                    let b = by_seed.get(&l.seed)?;
                    Some((l.metrics.get(metric).copied().flatten()?, b.metrics.get(metric).copied().flatten()?))
                })
                .collect();
            if let Some(paired) = Paired::of(&pairs) {
                out.push(PairedRow {
                    scenario: scenario.clone(),
                    variant: variant.clone(),
                    baseline: baseline.clone(),
                    metric: metric.clone(),
                    paired,
                });
            }
        }
    }
    out
}

/// One cell of a laid-out table: a measurement's summary, or for a censored time to an event
/// (a metric declared `time_to_event`) its survival summary, never a mean over censored values.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Cell {
    pub summary: Option<Summary>,
    pub survival: Option<Survival>,
    pub paper: Option<f64>,
}

/// A table as the paper prints it, for one scenario.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LaidOut {
    pub title: String,
    pub scenario: String,
    pub metric: String,
    pub row_axis: String,
    pub column_axis: String,
    pub rows: Vec<String>,
    pub columns: Vec<String>,
    /// `cells[row][column]`.
    pub cells: Vec<Vec<Cell>>,
}

/// Lays out `layout` for every scenario in the groups (one table across them when an axis
/// is [`SCENARIO_AXIS`]), rows and columns sorted as the axes sort (scenarios by name).
pub fn lay_out(
    experiment: &Experiment,
    layout: &TableLayout,
    groups: &BTreeMap<(String, String), Vec<&ResultLine>>,
    references: &[Reference],
) -> Vec<LaidOut> {
    let mut scenarios: Vec<String> = groups.keys().map(|(s, _)| s.clone()).collect();
    scenarios.dedup();
    let sorted = |axis: &str| {
        if axis == SCENARIO_AXIS {
            return scenarios.clone();
        }
        let mut v = value_labels(experiment, axis);
        v.sort_by(|a, b| value_key(experiment, axis, a).total_cmp(&value_key(experiment, axis, b)));
        v
    };
    let (rows, columns) = (sorted(&layout.rows), sorted(&layout.columns));
    let only: Vec<(&str, &str)> = layout.only.iter().filter_map(|o| o.split_once('=')).collect();
    // The group of `scenario` whose label has `value` on `axis` for each (axis, value) given.
    let cell = |scenario: &str, wanted: &[(&str, &str)]| {
        let hit = groups.iter().find(|((s, v), _)| {
            let vals: BTreeMap<String, String> = parse_variant(v).into_iter().collect();
            s == scenario && wanted.iter().chain(&only).all(|(axis, value)| vals.get(*axis).is_some_and(|x| x == value))
        });
        let Some(((_, variant), runs)) = hit else { return Cell { summary: None, survival: None, paper: None } };
        let paper = references
            .iter()
            .find(|p| p.scenario == scenario && &p.variant == variant && p.metric == layout.metric)
            .map(|p| p.value);
        if let Some(flag) = crate::results::event_flag(&layout.metric) {
            let sample: Vec<(f64, bool)> =
                runs.iter().filter_map(|l| crate::results::event_sample(l, &layout.metric, &flag)).collect();
            return Cell { summary: None, survival: Survival::of(&sample, None), paper };
        }
        let values: Vec<f64> = runs.iter().filter_map(|l| l.metrics.get(&layout.metric).copied().flatten()).collect();
        Cell { summary: Summary::of(&values), survival: None, paper }
    };
    let table = |scenario: &str, cells: Vec<Vec<Cell>>| LaidOut {
        title: layout.title.clone(),
        scenario: scenario.to_owned(),
        metric: layout.metric.clone(),
        row_axis: layout.rows.clone(),
        column_axis: layout.columns.clone(),
        rows: rows.clone(),
        columns: columns.clone(),
        cells,
    };
    let across = |r: &str, c: &str| -> (String, Vec<(String, String)>) {
        let mut wanted = Vec::new();
        let mut scenario = String::new();
        for (axis, value) in [(&layout.rows, r), (&layout.columns, c)] {
            if axis == SCENARIO_AXIS {
                scenario = value.to_owned();
            } else {
                wanted.push((axis.clone(), value.to_owned()));
            }
        }
        (scenario, wanted)
    };
    let fill = |fixed: Option<&str>| -> Vec<Vec<Cell>> {
        rows.iter()
            .map(|r| {
                columns
                    .iter()
                    .map(|c| {
                        let (scenario, wanted) = across(r, c);
                        let wanted: Vec<(&str, &str)> = wanted.iter().map(|(a, v)| (a.as_str(), v.as_str())).collect();
                        cell(fixed.unwrap_or(&scenario), &wanted)
                    })
                    .collect()
            })
            .collect()
    };
    if layout.rows == SCENARIO_AXIS || layout.columns == SCENARIO_AXIS {
        return vec![table("all scenarios", fill(None))];
    }
    scenarios.iter().map(|s| table(s, fill(Some(s)))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_parse_and_rewrite_by_axis() {
        assert_eq!(parse_variant("obstacles=5,method=BSpline").len(), 2);
        assert!(parse_variant("base").is_empty());
        assert_eq!(with_value("obstacles=5,method=DubinsPso", "method", "BSpline"), "obstacles=5,method=BSpline");
        let structured = r#"strategy=Hybrid,extension={"samples":20,"stride":1},name="a,b""#;
        assert_eq!(
            parse_variant(structured),
            vec![
                ("strategy".to_owned(), "Hybrid".to_owned()),
                ("extension".to_owned(), r#"{"samples":20,"stride":1}"#.to_owned()),
                ("name".to_owned(), r#""a,b""#.to_owned()),
            ]
        );
        assert_eq!(
            with_value(structured, "strategy", "Distributed"),
            r#"strategy=Distributed,extension={"samples":20,"stride":1},name="a,b""#
        );
    }
}
