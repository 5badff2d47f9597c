//! Experiments: scenarios × seeds × variants, as RON, expanded into a canonical run list.
//!
//! A variant is a set of overrides of scenario fields by path (`uavs[*].planner.Direct.
//! cruise_speed`). Overrides are applied to the typed scenario serialised as JSON (where
//! enum variants stay named: `{"Direct": {...}}`), then the result is written back as RON
//! and parsed and validated like any scenario file. The replay of a batch run therefore
//! embeds the overridden scenario, and `sortie verify` works on it unchanged.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sortie_engine::scenario::limits::count;
use sortie_engine::scenario::{Limits, ScenarioError, parse_ron, utf8_text};
use sortie_systems::Source;

use crate::results::RunKey;

/// An experiment file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Scenario files or globs (`*`, `?`), relative to the experiment file's folder.
    pub scenarios: Vec<String>,
    /// Seeds for every (scenario, variant).
    pub seeds: Seeds,
    /// Override axes, combined as a grid. None: one variant, `base`.
    #[serde(default)]
    pub variants: Vec<Axis>,
    /// Metrics to tabulate (see `crate::results::RUN_METRICS`); default: all.
    #[serde(default)]
    pub metrics: Vec<String>,
    /// The paper's reported values, shown beside sortie's.
    #[serde(default)]
    pub reference: Vec<Reference>,
    /// Paired comparisons against a baseline variant (runs on the same seeds).
    #[serde(default)]
    pub compare: Option<Compare>,
    /// Tables laid out as the paper prints them.
    #[serde(default)]
    pub tables: Vec<TableLayout>,
}

/// Pair every variant with the baseline that differs from it only on one axis.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Compare {
    /// `axis=value` naming the baseline, e.g. `method=BSpline`: each variant is paired with the
    /// variant that has this value on that axis and its own values on the others.
    pub baseline: String,
    /// Metrics to compare; default: the report's metrics.
    #[serde(default)]
    pub metrics: Vec<String>,
}

/// A table as a paper prints it: one axis down, one across, a metric in every cell.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TableLayout {
    /// Heading, e.g. "paper 000 Table 5".
    #[serde(default)]
    pub title: String,
    pub metric: String,
    /// Axis names (their `name`, or the path's last field), or `scenario` for one table
    /// with a row (or column) per scenario, as paper 003's Table II prints its ten.
    pub rows: String,
    pub columns: String,
    /// `axis=value` restrictions on the other axes (e.g. `["m2_greedy=Distance"]`): without
    /// one, a cell takes the first group with its row and column values.
    #[serde(default)]
    pub only: Vec<String>,
}

/// The pseudo-axis a table can lay out along: the scenario's name.
pub const SCENARIO_AXIS: &str = "scenario";

/// Which seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Seeds {
    /// `List([1, 2, 3])`.
    List(Vec<u64>),
    /// `Range(start: 0, count: 10)`: start, start + 1, …
    Range { start: u64, count: u64 },
}

impl Seeds {
    /// How many seeds, without expanding them.
    pub fn count(&self) -> u64 {
        match self {
            Seeds::List(v) => v.len() as u64,
            Seeds::Range { count, .. } => *count,
        }
    }

    /// The seeds; call only once `count` is known to be bounded. A range never wraps past
    /// `u64::MAX` (it stops there; `RunList` refuses such a range before expanding it).
    pub fn expand(&self) -> Vec<u64> {
        match self {
            Seeds::List(v) => v.clone(),
            Seeds::Range { start, count } => (0..*count).map_while(|i| start.checked_add(i)).collect(),
        }
    }

    /// Why a `Range` would wrap past `u64::MAX`, if it would: its last seed is `start + count - 1`.
    fn overflow(&self) -> Option<String> {
        match self {
            Seeds::Range { start, count } if *count > 0 && start.checked_add(count - 1).is_none() => Some(format!(
                "Range(start: {start}, count: {count}) goes past the largest seed, u64::MAX = {} \
                 (start + count - 1 overflows; its seeds would wrap around to 0): lower `start` or `count`",
                u64::MAX
            )),
            _ => None,
        }
    }
}

/// One override axis: a field path and the values it takes.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// `uavs[*].planner.Direct.cruise_speed`; `[*]` matches every element, `[2]` one.
    pub path: String,
    /// Short name for labels; default: the path's last field.
    #[serde(default)]
    pub name: Option<String>,
    pub values: Vec<ron::Value>,
    /// How each value prints in variant labels, one per value (default: strings bare, other
    /// values as RON). Needed when values are whole structs, e.g. a planner's parameters.
    #[serde(default)]
    pub labels: Vec<String>,
}

impl Axis {
    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.path.rsplit('.').next().unwrap_or(&self.path).to_owned())
    }

    /// How value `i` prints in variant labels.
    pub fn value_label_at(&self, i: usize) -> String {
        self.labels.get(i).cloned().unwrap_or_else(|| value_label(&self.values[i]))
    }

    /// Every value's label, in order.
    pub fn value_labels(&self) -> Vec<String> {
        (0..self.values.len()).map(|i| self.value_label_at(i)).collect()
    }
}

