//! Biased sampling, steps S-1 to S-6 of the paper (after TL-RRT*): pick an
//! accepting state, a tree node close to it, two successor states that make
//! progress, a region whose label takes the next step, and sample toward the
//! next vertex of the visibility-graph shortest path to it.
//!
//! "Close" is measured in waypoint steps over the product of the automaton with
//! the workspace's label adjacency ([`Problem::approach_distances`],
//! [`Problem::return_distances`]), not by the automaton distance `rho`: it
//! accounts for the node's current label, and for the free space the robot
//! must cross between two regions (distinct region labels are never read at
//! consecutive waypoints).

use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::{Decision, PlannerRng, Sample, SampleContext, Sampler};
use crate::buchi::{Letter, StateId, UNREACHABLE};
use crate::nn::encode::{self, GRID};
use crate::nn::{ModelError, Models, Predictions};
use crate::problem::{Problem, letters_adjacent};
use crate::tree::NodeId;
use crate::tree::Phase;
use crate::workspace::raster::rasterize;
use crate::workspace::{Cell, Point, VisibilityGraph};

/// Where a biased sample was aimed (steps S-4, S-5).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The letter of the region aimed at: the first region label along a
    /// shortest product path from `x_closest` (S-3), or `None` when aiming at
    /// the suffix root.
    pub letter: Option<Letter>,
    /// The region aimed at, if any.
    pub region: Option<usize>,
    /// Waypoint steps along that path until the robot reads `letter` (or, for
    /// the suffix root, until the cycle closes). `1`: the next waypoint; more
    /// when it must first cross the free space (e.g. leave the region it is in).
    pub steps: u32,
    /// `x^L`: the region's centroid, or the suffix root.
    pub point: Point,
    /// `x^target`: the second vertex of the shortest path from `x_closest` to `point`.
    pub waypoint: Point,
    /// Whether the visibility graph has a free path from `x_closest` to
    /// `point`; without one (`point` walled off, or inside an obstacle's
    /// shadow the graph cannot see around) the waypoint is `point` itself.
    pub path: bool,
}

/// Every choice a biased draw made, in the order of steps S-1 to S-6.
///
/// Distances are waypoint steps over the product of the automaton with the
/// workspace's label adjacency: [`Problem::approach_distances`] for the
/// prefix tree, [`Problem::return_distances`] for a suffix tree.
#[derive(Clone, Debug, PartialEq)]
pub struct BiasedDecision {
    /// S-1: the feasible accepting state aimed at.
    pub accepting: StateId,
    /// S-2: the distance of the tree nodes closest to the goal, `D_min`'s level
    /// ([`UNREACHABLE`] when no node can reach it).
    pub d_min: u32,
    /// S-2: whether the `p_closest` coin chose among `D_min` (else among all nodes).
    pub from_d_min: bool,
    /// S-2: the chosen node.
    pub closest: NodeId,
    /// S-2: its automaton state.
    pub q_closest: StateId,
    /// S-2: its letter (`0`: outside every region of the formula).
    pub letter_closest: Letter,
    /// S-2: its distance (`d_min` when chosen from `D_min`).
    pub d_closest: u32,
    /// S-3: `(s1, s2)` on a shortest product path: `s1 ∈ δ(q_closest,
    /// L(x_closest))` is the next node's state and `s2` the state reading the
    /// next node's label leads to; `s2` is the accepting state when the next
    /// node already is a goal (or, in a suffix, closes the cycle). `None` when
    /// the chosen node cannot reach the goal.
    pub succ: Option<(StateId, StateId)>,
    /// S-4, S-5: the target, when there is one.
    pub target: Option<Target>,
    /// S-6: whether the `y_rand` coin chose to sample toward the target.
    pub toward_target: bool,
    /// S-6: the distance and heading drawn, when sampling toward the target.
    pub polar: Option<(f64, f64)>,
    /// Why the draw fell back to uniform sampling, if it did.
    pub fallback: Option<&'static str>,
    /// What the networks decided (NN-guided strategy only).
    pub nn: Option<NnDecision>,
}

