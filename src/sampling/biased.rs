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

use super::settings::BiasedSettings;
use super::steps::{self, ProductIndex};
use super::{Decision, PlannerRng, SampleContext, Sampler};
use crate::buchi::{Letter, StateId, UNREACHABLE};
use crate::problem::Problem;
use crate::tree::NodeId;
use crate::workspace::{GuideMode, LazyGuide, Location, Point};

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
    /// Whether S-5's guide was the grid guide (`guide = "grid"`, or
    /// `"auto"` on a map of many corners) rather than the visibility graph.
    pub grid: bool,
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
    /// S-6's standard deviations: of the distance, in workspace units (the
    /// setting times the length scale), and of the heading, in radians.
    pub spread: (f64, f64),
    /// Whether the `p_region` coin placed `x_rand` inside the target region
    /// (`[sampler.biased] p_region`; never with the default 0).
    pub in_region: bool,
    /// Why the draw fell back to uniform sampling, if it did.
    pub fallback: Option<&'static str>,
}

impl Default for BiasedDecision {
    /// The decision before any draw: nothing chosen.
    fn default() -> Self {
        BiasedDecision {
            accepting: 0,
            d_min: UNREACHABLE,
            from_d_min: false,
            closest: 0,
            q_closest: 0,
            letter_closest: 0,
            d_closest: UNREACHABLE,
            succ: None,
            target: None,
            toward_target: false,
            polar: None,
            spread: (0.0, 0.0),
            in_region: false,
            fallback: Some("no draw yet"),
        }
    }
}

/// What biased and NN-guided sampling share (steps S-1 to S-5): the
/// visibility graph of the workspace, the region centroids, and an index of
/// the current tree's nodes by product state.
#[derive(Debug)]
pub(super) struct Biasing {
    pub(super) visibility: LazyGuide,
    centroids: Vec<Point>,
    /// Suffix roots whose shortest-path tree is already in `visibility`.
    roots: Vec<Point>,
    /// The current tree's nodes by product state (S-2).
    index: ProductIndex,
    /// The settings of the steps (`[sampler.biased]`, or `[sampler.nn]`'s).
    pub settings: BiasedSettings,
    /// The last target's S-5 waypoint, not looked up yet: `(x_closest,
    /// x^L)`. A draw that does not sample toward the target (the `y_rand`
    /// coin, a heatmap draw) never needs it; [`Biasing::resolve`] looks it
    /// up when the draw or the observer does.
    pending: Option<(Point, Point)>,
}

/// What [`Biasing::aim`] leaves for the draw: the chosen node's point, and
/// whether S-3 walked a shortest product path (NN-guided sampling reports
/// StateNet's probabilities of the pair then).
pub(super) struct Aimed {
    pub x_closest: Point,
    #[cfg_attr(not(feature = "nn"), allow(dead_code))]
    pub walked: bool,
}

impl Biasing {
    /// Builds the guide (the visibility graph or the grid guide) and the
    /// region centroids once for `problem`.
    pub fn new(problem: &Problem, settings: &BiasedSettings) -> Biasing {
        let mut b = Biasing::later(problem, settings);
        b.visibility = b.visibility.build();
        b
    }

    /// As [`Biasing::new`], the guide built when S-5 first needs it (the
    /// NN-guided sampler's heatmap draws never do).
    pub fn later(problem: &Problem, settings: &BiasedSettings) -> Biasing {
        Biasing {
            settings: settings.clone(),
            visibility: LazyGuide::new(
                &problem.workspace,
                settings.guide,
                &Biasing::targets(problem),
            ),
            centroids: problem
                .workspace
                .regions
                .iter()
                .map(|r| r.polygon.centroid())
                .collect(),
            roots: Vec::new(),
            index: ProductIndex::new(problem),
            pending: None,
        }
    }

    /// The centroids of the regions the task reads (S-4's targets).
    fn targets(problem: &Problem) -> Vec<Point> {
        (0..problem.workspace.regions.len())
            .filter(|&r| problem.region_letter(r) != 0)
            .map(|r| problem.workspace.regions[r].polygon.centroid())
            .collect()
    }

    /// Whether there is anything to aim at (the planner refuses problems
    /// without before sampling).
    pub fn has_goal(ctx: &SampleContext<'_>) -> bool {
        let problem = ctx.problem;
        ctx.cycle.is_some()
            || !problem.goal_states().is_empty()
            || !problem.automaton.feasible_accepting().is_empty()
    }

