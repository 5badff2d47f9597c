//! Paper 003's decision at one planning event, pure: the conditions b₁–b₃, the decision
//! rule set of Table I, the two-level leader-follower model (eqs. 5–16) solved by Steps 2–8,
//! and the M2 baseline's greedy fixed-interval turn.
//!
//! Frame: sortie's headings are anticlockwise from +x; the paper's are clockwise from north.
//! Eq. (5)'s η_{k+1} = θ_k + ωt − (bearing of the target from w_{k+1}) is taken with the
//! bearing from `atan2` (the printed `arccos` loses the side), and eq. (6)'s waypoint is
//! [`arc_end`].

use glam::DVec2;
use sortie_algorithms::Disc;
use sortie_engine::components::Pose;

use super::params::{COST_FIELD_SIDES, FOLLOW_LOOKAHEAD, FollowSide, Greedy, LeaderFollowerParams, M1Model, STRAIGHT_OUT_LEGS, TURN_HARD_STEPS};
use crate::kinematics::{arc_end, arc_through, heading_error_to};
use crate::regions::CostToGo;
use crate::risk::{RiskModel, Threat};

/// What a UAV knows and may do at a planning event.
#[derive(Debug, Clone)]
pub struct Setup {
    /// v, m/s.
    pub v: f64,
    /// The largest yaw rate (Ω for M1, the baseline's for M2), rad/s.
    pub omega_max: f64,
    /// ρ.
    pub rho: f64,
    /// R, m.
    pub sensor_range: f64,
    /// Step 2's (ω_i), ascending.
    pub yaw_rates: Vec<f64>,
    /// Step 2's (t_i), ascending; the last is R/v for M1, the interval for M2.
    pub times: Vec<f64>,
    /// Eq. (14) is checked this far apart along an arc, m.
    pub spacing: f64,
    /// The risk the planner plans with (worst case over its errors, and twice the flown
    /// path's deviation from the planned arc, so a waypoint chosen at the edge of what is
    /// admissible is still admissible from where the UAV actually arrives).
    pub model: RiskModel,
    /// The same with the deviation counted once: what the fallback scores its arcs with.
    pub fallback_model: RiskModel,
    /// What M2's greedy step minimises.
    pub greedy: Greedy,
    /// Which way the escaping M2 follows round.
    pub follow_side: FollowSide,
    /// M1's scoring: ours or the paper's eqs. (5)–(6) as printed.
    pub m1_model: M1Model,
    /// The work done so far, in [`LeaderFollowerParams::event_work`]'s units (risk terms,
    /// cost-to-go corner visits): the measured counter `check`'s estimate is tested against.
    pub work: WorkCounter,
}

/// A count of work units that `&self` methods add to (atomic, so a `Setup` stays `Sync`
/// inside a component; it is never part of the simulation's state).
#[derive(Debug, Default)]
pub struct WorkCounter(std::sync::atomic::AtomicU64);

impl Clone for WorkCounter {
    fn clone(&self) -> Self {
        Self(std::sync::atomic::AtomicU64::new(self.get()))
    }
}

impl WorkCounter {
    pub fn get(&self) -> u64 {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn add(&self, units: u64) {
        self.0.fetch_add(units, std::sync::atomic::Ordering::Relaxed);
    }
}

/// The UAV at a planning event: its pose, the target and the threats it knows.
#[derive(Debug, Clone, Copy)]
pub struct Situation<'a> {
    pub pose: Pose,
    pub target: DVec2,
    pub threats: &'a [Threat],
}

/// Which line of Table I (or which fallback) made the decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Line {
    /// b₁ ∧ b₃ (lines 1, and 1's b₂ = false twin): the one-shot arc to the target.
    OneShot,
    /// b₁ ∧ b₂ ∧ ¬b₃, or ¬b₁ ∧ b₂: the full leader-follower solve (Steps 4–7).
    LeaderFollower,
    /// b₁ ∧ ¬b₂ ∧ ¬b₃: turn at ±Ω toward the target (or, with the target inside that turn's
    /// circle, a straight leg out of it first).
    TurnHard,
    /// ¬b₁ ∧ ¬b₂: t = R/v, the leader picks ω.
    LongestLeg,
    /// M2: the greedy fixed-interval turn.
    Greedy,
    /// M2 ([`Greedy::Escape`]): a boundary-following turn out of a dead end.
    Follow,
    /// Nothing admissible: loiter if that is admissible, else the least risky short arc.
    NoAdmissible,
}

impl Line {
    pub const ALL: [Line; 7] =
        [Line::OneShot, Line::LeaderFollower, Line::TurnHard, Line::LongestLeg, Line::Greedy, Line::Follow, Line::NoAdmissible];

    /// The metric that counts decisions of this line.
    pub fn metric(self) -> &'static str {
        match self {
            Line::OneShot => "line_one_shot",
            Line::LeaderFollower => "line_leader_follower",
            Line::TurnHard => "line_turn_hard",
            Line::LongestLeg => "line_longest_leg",
            Line::Greedy => "line_greedy",
            Line::Follow => "line_follow",
            Line::NoAdmissible => "no_admissible",
        }
    }
}

/// b₁ (target within R), b₂ (the line to it crosses a known threat: P ≥ ρ somewhere on it),
/// b₃ (the constant-rate arc through the target is feasible), and that arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    pub b1: bool,
    pub b2: bool,
    pub b3: bool,
    pub one_shot: Option<(f64, f64)>,
}

/// A decision (ω, t): fly at yaw rate ω for t seconds; the next waypoint is where that ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    pub omega: f64,
    pub t: f64,
    pub line: Line,
}

/// A candidate of the inducible region: (ω_i, t_min) with the leader's |η| and the
/// follower's D at its waypoint.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    omega: f64,
    t: f64,
    eta: f64,
    distance: f64,
    /// Whether the line from the waypoint to the target crosses a known threat (b₂ there).
    blocked: bool,
}

