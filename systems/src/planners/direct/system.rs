//! The ECS wrapper of `direct`.

use bevy_ecs::prelude::*;
use sortie_engine::components::{ControlCommand, FlightStatus, Goal, PlannedPath, Pose, StartPose};
use sortie_engine::schedule::{BakeSet, TickSet};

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

pub fn register(tick: &mut Schedule, bake: &mut Schedule, slot: crate::planners::PlannerSlot) {
    bake.add_systems(bake_direct.in_set(BakeSet::Plan).in_set(slot));
    tick.add_systems(plan_direct.in_set(TickSet::Plan).in_set(slot));
}