    /// S-1 to S-5 into `d` (its S-6 fields reset): the accepting state, the
    /// closest node, the successor pair, the target and its waypoint, each
    /// choice weighted by `weights` when given (C-1). `d.fallback` says why
    /// there is no target when there is none.
    pub fn aim(
        &mut self,
        ctx: &SampleContext<'_>,
        weights: Option<&[f32]>,
        rng: &mut PlannerRng,
        d: &mut BiasedDecision,
    ) -> Aimed {
        let problem = ctx.problem;
        self.pending = None;
        let accepting = steps::accepting_state(ctx, weights, rng);
        let dist = steps::goal_distances(ctx, accepting);
        self.index.sync(ctx);
        let closest = steps::closest_node(
            &self.index,
            ctx.tree,
            dist,
            self.settings.p_closest,
            weights,
            rng,
        );
        *d = BiasedDecision {
            accepting,
            d_min: closest.d_min,
            from_d_min: closest.from_d_min,
            closest: closest.node,
            q_closest: closest.state,
            letter_closest: closest.letter,
            d_closest: closest.distance,
            succ: None,
            target: None,
            toward_target: false,
            polar: None,
            spread: (
                self.settings.distance_sd * problem.length_scale(),
                self.settings.heading_sd,
            ),
            in_region: false,
            fallback: None,
        };
        let x_closest = ctx.tree.node(closest.node).point;
        // S-3 to S-5: what to aim at.
        let aim = self.aim_at(ctx, dist, &closest, accepting, weights, rng);
        d.succ = aim.succ;
        match aim.target {
            Ok(t) => d.target = Some(t),
            Err(why) => d.fallback = Some(why),
        }
        Aimed {
            x_closest,
            walked: aim.walked,
        }
    }

    /// Which guide S-5 has: the graph or the grid, once built.
    pub fn guide(&self) -> Option<GuideMode> {
        self.visibility.built().map(|g| g.mode())
    }

    /// S-5's waypoint into `d`'s target, if it was left for later (see
    /// `pending`): the second vertex of the visibility graph's shortest
    /// path from `x_closest` to `x^L` (`x^L` itself, with `path` false,
    /// where there is none).
    pub fn resolve(&mut self, d: &mut BiasedDecision) {
        let Some((from, to)) = self.pending.take() else {
            return;
        };
        if let Some(t) = d.target.as_mut() {
            let guide = self.visibility.get();
            let (waypoint, path) = steps::waypoint(guide, &from, &to);
            t.waypoint = waypoint;
            t.path = path;
            t.grid = guide.mode() == GuideMode::Grid;
        }
    }

    /// The region draw (`[planner] p_region`): with that probability, when
    /// the target is a region, a point uniform over the region's free part
    /// (by rejection in its box; `None` after 64 misses, or when the coin
    /// says no). No random number is drawn when `p_region` is 0.
    pub fn region_draw(
        &self,
        problem: &Problem,
        d: &mut BiasedDecision,
        rng: &mut PlannerRng,
    ) -> Option<Point> {
        let p = self.settings.p_region;
        let r = d.target.as_ref()?.region?;
        if p <= 0.0 || !rng.random_bool(p.min(1.0)) {
            return None;
        }
        let polygon = &problem.workspace.regions[r].polygon;
        let b = polygon.aabb();
        for _ in 0..64 {
            let x = Point::new(
                b.min.x + rng.random::<f64>() * (b.max.x - b.min.x),
                b.min.y + rng.random::<f64>() * (b.max.y - b.min.y),
            );
            if polygon.locate(&x) != Location::Outside && problem.is_free(&x) {
                d.in_region = true;
                return Some(x);
            }
        }
        d.fallback = Some("64 draws in the target region's box found no free point of it");
        None
    }
}

/// The biased sampler (S-1 to S-6): composes the steps of [`super::steps`]
/// in the paper's order, and keeps the decision of its last draw.
#[derive(Debug)]
pub struct BiasedSampler {
    biasing: Biasing,
    last: BiasedDecision,
}

impl BiasedSampler {
    /// Builds the visibility graph and the region centroids once for
    /// `problem`, with the default settings.
    pub fn new(problem: &Problem) -> BiasedSampler {
        BiasedSampler::with_settings(problem, &BiasedSettings::default())
    }

    /// As [`BiasedSampler::new`], with these settings (`[sampler.biased]`).
    pub fn with_settings(problem: &Problem, settings: &BiasedSettings) -> BiasedSampler {
        BiasedSampler {
            biasing: Biasing::new(problem, settings),
            last: BiasedDecision::default(),
        }
    }

    /// The decision of the last draw.
    pub fn last(&self) -> &BiasedDecision {
        &self.last
    }
}