impl Setup {
    /// M1's setup (eqs. 11–13 discretised): ω over [−Ω, Ω], t over (0, R/v].
    pub fn m1(p: &LeaderFollowerParams, sensor_range: f64, flown_error: f64) -> Self {
        let horizon = sensor_range / p.speed;
        let steps = (horizon / p.time_step).ceil().max(1.0) as usize;
        let mut times: Vec<f64> = (1..=steps).map(|i| (i as f64 * p.time_step).min(horizon)).collect();
        times.dedup();
        Self {
            v: p.speed,
            omega_max: p.max_yaw_rate,
            rho: p.risk_threshold,
            sensor_range,
            yaw_rates: yaw_rate_grid(p.max_yaw_rate, p.yaw_rate_steps),
            times,
            spacing: p.sample_spacing,
            model: p.planning_model(2.0 * flown_error),
            fallback_model: p.planning_model(flown_error),
            greedy: p.m2_greedy,
            follow_side: p.m2_follow_side,
            m1_model: p.m1_model,
            work: WorkCounter::default(),
        }
    }

    /// M2's setup: ω over [−Ω₂, Ω₂], t = the interval.
    pub fn m2(p: &LeaderFollowerParams, sensor_range: f64, flown_error: f64) -> Self {
        Self {
            omega_max: p.m2_max_yaw_rate,
            yaw_rates: yaw_rate_grid(p.m2_max_yaw_rate, p.yaw_rate_steps),
            times: vec![p.interval],
            ..Self::m1(p, sensor_range, flown_error)
        }
    }

    /// Whether the arc (ω) from `pose` stays admissible (P < ρ) from time `t0` to `t1`,
    /// sampled at most `spacing` apart (the start itself excluded: the UAV is already there).
    pub fn arc_clear(&self, threats: &[Threat], pose: Pose, omega: f64, t0: f64, t1: f64) -> bool {
        let n = ((self.v * (t1 - t0) / self.spacing).ceil() as usize).max(1);
        (1..=n).all(|j| {
            let t = t0 + (t1 - t0) * j as f64 / n as f64;
            self.risk(&self.model, threats, arc_end(pose, self.v, omega, t).position) < self.rho
        })
    }

    /// Whether the UAV could circle at ±`omega_max` from `pose` without leaving the admissible
    /// region: a constant-speed UAV must always keep a way to keep flying, so a waypoint is
    /// only feasible if it leaves one (ours; without it the follower's D ends arcs at the
    /// edge of a threat, pointing into it).
    pub fn can_loiter(&self, threats: &[Threat], pose: Pose) -> bool {
        let turn = std::f64::consts::TAU / self.omega_max;
        [self.omega_max, -self.omega_max].iter().any(|&w| self.arc_clear(threats, pose, w, 0.0, turn))
    }

    /// b₁, b₂, b₃ at the UAV's pose.
    pub fn conditions(&self, s: &Situation) -> Conditions {
        let d = s.pose.position.distance(s.target);
        let b1 = d <= self.sensor_range;
        let b2 = self.line_blocked(s.threats, s.pose.position, s.target);
        let one_shot = if b1 { self.one_shot(s) } else { None };
        Conditions { b1, b2, b3: one_shot.is_some(), one_shot }
    }

    /// The constant-rate arc through the target when it is feasible (b₃): |ω| ≤ Ω, t ≤ R/v,
    /// admissible all the way.
    fn one_shot(&self, s: &Situation) -> Option<(f64, f64)> {
        let horizon = self.sensor_range / self.v;
        arc_through(s.pose, self.v, s.target).filter(|&(omega, t)| {
            omega.abs() <= self.omega_max + 1e-12 && t <= horizon + 1e-9 && self.arc_clear(s.threats, s.pose, omega, 0.0, t)
        })
    }

    /// Steps 4–5 for one ω_i: the follower's feasible t (searched ascending; the first t
    /// whose arc leaves the admissible region ends the search), and among them the one with
    /// the least D_{k+1} whose waypoint leaves a way to keep flying. D_{k+1} is eq. (6)'s
    /// distance to the target measured round the known threats ([`CostToGo`]): the straight
    /// distance whenever the line is clear, as printed; behind a threat the straight
    /// distance would pull every arc into the pocket in front of it (ours).
    fn follower(&self, s: &Situation, field: &CostToGo, omega: f64, times: &[f64]) -> Option<Candidate> {
        let mut feasible: Vec<Candidate> = Vec::new();
        let mut reached = 0.0;
        for &t in times.iter().filter(|&&t| (omega * t).abs() <= MAX_TURN) {
            if !self.arc_clear(s.threats, s.pose, omega, reached, t) {
                break;
            }
            reached = t;
            let end = arc_end(s.pose, self.v, omega, t);
            feasible.push(Candidate {
                omega,
                t,
                eta: heading_error_to(end, s.target).abs(),
                distance: match self.m1_model {
                    M1Model::Ours => self.to_go(field, s.threats.len(), end.position),
                    M1Model::PaperLiteral => end.position.distance(s.target),
                },
                blocked: false,
            });
        }
        feasible.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        let mut best = feasible.into_iter().find(|c| self.can_loiter(s.threats, arc_end(s.pose, self.v, c.omega, c.t)))?;
        best.blocked = self.line_blocked(s.threats, arc_end(s.pose, self.v, omega, best.t).position, s.target);
        Some(best)
    }

