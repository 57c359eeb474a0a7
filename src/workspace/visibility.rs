//! The visibility graph of the obstacles (petgraph), for the biased sampler.
//!
//! Nodes are the obstacles' **exact** convex corners (reflex and straight
//! vertices never lie inside a shortest path), minus those in another
//! obstacle's interior, numbered in obstacle and vertex order (a point that
//! is a corner of several obstacles is one node, found by hashing). Two
//! nodes are joined when the segment between them meets no obstacle's
//! interior and is **tangent** at both ends: at some convex corner of an
//! obstacle there, the corner's two edges lie on one side of the segment's
//! line (or on it). Obstacles are open, so paths may touch corners and run
//! along edges, exactly as the transition rule
//! ([`super::Geometry::segment_ok`]) allows; no outward offset is applied.
//! The bounds are convex, so a segment between points in them stays in them.
//!
//! Why tangency loses no shortest path: where a shortest path turns at a
//! point, something blocks the shortcut arbitrarily close to it, inside the
//! turn; only a convex corner of an obstacle can (an edge or a reflex corner
//! leaves a convex free wedge there), and that corner's wedge then lies
//! between the path's two segments, on one side of each segment's line.
//! So every segment of a shortest path between two of its turns is an edge,
//! and a node a shortest path turns at has the distance to the target it has
//! in the full graph of visible pairs (which the graph was before: same
//! nodes, same weights; only sums of equal real length may round
//! differently). A node's distance as a path's *start* can be longer (its
//! first edge need not be tangent there), but the first node of a shortest
//! path from a point is a turn of that path, so the same node is chosen
//! (checked against the full graph in this module's tests).
//! Candidate pairs are tested in that order, cheapest first: tangency by
//! orientation signs, then visibility through the geometry's broad phase.
//!
//! Queries connect `from` and `to` to the nodes they see on the fly. Since
//! the sampler's targets are region centroids ([`super::Polygon::centroid`]),
//! [`VisibilityGraph::new`] precomputes a shortest-path tree towards each
//! region's centroid: for each node, its distance to the target and its next
//! hop. [`VisibilityGraph::next_waypoint`] to such a target then finds the
//! node `v` seen from `from` minimising `|from - v| + dist(v)` (ties to the
//! lower node index): over all nodes in index order when there are few, else
//! over a grid of the nodes: cells are visited in increasing order of a
//! lower bound of that sum (`|from - cell| + |cell - target|`, the distance
//! to the target being at least the straight line), their nodes queued by
//! the sum, and the best queued node is tested for visibility once no
//! unvisited cell can hold a better one; the first visible one is the answer.
//! Other targets (e.g. a suffix tree's root) work too: their trees are
//! computed on first use and kept in a small cache (the 8 most recent), or
//! can be added up front with [`VisibilityGraph::add_target`].

use super::broad::{Buckets, CellGrid};
use super::predicates::orient;
use super::{Aabb, Geometry, Point, Workspace};
use petgraph::graph::{NodeIndex, UnGraph};
use rayon::prelude::*;
use std::cell::RefCell;
use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap};
use std::sync::{Arc, Mutex};

/// How many trees towards non-precomputed targets are kept.
const CACHE: usize = 8;

/// Up to this many nodes, [`VisibilityGraph::next_waypoint`] scans every node.
const SCAN: usize = 256;

/// Shortest-path tree towards one target point.
#[derive(Clone, Debug)]
struct Tree {
    target: Point,
    /// Shortest distance from each node to the target (infinite when cut off).
    dist: Vec<f64>,
    /// Next node on the way, `None` when the target is next (or unreachable).
    next: Vec<Option<usize>>,
}

/// The nodes in a grid, for [`VisibilityGraph::next_waypoint`].
#[derive(Clone, Debug)]
struct NodeGrid {
    grid: CellGrid,
    nodes: Buckets<u32>,
    /// Each cell's box, widened to hold every point of the cell.
    boxes: Vec<Aabb>,
}

/// Visibility graph of a workspace's obstacles, built once per scenario.
#[derive(Debug)]
pub struct VisibilityGraph {
    geometry: Geometry,
    graph: UnGraph<Point, f64>,
    points: Vec<Point>,
    /// Adjacency: node `i`'s `(neighbour, length)` in `adj[start[i]..start[i + 1]]`,
    /// neighbours in decreasing index order (petgraph's order for this graph).
    start: Vec<usize>,
    adj: Vec<(u32, f64)>,
    cells: NodeGrid,
    /// See [`shadow_radius`].
    shadow_r: f64,
    trees: Vec<Tree>,
    /// Trees towards other targets, most recent last.
    cache: Mutex<Vec<Arc<Tree>>>,
    /// Answers of [`VisibilityGraph::next_waypoint`] already given: a biased
    /// sampler asks from the same tree nodes towards the same targets again
    /// and again.
    waypoints: Mutex<Waypoints>,
}

/// Answers of [`VisibilityGraph::next_waypoint`] by the bits of `(from,
/// to)`, direct-mapped: a key's slot is fixed by its hash, and a new answer
/// replaces whatever held its slot. A biased sampler asks from its tree's
/// nodes towards a few targets, again and again (half of the 5,196 questions
/// of the 1,600-obstacle grid, seed 1, repeat an earlier one), so the answers
/// of a whole tree fit; the memory stays bounded whatever the run's length.
#[derive(Debug, Clone)]
pub(super) struct Waypoints {
    slots: Vec<Option<([u64; 4], Option<Point>)>>,
}

impl Default for Waypoints {
    fn default() -> Self {
        Waypoints {
            slots: vec![None; Self::SIZE],
        }
    }
}

impl Waypoints {
    /// Slots kept (a power of two): 8,192 x 56 bytes.
    const SIZE: usize = 1 << 13;

    pub(super) fn key(from: &Point, to: &Point) -> [u64; 4] {
        [
            from.x.to_bits(),
            from.y.to_bits(),
            to.x.to_bits(),
            to.y.to_bits(),
        ]
    }

    /// The key's slot: a multiplicative mix of its words.
    fn slot(key: &[u64; 4]) -> usize {
        let h = key.iter().fold(0u64, |h, &w| {
            (h ^ w).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29)
        });
        (h >> 32) as usize & (Self::SIZE - 1)
    }

    pub(super) fn get(&self, key: &[u64; 4]) -> Option<Option<Point>> {
        match &self.slots[Self::slot(key)] {
            Some((k, answer)) if k == key => Some(*answer),
            _ => None,
        }
    }

    pub(super) fn put(&mut self, key: [u64; 4], answer: Option<Point>) {
        let i = Self::slot(&key);
        self.slots[i] = Some((key, answer));
    }
}

impl Clone for VisibilityGraph {
    fn clone(&self) -> Self {
        VisibilityGraph {
            geometry: self.geometry.clone(),
            graph: self.graph.clone(),
            points: self.points.clone(),
            start: self.start.clone(),
            adj: self.adj.clone(),
            cells: self.cells.clone(),
            shadow_r: self.shadow_r,
            trees: self.trees.clone(),
            cache: Mutex::new(self.cached().clone()),
            waypoints: Mutex::new(Waypoints::default()),
        }
    }
}

