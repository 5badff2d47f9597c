//! Dynamics: the per-tick limit clamp and the integrate phase (the unicycle step itself is
//! in `kinematics`, bevy-free, for planner cores to share).

use bevy_ecs::prelude::*;
use sortie_engine::components::{
    Control, ControlCommand, Fault, FaultKind, FlightStatus, Limits, Pose, PoseOverride, PreviousPose, SimClock, Uav,
};

use crate::kinematics::{unicycle_step, wrap_angle};

/// Clamps a command to the limits: speed to [v_min, v_max] and by the acceleration limit
/// from the previous control; turn rate by its rate limit and then by ω_max at the new speed
/// (which includes the bank-angle bound when one is given).
pub fn clamp_command(cmd: ControlCommand, prev: Control, limits: &Limits, dt_s: f64) -> Control {
    let l = &limits.0;
    let dv = l.accel_max * dt_s;
    let speed = cmd
        .speed_mps
        .clamp(l.speed_min, l.speed_max)
        .clamp(prev.speed_mps - dv, prev.speed_mps + dv)
        .clamp(l.speed_min, l.speed_max);
    let dw = l.turn_accel_max * dt_s;
    let w_max = limits.turn_rate_max_at(speed);
    let turn = cmd.turn_rate_radps.clamp(prev.turn_rate_radps - dw, prev.turn_rate_radps + dw).clamp(-w_max, w_max);
    Control { speed_mps: speed, turn_rate_radps: turn }
}

/// Control phase: command → applied control, within the limits.
pub fn apply_limits(
    clock: Res<SimClock>,
    mut q: Query<(&ControlCommand, &Limits, &FlightStatus, Option<&PoseOverride>, &mut Control)>,
) {
    let dt = clock.dt_s();
    for (cmd, limits, status, pinned, mut control) in &mut q {
        if *status == FlightStatus::Flying && pinned.is_some_and(|p| p.0.is_some()) {
            // A curve follower: the pose comes from the curve, the command reports it.
            *control = Control { speed_mps: cmd.speed_mps, turn_rate_radps: cmd.turn_rate_radps };
        } else if *status == FlightStatus::Flying {
            *control = clamp_command(*cmd, *control, limits, dt);
        } else {
            *control = Control::default();
        }
    }
}

/// Integrate phase: advances every flying UAV by one step. A non-finite pose raises a fault
/// that stops the run (the replay is then not marked complete).
pub fn integrate_unicycle(
    clock: Res<SimClock>,
    mut fault: ResMut<Fault>,
    mut q: Query<(&Uav, &Control, &FlightStatus, &mut Pose, &mut PreviousPose, Option<&mut PoseOverride>)>,
) {
    let dt = clock.dt_s();
    // The lowest UAV id is reported, whatever order the query yields.
    let mut bad: Option<(u32, &'static str)> = None;
    let mut report = |id: u32, what: &'static str| bad = Some(bad.map_or((id, what), |b| b.min((id, what))));
    for (uav, control, status, mut pose, mut prev, pinned) in &mut q {
        prev.0 = *pose;
        let pinned = pinned.and_then(|mut p| p.0.take());
        if *status != FlightStatus::Flying {
            continue;
        }
        if let Some(next) = pinned {
            if next.position.is_finite() && next.heading_rad.is_finite() {
                *pose = Pose { position: next.position, heading_rad: wrap_angle(next.heading_rad) };
            } else {
                report(uav.id, "pose");
            }
            continue;
        }
        if !(control.speed_mps.is_finite() && control.turn_rate_radps.is_finite()) {
            report(uav.id, "control");
            continue;
        }
        let next = unicycle_step(*pose, *control, dt);
        if !(next.position.is_finite() && next.heading_rad.is_finite()) {
            report(uav.id, "pose");
            continue;
        }
        *pose = next;
    }
    if let Some((uav_id, quantity)) = bad {
        fault.raise(FaultKind::NonFinite { tick: clock.tick, uav_id, quantity });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sortie_engine::scenario::LimitsSpec;

    #[test]
    fn clamp_respects_every_limit() {
        let limits = Limits(LimitsSpec::TABLE_6);
        let prev = Control { speed_mps: 20.0, turn_rate_radps: 0.0 };
        let c = clamp_command(ControlCommand { speed_mps: 100.0, turn_rate_radps: 5.0 }, prev, &limits, 0.1);
        assert_eq!(c.speed_mps, 22.0); // +a_max·dt
        assert!((c.turn_rate_radps - 0.03).abs() < 1e-15); // +α_max·dt
        let c = clamp_command(
            ControlCommand { speed_mps: 0.0, turn_rate_radps: 0.0 },
            Control { speed_mps: 11.0, turn_rate_radps: 0.6 },
            &limits,
            0.1,
        );
        assert_eq!(c.speed_mps, 10.0); // v_min wins over the deceleration allowance
        assert!((c.turn_rate_radps - 0.57).abs() < 1e-12);
    }

    /// Paper 000 §2: with a bank limit, ω ≤ g·tan θ_max / v.
    #[test]
    fn bank_angle_bounds_turn_rate() {
        let limits = Limits(LimitsSpec { bank_max: Some(0.5), turn_rate_max: 10.0, ..LimitsSpec::default() });
        let w = limits.turn_rate_max_at(40.0);
        assert!((w - Limits::G * libm::tan(0.5) / 40.0).abs() < 1e-15);
        assert!((limits.min_turn_radius_at(40.0) - 40.0 / w).abs() < 1e-12);
    }
}

#[cfg(test)]
mod system_tests {
    use bevy_ecs::prelude::*;
    use bevy_ecs::system::RunSystemOnce;
    use sortie_engine::scenario::LimitsSpec;

    use super::*;
    use glam::DVec2;

    /// A non-finite control raises a named fault instead of spreading NaN into the replay.
    #[test]
    fn non_finite_control_raises_a_fault() {
        let mut world = World::new();
        world.insert_resource(SimClock { tick: 4, dt_ns: 100_000_000 });
        world.insert_resource(Fault::default());
        let pose = Pose { position: DVec2::ZERO, heading_rad: 0.0 };
        world.spawn((
            Uav { id: 9, radius: 1.0 },
            Control { speed_mps: f64::NAN, turn_rate_radps: 0.0 },
            FlightStatus::Flying,
            pose,
            PreviousPose(pose),
            Limits(LimitsSpec::default()),
        ));
        world.run_system_once(integrate_unicycle).unwrap();
        assert_eq!(world.resource::<Fault>().0, Some(FaultKind::NonFinite { tick: 4, uav_id: 9, quantity: "control" }));
        let mut q = world.query::<&Pose>();
        assert_eq!(*q.single(&world).unwrap(), pose, "the pose is left as it was");
    }
}
