//! `test_circler`: a test-only planner that flies a constant turn. It exists to show, and to
//! test, what adding a planner takes: this folder and one line in `planners/mod.rs`'s list.
//! Nothing else in sortie names it, yet a scenario can choose it, validation reaches its
//! params by field path, and its plan and measure systems run in their own slots.

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use sortie_engine::components::{ControlCommand, FlightStatus, Uav};
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::scenario::Issues;

use crate::planners::{Planner, PlannerBuilder};

/// Parameters of `test_circler`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestCirclerParams {
    /// Commanded turn rate, rad/s (default: 0.1).
    pub turn_rate: f64,
}

impl Default for TestCirclerParams {
    fn default() -> Self {
        Self { turn_rate: 0.1 }
    }
}

/// Marks a UAV flown by `test_circler`, and counts the ticks it planned.
#[derive(Component, Debug, Clone)]
pub struct Circler {
    params: TestCirclerParams,
    planned_ticks: u32,
}

/// Plan phase: the same command every tick.
fn plan_circle(mut q: Query<(&mut Circler, &FlightStatus, &mut ControlCommand)>) {
    for (mut circler, status, mut cmd) in &mut q {
        if *status == FlightStatus::Flying {
            cmd.turn_rate_radps = circler.params.turn_rate;
            circler.planned_ticks += 1;
        }
    }
}

/// Measure phase: the planner's one figure.
fn measure_circle(mut metrics: ResMut<PlannerMetrics>, q: Query<(&Uav, &Circler)>) {
    for (uav, circler) in &q {
        metrics.set(uav.id, "planned_ticks", f64::from(circler.planned_ticks));
    }
}

/// The `test_circler` planner in the registry.
pub struct TestCircler;

impl Planner for TestCircler {
    const NAME: &'static str = "test_circler";
    const METRICS: &'static [MetricDecl] = &[MetricDecl::new("planned_ticks", "", "ticks it commanded a turn")];
    type Params = TestCirclerParams;

    fn validate(params: &TestCirclerParams, path: &str, issues: &mut Issues) {
        issues.within(&format!("{path}.turn_rate"), params.turn_rate, -1.0, 1.0);
    }

    fn attach(params: &TestCirclerParams, uav: &mut EntityWorldMut) {
        uav.insert(Circler { params: params.clone(), planned_ticks: 0 });
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_circle).measure(measure_circle);
    }
}

#[cfg(test)]
mod tests {
    use crate::{RunOptions, Source, simulate};

    fn scenario(planner: &str) -> String {
        format!(
            "(name: \"circler\", end: (max_ticks: 50), world: (min: (0, 0), max: (1000, 1000)),
              uavs: [(id: 3, start: (x: 500, y: 500), goal: (x: 900, y: 900), planner: {planner}),
                     (id: 4, start: (x: 100, y: 100), goal: (x: 900, y: 100), planner: Direct())])"
        )
    }

    #[test]
    fn a_planner_added_by_one_line_is_chosen_validated_planned_and_measured() {
        let src = Source::from_text("circler.ron", scenario("TestCircler(turn_rate: 0.2)")).expect("valid scenario");
        let result = simulate(&src, &RunOptions::default(), &mut |_, _| {}).expect("runs");
        let uav = result.report.uavs.iter().find(|u| u.id == 3).expect("UAV 3");
        assert_eq!(uav.planner, "test_circler");
        let planned = result.report.planner_metrics.iter().find(|m| m.uav_id == 3 && m.name == "planned_ticks");
        assert_eq!(planned.map(|m| m.value), Some(50.0), "its measure system ran after all 50 plan steps");
        assert!(result.report.planner_metrics.iter().all(|m| m.uav_id == 3), "direct reports no figures");
        assert!(result.replay.is_some_and(|r| !r.is_empty()));

        let bad = Source::from_text("circler.ron", scenario("TestCircler(turn_rate: 3)")).expect_err("out of range");
        assert!(bad.report().contains("uavs[0].planner.TestCircler.turn_rate"), "{}", bad.report());
    }
}
