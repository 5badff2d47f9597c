//! The ECS wrapper of `direct`.

use bevy_ecs::prelude::*;
use sortie_engine::components::{ControlCommand, FlightStatus, Goal, PlannedPath, Pose, StartPose};
use sortie_engine::scenario::{Issues, Scenario, UavSpec};

use crate::planners::{Planner, PlannerBuilder, PlannerConfig, check_cruise_speed};

use super::{DirectParams, direct_command};

/// Marks a UAV flown by `direct`, with its parameters.
#[derive(Component, Debug, Clone)]
pub struct DirectPlanner(pub DirectParams);

/// Bake: the intended path is the straight line to the goal.
pub fn bake_direct(mut q: Query<(&StartPose, &Goal, &mut PlannedPath), With<DirectPlanner>>) {
    for (start, goal, mut path) in &mut q {
        path.replace(vec![start.0.position, goal.position]);
    }
}

/// Plan phase: one command per flying UAV.
pub fn plan_direct(mut q: Query<(&DirectPlanner, &Pose, &Goal, &FlightStatus, &mut ControlCommand)>) {
    for (planner, pose, goal, status, mut cmd) in &mut q {
        if *status == FlightStatus::Flying {
            *cmd = direct_command(*pose, goal.position, &planner.0);
        }
    }
}

/// The `direct` planner in the registry.
pub struct Direct;

impl Planner for Direct {
    const NAME: &'static str = "direct";
    type Params = DirectParams;

    fn validate(params: &DirectParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    fn validate_uav(
        params: &DirectParams,
        _scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        check_cruise_speed(&format!("{path}.planner.Direct.cruise_speed"), params.cruise_speed, uav, issues);
    }

    fn attach(params: &DirectParams, uav: &mut EntityWorldMut) {
        uav.insert(DirectPlanner(params.clone()));
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.bake(bake_direct).plan(plan_direct);
    }
}
