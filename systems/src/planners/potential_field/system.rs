//! The ECS wrapper of `potential_field`: each tick, the UAV's sensor returns become obstacle
//! points (the nearest point of each run of consecutive hits, or each obstacle a range disc
//! reports), the forces are summed and the UAV turns toward the resultant at cruise speed.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;
use sortie_engine::metrics::{MetricDecl, PlannerMetrics};
use sortie_engine::replay::Channel;
use sortie_engine::replay::foxglove::{Color, KeyValuePair, LinePrimitive, LineType, SceneEntity, SceneUpdate};
use sortie_engine::replay::record::{ReplayBuffer, WORLD_FRAME};
use sortie_engine::scenario::{Budget, Issues, Scenario, SensorSpec, UavSpec};

use super::PotentialFieldParams;
use super::core::{Forces, forces, nearest_per_run};
use crate::kinematics::wrap_angle;
use crate::planners::{FleetMember, Planner, PlannerBuilder, PlannerConfig, check_cruise_speed};

/// The planner's name in reports, events and metrics.
pub const NAME: &str = "potential_field";

/// `/potential_field/forces`: each UAV's attraction (green), repulsion (red) and resultant
/// (yellow) as lines from the UAV, at the recording rate.
pub const FORCES: Channel = Channel::scene("/potential_field/forces");

/// Force terms a run evaluates: UAVs × ticks × (rays, beams and range-disc obstacles).
pub const FORCE_TERMS: Budget = Budget {
    name: "potential_field.force_terms",
    unit: "force terms (potential_field UAVs × max_ticks × (rays + beams + obstacles per range disc))",
    limit: 200_000_000,
    doc: "repulsion terms of the run (each a few ns: about a second at the limit)",
};

/// A resultant smaller than this share of the attraction is a stall: a local minimum of the
/// potential, where attraction and repulsion cancel.
const STALL_SHARE: f64 = 0.05;

/// The figures it reports.
const FIGURES: [MetricDecl; 3] = [
    MetricDecl::new("stall_ticks", "", "ticks in flight whose resultant force was under 5 % of the attraction (a local minimum)")
        .lower()
        .sum()
        .flight(),
    MetricDecl::new("repelled_ticks", "", "ticks in flight with an obstacle within the influence distance").flight(),
    MetricDecl::new("peak_repulsion_ratio", "", "largest |F_rep| / |F_att| of the flight").max().flight(),
];

/// A UAV flown by `potential_field`: its parameters, the forces of its last tick, figures.
#[derive(Component, Debug, Clone)]
pub struct PotentialFieldPlanner {
    pub params: PotentialFieldParams,
    pub last: Forces,
    pub turn: TurnAround,
    pub stall_ticks: u64,
    pub repelled_ticks: u64,
    pub peak_repulsion_ratio: f64,
}

/// The obstacle points one UAV's sensors give this tick, sensors in index order.
fn sensed_points(
    pose: Pose,
    children: Option<&Children>,
    sensors: &Query<(&Sensor, Option<&RayFan>, Option<&RayFanScan>, Option<&Radar>, Option<&RadarScan>, Option<&RangeReading>)>,
) -> Vec<DVec2> {
    let mut mounted: Vec<_> = children.into_iter().flatten().filter_map(|c| sensors.get(*c).ok()).collect();
    mounted.sort_by_key(|(s, ..)| s.index);
    let mut points = Vec::new();
    for (_, fan, fan_scan, radar, radar_scan, disc) in mounted {
        if let (Some(fan), Some(scan)) = (fan, fan_scan) {
            let hits = scan.ranges_m.iter().enumerate().map(|(i, &r)| {
                (r < fan.range_m).then(|| {
                    pose.position + beam_direction(pose.heading_rad, beam_azimuth(i as u32, fan.rays, fan.fov_rad)) * r
                })
            });
            points.extend(nearest_per_run(pose.position, hits));
        }
        if let (Some(radar), Some(scan)) = (radar, radar_scan) {
            // Returns are hits only: a gap of more than one beam between azimuths ends a run.
            let spacing = if radar.beams > 1 { radar.fov_rad / f64::from(radar.beams - 1) } else { f64::INFINITY };
            let mut hits = Vec::with_capacity(scan.returns.len() * 2);
            let mut last: Option<f64> = None;
            for r in &scan.returns {
                if last.is_some_and(|a| (r.azimuth_rad - a).abs() > 1.5 * spacing) {
                    hits.push(None);
                }
                hits.push(Some(crate::sensing::radar_target_world(pose.position, pose.heading_rad, *r)));
                last = Some(r.azimuth_rad);
            }
            points.extend(nearest_per_run(pose.position, hits));
        }
        if let Some(reading) = disc {
            points.extend(reading.detections.iter().map(|d| d.closest));
        }
    }
    points
}