/// A paper's number for one cell of a table.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Scenario name (its `name` field).
    pub scenario: String,
    /// Variant label as reports print it (`base`, `cruise_speed=20`); default `base`.
    #[serde(default = "base")]
    pub variant: String,
    pub metric: String,
    pub value: f64,
    /// Where the number comes from (`paper 000 Table 3`).
    #[serde(default)]
    pub source: String,
}

fn base() -> String {
    "base".to_owned()
}

/// One run of the expanded experiment.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Position in the canonical run order (scenario, variant, seed); shards split on it.
    pub index: usize,
    pub scenario_path: String,
    pub scenario_name: String,
    pub variant: String,
    pub seed: u64,
    /// The overridden scenario, or why the overrides made it invalid (a failing run).
    pub source: Result<Source, String>,
}

impl RunSpec {
    /// The run's identity in `results.jsonl`.
    pub fn key(&self) -> RunKey {
        RunKey { scenario: self.scenario_path.clone(), variant: self.variant.clone(), seed: self.seed }
    }
}

/// Why an experiment cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Parse(#[from] ScenarioError),
    #[error("{origin}: {field}: {message}")]
    Invalid { origin: String, field: String, message: String },
    #[error("{origin}: scenario `{pattern}` matches no file (resolved against {dir})")]
    NoScenario { origin: String, pattern: String, dir: String },
    #[error(
        "{origin}: {first} and {second} are {what}: list each scenario once (its runs counted twice \
         would be pseudo-replication: n doubled, every confidence interval too narrow)"
    )]
    DuplicateScenario { origin: String, first: String, second: String, what: String },
    #[error("{origin}: variants[{axis}].path `{path}` matches nothing in {scenario}{why}")]
    PathMatchesNothing { origin: String, axis: usize, path: String, scenario: String, why: String },
    #[error("{origin}: variants[{axis}].path `{path}`: {message}")]
    BadPath { origin: String, axis: usize, path: String, message: String },
}

impl ExperimentError {
    pub fn report(&self) -> String {
        match self {
            ExperimentError::Parse(e) => e.report(),
            other => other.to_string(),
        }
    }
}

/// A loaded experiment with its expanded run list.
#[derive(Debug)]
pub struct RunList {
    pub experiment: Experiment,
    pub origin: String,
    /// The experiment file's text, kept beside the results.
    pub text: String,
    pub runs: Vec<RunSpec>,
}

impl RunList {
    /// Every run's scenario with the command line's `--set`s applied (after the variant's
    /// overrides: the command line wins), and the sets appended to the kept experiment text
    /// as comments, so a folder resumed with other sets is refused. An error (a path that
    /// matches nothing, a value of the wrong type) names the first run it failed on.
    pub fn with_sets(mut self, sets: &[SetArg], limits: Limits) -> Result<Self, String> {
        if sets.is_empty() {
            return Ok(self);
        }
        for run in &mut self.runs {
            if let Ok(source) = &run.source {
                let set = apply_sets(source, sets, limits)
                    .map_err(|why| format!("{} {} seed {}: {why}", run.scenario_path, run.variant, run.seed))?;
                run.source = Ok(set);
            }
        }
        for set in sets {
            self.text.push_str(&format!("\n// sortie batch --set '{}'", set.text));
        }
        Ok(self)
    }
}

/// The most scenario files one experiment may name, after expanding its globs; a glob that
/// matches more is refused before any file is read.
pub const MAX_SCENARIO_FILES: usize = 1000;

/// The most runs one experiment may expand to (scenarios × variants × seeds); checked before
/// anything is expanded.
pub const MAX_RUNS: f64 = 1_000_000.0;

/// The most bytes of an `experiment.ron` that sortie reads back from an output folder (`batch
/// --resume`, `report`): the largest experiment `--allow-large` accepts
/// (`Limits::scenario_bytes` × `LARGE_FACTOR`).
pub fn experiment_bytes_max() -> u64 {
    Limits::new(true).scenario_bytes
}

/// Whether a RON file is an experiment (it parses as one) rather than a scenario. It is read
/// through the one opener (a regular file, at most `limit` bytes); a file it cannot read is not
/// an experiment here, and reading it as a scenario gives the error.
pub fn is_experiment_file(path: &Path, limit: u64) -> bool {
    let Ok(bytes) = sortie_engine::input::read_bounded(path, limit, "an experiment") else { return false };
    let Ok(text) = String::from_utf8(bytes) else { return false };
    looks_like_experiment(&text)
}

/// Whether RON text is meant as an experiment: its top level has a `scenarios` field, which
/// no scenario has. Judged by the field, not by whether it parses, so a broken experiment
/// gets the experiment's error (a misspelt field, a bad seed range), never a scenario's.
fn looks_like_experiment(text: &str) -> bool {
    if let Ok(ron::Value::Map(map)) = sortie_engine::scenario::ron_options().from_str::<ron::Value>(text) {
        return map.iter().any(|(k, _)| matches!(k, ron::Value::String(name) if name == "scenarios"));
    }
    // Text that does not parse at all: a `scenarios:` field outside comments.
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .any(|l| l.split("scenarios").skip(1).any(|rest| rest.trim_start().starts_with(':')))
}