/// The choices of an NN-guided draw (C-1 and C-2 of the paper).
#[derive(Clone, Debug, PartialEq)]
pub struct NnDecision {
    /// C-1: whether the `alpha` coin let StateNet's probabilities weight the
    /// choices of S-1 to S-3 (else they are uniform, as in biased).
    pub statenet: bool,
    /// StateNet's probability of the accepting state (S-1).
    pub p_accepting: f32,
    /// StateNet's probability of `q_closest` (S-2).
    pub p_closest: f32,
    /// StateNet's probabilities of the successor states `(s1, s2)` (S-3).
    pub p_succ: Option<(f32, f32)>,
    /// C-2: the rectangle between `x^L` and `x_closest` (lower-left, upper-right)
    /// that x_rand was drawn in, when it was.
    pub rect: Option<(Point, Point)>,
    /// C-2: the heatmap cell `(row, col)` drawn.
    pub cell: Option<(usize, usize)>,
    /// C-2: that cell's heatmap value, and its share of the rectangle's total weight.
    pub cell_weight: Option<(f32, f64)>,
}

/// The biased sampler: owns the visibility graph of its workspace and an index
/// of the current tree's nodes by product state.
#[derive(Debug)]
pub struct BiasedSampler {
    visibility: VisibilityGraph,
    centroids: Vec<Point>,
    /// Suffix roots whose shortest-path tree is already in `visibility`.
    roots: Vec<Point>,
    /// Stride of `groups`: the problem's number of letters.
    num_letters: usize,
    /// `groups[q * num_letters + l]`: the nodes of the current tree in state
    /// `q` at letter `l`, in id order. Trees only grow and a node's state and
    /// point never change, so new nodes are appended as they appear: amortised
    /// O(1) per node, and S-2 looks at O(#states x #letters) groups per draw.
    groups: Vec<Vec<NodeId>>,
    /// How many nodes of the current tree are in `groups`.
    grouped: usize,
    /// The tree `groups` describes: its phase, root point and root state.
    grouped_tree: Option<(Phase, Point, StateId)>,
    /// The networks, for the NN-guided strategy.
    guide: Option<Guide>,
}

/// What the NN-guided strategy adds to the biased steps: the networks, and
/// their predictions for the current tree root.
#[derive(Debug)]
struct Guide {
    models: Models,
    alpha: f64,
    /// Free (non-obstacle) cells of the `GRID x GRID` raster.
    free: Vec<bool>,
    /// The tree the predictions are for, and the predictions.
    current: Option<((Phase, Point), Predictions)>,
    /// Row prefix sums of the current heatmap (see [`row_prefix_sums`]).
    cum: Vec<f64>,
}

impl BiasedSampler {
    /// Builds the visibility graph and the region centroids once for `problem`.
    pub fn new(problem: &Problem) -> BiasedSampler {
        let num_letters = problem.num_letters();
        BiasedSampler {
            visibility: VisibilityGraph::new(&problem.workspace),
            centroids: problem
                .workspace
                .regions
                .iter()
                .map(|r| r.polygon.centroid())
                .collect(),
            roots: Vec::new(),
            num_letters,
            groups: vec![Vec::new(); problem.automaton.num_states() * num_letters],
            grouped: 0,
            grouped_tree: None,
            guide: None,
        }
    }

    /// The NN-guided sampler (C-1, C-2): the biased steps with StateNet's
    /// probabilities weighting the state choices (with probability `alpha`)
    /// and PathNet's heatmap placing x_rand. Fails when the problem does not
    /// fit the networks.
    pub fn guided(problem: &Problem, models: Models) -> Result<BiasedSampler, ModelError> {
        encode::check_fits(problem)?;
        let raster = rasterize(&problem.workspace, GRID);
        let free = raster.cells.iter().map(|c| *c != Cell::Obstacle).collect();
        let mut s = BiasedSampler::new(problem);
        s.guide = Some(Guide {
            models,
            alpha: problem.config.alpha,
            free,
            current: None,
            cum: Vec::new(),
        });
        Ok(s)
    }

    /// The predictions for the current tree, when NN-guided.
    pub fn predictions(&self) -> Option<&Predictions> {
        self.guide.as_ref()?.current.as_ref().map(|c| &c.1)
    }