/// Which way a UAV turns while the resultant points behind it. An obstacle dead ahead pushes
/// the resultant to within a hair of ±π, where its sign flips with every small change and a
/// pure heading rule chatters left and right into the obstacle (a UAV cannot stop and turn on
/// the spot as Khatib's robot can): past 3π/4 the side chosen on entering is kept until the
/// resultant is ahead again (within π/2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TurnAround {
    side: Option<f64>,
}

impl TurnAround {
    /// The heading error to steer by, given the error to the resultant.
    pub fn steer(&mut self, error: f64) -> f64 {
        let behind = 0.75 * std::f64::consts::PI;
        match self.side {
            Some(side) if error.abs() >= std::f64::consts::FRAC_PI_2 => side * error.abs(),
            _ if error.abs() > behind => {
                let side = if error < 0.0 { -1.0 } else { 1.0 };
                self.side = Some(side);
                side * error.abs()
            }
            _ => {
                self.side = None;
                error
            }
        }
    }
}

/// Plan phase: the forces on every flying UAV and the command toward their resultant.
pub fn plan_potential_field(
    sensors: Query<(&Sensor, Option<&RayFan>, Option<&RayFanScan>, Option<&Radar>, Option<&RadarScan>, Option<&RangeReading>)>,
    mut q: Query<(&Uav, &Pose, &Goal, &FlightStatus, Option<&Children>, &mut PotentialFieldPlanner, &mut ControlCommand)>,
) {
    for (uav, pose, goal, status, children, mut planner, mut cmd) in &mut q {
        if *status != FlightStatus::Flying {
            continue;
        }
        let points = sensed_points(*pose, children, &sensors);
        let f = forces(pose.position, goal.position, &points, uav.radius, &planner.params);
        let resultant = f.resultant();
        let raw = if resultant == DVec2::ZERO {
            0.0
        } else {
            wrap_angle(libm::atan2(resultant.y, resultant.x) - pose.heading_rad)
        };
        let error = planner.turn.steer(raw);
        // The force is Khatib's acceleration command: its heading sets the turn, its component
        // along the heading the speed (cruise when it points ahead, the UAV's minimum — the
        // control phase clamps — when it points behind: a fixed-wing UAV cannot stop).
        let along = libm::cos(error).max(0.0);
        *cmd = ControlCommand {
            speed_mps: planner.params.cruise_speed * along,
            turn_rate_radps: planner.params.heading_gain * error,
        };
        let p = &mut *planner;
        let attraction = f.attraction.length();
        if f.repulsion != DVec2::ZERO {
            p.repelled_ticks += 1;
            if attraction > 0.0 {
                p.peak_repulsion_ratio = p.peak_repulsion_ratio.max(f.repulsion.length() / attraction);
            }
        }
        if attraction > 0.0 && resultant.length() < STALL_SHARE * attraction {
            p.stall_ticks += 1;
        }
        p.last = f;
    }
}

