//! NN-guided sampling (NNgTL, C-1 and C-2): the biased steps S-1 to S-5,
//! with StateNet's probabilities weighting their state choices (with
//! probability `alpha`) and PathNet's heatmap placing `x_rand` between the
//! chosen node and the target instead of S-6. The networks run once per
//! tree root ([`Sampler::tree_started`]); their output is this strategy's
//! [`Guidance`].

use rand::Rng;

use super::ablation::{Arm, Stand};
use super::biased::Biasing;
use super::explain::Names;
use super::settings::{HeatRect, NnSettings};
use super::sketch::{Datum, Frame, Role, Sketch};
use super::steps;
use super::{
    BiasedDecision, Decision, Guidance, Heatmap, PlannerRng, SampleContext, Sampler, SamplerError,
};
use crate::nn::encode::{self, GRID};
use crate::nn::{ModelError, Models};
use crate::problem::Problem;
use crate::tree::Phase;
use crate::util::Fixed;
use crate::workspace::{Cell, Point};

/// The choices of an NN-guided draw (C-1 and C-2 of the paper).
#[derive(Clone, Debug, PartialEq)]
pub struct NnChoices {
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
    /// C-2: whether the rectangle reached to S-5's waypoint rather than to
    /// `x^L` (`[sampler.nn] rect = "waypoint"`).
    pub to_waypoint: bool,
    /// C-2 left out: `x^L` was out of sight of `x_closest` and the
    /// `out_of_sight` coin, which keeps C-2 with this probability
    /// (`[sampler.nn] out_of_sight`), chose S-6 toward the waypoint.
    pub out_of_sight: Option<f64>,
}

/// Every choice an NN-guided draw made: the biased steps, and what the
/// networks decided (`None` before the networks ran for the tree).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NnDecision {
    /// S-1 to S-6 (S-6 only when C-2 had no heatmap).
    pub steps: BiasedDecision,
    /// C-1 and C-2.
    pub nn: Option<NnChoices>,
}

impl NnChoices {
    /// C-1 and C-2's numbers, by name.
    pub fn data(&self) -> Vec<(&'static str, Datum)> {
        let n = Datum::Number;
        let nan = f64::NAN;
        let (s1, s2) = self
            .p_succ
            .map_or((nan, nan), |(a, b)| (f64::from(a), f64::from(b)));
        let (row, col) = self.cell.map_or((nan, nan), |(r, c)| (r as f64, c as f64));
        let (heat, share) = self
            .cell_weight
            .map_or((nan, nan), |(v, w)| (f64::from(v), w));
        vec![
            ("alpha_coin_statenet", Datum::Flag(self.statenet)),
            ("p_accepting", n(f64::from(self.p_accepting))),
            ("p_closest", n(f64::from(self.p_closest))),
            ("p_succ1", n(s1)),
            ("p_succ2", n(s2)),
            ("heatmap_row", n(row)),
            ("heatmap_col", n(col)),
            ("heatmap_value", n(heat)),
            ("heatmap_share", n(share)),
        ]
    }
}

impl Decision for NnDecision {
    fn headline(&self, names: &Names<'_>) -> String {
        if self.steps.fallback.is_none() && self.nn.as_ref().is_some_and(|nn| nn.rect.is_some()) {
            let mut s = self.steps.aim_headline(names);
            s.push_str("; drawn from PathNet's heatmap on the way");
            return s;
        }
        self.steps.headline(names)
    }

