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

use super::steps::{self, ProductIndex};
use super::{Decision, PlannerRng, Sample, SampleContext, Sampler};
use crate::buchi::{Letter, StateId, UNREACHABLE};
use crate::nn::encode::{self, GRID};
use crate::nn::{ModelError, Models, Predictions};
use crate::problem::Problem;
use crate::tree::{NodeId, Phase};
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
/// of the current tree's nodes by product state; composes the steps of
/// [`super::steps`].
#[derive(Debug)]
pub struct BiasedSampler {
    visibility: VisibilityGraph,
    centroids: Vec<Point>,
    /// Suffix roots whose shortest-path tree is already in `visibility`.
    roots: Vec<Point>,
    /// The current tree's nodes by product state (S-2).
    index: ProductIndex,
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
    /// Row prefix sums of the current heatmap (see [`steps::row_prefix_sums`]).
    cum: Vec<f64>,
}

impl BiasedSampler {
    /// Builds the visibility graph and the region centroids once for `problem`.
    pub fn new(problem: &Problem) -> BiasedSampler {
        BiasedSampler {
            visibility: VisibilityGraph::new(&problem.workspace),
            centroids: problem
                .workspace
                .regions
                .iter()
                .map(|r| r.polygon.centroid())
                .collect(),
            roots: Vec::new(),
            index: ProductIndex::new(problem),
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
}

/// What S-3 to S-5 chose: the successor pair, whether it came from walking
/// a shortest product path (StateNet's `p_succ` is reported for those), and
/// the target, or why there is none.
struct Aim {
    succ: Option<(StateId, StateId)>,
    walked: bool,
    target: Result<Target, &'static str>,
}

impl BiasedSampler {
    /// C-1: with probability `alpha`, StateNet's state probabilities weight
    /// the choices of S-1 to S-3 (else they are uniform, as in biased);
    /// `None` without networks (and then no coin is tossed).
    fn statenet_weights(&self, rng: &mut PlannerRng) -> Option<Vec<f32>> {
        let g = self.guide.as_ref()?;
        let p = &g.current.as_ref()?.1.state_prob;
        rng.random_bool(g.alpha.clamp(0.0, 1.0)).then(|| p.clone())
    }

    /// The suffix root as a target of the visibility graph (its shortest-path
    /// tree is built once per root).
    fn aim_at_root(&mut self, x_c: &Point, root: Point, steps: u32) -> Target {
        if !self.roots.contains(&root) {
            self.visibility.add_target(&root);
            self.roots.push(root);
        }
        steps::aim(&self.visibility, x_c, None, None, steps, root)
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
                    Some(r) => Ok(steps::aim(
                        &self.visibility,
                        &x_c,
                        Some(found.0),
                        Some(r),
                        found.1,
                        self.centroids[r],
                    )),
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
            guide.cum = steps::row_prefix_sums(&p.heatmap, &guide.free);
            guide.current = Some((key, p));
        }
        Ok(guide.current.as_ref().map(|c| &c.1))
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Sample {
        let problem = ctx.problem;
        if ctx.cycle.is_none()
            && problem.goal_states().is_empty()
            && problem.automaton.feasible_accepting().is_empty()
        {
            // Nothing to aim at (the planner refuses such problems before sampling).
            return Sample {
                point: problem.workspace.sample_free(rng),
                decision: Decision::Uniform,
            };
        }
        let weights = self.statenet_weights(rng);
        let weights = weights.as_deref();
        let accepting = steps::accepting_state(ctx, weights, rng);
        let dist = steps::goal_distances(ctx, accepting);
        self.index.sync(ctx);
        let closest = steps::closest_node(
            &self.index,
            ctx.tree,
            dist,
            problem.config.p_closest,
            weights,
            rng,
        );
        let mut decision = BiasedDecision {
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
            fallback: None,
            nn: self.predictions().map(|p| NnDecision {
                statenet: weights.is_some(),
                p_accepting: p.state_prob[accepting],
                p_closest: p.state_prob[closest.state],
                p_succ: None,
                rect: None,
                cell: None,
                cell_weight: None,
            }),
        };
        let x_c = ctx.tree.node(closest.node).point;
        // S-3 to S-5: what to aim at.
        let aim = self.aim_at(ctx, dist, &closest, accepting, weights, rng);
        decision.succ = aim.succ;
        if let (true, Some(nn), Some(p), Some((s1, s2))) = (
            aim.walked,
            decision.nn.as_mut(),
            self.predictions(),
            aim.succ,
        ) {
            nn.p_succ = Some((p.state_prob[s1], p.state_prob[s2]));
        }
        match aim.target {
            Ok(t) => decision.target = Some(t),
            Err(why) => decision.fallback = Some(why),
        }
        // S-6 (or C-2): toward the target with probability y_rand.
        if let Some(t) = &decision.target {
            decision.toward_target = rng.random_bool(problem.config.y_rand);
            let heatmap = self
                .guide
                .as_ref()
                .and_then(|g| g.current.as_ref().map(|c| (&c.1.heatmap, &g.cum)));
            match (decision.toward_target, heatmap) {
                (true, Some((heatmap, cum))) => {
                    // C-2: x_rand from PathNet's heatmap over the rectangle
                    // between x^L and x_closest (S-5 and S-6 replaced).
                    for _ in 0..steps::REDRAWS {
                        let d = steps::heatmap_draw(problem, heatmap, cum, &t.point, &x_c, rng);
                        if problem.is_free(&d.point) {
                            if let Some(nn) = decision.nn.as_mut() {
                                nn.rect = Some(d.rect);
                                nn.cell = Some(d.cell);
                                nn.cell_weight = Some((d.value, d.share));
                            }
                            return Sample {
                                point: d.point,
                                decision: Decision::Biased(Box::new(decision)),
                            };
                        }
                    }
                    decision.fallback = Some("16 heatmap draws left the free space");
                }
                (true, None) => match steps::toward_target(problem, &x_c, t, rng) {
                    Some((point, polar)) => {
                        decision.polar = Some(polar);
                        return Sample {
                            point,
                            decision: Decision::Biased(Box::new(decision)),
                        };
                    }
                    None => {
                        decision.fallback = Some("16 draws toward the target left the free space")
                    }
                },
                (false, _) => {}
            }
        }
        Sample {
            point: problem.workspace.sample_free(rng),
            decision: Decision::Biased(Box::new(decision)),
        }
    }
}