/// Measure phase: the figures of every UAV.
pub fn measure_potential_field(mut metrics: ResMut<PlannerMetrics>, q: Query<(&Uav, &PotentialFieldPlanner)>) {
    for (uav, p) in &q {
        metrics.set(uav.id, "stall_ticks", p.stall_ticks as f64);
        metrics.set(uav.id, "repelled_ticks", p.repelled_ticks as f64);
        metrics.set(uav.id, "peak_repulsion_ratio", p.peak_repulsion_ratio);
    }
}

const ATTRACTION: Color = Color::rgba(0.2, 0.85, 0.3, 0.9);
const REPULSION: Color = Color::rgba(0.95, 0.25, 0.2, 0.9);
const RESULTANT: Color = Color::rgba(1.0, 0.8, 0.1, 1.0);
/// The attraction is drawn this long; the other forces in proportion (at most 3×), m.
const DRAWN_ATTRACTION_M: f64 = 30.0;

/// Record phase, at the recording rate: the forces of every flying UAV (`forces/<uav>`,
/// replaced each time).
pub fn record_forces(mut buffer: ResMut<ReplayBuffer>, q: Query<(&Uav, &Pose, &FlightStatus, &PotentialFieldPlanner)>) {
    let now = buffer.now();
    if !now.on_rate {
        return;
    }
    let mut fleet: Vec<_> = q.iter().filter(|(.., s, _)| **s == FlightStatus::Flying).collect();
    if fleet.is_empty() {
        return;
    }
    fleet.sort_by_key(|(u, ..)| u.id);
    let mut update = SceneUpdate::default();
    for (uav, pose, _, p) in fleet {
        let scale = DRAWN_ATTRACTION_M / p.last.attraction.length().max(1e-9);
        let mut e = SceneEntity::new(now.time_ns, WORLD_FRAME, format!("forces/{}", uav.id));
        for (force, color) in [(p.last.attraction, ATTRACTION), (p.last.repulsion, REPULSION), (p.last.resultant(), RESULTANT)] {
            let drawn = (force * scale).clamp_length_max(3.0 * DRAWN_ATTRACTION_M);
            e.lines.push(LinePrimitive::planar(LineType::Strip, &[pose.position, pose.position + drawn], 0.3, 2.0, color));
        }
        e.metadata.push(KeyValuePair { key: "uav".to_owned(), value: uav.id.to_string() });
        update.entities.push(e);
    }
    buffer.push_json(FORCES, now.time_ns, &update);
}

/// The `potential_field` planner in the registry.
pub struct PotentialField;

impl Planner for PotentialField {
    const NAME: &'static str = NAME;
    const METRICS: &'static [MetricDecl] = &FIGURES;
    const BUDGETS: &'static [Budget] = &[FORCE_TERMS];
    const CHANNELS: &'static [Channel] = &[FORCES];
    type Params = PotentialFieldParams;

    fn validate(params: &PotentialFieldParams, path: &str, issues: &mut Issues) {
        params.validate(path, issues);
    }

    /// It flies on what it senses: at least one sensor, and a cruise speed it can fly.
    fn validate_uav(
        params: &PotentialFieldParams,
        _scenario: &Scenario<PlannerConfig>,
        uav: &UavSpec<PlannerConfig>,
        path: &str,
        issues: &mut Issues,
    ) {
        check_cruise_speed(&format!("{path}.planner.PotentialField.cruise_speed"), params.cruise_speed, uav, issues);
        if uav.sensors.is_empty() {
            issues.push(
                format!("{path}.sensors"),
                "expected a sensor for potential_field to feel obstacles with (e.g. RayFan(range: 100, fov: 3.1416, rays: 31))",
            );
        }
    }