impl RunList {
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        Self::load_with(path, Limits::default())
    }

    /// Loads an experiment whose scenarios are validated against `limits`.
    pub fn load_with(path: &Path, limits: Limits) -> Result<Self, ExperimentError> {
        let origin = path.display().to_string();
        // An experiment is RON text like a scenario: the same size limit.
        let bytes = sortie_engine::input::read_bounded(path, limits.scenario_bytes, "an experiment")
            .map_err(ScenarioError::from)?;
        let text = utf8_text(&origin, bytes)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text_with(&origin, &text, &dir, Some(path), limits)
    }

    /// `itself`: the experiment file, which a glob such as `*.ron` must not pick up.
    pub fn from_text(origin: &str, text: &str, dir: &Path, itself: Option<&Path>) -> Result<Self, ExperimentError> {
        Self::from_text_with(origin, text, dir, itself, Limits::default())
    }

    pub fn from_text_with(
        origin: &str,
        text: &str,
        dir: &Path,
        itself: Option<&Path>,
        limits: Limits,
    ) -> Result<Self, ExperimentError> {
        let itself = itself.and_then(|p| p.canonicalize().ok());
        let experiment: Experiment = parse_ron(origin, text)?;
        let invalid = |field: &str, message: String| ExperimentError::Invalid {
            origin: origin.to_owned(),
            field: field.to_owned(),
            message,
        };
        if experiment.scenarios.is_empty() {
            return Err(invalid("scenarios", "expected at least one scenario".into()));
        }
        for (i, a) in experiment.variants.iter().enumerate() {
            if a.values.is_empty() {
                return Err(invalid(&format!("variants[{i}].values"), "expected at least one value".into()));
            }
            if !a.labels.is_empty() && a.labels.len() != a.values.len() {
                let message = format!("expected one label per value ({}), found {}", a.values.len(), a.labels.len());
                return Err(invalid(&format!("variants[{i}].labels"), message));
            }
            if let Some(k) = a.labels.iter().position(|l| l.is_empty() || l.contains([',', '='])) {
                let message = format!("expected a label without `,` or `=`, found `{}`", a.labels[k]);
                return Err(invalid(&format!("variants[{i}].labels[{k}]"), message));
            }
            if let Some((k, v)) = a.values.iter().enumerate().find_map(|(k, v)| non_finite(v).map(|x| (k, x))) {
                let message = format!(
                    "expected a finite number, found {v} (no scenario field takes a number that is not finite)"
                );
                return Err(invalid(&format!("variants[{i}].values[{k}]"), message));
            }
            let labels = a.value_labels();
            let mut seen = std::collections::BTreeSet::new();
            if let Some(k) = (0..labels.len()).find(|&k| !seen.insert(&labels[k])) {
                let message = format!("expected distinct labels, found `{}` twice", labels[k]);
                return Err(invalid(&format!("variants[{i}].labels[{k}]"), message));
            }
        }
        // Bound the run grid before expanding anything.
        let variants: f64 = experiment.variants.iter().map(|a| a.values.len() as f64).product();
        let runs_per_scenario = variants * experiment.seeds.count() as f64;
        if runs_per_scenario > MAX_RUNS {
            return Err(invalid(
                "seeds",
                format!(
                    "{} runs per scenario ({} variants × {} seeds), more than the limit of {MAX_RUNS:.0} runs",
                    count(runs_per_scenario),
                    count(variants),
                    count(experiment.seeds.count() as f64)
                ),
            ));
        }
        if let Some(message) = experiment.seeds.overflow() {
            return Err(invalid("seeds.count", message));
        }
        let seeds = experiment.seeds.expand();
        if seeds.is_empty() {
            return Err(invalid("seeds", "expected at least one seed".into()));
        }
        if let Some(repeat) = first_repeat(&seeds) {
            return Err(invalid(
                "seeds",
                format!("seed {repeat} is listed twice: every (scenario, variant, seed) is one run, run once"),
            ));
        }
        for (i, m) in experiment.metrics.iter().enumerate() {
            if !crate::results::is_known_metric(m) {
                return Err(invalid(&format!("metrics[{i}]"), crate::results::unknown_metric_message(m)));
            }
        }
        // (name relative to the experiment's folder, the file): the relative name keys runs, so
        // shards started from different working directories agree on them.
        // Each with the entry that named it: `scenarios[2]`, or `scenarios[0] (`*.ron` matching
        // `a.ron`)` for a glob's file.
        let mut files: Vec<(String, PathBuf)> = Vec::new();
        let mut entries: Vec<String> = Vec::new();
        for (i, pattern) in experiment.scenarios.iter().enumerate() {
            let field = format!("scenarios[{i}]");
            let mut found = glob(dir, pattern, MAX_SCENARIO_FILES + 1).map_err(|message| invalid(&field, message))?;
            found.retain(|(_, p)| itself.is_none() || p.canonicalize().ok() != itself);
            if found.is_empty() {
                return Err(ExperimentError::NoScenario {
                    origin: origin.to_owned(),
                    pattern: pattern.clone(),
                    dir: if dir.as_os_str().is_empty() { ".".into() } else { dir.display().to_string() },
                });
            }
            if files.len() + found.len() > MAX_SCENARIO_FILES {
                return Err(invalid(
                    &field,
                    format!(
                        "`{pattern}` brings the scenario files past the limit of {MAX_SCENARIO_FILES} per experiment \
                         ({} files so far and {}{} more)",
                        files.len(),
                        found.len().min(MAX_SCENARIO_FILES),
                        if found.len() > MAX_SCENARIO_FILES { " or" } else { "" }
                    ),
                ));
            }
            for (name, _) in &found {
                entries.push(if name == pattern {
                    format!("{field} (`{pattern}`)")
                } else {
                    format!("{field} (`{pattern}` matching `{name}`)")
                });
            }
            files.extend(found);
        }
        // One scenario, one group: the same file under two names (`a.ron`, `./a.ron`, a link)
        // would count its runs twice.
        let mut canonical: std::collections::BTreeMap<PathBuf, usize> = std::collections::BTreeMap::new();
        for (k, (_, file)) in files.iter().enumerate() {
            let key = file.canonicalize().unwrap_or_else(|_| file.clone());
            if let Some(&first) = canonical.get(&key) {
                return Err(ExperimentError::DuplicateScenario {
                    origin: origin.to_owned(),
                    first: entries[first].clone(),
                    second: entries[k].clone(),
                    what: format!("the same file, {}", key.display()),
                });
            }
            canonical.insert(key, k);
        }
        if files.len() as f64 * runs_per_scenario > MAX_RUNS {
            return Err(invalid(
                "scenarios",
                format!(
                    "{} runs ({} scenarios × {} per scenario), more than the limit of {MAX_RUNS:.0} runs",
                    count(files.len() as f64 * runs_per_scenario),
                    files.len(),
                    count(runs_per_scenario)
                ),
            ));
        }

        let mut bases = Vec::with_capacity(files.len());
        let mut texts: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
        for (k, (_, file)) in files.iter().enumerate() {
            let base = Source::from_file_with(file, limits)?;
            // Two copies of one scenario are one scenario, too: compared as parsed (defaults
            // filled in), without their name and description, so a copy with another comment,
            // layout or title is still the copy it is.
            let mut content = serde_json::to_value(&base.scenario).unwrap_or_default();
            if let Some(fields) = content.as_object_mut() {
                fields.remove("name");
                fields.remove("description");
            }
            let content = content.to_string();
            if let Some(&first) = texts.get(&content) {
                return Err(ExperimentError::DuplicateScenario {
                    origin: origin.to_owned(),
                    first: entries[first].clone(),
                    second: entries[k].clone(),
                    what: format!(
                        "two files with the same scenario, name and comments aside ({} and {})",
                        files[first].1.display(),
                        file.display()
                    ),
                });
            }
            texts.insert(content, k);
            bases.push(base);
        }

        let grid = variant_grid(&experiment.variants);
        let mut runs = Vec::new();
        for ((display, _), base) in files.iter().zip(&bases) {
            for (label, choices) in &grid {
                let source = apply_overrides(base, &experiment.variants, choices, limits).map_err(|e| match e {
                    OverrideError::NoMatch { axis, why } => ExperimentError::PathMatchesNothing {
                        origin: origin.to_owned(),
                        axis,
                        path: experiment.variants[axis].path.clone(),
                        scenario: display.clone(),
                        why,
                    },
                    OverrideError::BadPath { axis, message } => ExperimentError::BadPath {
                        origin: origin.to_owned(),
                        axis,
                        path: experiment.variants[axis].path.clone(),
                        message,
                    },
                })?;
                for &seed in &seeds {
                    runs.push(RunSpec {
                        index: runs.len(),
                        scenario_path: display.clone(),
                        scenario_name: base.scenario.name.clone(),
                        variant: label.clone(),
                        seed,
                        source: source.clone(),
                    });
                }
            }
        }
        check_references(&experiment, &runs).map_err(|(field, message)| invalid(&field, message))?;
        check_layouts(&experiment).map_err(|(field, message)| invalid(&field, message))?;
        Ok(Self { experiment, origin: origin.to_owned(), text: text.to_owned(), runs })
    }
}

