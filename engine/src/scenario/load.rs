//! Reading a scenario: RON text → typed [`Scenario`] → validated, with errors that point at
//! the file, line and column (parse) or the field path (validation).

use std::fmt;
use std::path::{Path, PathBuf};

use ron::extensions::Extensions;
use serde::de::DeserializeOwned;

use super::limits::Limits;
use super::model::Scenario;
use super::validate::{FieldIssue, PlannerChoice, validate_with};

/// A scenario with the text it was read from; the text goes into the replay verbatim.
#[derive(Debug, Clone)]
pub struct ScenarioSource<P> {
    /// Where it came from, as the user named it (or `<built-in demo>`).
    pub origin: String,
    /// The RON text.
    pub text: String,
    /// The parsed, validated scenario.
    pub scenario: Scenario<P>,
}

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: cannot read scenario: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}:{line}:{col}: {message}")]
    Parse { origin: String, line: usize, col: usize, message: String, excerpt: String },
    #[error("{origin}: {} invalid field(s)", issues.len())]
    Invalid { origin: String, issues: Vec<FieldIssue> },
    #[error("{origin}:{line}:{col}: not UTF-8 text: invalid byte 0x{byte:02x} at byte offset {offset}")]
    Encoding { origin: String, line: usize, col: usize, offset: usize, byte: u8 },
    #[error("{origin}: the scenario is {bytes} bytes, more than the limit of {limit} (--allow-large raises it)")]
    TooLarge { origin: String, bytes: u64, limit: u64 },
    /// Not a regular file, or more than the limit once read (the reported length lied).
    #[error("{0}")]
    Input(crate::input::InputError),
}

impl From<crate::input::InputError> for ScenarioError {
    fn from(e: crate::input::InputError) -> Self {
        use crate::input::InputError;
        match e {
            InputError::Io { path, source, .. } => ScenarioError::Read { path, source },
            InputError::TooLarge { path, bytes: Some(bytes), limit, .. } => {
                ScenarioError::TooLarge { origin: path.display().to_string(), bytes, limit }
            }
            other => ScenarioError::Input(other),
        }
    }
}

impl ScenarioError {
    /// The full, human-readable report: one screen, with the offending line for parse errors
    /// and every invalid field for validation errors.
    pub fn report(&self) -> String {
        Report(self).to_string()
    }
}

struct Report<'a>(&'a ScenarioError);

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            ScenarioError::Parse { excerpt, .. } => write!(f, "{}\n{excerpt}", self.0),
            ScenarioError::Invalid { issues, .. } => {
                writeln!(f, "{}:", self.0)?;
                for issue in issues.iter().take(20) {
                    writeln!(f, "  {issue}")?;
                }
                if issues.len() > 20 {
                    writeln!(f, "  … and {} more", issues.len() - 20)?;
                }
                Ok(())
            }
            ScenarioError::Read { .. }
            | ScenarioError::Encoding { .. }
            | ScenarioError::TooLarge { .. }
            | ScenarioError::Input(_) => {
                write!(f, "{}", self.0)
            }
        }
    }
}

/// RON options used everywhere sortie reads RON: `Some(x)` may be written `x`, and a
/// variant's single struct may be written without a second pair of parentheses
/// (`Direct(cruise_speed: 20)`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(Extensions::IMPLICIT_SOME | Extensions::UNWRAP_VARIANT_NEWTYPES)
}

/// Parses RON into any type, turning RON's span into a [`ScenarioError::Parse`].
pub fn parse_ron<T: DeserializeOwned>(origin: &str, text: &str) -> Result<T, ScenarioError> {
    ron_options().from_str(text).map_err(|e| {
        let (line, col) = (e.span.start.line, e.span.start.col);
        ScenarioError::Parse {
            origin: origin.to_owned(),
            line,
            col,
            message: e.code.to_string(),
            excerpt: excerpt(text, line, col),
        }
    })
}