    /// Steps 6–7: the inducible region over every ω_i with its follower's t_min; the leader
    /// takes the least |η_{k+1}| (eq. 5) among the waypoints from which the line to the
    /// target is clear (b₂ false there, so the next event can fly §III.B's long leg); when
    /// no waypoint has a clear line, the one with the shortest way round the known threats
    /// ([`CostToGo`]). Ties by D, then by |ω|. Both keys before eq. (5) are ours: eq. (5)
    /// alone stops every arc where it points at the target, which in front of a threat is
    /// its edge (and from there the least |η| is a short hook back toward it), and inside a
    /// dead end it points at the dead end's wall.
    fn leader_follower(&self, s: &Situation, times: &[f64]) -> Option<Candidate> {
        let field = self.cost_field(s);
        let region: Vec<Candidate> = self.yaw_rates.iter().filter_map(|&w| self.follower(s, &field, w, times)).collect();
        let literal = self.m1_model == M1Model::PaperLiteral;
        let key = |c: &Candidate| if c.blocked && !literal { (1, c.distance) } else { (0, 0.0) };
        region.into_iter().min_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(a.eta.total_cmp(&b.eta))
                .then(a.distance.total_cmp(&b.distance))
                .then(a.omega.abs().total_cmp(&b.omega.abs()))
        })
    }

    /// The known threats as discs for [`CostToGo`]: each purview grown to where that threat
    /// alone reaches ρ/2 (1 − Step = ρ/2 at d − R = k₁·(1 − ρ)/√(1 − (1 − ρ)²)), so a gap
    /// that two threats' risks close together is closed, plus the planning margin and the
    /// least turning radius v/Ω (a passage the UAV cannot turn round in is no way through);
    /// [`COST_FIELD_SIDES`] corners each.
    pub fn cost_field(&self, s: &Situation) -> CostToGo {
        let grown = self.standoff();
        let discs: Vec<Disc> = s.threats.iter().map(|t| t.disc().grown(grown)).collect();
        let (corners, m) = ((COST_FIELD_SIDES * discs.len()) as u64, discs.len().max(1) as u64);
        self.count((corners + 1) * (corners + 1) * m);
        CostToGo::new(s.target, &discs, COST_FIELD_SIDES)
    }

    /// `field`'s distance from `p`, counting its corner visits.
    fn to_go(&self, field: &CostToGo, threats: usize, p: DVec2) -> f64 {
        self.count((COST_FIELD_SIDES * threats) as u64 + 1);
        field.from(p)
    }

    /// Eq. (4) under `model` at `p`, counting one term per threat.
    fn risk(&self, model: &RiskModel, threats: &[Threat], p: DVec2) -> f64 {
        self.count(threats.len().max(1) as u64);
        model.risk(threats, p)
    }

    fn count(&self, units: u64) {
        self.work.add(units);
    }

    /// Whether P ≥ ρ somewhere on the segment `from` → `to` (sampled `spacing` apart).
    pub fn line_blocked(&self, threats: &[Threat], from: DVec2, to: DVec2) -> bool {
        let n = ((from.distance(to) / self.spacing).ceil() as usize).max(1);
        (1..=n).any(|j| self.risk(&self.model, threats, from.lerp(to, j as f64 / n as f64)) >= self.rho)
    }

    /// M1 at one planning event: Table I's line for (b₁, b₂, b₃), then Steps 3–8.
    ///
    /// Steps 3 and 5 as extracted attach "t = R/v" to b₁ = b₂ = true and "ω = Ω" to
    /// b₁ = b₂ = false, against Table I (line 5: ¬b₁ ∧ ¬b₂ → t = R/v; line 3: b₁ ∧ ¬b₂ ∧ ¬b₃ →
    /// ω = Ω) and the three rules of §III.B; the table is followed. Line 3's t: the turn
    /// stops at the first t after which the one-shot arc is feasible (the rule's stated
    /// intent), else where |η_{k+1}| is least within one turn; its printed follower (least D)
    /// stops the turn with the target abeam, from where the same line repeats the same
    /// circle forever.
    pub fn decide_m1(&self, s: &Situation) -> (Decision, Conditions) {
        let c = self.conditions(s);
        let decision = match (c.b1, c.b2, c.one_shot) {
            (true, _, Some((omega, t))) => Some(Decision { omega, t, line: Line::OneShot }),
            (true, false, None) => self.turn_hard(s).or_else(|| self.straight_out(s)),
            (false, false, _) => {
                let longest = [*self.times.last().unwrap_or(&0.0)];
                self.leader_follower(s, &longest).map(|k| Decision { omega: k.omega, t: k.t, line: Line::LongestLeg })
            }
            _ => None,
        };
        let decision = decision
            .or_else(|| {
                self.leader_follower(s, &self.times).map(|k| Decision { omega: k.omega, t: k.t, line: Line::LeaderFollower })
            })
            .unwrap_or_else(|| self.fallback(s));
        (decision, c)
    }

    /// Line 3: ω = ±Ω toward the target, for the least t (whole seconds, or
    /// [`TURN_HARD_STEPS`] even steps when the turn is longer, up to [`MAX_TURN`] and R/v)
    /// after which the one-shot arc is feasible; `None` when no such t exists.
    fn turn_hard(&self, s: &Situation) -> Option<Decision> {
        let eta = heading_error_to(s.pose, s.target);
        let omega = if eta < 0.0 { -self.omega_max } else { self.omega_max };
        let longest = (MAX_TURN / self.omega_max).min(self.sensor_range / self.v);
        let step = (longest / TURN_HARD_STEPS as f64).max(1.0);
        let mut reached = 0.0;
        for t in (1..=(longest / step).floor() as usize).map(|k| k as f64 * step) {
            if !self.arc_clear(s.threats, s.pose, omega, reached, t) {
                return None;
            }
            reached = t;
            let at_end = Situation { pose: arc_end(s.pose, self.v, omega, t), ..*s };
            if at_end.pose.position.distance(s.target) <= self.sensor_range && self.one_shot(&at_end).is_some() {
                return Some(Decision { omega, t, line: Line::TurnHard });
            }
        }
        None
    }

    /// Line 3 when the target lies inside the hard turn's circle (ours): turning hard toward
    /// it only circles it, and every event then finds no hard turn either (seen: scenario
    /// (V) jittered, seed 16, 270 events round the target at ~925 m, the turning radius
    /// 955 m). Fly straight for the least of [`STRAIGHT_OUT_LEGS`] multiples of 1/Ω (one
    /// turning radius's flight) after which the one-shot arc or the hard turn works, as a
    /// Dubins path leaves a goal inside its turning circle; `None` when none does.
    fn straight_out(&self, s: &Situation) -> Option<Decision> {
        let horizon = self.sensor_range / self.v;
        let mut reached = 0.0;
        for k in 1..=STRAIGHT_OUT_LEGS {
            let t = k as f64 / self.omega_max;
            if t > horizon || !self.arc_clear(s.threats, s.pose, 0.0, reached, t) {
                return None;
            }
            reached = t;
            let at_end = Situation { pose: arc_end(s.pose, self.v, 0.0, t), ..*s };
            if self.one_shot(&at_end).is_some() || self.turn_hard(&at_end).is_some() {
                return Some(Decision { omega: 0.0, t, line: Line::TurnHard });
            }
        }
        None
    }

    /// M2 at one planning event: the one-shot arc when the target is within one interval's
    /// flight, else the admissible turn over the interval that ends nearest the target
    /// ([`Greedy::Distance`]: straight-line distance; [`Greedy::RoundThreats`]: the shortest
    /// way round the known threats), ties by |η|. [`Greedy::Escape`] is the distance-greedy
    /// step with `memory`'s boundary-following escape from dead ends ([`Escape`]).
    pub fn decide_m2(&self, s: &Situation, memory: &mut Escape) -> (Decision, Conditions) {
        let c = self.conditions(s);
        let interval = self.interval();
        if let Some((omega, t)) = c.one_shot.filter(|&(_, t)| t <= interval) {
            return (Decision { omega, t, line: Line::OneShot }, c);
        }
        let admissible: Vec<f64> =
            self.yaw_rates.iter().copied().filter(|&w| self.arc_clear(s.threats, s.pose, w, 0.0, interval)).collect();
        let decision = if self.greedy == Greedy::Escape {
            self.escape(s, &admissible, memory)
        } else {
            self.greedy_turn(s, &admissible, true).map(|omega| Decision { omega, t: interval, line: Line::Greedy })
        };
        (decision.unwrap_or_else(|| self.fallback(s)), c)
    }

    /// M2's interval, s.
    fn interval(&self) -> f64 {
        self.times.first().copied().unwrap_or(1.0)
    }

    /// The admissible ω whose interval ends nearest the target (ties by |η|, then |ω|);
    /// `loiter`: only among ends that leave a way to keep flying ([`Setup::can_loiter`]).
    fn greedy_turn(&self, s: &Situation, admissible: &[f64], loiter: bool) -> Option<f64> {
        let interval = self.interval();
        let field = (self.greedy == Greedy::RoundThreats).then(|| self.cost_field(s));
        admissible
            .iter()
            .map(|&w| {
                let end = arc_end(s.pose, self.v, w, interval);
                let to_go = field.as_ref().map_or_else(|| end.position.distance(s.target), |f| self.to_go(f, s.threats.len(), end.position));
                (w, to_go, heading_error_to(end, s.target).abs(), end)
            })
            .filter(|k| !loiter || self.can_loiter(s.threats, k.3))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)).then(a.0.abs().total_cmp(&b.0.abs())))
            .map(|k| k.0)
    }

    /// [`Greedy::Escape`]: greedy on the distance until [`STALL_EVENTS`] events in a row
    /// bring the UAV no nearer than its best so far by a tenth of an interval's flight (a
    /// dead end); then follow the risk contour round the blocking threats
    /// ([`Setup::follow_turn`]; the threat nearest the line to the target picks the side),
    /// until the UAV is a tenth of an interval's flight nearer the target than where it began
    /// to follow and the greedy step gains again (the leaving rule of Bug2/DistBug,
    /// Lumelsky & Stepanov 1987, Kamon & Rivlin 1997). A follow that comes back to where it
    /// began swaps side; after two swaps it gives up and the greedy step starts over.
    fn escape(&self, s: &Situation, admissible: &[f64], memory: &mut Escape) -> Option<Decision> {
        let interval = self.interval();
        let leg = self.v * interval;
        let here = s.pose.position;
        let d = here.distance(s.target);
        let greedy = self.greedy_turn(s, admissible, true).or_else(|| self.greedy_turn(s, admissible, false));
        let gains = |w: f64| arc_end(s.pose, self.v, w, interval).position.distance(s.target) < d;
        if let Some(f) = memory.follow.as_mut() {
            f.events += 1;
            let mut over = d < f.hit - 0.1 * leg && greedy.is_some_and(gains);
            if !over && f.looped(here, leg) {
                f.swaps += 1;
                f.turn = -f.turn;
                f.trail.clear();
                f.events = 0;
                over = f.swaps > 2;
            }
            f.visit(here);
            if over {
                memory.restart(d);
            }
        } else if d < memory.best - 0.1 * leg {
            memory.restart(d);
        } else {
            memory.stalled += 1;
            if memory.stalled >= STALL_EVENTS {
                memory.follow = Some(Follow { turn: self.follow_side(s), hit: memory.best.min(d), trail: vec![here], events: 0, swaps: 0 });
                memory.episodes += 1;
            }
        }
        match memory.follow.as_ref() {
            Some(f) => self.follow_turn(s, admissible, f.turn).map(|omega| Decision { omega, t: interval, line: Line::Follow }),
            None => greedy.map(|omega| Decision { omega, t: interval, line: Line::Greedy }),
        }
    }

    /// One boundary-following turn: the admissible ω (preferring ends that leave a way to
    /// keep flying) whose heading after the interval is nearest the contour P = ρ/2 of
    /// eq. (4)'s risk (so a gap the threats close together is followed round, not into):
    /// the tangent with the threats on the `turn` side, tilted toward them when the risk
    /// here is below ρ/2 and away when above (up to 60°). Where the risk has no slope to
    /// follow (every threat far), the tangent of the nearest threat's circle at
    /// [`Setup::standoff`] past its purview.
    fn follow_turn(&self, s: &Situation, admissible: &[f64], turn: f64) -> Option<f64> {
        let here = s.pose.position;
        let (toward, tilt) = match self.risk_slope(s.threats, here) {
            Some((risk, up)) => (up, (0.5 * self.rho - risk) / (0.5 * self.rho)),
            None => {
                let clearance = |t: &Threat| t.center.distance(here) - t.purview;
                let Some(nearest) = s.threats.iter().min_by(|a, b| clearance(a).total_cmp(&clearance(b))) else {
                    return self.greedy_turn(s, admissible, false);
                };
                let standoff = self.standoff();
                ((nearest.center - here).normalize_or(DVec2::X), (clearance(nearest) - standoff) / standoff)
            }
        };
        let tilt = tilt.clamp(-1.0, 1.0) * std::f64::consts::FRAC_PI_3;
        // Threats on the left (turn +1): the tangent is `toward` turned clockwise by 90°.
        let tangent = libm::atan2(-turn * toward.x, turn * toward.y);
        let wanted = tangent + turn * tilt;
        let interval = self.interval();
        let off = |w: f64| libm::fabs(sortie_algorithms::kinematics::wrap_angle(s.pose.heading_rad + w * interval - wanted));
        let pick = |keep: bool| {
            admissible
                .iter()
                .copied()
                .filter(|&w| !keep || self.can_loiter(s.threats, arc_end(s.pose, self.v, w, interval)))
                .min_by(|a, b| off(*a).total_cmp(&off(*b)).then(a.abs().total_cmp(&b.abs())))
        };
        pick(true).or_else(|| pick(false))
    }

    /// Eq. (4)'s risk at `p` and the unit direction in which it rises fastest (central
    /// differences [`SLOPE_STEP`] apart), or `None` where it is too flat to have one.
    fn risk_slope(&self, threats: &[Threat], p: DVec2) -> Option<(f64, DVec2)> {
        let at = |q: DVec2| self.risk(&self.model, threats, q);
        let (dx, dy) = (DVec2::X * SLOPE_STEP, DVec2::Y * SLOPE_STEP);
        let slope = DVec2::new(at(p + dx) - at(p - dx), at(p + dy) - at(p - dy)) / (2.0 * SLOPE_STEP);
        // A risk that changes by less than ρ/1000 per kilometre has no contour worth following.
        (slope.length() * 1000.0 > 1e-3 * self.rho).then(|| (at(p), slope.normalize()))
    }

    /// How far past a threat's purview the known threats are kept, m: where that threat alone
    /// reaches ρ/2, plus the planning margin and one least turning radius. What
    /// [`Setup::cost_field`] grows its discs by, and the clearance a boundary follow keeps.
    pub fn standoff(&self) -> f64 {
        let edge = 1.0 - self.rho;
        let beyond = (self.model.outer_softness * edge / libm::sqrt((1.0 - edge * edge).max(1e-12))).max(0.0);
        beyond + self.model.distance_margin + self.v / self.omega_max
    }

    /// Which way a boundary follow turns toward its threats (+1: left turns, −1: right), by
    /// [`FollowSide`]: `Lookahead` flies each way [`FOLLOW_LOOKAHEAD`] events ahead with
    /// [`Setup::follow_turn`] over the known threats and takes the one that ends nearer the
    /// target (seen: in (V)'s cluster the nearest-threat rule turned back west along the
    /// whole cluster at each of its two inner gaps, 19 of 30 runs capped at 900 km).
    fn follow_side(&self, s: &Situation) -> f64 {
        if self.follow_side == FollowSide::NearestThreat {
            return self.nearest_threat_side(s);
        }
        let interval = self.interval();
        let rollout = |turn: f64| -> Option<f64> {
            let mut pose = s.pose;
            for _ in 0..FOLLOW_LOOKAHEAD {
                let at = Situation { pose, ..*s };
                let admissible: Vec<f64> =
                    self.yaw_rates.iter().copied().filter(|&w| self.arc_clear(s.threats, pose, w, 0.0, interval)).collect();
                let w = self.follow_turn(&at, &admissible, turn)?;
                pose = arc_end(pose, self.v, w, interval);
            }
            Some(pose.position.distance(s.target))
        };
        match (rollout(1.0), rollout(-1.0)) {
            (Some(left), Some(right)) if left != right => return if left < right { 1.0 } else { -1.0 },
            (Some(_), None) => return 1.0,
            (None, Some(_)) => return -1.0,
            _ => {}
        }
        self.nearest_threat_side(s)
    }

    /// `NearestThreat`: +1 (left) when the known threat nearest the UAV lies left of the line
    /// to the target, so the UAV goes round it on its right; −1 otherwise.
    fn nearest_threat_side(&self, s: &Situation) -> f64 {
        let here = s.pose.position;
        let to_target = s.target - here;
        let nearest = s.threats.iter().min_by(|a, b| a.center.distance(here).total_cmp(&b.center.distance(here)));
        match nearest {
            Some(t) if to_target.perp_dot(t.center - here) < 0.0 => -1.0,
            _ => 1.0,
        }
    }

    /// Nothing admissible: the shortest arc whose worst point is least risky (it turns away
    /// from the nearest threat). A loiter circle instead would bring a memoryless planner
    /// back to the same pose, and the same decision, forever.
    fn fallback(&self, s: &Situation) -> Decision {
        let t = self.times.first().copied().unwrap_or(1.0);
        let worst = |w: f64| self.worst_risk(s, w, t);
        let omega = self.yaw_rates.iter().copied().min_by(|&a, &b| worst(a).total_cmp(&worst(b))).unwrap_or(0.0);
        Decision { omega, t, line: Line::NoAdmissible }
    }

    /// The worst risk along the arc (ω, t), under the fallback's model.
    fn worst_risk(&self, s: &Situation, omega: f64, t: f64) -> f64 {
        let n = ((self.v * t / self.spacing).ceil() as usize).max(1);
        (1..=n)
            .map(|j| self.risk(&self.fallback_model, s.threats, arc_end(s.pose, self.v, omega, t * j as f64 / n as f64).position))
            .fold(0.0, f64::max)
    }

    /// Whether the rest of a decision (ω for `remaining` s from `pose`) is still admissible
    /// with what the UAV knows now, and still leaves a way to keep flying (§II.C: a new
    /// waypoint is planned immediately when the yaw rate must change to avoid a threat).
    pub fn still_admissible(&self, s: &Situation, d: &Decision, remaining: f64) -> bool {
        if remaining <= 0.0 {
            return true;
        }
        let ends_at_target = d.line == Line::OneShot;
        self.arc_clear(s.threats, s.pose, d.omega, 0.0, remaining)
            && (ends_at_target || self.can_loiter(s.threats, arc_end(s.pose, self.v, d.omega, remaining)))
    }
}