fn first_repeat(seeds: &[u64]) -> Option<u64> {
    let mut seen = std::collections::BTreeSet::new();
    seeds.iter().copied().find(|s| !seen.insert(*s))
}

/// Every reference must name a scenario, a variant and a metric the run list has: one that
/// matches nothing would be silently left out of every table.
fn check_references(experiment: &Experiment, runs: &[RunSpec]) -> Result<(), (String, String)> {
    let scenarios: Vec<&str> = runs.iter().map(|r| r.scenario_name.as_str()).collect();
    let variants: Vec<&str> = runs.iter().map(|r| r.variant.as_str()).collect();
    for (i, r) in experiment.reference.iter().enumerate() {
        let field = |f: &str| format!("reference[{i}].{f}");
        if !scenarios.contains(&r.scenario.as_str()) {
            return Err((field("scenario"), unknown("scenario", &r.scenario, &scenarios)));
        }
        if !variants.contains(&r.variant.as_str()) {
            return Err((field("variant"), unknown("variant", &r.variant, &variants)));
        }
        if !crate::results::is_known_metric(&r.metric) {
            return Err((field("metric"), crate::results::unknown_metric_message(&r.metric)));
        }
    }
    Ok(())
}

/// `compare.baseline` must be `axis=value` of a declared axis and value; a table's axes must be
/// declared axes and its metric known.
fn check_layouts(experiment: &Experiment) -> Result<(), (String, String)> {
    let axes: Vec<String> = experiment.variants.iter().map(Axis::label).collect();
    let axis_names: Vec<&str> = axes.iter().map(String::as_str).collect();
    if let Some(c) = &experiment.compare {
        let Some((axis, value)) = c.baseline.split_once('=') else {
            return Err(("compare.baseline".into(), format!("expected `axis=value`, found `{}`", c.baseline)));
        };
        let Some(a) = experiment.variants.iter().find(|a| a.label() == axis) else {
            return Err(("compare.baseline".into(), unknown("axis", axis, &axis_names)));
        };
        let values: Vec<String> = a.value_labels();
        if !values.iter().any(|v| v == value) {
            let refs: Vec<&str> = values.iter().map(String::as_str).collect();
            return Err(("compare.baseline".into(), unknown(&format!("value of {axis}"), value, &refs)));
        }
        for (i, m) in c.metrics.iter().enumerate() {
            if !crate::results::is_known_metric(m) {
                return Err((format!("compare.metrics[{i}]"), crate::results::unknown_metric_message(m)));
            }
        }
    }
    for (i, t) in experiment.tables.iter().enumerate() {
        for (field, axis) in [("rows", &t.rows), ("columns", &t.columns)] {
            if !axes.contains(axis) && axis != SCENARIO_AXIS {
                let mut known = axis_names.clone();
                known.push(SCENARIO_AXIS);
                return Err((format!("tables[{i}].{field}"), unknown("axis", axis, &known)));
            }
        }
        for (k, only) in t.only.iter().enumerate() {
            let field = format!("tables[{i}].only[{k}]");
            let Some((axis, value)) = only.split_once('=') else {
                return Err((field, format!("expected `axis=value`, found `{only}`")));
            };
            let Some(a) = experiment.variants.iter().find(|a| a.label() == axis) else {
                return Err((field, unknown("axis", axis, &axis_names)));
            };
            let values: Vec<String> = a.value_labels();
            if !values.iter().any(|v| v == value) {
                let refs: Vec<&str> = values.iter().map(String::as_str).collect();
                return Err((field, unknown(&format!("value of {axis}"), value, &refs)));
            }
        }
        if !crate::results::is_known_metric(&t.metric) {
            return Err((format!("tables[{i}].metric"), crate::results::unknown_metric_message(&t.metric)));
        }
    }
    Ok(())
}