/// Gives each UAV whose planner declares default limits those defaults for every `limits`
/// field its scenario text does not write (the text already parsed as a scenario).
fn apply_planner_limits<P: PlannerChoice>(scenario: &mut Scenario<P>, text: &str) {
    if scenario.uavs.iter().all(|u| u.planner.default_limits().is_none()) {
        return;
    }
    let written = written_limit_fields(text);
    for (i, uav) in scenario.uavs.iter_mut().enumerate() {
        if let Some(defaults) = uav.planner.default_limits() {
            let fields = written.get(i).map_or(&[][..], Vec::as_slice);
            uav.limits = uav.limits.unwritten_from(fields, &defaults);
        }
    }
}

/// For each UAV in the text, the `limits` fields it writes (none when it writes no `limits`).
fn written_limit_fields(text: &str) -> Vec<Vec<String>> {
    fn field<'a>(map: &'a ron::Map, name: &str) -> Option<&'a ron::Value> {
        map.iter().find(|(k, _)| matches!(k, ron::Value::String(s) if s == name)).map(|(_, v)| v)
    }
    let Ok(ron::Value::Map(top)) = ron_options().from_str::<ron::Value>(text) else { return Vec::new() };
    let Some(ron::Value::Seq(uavs)) = field(&top, "uavs") else { return Vec::new() };
    uavs.iter()
        .map(|u| match u {
            ron::Value::Map(u) => match field(u, "limits") {
                Some(ron::Value::Map(l)) => l
                    .keys()
                    .filter_map(|k| match k {
                        ron::Value::String(s) => Some(s.clone()),
                        _ => None,
                    })
                    .collect(),
                _ => Vec::new(),
            },
            _ => Vec::new(),
        })
        .collect()
}

/// The offending line with a caret under the column, like a compiler's.
fn excerpt(text: &str, line: usize, col: usize) -> String {
    let Some(src) = text.lines().nth(line.saturating_sub(1)) else {
        return String::new();
    };
    let gutter = format!("{line:>4} | ");
    let pad: String = src.chars().take(col.saturating_sub(1)).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
    format!("{gutter}{src}\n{:>w$}{pad}^", "| ", w = gutter.len())
}

/// Text from bytes, or where the first byte that is not UTF-8 is (line, column, offset).
pub fn utf8_text(origin: &str, bytes: Vec<u8>) -> Result<String, ScenarioError> {
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let before = String::from_utf8_lossy(&bytes[..offset]);
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ScenarioError::Encoding { origin: origin.to_owned(), line, col, offset, byte: bytes[offset] }
    })
}

impl<P: PlannerChoice> ScenarioSource<P> {
    /// Parses and validates RON text against the default limits.
    pub fn from_text(origin: impl Into<String>, text: impl Into<String>) -> Result<Self, ScenarioError> {
        Self::from_text_with(origin, text, Limits::default())
    }

    /// Parses and validates RON text against `limits`.
    pub fn from_text_with(
        origin: impl Into<String>,
        text: impl Into<String>,
        limits: Limits,
    ) -> Result<Self, ScenarioError> {
        let (origin, text) = (origin.into(), text.into());
        if text.len() as u64 > limits.scenario_bytes {
            return Err(ScenarioError::TooLarge { origin, bytes: text.len() as u64, limit: limits.scenario_bytes });
        }
        let mut scenario: Scenario<P> = parse_ron(&origin, &text)?;
        apply_planner_limits(&mut scenario, &text);
        let issues = validate_with(&scenario, limits);
        if !issues.is_empty() {
            return Err(ScenarioError::Invalid { origin, issues });
        }
        Ok(Self { origin, text, scenario })
    }

    /// Reads, parses and validates a scenario file against the default limits.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_file_with(path, Limits::default())
    }

    /// Reads, parses and validates a scenario file against `limits`. Only a regular file is
    /// read, and never more than `limits.scenario_bytes` ([`crate::input::read_bounded`]).
    pub fn from_file_with(path: &Path, limits: Limits) -> Result<Self, ScenarioError> {
        let origin = path.display().to_string();
        let bytes = crate::input::read_bounded(path, limits.scenario_bytes, "a scenario")?;
        let text = utf8_text(&origin, bytes)?;
        Self::from_text_with(origin, text, limits)
    }
}
