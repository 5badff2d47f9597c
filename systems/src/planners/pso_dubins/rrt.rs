//! RRT and RRT* in the free space (paper 000 §3.2), and greedy pruning.

use glam::DVec2;
use sortie_engine::rng::RandomStream;

use crate::space::FreeSpace;

/// RRT settings.
#[derive(Debug, Clone, Copy)]
pub struct RrtSettings {
    /// Extension step, m.
    pub step: f64,
    /// Probability of sampling the goal.
    pub goal_bias: f64,
    /// Sample budget.
    pub max_samples: u32,
    /// A node this close to the goal (with a free segment) connects to it, m.
    pub goal_tolerance: f64,
}

/// A tree path or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum TreeOutcome {
    Found { path: Vec<DVec2>, samples: u32, nodes: usize },
    NoPath { samples: u32, nodes: usize },
}

struct Tree {
    pos: Vec<DVec2>,
    parent: Vec<usize>,
    cost: Vec<f64>,
}

impl Tree {
    /// One extension step shared by RRT and RRT*: sample, find the nearest node, steer at
    /// most `step` toward the sample; `None` when the step is empty or blocked.
    fn extend_toward_sample(
        &self,
        space: &dyn FreeSpace,
        goal: DVec2,
        s: &RrtSettings,
        rng: &mut RandomStream,
    ) -> Option<(usize, DVec2)> {
        let q = sample(space, goal, s.goal_bias, rng);
        let near = self.nearest(q);
        let new = steer(self.pos[near], q, s.step);
        (new != self.pos[near] && space.segment_free(self.pos[near], new)).then_some((near, new))
    }