/// "unknown scenario `demoo`; did you mean `demo`?" with up to three nearest names.
fn unknown(what: &str, name: &str, known: &[&str]) -> String {
    let mut names: Vec<&str> = known.to_vec();
    names.sort();
    names.dedup();
    let nearest = crate::results::nearest(name, &names);
    format!("unknown {what} `{name}`; did you mean {}? (the experiment has {})", nearest, names.join(", "))
}

/// Every combination of axis values: (label, value index per axis), in axis order.
fn variant_grid(axes: &[Axis]) -> Vec<(String, Vec<usize>)> {
    let mut grid: Vec<Vec<usize>> = vec![Vec::new()];
    for a in axes {
        grid = grid.into_iter().flat_map(|g| (0..a.values.len()).map(move |i| [g.clone(), vec![i]].concat())).collect();
    }
    grid.into_iter()
        .map(|choice| {
            if axes.is_empty() {
                return ("base".to_owned(), choice);
            }
            let label = axes
                .iter()
                .zip(&choice)
                .map(|(a, &i)| format!("{}={}", a.label(), a.value_label_at(i)))
                .collect::<Vec<_>>()
                .join(",");
            (label, choice)
        })
        .collect()
}

/// How a variant label prints a value: strings bare, anything else as RON.
pub fn value_label(v: &ron::Value) -> String {
    match v {
        ron::Value::String(s) => s.clone(),
        other => ron::to_string(other).unwrap_or_else(|_| "?".into()),
    }
}

/// serde's type names in words a scenario author uses ("expected f64" → "expected a number").
fn plain_type_words(message: &str) -> String {
    [
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u8", "expected a whole number from 0 to 255"),
        ("expected i64", "expected a whole number"),
        ("expected a boolean", "expected true or false"),
    ]
    .iter()
    .fold(message.to_owned(), |m, (from, to)| m.replace(from, to))
}

/// The first number in `value` (at any depth) that is not finite: an override of `inf`
/// would otherwise reach the scenario as JSON's `null` ("invalid type: null").
fn non_finite(value: &ron::Value) -> Option<f64> {
    match value {
        ron::Value::Number(n) => Some(n.into_f64()).filter(|x| !x.is_finite()),
        ron::Value::Option(Some(inner)) => non_finite(inner),
        ron::Value::Seq(items) => items.iter().find_map(non_finite),
        ron::Value::Map(map) => map.iter().find_map(|(k, v)| non_finite(k).or_else(|| non_finite(v))),
        _ => None,
    }
}