/// The two edge ends beside a convex corner, for the tangency test.
type Corner = (Point, Point);

/// Whether the line through `u` and `v` is tangent at `u` to one of the
/// convex corners there: that corner's edges on one side of it (or on it).
#[inline]
fn tangent(u: &Point, corners: &[Corner], v: &Point) -> bool {
    corners.iter().any(|(p, q)| {
        let (o1, o2) = (orient(u, v, p), orient(u, v, q));
        !matches!(
            (o1, o2),
            (Ordering::Greater, Ordering::Less) | (Ordering::Less, Ordering::Greater)
        )
    })
}

/// A convex obstacle near a node `u`, as seen from `u`: the directions
/// strictly inside the cone it spans, as pseudo-angles ([`pseudo_angle`])
/// `(lo, hi)` relative to the pseudo-angle `a0` (narrowed by far more than
/// their rounding), and the squared distance from `u` beyond which nothing
/// of it lies (rounded up).
#[derive(Clone, Copy, Debug)]
struct Shadow {
    a0: f64,
    lo: f64,
    hi: f64,
    far2: f64,
}

/// Margin of a shadow's pseudo-angles.
const SHADOW_MARGIN: f64 = 1e-9;

/// A pseudo-angle of the direction `(dx, dy)` in `[0, 4)`: increasing with
/// the angle from the x axis, a half-turn adding 2 (the "diamond angle",
/// one division instead of `atan2`).
#[inline]
fn pseudo_angle(dx: f64, dy: f64) -> f64 {
    let p = dy / (dx.abs() + dy.abs());
    if dx < 0.0 {
        2.0 - p
    } else if dy < 0.0 {
        4.0 + p
    } else {
        p
    }
}

/// A pseudo-angle difference wrapped into `(-2, 2]` (for `a` in `(-6, 6)`).
#[inline]
fn wrap(a: f64) -> f64 {
    if a > 2.0 {
        a - 4.0
    } else if a <= -2.0 {
        a + 4.0
    } else {
        a
    }
}

/// How far from a point its shadows are looked for: twice the mean spacing
/// of the obstacles.
fn shadow_radius(ws: &Workspace) -> f64 {
    let area = (ws.max.x - ws.min.x) * (ws.max.y - ws.min.y);
    2.0 * (area / ws.obstacles.len().max(1) as f64).sqrt()
}

/// The shadows of the convex obstacles within `r` of `u` that do not touch it.
fn shadows_of(geometry: &Geometry, r: f64, u: &Point) -> Vec<Shadow> {
    let mut out = Vec::new();
    shadows_into(geometry, r, u, None, &mut out);
    out
}

/// [`shadows_of`] into `out` (cleared first), plus the shadow of obstacle
/// `extra` when it is given and not among those within `r`.
fn shadows_into(
    geometry: &Geometry,
    r: f64,
    u: &Point,
    extra: Option<usize>,
    out: &mut Vec<Shadow>,
) {
    out.clear();
    let shapes = geometry.obstacle_shapes();
    let near = geometry.obstacles_near(&Aabb {
        min: Point::new(u.x - r, u.y - r),
        max: Point::new(u.x + r, u.y + r),
    });
    out.extend(near.iter().filter_map(|&k| shadow(&shapes[k], u)));
    if let Some(k) = extra.filter(|k| near.binary_search(k).is_err()) {
        out.extend(shadow(&shapes[k], u));
    }
    // Widest first: the likeliest to hide a far node.
    out.sort_by(|a, b| (b.hi - b.lo).total_cmp(&(a.hi - a.lo)));
}

/// The shadow of obstacle `s` seen from `u`: `None` unless it is convex, `u`
/// lies outside it and its cone is neither degenerate nor too wide.
fn shadow(s: &super::geometry::Shape, u: &Point) -> Option<Shadow> {
    if !s.convex || s.locate(u) != super::Location::Outside {
        return None;
    }
    // From outside a convex obstacle, it spans less than a half-turn.
    let base = s.verts[0] - u;
    let a0 = pseudo_angle(base.x, base.y);
    let (mut lo, mut hi, mut far2) = (0.0f64, 0.0f64, 0.0f64);
    for w in &s.verts {
        let d = w - u;
        let rel = wrap(pseudo_angle(d.x, d.y) - a0);
        lo = lo.min(rel);
        hi = hi.max(rel);
        far2 = far2.max(d.norm_squared());
    }
    if hi - lo >= 1.9 || hi - lo <= 4.0 * SHADOW_MARGIN {
        return None;
    }
    Some(Shadow {
        a0,
        lo: lo + SHADOW_MARGIN,
        hi: hi - SHADOW_MARGIN,
        far2: far2 * (1.0 + 1e-9) + f64::MIN_POSITIVE,
    })
}

/// Whether every point of box `b` is certainly hidden from `u` by one of its
/// `shadows`: the box lies beyond the shadow's obstacle and its four corners
/// strictly inside the cone (which is convex, less than a half-turn), so
/// none of its nodes can be seen.
fn box_in_shadow(shadows: &[Shadow], u: &Point, b: &Aabb) -> bool {
    let dx = (b.min.x - u.x).max(u.x - b.max.x).max(0.0);
    let dy = (b.min.y - u.y).max(u.y - b.max.y).max(0.0);
    let d2 = dx * dx + dy * dy;
    let mut corners: Option<[f64; 4]> = None;
    shadows.iter().any(|s| {
        if d2 <= s.far2 {
            return false;
        }
        let a = corners.get_or_insert_with(|| {
            [
                (b.min.x, b.min.y),
                (b.max.x, b.min.y),
                (b.max.x, b.max.y),
                (b.min.x, b.max.y),
            ]
            .map(|(x, y)| pseudo_angle(x - u.x, y - u.y))
        });
        a.iter().all(|&c| {
            let rel = wrap(c - s.a0);
            s.lo < rel && rel < s.hi
        })
    })
}

/// Whether a node at squared distance `d2` in pseudo-angle `angle` from `u` is
/// certainly hidden by one of `u`'s `shadows`: a direction strictly inside
/// the cone of an open convex obstacle crosses its interior, and the node
/// lies beyond it.
#[inline]
fn in_shadow(shadows: &[Shadow], angle: f64, d2: f64) -> bool {
    shadows.iter().any(|s| {
        let rel = wrap(angle - s.a0);
        d2 > s.far2 && s.lo < rel && rel < s.hi
    })
}

/// Every obstacle edge by the cells of a grid over the workspace it may
/// touch: `(obstacle, edge)`, edge `i` running from vertex `i` to `i + 1`.
struct EdgeGrid {
    grid: CellGrid,
    edges: Buckets<(u32, u32)>,
}

impl EdgeGrid {
    /// About four edges a cell.
    fn new(geometry: &Geometry, ws: &Workspace) -> EdgeGrid {
        let shapes = geometry.obstacle_shapes();
        let total: usize = shapes.iter().map(|s| s.verts.len()).sum();
        let grid = CellGrid::new(ws.min, ws.max, (total / 4).max(1));
        let mut pairs = Vec::with_capacity(2 * total);
        for (k, s) in shapes.iter().enumerate() {
            let n = s.verts.len();
            for i in 0..n {
                grid.segment_cells(&s.verts[i], &s.verts[(i + 1) % n], |c| {
                    pairs.push((c as u32, (k as u32, i as u32)));
                    true
                });
            }
        }
        EdgeGrid {
            edges: Buckets::new(grid.len(), pairs),
            grid,
        }
    }
}