    /// Brings `groups` up to date with `ctx.tree`: starts over for a new tree
    /// (one holding only its root, another phase or root, or fewer nodes than
    /// indexed), then appends the nodes added since the last draw.
    fn sync_groups(&mut self, ctx: &SampleContext<'_>) {
        let tree = ctx.tree;
        let root = tree.node(0);
        let key = (ctx.phase, root.point, root.state);
        if tree.len() == 1 || tree.len() < self.grouped || self.grouped_tree != Some(key) {
            self.groups.iter_mut().for_each(Vec::clear);
            self.grouped = 0;
            self.grouped_tree = Some(key);
        }
        for id in self.grouped..tree.len() {
            let n = tree.node(id);
            self.groups[n.state * self.num_letters + n.letter].push(id);
        }
        self.grouped = tree.len();
    }
}

/// A target just outside region `r` (2% of the width past the boundary
/// point nearest to `x`), for a node that must leave `r` to come back; `None`
/// when that point is not free.
fn exit_target(problem: &Problem, x: &Point, r: usize) -> Option<Target> {
    let poly = &problem.workspace.regions[r].polygon;
    let q = poly.nearest_boundary_point(x);
    let out = if (q - x).norm() > 1e-12 {
        (q - x).normalize()
    } else {
        let c = poly.centroid();
        if (q - c).norm() > 1e-12 {
            (q - c).normalize()
        } else {
            return None;
        }
    };
    let exit = q + out * (0.02 * problem.length_scale());
    (problem.workspace.is_free(&exit) && problem.letter_at(&exit) == 0).then_some(Target {
        letter: Some(0),
        region: None,
        steps: 1,
        point: exit,
        waypoint: exit,
        path: true,
    })
}

/// S-5: the next vertex of the visibility-graph shortest path from `from`
/// to `to`, and whether there is such a path (else `to` itself).
fn aim(visibility: &VisibilityGraph, from: &Point, to: &Point) -> (Point, bool) {
    match visibility.next_waypoint(from, to) {
        Some(w) => (w, true),
        None => (*to, false),
    }
}

/// S-4 and S-5: the target `point` (with its letter, region and steps) and
/// the waypoint toward it from `x_c` (S-5: [`aim`]).
fn aimed(
    visibility: &VisibilityGraph,
    x_c: &Point,
    letter: Option<Letter>,
    region: Option<usize>,
    steps: u32,
    point: Point,
) -> Target {
    let (waypoint, path) = aim(visibility, x_c, &point);
    Target {
        letter,
        region,
        steps,
        point,
        waypoint,
        path,
    }
}

/// Uniform index in `0..n` (`n > 0`).
fn pick(rng: &mut PlannerRng, n: usize) -> usize {
    rng.random_range(0..n)
}

/// An index drawn with probability proportional to `weights` (each at least
/// a small floor, so that every option stays possible).
fn pick_weighted(rng: &mut PlannerRng, weights: impl Iterator<Item = f32> + Clone) -> usize {
    const FLOOR: f64 = 1e-3;
    let total: f64 = weights.clone().map(|w| f64::from(w).max(FLOOR)).sum();
    let mut u = rng.random::<f64>() * total;
    let mut last = 0;
    for (k, w) in weights.enumerate() {
        let w = f64::from(w).max(FLOOR);
        if u < w {
            return k;
        }
        u -= w;
        last = k;
    }
    last
}

/// Per-row prefix sums of PathNet's heatmap over the free cells:
/// `cum[r * (GRID + 1) + c]` is the weight of cells `(r, 0..c)`. Built once
/// per tree root, so that C-2 draws in O(rows + log columns).
fn row_prefix_sums(heatmap: &[f32], free: &[bool]) -> Vec<f64> {
    let mut cum = vec![0.0; GRID * (GRID + 1)];
    for r in 0..GRID {
        let mut acc = 0.0;
        for c in 0..GRID {
            let k = r * GRID + c;
            if free[k] {
                acc += f64::from(heatmap[k].max(0.0));
            }
            cum[r * (GRID + 1) + c + 1] = acc;
        }
    }
    cum
}

