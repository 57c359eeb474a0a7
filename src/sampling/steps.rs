//! The steps of biased sampling as functions a strategy composes: S-1 the
//! accepting state, S-2 the closest nodes, S-3 the successor states, S-4 the
//! target region, S-5 the waypoint toward it, S-6 the draw toward the
//! waypoint, and the NN-guided replacements C-1 (StateNet's weights, passed
//! to S-1 to S-3 as `weights`) and C-2 (a draw from PathNet's heatmap instead
//! of S-6). [`super::BiasedSampler`] runs them in the paper's order; every
//! random choice comes from the `rng` passed in, in the order the steps run.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::settings::BiasedSettings;
use super::{PlannerRng, SampleContext, Target};
use crate::buchi::{Letter, StateId, UNREACHABLE};
use crate::nn::encode::GRID;
use crate::problem::{Problem, letters_adjacent};
use crate::tree::{NodeId, Phase, Tree};
use crate::workspace::{Guide, Point};

/// How many times S-6 and C-2 draw again when a draw leaves the free space,
/// before the sample falls back to uniform.
pub const REDRAWS: usize = 16;

/// Uniform index in `0..n` (`n > 0`).
pub fn pick(rng: &mut PlannerRng, n: usize) -> usize {
    rng.random_range(0..n)
}

/// An index drawn with probability proportional to `weights` (each at least
/// a small floor, so that every option stays possible).
pub fn pick_weighted(rng: &mut PlannerRng, weights: impl Iterator<Item = f32> + Clone) -> usize {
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

/// The nodes of the current tree by product state `(q, l)`, for S-2. Trees
/// only grow and a node's state and point never change, so new nodes are
/// appended as they appear: amortised O(1) per node, and S-2 looks at
/// O(#states x #letters) groups per draw.
#[derive(Clone, Debug)]
pub struct ProductIndex {
    /// Stride of `groups`: the problem's number of letters.
    num_letters: usize,
    /// `groups[q * num_letters + l]`: the nodes in state `q` at letter `l`, in id order.
    groups: Vec<Vec<NodeId>>,
    /// How many nodes of the current tree are in `groups`.
    indexed: usize,
    /// The tree `groups` describes: its phase, root point and root state.
    tree: Option<(Phase, Point, StateId)>,
}

impl ProductIndex {
    /// An empty index for the product states of `problem`.
    pub fn new(problem: &Problem) -> ProductIndex {
        let num_letters = problem.num_letters();
        ProductIndex {
            num_letters,
            groups: vec![Vec::new(); problem.automaton.num_states() * num_letters],
            indexed: 0,
            tree: None,
        }
    }

    /// Brings the index up to date with `ctx.tree`: starts over for a new tree
    /// (one holding only its root, another phase or root, or fewer nodes than
    /// indexed), then appends the nodes added since the last call.
    pub fn sync(&mut self, ctx: &SampleContext<'_>) {
        let tree = ctx.tree;
        let root = tree.node(0);
        let key = (ctx.phase, root.point, root.state);
        if tree.len() == 1 || tree.len() < self.indexed || self.tree != Some(key) {
            self.groups.iter_mut().for_each(Vec::clear);
            self.indexed = 0;
            self.tree = Some(key);
        }
        for id in self.indexed..tree.len() {
            let n = tree.node(id);
            self.groups[n.state * self.num_letters + n.letter].push(id);
        }
        self.indexed = tree.len();
    }
}

/// S-1: the feasible accepting state to aim at. Fixed for a suffix tree (the
/// state its cycle returns to); for the prefix tree drawn among the states
/// whose cycle can close in the workspace, at every draw, uniformly or (C-1)
/// by StateNet's `weights`.
///
/// Drawing it once per tree, as the reference code does, was measured on the
/// 200 benchmark instances x 3 seeds: median 43 -> 40 but mean 74.8 -> 78.4
/// iterations and 9 of 600 runs without a plan (a tree committed to a hard
/// accepting state); not kept.
pub fn accepting_state(
    ctx: &SampleContext<'_>,
    weights: Option<&[f32]>,
    rng: &mut PlannerRng,
) -> StateId {
    if let Some((q, _)) = ctx.cycle {
        return q;
    }
    let problem = ctx.problem;
    let f = match problem.goal_states() {
        [] => problem.automaton.feasible_accepting(),
        f => f,
    };
    match weights {
        Some(p) => f[pick_weighted(rng, f.iter().map(|&q| p[q]))],
        None => f[pick(rng, f.len())],
    }
}

/// The distances S-2 to S-4 measure progress by: to a prefix goal in
/// `accepting` for the prefix tree, back to the root for a suffix tree (a
/// node at distance 1 can close the cycle); indexed `q * num_letters + l`.
pub fn goal_distances<'p>(ctx: &SampleContext<'p>, accepting: StateId) -> &'p [u32] {
    match ctx.cycle {
        Some((q, _)) => ctx.problem.return_distances(q, ctx.tree.node(0).letter),
        None => ctx.problem.approach_distances(accepting),
    }
    .unwrap_or(&[])
}