/// The largest turn one decision makes, rad: eq. (13) allows |ωt| up to Ω·R/v (13.3 rad at
/// the defaults), but a turn past 3π/2 only loops back over itself; a full circle returns
/// to the same pose, and repeating it is a livelock.
pub const MAX_TURN: f64 = 1.5 * std::f64::consts::PI;

/// [`Greedy::Escape`]: the step of the risk's central differences, m.
pub const SLOPE_STEP: f64 = 50.0;
/// [`Greedy::Escape`]: events in a row without gain before a boundary follow starts.
pub const STALL_EVENTS: u32 = 3;
/// [`Greedy::Escape`]: a follow back within one interval's flight of its start after more
/// than this many events has gone round its threats.
pub const LOOP_EVENTS: u32 = 8;


/// M2's memory between planning events for [`Greedy::Escape`] (the only M2 with any).
#[derive(Debug, Clone)]
pub struct Escape {
    /// The least distance to the target at a planning event so far, m.
    best: f64,
    /// Events in a row without gain on `best`.
    stalled: u32,
    follow: Option<Follow>,
    /// Boundary follows started so far.
    pub episodes: u64,
}

impl Default for Escape {
    fn default() -> Self {
        Self { best: f64::INFINITY, stalled: 0, follow: None, episodes: 0 }
    }
}

