//! Leader election and the formation state machine of paper 004 §3: FloodMax (Algorithm 6)
//! and the states of Table 3.1. Pure: the engine's communicate phase carries the messages,
//! one round per tick.

/// Algorithm 6: each node keeps the highest id seen, sends it to its neighbours every round,
/// and after D rounds (the network's diameter) the node whose id is that maximum is leader.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FloodMax {
    pub id: u8,
    pub max_seen: u8,
    pub rounds_done: u32,
    pub diameter: u32,
}

/// The outcome of an election, for one node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Leader,
    Follower { leader: u8 },
}

impl FloodMax {
    pub fn new(id: u8, diameter: u32) -> Self {
        Self { id, max_seen: id, rounds_done: 0, diameter }
    }

    /// What this node sends this round.
    pub fn outgoing(&self) -> u8 {
        self.max_seen
    }

    /// Ends a round with the ids received in it; the role once D rounds are done.
    pub fn finish_round(&mut self, received: &[u8]) -> Option<Role> {
        if let Some(m) = received.iter().max() {
            self.max_seen = self.max_seen.max(*m);
        }
        self.rounds_done += 1;
        self.role()
    }

    pub fn role(&self) -> Option<Role> {
        (self.rounds_done >= self.diameter).then_some(if self.max_seen == self.id {
            Role::Leader
        } else {
            Role::Follower { leader: self.max_seen }
        })
    }
}

/// Table 3.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormationState {
    /// Initialisation (election under way).
    Init,
    /// Main loop, elected leader.
    Run,
    /// Main loop, not the leader, flying to an assigned waypoint.
    FRun,
    /// Not the leader, waiting for the next waypoint.
    FWait,
    /// The goal was reached.
    End,
}

/// What can happen to a UAV in the formation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormationEvent {
    Elected(Role),
    WaypointReceived,
    WaypointReached,
    GoalReached,
    /// A follower has heard nothing from its leader for the timeout and re-elects (sortie's
    /// extension: Table 3.1 has no way back to INIT).
    LeaderLost,
}

/// The transition of Table 3.1's state machine; `None` when the event does not apply in
/// that state (the state stays as it is).
pub fn transition(s: FormationState, e: FormationEvent) -> Option<FormationState> {
    use FormationEvent as E;
    use FormationState as S;
    match (s, e) {
        (S::Init, E::Elected(Role::Leader)) => Some(S::Run),
        (S::Init, E::Elected(Role::Follower { .. })) => Some(S::FWait),
        (S::FWait, E::WaypointReceived) | (S::FRun, E::WaypointReceived) => Some(S::FRun),
        (S::FRun, E::WaypointReached) => Some(S::FWait),
        (S::Run | S::FRun | S::FWait, E::GoalReached) => Some(S::End),
        (S::FRun | S::FWait, E::LeaderLost) => Some(S::Init),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs FloodMax over an adjacency list, one round at a time; `drop` filters messages.
    fn elect(
        ids: &[u8],
        links: &[(usize, usize)],
        diameter: u32,
        drop: impl Fn(usize, usize) -> bool,
    ) -> Vec<Option<Role>> {
        let mut nodes: Vec<FloodMax> = ids.iter().map(|&i| FloodMax::new(i, diameter)).collect();
        let mut roles = vec![None; ids.len()];
        for _ in 0..diameter {
            let sent: Vec<u8> = nodes.iter().map(FloodMax::outgoing).collect();
            for (i, node) in nodes.iter_mut().enumerate() {
                let inbox: Vec<u8> = links
                    .iter()
                    .filter_map(|&(a, b)| {
                        if b == i {
                            Some(a)
                        } else if a == i {
                            Some(b)
                        } else {
                            None
                        }
                    })
                    .filter(|&from| !drop(from, i))
                    .map(|from| sent[from])
                    .collect();
                roles[i] = node.finish_round(&inbox);
            }
        }
        roles
    }

    #[test]
    fn complete_network_elects_the_highest_id_in_one_round() {
        let roles = elect(&[4, 9, 2], &[(0, 1), (0, 2), (1, 2)], 1, |_, _| false);
        assert_eq!(
            roles,
            vec![Some(Role::Follower { leader: 9 }), Some(Role::Leader), Some(Role::Follower { leader: 9 })]
        );
    }

    #[test]
    fn a_line_needs_its_diameter_in_rounds() {
        // 9 — 4 — 2: after one round the far end still thinks 4 is the maximum.
        let early = elect(&[9, 4, 2], &[(0, 1), (1, 2)], 1, |_, _| false);
        assert_eq!(early[2], Some(Role::Follower { leader: 4 }), "one round is not enough for D = 2");
        let roles = elect(&[9, 4, 2], &[(0, 1), (1, 2)], 2, |_, _| false);
        assert_eq!(
            roles,
            vec![Some(Role::Leader), Some(Role::Follower { leader: 9 }), Some(Role::Follower { leader: 9 })]
        );
    }

    #[test]
    fn a_node_cut_off_from_the_leader_elects_itself() {
        // Every message to node 2 is lost: it never hears 9 and becomes a (wrong) leader,
        // which the formation layer must treat as "no leader heard" (issue 5, done-means 5).
        let roles = elect(&[4, 9, 2], &[(0, 1), (0, 2), (1, 2)], 1, |_, to| to == 2);
        assert_eq!(roles[2], Some(Role::Leader));
    }

    #[test]
    fn state_machine_follows_table_3_1() {
        use FormationEvent as E;
        use FormationState as S;
        assert_eq!(transition(S::Init, E::Elected(Role::Leader)), Some(S::Run));
        assert_eq!(transition(S::Init, E::Elected(Role::Follower { leader: 9 })), Some(S::FWait));
        assert_eq!(transition(S::FWait, E::WaypointReceived), Some(S::FRun));
        assert_eq!(transition(S::FRun, E::WaypointReached), Some(S::FWait));
        assert_eq!(transition(S::Run, E::GoalReached), Some(S::End));
        assert_eq!(transition(S::End, E::WaypointReceived), None);
        assert_eq!(transition(S::Run, E::WaypointReached), None);
        assert_eq!(transition(S::FRun, E::LeaderLost), Some(S::Init));
        assert_eq!(transition(S::Run, E::LeaderLost), None, "a leader has no leader to lose");
    }
}
