//! One extension of a tree, as its named steps: the near set of the new
//! point ([`Ball`]), the cheapest parent for each reachable automaton
//! state ([`Planner::choose_parents`]), the new nodes closed under
//! stuttering ([`Planner::add_closed`]), the account of why nothing was
//! added ([`Planner::explain_nothing_added`]), and the rewiring through
//! the new nodes ([`Planner::rewire_candidates`], [`Planner::rewire_through`]).
//!
//! The near nodes are read in two passes over the spatial index, never
//! copied out: the first picks each state's cheapest parent, the second
//! (after the new nodes exist) keeps only the few near nodes that a new
//! node may rewire at its cost as created (a new node made cheaper during
//! the rewiring, by an earlier one rewiring its parent, has its candidates
//! looked up again). Both give what one materialised near set gave: the
//! parent choice does not depend on the order the nodes come in (ties: the
//! lower id), and each new node's rewiring candidates are settled in id
//! order.

use std::time::Instant;

use super::observer::{NodeAdded, Observer, Rewired};
use super::{Extension, Planner, TreeRun, mask_bit, note};
use crate::buchi::{Letter, StateId};
use crate::problem::Problem;
use crate::problem::config::Neighbours;
use crate::sampling::Sampler;
use crate::tree::{Near, NearInfo, Node, NodeId};
use crate::workspace::Point;

/// Scratch buffers reused across iterations (no allocation in the hot loop).
#[derive(Default)]
pub(super) struct Scratch {
    /// The near nodes, their distances and the index's copy of their cost,
    /// state and letter, in the spatial index's order: materialised only to
    /// say why an iteration added nothing.
    near: Vec<Near>,
    /// The segments to the new point checked this iteration, by their far
    /// end, and whether each is free (checked only when the answer can
    /// matter: for a node that could be a cheaper parent or be rewired).
    checked: Vec<(Point, bool)>,
    /// Rewiring candidates of one new node: id, distance, point; in id order.
    rewire: Vec<(NodeId, f64, Point)>,
    /// Per state: the cheapest cost and parent found for a node at the new point.
    pub(super) best: Vec<Option<(f64, NodeId)>>,
    /// Per state: the cost of `best` (infinite for none), for a quick test.
    best_cost: Vec<f64>,
    /// Per state: reached by re-reading the new point's label from this
    /// state's node at the same point (the stutter closure).
    via: Vec<Option<StateId>>,
    /// Per state: its node at the new point, once created.
    id_of: Vec<Option<NodeId>>,
    /// States with a candidate, not yet settled.
    open: Vec<StateId>,
    /// Per state: whether the new node being rewired from moves to it.
    to: Vec<bool>,
    /// Per state: the cheapest new node's cost, as created, among those
    /// that move to it.
    min_to: Vec<f64>,
    /// The new nodes' costs as created (by `added`).
    added_cost: Vec<f64>,
    /// Near nodes that some new node may rewire: id, distance, point, state.
    dear: Vec<(NodeId, f64, Point, StateId)>,
    /// The k smallest squared distances of a k-nearest query.
    kth: Vec<f64>,
    /// The nodes the last [`Planner::add_closed`] created.
    pub(super) added: Vec<NodeId>,
}

/// The near set of one extension: every node whose squared distance to the
/// new point is at most `r2` (the index's cells within `radius`), and the
/// nearest node, which takes part even when it lies outside.
struct Ball {
    x_new: Point,
    /// The new point's label.
    letter: Letter,
    r2: f64,
    radius: f64,
    /// The first id the extension creates (nodes from here are new).
    first_new: NodeId,
    nearest: NodeId,
    nearest_point: Point,
    nearest_d: f64,
    nearest_info: NearInfo,
    nearest_outside: bool,
}

impl Ball {
    /// Whether the segment from `p` (at distance `d`) to the new point is
    /// free, each far end checked once per iteration (`checked`: the
    /// automaton copies of one point share it, and are neighbours in the index).
    fn free(&self, problem: &Problem, checked: &mut Vec<(Point, bool)>, p: &Point, d: f64) -> bool {
        if d <= 0.0 {
            return false;
        }
        if let Some(&(_, ok)) = checked.iter().rev().find(|(q, _)| q.x == p.x && q.y == p.y) {
            return ok;
        }
        let ok = problem.segment_ok(p, &self.x_new);
        checked.push((*p, ok));
        ok
    }

