//! `nngtl optimum`: the cheapest prefix and the cheapest plan of a task under
//! the planner's own transition rule, by Dijkstra's algorithm over a roadmap
//! times the planning automaton.
//!
//! # The roadmap
//! A shortest path among polygonal obstacles bends only at obstacle corners;
//! the task adds the points where the label changes, which lie on the
//! boundaries of the labeled regions. The roadmap at resolution `K` holds the
//! start, every obstacle vertex in the free space, and `K` points per edge of
//! every region whose label the formula uses (the edge's first vertex and
//! `K - 1` evenly spaced interior points, so the points of `K` are among those
//! of `2K`). Two roadmap points are joined when the planner's transition rule
//! ([`Problem::segment_ok`]) allows the segment.
//!
//! A segment may change the label at most once, so the robot that touches a
//! region and moves on to another one, or leaves a region to come back into
//! it (`GF l1`), needs a waypoint just outside the region. Such a waypoint
//! costs as little as one likes, so every region boundary point has an
//! *exit twin*: the same point moved [`EXIT_OFFSET`] outward (along the
//! edge's normal, or the bisector at a vertex), kept when it is free and
//! outside every region.
//!
//! # The product search
//! A product node is `(point, state)`. From `(x, q)` the robot reads `L(x)`:
//! it may move to any joined point `y`, reaching `(y, q')` for `q'` in
//! `succ(q, L(x))` at cost `|x - y|`, exactly as a tree node's child in the
//! planner. LTL without next is stutter-invariant, so reading `L(x)` again
//! without moving is also allowed: `(x, q) -> (x, q')` at cost `0` (a repeated
//! waypoint, which does not change the trace). A prefix goal is a node
//! `(x, q)` with [`Problem::is_goal_letter`]`(q, L(x))`, as for the planner.
//! The suffix of a goal `(g, f)` is the cheapest product cycle back to it
//! (none needed when `f` loops on `L(g)`); the plan minimises
//! `lambda * prefix + (1 - lambda) * suffix`, as the planner does.
//!
//! Because every planner edge is a roadmap-free straight segment under the
//! same rule, and the roadmap's optimum converges to the continuous one as `K`
//! grows, the optimum is a lower bound on the cost of any plan the planner
//! returns (up to the discretisation error, which the doubling of `K` bounds).
//!
//! May import: `buchi`, `workspace`, `problem`, `plan` (the README's code map; `tests/structure.rs` checks it).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use thiserror::Error;

use crate::buchi::{Letter, StateId};
use crate::plan::{Plan, PlanStats};
use crate::problem::{Problem, ProblemError};
use crate::workspace::Point;

/// How far an exit twin lies outside its region, as a fraction of the
/// workspace width.
pub const EXIT_OFFSET: f64 = 1e-9;

/// Why no optimum could be computed.
#[derive(Debug, Error)]
pub enum OptimumError {
    /// The task cannot be met at all (the same refusals as the planner's).
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// No prefix goal can be reached in the roadmap.
    #[error(
        "no prefix reaches an accepting state in the roadmap at resolution {resolution} ({points} points): the task cannot be met in this workspace (a region it needs is walled off, or it needs a label sequence that disjoint regions cannot produce)"
    )]
    NoPrefix {
        /// The resolution tried last.
        resolution: usize,
        /// Roadmap points.
        points: usize,
    },
    /// Prefix goals exist, but none closes a suffix cycle.
    #[error(
        "{goals} prefix goal(s) reachable in the roadmap at resolution {resolution}, but no suffix cycle closes back to any of them"
    )]
    NoSuffix {
        /// The resolution tried last.
        resolution: usize,
        /// Goals tried.
        goals: usize,
    },
    /// A resolution of 0.
    #[error("the roadmap resolution must be at least 1")]
    BadResolution,
}

/// How to search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimumOptions {
    /// A fixed resolution `K` (the cost at `2K` is computed too, as a check);
    /// `None`: double `K` from 1 until the prefix cost changes by less than
    /// `tolerance` (relative) twice in a row, or `max_resolution` is reached.
    pub resolution: Option<usize>,
    /// Relative change of the prefix cost at which doubling stops.
    pub tolerance: f64,
    /// Largest `K` the doubling tries.
    pub max_resolution: usize,
}

impl Default for OptimumOptions {
    fn default() -> Self {
        OptimumOptions {
            resolution: None,
            tolerance: 1e-4,
            max_resolution: 64,
        }
    }
}