    fn details(&self, names: &Names<'_>, out: &mut String) {
        use std::fmt::Write as _;
        let d = &self.steps;
        d.aim_details(names, out);
        if let Some(nn) = &self.nn {
            let _ = write!(
                out,
                "- **C-1 · StateNet.** The alpha coin {}: p(`{}`) = {}, p(`{}`) = {}",
                if nn.statenet {
                    "let StateNet's probabilities weight the choices of S-1 to S-3"
                } else {
                    "made S-1 to S-3 choose as in biased sampling"
                },
                names.state(d.accepting),
                Fixed(f64::from(nn.p_accepting), 2),
                names.state(d.q_closest),
                Fixed(f64::from(nn.p_closest), 2)
            );
            if let (Some((a, b)), Some((s1, s2))) = (nn.p_succ, d.succ) {
                let _ = write!(
                    out,
                    ", p(`{}`) = {}, p(`{}`) = {}",
                    names.state(s1),
                    Fixed(f64::from(a), 2),
                    names.state(s2),
                    Fixed(f64::from(b), 2)
                );
            }
            out.push_str(".\n");
            if let Some(p) = nn.out_of_sight {
                let _ = writeln!(
                    out,
                    "- **C-2 · left out.** x^L is out of sight of node #{} (S-5's waypoint is \
                     an obstacle's corner), and the `out_of_sight` coin (C-2 kept with \
                     probability {}) chose S-6 toward the waypoint.",
                    d.closest,
                    Fixed(p, 2)
                );
            }
            if let (Some((lo, hi)), Some((r, c)), Some((v, share))) =
                (nn.rect, nn.cell, nn.cell_weight)
            {
                let _ = writeln!(
                    out,
                    "- **C-2 · PathNet.** `x_rand` drawn from PathNet's heatmap inside the \
                     rectangle ({}, {})-({}, {}) between node #{} and {}: cell \
                     ({r}, {c}), heat {}, {}% of the rectangle's weight.",
                    Fixed(lo.x, 3),
                    Fixed(lo.y, 3),
                    Fixed(hi.x, 3),
                    Fixed(hi.y, 3),
                    d.closest,
                    if nn.to_waypoint {
                        "S-5's waypoint toward x^L"
                    } else {
                        "x^L"
                    },
                    Fixed(f64::from(v), 3),
                    Fixed(share * 100.0, 2)
                );
                return;
            }
        }
        d.draw_details(out);
    }

    /// The biased steps' drawing, with C-2's rectangle in place of S-5's
    /// line and S-6's wedge when the heatmap placed the sample.
    fn sketch(&self, frame: &Frame<'_>, out: &mut dyn Sketch) {
        let Some(xc) = self.steps.sketch_aim(frame, out) else {
            return;
        };
        match self.nn.as_ref().and_then(|nn| nn.rect) {
            Some((lo, hi)) => out.line(
                &[lo, Point::new(hi.x, lo.y), hi, Point::new(lo.x, hi.y), lo],
                Role::Area,
                "C-2: x_rand drawn from PathNet's heatmap inside this rectangle",
            ),
            None => self.steps.sketch_draw(xc, frame, out),
        }
    }

    fn data(&self) -> Option<(&'static str, Vec<(&'static str, Datum)>)> {
        self.nn.as_ref().map(|nn| ("nn/sample", nn.data()))
    }
}

/// The NN-guided sampler: the biased steps composed with C-1 and C-2 (or,
/// for an ablation [`Arm`], with parts of them swapped out).
#[derive(Debug)]
pub struct NnSampler {
    biasing: Biasing,
    models: Models,
    arm: Arm,
    /// The arm's heatmap in place of PathNet's, if any.
    stand: Stand,
    alpha: f64,
    /// C-2's heatmap power (`[sampler.nn] heat_power`).
    heat_power: f64,
    /// C-2's rectangle's far corner (`[sampler.nn] rect`).
    rect: HeatRect,
    /// The probability of keeping C-2 when `x^L` is out of sight
    /// (`[sampler.nn] out_of_sight`).
    out_of_sight: f64,
    /// Free (non-obstacle) cells of the `GRID x GRID` raster.
    free: Vec<bool>,
    /// The workspace at the networks' grid and the automaton's encoding,
    /// made once: every tree root's prediction reuses them.
    raster: crate::workspace::raster::Raster,
    graph: encode::GraphEncoding,
    /// The tree the guidance is for, and the guidance.
    current: Option<((Phase, Point), Guidance)>,
    /// Row prefix sums of the current heatmap (see [`steps::row_prefix_sums`]).
    cum: Vec<f64>,
    last: NnDecision,
}

impl NnSampler {
    /// The NN-guided sampler for `problem` with `models` and the default
    /// settings; fails when the problem does not fit the networks.
    pub fn new(problem: &Problem, models: Models) -> Result<NnSampler, ModelError> {
        NnSampler::build(
            problem,
            models,
            Arm::Full,
            Stand::PathNet,
            &NnSettings::default(),
        )
    }

    /// The sampler of an arm (see [`Arm`]) with these settings (`[sampler.nn]`).
    pub fn arm(
        problem: &Problem,
        models: Models,
        arm: Arm,
        settings: &NnSettings,
    ) -> Result<NnSampler, ArmError> {
        encode::check_fits(problem).map_err(ModelError::from)?;
        let stand = Stand::of(arm, problem).map_err(ArmError::Stand)?;
        Ok(NnSampler::build(problem, models, arm, stand, settings)?)
    }

