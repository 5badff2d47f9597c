//! The radio link between UAVs: what a UAV sends in one tick's plan phase reaches the others
//! in the next tick's communicate phase (one tick of latency). The network is complete and a
//! broadcast medium (paper 004 §3.2, Fig. 3.3): every radio hears every packet and the
//! receiver filters by the header's destination. Packets are raw bytes here; decoding (and
//! dropping what is malformed) is the receiver's job.

use bevy_ecs::prelude::*;
use sortie_engine::components::Uav;

/// A UAV's radio.
#[derive(Component, Debug, Clone, Default)]
pub struct Radio {
    /// Packets delivered this tick: (sender's UAV id, bytes), by sender id then send order.
    pub inbox: Vec<(u32, Vec<u8>)>,
    /// Packets sent this tick, delivered next tick.
    pub outbox: Vec<Vec<u8>>,
    /// A failed receiver: hears nothing (for drop-out scenarios).
    pub deaf: bool,
}

/// Communicate phase: last tick's outboxes become this tick's inboxes.
pub fn deliver_packets(mut radios: Query<(&Uav, &mut Radio)>) {
    let mut sent: Vec<(u32, Vec<Vec<u8>>)> =
        radios.iter_mut().map(|(u, mut r)| (u.id, std::mem::take(&mut r.outbox))).collect();
    sent.sort_by_key(|(id, _)| *id);
    for (uav, mut radio) in &mut radios {
        radio.inbox.clear();
        if radio.deaf {
            continue;
        }
        for (from, packets) in &sent {
            if *from != uav.id {
                radio.inbox.extend(packets.iter().map(|p| (*from, p.clone())));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packets_arrive_next_tick_at_every_other_radio_except_deaf_ones() {
        let mut world = World::new();
        let a = world.spawn((Uav { id: 2, radius: 1.0 }, Radio::default())).id();
        let b = world.spawn((Uav { id: 1, radius: 1.0 }, Radio::default())).id();
        let c = world.spawn((Uav { id: 3, radius: 1.0 }, Radio { deaf: true, ..Default::default() })).id();
        world.get_mut::<Radio>(a).unwrap().outbox.push(vec![1, 2]);
        world.get_mut::<Radio>(b).unwrap().outbox.push(vec![9]);
        world.get_mut::<Radio>(c).unwrap().outbox.push(vec![7]);
        let mut schedule = Schedule::default();
        schedule.add_systems(deliver_packets);
        schedule.run(&mut world);
        assert_eq!(world.get::<Radio>(a).unwrap().inbox, vec![(1, vec![9]), (3, vec![7])]);
        assert_eq!(world.get::<Radio>(b).unwrap().inbox, vec![(2, vec![1, 2]), (3, vec![7])]);
        assert!(world.get::<Radio>(c).unwrap().inbox.is_empty(), "deaf");
        // Nothing sent: next tick's inboxes are empty.
        schedule.run(&mut world);
        assert!(world.get::<Radio>(a).unwrap().inbox.is_empty());
    }
}