    fn nearest(&self, p: DVec2) -> usize {
        // Linear scan: budgets are thousands of nodes; ties go to the lower index.
        let mut best = (0, f64::INFINITY);
        for (i, q) in self.pos.iter().enumerate() {
            let d = q.distance_squared(p);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    fn path_to(&self, mut i: usize) -> Vec<DVec2> {
        let mut out = vec![self.pos[i]];
        while i != 0 {
            i = self.parent[i];
            out.push(self.pos[i]);
        }
        out.reverse();
        out
    }
}

fn sample(space: &dyn FreeSpace, goal: DVec2, bias: f64, rng: &mut RandomStream) -> DVec2 {
    if rng.unit() < bias {
        return goal;
    }
    let (lo, hi) = space.bounds();
    DVec2::new(rng.uniform(lo.x, hi.x), rng.uniform(lo.y, hi.y))
}

fn steer(from: DVec2, to: DVec2, step: f64) -> DVec2 {
    let d = to - from;
    let len = d.length();
    if len <= step { to } else { from + d * (step / len) }
}

/// RRT (paper 000 §3.2): extend toward random samples until a node can connect to the goal.
pub fn rrt(space: &dyn FreeSpace, start: DVec2, goal: DVec2, s: &RrtSettings, rng: &mut RandomStream) -> TreeOutcome {
    let mut t = Tree { pos: vec![start], parent: vec![0], cost: vec![0.0] };
    if start.distance(goal) <= s.goal_tolerance && space.segment_free(start, goal) {
        return TreeOutcome::Found { path: vec![start, goal], samples: 0, nodes: 1 };
    }
    for n in 1..=s.max_samples {
        let Some((near, new)) = t.extend_toward_sample(space, goal, s, rng) else { continue };
        t.pos.push(new);
        t.parent.push(near);
        t.cost.push(t.cost[near] + t.pos[near].distance(new));
        let i = t.pos.len() - 1;
        if new.distance(goal) <= s.goal_tolerance && space.segment_free(new, goal) {
            let mut path = t.path_to(i);
            if new != goal {
                path.push(goal);
            }
            return TreeOutcome::Found { path, samples: n, nodes: t.pos.len() };
        }
    }
    TreeOutcome::NoPath { samples: s.max_samples, nodes: t.pos.len() }
}

/// RRT* (Karaman & Frazzoli 2011) with the same sample budget: choose the cheapest parent
/// among neighbours within `rewire_radius`, rewire them through the new node, and keep
/// sampling after the first solution; returns the cheapest goal connection found.
pub fn rrt_star(
    space: &dyn FreeSpace,
    start: DVec2,
    goal: DVec2,
    s: &RrtSettings,
    rewire_radius: f64,
    rng: &mut RandomStream,
) -> TreeOutcome {
    let mut t = Tree { pos: vec![start], parent: vec![0], cost: vec![0.0] };
    let mut children: Vec<Vec<usize>> = vec![Vec::new()];
    let mut best_goal: Option<(usize, f64)> = None;
    for _ in 1..=s.max_samples {
        let Some((near, new)) = t.extend_toward_sample(space, goal, s, rng) else { continue };
        let neighbours: Vec<usize> = (0..t.pos.len()).filter(|&j| t.pos[j].distance(new) <= rewire_radius).collect();
        let (mut parent, mut cost) = (near, t.cost[near] + t.pos[near].distance(new));
        for &j in &neighbours {
            let c = t.cost[j] + t.pos[j].distance(new);
            if c < cost && space.segment_free(t.pos[j], new) {
                (parent, cost) = (j, c);
            }
        }
        t.pos.push(new);
        t.parent.push(parent);
        t.cost.push(cost);
        children.push(Vec::new());
        let i = t.pos.len() - 1;
        children[parent].push(i);
        for &j in &neighbours {
            let c = cost + new.distance(t.pos[j]);
            if j != 0 && c < t.cost[j] && space.segment_free(new, t.pos[j]) {
                let delta = t.cost[j] - c;
                let old = t.parent[j];
                children[old].retain(|&k| k != j);
                t.parent[j] = i;
                children[i].push(j);
                // Propagate the saving to j's subtree.
                let mut stack = vec![j];
                while let Some(k) = stack.pop() {
                    t.cost[k] -= delta;
                    stack.extend_from_slice(&children[k]);
                }
            }
        }
        if new.distance(goal) <= s.goal_tolerance && space.segment_free(new, goal) {
            let total = cost + new.distance(goal);
            if best_goal.is_none_or(|(_, c)| total < c) {
                best_goal = Some((i, total));
            }
        }
        // Rewiring may have made an earlier goal node cheaper; re-evaluate the best.
        if let Some((g, _)) = best_goal {
            best_goal = Some((g, t.cost[g] + t.pos[g].distance(goal)));
        }
    }
    let samples = s.max_samples;
    match best_goal {
        Some((g, _)) => {
            let mut path = t.path_to(g);
            if *path.last().expect("non-empty") != goal {
                path.push(goal);
            }
            TreeOutcome::Found { path, samples, nodes: t.pos.len() }
        }
        None => TreeOutcome::NoPath { samples, nodes: t.pos.len() },
    }
}

/// Greedy pruning (paper 000 §3.2): from each kept waypoint, jump to the farthest later
/// waypoint reachable by a free straight segment.
pub fn prune(space: &dyn FreeSpace, path: &[DVec2]) -> Vec<DVec2> {
    if path.len() <= 2 {
        return path.to_vec();
    }
    let mut out = vec![path[0]];
    let mut i = 0;
    while i < path.len() - 1 {
        let mut j = path.len() - 1;
        while j > i + 1 && !space.segment_free(path[i], path[j]) {
            j -= 1;
        }
        out.push(path[j]);
        i = j;
    }
    out
}

/// Polyline length.
pub fn length(path: &[DVec2]) -> f64 {
    path.windows(2).map(|w| w[0].distance(w[1])).sum()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A square world with one square block in the middle, margin `m`.
    pub struct Block {
        pub margin: f64,
    }

    impl FreeSpace for Block {
        fn segment_free(&self, a: DVec2, b: DVec2) -> bool {
            // Sample the segment densely against the block [40, 60]² inflated by the margin.
            let n = ((a.distance(b) / 0.25).ceil() as usize).max(1);
            (0..=n).all(|k| {
                let p = a.lerp(b, k as f64 / n as f64);
                let inside = (40.0 - self.margin..=60.0 + self.margin).contains(&p.x)
                    && (40.0 - self.margin..=60.0 + self.margin).contains(&p.y);
                !inside && (0.0..=100.0).contains(&p.x) && (0.0..=100.0).contains(&p.y)
            })
        }
        fn bounds(&self) -> (DVec2, DVec2) {
            (DVec2::ZERO, DVec2::splat(100.0))
        }
    }

    const SETTINGS: RrtSettings = RrtSettings { step: 5.0, goal_bias: 0.1, max_samples: 4000, goal_tolerance: 5.0 };

    #[test]
    fn rrt_finds_a_free_path_and_pruning_shortens_it() {
        let space = Block { margin: 2.0 };
        let (a, b) = (DVec2::new(5.0, 5.0), DVec2::new(95.0, 95.0));
        let TreeOutcome::Found { path, .. } = rrt(&space, a, b, &SETTINGS, &mut RandomStream::new(1, "t/rrt")) else {
            panic!("no path")
        };
        assert_eq!((path[0], *path.last().unwrap()), (a, b));
        assert!(path.windows(2).all(|w| space.segment_free(w[0], w[1])));
        let pruned = prune(&space, &path);
        assert!(pruned.windows(2).all(|w| space.segment_free(w[0], w[1])));
        assert!(length(&pruned) <= length(&path) + 1e-9);
        assert!(pruned.len() <= 4, "around one block, a few corners suffice: {pruned:?}");
    }

    #[test]
    fn rrt_star_is_no_longer_than_rrt_with_the_same_budget() {
        let space = Block { margin: 2.0 };
        let (a, b) = (DVec2::new(5.0, 50.0), DVec2::new(95.0, 50.0));
        let TreeOutcome::Found { path: p1, .. } = rrt(&space, a, b, &SETTINGS, &mut RandomStream::new(2, "t")) else {
            panic!()
        };
        let TreeOutcome::Found { path: p2, .. } =
            rrt_star(&space, a, b, &SETTINGS, 15.0, &mut RandomStream::new(2, "t"))
        else {
            panic!()
        };
        assert!(length(&p2) < length(&p1));
        assert!(p2.windows(2).all(|w| space.segment_free(w[0], w[1])));
    }

    #[test]
    fn an_enclosed_goal_ends_within_the_budget() {
        struct Walled;
        impl FreeSpace for Walled {
            fn segment_free(&self, a: DVec2, b: DVec2) -> bool {
                // A wall at x = 50 across the whole world.
                (a.x < 50.0) == (b.x < 50.0)
            }
            fn bounds(&self) -> (DVec2, DVec2) {
                (DVec2::ZERO, DVec2::splat(100.0))
            }
        }
        let out =
            rrt(&Walled, DVec2::new(10.0, 10.0), DVec2::new(90.0, 90.0), &SETTINGS, &mut RandomStream::new(3, "t"));
        assert!(matches!(out, TreeOutcome::NoPath { samples: 4000, .. }));
    }
}
