//! sortie's own replay messages (schemas `sortie.*`), one definition for the recorder that
//! writes them and the readers (`sortie plot`) that parse them. Foxglove's message types are
//! in [`super::foxglove`]; events are [`crate::events::SimEvent`].

use serde::{Deserialize, Serialize};

use crate::components::FlightStatus;

/// One UAV's state on `/sortie/state` (schema `sortie.UavStates`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UavState {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub turn_rate: f64,
    pub status: FlightStatus,
}

/// The fleet's state after `tick` ticks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UavStates {
    pub tick: u64,
    pub uavs: Vec<UavState>,
}