/// What a C-2 draw chose: the point, the rectangle (lower-left,
/// upper-right), the cell, its heatmap value and its share of the rectangle's weight.
type HeatmapDraw = (Point, (Point, Point), (usize, usize), f32, f64);

/// C-2: a heatmap cell inside the rectangle spanned by `a` and `b` (at least
/// the cells they lie in), drawn with probability proportional to PathNet's
/// value among the free cells (uniformly when they are all 0), and a point
/// uniform in it.
fn sample_heatmap(
    problem: &Problem,
    heatmap: &[f32],
    cum: &[f64],
    a: &Point,
    b: &Point,
    rng: &mut PlannerRng,
) -> HeatmapDraw {
    let ws = &problem.workspace;
    let (w, h) = (ws.max.x - ws.min.x, ws.max.y - ws.min.y);
    let col = |x: f64| (((x - ws.min.x) / w * GRID as f64).floor().max(0.0) as usize).min(GRID - 1);
    let row = |y: f64| (((ws.max.y - y) / h * GRID as f64).floor().max(0.0) as usize).min(GRID - 1);
    let (c0, c1) = (col(a.x).min(col(b.x)), col(a.x).max(col(b.x)));
    let (r0, r1) = (row(a.y).min(row(b.y)), row(a.y).max(row(b.y)));
    let stride = GRID + 1;
    let row_weight = |r: usize| cum[r * stride + c1 + 1] - cum[r * stride + c0];
    let total: f64 = (r0..=r1).map(row_weight).sum();
    let count = (r1 - r0 + 1) * (c1 - c0 + 1);
    let (r, c) = if total > 0.0 {
        let mut u = rng.random::<f64>() * total;
        let mut r = r1;
        for rr in r0..=r1 {
            let wr = row_weight(rr);
            if u < wr {
                r = rr;
                break;
            }
            u -= wr;
        }
        // The first column whose prefix passes u, within the row's range.
        let base = cum[r * stride + c0];
        let target = base + u;
        let slice = &cum[r * stride + c0 + 1..=r * stride + c1 + 1];
        let k = slice.partition_point(|&v| v <= target).min(c1 - c0);
        // Skip zero-weight cells the partition may land on at the edge.
        let mut c = c0 + k;
        while c > c0 && cum[r * stride + c + 1] - cum[r * stride + c] <= 0.0 {
            c -= 1;
        }
        (r, c)
    } else {
        let k = pick(rng, count);
        (r0 + k / (c1 - c0 + 1), c0 + k % (c1 - c0 + 1))
    };
    let (dx, dy) = (w / GRID as f64, h / GRID as f64);
    let p = Point::new(
        ws.min.x + (c as f64 + rng.random::<f64>()) * dx,
        ws.max.y - (r as f64 + rng.random::<f64>()) * dy,
    );
    let lo = Point::new(ws.min.x + c0 as f64 * dx, ws.max.y - (r1 + 1) as f64 * dy);
    let hi = Point::new(ws.min.x + (c1 + 1) as f64 * dx, ws.max.y - r0 as f64 * dy);
    let cell_w = cum[r * stride + c + 1] - cum[r * stride + c];
    let share = if total > 0.0 {
        cell_w / total
    } else {
        1.0 / count as f64
    };
    (p, (lo, hi), (r, c), heatmap[r * GRID + c], share)
}