    /// Every near node of `run`'s index (the nearest one outside the radius
    /// aside) with its distance: `f(id, point, squared distance, info)`,
    /// for those within the radius and passing `pre(id, info)` first.
    fn each(
        &self,
        run: &TreeRun,
        mut pre: impl FnMut(NodeId, &NearInfo) -> bool,
        mut f: impl FnMut(NodeId, &Point, f64, &NearInfo),
    ) {
        let ([x0, x1, y0, y1], side) = run.tree.near_range(&self.x_new, self.radius);
        for y in y0..=y1 {
            for x in x0..=x1 {
                for e in run.tree.bucket(y * side + x) {
                    let id = e.id as NodeId;
                    if !pre(id, &e.value) {
                        continue;
                    }
                    let d2 = (e.p - self.x_new).norm_squared();
                    if d2 <= self.r2 {
                        f(id, &e.p, d2, &e.value);
                    }
                }
            }
        }
    }
}

impl<S: Sampler, O: Observer> Planner<'_, S, O> {
    /// Adds the nodes at `x_new`, rewires through them and detects goals;
    /// says what came of it (why nothing, when nothing was added).
    pub(super) fn extend(
        &mut self,
        run: &mut TreeRun,
        x_new: Point,
        nearest: NodeId,
        started: Instant,
    ) -> Extension {
        let mut s = std::mem::take(&mut self.scratch);
        let ball = self.ball(run, x_new, nearest, &mut s);
        self.choose_parents(run, &ball, &mut s);
        self.add_closed(run, x_new, ball.letter, &mut s, None);
        if s.added.is_empty() {
            let outcome = self.explain_nothing_added(run, &ball, &mut s);
            self.scratch = s;
            return outcome;
        }
        self.rewire_candidates(run, &ball, &mut s);
        let mut rewired = 0;
        for a in 0..s.added.len() {
            rewired += self.rewire_through(run, &ball, &mut s, a);
        }
        self.goals_among(run, &s.added, started);
        let nodes = s.added.len();
        self.scratch = s;
        Extension::Added { nodes, rewired }
    }

    /// The near set of `x_new`: the radius rule's, or k-nearest once the
    /// tree refines (it has a goal; capped at the step size).
    fn ball(&self, run: &TreeRun, x_new: Point, nearest: NodeId, s: &mut Scratch) -> Ball {
        let problem = self.problem;
        let r2 = match problem.config.neighbours {
            Neighbours::KNearest if run.first.is_some() => {
                let k = problem.near_count(run.tree.len());
                let kth = run.tree.kth_distance_sq(&x_new, k, &mut s.kth);
                let step = problem.step();
                kth.min(step * step)
            }
            Neighbours::Radius | Neighbours::KNearest => {
                let r = problem.near_radius(run.tree.len());
                r * r
            }
        };
        let nearest_point = run.tree.node(nearest).point;
        // Segments checked this iteration, by their far end.
        s.checked.clear();
        Ball {
            x_new,
            letter: problem.letter_at(&x_new),
            r2,
            radius: r2.sqrt(),
            first_new: run.tree.len(),
            nearest,
            nearest_point,
            nearest_d: (nearest_point - x_new).norm(),
            nearest_info: run.tree.near_info(nearest),
            nearest_outside: (nearest_point - x_new).norm_squared() > r2,
        }
    }

    /// Candidate parents into `s.best`: valid segments, the cheapest per
    /// reachable state (ties: the lower id, whatever the order of the near
    /// nodes). A segment is checked only for a node that would improve
    /// some state.
    fn choose_parents(&self, run: &TreeRun, ball: &Ball, s: &mut Scratch) {
        let problem = self.problem;
        let aut = &problem.automaton;
        s.best.clear();
        s.best.resize(aut.num_states(), None);
        s.best_cost.clear();
        s.best_cost.resize(aut.num_states(), f64::INFINITY);
        let consider = |s: &mut Scratch, id: NodeId, p: &Point, d: f64, n: &NearInfo| {
            let c = n.cost + d;
            let better = |b: Option<(f64, NodeId)>| {
                b.is_none_or(|(bc, bid)| c < bc || (c == bc && id < bid))
            };
            let succ = aut.successors(n.state as StateId, n.letter as Letter);
            if d <= 0.0
                || !succ.iter().any(|&q| better(s.best[q]))
                || !ball.free(problem, &mut s.checked, p, d)
            {
                return;
            }
            for &q in succ {
                if better(s.best[q]) {
                    s.best[q] = Some((c, id));
                    s.best_cost[q] = c;
                }
            }
        };
        if ball.nearest_outside {
            let (p, d, info) = (ball.nearest_point, ball.nearest_d, ball.nearest_info);
            consider(s, ball.nearest, &p, d, &info);
        }
        // The near nodes straight from the index's cells. Almost none can
        // improve a state: a node whose cost plus distance exceeds the best
        // cost of every state it moves to is passed over on its
        // successors' bits (`succ_mask`) before anything else.
        let letters = aut.num_letters();
        let succ_mask = &self.succ_mask;
        ball.each(
            run,
            |_, _| true,
            |id, p, d2, n| {
                let d = d2.sqrt();
                let c = n.cost + d;
                let mut reach = succ_mask[n.state as usize * letters + n.letter as usize];
                let mut may = reach & mask_bit(63) != 0;
                while !may && reach != 0 {
                    may = c <= s.best_cost[reach.trailing_zeros() as usize];
                    reach &= reach - 1;
                }
                if may {
                    consider(s, id, p, d, n);
                }
            },
        );
    }

    /// Why nothing was added: the near set once more, materialised (the
    /// same nodes: nothing changed).
    fn explain_nothing_added(&self, run: &TreeRun, ball: &Ball, s: &mut Scratch) -> Extension {
        let problem = self.problem;
        run.tree.near_sq(&ball.x_new, ball.r2, &mut s.near);
        if ball.nearest_outside {
            s.near
                .push((ball.nearest, ball.nearest_d, ball.nearest_info));
        }
        let near = s.near.len();
        let checked = &mut s.checked;
        let valid = s
            .near
            .iter()
            .filter(|&&(id, d, _)| ball.free(problem, checked, &run.tree.node(id).point, d))
            .count();
        if valid > 0 {
            Extension::NoTransition { valid }
        } else if ball.nearest_point == ball.x_new {
            Extension::Duplicate
        } else {
            Extension::NoValidSegment {
                near,
                nearest: problem.segment_fault(&ball.nearest_point, &ball.x_new),
            }
        }
    }

    /// The near nodes some new node may rewire, into `s.dear`. A near node
    /// dearer than no new node that moves to its state (plus its distance)
    /// cannot be rewired by one at its cost as created: those that can are
    /// found in one pass over the index before any rewiring (which only
    /// lowers the near nodes' costs, so none of the others qualifies later;
    /// `x - 1e-9 (1 + |x|)` grows with `x`).
    fn rewire_candidates(&self, run: &TreeRun, ball: &Ball, s: &mut Scratch) {
        let aut = &self.problem.automaton;
        s.min_to.clear();
        s.min_to.resize(aut.num_states(), f64::INFINITY);
        s.added_cost.clear();
        for &id in &s.added {
            let n = run.tree.node(id);
            s.added_cost.push(n.cost);
            for &q in aut.successors(n.state, ball.letter) {
                s.min_to[q] = s.min_to[q].min(n.cost);
            }
        }
        s.dear.clear();
        let (min_to, checked, dear) = (&s.min_to, &s.checked, &mut s.dear);
        let mut keep = |id: NodeId, p: &Point, d: f64, n: &NearInfo| {
            // A segment found blocked in the parent search stays blocked.
            if n.has_parent
                && min_to[n.state as StateId] + d < n.cost - 1e-9 * (1.0 + n.cost.abs())
                && !checked
                    .iter()
                    .any(|(q, ok)| !ok && q.x == p.x && q.y == p.y)
            {
                dear.push((id, d, *p, n.state as StateId));
            }
        };
        if ball.nearest_outside {
            keep(
                ball.nearest,
                &ball.nearest_point,
                ball.nearest_d,
                &ball.nearest_info,
            );
        }
        // The same cells (adding may have refined the grid); the new nodes
        // are not near nodes. Most near nodes' states no new node moves to
        // (`min_to` infinite): passed over before their distance is taken.
        ball.each(
            run,
            |id, n| id < ball.first_new && min_to[n.state as StateId] < n.cost,
            |id, p, d2, n| keep(id, p, d2.sqrt(), n),
        );
    }

    /// Rewires the near nodes through the new node `s.added[a]` where that
    /// is cheaper, in id order; the number rewired. The new node may have
    /// got cheaper since `s.dear` was gathered (an earlier new node rewired
    /// its parent): its candidates are then looked for again, at its cost.
    fn rewire_through(
        &mut self,
        run: &mut TreeRun,
        ball: &Ball,
        s: &mut Scratch,
        a: usize,
    ) -> usize {
        let problem = self.problem;
        let aut = &problem.automaton;
        let new_id = s.added[a];
        let (q_new, new_cost) = {
            let n = run.tree.node(new_id);
            (n.state, n.cost)
        };
        // The states a node at the new point moves to (on its letter):
        // looked up once per new node, not per near node.
        let mut to = std::mem::take(&mut s.to);
        to.clear();
        to.resize(aut.num_states(), false);
        for &q in aut.successors(q_new, ball.letter) {
            to[q] = true;
        }
        let cheaper = |n: &Node, d: f64, to: &[bool]| {
            let c = new_cost + d;
            n.parent.is_some()
                // A relative margin: rounding drift must never make a node
                // its own ancestor's parent.
                && c < n.cost - 1e-9 * (1.0 + n.cost.abs())
                && to[n.state]
        };
        s.rewire.clear();
        if new_cost < s.added_cost[a] {
            // Cheaper than when `dear` was gathered: every near node afresh (rare).
            let (tree, rewire) = (&run.tree, &mut s.rewire);
            let mut offer = |id: NodeId, p: &Point, d: f64| {
                if cheaper(tree.node(id), d, &to) {
                    rewire.push((id, d, *p));
                }
            };
            if ball.nearest_outside {
                offer(ball.nearest, &ball.nearest_point, ball.nearest_d);
            }
            ball.each(
                run,
                |id, n| id < ball.first_new && to[n.state as StateId],
                |id, p, d2, _| offer(id, p, d2.sqrt()),
            );
        } else {
            for &(id, d, p, q) in &s.dear {
                if to[q] && cheaper(run.tree.node(id), d, &to) {
                    s.rewire.push((id, d, p));
                }
            }
        }
        s.rewire.sort_unstable_by_key(|c| c.0);
        let mut rewired = 0;
        for r in 0..s.rewire.len() {
            let (id, d, p) = s.rewire[r];
            let n = run.tree.node(id);
            let (old_cost, old_parent) = (n.cost, n.parent);
            let Some(old_parent) = old_parent else {
                continue;
            };
            if !cheaper(n, d, &to) || !ball.free(problem, &mut s.checked, &p, d) {
                continue;
            }
            let c = new_cost + d;
            run.rewire(id, new_id, c);
            rewired += 1;
            let point = |n: NodeId| run.tree.node(n).point;
            let flow = self.observer.rewired(&Rewired {
                phase: run.phase,
                iteration: self.iteration,
                node: id,
                old_parent,
                new_parent: new_id,
                new_cost: c,
                old_cost,
                points: [point(id), point(old_parent), point(new_id)],
            });
            note(&mut self.halt, flow);
        }
        s.to = to;
        rewired
    }

    /// Adds the nodes at `x` (label `letter`): the candidates of `s.best`
    /// (state -> cheapest cost and parent), closed under stuttering. LTL
    /// without next is stutter-invariant, so re-reading `x`'s own label is a
    /// product transition of length 0: every state it reaches from a node at
    /// `x` gets a node at `x` too, at the same cost, its parent the node it
    /// was reached from. Goals and trivial suffixes then appear where the
    /// task is met, not one step past it. `existing` is a node already at
    /// `x` (a tree's root) to close from. The created ids go to `s.added`.
    pub(super) fn add_closed(
        &mut self,
        run: &mut TreeRun,
        x: Point,
        letter: Letter,
        s: &mut Scratch,
        existing: Option<NodeId>,
    ) {
        let aut = &self.problem.automaton;
        let n = aut.num_states();
        s.via.clear();
        s.via.resize(n, None);
        s.id_of.clear();
        s.id_of.resize(n, None);
        s.open.clear();
        s.added.clear();
        if let Some(id) = existing {
            let node = run.tree.node(id);
            s.best[node.state] = Some((node.cost, id));
            s.id_of[node.state] = Some(id);
        }
        s.open.extend((0..n).filter(|&q| s.best[q].is_some()));
        // Dijkstra over the states at `x`; stutter steps cost 0, so a state
        // keeps the cost it was reached with and settles in cost order
        // (ties by state id, for determinism).
        while !s.open.is_empty() {
            let mut k = 0;
            for j in 1..s.open.len() {
                let (cj, ck) = (s.best[s.open[j]], s.best[s.open[k]]);
                if let (Some((cj, _)), Some((ck, _))) = (cj, ck)
                    && (cj < ck || (cj == ck && s.open[j] < s.open[k]))
                {
                    k = j;
                }
            }
            let q = s.open.swap_remove(k);
            let Some((cost, parent)) = s.best[q] else {
                continue;
            };
            if s.id_of[q].is_none() {
                let parent = match s.via[q] {
                    Some(p) => s.id_of[p].unwrap_or(parent),
                    None => parent,
                };
                let id = run.tree.add(Node {
                    point: x,
                    state: q,
                    letter,
                    parent: Some(parent),
                    cost,
                });
                s.id_of[q] = Some(id);
                s.added.push(id);
                let flow = self.observer.node_added(&NodeAdded {
                    phase: run.phase,
                    iteration: self.iteration,
                    id,
                    node: run.tree.node(id),
                    parent_point: run.tree.node(parent).point,
                });
                note(&mut self.halt, flow);
            }
            for &q2 in aut.successors(q, letter) {
                if s.id_of[q2].is_some() {
                    continue;
                }
                if s.best[q2].is_none_or(|(c2, _)| cost < c2) {
                    if s.best[q2].is_none() {
                        s.open.push(q2);
                    }
                    s.best[q2] = Some((cost, parent));
                    s.via[q2] = Some(q);
                }
            }
        }
    }
}