impl Escape {
    /// Back to the greedy step, with `distance` (m) as the best so far.
    fn restart(&mut self, distance: f64) {
        self.follow = None;
        self.best = distance;
        self.stalled = 0;
    }
}

/// A boundary follow in progress.
#[derive(Debug, Clone)]
struct Follow {
    /// +1: hug with left turns, −1: with right turns.
    turn: f64,
    /// The distance to the target when the follow began, m.
    hit: f64,
    /// Where the UAV was at each event of this follow (since it began or last swapped side),
    /// the first [`FOLLOW_TRAIL`] kept.
    trail: Vec<DVec2>,
    events: u32,
    swaps: u32,
}

impl Follow {
    /// Whether the UAV has come back within one interval's flight (`leg`) of where it was
    /// more than [`LOOP_EVENTS`] events ago: round its threats, or circling on the spot
    /// away from where it began (seen: (V) jittered, seed 21, 740 events circling 3 km from
    /// the follow's start, which the start alone never saw).
    fn looped(&self, here: DVec2, leg: f64) -> bool {
        let old = self.trail.len().saturating_sub(LOOP_EVENTS as usize);
        self.events > LOOP_EVENTS && self.trail[..old].iter().any(|p| p.distance(here) < leg)
    }

    fn visit(&mut self, here: DVec2) {
        if self.trail.len() < FOLLOW_TRAIL {
            self.trail.push(here);
        }
    }
}