    /// The run's force terms within [`FORCE_TERMS`].
    fn validate_fleet(fleet: &[FleetMember<PotentialFieldParams>], scenario: &Scenario<PlannerConfig>, issues: &mut Issues) {
        let obstacles = scenario.obstacles.len() as f64 + scenario.random_obstacles.as_ref().map_or(0.0, |r| f64::from(r.count));
        let per_tick: f64 = fleet
            .iter()
            .flat_map(|m| m.uav.sensors.iter())
            .map(|s| match *s {
                SensorSpec::RayFan { rays, .. } => f64::from(rays),
                SensorSpec::Radar { beams, .. } => f64::from(beams),
                SensorSpec::RangeDisc { .. } => obstacles,
            })
            .sum();
        let terms = per_tick * scenario.end.max_ticks as f64;
        issues.within_budget(&format!("{}.planner.PotentialField", fleet[0].path()), &FORCE_TERMS, terms);
    }

    fn attach(params: &PotentialFieldParams, uav: &mut EntityWorldMut) {
        uav.insert(PotentialFieldPlanner {
            params: params.clone(),
            last: Forces::default(),
            turn: TurnAround::default(),
            stall_ticks: 0,
            repelled_ticks: 0,
            peak_repulsion_ratio: 0.0,
        });
    }

    fn build(builder: &mut PlannerBuilder) {
        builder.plan(plan_potential_field).measure(measure_potential_field).record(record_forces);
    }
}

#[cfg(test)]
mod tests {
    use super::TurnAround;
    use crate::{RunOptions, Source, simulate};

    #[test]
    fn turning_around_keeps_its_side_until_the_resultant_is_ahead_again() {
        let mut t = TurnAround::default();
        assert_eq!(t.steer(0.3), 0.3);
        assert_eq!(t.steer(3.1), 3.1, "behind: left, as it came");
        assert_eq!(t.steer(-3.1), 3.1, "the sign flipped at ±π: still left");
        assert_eq!(t.steer(-2.0), 2.0, "still behind");
        assert_eq!(t.steer(-1.0), -1.0, "ahead again: the rule is plain again");
    }

    fn scenario(planner: &str, sensors: &str) -> String {
        format!(
            r#"(name: "pf", seed: 1, dt: 0.1, end: (max_ticks: 900), world: (min: (0, 0), max: (600, 300)),
                obstacles: [Circle(center: (300, 150), radius: 30)],
                uavs: [(id: 1, start: (x: 30, y: 152, heading: 0), goal: (x: 570, y: 150), sensors: [{sensors}],
                        planner: {planner})])"#
        )
    }

    /// A circle straight on the line to the goal: `direct` hits it, the potential field flies
    /// round it and arrives.
    #[test]
    fn it_flies_round_an_obstacle_that_direct_hits() {
        let sensors = "RayFan(range: 100, fov: 3.1416, rays: 31)";
        let run = |planner: &str| {
            let src = Source::from_text("pf.ron", scenario(planner, sensors)).expect("valid scenario");
            simulate(&src, &RunOptions { record: false, ..RunOptions::default() }, &mut |_, _| {}).expect("runs").report
        };
        let direct = run("Direct(cruise_speed: 20)");
        assert_eq!(direct.uavs[0].metrics.crashes, 1, "the floor crashes");
        let pf = run("PotentialField()");
        assert!(pf.uavs[0].arrived, "{:?}", pf.uavs[0]);
        assert_eq!(pf.uavs[0].metrics.crashes, 0);
        let figure =
            |name: &str| pf.planner_metrics.iter().find(|m| m.name == name).map(|m| m.value).expect("figure set");
        assert!(figure("repelled_ticks") > 0.0 && figure("peak_repulsion_ratio") > 0.0);
    }

    #[test]
    fn a_uav_without_sensors_or_past_the_budget_is_refused() {
        let bad = Source::from_text("pf.ron", scenario("PotentialField()", "")).expect_err("no sensor");
        assert!(bad.report().contains("uavs[0].sensors"), "{}", bad.report());
        let huge = scenario("PotentialField()", "RayFan(range: 100, fov: 3.1416, rays: 100000)")
            .replace("max_ticks: 900", "max_ticks: 1000000");
        let bad = Source::from_text("pf.ron", huge).expect_err("past the budget");
        assert!(bad.report().contains("force terms"), "{}", bad.report());
    }
}
