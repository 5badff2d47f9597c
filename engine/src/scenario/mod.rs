//! Scenarios: the RON model, loading with located errors, validation, obstacle resolution.

pub mod limits;
pub mod load;
pub mod model;
pub mod resolve;
pub mod validate;

pub use limits::{Budget, Limits};
pub use load::{ScenarioError, ScenarioSource, parse_ron, ron_options, utf8_text};
pub use model::*;
pub use resolve::{PlacementError, resolve_obstacles};
pub use validate::{FieldIssue, Issues, PlannerChoice, number, point, rounded, validate, validate_with};
