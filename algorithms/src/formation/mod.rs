//! Formation flight shared by the planners that fly together (paper 004 today; paper 003's
//! leader-follower next): §3.2 packets with checked decoding, FloodMax election with Table
//! 3.1's state machine, and formation offsets and slots (§2.4). Pure: no bevy; the radio
//! service (`comms`) carries the bytes.

pub mod election;
pub mod offsets;
pub mod packet;

pub use election::{FloodMax, FormationEvent, FormationState, Role, transition};
pub use offsets::{leg_heading, offset_in_leader_frame, slot};
pub use packet::{BROADCAST, Packet};