    fn build(
        problem: &Problem,
        models: Models,
        arm: Arm,
        stand: Stand,
        settings: &NnSettings,
    ) -> Result<NnSampler, ModelError> {
        encode::check_fits(problem)?;
        let raster = encode::raster(&problem.workspace);
        let free = raster.cells.iter().map(|c| *c != Cell::Obstacle).collect();
        let graph = encode::encode_automaton(problem)?;
        let alpha = match arm {
            Arm::NoState => 0.0,
            _ => settings.alpha,
        };
        // With the paper's C-2 the guide is built when S-5 first needs it
        // (the heatmap draws never do, unless the draws are explained), so
        // the set-up is the networks' bucket, optimised now. Where the
        // settings send draws toward S-5's waypoint (`out_of_sight` below 1,
        // `rect = "waypoint"`), nearly every run needs the guide: it is built
        // now, in the set-up, as biased builds it. (Built beside the bucket
        // with `rayon::join`, the two contended for the cores: a whole
        // `plan` on the Willow floor took 99-121 ms against 94-103.)
        let eager = settings.out_of_sight < 1.0 || settings.rect == HeatRect::Waypoint;
        let biased = settings.biased();
        models.prepare(graph.num_nodes)?;
        let biasing = if eager {
            Biasing::new(problem, &biased)
        } else {
            Biasing::later(problem, &biased)
        };
        Ok(NnSampler {
            biasing,
            models,
            arm,
            stand,
            alpha,
            heat_power: settings.heat_power,
            rect: settings.rect,
            out_of_sight: settings.out_of_sight,
            free,
            raster,
            graph,
            current: None,
            cum: Vec::new(),
            last: NnDecision::default(),
        })
    }

    /// What the arm's guidance is, in words.
    fn stand_source(&self) -> &'static str {
        match self.arm {
            Arm::Flat => "a flat heatmap (no PathNet) and StateNet's probabilities",
            Arm::Regions => {
                "a hand prior on the task's regions (no PathNet) and StateNet's probabilities"
            }
            Arm::Weighted => {
                "the hand prior's region blobs weighted by PathNet's heat in each region, and StateNet's probabilities"
            }
            Arm::Oracle => "the optimal path's cells (no PathNet) and StateNet's probabilities",
            Arm::Full | Arm::NoState | Arm::Reuse => "PathNet's heatmap",
        }
    }

    /// The guidance for the current tree, once the networks ran.
    pub fn guidance(&self) -> Option<&Guidance> {
        self.current.as_ref().map(|c| &c.1)
    }

    /// The decision of the last draw.
    pub fn last(&self) -> &NnDecision {
        &self.last
    }
}

/// Why an ablation arm cannot be had.
#[derive(Debug, thiserror::Error)]
pub enum ArmError {
    /// The networks do not load or fit.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The arm's heatmap cannot be made (the oracle without an optimum).
    #[error("{0}")]
    Stand(String),
}