/// A path through the product: waypoints and the automaton state at each.
#[derive(Clone, Debug, PartialEq)]
pub struct ProductPath {
    /// Waypoints (a stutter step repeats a point; repeats are merged).
    pub points: Vec<Point>,
    /// The automaton state at each waypoint (after its stutter steps).
    pub states: Vec<StateId>,
    /// Every automaton state the run passes through, in order, stutter steps included.
    pub visited: Vec<StateId>,
    /// Euclidean length.
    pub cost: f64,
}

/// The optimum at one resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The resolution `K`.
    pub resolution: usize,
    /// Roadmap points.
    pub points: usize,
    /// The cheapest prefix cost (to a goal whose suffix closes).
    pub prefix_cost: f64,
    /// The cheapest plan's weighted total.
    pub total: f64,
}

/// The result of [`optimum`].
#[derive(Clone, Debug, PartialEq)]
pub struct Optimum {
    /// The cheapest prefix to a goal whose suffix closes (the expert path of
    /// the training data; the first-plan length to compare a planner with).
    pub prefix: ProductPath,
    /// The cheapest plan (`lambda * prefix + (1 - lambda) * suffix`).
    pub plan: Plan,
    /// The resolution the plan comes from.
    pub resolution: usize,
    /// Whether the doubling met the tolerance (always `true` for a fixed resolution).
    pub converged: bool,
    /// Every resolution computed, coarsest first.
    pub levels: Vec<Level>,
}

impl Optimum {
    /// Plan statistics for a plan file: no tree, so only zeros.
    pub fn stats(&self) -> PlanStats {
        PlanStats::default()
    }
}

/// Computes the optimum of `problem` (see the module docs).
pub fn optimum(problem: &Problem, opts: &OptimumOptions) -> Result<Optimum, OptimumError> {
    if opts.resolution == Some(0) {
        return Err(OptimumError::BadResolution);
    }
    problem.check_feasible()?;
    let mut levels = Vec::new();
    let mut results = Vec::new();
    match opts.resolution {
        Some(k) => {
            for k in [k, 2 * k] {
                let r = solve(problem, k)?;
                levels.push(r.level.clone());
                results.push(r);
            }
            let first = results.swap_remove(0);
            Ok(Optimum {
                prefix: first.prefix,
                plan: first.plan,
                resolution: k,
                converged: true,
                levels,
            })
        }
        None => {
            let mut k = 1;
            let mut calm = 0;
            let mut last: Option<Solved> = None;
            loop {
                let r = solve(problem, k)?;
                levels.push(r.level.clone());
                let small = last.as_ref().is_some_and(|prev| {
                    let a = prev.level.prefix_cost;
                    let b = r.level.prefix_cost;
                    (a - b).abs() <= opts.tolerance * a.abs().max(b.abs())
                });
                // Two small changes in a row: by symmetry, K and 2K can
                // agree while 4K finds a better touching point.
                calm = if small { calm + 1 } else { 0 };
                let converged = calm >= 2;
                if converged || 2 * k > opts.max_resolution.max(1) {
                    return Ok(Optimum {
                        prefix: r.prefix,
                        plan: r.plan,
                        resolution: k,
                        converged,
                        levels,
                    });
                }
                last = Some(r);
                k *= 2;
            }
        }
    }
}

struct Solved {
    level: Level,
    prefix: ProductPath,
    plan: Plan,
}

/// The roadmap: points, their letters, and the joined pairs with lengths.
pub struct Roadmap {
    /// Points; index 0 is the start.
    pub points: Vec<Point>,
    /// `L(x)` of each point.
    pub letters: Vec<Letter>,
    /// `adj[i]`: `(j, |p_i - p_j|)` for every joined `j != i`.
    pub adj: Vec<Vec<(u32, f64)>>,
}