/// What S-3 to S-5 chose: the successor pair, whether it came from walking
/// a shortest product path (StateNet's `p_succ` is reported for those), and
/// the target, or why there is none.
struct Aim {
    succ: Option<(StateId, StateId)>,
    walked: bool,
    target: Result<Target, &'static str>,
}

impl Biasing {
    /// The suffix root as a target of the visibility graph (its shortest-path
    /// tree is built once per root).
    fn aim_at_root(&mut self, x_c: &Point, root: Point, steps: u32) -> Target {
        if !self.roots.contains(&root) {
            self.visibility.add_target(&root);
            self.roots.push(root);
        }
        self.pending = Some((*x_c, root));
        steps::unresolved(None, None, steps, root)
    }

    /// S-3 to S-5 from `closest`: the successor states on a shortest product
    /// path, the region whose letter comes next on it (or the suffix root,
    /// or the way out of the region the node is in), and the waypoint toward it.
    fn aim_at(
        &mut self,
        ctx: &SampleContext<'_>,
        dist: &[u32],
        closest: &steps::Closest,
        accepting: StateId,
        weights: Option<&[f32]>,
        rng: &mut PlannerRng,
    ) -> Aim {
        let problem = ctx.problem;
        let x_c = ctx.tree.node(closest.node).point;
        let depart = closest.distance;
        // Where the walk stops: at a prefix goal, or one step before the suffix root.
        let end = if ctx.cycle.is_some() { 1 } else { 0 };
        let fail = |why| Aim {
            succ: None,
            walked: false,
            target: Err(why),
        };
        if let (1, Some((_, root))) = (depart, ctx.cycle) {
            // The node can close the cycle: aim at the root.
            return Aim {
                succ: Some((closest.state, accepting)),
                walked: false,
                target: Ok(self.aim_at_root(&x_c, root, 1)),
            };
        }
        if depart == UNREACHABLE {
            return fail("the chosen node cannot reach the goal");
        }
        if depart <= end {
            return fail("the chosen node already is a goal");
        }
        let walk = steps::successor_states(problem, dist, closest, end, accepting, weights, rng);
        let here = problem.region_at(&x_c);
        let target = match walk.letter {
            Some(found) => {
                match steps::target_region(problem, &x_c, closest.letter, found, rng) {
                    Some(r) => {
                        self.pending = Some((x_c, self.centroids[r]));
                        Ok(steps::unresolved(
                            Some(found.0),
                            Some(r),
                            found.1,
                            self.centroids[r],
                        ))
                    }
                    None => match here {
                        // The next region is the one the node is in, after a
                        // step outside (`GF l1` from inside l1): aim just
                        // outside it first, at the nearest way out.
                        Some(h) if problem.region_letter(h) == found.0 => {
                            steps::exit_target(problem, &x_c, h)
                                .ok_or("the way out of the region the node is in is blocked")
                        }
                        _ => Err("the region to reach next is the one being left"),
                    },
                }
            }
            None => match ctx.cycle {
                // Only free-space steps before the cycle closes: the root.
                Some((_, root)) if walk.remaining == end => {
                    Ok(self.aim_at_root(&x_c, root, depart))
                }
                _ => Err("the next steps need no region"),
            },
        };
        Aim {
            succ: walk.pair,
            walked: walk.pair.is_some(),
            target,
        }
    }
}

impl Sampler for BiasedSampler {
    fn name(&self) -> &'static str {
        "biased"
    }

    fn decision(&self) -> &dyn Decision {
        &self.last
    }

    fn guide(&self) -> Option<GuideMode> {
        self.biasing.guide()
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        let problem = ctx.problem;
        if !Biasing::has_goal(ctx) {
            self.last = BiasedDecision {
                fallback: Some("there is no accepting state to aim at"),
                ..BiasedDecision::default()
            };
            return problem.sample_free(rng);
        }
        let d = &mut self.last;
        let aimed = self.biasing.aim(ctx, None, rng, d);
        if ctx.explain {
            self.biasing.resolve(d);
        }
        if let Some(x) = self.biasing.region_draw(problem, d, rng) {
            return x;
        }
        // S-6: toward the target with probability y_rand.
        if d.target.is_some() {
            d.toward_target = rng.random_bool(self.biasing.settings.y_rand);
            if d.toward_target {
                self.biasing.resolve(d);
                let Some(t) = &d.target else {
                    return problem.sample_free(rng);
                };
                match steps::toward_target(
                    problem,
                    &self.biasing.settings,
                    &aimed.x_closest,
                    t,
                    rng,
                ) {
                    Some((point, polar)) => {
                        d.polar = Some(polar);
                        return point;
                    }
                    None => d.fallback = Some("16 draws toward the target left the free space"),
                }
            }
        }
        problem.sample_free(rng)
    }
}