/// One `--set path=value` of the command line (Hydra-style): `path` as an experiment's
/// variant path, `value` as RON (a bare word such as `Hybrid` is a string, which names an
/// enum variant).
#[derive(Debug, Clone, PartialEq)]
pub struct SetArg {
    pub path: String,
    pub value: ron::Value,
    /// The argument as given, for messages.
    pub text: String,
}

impl std::str::FromStr for SetArg {
    type Err = String;

    fn from_str(arg: &str) -> Result<Self, String> {
        let Some((path, value)) = arg.split_once('=') else {
            return Err(format!("`{arg}` is not path=value (e.g. 'uavs[*].planner.Direct.cruise_speed=30')"));
        };
        let path = path.trim();
        parse_path(path).map_err(|why| format!("`{arg}`: bad path: {why}"))?;
        let text = value.trim();
        if text.is_empty() {
            return Err(format!("`{arg}`: no value after `=`"));
        }
        let value = match (enum_with_fields(text), ron::from_str::<ron::Value>(text)) {
            (Some(v), _) => v,
            (None, Ok(ron::Value::Unit) | Err(_)) => ron::Value::String(text.to_owned()),
            (None, Ok(v)) => v,
        };
        if let Some(x) = non_finite(&value) {
            return Err(format!("`{arg}`: {x} is not a finite number"));
        }
        Ok(SetArg { path: path.to_owned(), value, text: arg.to_owned() })
    }
}

/// `Name(field: value, …)` (an enum variant with fields, e.g. a planner with its
/// parameters) as the map `{Name: {field: value, …}}` the scenario's serde reads: RON's own
/// `Value` drops the name.
fn enum_with_fields(text: &str) -> Option<ron::Value> {
    let open = text.find('(')?;
    let name = text[..open].trim();
    let first = name.chars().next()?;
    let is_name = first.is_ascii_uppercase() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !is_name || !text.ends_with(')') {
        return None;
    }
    let fields = match ron::from_str::<ron::Value>(&text[open..]).ok()? {
        ron::Value::Unit => ron::Value::Map(ron::Map::new()),
        map @ ron::Value::Map(_) => map,
        _ => return None,
    };
    let mut outer = ron::Map::new();
    outer.insert(ron::Value::String(name.to_owned()), fields);
    Some(ron::Value::Map(outer))
}

/// `base` with every `--set` applied in order (a later one wins on the same field), then
/// validated as a scenario under `limits`. The error names the argument that failed and why:
/// a path that matches nothing (with the nearest field names), a value of the wrong type, or
/// the scenario check's findings by field.
pub fn apply_sets(base: &Source, sets: &[SetArg], limits: Limits) -> Result<Source, String> {
    if sets.is_empty() {
        return Ok(base.clone());
    }
    let axes: Vec<Axis> = sets
        .iter()
        .map(|s| Axis { path: s.path.clone(), name: None, values: vec![s.value.clone()], labels: Vec::new() })
        .collect();
    let described = |i: usize| format!("--set '{}'", sets[i].text);
    let mut outcome = apply_overrides(base, &axes, &vec![0; axes.len()], limits);
    if matches!(&outcome, Ok(Err(why)) if why.contains("expected newtype variant")) {
        // A bare `External` where the variant has parameters: the same as `External()`.
        let axes: Vec<Axis> = axes
            .into_iter()
            .map(|mut a| {
                if let ron::Value::String(name) = &a.values[0]
                    && let Some(v) = enum_with_fields(&format!("{name}()"))
                {
                    a.values[0] = v;
                }
                a
            })
            .collect();
        let retried = apply_overrides(base, &axes, &vec![0; axes.len()], limits);
        if matches!(retried, Ok(Ok(_))) {
            outcome = retried;
        }
    }
    match outcome {
        Ok(Ok(source)) => Ok(source),
        Ok(Err(why)) => {
            Err(format!("{}: {why}", sets.iter().map(|s| format!("--set '{}'", s.text)).collect::<Vec<_>>().join(" ")))
        }
        Err(OverrideError::NoMatch { axis, why }) => {
            Err(format!("{}: the path matches nothing in {}{why}", described(axis), base.origin))
        }
        Err(OverrideError::BadPath { axis, message }) => Err(format!("{}: {message}", described(axis))),
    }
}

enum OverrideError {
    NoMatch { axis: usize, why: String },
    BadPath { axis: usize, message: String },
}