/// [`Follow::trail`]'s length at most.
const FOLLOW_TRAIL: usize = 4096;

/// `steps` evenly spaced values over [−Ω, Ω], ascending (odd `steps` includes 0 exactly).
pub fn yaw_rate_grid(omega_max: f64, steps: u32) -> Vec<f64> {
    let half = (steps / 2) as i64;
    (-half..=half).map(|i| omega_max * i as f64 / half.max(1) as f64).collect()
}

/// Paper 003's smoothness from the planning events, as Definitions 1–2 count them: PT is
/// the number of planning events (eq. 1's "total number of planning times", the first
/// included), C_i = |ω_i − ω_{i−1}| with ω₀ = 0 (the UAV starts flying straight), GS = Σ C_i
/// / PT, LS = max C_i.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Smoothness {
    pub planning_times: u64,
    pub sum_changes: f64,
    pub largest_change: f64,
    last_omega: f64,
}

impl Smoothness {
    pub fn record(&mut self, omega: f64) {
        let change = (omega - self.last_omega).abs();
        self.planning_times += 1;
        self.sum_changes += change;
        self.largest_change = self.largest_change.max(change);
        self.last_omega = omega;
    }

    /// GS (rad/s), 0 before any event.
    pub fn global(&self) -> f64 {
        if self.planning_times == 0 { 0.0 } else { self.sum_changes / self.planning_times as f64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> Setup {
        Setup::m1(&LeaderFollowerParams { threat_position_error: 0.0, ..Default::default() }, 40_000.0, 0.0)
    }

    fn pose(x: f64, y: f64, h: f64) -> Pose {
        Pose { position: DVec2::new(x, y), heading_rad: h }
    }

    /// `check`'s estimate of a planning event's work (`LeaderFollowerParams::event_work`)
    /// bounds what the planner's own counter measures, for M1 and M2 and each of Table I's
    /// lines: a reachable target, one far off, one behind, a blocked line, a crowd of
    /// threats, a dead end and a UAV inside a threat (the fallback).
    #[test]
    fn a_planning_event_does_no_more_work_than_check_estimates() {
        let threat = |x: f64, y: f64, r: f64| Threat { center: DVec2::new(x, y), purview: r };
        let crowd: Vec<Threat> = (0..12).map(|k| threat(20_000.0 + 9_000.0 * (k % 4) as f64, -15_000.0 + 10_000.0 * (k / 4) as f64, 4_000.0)).collect();
        let wall = [threat(25_000.0, -12_000.0, 9_000.0), threat(25_000.0, 0.0, 9_000.0), threat(25_000.0, 12_000.0, 9_000.0)];
        let cases: Vec<(Pose, DVec2, Vec<Threat>)> = vec![
            (pose(0.0, 0.0, 0.0), DVec2::new(30_000.0, 5_000.0), vec![]),
            (pose(0.0, 0.0, 0.0), DVec2::new(200_000.0, 0.0), vec![]),
            (pose(0.0, 0.0, 0.0), DVec2::new(-20_000.0, 3_000.0), vec![]),
            (pose(0.0, 0.0, 0.0), DVec2::new(200_000.0, 0.0), vec![threat(30_000.0, 0.0, 10_000.0)]),
            (pose(0.0, 0.0, 0.3), DVec2::new(90_000.0, 0.0), crowd),
            (pose(0.0, 0.0, 0.0), DVec2::new(60_000.0, 0.0), wall.to_vec()),
            (pose(30_000.0, 0.0, 0.0), DVec2::new(90_000.0, 0.0), vec![threat(30_000.0, 0.0, 10_000.0)]),
            (pose(0.0, 0.0, 0.0), DVec2::new(0.0, 900.0), vec![]),
        ];
        for method in [super::super::params::Method::M1, super::super::params::Method::M2] {
            let p = LeaderFollowerParams { method, threat_position_error: 0.0, ..Default::default() };
            let range = 40_000.0;
            for (k, (at, target, threats)) in cases.iter().enumerate() {
                let s = match method {
                    super::super::params::Method::M1 => Setup::m1(&p, range, 0.0),
                    super::super::params::Method::M2 => Setup::m2(&p, range, 0.0),
                };
                let sit = Situation { pose: *at, target: *target, threats };
                // M2 twice: greedy, and with a stalled memory, so this event starts a boundary
                // follow and flies both sides ahead.
                let stalled = Escape { best: 0.0, stalled: STALL_EVENTS - 1, ..Escape::default() };
                let _ = match method {
                    super::super::params::Method::M1 => s.decide_m1(&sit),
                    super::super::params::Method::M2 => s.decide_m2(&sit, &mut Escape::default()),
                };
                if method == super::super::params::Method::M2 {
                    let mut memory = stalled;
                    let _ = s.decide_m2(&sit, &mut memory);
                    assert!(memory.follow.is_some(), "case {k}: a follow started");
                }
                let longest = range.max(at.position.distance(*target) + range);
                let estimate = p.event_work(range, longest, threats.len() as f64);
                let measured = s.work.get() as f64;
                assert!(measured > 0.0, "case {k}: the counter counts");
                assert!(measured <= estimate, "{method:?} case {k}: measured {measured} work units, check estimates {estimate}");
            }
        }
    }

    #[test]
    fn step_2_discretises_within_equations_11_to_13() {
        let s = setup();
        assert_eq!(s.yaw_rates.len(), 201);
        assert_eq!(s.yaw_rates[100], 0.0);
        assert!((s.yaw_rates[200] - std::f64::consts::PI / 60.0).abs() < 1e-15);
        assert_eq!(s.times.len(), 80);
        assert_eq!(*s.times.last().unwrap(), 800.0, "t ≤ R/v");
        assert!(s.yaw_rates.iter().all(|w| (w * 800.0).abs() <= s.omega_max * 800.0 + 1e-12));
        // The lines' counters are indexed by declaration order, which `Line::ALL` follows.
        assert!(Line::ALL.iter().enumerate().all(|(i, l)| *l as usize == i));
    }

    /// Table I, line 1: a visible, reachable target is flown to in one arc that ends on it.
    #[test]
    fn a_reachable_target_is_one_shot() {
        let s = setup();
        let target = DVec2::new(30_000.0, 5000.0);
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target, threats: &[] };
        let (d, c) = s.decide_m1(&sit);
        assert!(c.b1 && !c.b2 && c.b3);
        assert_eq!(d.line, Line::OneShot);
        assert!(arc_end(sit.pose, s.v, d.omega, d.t).position.distance(target) < 1e-6);
    }

    /// Table I, line 5: nothing known on the line and the target out of range → t = R/v and
    /// the leader's ω points the UAV at the target (ω = 0 when it already does).
    #[test]
    fn a_clear_line_beyond_range_is_the_longest_leg() {
        let s = setup();
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target: DVec2::new(200_000.0, 0.0), threats: &[] };
        let (d, c) = s.decide_m1(&sit);
        assert!(!c.b1 && !c.b2);
        assert_eq!((d.line, d.omega, d.t), (Line::LongestLeg, 0.0, 800.0));
        let turned = Situation { pose: pose(0.0, 0.0, 0.3), ..sit };
        let (d, _) = s.decide_m1(&turned);
        assert_eq!(d.line, Line::LongestLeg);
        assert!(d.omega < 0.0, "turns right, toward the target");
        let end = arc_end(turned.pose, s.v, d.omega, d.t);
        assert!(heading_error_to(end, sit.target).abs() < heading_error_to(turned.pose, sit.target).abs());
    }