impl Roadmap {
    /// The roadmap of `problem` at resolution `k` (see the module docs).
    pub fn new(problem: &Problem, k: usize) -> Roadmap {
        let ws = &problem.workspace;
        let mut points = vec![ws.start];
        let push = |p: Point, points: &mut Vec<Point>| {
            if ws.in_bounds(&p) && ws.is_free(&p) && !points.contains(&p) {
                points.push(p);
            }
        };
        for o in &ws.obstacles {
            for v in &o.vertices {
                push(*v, &mut points);
            }
        }
        let offset = EXIT_OFFSET * ws.width();
        for (r, region) in ws.regions.iter().enumerate() {
            if problem.region_letter(r) == 0 {
                continue;
            }
            let vs = &region.polygon.vertices;
            let n = vs.len();
            // Outward unit normals of the edges (i -> i+1).
            let ccw = region.polygon.signed_area() > 0.0;
            let normal = |i: usize| {
                let d = vs[(i + 1) % n] - vs[i];
                let m = if ccw {
                    nalgebra::Vector2::new(d.y, -d.x)
                } else {
                    nalgebra::Vector2::new(-d.y, d.x)
                };
                m / m.norm().max(f64::MIN_POSITIVE)
            };
            for (i, a) in vs.iter().enumerate() {
                let b = vs[(i + 1) % n];
                for j in 0..k {
                    let t = j as f64 / k as f64;
                    let p = a + (b - a) * t;
                    push(p, &mut points);
                    let out = if j == 0 {
                        let m = normal(i) + normal((i + n - 1) % n);
                        m / m.norm().max(f64::MIN_POSITIVE)
                    } else {
                        normal(i)
                    };
                    let twin = p + out * offset;
                    if problem.letter_at(&twin) == 0 && ws.region_at(&twin).is_none() {
                        push(twin, &mut points);
                    }
                }
            }
        }
        let letters: Vec<Letter> = points.iter().map(|p| problem.letter_at(p)).collect();
        let n = points.len();
        let mut adj = vec![Vec::new(); n];
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (&points[i], &points[j]);
                if problem.segment_ok(a, b) {
                    let d = (a - b).norm();
                    adj[i].push((j as u32, d));
                    adj[j].push((i as u32, d));
                }
            }
        }
        Roadmap {
            points,
            letters,
            adj,
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
struct Entry {
    cost: f64,
    node: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // A min-heap on cost, ties by node for determinism.
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

const NONE: u32 = u32::MAX;

/// Dijkstra over the product of `map` and the automaton: `dist` and `pred`
/// per node `point * nq + state`. `seeds` are `(node, cost, pred)`; with
/// `target`, stops when it is settled.
struct Search {
    dist: Vec<f64>,
    pred: Vec<u32>,
}

fn dijkstra(
    problem: &Problem,
    map: &Roadmap,
    seeds: &[(usize, f64, u32)],
    target: Option<usize>,
) -> Search {
    let aut = &problem.automaton;
    let nq = aut.num_states();
    let size = map.points.len() * nq;
    let mut dist = vec![f64::INFINITY; size];
    let mut pred = vec![NONE; size];
    let mut done = vec![false; size];
    let mut heap = BinaryHeap::new();
    for &(v, c, p) in seeds {
        if c < dist[v] {
            dist[v] = c;
            pred[v] = p;
            heap.push(Entry { cost: c, node: v });
        }
    }
    while let Some(Entry { cost, node }) = heap.pop() {
        if done[node] {
            continue;
        }
        done[node] = true;
        if Some(node) == target {
            break;
        }
        let (i, q) = (node / nq, node % nq);
        for &q2 in aut.successors(q, map.letters[i]) {
            let stutter = i * nq + q2;
            if cost < dist[stutter] {
                dist[stutter] = cost;
                pred[stutter] = node as u32;
                heap.push(Entry {
                    cost,
                    node: stutter,
                });
            }
            for &(j, d) in &map.adj[i] {
                let v = j as usize * nq + q2;
                let c = cost + d;
                if c < dist[v] {
                    dist[v] = c;
                    pred[v] = node as u32;
                    heap.push(Entry { cost: c, node: v });
                }
            }
        }
    }
    Search { dist, pred }
}

/// The product nodes from a seed to `end` along `pred`, stopping at `stop`
/// (exclusive) or at a node without predecessor (inclusive).
fn walk_back(pred: &[u32], end: usize, stop: Option<usize>) -> Vec<usize> {
    let mut nodes = vec![end];
    let mut v = end;
    while pred[v] != NONE {
        let p = pred[v] as usize;
        if Some(p) == stop {
            break;
        }
        nodes.push(p);
        v = p;
        if nodes.len() > pred.len() {
            break; // cannot happen with nonnegative costs; never loop forever
        }
    }
    nodes.reverse();
    nodes
}

/// Points and states of a node sequence, with stutter repeats merged.
fn to_path(problem: &Problem, map: &Roadmap, nodes: &[usize]) -> ProductPath {
    let nq = problem.automaton.num_states();
    let mut points: Vec<Point> = Vec::new();
    let mut states: Vec<StateId> = Vec::new();
    let mut visited = Vec::new();
    let mut last_index = usize::MAX;
    let mut cost = 0.0;
    for &v in nodes {
        let (i, q) = (v / nq, v % nq);
        visited.push(q);
        if i == last_index {
            if let Some(s) = states.last_mut() {
                *s = q;
            }
        } else {
            if let Some(prev) = points.last() {
                cost += (map.points[i] - prev).norm();
            }
            points.push(map.points[i]);
            states.push(q);
            last_index = i;
        }
    }
    ProductPath {
        points,
        states,
        visited,
        cost,
    }
}

/// The cheapest cycle from goal node `g = (i, f)` back to itself: its cost
/// and its nodes after `g` up to and including `g`; `Some((0, []))` when `f`
/// loops on `L(x_i)` (the robot stays).
fn suffix(problem: &Problem, map: &Roadmap, g: usize) -> Option<(f64, Vec<usize>)> {
    let aut = &problem.automaton;
    let nq = aut.num_states();
    let (i, f) = (g / nq, g % nq);
    if aut.has_transition(f, map.letters[i], f) {
        return Some((0.0, Vec::new()));
    }
    let mut seeds = Vec::new();
    for &q2 in aut.successors(f, map.letters[i]) {
        seeds.push((i * nq + q2, 0.0, g as u32));
        for &(j, d) in &map.adj[i] {
            seeds.push((j as usize * nq + q2, d, g as u32));
        }
    }
    // `g` itself is not a seed, so reaching it closes a cycle of at least one step.
    let s = dijkstra(problem, map, &seeds, Some(g));
    if !s.dist[g].is_finite() {
        return None;
    }
    let nodes = walk_back(&s.pred, g, Some(g));
    Some((s.dist[g], nodes))
}

fn solve(problem: &Problem, k: usize) -> Result<Solved, OptimumError> {
    let map = Roadmap::new(problem, k);
    let aut = &problem.automaton;
    let nq = aut.num_states();
    let start = aut.initial();
    let pre = dijkstra(problem, &map, &[(start, 0.0, NONE)], None);
    let mut goals: Vec<(f64, usize)> = (0..map.points.len() * nq)
        .filter(|&v| pre.dist[v].is_finite() && problem.is_goal_letter(v % nq, map.letters[v / nq]))
        .map(|v| (pre.dist[v], v))
        .collect();
    if goals.is_empty() {
        return Err(OptimumError::NoPrefix {
            resolution: k,
            points: map.points.len(),
        });
    }
    goals.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let lambda = problem.config.lambda;
    // The cheapest prefix whose suffix closes, and the cheapest plan: goals in
    // order of prefix cost; once lambda * prefix alone reaches the best total
    // (and the cheapest prefix is known), no later goal can do better.
    let mut cheapest_prefix: Option<usize> = None;
    let mut best: Option<(f64, usize, f64, Vec<usize>)> = None;
    for &(c, g) in &goals {
        if cheapest_prefix.is_some() && best.as_ref().is_some_and(|b| lambda * c >= b.0) {
            break;
        }
        let Some((sc, cycle)) = suffix(problem, &map, g) else {
            continue;
        };
        cheapest_prefix.get_or_insert(g);
        let total = lambda * c + (1.0 - lambda) * sc;
        if best.as_ref().is_none_or(|b| total < b.0) {
            best = Some((total, g, sc, cycle));
        }
    }
    let (Some(first), Some((total, g, _, cycle))) = (cheapest_prefix, best) else {
        return Err(OptimumError::NoSuffix {
            resolution: k,
            goals: goals.len(),
        });
    };
    let prefix = to_path(problem, &map, &walk_back(&pre.pred, first, None));
    let plan_prefix = to_path(problem, &map, &walk_back(&pre.pred, g, None));
    let mut cycle_nodes = vec![g];
    cycle_nodes.extend(cycle);
    let cycle_path = to_path(problem, &map, &cycle_nodes);
    let mut suffix_points = cycle_path.points;
    let mut suffix_states = cycle_path.states;
    if suffix_points.len() > 1 && suffix_points.last() != suffix_points.first() {
        // Cannot happen (the cycle ends at g), kept for the contract's shape.
        suffix_points.push(suffix_points[0]);
        suffix_states.push(suffix_states[0]);
    }
    let suffix_cost = cycle_path.cost;
    let plan = Plan {
        prefix: plan_prefix.points.clone(),
        prefix_states: plan_prefix.states.clone(),
        suffix: suffix_points,
        suffix_states,
        prefix_cost: plan_prefix.cost,
        suffix_cost,
        lambda,
        total: lambda * plan_prefix.cost + (1.0 - lambda) * suffix_cost,
    };
    debug_assert!((plan.total - total).abs() <= 1e-9 * (1.0 + total));
    Ok(Solved {
        level: Level {
            resolution: k,
            points: map.points.len(),
            prefix_cost: prefix.cost,
            total: plan.total,
        },
        prefix,
        plan,
    })
}
