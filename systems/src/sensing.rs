//! Sensing: range discs, radar (paper 004 §2.2) and ray fans, read from the obstacle set as
//! the last collide phase left it. Readings are components on the sensor entities; a
//! planner reads only what its UAV's sensors report unless its paper assumes a known map.

use bevy_ecs::hierarchy::ChildOf;
use bevy_ecs::prelude::*;
use glam::DVec2;
use sortie_engine::components::*;

use crate::physics::{NearbyObstacles, PhysicsWorld};

/// Paper 004 §2.2.1, direct form: a return at range d and azimuth α (clockwise from the
/// heading β) lies at `position + d·(cos γ, sin γ)` with γ = β − α (eq. 2.8). Eqs. 2.4–2.10
/// reach the same point through a dot product; `radar_return_matches_paper_004_eq_2_10`
/// checks the two agree.
pub fn radar_target_world(position: DVec2, heading_rad: f64, r: RadarReturn) -> DVec2 {
    position + beam_direction(heading_rad, r.azimuth_rad) * r.range_m
}

/// Range-disc sensing: every obstacle within range, sorted by id.
pub fn sense_range_discs(
    physics: Res<PhysicsWorld>,
    uavs: Query<(&Pose, &PreviousPose, &FlightStatus, &ClearanceBound)>,
    mut sensors: Query<(&RangeDisc, &ChildOf, &mut RangeReading, &mut NearbyObstacles)>,
) {
    let q = physics.obstacles();
    for (disc, parent, mut reading, mut nearby) in &mut sensors {
        reading.detections.clear();
        let Ok((pose, prev, FlightStatus::Flying, clearance)) = uavs.get(parent.parent()) else {
            continue;
        };
        // Nothing within range: the UAV's clearance bound already proves it.
        if clearance.clears(pose.position, disc.range_m) {
            continue;
        }
        // Into the reading's own buffer (no vector per UAV and tick), then by id as `within`;
        // through the sensor's nearby obstacles, sized from the UAV's last move.
        let step = pose.position.distance(prev.0.position);
        let detections = &mut reading.detections;
        q.each_within_tracked(pose.position, disc.range_m, step, &mut nearby, |obstacle_id, distance_m, closest| {
            detections.push(ObstacleDetection { obstacle_id, distance_m, closest });
        });
        reading.detections.sort_by_key(|d| d.obstacle_id);
    }
}

/// Radar sensing: one ray per beam; each hit is a return (range, azimuth).
pub fn cast_radar(
    physics: Res<PhysicsWorld>,
    uavs: Query<(&Pose, &FlightStatus)>,
    mut sensors: Query<(&Radar, &ChildOf, &mut RadarScan)>,
) {
    let q = physics.obstacles();
    for (radar, parent, mut scan) in &mut sensors {
        scan.returns.clear();
        let Ok((pose, FlightStatus::Flying)) = uavs.get(parent.parent()) else {
            continue;
        };
        for i in 0..radar.beams {
            let azimuth_rad = beam_azimuth(i, radar.beams, radar.fov_rad);
            let dir = beam_direction(pose.heading_rad, azimuth_rad);
            if let Some((_, range_m)) = q.cast_ray(pose.position, dir, radar.range_m) {
                scan.returns.push(RadarReturn { range_m, azimuth_rad });
            }
        }
    }
}

/// Ray-fan sensing: one range per ray, the full range where nothing is hit.
pub fn cast_ray_fans(
    physics: Res<PhysicsWorld>,
    uavs: Query<(&Pose, &FlightStatus)>,
    mut sensors: Query<(&RayFan, &ChildOf, &mut RayFanScan)>,
) {
    let q = physics.obstacles();
    for (fan, parent, mut scan) in &mut sensors {
        scan.ranges_m.clear();
        let Ok((pose, FlightStatus::Flying)) = uavs.get(parent.parent()) else {
            continue;
        };
        scan.ranges_m.extend((0..fan.rays).map(|i| {
            let dir = beam_direction(pose.heading_rad, beam_azimuth(i, fan.rays, fan.fov_rad));
            q.cast_ray(pose.position, dir, fan.range_m).map_or(fan.range_m, |(_, d)| d)
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Paper 004 eqs. 2.8–2.10 as written: v_x = d cos α / (cos β + tan γ sin β),
    /// v_y = v_x tan γ, γ = β − α. The direct rotation must give the same point.
    #[test]
    fn radar_return_matches_paper_004_eq_2_10() {
        for &(beta, alpha, d) in &[(0.3, 0.2, 50.0), (1.0, -0.4, 12.0), (-2.0, 0.7, 80.0), (2.5, 0.1, 5.0)] {
            let gamma: f64 = beta - alpha;
            let vx = d * libm::cos(alpha) / (libm::cos(beta) + libm::tan(gamma) * libm::sin(beta));
            let vy = vx * libm::tan(gamma);
            let p = radar_target_world(DVec2::new(3.0, -4.0), beta, RadarReturn { range_m: d, azimuth_rad: alpha });
            assert!((p - DVec2::new(3.0 + vx, -4.0 + vy)).length() < 1e-9, "β={beta} α={alpha}");
        }
    }

    #[test]
    fn beams_span_the_field_of_view_left_to_right() {
        assert_eq!(beam_azimuth(0, 1, 1.0), 0.0);
        assert!((beam_azimuth(0, 3, 1.0) + 0.5).abs() < 1e-15);
        assert!((beam_azimuth(2, 3, 1.0) - 0.5).abs() < 1e-15);
        // Negative azimuth = left of the heading = counter-clockwise.
        let left = beam_direction(0.0, -0.5);
        assert!(left.y > 0.0);
    }
}