impl Sampler for NnSampler {
    fn name(&self) -> &'static str {
        self.arm.name()
    }

    fn decision(&self) -> &dyn Decision {
        &self.last
    }

    fn guide(&self) -> Option<crate::workspace::GuideMode> {
        self.biasing.guide()
    }

    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Guidance>, SamplerError> {
        let root = ctx.tree.node(0).point;
        let key = (ctx.phase, root);
        // `nn-reuse`: every tree after the first (a suffix tree, or the
        // prefix tree resumed) keeps the first tree's prediction.
        if self.arm == Arm::Reuse
            && let Some((k, g)) = &mut self.current
        {
            if *k != key {
                g.source = "the first tree's PathNet heatmap and StateNet probabilities (not rerun at this root)";
                g.seconds = 0.0;
                *k = key;
            }
            return Ok(self.guidance());
        }
        if self.current.as_ref().is_none_or(|c| c.0 != key) {
            let p = self
                .models
                .predict_from(ctx.problem, &self.raster, &self.graph, &root)
                .map_err(|e| SamplerError(e.to_string()))?;
            let (source, heat) = match self.stand.stand_in(ctx.phase, &p.heatmap) {
                None => ("PathNet's heatmap and StateNet's probabilities", p.heatmap),
                Some(h) => (self.stand_source(), h),
            };
            // `[planner] heat_power`: C-2 draws from the heatmap to that power
            // (the recording shows what it draws from).
            let power = self.heat_power;
            let heat: Vec<f32> = if power == 1.0 {
                heat
            } else {
                heat.iter().map(|&v| v.powf(power as f32)).collect()
            };
            self.cum = steps::row_prefix_sums(&heat, &self.free);
            let guidance = Guidance {
                source,
                heatmap: Some(Heatmap {
                    width: GRID,
                    height: GRID,
                    values: heat,
                    frame: (self.raster.min, self.raster.max),
                }),
                state_weights: Some(p.state_prob),
                seconds: p.seconds,
            };
            self.current = Some((key, guidance));
        }
        Ok(self.guidance())
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        let problem = ctx.problem;
        if !Biasing::has_goal(ctx) {
            self.last = NnDecision {
                steps: BiasedDecision {
                    fallback: Some("there is no accepting state to aim at"),
                    ..BiasedDecision::default()
                },
                nn: None,
            };
            return problem.sample_free(rng);
        }
        let guidance = self.current.as_ref().map(|c| &c.1);
        let probs = guidance.and_then(|g| g.state_weights.as_deref());
        let heatmap = guidance.and_then(|g| g.heatmap.as_ref());
        // C-1: with probability alpha, StateNet's probabilities weight S-1 to S-3.
        let weights = probs.filter(|_| rng.random_bool(self.alpha.clamp(0.0, 1.0)));
        let last = &mut self.last;
        let aimed = self.biasing.aim(ctx, weights, rng, &mut last.steps);
        let to_waypoint = self.rect == super::settings::HeatRect::Waypoint;
        if ctx.explain || heatmap.is_none() || to_waypoint {
            // S-5's waypoint: C-2 draws between x_closest and x^L without it
            // (unless `rect = "waypoint"`).
            self.biasing.resolve(&mut last.steps);
        }
        let d = &mut last.steps;
        last.nn = probs.map(|p| NnChoices {
            statenet: weights.is_some(),
            p_accepting: p[d.accepting],
            p_closest: p[d.q_closest],
            p_succ: d
                .succ
                .filter(|_| aimed.walked)
                .map(|(s1, s2)| (p[s1], p[s2])),
            rect: None,
            cell: None,
            cell_weight: None,
            to_waypoint,
            out_of_sight: None,
        });
        if let Some(x) = self.biasing.region_draw(problem, d, rng) {
            return x;
        }
        if d.target.is_none() {
            return problem.sample_free(rng);
        }
        d.toward_target = rng.random_bool(self.biasing.settings.y_rand);
        if !d.toward_target {
            return problem.sample_free(rng);
        }
        let heatmap = out_of_sight(&mut self.biasing, last, self.out_of_sight, heatmap, rng);
        let d = &mut last.steps;
        let Some(t) = &d.target else {
            return problem.sample_free(rng);
        };
        let x_c = aimed.x_closest;
        match heatmap {
            // C-2: x_rand from the heatmap over the rectangle between x^L
            // and x_closest (S-5 and S-6 replaced).
            Some(h) => {
                let corner = if to_waypoint { t.waypoint } else { t.point };
                for _ in 0..steps::REDRAWS {
                    let draw = steps::heatmap_draw(
                        problem, &h.values, h.frame, &self.cum, &corner, &x_c, rng,
                    );
                    if problem.is_free(&draw.point) {
                        if let Some(nn) = last.nn.as_mut() {
                            nn.rect = Some(draw.rect);
                            nn.cell = Some(draw.cell);
                            nn.cell_weight = Some((draw.value, draw.share));
                        }
                        return draw.point;
                    }
                }
                d.fallback = Some("16 heatmap draws left the free space");
            }
            None => match steps::toward_target(problem, &self.biasing.settings, &x_c, t, rng) {
                Some((point, polar)) => {
                    d.polar = Some(polar);
                    return point;
                }
                None => d.fallback = Some("16 draws toward the target left the free space"),
            },
        }
        problem.sample_free(rng)
    }
}