/// A run of consecutive obstacle edges seen from a node, their angle
/// turning one way: from pseudo-angle `a0` by `turn` (signed), no vertex
/// farther than `far2` (squared).
struct Run {
    obstacle: u32,
    /// Its last edge.
    last: usize,
    a0: f64,
    turn: f64,
    far2: f64,
}

impl Run {
    /// Marks the run's open cone as blocked beyond its farthest vertex.
    fn cover(&self, h: &mut Horizon) {
        let (lo, hi) = (
            self.turn.min(0.0) + SHADOW_MARGIN,
            self.turn.max(0.0) - SHADOW_MARGIN,
        );
        if hi > lo {
            h.cover(
                self.a0 + lo,
                hi - lo,
                self.far2 * (1.0 + 1e-9) + f64::MIN_POSITIVE,
            );
        }
    }
}

/// The edges that make a node's [`Horizon`] lie within this share of the
/// shadow radius ([`shadow_radius`]). The share changes no edge, only the
/// set-up's time. It was chosen on the Willow Garage floor (5,907 nodes;
/// one thread, one run each: 265 ms at 1, 209 ms at 0.5, 213 ms at 0.25),
/// a public map, which this project otherwise keeps for testing only.
/// This project's own maps do not agree on a better value (graph set-up,
/// medians of 3 runs, two rounds, 0.25 / 0.5 / 1: the largest generated
/// floor plan of `docs/real-maps.md`, 1,608 nodes, 35-36 / 36 / 39-40 ms;
/// `benches/scripts/clutter.py` at 120 and 170 cells a side, 197-203 /
/// 195 / 177-191 ms and 917-931 / 856-867 / 691-726 ms), so it stays.
const HORIZON_EDGE_SHARE: f64 = 0.5;

/// From this many nodes on, the pairs are pruned by the nodes' horizons
/// (their obstacle edges pay off); below, by the convex obstacles'
/// shadows alone, which cost less to make. Chosen on this project's own
/// maps, one thread, shadows only against horizons: generated floor plans
/// of 461, 707 and 910 nodes set up in 9.6-10.4 / 19.5-20.2 / 29.0 ms
/// against 7.3 / 11.4-11.7 / 15.8-16.1 ms (`bench --maps`, medians of 3
/// runs, two rounds); whole `plan` processes on `shared/stress.py` grids
/// of 200 squares (800 nodes, convex, where the shadows do the pruning),
/// 22.1-22.2 against 22.5-22.8 ms (20 runs, twice). It was 1,000, chosen
/// on two public maps.
const HORIZON_NODES: usize = 300;

/// How the oblique pairs are pruned before their segment test.
enum Prune {
    /// Not at all (at most [`SCAN`] nodes).
    Nothing,
    /// By each node's shadows ([`shadows_of`]).
    Shadows(Vec<Vec<Shadow>>),
    /// By each node's horizon.
    Horizons(Vec<Horizon>),
}

impl Prune {
    /// Whether node `i` certainly cannot see a node at squared distance
    /// `d2` in pseudo-angle `angle`.
    #[inline]
    fn hides(&self, i: usize, angle: f64, d2: f64) -> bool {
        match self {
            Prune::Nothing => false,
            Prune::Shadows(s) => in_shadow(&s[i], angle, d2),
            Prune::Horizons(h) => h[i].hides(angle, d2),
        }
    }
}

/// Pseudo-angle bins of a node's [`Horizon`].
const HORIZON_BINS: usize = 256;

/// What a node certainly cannot see, by direction: for each of
/// [`HORIZON_BINS`] equal pseudo-angle bins, the least squared distance
/// beyond which every direction of the bin is blocked (infinite where
/// nothing is known). It is made from the node's shadows (the convex
/// obstacles near it, [`shadows_of`]) and from the obstacle edges near it,
/// in runs of consecutive edges whose angle turns one way. A segment from a
/// free point that crosses an obstacle's boundary transversally (inside an
/// edge, or at a vertex the boundary passes through from one side to the
/// other) enters the obstacle's interior, so a direction strictly inside a
/// run's cone, beyond its farthest vertex, is blocked. A bin counts only
/// where a cone covers all of it, so the horizon only prunes: every pair it
/// hides fails `segment_clear` too.
struct Horizon {
    far2: Box<[f64]>,
}

impl Horizon {
    /// The horizon of node `u` from its `shadows` and the obstacle edges of
    /// `edges` within `r` of it, taken in runs ([`Run`]).
    fn of(geometry: &Geometry, edges: &EdgeGrid, r: f64, u: &Point, shadows: &[Shadow]) -> Horizon {
        let r = r * HORIZON_EDGE_SHARE;
        let mut h = Horizon {
            far2: vec![f64::INFINITY; HORIZON_BINS].into_boxed_slice(),
        };
        for s in shadows {
            h.cover(s.a0 + s.lo, s.hi - s.lo, s.far2);
        }
        let near = Aabb {
            min: Point::new(u.x - r, u.y - r),
            max: Point::new(u.x + r, u.y + r),
        };
        let shapes = geometry.obstacle_shapes();
        let mut near_edges: Vec<(u32, u32)> = Vec::new();
        edges
            .grid
            .box_cells(&near, |c| near_edges.extend_from_slice(edges.edges.get(c)));
        near_edges.sort_unstable();
        near_edges.dedup();
        // Runs of consecutive edges of one obstacle that turn one way as
        // seen from `u` (the angle strictly monotone along them): a
        // direction strictly inside a run's cone crosses the run once,
        // transversally (inside an edge, or at a vertex the boundary passes
        // through from one side to the other), so it enters the obstacle
        // beyond the run's farthest vertex.
        let mut run: Option<Run> = None;
        for &(k, i) in &near_edges {
            let verts = &shapes[k as usize].verts;
            let i = i as usize;
            let (p, q) = (verts[i] - u, verts[(i + 1) % verts.len()] - u);
            let (p2, q2) = (p.norm_squared(), q.norm_squared());
            let rel = if p2 == 0.0 || q2 == 0.0 {
                0.0
            } else {
                wrap(pseudo_angle(q.x, q.y) - pseudo_angle(p.x, p.y))
            };
            if rel.abs() <= 4.0 * SHADOW_MARGIN {
                if let Some(r) = run.take() {
                    r.cover(&mut h);
                }
                continue;
            }
            let continues = run.as_ref().is_some_and(|r| {
                r.obstacle == k
                    && r.last + 1 == i
                    && (r.turn > 0.0) == (rel > 0.0)
                    && (r.turn + rel).abs() < 1.9
            });
            match run.as_mut() {
                Some(r) if continues => {
                    r.turn += rel;
                    r.last = i;
                    r.far2 = r.far2.max(q2);
                }
                _ => {
                    if let Some(r) = run.take() {
                        r.cover(&mut h);
                    }
                    if rel.abs() < 1.9 {
                        run = Some(Run {
                            obstacle: k,
                            last: i,
                            a0: pseudo_angle(p.x, p.y),
                            turn: rel,
                            far2: p2.max(q2),
                        });
                    }
                }
            }
        }
        if let Some(r) = run.take() {
            r.cover(&mut h);
        }
        h
    }