/// Applies one value of every axis. `Ok(Err(msg))`: the overrides apply but make the
/// scenario invalid, which is a failing run, not a broken experiment.
fn apply_overrides(
    base: &Source,
    axes: &[Axis],
    choice: &[usize],
    limits: Limits,
) -> Result<Result<Source, String>, OverrideError> {
    if axes.is_empty() {
        return Ok(Ok(base.clone()));
    }
    let mut doc = serde_json::to_value(&base.scenario).expect("scenarios serialise to JSON");
    for (axis, (a, &i)) in axes.iter().zip(choice).enumerate() {
        let path = parse_path(&a.path).map_err(|message| OverrideError::BadPath { axis, message })?;
        // A string `Name(field: value, …)` names an enum variant with fields (RON's `Value`
        // cannot hold one), as in `--set`.
        let variant = match &a.values[i] {
            ron::Value::String(text) => enum_with_fields(text),
            _ => None,
        };
        let value = serde_json::to_value(variant.as_ref().unwrap_or(&a.values[i]))
            .map_err(|e| OverrideError::BadPath { axis, message: e.to_string() })?;
        let mut hits = 0;
        let mut why = String::new();
        set_path(&mut doc, &path, &value, &mut hits, &mut why);
        if hits == 0 {
            return Err(OverrideError::NoMatch { axis, why });
        }
    }
    let scenario: sortie_systems::sim::ScenarioOf = match serde_json::from_value(doc) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Err(format!("override gives an ill-typed scenario: {}", plain_type_words(&e.to_string()))));
        }
    };
    let config = ron::ser::PrettyConfig::default()
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    let text = ron::ser::to_string_pretty(&scenario, config).expect("scenarios serialise to RON");
    let origin = format!("{} (overridden)", base.origin);
    Ok(Source::from_text_with(origin, text, limits).map_err(|e| match e {
        // One line per failure in results.jsonl: the field paths, not the file header.
        ScenarioError::Invalid { issues, .. } => issues.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "),
        other => other.to_string(),
    }))
}

#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Field(String),
    Index(usize),
    All,
}

fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return Err(format!("empty field name in `{part}`"));
        }
        out.push(Segment::Field(name.to_owned()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("unclosed `[` in `{part}`"))?;
            let inner = &rest[1..close];
            out.push(if inner == "*" {
                Segment::All
            } else {
                Segment::Index(inner.parse().map_err(|_| format!("`[{inner}]` is neither an index nor `*`"))?)
            });
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("unexpected `{rest}` in `{part}`"));
            }
        }
    }
    Ok(out)
}

/// Sets every match of `path` to `value`, counting hits; `why` collects the first miss.
fn set_path(
    doc: &mut serde_json::Value,
    path: &[Segment],
    value: &serde_json::Value,
    hits: &mut usize,
    why: &mut String,
) {
    let Some((head, tail)) = path.split_first() else {
        *doc = value.clone();
        *hits += 1;
        return;
    };
    let mut miss = |what: String| {
        if why.is_empty() {
            *why = format!(" ({what})");
        }
    };
    match (head, doc) {
        (Segment::Field(name), serde_json::Value::Object(map)) => match map.get_mut(name) {
            Some(v) => set_path(v, tail, value, hits, why),
            None => {
                let keys: Vec<&str> = map.keys().map(String::as_str).collect();
                let nearest = crate::results::nearest(name, &keys);
                miss(format!("no field `{name}` here; did you mean {nearest}? (fields: {})", keys.join(", ")));
            }
        },
        (Segment::Index(i), serde_json::Value::Array(items)) => match items.get_mut(*i) {
            Some(v) => set_path(v, tail, value, hits, why),
            None => miss(format!("index {i} out of range (length {})", items.len())),
        },
        (Segment::All, serde_json::Value::Array(items)) => {
            for v in items {
                set_path(v, tail, value, hits, why);
            }
        }
        (seg, serde_json::Value::Null) => miss(format!("`{seg:?}` is under a field that is not set")),
        (seg, other) => miss(format!("`{seg:?}` does not apply to {}", kind(other))),
    }
}

fn kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "an unset value",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "a list",
        serde_json::Value::Object(_) => "a struct",
    }
}

/// Files in `dir` matching `pattern` (`*` and `?` in the last component), sorted, each as
/// (its name relative to `dir`, its path); at most `limit` of them (the first `limit` found).
/// The matcher is `globset`'s, whose regex runs in time linear in the name, so a pattern such
/// as `*a*a*a*a*b` costs no more than `*b`.
fn glob(dir: &Path, pattern: &str, limit: usize) -> Result<Vec<(String, PathBuf)>, String> {
    let full = dir.join(pattern);
    let name = full.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if !name.contains(['*', '?']) {
        // A name given in full that exists is the user's choice even when it is no regular
        // file: the opener then says what it is (a FIFO, a directory), not "matches no file".
        return Ok(if full.exists() { vec![(pattern.to_owned(), full)] } else { Vec::new() });
    }
    let matcher = wildcard_matcher(&name)?;
    let prefix = &pattern[..pattern.len() - name.len()];
    let parent =
        full.parent().map(Path::to_path_buf).filter(|p| !p.as_os_str().is_empty()).unwrap_or(PathBuf::from("."));
    let Ok(read) = std::fs::read_dir(&parent) else { return Ok(Vec::new()) };
    let mut out: Vec<(String, PathBuf)> = Vec::new();
    for entry in read.filter_map(Result::ok) {
        let n = entry.file_name();
        if !matcher.is_match(Path::new(&n)) {
            continue;
        }
        let p = entry.path();
        if p.is_file() {
            out.push((format!("{prefix}{}", n.to_string_lossy()), p));
            if out.len() >= limit {
                break;
            }
        }
    }
    out.sort();
    Ok(out)
}