/// One step of a shortest product path: a product successor `(q', l')` of
/// `(q, l)` whose distance in `dist` is `r - 1`, drawn uniformly among them;
/// `None` when there is none (`r` is `0` or not `(q, l)`'s distance).
fn step_closer(
    problem: &Problem,
    dist: &[u32],
    (q, l): (StateId, Letter),
    r: u32,
    rng: &mut PlannerRng,
    weights: Option<&[f32]>,
) -> Option<(StateId, Letter)> {
    if r == 0 || r == UNREACHABLE {
        return None;
    }
    let nl = problem.num_letters();
    let succ = problem.automaton.successors(q, l);
    let fits = |q2: StateId, b: Letter| letters_adjacent(l, b) && dist[q2 * nl + b] == r - 1;
    let count = succ
        .iter()
        .map(|&q2| (0..nl).filter(|&b| fits(q2, b)).count())
        .sum::<usize>();
    if count == 0 {
        return None;
    }
    if let Some(w) = weights {
        let options: Vec<(StateId, Letter)> = succ
            .iter()
            .flat_map(|&q2| (0..nl).filter(move |&b| fits(q2, b)).map(move |b| (q2, b)))
            .collect();
        let k = pick_weighted(rng, options.iter().map(|&(q2, _)| w[q2]));
        return options.get(k).copied();
    }
    let mut k = pick(rng, count);
    for &q2 in succ {
        for b in 0..nl {
            if fits(q2, b) {
                if k == 0 {
                    return Some((q2, b));
                }
                k -= 1;
            }
        }
    }
    None
}

