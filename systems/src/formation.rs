//! Formation flight (paper 004 §3.2 and §2.4): `sortie_algorithms::formation`'s packets,
//! FloodMax election and offsets, re-exported, with the offset taken from the engine's
//! [`Pose`]. No bevy; the radio service (`comms`) carries the bytes.

use glam::DVec2;
use sortie_engine::components::Pose;

pub use sortie_algorithms::formation::{
    BROADCAST, FloodMax, FormationEvent, FormationState, Packet, Role, election, leg_heading, offsets, packet, slot,
    transition,
};

/// A follower's offset in the leader's frame, from the initial positions: the leader's
/// initial heading is the formation's forward axis (§2.4.1).
pub fn offset_in_leader_frame(leader: Pose, follower: DVec2) -> DVec2 {
    offsets::offset_in_leader_frame(leader.position, leader.heading_rad, follower)
}