    /// Marks the bins wholly inside the open cone from pseudo-angle `start`
    /// over `width` as blocked beyond `far2`.
    fn cover(&mut self, start: f64, width: f64, far2: f64) {
        let bw = 4.0 / HORIZON_BINS as f64;
        let start = start.rem_euclid(4.0);
        let first = (start / bw).floor() as i64 + 1;
        let last = ((start + width) / bw).ceil() as i64 - 2;
        for k in first..=last {
            let b = &mut self.far2[k.rem_euclid(HORIZON_BINS as i64) as usize];
            *b = b.min(far2);
        }
    }

    /// Whether a node at squared distance `d2` in pseudo-angle `angle` is
    /// certainly hidden.
    #[inline]
    fn hides(&self, angle: f64, d2: f64) -> bool {
        let bw = 4.0 / HORIZON_BINS as f64;
        let k = ((angle.rem_euclid(4.0) / bw) as usize).min(HORIZON_BINS - 1);
        d2 > self.far2[k]
    }
}

/// [`tangent`] for a node with one convex corner, whose edges are `e =
/// [p - u, q - u]`, towards direction `(dx, dy)` (the other node minus
/// `u`): the signs of the two cross products when they are far from zero
/// (beyond any rounding of them and of the differences), `None` otherwise.
#[inline(always)]
fn fast_tangent(e: &[f64; 4], dx: f64, dy: f64) -> Option<bool> {
    let (t1, t2) = (dx * e[1], dy * e[0]);
    let (t3, t4) = (dx * e[3], dy * e[2]);
    let (s1, s2) = (t1 - t2, t3 - t4);
    let b1 = 1e-14 * (t1.abs() + t2.abs());
    let b2 = 1e-14 * (t3.abs() + t4.abs());
    if s1.abs() <= b1 || s2.abs() <= b2 {
        return None;
    }
    Some((s1 > 0.0) == (s2 > 0.0))
}

/// A thread's scratch for the grid search of [`VisibilityGraph::next_waypoint`].
#[derive(Default)]
struct Scratch {
    stamp: Vec<u32>,
    round: u32,
    /// Cells to visit, by lower bound.
    heap: BinaryHeap<Reverse<(Key, usize)>>,
    /// Nodes found, by `(|from - v| + dist(v), v)`, visibility not yet tested.
    candidates: BinaryHeap<Reverse<(Key, usize)>>,
    /// The shadows around `from`.
    shadows: Vec<Shadow>,
}