impl Sampler for BiasedSampler {
    fn name(&self) -> &'static str {
        if self.guide.is_some() { "nn" } else { "biased" }
    }

    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Predictions>, String> {
        let Some(guide) = self.guide.as_mut() else {
            return Ok(None);
        };
        let root = ctx.tree.node(0).point;
        let key = (ctx.phase, root);
        if guide.current.as_ref().is_none_or(|c| c.0 != key) {
            let p = guide
                .models
                .predict(ctx.problem, &root)
                .map_err(|e| e.to_string())?;
            guide.cum = row_prefix_sums(&p.heatmap, &guide.free);
            guide.current = Some((key, p));
        }
        Ok(guide.current.as_ref().map(|c| &c.1))
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Sample {
        let problem = ctx.problem;
        let aut = &problem.automaton;
        let cfg = &problem.config;
        let tree = ctx.tree;
        // S-1: the accepting state: fixed for a suffix tree, drawn for the
        // prefix among those whose cycle can close in the workspace, at every
        // draw. (Drawing it once per tree, as the reference code does, was
        // measured on the 200 benchmark instances x 3 seeds: median 43 -> 40
        // but mean 74.8 -> 78.4 iterations and 9 of 600 runs without a plan,
        // a tree committed to a hard accepting state; not kept.)
        if ctx.cycle.is_none()
            && problem.goal_states().is_empty()
            && aut.feasible_accepting().is_empty()
        {
            // Nothing to aim at (the planner refuses such problems before sampling).
            return Sample {
                point: problem.workspace.sample_free(rng),
                decision: Decision::Uniform,
            };
        }
        // C-1: the alpha coin decides whether StateNet weights the state choices.
        let probs_vec: Option<Vec<f32>> = self
            .guide
            .as_ref()
            .and_then(|g| g.current.as_ref().map(|c| (g.alpha, &c.1.state_prob)))
            .and_then(|(alpha, p)| rng.random_bool(alpha.clamp(0.0, 1.0)).then(|| p.clone()));
        let probs = probs_vec.as_deref();
        let guided = self.guide.as_ref().is_some_and(|g| g.current.is_some());
        let accepting = match ctx.cycle {
            Some((q, _)) => q,
            None => {
                let f = match problem.goal_states() {
                    [] => aut.feasible_accepting(),
                    f => f,
                };
                match probs {
                    Some(p) => f[pick_weighted(rng, f.iter().map(|&q| p[q]))],
                    None => f[pick(rng, f.len())],
                }
            }
        };
        // Distances to the goal: a prefix goal in `accepting`, or back to the
        // suffix root (a node at distance 1 can close the cycle).
        let dist: &[u32] = match ctx.cycle {
            Some((q, _)) => problem.return_distances(q, tree.node(0).letter),
            None => problem.approach_distances(accepting),
        }
        .unwrap_or(&[]);
        let nl = self.num_letters;
        let d_of = |k: usize| dist.get(k).copied().unwrap_or(UNREACHABLE);
        // S-2: D_min, the nodes whose product state is closest to the goal.
        self.sync_groups(ctx);
        let mut d_min = UNREACHABLE;
        for (k, g) in self.groups.iter().enumerate() {
            if !g.is_empty() {
                d_min = d_min.min(d_of(k));
            }
        }
        let from_d_min = rng.random_bool(cfg.p_closest);
        let closest = if from_d_min && d_min != UNREACHABLE {
            let level = || {
                self.groups
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| d_of(k) == d_min)
            };
            let total: usize = level().map(|(_, g)| g.len()).sum();
            match probs {
                Some(p) => {
                    // Each node of D_min weighted by its state's probability.
                    let groups: Vec<(usize, &Vec<NodeId>)> =
                        level().filter(|(_, g)| !g.is_empty()).collect();
                    let weights = groups.iter().map(|(k, g)| p[k / nl] * g.len() as f32);
                    let (_, g) = groups[pick_weighted(rng, weights)];
                    g[pick(rng, g.len())]
                }
                None => {
                    let mut k = pick(rng, total);
                    let mut chosen = 0;
                    for (_, nodes) in level() {
                        if k < nodes.len() {
                            chosen = nodes[k];
                            break;
                        }
                        k -= nodes.len();
                    }
                    chosen
                }
            }
        } else {
            // The other 1 - p_closest: any node. The paper's "a node outside
            // D_min" was measured on the 200 benchmark instances x 3 seeds:
            // no better (median 43 -> 45, mean 74.8 -> 77.8 iterations), so
            // the draw stays over the whole tree.
            pick(rng, tree.len())
        };
        let node = tree.node(closest);
        let (q_closest, letter_closest) = (node.state, node.letter);
        let depart = d_of(q_closest * nl + letter_closest);
        let mut decision = BiasedDecision {
            accepting,
            d_min,
            from_d_min,
            closest,
            q_closest,
            letter_closest,
            d_closest: depart,
            succ: None,
            target: None,
            toward_target: false,
            polar: None,
            fallback: None,
            nn: guided.then(|| NnDecision {
                statenet: probs.is_some(),
                p_accepting: self.predictions().map_or(0.0, |p| p.state_prob[accepting]),
                p_closest: self.predictions().map_or(0.0, |p| p.state_prob[q_closest]),
                p_succ: None,
                rect: None,
                cell: None,
                cell_weight: None,
            }),
        };
        // S-3 to S-5: what to aim at.
        let x_c = node.point;
        // Where the walk along a shortest product path stops: at a prefix
        // goal, or one step before the suffix root.
        let end = if ctx.cycle.is_some() { 1 } else { 0 };
        if let (1, Some((_, root))) = (depart, ctx.cycle) {
            // The node can close the cycle: aim at the root.
            if !self.roots.contains(&root) {
                self.visibility.add_target(&root);
                self.roots.push(root);
            }
            decision.succ = Some((q_closest, accepting));
            decision.target = Some(aimed(&self.visibility, &x_c, None, None, 1, root));
        } else if depart != UNREACHABLE && depart > end {
            // Walk a shortest product path: its first two states are S-3's
            // pair; the first region label on it is S-4's letter. From inside a
            // region the next waypoint reads that region's letter or none, so a
            // different region is only reached after leaving through the free
            // space: the walk looks past those free-space steps.
            let mut cur = (q_closest, letter_closest);
            let mut r = depart;
            let mut s1 = None;
            let mut s2 = None;
            let mut found: Option<(Letter, u32)> = None;
            let mut taken = 0u32;
            while r > end && (s2.is_none() || found.is_none()) {
                let Some(next) = step_closer(problem, dist, cur, r, rng, probs) else {
                    break;
                };
                taken += 1;
                r -= 1;
                cur = next;
                if s1.is_none() {
                    s1 = Some(next.0);
                } else if s2.is_none() {
                    s2 = Some(next.0);
                }
                if found.is_none() && next.1 != 0 {
                    found = Some((next.1, taken));
                }
            }
            if let Some(s1) = s1 {
                let pair = (s1, s2.unwrap_or(accepting));
                decision.succ = Some(pair);
                if let (Some(nn), Some(p)) = (decision.nn.as_mut(), self.predictions()) {
                    nn.p_succ = Some((p.state_prob[pair.0], p.state_prob[pair.1]));
                }
            }
            // S-4: a region with that letter. The region the node is in when
            // the robot should stay in it; another one of the same label when it
            // must leave first.
            let here = problem.workspace.region_at(&x_c);
            let region = match found {
                Some((l, 1)) if l == letter_closest => here,
                Some((l, _)) => {
                    let rs = problem.regions_of_letter(l);
                    let others = rs.iter().filter(|&&r| Some(r) != here).count();
                    if others == 0 {
                        None
                    } else {
                        let k = pick(rng, others);
                        rs.iter().copied().filter(|&r| Some(r) != here).nth(k)
                    }
                }
                None => None,
            };
            match (found, region, ctx.cycle) {
                (Some((l, k)), Some(r), _) => {
                    let goal = self.centroids[r];
                    decision.target =
                        Some(aimed(&self.visibility, &x_c, Some(l), Some(r), k, goal));
                }
                (Some((l, _)), None, _) if here.is_some_and(|h| problem.region_letter(h) == l) => {
                    // The next region is the one the node is in, after a
                    // step outside (`GF l1` from inside l1): aim just outside
                    // it first, at the nearest way out.
                    match here.and_then(|h| exit_target(problem, &x_c, h)) {
                        Some(t) => decision.target = Some(t),
                        None => {
                            decision.fallback =
                                Some("the way out of the region the node is in is blocked")
                        }
                    }
                }
                (Some(_), None, _) => {
                    decision.fallback = Some("the region to reach next is the one being left");
                }
                (None, _, Some((_, root))) if r == end => {
                    // Only free-space steps before the cycle closes: the root.
                    if !self.roots.contains(&root) {
                        self.visibility.add_target(&root);
                        self.roots.push(root);
                    }
                    decision.target = Some(aimed(&self.visibility, &x_c, None, None, depart, root));
                }
                (None, _, _) => {
                    decision.fallback = Some("the next steps need no region");
                }
            }
        } else if depart == UNREACHABLE {
            decision.fallback = Some("the chosen node cannot reach the goal");
        } else {
            decision.fallback = Some("the chosen node already is a goal");
        }
        // S-6: toward the waypoint with probability y_rand.
        if let Some(t) = &decision.target {
            decision.toward_target = rng.random_bool(cfg.y_rand);
            if let (true, Some(guide)) = (decision.toward_target, self.guide.as_ref())
                && let Some((_, pred)) = guide.current.as_ref()
            {
                // C-2: x_rand from PathNet's heatmap over the rectangle
                // between x^L and x_closest (S-5 and S-6 replaced).
                for _ in 0..16 {
                    let (p, rect, cell, v, share) =
                        sample_heatmap(problem, &pred.heatmap, &guide.cum, &t.point, &x_c, rng);
                    if problem.workspace.is_free(&p) {
                        if let Some(nn) = decision.nn.as_mut() {
                            nn.rect = Some(rect);
                            nn.cell = Some(cell);
                            nn.cell_weight = Some((v, share));
                        }
                        return Sample {
                            point: p,
                            decision: Decision::Biased(Box::new(decision)),
                        };
                    }
                }
                decision.fallback = Some("16 heatmap draws left the free space");
            } else if decision.toward_target {
                // The distance sd is a fraction of the same length scale as
                // the step (sqrt of the free area, not the width). Measured
                // against the width, x 3 seeds: 200 instances (seed 2024)
                // mean 74.6 -> 68.2 iterations, 240 instances (seed 4242)
                // 122.0 -> 130.8: no clear effect; kept for workspaces that
                // are not squares.
                let width = problem.length_scale();
                // Toward the waypoint; when x_closest already is the waypoint
                // (a region corner it stands on), toward x^L; when it is x^L
                // too, any heading (atan2(0, 0) would always point east).
                let dir = if (t.waypoint - x_c).norm() > 1e-12 {
                    t.waypoint - x_c
                } else {
                    t.point - x_c
                };
                let heading0 = if dir.norm() > 1e-12 {
                    dir.y.atan2(dir.x)
                } else {
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
                };
                let dist = Normal::new(0.0, cfg.distance_sd * width).ok();
                let head = Normal::new(heading0, cfg.heading_sd).ok();
                if let (Some(dist), Some(head)) = (dist, head) {
                    // A draw past the bounds or into an obstacle is drawn
                    // again (clamping onto the bounds was measured: it piles
                    // samples on the border, 43 -> 57 median iterations on
                    // the 200 benchmark instances x 3 seeds); after 16 the
                    // draw is uniform, and the decision says so.
                    for _ in 0..16 {
                        let d: f64 = dist.sample(rng).abs();
                        let h: f64 = head.sample(rng);
                        let p = Point::new(x_c.x + d * h.cos(), x_c.y + d * h.sin());
                        if problem.workspace.is_free(&p) {
                            decision.polar = Some((d, h));
                            return Sample {
                                point: p,
                                decision: Decision::Biased(Box::new(decision)),
                            };
                        }
                    }
                }
                decision.fallback = Some("16 draws toward the target left the free space");
            }
        }
        Sample {
            point: problem.workspace.sample_free(rng),
            decision: Decision::Biased(Box::new(decision)),
        }
    }
}