/// A matcher for one file name where `*` is any run of characters and `?` any one character;
/// every other character, `[`, `{` and `\` included, stands for itself.
fn wildcard_matcher(name: &str) -> Result<globset::GlobMatcher, String> {
    let mut glob = String::with_capacity(name.len());
    for c in name.chars() {
        match c {
            // `**` means what `*` does here; one star keeps globset's recursive rules out.
            '*' if glob.ends_with('*') => {}
            '*' | '?' => glob.push(c),
            '[' | ']' | '{' | '}' | '\\' => {
                glob.push('[');
                glob.push(c);
                glob.push(']');
            }
            _ => glob.push(c),
        }
    }
    globset::GlobBuilder::new(&glob)
        .literal_separator(true)
        .backslash_escape(false)
        .build()
        .map(|g| g.compile_matcher())
        .map_err(|e| format!("`{name}` is not a usable file-name pattern: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wildcard(pattern: &str, name: &str) -> bool {
        wildcard_matcher(pattern).unwrap().is_match(name)
    }

    #[test]
    fn paths_parse() {
        assert_eq!(
            parse_path("uavs[*].planner.Direct.cruise_speed").unwrap(),
            vec![
                Segment::Field("uavs".into()),
                Segment::All,
                Segment::Field("planner".into()),
                Segment::Field("Direct".into()),
                Segment::Field("cruise_speed".into())
            ]
        );
        assert_eq!(parse_path("a[2]").unwrap(), vec![Segment::Field("a".into()), Segment::Index(2)]);
        assert!(parse_path("a[x]").is_err());
        assert!(parse_path("a..b").is_err());
    }

    #[test]
    fn wildcards_match() {
        assert!(wildcard("*.ron", "demo.ron"));
        assert!(wildcard("t?ble*.ron", "table3.ron"));
        assert!(!wildcard("*.ron", "demo.mcap"));
        assert!(wildcard("a[1]{x,y}!.ron", "a[1]{x,y}!.ron"));
        assert!(!wildcard("a[1].ron", "a1.ron"));
        assert!(wildcard("**.ron", "x.ron"));
        assert!(!wildcard("?.ron", "ab.ron"));
    }

    #[test]
    fn grid_is_the_cartesian_product_in_axis_order() {
        let axes = vec![
            Axis {
                path: "a.x".into(),
                name: None,
                values: vec![ron::Value::Bool(true), ron::Value::Bool(false)],
                labels: vec![],
            },
            Axis {
                path: "b".into(),
                name: Some("n".into()),
                values: vec![ron::Value::Unit, ron::Value::Unit, ron::Value::Unit],
                labels: vec!["a".into(), "b".into(), "c".into()],
            },
        ];
        let g = variant_grid(&axes);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0].0, "x=true,n=a");
        assert_eq!(g[5].0, "x=false,n=c");
        assert_eq!(g[5].1, vec![1, 2]);
    }

    /// Axis labels: one per value, distinct, without the label syntax's `,` and `=`.
    #[test]
    fn axis_labels_are_checked_before_anything_runs() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let with = |labels: &str| {
            format!(
                r#"(name: "x", scenarios: ["demo.ron"], seeds: List([1]),
                   variants: [(path: "uavs[*].planner.Direct.cruise_speed", values: [10.0, 20.0], labels: {labels})])"#
            )
        };
        let err = |labels: &str| match RunList::from_text("x.ron", &with(labels), &dir, None) {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        assert!(err(r#"["slow"]"#).contains("variants[0].labels: expected one label per value (2), found 1"));
        assert!(err(r#"["a", "a"]"#).contains("variants[0].labels[1]: expected distinct labels, found `a` twice"));
        assert!(err(r#"["a,b", "c"]"#).contains("variants[0].labels[0]: expected a label without `,` or `=`"));
        let ok = RunList::from_text("x.ron", &with(r#"["slow", "fast"]"#), &dir, None).expect("valid labels");
        let variants: Vec<&str> = ok.runs.iter().map(|r| r.variant.as_str()).collect();
        assert_eq!(variants, ["cruise_speed=slow", "cruise_speed=fast"]);
    }

    /// An axis value written as a string `Name(field: …)` is an enum variant with fields, as in
    /// `--set` (RON's `Value` cannot hold one in the experiment file).
    #[test]
    fn a_string_value_names_an_enum_variant_with_fields() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let text = r#"(name: "x", scenarios: ["paper002/aswoa.ron"], seeds: List([1]),
            variants: [(path: "uavs[*].planner.Woa.target", values: ["Goal", "Drawn(within_moves: Some(3))"], labels: ["goal", "near"])])"#;
        let list = RunList::from_text("x.ron", text, &dir, None).expect("a valid experiment");
        let texts: Vec<String> =
            list.runs.iter().map(|r| r.source.as_ref().expect("a valid override").text.clone()).collect();
        assert_eq!(texts.len(), 2);
        assert!(!texts[0].contains("Drawn"), "Goal is the default");
        assert!(texts[1].contains("Drawn") && texts[1].contains("within_moves"), "{}", texts[1]);
    }
}