    /// Table I, line 3: a visible target behind the UAV, nothing in the way → turn at Ω toward
    /// it until the one-shot arc becomes feasible, which the next event then flies.
    #[test]
    fn a_visible_target_behind_means_a_hard_turn_then_one_shot() {
        let s = setup();
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target: DVec2::new(-20_000.0, 3000.0), threats: &[] };
        let (d, c) = s.decide_m1(&sit);
        assert!(c.b1 && !c.b2 && !c.b3, "{c:?}");
        assert_eq!(d.line, Line::TurnHard);
        assert_eq!(d.omega, s.omega_max, "the target is to the left");
        let next = Situation { pose: arc_end(sit.pose, s.v, d.omega, d.t), ..sit };
        assert_eq!(s.decide_m1(&next).0.line, Line::OneShot);
    }

    /// A follow that circles on the spot away from where it began has looped (it swaps
    /// side), though it never comes back to its start; a follow still moving on has not.
    #[test]
    fn a_follow_circling_away_from_its_start_has_looped() {
        let leg = 50.0 * 22.0;
        let on_circle = |k: usize| DVec2::new(libm::cos(1.7 * k as f64), libm::sin(1.7 * k as f64)) * 637.0;
        let mut f = Follow { turn: 1.0, hit: 0.0, trail: vec![DVec2::new(3_000.0, 0.0)], events: 0, swaps: 0 };
        let mut straight = f.clone();
        for k in 0..LOOP_EVENTS as usize + 6 {
            f.events += 1;
            f.visit(on_circle(k));
            straight.events += 1;
            straight.visit(DVec2::new(3_000.0 + leg * (k + 1) as f64, 0.0));
        }
        let here = on_circle(LOOP_EVENTS as usize + 6);
        assert!(here.distance(f.trail[0]) > leg, "far from where it began");
        assert!(f.looped(here, leg), "circling on the spot");
        assert!(!straight.looped(DVec2::new(3_000.0 + leg * (LOOP_EVENTS + 7) as f64, 0.0), leg), "moving on");
    }

    /// Line 3 with the target inside the hard turn's circle (radius v/Ω = 955 m; the target
    /// 900 m to the left): a hard turn toward it only circles it, so the UAV first flies
    /// straight out of the circle, then turns, then flies the one-shot arc onto the target.
    #[test]
    fn a_target_inside_the_turning_circle_is_reached_by_a_straight_leg_first() {
        let s = setup();
        let target = DVec2::new(0.0, 900.0);
        let mut sit = Situation { pose: pose(0.0, 0.0, 0.0), target, threats: &[] };
        assert!(s.turn_hard(&sit).is_none(), "a hard turn toward it circles it");
        let (first, _) = s.decide_m1(&sit);
        assert_eq!((first.line, first.omega), (Line::TurnHard, 0.0), "a straight leg first: {first:?}");
        let mut lines = Vec::new();
        for _ in 0..4 {
            let (d, _) = s.decide_m1(&sit);
            lines.push(d.line);
            sit.pose = arc_end(sit.pose, s.v, d.omega, d.t);
            if d.line == Line::OneShot {
                break;
            }
        }
        assert_eq!(lines.last(), Some(&Line::OneShot), "{lines:?}");
        assert!(sit.pose.position.distance(target) < 1.0, "on the target: {:?}", sit.pose);
    }

    /// Table I, line 4: a threat on the line → the leader-follower solve; every point of the
    /// chosen arc is admissible (eq. 14) and the waypoint leaves a way to keep flying.
    #[test]
    fn a_blocked_line_is_solved_by_the_leader_follower_model() {
        let s = setup();
        let threats = [Threat { center: DVec2::new(30_000.0, 0.0), purview: 10_000.0 }];
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target: DVec2::new(200_000.0, 0.0), threats: &threats };
        let (d, c) = s.decide_m1(&sit);
        assert!(!c.b1 && c.b2);
        assert_eq!(d.line, Line::LeaderFollower);
        assert!(s.arc_clear(&threats, sit.pose, d.omega, 0.0, d.t));
        assert!(s.can_loiter(&threats, arc_end(sit.pose, s.v, d.omega, d.t)));
        // The leader's choice: a waypoint with a clear line to the target exists here (past
        // the threat's side), and among those the least |η|.
        let field = s.cost_field(&sit);
        let region: Vec<Candidate> = s.yaw_rates.iter().filter_map(|&w| s.follower(&sit, &field, w, &s.times)).collect();
        let end = arc_end(sit.pose, s.v, d.omega, d.t);
        assert!(!s.line_blocked(&threats, end.position, sit.target), "a clear line was reachable");
        let eta = heading_error_to(end, sit.target).abs();
        for k in region.iter().filter(|k| !k.blocked) {
            assert!(k.eta >= eta - 1e-12, "ω {}: |η| {} < {eta}", k.omega, k.eta);
        }
        assert!(region.iter().any(|k| k.blocked), "and some waypoints are behind the threat");
    }

    /// The follower stops its ascending search at the first inadmissible t: no feasible t
    /// lies past a threat, however close to the target it would end.
    #[test]
    fn the_follower_never_jumps_a_threat() {
        let s = setup();
        let threats = [Threat { center: DVec2::new(20_000.0, 0.0), purview: 5000.0 }];
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target: DVec2::new(200_000.0, 0.0), threats: &threats };
        let k = s.follower(&sit, &s.cost_field(&sit), 0.0, &s.times).expect("the start is clear");
        assert!(k.t * s.v < 15_000.0, "stopped before the threat, at {} m", k.t * s.v);
    }

    /// M2 turns every interval toward the least distance after it, within its own Ω₂.
    #[test]
    fn m2_is_greedy_over_its_interval() {
        let p = LeaderFollowerParams { method: super::super::Method::M2, threat_position_error: 0.0, ..Default::default() };
        let s = Setup::m2(&p, 40_000.0, 0.0);
        let target = DVec2::new(0.0, 100_000.0);
        let sit = Situation { pose: pose(0.0, 0.0, 0.0), target, threats: &[] };
        let (d, _) = s.decide_m2(&sit, &mut Escape::default());
        assert_eq!((d.line, d.t), (Line::Greedy, 22.0));
        assert_eq!(d.omega, s.omega_max, "hard left: the target is 90° to the left");
        let end = arc_end(sit.pose, s.v, d.omega, d.t);
        for &w in &s.yaw_rates {
            assert!(arc_end(sit.pose, s.v, w, d.t).position.distance(target) >= end.position.distance(target) - 1e-9);
        }
    }

    /// A dead end: a cup of threats open toward the start, the target behind its bottom.
    /// Flying each decision exactly, the memoryless distance-greedy M2 is still in the cup
    /// after 400 events; the escaping M2 follows the cup's rim out and reaches the target.
    #[test]
    fn the_escaping_m2_leaves_a_dead_end_the_greedy_one_cannot() {
        let mut cup: Vec<Threat> = (-3..=3).map(|j| Threat { center: DVec2::new(25_000.0, 4_000.0 * j as f64), purview: 3_000.0 }).collect();
        for y in [-12_000.0, 12_000.0] {
            cup.extend([17_000.0, 21_000.0].map(|x| Threat { center: DVec2::new(x, y), purview: 3_000.0 }));
        }
        let target = DVec2::new(60_000.0, 0.0);
        let fly = |greedy: Greedy| {
            let p = LeaderFollowerParams { method: super::super::Method::M2, m2_greedy: greedy, threat_position_error: 0.0, ..Default::default() };
            let s = Setup::m2(&p, 40_000.0, 0.0);
            let (mut at, mut memory) = (pose(0.0, 0.0, 0.0), Escape::default());
            for event in 0..400 {
                let (d, _) = s.decide_m2(&Situation { pose: at, target, threats: &cup }, &mut memory);
                at = arc_end(at, s.v, d.omega, d.t);
                if at.position.distance(target) < 1.0 {
                    return (Some(event), memory.episodes);
                }
            }
            (None, memory.episodes)
        };
        assert_eq!(fly(Greedy::Distance), (None, 0), "no memory: the cup holds it");
        let (arrived, episodes) = fly(Greedy::Escape);
        assert!(arrived.is_some() && episodes >= 1, "escape: arrived at event {arrived:?} after {episodes} follows");
    }

    /// Definitions 1–2 on a hand-made sequence of decisions: ω = 0.01, 0.01, −0.02, 0 →
    /// C = 0.01, 0, 0.03, 0.02, PT = 4, GS = 0.015, LS = 0.03.
    #[test]
    fn smoothness_counts_planning_events_as_definitions_1_and_2() {
        let mut m = Smoothness::default();
        for w in [0.01, 0.01, -0.02, 0.0] {
            m.record(w);
        }
        assert_eq!(m.planning_times, 4);
        assert!((m.global() - 0.015).abs() < 1e-15);
        assert!((m.largest_change - 0.03).abs() < 1e-15);
    }

    #[test]
    fn the_loiter_check_sees_a_threat_beside_the_waypoint() {
        let s = setup();
        let free = pose(0.0, 0.0, 0.0);
        assert!(s.can_loiter(&[], free));
        // A threat whose admissible edge passes 1 km to the left and 1 km to the right: the
        // 1.9 km circle fits neither side.
        let left = Threat { center: DVec2::new(0.0, 1000.0 + 1333.4 + 10_000.0), purview: 10_000.0 };
        let right = Threat { center: DVec2::new(0.0, -(1000.0 + 1333.4 + 10_000.0)), purview: 10_000.0 };
        assert!(!s.can_loiter(&[left, right], free));
    }
}