/// What S-2 chose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// The distance of the nodes closest to the goal, `D_min`'s level
    /// ([`UNREACHABLE`] when no node can reach it).
    pub d_min: u32,
    /// Whether the `p_closest` coin chose among `D_min` (else among all nodes).
    pub from_d_min: bool,
    /// The chosen node `x_closest`.
    pub node: NodeId,
    /// Its automaton state `q_closest`.
    pub state: StateId,
    /// Its letter (`0`: outside every region of the formula).
    pub letter: Letter,
    /// Its distance to the goal.
    pub distance: u32,
}

/// S-2: `D_min`, the nodes whose product state is closest to the goal in
/// `dist`, and with probability `p_closest` a node drawn from it (uniformly,
/// or (C-1) each node weighted by its state's StateNet weight); otherwise
/// any node of the tree.
///
/// The paper's "a node outside `D_min`" for the other `1 - p_closest` was
/// measured on the 200 benchmark instances x 3 seeds: no better (median 43 ->
/// 45, mean 74.8 -> 77.8 iterations), so the draw stays over the whole tree.
pub fn closest_node(
    index: &ProductIndex,
    tree: &Tree,
    dist: &[u32],
    p_closest: f64,
    weights: Option<&[f32]>,
    rng: &mut PlannerRng,
) -> Closest {
    let nl = index.num_letters;
    let d_of = |k: usize| dist.get(k).copied().unwrap_or(UNREACHABLE);
    let d_min = index
        .groups
        .iter()
        .enumerate()
        .filter(|(_, g)| !g.is_empty())
        .map(|(k, _)| d_of(k))
        .min()
        .unwrap_or(UNREACHABLE);
    let from_d_min = rng.random_bool(p_closest);
    let node = if from_d_min && d_min != UNREACHABLE {
        let level = || {
            index
                .groups
                .iter()
                .enumerate()
                .filter(|&(k, _)| d_of(k) == d_min)
        };
        match weights {
            Some(p) => {
                let groups: Vec<(usize, &Vec<NodeId>)> =
                    level().filter(|(_, g)| !g.is_empty()).collect();
                let w = groups.iter().map(|(k, g)| p[k / nl] * g.len() as f32);
                let (_, g) = groups[pick_weighted(rng, w)];
                g[pick(rng, g.len())]
            }
            None => {
                let total: usize = level().map(|(_, g)| g.len()).sum();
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
        pick(rng, tree.len())
    };
    let n = tree.node(node);
    Closest {
        d_min,
        from_d_min,
        node,
        state: n.state,
        letter: n.letter,
        distance: d_of(n.state * nl + n.letter),
    }
}

/// What S-3 found along a shortest product path from `x_closest`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Successors {
    /// The paper's `(s1, s2)`: the next node's state and the state after it
    /// (the accepting state when the path is shorter); `None` when the walk
    /// took no step.
    pub pair: Option<(StateId, StateId)>,
    /// The first region letter read along the path and after how many
    /// waypoint steps, when one is read before the walk ends.
    pub letter: Option<(Letter, u32)>,
    /// The distance left where the walk stopped.
    pub remaining: u32,
}

/// S-3: walks a shortest product path from `closest` until it has the
/// successor pair and the first region letter on the path, or reaches
/// distance `end` (0: a prefix goal; 1: one step before the suffix root).
/// Each step is drawn among the product successors one step closer,
/// uniformly or (C-1) by StateNet's `weights`. From inside a region the next
/// waypoint reads that region's letter or none, so a different region is
/// only reached after leaving through the free space: the walk looks past
/// those free-space steps.
pub fn successor_states(
    problem: &Problem,
    dist: &[u32],
    closest: &Closest,
    end: u32,
    accepting: StateId,
    weights: Option<&[f32]>,
    rng: &mut PlannerRng,
) -> Successors {
    let mut cur = (closest.state, closest.letter);
    let mut r = closest.distance;
    let (mut s1, mut s2) = (None, None);
    let mut found: Option<(Letter, u32)> = None;
    let mut taken = 0u32;
    while r > end && (s2.is_none() || found.is_none()) {
        let Some(next) = step_closer(problem, dist, cur, r, rng, weights) else {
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
    Successors {
        pair: s1.map(|s1| (s1, s2.unwrap_or(accepting))),
        letter: found,
        remaining: r,
    }
}

/// One step of a shortest product path: a product successor `(q', l')` of
/// `(q, l)` whose distance in `dist` is `r - 1`, drawn uniformly (or by
/// `weights` of `q'`) among them; `None` when there is none (`r` is `0` or
/// not `(q, l)`'s distance).
pub fn step_closer(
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

/// S-4: a region with the letter S-3 found: the region `x_closest` is in
/// when the robot should stay in it (the letter is read at the next
/// waypoint and is its own), otherwise one of the other regions of that
/// label, drawn uniformly; `None` when there is no other.
pub fn target_region(
    problem: &Problem,
    x_closest: &Point,
    letter_closest: Letter,
    (letter, steps): (Letter, u32),
    rng: &mut PlannerRng,
) -> Option<usize> {
    let here = problem.region_at(x_closest);
    if steps == 1 && letter == letter_closest {
        return here;
    }
    let rs = problem.regions_of_letter(letter);
    let others = rs.iter().filter(|&&r| Some(r) != here).count();
    if others == 0 {
        return None;
    }
    let k = pick(rng, others);
    rs.iter().copied().filter(|&r| Some(r) != here).nth(k)
}

/// A target just outside region `r` (2% of the length scale past the
/// boundary point nearest to `x`), for a node that must leave `r` to come
/// back; `None` when that point is not free.
pub fn exit_target(problem: &Problem, x: &Point, r: usize) -> Option<Target> {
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
    (problem.is_free(&exit) && problem.letter_at(&exit) == 0).then_some(Target {
        letter: Some(0),
        region: None,
        steps: 1,
        point: exit,
        waypoint: exit,
        path: true,
        grid: false,
    })
}

/// S-4's target `point` `x^L` (with its letter, region and steps), its S-5
/// waypoint not looked up yet: `x^L` itself, `path` false (see
/// [`waypoint`], which the sampler calls when a draw or an observer needs it).
pub fn unresolved(
    letter: Option<Letter>,
    region: Option<usize>,
    steps: u32,
    point: Point,
) -> Target {
    Target {
        letter,
        region,
        steps,
        point,
        waypoint: point,
        path: false,
        grid: false,
    }
}

/// S-5's waypoint from `x_closest` toward `point` and whether the
/// visibility graph has a path there (`point` itself, `false`, without one).
pub fn waypoint(visibility: &Guide, x_closest: &Point, point: &Point) -> (Point, bool) {
    match visibility.next_waypoint(x_closest, point) {
        Some(w) => (w, true),
        None => (*point, false),
    }
}

/// S-6: a point at distance `|N(0, distance_sd)|` (a fraction of the length
/// scale) and heading `N(heading0, heading_sd)` from `x_closest`, `heading0`
/// toward the waypoint (toward `x^L` when `x_closest` is the waypoint, any
/// heading when it is `x^L` too: `atan2(0, 0)` would always point east).
/// A draw outside the free space is drawn again, [`REDRAWS`] times at most
/// (clamping onto the bounds was measured: it piles samples on the border,
/// 43 -> 57 median iterations on the 200 benchmark instances x 3 seeds).
/// Returns the point and its `(distance, heading)`.
///
/// The distance's scale is the square root of the free area, as for the
/// step. Measured against the width, x 3 seeds: 200 instances (seed 2024)
/// mean 74.6 -> 68.2 iterations, 240 instances (seed 4242) 122.0 -> 130.8: no
/// clear effect; kept for workspaces that are not squares.
pub fn toward_target(
    problem: &Problem,
    settings: &BiasedSettings,
    x_closest: &Point,
    target: &Target,
    rng: &mut PlannerRng,
) -> Option<(Point, (f64, f64))> {
    let cfg = settings;
    let x_c = *x_closest;
    let dir = if (target.waypoint - x_c).norm() > 1e-12 {
        target.waypoint - x_c
    } else {
        target.point - x_c
    };
    let heading0 = if dir.norm() > 1e-12 {
        dir.y.atan2(dir.x)
    } else {
        rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
    };
    let dist = Normal::new(0.0, cfg.distance_sd * problem.length_scale()).ok()?;
    let head = Normal::new(heading0, cfg.heading_sd).ok()?;
    for _ in 0..REDRAWS {
        let d: f64 = dist.sample(rng).abs();
        let h: f64 = head.sample(rng);
        let p = Point::new(x_c.x + d * h.cos(), x_c.y + d * h.sin());
        if problem.is_free(&p) {
            return Some((p, (d, h)));
        }
    }
    None
}

/// Per-row prefix sums of PathNet's heatmap over the free cells:
/// `cum[r * (GRID + 1) + c]` is the weight of cells `(r, 0..c)`. Built once
/// per tree root, so that C-2 draws in O(rows + log columns).
pub fn row_prefix_sums(heatmap: &[f32], free: &[bool]) -> Vec<f64> {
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

/// What a C-2 draw chose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatmapDraw {
    /// `x_rand`.
    pub point: Point,
    /// The rectangle drawn in (lower-left, upper-right).
    pub rect: (Point, Point),
    /// The heatmap cell `(row, col)`.
    pub cell: (usize, usize),
    /// Its heatmap value.
    pub value: f32,
    /// Its share of the rectangle's weight.
    pub share: f64,
}

/// C-2: a heatmap cell inside the rectangle spanned by `a` and `b` (at least
/// the cells they lie in), drawn with probability proportional to PathNet's
/// value among the free cells (uniformly when they are all 0), and a point
/// uniform in it. `cum` is [`row_prefix_sums`] of `heatmap`, which covers
/// `frame` (lower-left, upper-right: the networks' square frame around the
/// bounds, [`crate::nn::encode::frame`]).
pub fn heatmap_draw(
    problem: &Problem,
    heatmap: &[f32],
    frame: (Point, Point),
    cum: &[f64],
    a: &Point,
    b: &Point,
    rng: &mut PlannerRng,
) -> HeatmapDraw {
    let ws = &problem.workspace;
    let (min, max) = frame;
    let (w, h) = (max.x - min.x, max.y - min.y);
    let col = |x: f64| (((x - min.x) / w * GRID as f64).floor().max(0.0) as usize).min(GRID - 1);
    let row = |y: f64| (((max.y - y) / h * GRID as f64).floor().max(0.0) as usize).min(GRID - 1);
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
    // A cell the bounds cut (only in a non-square frame's padded rows or
    // columns, and only when no cell of the rectangle has weight) keeps its
    // point inside the bounds: clamping leaves every inner point as drawn.
    let point = Point::new(
        (min.x + (c as f64 + rng.random::<f64>()) * dx).clamp(ws.min.x, ws.max.x),
        (max.y - (r as f64 + rng.random::<f64>()) * dy).clamp(ws.min.y, ws.max.y),
    );
    let lo = Point::new(min.x + c0 as f64 * dx, max.y - (r1 + 1) as f64 * dy);
    let hi = Point::new(min.x + (c1 + 1) as f64 * dx, max.y - r0 as f64 * dy);
    let cell_w = cum[r * stride + c + 1] - cum[r * stride + c];
    let share = if total > 0.0 {
        cell_w / total
    } else {
        1.0 / count as f64
    };
    HeatmapDraw {
        point,
        rect: (lo, hi),
        cell: (r, c),
        value: heatmap[r * GRID + c],
        share,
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
            let HeatmapDraw {
                point: pt,
                rect: (lo, hi),
                cell,
                value: v,
                share,
            } = heatmap_draw(
                &p,
                &heat,
                crate::nn::encode::frame(&p.workspace),
                &cum,
                &a,
                &b,
                &mut rng,
            );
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
            let cell = heatmap_draw(
                &p,
                &heat,
                crate::nn::encode::frame(&p.workspace),
                &cum,
                &a,
                &b,
                &mut rng,
            )
            .cell;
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
    fn draws_on_a_long_workspace_stay_in_its_bounds() {
        // 4 x 1: the frame pads 1.5 above and below, and the cells the
        // bounds cut (rows 75 and 124 are whole here; a 4 x 1.01 map cuts
        // them) are never drawn outside.
        let text = "formula = \"<> l1\"\n[workspace]\nbounds = [[0.0, 0.0], [4.0, 1.01]]\nstart = [0.1, 0.1]\n[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[3.0, 0.8], [3.1, 0.8], [3.1, 0.9], [3.0, 0.9]]\n";
        let sc = Scenario::from_toml_str(text, "t.toml").expect("scenario");
        let p = crate::problem::problem_of(&sc, None).expect("problem");
        let r = crate::nn::encode::raster(&p.workspace);
        let free: Vec<bool> = r
            .cells
            .iter()
            .map(|c| *c != crate::workspace::Cell::Obstacle)
            .collect();
        let mut rng = PlannerRng::seed_from_u64(3);
        for heat in [vec![0.0f32; GRID * GRID], vec![1.0f32; GRID * GRID]] {
            let cum = row_prefix_sums(&heat, &free);
            for _ in 0..2000 {
                let a = Point::new(rng.random::<f64>() * 4.0, rng.random::<f64>() * 1.01);
                let b = Point::new(rng.random::<f64>() * 4.0, rng.random::<f64>() * 1.01);
                let d = heatmap_draw(
                    &p,
                    &heat,
                    crate::nn::encode::frame(&p.workspace),
                    &cum,
                    &a,
                    &b,
                    &mut rng,
                );
                assert!(p.workspace.in_bounds(&d.point), "{} from {a} {b}", d.point);
                if heat[0] > 0.0 {
                    assert!(free[d.cell.0 * GRID + d.cell.1], "{:?}", d.cell);
                }
            }
        }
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
            .filter(|_| {
                heatmap_draw(
                    &p,
                    &heat,
                    crate::nn::encode::frame(&p.workspace),
                    &cum,
                    &a,
                    &b,
                    &mut rng,
                )
                .cell
                    == (10, 10)
            })
            .count();
        let share = first as f64 / n as f64;
        assert!((share - 0.75).abs() < 0.03, "{share}");
    }

    /// The cells `n` draws over random rectangles pick from `heat`, the
    /// rectangles' corners and the draws from one seed.
    fn cells_drawn(p: &Problem, heat: &[f32], n: usize) -> Vec<(usize, usize)> {
        let cum = row_prefix_sums(heat, &vec![true; GRID * GRID]);
        let mut rng = PlannerRng::seed_from_u64(11);
        (0..n)
            .map(|_| {
                let a = Point::new(rng.random::<f64>(), rng.random::<f64>());
                let b = Point::new(rng.random::<f64>(), rng.random::<f64>());
                let frame = crate::nn::encode::frame(&p.workspace);
                heatmap_draw(p, heat, frame, &cum, &a, &b, &mut rng).cell
            })
            .collect()
    }

    /// Networks' outputs differ in their last bits between CPUs (tract's
    /// kernels). A C-2 draw from outputs perturbed by 1 to 4 units in the
    /// last place picks the same cell unless its random number lands
    /// within the perturbation of a cell's edge: about 8 in a million
    /// here. Rounding
    /// the outputs to a fixed step first (quantising) does not remove
    /// that, it makes it worse: a value near a rounding edge moves by a
    /// whole step. (Table I, 480 instances under three x86-64 kernel sets:
    /// 1 nn run of 480 differed as drawn here, 3-8 with the outputs
    /// rounded to 1/256 or 1/65,536; README, "Determinism".)
    #[test]
    fn draws_from_outputs_perturbed_in_their_last_bits_pick_the_same_cells() {
        use rand::Rng;
        let p = problem();
        let mut rng = PlannerRng::seed_from_u64(5);
        // Heat skewed toward 0, as the nets' outputs are.
        let heat: Vec<f32> = (0..GRID * GRID)
            .map(|_| rng.random::<f32>().powi(3))
            .collect();
        let perturbed: Vec<f32> = heat
            .iter()
            .map(|&v| {
                let k: u32 = rng.random_range(1..=4);
                let bits = if rng.random_bool(0.5) {
                    v.to_bits() + k
                } else {
                    v.to_bits().saturating_sub(k)
                };
                f32::from_bits(bits)
            })
            .collect();
        assert!(
            heat.iter()
                .zip(&perturbed)
                .all(|(a, b)| a != b || *a == 0.0)
        );
        let n = 500_000;
        let flips = |a: &[f32], b: &[f32]| {
            let (x, y) = (cells_drawn(&p, a, n), cells_drawn(&p, b, n));
            x.iter().zip(&y).filter(|(u, v)| u != v).count()
        };
        let raw = flips(&heat, &perturbed);
        let round = |h: &[f32]| -> Vec<f32> {
            h.iter()
                .map(|v| (v * 65_536.0).round() / 65_536.0)
                .collect()
        };
        let quantised = flips(&round(&heat), &round(&perturbed));
        // Here: 4 of 500,000 draws moved, 33 with the outputs quantised.
        assert!(raw <= 10, "{raw} of {n} draws moved");
        assert!(quantised > 4 * raw, "quantised {quantised}, raw {raw}");
    }
}