#[cfg(test)]
mod heatmap_tests {
    use super::*;
    use crate::problem::Scenario;
    use rand::SeedableRng;

    fn problem() -> Problem {
        let text = "formula = \"<> l1\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.1, 0.1]\n[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]\n";
        let sc = Scenario::from_toml_str(text, "t.toml").expect("scenario");
        crate::problem::problem_of(&sc, None).expect("problem")
    }

    #[test]
    fn draws_follow_the_heatmap_inside_the_rectangle_only() {
        let p = problem();
        let mut heat = vec![0.0f32; GRID * GRID];
        // Hot cells: (50, 60) inside the rectangle, (150, 150) outside it.
        heat[50 * GRID + 60] = 0.9;
        heat[150 * GRID + 150] = 1.0;
        let free = vec![true; GRID * GRID];
        let cum = row_prefix_sums(&heat, &free);
        let (a, b) = (Point::new(0.1, 0.9), Point::new(0.5, 0.5));
        let mut rng = PlannerRng::seed_from_u64(1);
        for _ in 0..50 {
            let (pt, (lo, hi), cell, v, share) = sample_heatmap(&p, &heat, &cum, &a, &b, &mut rng);
            assert_eq!(cell, (50, 60));
            assert_eq!(v, 0.9);
            assert!((share - 1.0).abs() < 1e-12);
            // The point lies in that cell: x in [0.3, 0.305], y in [0.745, 0.75].
            assert!(
                (0.3..=0.305).contains(&pt.x) && (0.745..=0.75).contains(&pt.y),
                "{pt}"
            );
            assert!(lo.x <= 0.1 && lo.y <= 0.5 && hi.x >= 0.5 && hi.y >= 0.9);
        }
        // The same cell behind an obstacle weighs nothing: uniform over the rectangle.
        let mut blocked = free.clone();
        blocked[50 * GRID + 60] = false;
        let cum = row_prefix_sums(&heat, &blocked);
        let mut seen = std::collections::HashSet::new();
        for _ in 0..200 {
            let (_, _, cell, _, _) = sample_heatmap(&p, &heat, &cum, &a, &b, &mut rng);
            assert!(
                (19..=100).contains(&cell.0) && (20..=100).contains(&cell.1),
                "{cell:?}"
            );
            seen.insert(cell);
        }
        assert!(
            seen.len() > 150,
            "spread over the rectangle: {}",
            seen.len()
        );
    }

    #[test]
    fn two_hot_cells_are_drawn_in_proportion() {
        let p = problem();
        let mut heat = vec![0.0f32; GRID * GRID];
        heat[10 * GRID + 10] = 0.75;
        heat[12 * GRID + 14] = 0.25;
        let cum = row_prefix_sums(&heat, &vec![true; GRID * GRID]);
        let (a, b) = (Point::new(0.0, 1.0), Point::new(0.2, 0.8));
        let mut rng = PlannerRng::seed_from_u64(7);
        let n = 4000;
        let first = (0..n)
            .filter(|_| sample_heatmap(&p, &heat, &cum, &a, &b, &mut rng).2 == (10, 10))
            .count();
        let share = first as f64 / n as f64;
        assert!((share - 0.75).abs() < 0.03, "{share}");
    }
}