/// An `f64` heap key (finite, non-negative).
/// A distance ordered for the heaps (total order; the grid guide's too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Key(pub(super) f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Distance from `p` to the closed box `b`.
#[inline]
fn box_distance(p: &Point, b: &Aabb) -> f64 {
    let dx = (b.min.x - p.x).max(p.x - b.max.x).max(0.0);
    let dy = (b.min.y - p.y).max(p.y - b.max.y).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

/// The graph's nodes while it is built: the free strictly convex corners
/// of the obstacles, deduplicated by position, and the corners at each.
struct Nodes {
    points: Vec<Point>,
    /// Node `k`'s convex corners (several where obstacles share a vertex).
    corners: Vec<Vec<Corner>>,
}

impl Nodes {
    /// The free strictly convex corners of `geometry`'s obstacles, in
    /// obstacle and vertex order, one node per position (found by hashing).
    fn of(geometry: &Geometry) -> Nodes {
        let mut points: Vec<Point> = Vec::new();
        let mut corners: Vec<Vec<Corner>> = Vec::new();
        let mut by_point: HashMap<(u64, u64), usize> = HashMap::new();
        for s in geometry.obstacle_shapes() {
            let n = s.verts.len();
            if n < 3 {
                continue;
            }
            for i in 0..n {
                let (u, v, w) = (
                    &s.verts[(i + n - 1) % n],
                    &s.verts[i],
                    &s.verts[(i + 1) % n],
                );
                if orient(u, v, w) != Ordering::Greater || !geometry.is_free(v) {
                    continue;
                }
                // +0.0 makes -0.0 and 0.0 (equal points) one key.
                let key = ((v.x + 0.0).to_bits(), (v.y + 0.0).to_bits());
                let k = *by_point.entry(key).or_insert_with(|| {
                    points.push(*v);
                    corners.push(Vec::new());
                    points.len() - 1
                });
                corners[k].push((*u, *w));
            }
        }
        Nodes { points, corners }
    }

    /// Each node's horizon ([`Horizon`]), in parallel; none (nothing to
    /// prune) when there are at most [`SCAN`] nodes.
    fn horizons(&self, geometry: &Geometry, ws: &Workspace) -> Option<Vec<Horizon>> {
        // (Callers choose by size: [`Nodes::pruning`].)
        let n = self.points.len();
        let r = shadow_radius(ws);
        (n > SCAN).then(|| {
            let edges = EdgeGrid::new(geometry, ws);
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let u = &self.points[i];
                    Horizon::of(geometry, &edges, r, u, &shadows_of(geometry, r, u))
                })
                .collect()
        })
    }

    /// How to prune the oblique pairs: by horizons from [`HORIZON_NODES`]
    /// nodes on, by the convex obstacles' shadows above [`SCAN`] nodes.
    fn pruning(&self, geometry: &Geometry, ws: &Workspace) -> Prune {
        let n = self.points.len();
        if n >= HORIZON_NODES {
            return self
                .horizons(geometry, ws)
                .map_or(Prune::Nothing, Prune::Horizons);
        }
        if n <= SCAN {
            return Prune::Nothing;
        }
        let r = shadow_radius(ws);
        Prune::Shadows(
            (0..n)
                .into_par_iter()
                .map(|i| shadows_of(geometry, r, &self.points[i]))
                .collect(),
        )
    }

    /// The edges between nodes on one horizontal or vertical line (many,
    /// where corners line up), as `(i, j)` with `i < j`, per line: a pair
    /// sees itself iff every hop between consecutive nodes of the line
    /// between them is free (the nodes between are free points), and it is
    /// an edge if it is also tangent at both ends.
    fn axis_pairs(&self, geometry: &Geometry) -> Vec<Vec<(u32, u32)>> {
        let points = &self.points;
        let mut lines: HashMap<(bool, u64), Vec<usize>> = HashMap::new();
        for (k, p) in points.iter().enumerate() {
            lines
                .entry((false, (p.y + 0.0).to_bits()))
                .or_default()
                .push(k);
            lines
                .entry((true, (p.x + 0.0).to_bits()))
                .or_default()
                .push(k);
        }
        let mut lines: Vec<(bool, Vec<usize>)> = lines
            .into_iter()
            .filter(|(_, v)| v.len() > 1)
            .map(|((vertical, _), v)| (vertical, v))
            .collect();
        lines.sort_by_key(|(vertical, v)| (*vertical, v[0]));
        lines
            .into_par_iter()
            .map(|(vertical, mut v)| {
                let along = |k: &usize| if vertical { points[*k].y } else { points[*k].x };
                v.sort_by(|a, b| along(a).total_cmp(&along(b)));
                self.line_edges(geometry, &v)
            })
            .collect()
    }

    /// The edges among the nodes `v` of one line, sorted along it: `run[m]`
    /// is the last node reached from node `m` by free hops, and each pair
    /// within a run that is tangent at both ends is an edge.
    fn line_edges(&self, geometry: &Geometry, v: &[usize]) -> Vec<(u32, u32)> {
        let (points, corners) = (&self.points, &self.corners);
        let mut run = vec![0usize; v.len()];
        let mut last = v.len() - 1;
        run[last] = last;
        for m in (0..v.len() - 1).rev() {
            if !geometry.segment_clear(&points[v[m]], &points[v[m + 1]]) {
                last = m;
            }
            run[m] = last;
        }
        let mut out = Vec::new();
        for m in 0..v.len() {
            for q in m + 1..=run[m] {
                let (i, j) = (v[m].min(v[q]), v[m].max(v[q]));
                let (a, b) = (&points[i], &points[j]);
                if tangent(a, &corners[i], b) && tangent(b, &corners[j], a) {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    /// The two edges of a node's one convex corner, relative to the node,
    /// for the fast tangency test ([`fast_tangent`]; nodes at several
    /// corners take the exact one).
    fn fast_edges(&self) -> Vec<Option<[f64; 4]>> {
        let points = &self.points;
        (0..points.len())
            .map(|k| match self.corners[k].as_slice() {
                [(p, q)] => Some([
                    p.x - points[k].x,
                    p.y - points[k].y,
                    q.x - points[k].x,
                    q.y - points[k].y,
                ]),
                _ => None,
            })
            .collect()
    }

    /// The edges between nodes on no common axis line: for each node `i`,
    /// its partners `j > i` with the edge's length, in increasing `j`.
    /// Tested cheapest first, each node's partners in parallel: tangent at
    /// both ends, beyond neither end's horizon, then visible.
    fn oblique_partners(&self, geometry: &Geometry, prune: &Prune) -> Vec<Vec<(u32, f64)>> {
        let (points, corners) = (&self.points, &self.corners);
        let fast = self.fast_edges();
        let n = points.len();
        (0..n)
            .into_par_iter()
            .map(|i| {
                let a = &points[i];
                let mut out = Vec::new();
                for j in i + 1..n {
                    let b = &points[j];
                    let (dx, dy) = (b.x - a.x, b.y - a.y);
                    if dx == 0.0 || dy == 0.0 {
                        continue; // on one horizontal or vertical line: `axis_pairs`
                    }
                    if !tangent_at(&fast[i], a, &corners[i], dx, dy, b)
                        || !tangent_at(&fast[j], b, &corners[j], -dx, -dy, a)
                    {
                        continue;
                    }
                    let d2 = dx * dx + dy * dy;
                    if prune.hides(i, pseudo_angle(dx, dy), d2)
                        || prune.hides(j, pseudo_angle(-dx, -dy), d2)
                    {
                        continue;
                    }
                    if geometry.segment_clear(a, b) {
                        out.push((j as u32, (b - a).norm()));
                    }
                }
                out
            })
            .collect()
    }
}

/// [`tangent`] at `u` towards `other` (`(dx, dy)` = `other - u`): the fast
/// test on the node's one convex corner's edges `fast` where it is
/// certain, else the exact one.
#[inline(always)]
fn tangent_at(
    fast: &Option<[f64; 4]>,
    u: &Point,
    corners: &[Corner],
    dx: f64,
    dy: f64,
    other: &Point,
) -> bool {
    match fast.as_ref().and_then(|e| fast_tangent(e, dx, dy)) {
        Some(t) => t,
        None => tangent(u, corners, other),
    }
}

/// The graph's edges, in both forms the queries read.
struct Edges {
    graph: UnGraph<Point, f64>,
    /// Node `i`'s `(neighbour, length)` in `adj[start[i]..start[i + 1]]`,
    /// as the graph keeps them.
    start: Vec<usize>,
    adj: Vec<(u32, f64)>,
}

impl Edges {
    /// The petgraph graph over `points` and the adjacency lists, from each
    /// node's oblique `partners` and the `axis` pairs: a node's partners
    /// are added in increasing index order, and each adjacency list holds
    /// its neighbours in decreasing index order.
    fn join(
        points: &[Point],
        mut partners: Vec<Vec<(u32, f64)>>,
        axis: Vec<Vec<(u32, u32)>>,
    ) -> Edges {
        let n = points.len();
        let mut graph = UnGraph::<Point, f64>::with_capacity(n, 0);
        for p in points {
            graph.add_node(*p);
        }
        for (i, j) in axis.into_iter().flatten() {
            let w = (points[j as usize] - points[i as usize]).norm();
            partners[i as usize].push((j, w));
        }
        let mut lists: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for (i, ps) in partners.iter_mut().enumerate() {
            ps.sort_by_key(|p| p.0);
            for &(j, w) in ps.iter() {
                graph.add_edge(NodeIndex::new(i), NodeIndex::new(j as usize), w);
                lists[i].push((j, w));
                lists[j as usize].push((i as u32, w));
            }
        }
        let mut start = Vec::with_capacity(n + 1);
        let mut adj = Vec::new();
        start.push(0);
        for mut l in lists {
            l.sort_by_key(|y| Reverse(y.0));
            adj.extend(l);
            start.push(adj.len());
        }
        Edges { graph, start, adj }
    }
}

impl NodeGrid {
    /// The grid of `points` over `ws`'s bounds: about 16 nodes a cell, few
    /// cells for the search to order.
    fn new(ws: &Workspace, points: &[Point]) -> NodeGrid {
        let grid = CellGrid::new(ws.min, ws.max, (points.len() / 16).max(1));
        NodeGrid {
            boxes: (0..grid.len())
                .map(|c| grid.cell_box(c % grid.nx, c / grid.nx))
                .collect(),
            nodes: Buckets::new(
                grid.len(),
                points
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (grid.cell(p) as u32, k as u32))
                    .collect(),
            ),
            grid,
        }
    }
}

impl VisibilityGraph {
    /// Builds the graph of `ws` and precomputes the trees towards every
    /// region's centroid.
    pub fn new(ws: &Workspace) -> VisibilityGraph {
        let targets: Vec<Point> = ws.regions.iter().map(|r| r.polygon.centroid()).collect();
        VisibilityGraph::with_targets(ws, &targets)
    }

    /// Builds the graph of `ws` and precomputes trees towards `targets`:
    /// the nodes, their edges (pairs on one axis line, then the other
    /// pairs), the adjacency and the grid of the nodes, then the trees.
    pub fn with_targets(ws: &Workspace, targets: &[Point]) -> VisibilityGraph {
        let geometry = Geometry::new(ws, Vec::new());
        let nodes = Nodes::of(&geometry);
        VisibilityGraph::build(ws, geometry, nodes, targets)
    }

    /// [`VisibilityGraph::with_targets`] where `ws` has at most `max_nodes`
    /// free convex corners (the graph's nodes), else their number (found
    /// before any pair is tested).
    pub fn within(
        ws: &Workspace,
        targets: &[Point],
        max_nodes: usize,
    ) -> Result<VisibilityGraph, usize> {
        let geometry = Geometry::new(ws, Vec::new());
        let nodes = Nodes::of(&geometry);
        match nodes.points.len() {
            n if n <= max_nodes => Ok(VisibilityGraph::build(ws, geometry, nodes, targets)),
            n => Err(n),
        }
    }

    /// The graph of `nodes`, the corners of `geometry` (made from `ws`).
    fn build(
        ws: &Workspace,
        geometry: Geometry,
        nodes: Nodes,
        targets: &[Point],
    ) -> VisibilityGraph {
        let prune = nodes.pruning(&geometry, ws);
        let axis = nodes.axis_pairs(&geometry);
        let partners = nodes.oblique_partners(&geometry, &prune);
        let edges = Edges::join(&nodes.points, partners, axis);
        let cells = NodeGrid::new(ws, &nodes.points);
        let mut vg = VisibilityGraph {
            geometry,
            graph: edges.graph,
            points: nodes.points,
            start: edges.start,
            adj: edges.adj,
            cells,
            shadow_r: shadow_radius(ws),
            trees: Vec::new(),
            cache: Mutex::new(Vec::new()),
            waypoints: Mutex::new(Waypoints::default()),
        };
        vg.trees = targets.par_iter().map(|t| vg.tree(t)).collect();
        vg
    }

    /// Precomputes the shortest-path tree towards `target` (kept for the
    /// graph's lifetime, like the region centroids').
    pub fn add_target(&mut self, target: &Point) {
        if self.find_tree(target).is_none() {
            let t = self.tree(target);
            self.trees.push(t);
        }
    }

    fn cached(&self) -> std::sync::MutexGuard<'_, Vec<Arc<Tree>>> {
        // A poisoned cache only holds finished trees: keep using it.
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The tree towards `to`: precomputed, cached, or computed now (and cached).
    fn tree_for(&self, to: &Point) -> Arc<Tree> {
        let same = |t: &Tree| {
            t.target.x.to_bits() == to.x.to_bits() && t.target.y.to_bits() == to.y.to_bits()
        };
        if let Some(t) = self.cached().iter().find(|t| same(t)) {
            return Arc::clone(t);
        }
        let t = Arc::new(self.tree(to));
        let mut cache = self.cached();
        if cache.len() >= CACHE {
            cache.remove(0);
        }
        cache.push(Arc::clone(&t));
        t
    }

    /// The graph: node weights are corner points, edge weights lengths.
    pub fn graph(&self) -> &UnGraph<Point, f64> {
        &self.graph
    }

    /// Whether the segment `[a, b]` is in the bounds and avoids every
    /// obstacle's interior.
    pub fn visible(&self, a: &Point, b: &Point) -> bool {
        self.geometry.segment_free(a, b)
    }

    /// Shortest-path tree towards `target`: Dijkstra from the target, joined
    /// to the nodes it sees. Each distance is the least, over the paths, of
    /// the lengths summed from the target on (in `f64`): it does not depend
    /// on the order the search takes.
    fn tree(&self, target: &Point) -> Tree {
        let n = self.points.len();
        let mut dist = vec![f64::INFINITY; n];
        // Lengths of the target's own edges (infinite where not seen).
        let mut direct = vec![f64::INFINITY; n];
        if self.geometry.is_free(target) {
            let d: Vec<f64> = self
                .points
                .par_iter()
                .map(|p| {
                    if p == target || self.geometry.segment_clear(target, p) {
                        (target - p).norm()
                    } else {
                        f64::INFINITY
                    }
                })
                .collect();
            direct = d;
        }
        let mut heap: BinaryHeap<Reverse<(Key, usize)>> = BinaryHeap::new();
        for (i, &d) in direct.iter().enumerate() {
            if d.is_finite() {
                dist[i] = d;
                heap.push(Reverse((Key(d), i)));
            }
        }
        let mut done = vec![false; n];
        while let Some(Reverse((Key(d), u))) = heap.pop() {
            if done[u] || d > dist[u] {
                continue;
            }
            done[u] = true;
            for &(v, w) in &self.adj[self.start[u]..self.start[u + 1]] {
                let v = v as usize;
                let c = d + w;
                if c < dist[v] {
                    dist[v] = c;
                    heap.push(Reverse((Key(c), v)));
                }
            }
        }
        let next = (0..n)
            .map(|v| {
                // The target's edge first, then the nodes (decreasing index):
                // ties keep the direct hop, then the first node met.
                let mut best: Option<(f64, Option<usize>)> = None;
                if direct[v].is_finite() {
                    best = Some((direct[v], None));
                }
                for &(u, w) in &self.adj[self.start[v]..self.start[v + 1]] {
                    let c = w + dist[u as usize];
                    if c.is_finite() && best.is_none_or(|(bc, _)| c < bc) {
                        best = Some((c, Some(u as usize)));
                    }
                }
                best.and_then(|(_, h)| h)
            })
            .collect();
        Tree {
            target: *target,
            dist,
            next,
        }
    }

    /// The precomputed tree for `to` (bitwise-equal target), if any.
    fn find_tree(&self, to: &Point) -> Option<&Tree> {
        self.trees.iter().find(|t| {
            t.target.x.to_bits() == to.x.to_bits() && t.target.y.to_bits() == to.y.to_bits()
        })
    }

    /// The first node of a shortest path from `from` to `to` via the graph:
    /// the node `v` seen from `from` minimising `|from - v| + dist(v)`, the
    /// lower index on ties. (Nodes the line from `from` is not tangent at
    /// cannot start a shortest path in exact arithmetic, but their sums can
    /// tie a true first node's in `f64`, so they are not filtered out.)
    /// `blocker`, an obstacle the segment from `from` to
    /// the target enters, only speeds the search: its shadow hides the nodes
    /// behind it, which lie near that segment and so have the least sums.
    fn first_node(&self, tree: &Tree, from: &Point, blocker: Option<usize>) -> Option<usize> {
        if self.points.len() <= SCAN {
            return self.first_node_scan(tree, from);
        }
        let g = &self.cells.grid;
        let t = &tree.target;
        // A lower bound of `|from - v| + dist(v)` over a cell's nodes, below
        // the sum's rounding (dist(v) >= |v - t| up to it).
        let bound = |cell: usize| {
            let b = &self.cells.boxes[cell];
            let lb = box_distance(from, b) + box_distance(t, b);
            lb * (1.0 - 1e-9) - 1e-12
        };
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let s = &mut *s;
            if s.stamp.len() < g.len() {
                s.stamp = vec![0; g.len()];
                s.round = 0;
            }
            s.round = s.round.wrapping_add(1);
            if s.round == 0 {
                s.stamp.iter_mut().for_each(|x| *x = 0);
                s.round = 1;
            }
            s.heap.clear();
            s.candidates.clear();
            shadows_into(&self.geometry, self.shadow_r, from, blocker, &mut s.shadows);
            let first = g.cell(from);
            s.stamp[first] = s.round;
            s.heap.push(Reverse((Key(bound(first)), first)));
            loop {
                // Visit cells while one may hold a better node than the best
                // candidate; then test candidates in order: the first seen wins.
                let next_cell = s.heap.peek().map(|Reverse((Key(lb), _))| *lb);
                let best = s.candidates.peek().map(|Reverse((Key(c), _))| *c);
                let visit = match (next_cell, best) {
                    (Some(lb), b) => b.is_none_or(|c| lb <= c),
                    (None, b) => {
                        if b.is_none() {
                            break None;
                        }
                        false
                    }
                };
                match visit {
                    true => {
                        let Some(Reverse((_, cell))) = s.heap.pop() else {
                            break None;
                        };
                        // A cell in a shadow holds no node to test.
                        let hidden = box_in_shadow(&s.shadows, from, &self.cells.boxes[cell]);
                        for &k in self.cells.nodes.get(cell).iter().filter(|_| !hidden) {
                            let i = k as usize;
                            let d = tree.dist[i];
                            let p = &self.points[i];
                            if d.is_finite() && p != from {
                                let c = (p - from).norm() + d;
                                s.candidates.push(Reverse((Key(c), i)));
                            }
                        }
                        let (col, row) = (cell % g.nx, cell / g.nx);
                        let mut push = |c: usize| {
                            if s.stamp[c] != s.round {
                                s.stamp[c] = s.round;
                                s.heap.push(Reverse((Key(bound(c)), c)));
                            }
                        };
                        if col > 0 {
                            push(cell - 1);
                        }
                        if col + 1 < g.nx {
                            push(cell + 1);
                        }
                        if row > 0 {
                            push(cell - g.nx);
                        }
                        if row + 1 < g.ny {
                            push(cell + g.nx);
                        }
                    }
                    false => {
                        let Some(Reverse((_, i))) = s.candidates.pop() else {
                            break None;
                        };
                        let d = self.points[i] - from;
                        let hidden =
                            in_shadow(&s.shadows, pseudo_angle(d.x, d.y), d.norm_squared());
                        if !hidden && self.geometry.segment_free(from, &self.points[i]) {
                            break Some(i);
                        }
                    }
                }
            }
        })
    }

    /// [`VisibilityGraph::first_node`] over every node in index order.
    fn first_node_scan(&self, tree: &Tree, from: &Point) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for (i, &d) in tree.dist.iter().enumerate() {
            if !d.is_finite() {
                continue;
            }
            let p = &self.points[i];
            if p == from {
                continue;
            }
            let c = (p - from).norm() + d;
            if best.is_none_or(|(bc, _)| c < bc) && self.geometry.segment_free(from, p) {
                best = Some((c, i));
            }
        }
        best.map(|(_, i)| i)
    }

    /// A shortest collision-free path from `from` to `to` (both included),
    /// `None` when either is not free or `to` cannot be reached.
    pub fn shortest_path(&self, from: &Point, to: &Point) -> Option<Vec<Point>> {
        if !self.geometry.is_free(from) || !self.geometry.is_free(to) {
            return None;
        }
        if from == to {
            return Some(vec![*from]);
        }
        let Some(blocker) = self.geometry.blocker(from, to) else {
            return Some(vec![*from, *to]);
        };
        let owned;
        let tree = match self.find_tree(to) {
            Some(t) => t,
            None => {
                owned = self.tree_for(to);
                &*owned
            }
        };
        let mut i = self.first_node(tree, from, Some(blocker))?;
        let mut path = vec![*from];
        // The tree is acyclic; the bound only guards against a broken one.
        for _ in 0..=tree.next.len() {
            let p = self.points[i];
            if path.last() != Some(&p) {
                path.push(p);
            }
            match tree.next[i] {
                Some(j) => i = j,
                None => break,
            }
        }
        if path.last() != Some(to) {
            path.push(*to);
        }
        Some(path)
    }

    /// The second vertex of the shortest path from `from` to `to`: `to`
    /// itself when it is directly visible (or equal to `from`), else the
    /// first corner to head for. `None` when either point is not free or
    /// `to` cannot be reached. Fast for the precomputed targets (see the
    /// module docs).
    pub fn next_waypoint(&self, from: &Point, to: &Point) -> Option<Point> {
        // A pure function of (from, to): the last answers are kept.
        let key = Waypoints::key(from, to);
        let memo = || self.waypoints.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(answer) = memo().get(&key) {
            return answer;
        }
        let answer = self.next_waypoint_uncached(from, to);
        memo().put(key, answer);
        answer
    }

    /// [`VisibilityGraph::next_waypoint`] computed.
    fn next_waypoint_uncached(&self, from: &Point, to: &Point) -> Option<Point> {
        if !self.geometry.is_free(from) || !self.geometry.is_free(to) {
            return None;
        }
        if from == to {
            return Some(*to);
        }
        // `from` is free: the segment is free exactly when nothing blocks it.
        let Some(blocker) = self.geometry.blocker(from, to) else {
            return Some(*to);
        };
        let i = match self.find_tree(to) {
            Some(t) => self.first_node(t, from, Some(blocker))?,
            None => self.first_node(&self.tree_for(to), from, Some(blocker))?,
        };
        Some(self.points[i])
    }

    /// Length of a polyline.
    pub fn path_length(path: &[Point]) -> f64 {
        path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::Polygon;
    use rand::{Rng, SeedableRng};

    /// The oblique pairs with and without the horizons: the horizons only
    /// prune pairs whose segment is blocked, so the edges are the same.
    /// The edges, and the pairs the horizons hid.
    fn same_edges_with_horizons(ws: &Workspace) -> (usize, usize) {
        let geometry = Geometry::new(ws, Vec::new());
        let nodes = Nodes::of(&geometry);
        assert!(
            nodes.points.len() > SCAN,
            "{} nodes: no horizons",
            nodes.points.len()
        );
        let horizons = nodes.horizons(&geometry, ws).expect("horizons");
        let p = &nodes.points;
        let hidden = (0..p.len())
            .flat_map(|i| (i + 1..p.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let d = p[j] - p[i];
                horizons[i].hides(pseudo_angle(d.x, d.y), d.norm_squared())
                    || horizons[j].hides(pseudo_angle(-d.x, -d.y), d.norm_squared())
            })
            .count();
        let without = nodes.oblique_partners(&geometry, &Prune::Nothing);
        let r = shadow_radius(ws);
        let shadows: Vec<Vec<Shadow>> = p.iter().map(|u| shadows_of(&geometry, r, u)).collect();
        assert_eq!(
            nodes.oblique_partners(&geometry, &Prune::Shadows(shadows)),
            without
        );
        let with = nodes.oblique_partners(&geometry, &Prune::Horizons(horizons));
        assert_eq!(with, without);
        (with.iter().map(Vec::len).sum(), hidden)
    }

    #[test]
    fn horizons_prune_only_blocked_pairs_on_traced_maps_and_clutter() {
        use crate::workspace::occupancy::{OccupancyMap, TraceOptions, trace};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        // Traced public maps: big non-convex walls, where the edges' cones
        // do the pruning (the convex shadows hardly apply).
        for map in [
            "maps/public/aws_small_house/map.yaml",
            "maps/public/nav2_depot/depot.yaml",
        ] {
            let m = OccupancyMap::load(&root.join(map)).expect("a shipped map");
            let t = trace(&m, &TraceOptions::default()).expect("traced");
            let (min, max) = m.bounds();
            let ws = Workspace {
                min,
                max,
                start: min,
                obstacles: t.polygons,
                regions: Vec::new(),
            };
            let (edges, hidden) = same_edges_with_horizons(&ws);
            assert!(edges > 100, "{map}: {edges} edges");
            // They do prune: far more pairs hidden than edges found.
            assert!(hidden > 10 * edges, "{map}: {hidden} hidden, {edges} edges");
        }
        // Random clutter: squares and notched (non-convex) blocks.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut obstacles = Vec::new();
        for _ in 0..90 {
            let (x, y) = (rng.random::<f64>() * 0.9, rng.random::<f64>() * 0.9);
            let s = 0.01 + rng.random::<f64>() * 0.04;
            if rng.random_bool(0.5) {
                obstacles.push(Polygon {
                    vertices: vec![
                        Point::new(x, y),
                        Point::new(x + s, y),
                        Point::new(x + s, y + s),
                        Point::new(x, y + s),
                    ],
                });
            } else {
                obstacles.push(Polygon {
                    vertices: vec![
                        Point::new(x, y),
                        Point::new(x + 2.0 * s, y),
                        Point::new(x + 2.0 * s, y + 2.0 * s),
                        Point::new(x + 1.5 * s, y + 2.0 * s),
                        Point::new(x + 1.5 * s, y + 0.5 * s),
                        Point::new(x + 0.5 * s, y + 0.5 * s),
                        Point::new(x + 0.5 * s, y + 2.0 * s),
                        Point::new(x, y + 2.0 * s),
                    ],
                });
            }
        }
        let (edges, hidden) = same_edges_with_horizons(&unit_square(obstacles));
        assert!(hidden > edges, "clutter: {hidden} hidden, {edges} edges");
    }

    /// The unit square with `obstacles`, no regions.
    fn unit_square(obstacles: Vec<Polygon>) -> Workspace {
        Workspace {
            min: Point::new(0.0, 0.0),
            max: Point::new(1.0, 1.0),
            start: Point::new(0.0, 0.0),
            obstacles,
            regions: Vec::new(),
        }
    }

    /// A box said to lie in a shadow is hidden: no point of it (a 5x5
    /// lattice and the corners) is seen from the apex, for boxes of several
    /// sizes around random apexes among random squares.
    #[test]
    fn boxes_in_a_shadow_are_hidden() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut obstacles = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                if rng.random_bool(0.6) {
                    let (x, y) = (i as f64 / 12.0 + 0.02, j as f64 / 12.0 + 0.02);
                    let s = rng.random_range(0.01..0.05);
                    obstacles.push(Polygon::rectangle(
                        Point::new(x, y),
                        Point::new(x + s, y + s),
                    ));
                }
            }
        }
        let ws = unit_square(obstacles);
        let g = Geometry::new(&ws, Vec::new());
        let (mut hidden, mut tested) = (0, 0);
        while tested < 400 {
            let u = Point::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            if !ws.is_free(&u) {
                continue;
            }
            tested += 1;
            // Every obstacle as a shadow (as the blocker's is added).
            let shadows: Vec<Shadow> = g
                .obstacle_shapes()
                .iter()
                .filter_map(|s| shadow(s, &u))
                .collect();
            for _ in 0..20 {
                let (x, y) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
                let w = rng.random_range(0.001..0.1);
                let b = Aabb {
                    min: Point::new(x, y),
                    max: Point::new((x + w).min(1.0), (y + w).min(1.0)),
                };
                if !box_in_shadow(&shadows, &u, &b) {
                    continue;
                }
                hidden += 1;
                for k in 0..=4 {
                    for l in 0..=4 {
                        let q = Point::new(
                            b.min.x + (b.max.x - b.min.x) * k as f64 / 4.0,
                            b.min.y + (b.max.y - b.min.y) * l as f64 / 4.0,
                        );
                        assert!(!g.segment_free(&u, &q), "{q} seen from {u}");
                    }
                }
            }
        }
        assert!(hidden > 200, "only {hidden} boxes in a shadow");
    }

    /// Random rectangles on a lattice (collinear corners everywhere), more
    /// than [`SCAN`] nodes: the tangent graph's distances are those of the
    /// full graph of visible pairs (Dijkstra by brute force), and the grid
    /// search of `next_waypoint` picks the node the scan of every node picks.
    #[test]
    fn tangent_graph_and_grid_search_agree_with_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let q = |k: i32| f64::from(k) / 40.0;
        for _ in 0..3 {
            let mut obstacles = Vec::new();
            for _ in 0..90 {
                let (x, y) = (rng.random_range(1..38), rng.random_range(1..38));
                let (w, h) = (rng.random_range(1..3), rng.random_range(1..3));
                obstacles.push(Polygon::rectangle(
                    Point::new(q(x), q(y)),
                    Point::new(q(x + w), q(y + h)),
                ));
            }
            let ws = unit_square(obstacles);
            let target = loop {
                let t = Point::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
                if ws.is_free(&t) {
                    break t;
                }
            };
            let vg = VisibilityGraph::with_targets(&ws, &[target]);
            let n = vg.points.len();
            assert!(n > SCAN, "{n} nodes");
            // Brute force: every visible pair, Dijkstra by scanning.
            let g = &vg.geometry;
            let mut dist: Vec<f64> = (0..n)
                .map(|i| {
                    if g.segment_free(&vg.points[i], &target) {
                        (target - vg.points[i]).norm()
                    } else {
                        f64::INFINITY
                    }
                })
                .collect();
            let mut done = vec![false; n];
            while let Some(u) = (0..n)
                .filter(|&i| !done[i] && dist[i].is_finite())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
            {
                done[u] = true;
                for v in 0..n {
                    if !done[v] && g.segment_free(&vg.points[u], &vg.points[v]) {
                        let c = dist[u] + (vg.points[v] - vg.points[u]).norm();
                        if c < dist[v] {
                            dist[v] = c;
                        }
                    }
                }
            }
            // A node's distance in the tangent graph is never shorter (the
            // first edge from it must be tangent there too, which only the
            // nodes a shortest path turns at need).
            let tree = &vg.trees[0];
            for (i, (a, b)) in tree.dist.iter().zip(&dist).enumerate() {
                assert!(*a >= b * (1.0 - 1e-12), "node {i}");
            }
            let full = Tree {
                target,
                dist,
                next: vec![None; n],
            };
            let mut checked = 0;
            while checked < 300 {
                let from = Point::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
                if !ws.is_free(&from) || g.segment_free(&from, &target) {
                    continue;
                }
                checked += 1;
                let (a, b) = (
                    vg.first_node(tree, &from, None),
                    vg.first_node_scan(&full, &from),
                );
                assert_eq!(
                    a,
                    vg.first_node_scan(tree, &from),
                    "grid search vs scan, {from}"
                );
                // The blocker's shadow only prunes hidden nodes.
                let blocker = g.blocker(&from, &target);
                assert!(blocker.is_some(), "a blocked segment has a blocker, {from}");
                assert_eq!(
                    vg.first_node(tree, &from, blocker),
                    a,
                    "with the blocker's shadow, {from}"
                );
                // The first node of a shortest path is where it turns: its
                // distance is exact, so the tangent graph picks it too.
                assert_eq!(a, b, "tangent graph vs all pairs, {from}");
            }
        }
    }
}