/// `[sampler.nn] out_of_sight` = `p` below 1: where `x^L` is out of sight
/// of `x_closest` (S-5's waypoint is a corner), C-2's `heatmap` only with
/// probability `p`, else none (the draw goes toward the waypoint, as S-6
/// does), noted in `last`. At 1, the paper's C-2: no waypoint looked up, no
/// coin drawn.
fn out_of_sight<'h>(
    biasing: &mut Biasing,
    last: &mut NnDecision,
    p: f64,
    heatmap: Option<&'h Heatmap>,
    rng: &mut PlannerRng,
) -> Option<&'h Heatmap> {
    if p >= 1.0 {
        return heatmap;
    }
    let h = heatmap?;
    biasing.resolve(&mut last.steps);
    let hidden = last
        .steps
        .target
        .as_ref()
        .is_some_and(|t| t.path && t.waypoint != t.point);
    if hidden && !rng.random_bool(p.max(0.0)) {
        if let Some(nn) = last.nn.as_mut() {
            nn.out_of_sight = Some(p);
        }
        return None;
    }
    Some(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sketch::tests::{NODES, Probe, decision, unit_frame};
    use crate::tree::NodeId;

    /// nn leaves its guide for S-5's first question; biased builds its
    /// own at set-up, and so does nn where its settings send draws toward
    /// the waypoint.
    #[test]
    fn the_nn_sampler_builds_its_guide_only_when_asked() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let (_, problem) =
            crate::problem::load_problem(&root.join("scenarios/case_study.toml"), None)
                .expect("the case study");
        let models = crate::nn::Models::shipped().expect("the shipped models");
        let nn = NnSampler::new(&problem, models).expect("an nn sampler");
        assert!(nn.biasing.visibility.built().is_none());
        nn.biasing.visibility.get();
        assert!(nn.biasing.visibility.built().is_some());
        let biased = Biasing::new(&problem, &crate::sampling::BiasedSettings::default());
        assert!(biased.visibility.built().is_some());
        for settings in [
            NnSettings {
                out_of_sight: 0.5,
                ..NnSettings::default()
            },
            NnSettings {
                rect: HeatRect::Waypoint,
                ..NnSettings::default()
            },
        ] {
            let models = crate::nn::Models::shipped().expect("the shipped models");
            let nn = NnSampler::arm(&problem, models, Arm::Full, &settings).expect("an nn sampler");
            assert!(nn.biasing.visibility.built().is_some(), "{settings:?}");
            assert!(nn.guide().is_some());
        }
    }

    #[test]
    fn an_nn_draw_sketches_its_rectangle_and_records_its_numbers() {
        let d = decision();
        let d = NnDecision {
            steps: d,
            nn: Some(NnChoices {
                statenet: true,
                p_accepting: 0.5,
                p_closest: 0.25,
                p_succ: None,
                rect: Some((Point::new(0.2, 0.3), Point::new(0.6, 0.7))),
                cell: Some((4, 5)),
                cell_weight: Some((0.75, 0.125)),
                to_waypoint: false,
                out_of_sight: None,
            }),
        };
        let point_of = |id: NodeId| NODES.get(id).copied();
        let frame = unit_frame(&point_of);
        let mut probe = Probe::default();
        d.sketch(&frame, &mut probe);
        assert_eq!(probe.lines.len(), 1, "the rectangle replaces S-5 and S-6");
        assert_eq!(probe.lines[0].0.len(), 5);
        assert!(probe.lines[0].2.starts_with("C-2"));
        let (entity, data) = d.data().expect("nn numbers");
        assert_eq!(entity, "nn/sample");
        assert_eq!(data[0], ("alpha_coin_statenet", Datum::Flag(true)));
        assert_eq!(data[1], ("p_accepting", Datum::Number(0.5)));
        assert!(matches!(data[3], ("p_succ1", Datum::Number(x)) if x.is_nan()));
        assert_eq!(data[5], ("heatmap_row", Datum::Number(4.0)));
        assert_eq!(data[8], ("heatmap_share", Datum::Number(0.125)));
    }

    /// A draw whose `out_of_sight` coin left C-2 out says so, and draws
    /// S-6's wedge instead of a rectangle.
    #[test]
    fn a_draw_that_left_c2_out_says_why() {
        let d = NnDecision {
            steps: decision(),
            nn: Some(NnChoices {
                statenet: false,
                p_accepting: 0.5,
                p_closest: 0.25,
                p_succ: None,
                rect: None,
                cell: None,
                cell_weight: None,
                to_waypoint: false,
                out_of_sight: Some(0.5),
            }),
        };
        let names = Names {
            states: &[],
            props: &[],
            regions: &[],
        };
        let mut out = String::new();
        d.details(&names, &mut out);
        assert!(out.contains("C-2 · left out"), "{out}");
        assert!(out.contains("probability 0.50"), "{out}");
        let point_of = |id: NodeId| NODES.get(id).copied();
        let frame = unit_frame(&point_of);
        let mut probe = Probe::default();
        d.sketch(&frame, &mut probe);
        assert!(
            probe.lines.iter().all(|l| !l.2.starts_with("C-2")),
            "no rectangle"
        );
    }
}
