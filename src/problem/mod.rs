//! The planning problem: a scenario's workspace and task, its planner
//! parameters, the automaton, and what every strategy reads from them once
//! per problem: the product distances of the automaton with the workspace's
//! label adjacency, the goal letters, and the one prepared geometry that every
//! segment query goes through. Loading from files is in [`load`].
//!
//! May import: `ltl`, `buchi`, `workspace`; nothing above it (`tree`, `nn`,
//! `sampling`, `planner`, `recording`, `bench`: they read problems) (the
//! README's code map; `tests/structure.rs` checks it).

pub mod config;
pub mod import;
pub mod load;
pub mod scenario;

pub use config::PlannerConfig;
pub use load::{LoadError, load_problem, problem_of, problem_with, problem_with_hoa};
pub use scenario::{Scenario, ScenarioError};

use std::collections::BTreeMap;

use thiserror::Error;

use crate::buchi::{Buchi, Letter, PlanningAutomaton, StateId, UNREACHABLE};
use crate::workspace::{Geometry, Point, SegmentFault, Workspace};

/// Why a scenario and an automaton do not make a planning problem.
#[derive(Debug, Error)]
pub enum ProblemError {
    /// The automaton has more propositions than the planner supports.
    #[error("the automaton has {0} propositions; the planner supports at most 63")]
    TooManyPropositions(usize),
    /// The formula has more propositions than the planner supports (refused
    /// before translating it).
    #[error(
        "the formula has {0} atomic propositions; the planner supports at most 63 (a letter is a 64-bit set: one bit per proposition and the empty letter)"
    )]
    FormulaTooManyPropositions(usize),
    /// No accepting state is reachable from the initial state and on a cycle
    /// (one the workspace can close: see [`Problem::is_goal_letter`]).
    #[error(
        "the task is unsatisfiable in this workspace: no accepting state of the automaton is reachable and on a cycle using the letters the regions provide"
    )]
    NoFeasibleAcceptingState,
    /// The start's label already rules the task out.
    #[error(
        "the task cannot be met from the start {0}: reading its label leaves no way to an accepting state"
    )]
    InfeasibleStart(String),
}

/// A planning problem: workspace, automaton and parameters; never changes during a run.
#[derive(Debug)]
pub struct Problem {
    /// Scenario name.
    pub name: String,
    /// The task as written.
    pub formula: String,
    /// The workspace.
    pub workspace: Workspace,
    /// The planning automaton.
    pub automaton: PlanningAutomaton,
    /// The planner's parameters (`[planner]`).
    pub config: PlannerConfig,
    /// The strategies' own tables (`[sampler.NAME]`, as the scenario has
    /// them): each strategy resolves its own
    /// ([`crate::sampling::Strategy::settings`]).
    pub samplers: BTreeMap<String, toml::Table>,
    rule: Geometry,
    region_labels: Vec<String>,
    region_letter: Vec<Letter>,
    letter_regions: Vec<Vec<usize>>,
    /// `goal_letters[q]`: bit `l` set when `q` is feasible accepting and a
    /// robot in `q` at a point labelled `l` can close a cycle back to `(q, l)`
    /// in the workspace (see [`goal_letters`]).
    goal_letters: Vec<u64>,
    /// The feasible accepting states with some goal letter.
    goal_states: Vec<StateId>,
    /// Letters `0..=num_props`: the stride of the product tables below.
    num_letters: usize,
    /// `approach[f][q * num_letters + l]`: fewest waypoint steps from a node
    /// `(q, l)` to a prefix goal in `f` (see [`Problem::approach_distances`]);
    /// empty for states not in `goal_states`.
    approach: Vec<Vec<u32>>,
    /// `returns[f * num_letters + l]`: fewest waypoint steps, at least one,
    /// from each node `(q, l')` back to `(f, l)` (see
    /// [`Problem::return_distances`]); empty unless `l` is a goal letter of `f`.
    returns: Vec<Vec<u32>>,
    /// The length every distance parameter is a fraction of (step size, near
    /// radius): see [`Problem::length_scale`].
    length_scale: f64,
}

/// Cells per side of the grid [`Problem::length_scale`] measures the free area on.
const AREA_GRID: usize = 100;

impl Problem {
    /// Puts a problem together. Regions whose label is not a proposition of the
    /// automaton are ignored by the labeling (their label cannot matter).
    pub fn new(
        name: impl Into<String>,
        formula: impl Into<String>,
        workspace: Workspace,
        buchi: Buchi,
        config: PlannerConfig,
    ) -> Result<Problem, ProblemError> {
        let np = buchi.props.len();
        if np > PlanningAutomaton::MAX_PROPS {
            return Err(ProblemError::TooManyPropositions(np));
        }
        let region_letter: Vec<Letter> = workspace
            .regions
            .iter()
            .map(|r| {
                buchi
                    .props
                    .iter()
                    .position(|p| *p == r.label)
                    .map_or(0, |i| i + 1)
            })
            .collect();
        let mut letter_regions = vec![Vec::new(); np + 1];
        let mut available = 1u64; // the free space outside every region
        for (r, &l) in region_letter.iter().enumerate() {
            if l != 0 {
                letter_regions[l].push(r);
                available |= 1 << l;
            }
        }
        let automaton = PlanningAutomaton::new(buchi, available)
            .ok_or(ProblemError::TooManyPropositions(np))?;
        let rule = Geometry::new(&workspace, region_letter.iter().map(|&l| l != 0).collect());
        let goal_letters = goal_letters(&automaton);
        let goal_states = automaton
            .feasible_accepting()
            .iter()
            .copied()
            .filter(|&q| goal_letters[q] != 0)
            .collect::<Vec<StateId>>();
        let product = ProductGraph::new(&automaton);
        let n = automaton.num_states();
        let mut approach = vec![Vec::new(); n];
        for &f in &goal_states {
            let seeds: Vec<(usize, u32)> = (0..product.nl)
                .filter(|&l| goal_letters[f] >> l & 1 == 1)
                .map(|l| (f * product.nl + l, 0))
                .collect();
            approach[f] = product.distances_to(&seeds);
        }
        let mut returns = vec![Vec::new(); n * product.nl];
        for &f in &goal_states {
            for l in 0..product.nl {
                if goal_letters[f] >> l & 1 == 1 {
                    let t = f * product.nl + l;
                    let seeds: Vec<(usize, u32)> =
                        product.pred[t].iter().map(|&p| (p as usize, 1)).collect();
                    returns[t] = product.distances_to(&seeds);
                }
            }
        }
        let length_scale = free_length_scale(&workspace, &rule);
        let region_labels = workspace.regions.iter().map(|r| r.label.clone()).collect();
        Ok(Problem {
            name: name.into(),
            formula: formula.into(),
            workspace,
            automaton,
            config,
            samplers: BTreeMap::new(),
            rule,
            region_labels,
            region_letter,
            letter_regions,
            goal_letters,
            goal_states,
            num_letters: product.nl,
            approach,
            returns,
            length_scale,
        })
    }

    /// The problem with these strategy tables (`[sampler.NAME]`): set once,
    /// as it is built.
    pub fn with_samplers(mut self, samplers: BTreeMap<String, toml::Table>) -> Problem {
        self.samplers = samplers;
        self
    }

    /// Number of letters, `0..=num_props`: the stride of the tables of
    /// [`Problem::approach_distances`] and [`Problem::return_distances`].
    pub fn num_letters(&self) -> usize {
        self.num_letters
    }

    /// For a prefix goal state `f` (one of [`Problem::goal_states`]), the table
    /// `d[q * num_letters + l]`: the fewest waypoint steps from a tree node in
    /// state `q` at a point labelled `l` to a node in `f` at one of its goal
    /// letters ([`Problem::is_goal_letter`]); `0` for such goal nodes,
    /// [`UNREACHABLE`] when none can be reached.
    ///
    /// Steps are edges of the product of the automaton with the workspace's
    /// label adjacency, over the available letters: `(q, l) -> (q', l')` when
    /// `q' ∈ succ(q, L = l)` and the label can change from `l` to `l'` between
    /// consecutive waypoints (distinct region letters are never consecutive).
    /// Unlike the automaton distance `rho`, it accounts for the node's current
    /// label and for the free space between regions. `None` for other states.
    pub fn approach_distances(&self, f: StateId) -> Option<&[u32]> {
        self.approach
            .get(f)
            .filter(|d| !d.is_empty())
            .map(Vec::as_slice)
    }

    /// For a suffix tree rooted in state `f` at a point labelled `l` (a prefix
    /// goal: `l` a goal letter of `f`), the table `d[q * num_letters + l']`: the
    /// fewest waypoint steps, at least one, from a node `(q, l')` back to
    /// `(f, l)` over the product graph of [`Problem::approach_distances`].
    /// A node at distance 1 can close the cycle with a segment to the root.
    /// `None` when `(f, l)` cannot be a prefix goal.
    pub fn return_distances(&self, f: StateId, l: Letter) -> Option<&[u32]> {
        if l >= self.num_letters {
            return None;
        }
        self.returns
            .get(f * self.num_letters + l)
            .filter(|d| !d.is_empty())
            .map(Vec::as_slice)
    }

    /// Whether `(x, q)` with `L(x) = letter` can be a prefix goal: `q` is
    /// feasible accepting and a cycle back to `q` at a point labelled `letter`
    /// exists in the workspace (sharper than [`PlanningAutomaton::can_cycle`]:
    /// the robot's label cannot jump between two distinct labels without
    /// passing through the empty letter). One table look-up.
    #[inline]
    pub fn is_goal_letter(&self, q: StateId, letter: Letter) -> bool {
        self.goal_letters[q] >> letter & 1 == 1
    }

    /// Whether, reading `letter` in state `q`, a state that can be a prefix goal
    /// is still reachable (e.g. at the start: is the task satisfiable from here?).
    pub fn can_reach_goal_after(&self, q: StateId, letter: Letter) -> bool {
        // Over the product with the workspace's label adjacency (the
        // distances S-2 uses), not the automaton alone: a start whose
        // automaton path needs two region labels in a row is refused too.
        let k = q * self.num_letters + letter;
        self.goal_states.iter().any(|&f| {
            self.approach_distances(f)
                .is_some_and(|d| d.get(k).is_some_and(|&v| v != UNREACHABLE))
        })
    }

    /// The refusals before any search: no prefix goal state at all
    /// ([`ProblemError::NoFeasibleAcceptingState`]), or a start whose label
    /// already rules the task out ([`ProblemError::InfeasibleStart`]).
    pub fn check_feasible(&self) -> Result<(), ProblemError> {
        if self.goal_states.is_empty() {
            return Err(ProblemError::NoFeasibleAcceptingState);
        }
        let x0 = self.workspace.start;
        let l0 = self.letter_at(&x0);
        if !self.can_reach_goal_after(self.automaton.initial(), l0) {
            let label = match self.region_at(&x0) {
                Some(r) if l0 != 0 => format!("(in region {})", self.workspace.regions[r].label),
                _ => "(outside every region of the formula)".to_string(),
            };
            return Err(ProblemError::InfeasibleStart(label));
        }
        Ok(())
    }

    /// The feasible accepting states that can be prefix goals at some label
    /// (S-1's choices for the prefix tree).
    pub fn goal_states(&self) -> &[StateId] {
        &self.goal_states
    }

    /// Whether `p` is in the bounds and in no obstacle's interior (the
    /// prepared geometry every point and segment query of planning goes through).
    #[inline]
    pub fn is_free(&self, p: &Point) -> bool {
        self.rule.is_free(p)
    }

    /// A point drawn uniformly from the free space: the draws of
    /// [`Workspace::sample_free`], each tested through the prepared geometry
    /// (its broad phase) instead of every obstacle, so the same point.
    pub fn sample_free<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Point {
        self.workspace.sample_free_by(rng, |p| self.rule.is_free(p))
    }

    /// The region containing `p` (boundary included), if any.
    #[inline]
    pub fn region_at(&self, p: &Point) -> Option<usize> {
        self.rule.region_at(p)
    }

    /// The formula-relevant label of a point, as an exclusive letter.
    pub fn letter_at(&self, p: &Point) -> Letter {
        self.region_at(p).map_or(0, |r| self.region_letter[r])
    }

    /// The letter of region `r` (`0` when the formula does not use its label).
    pub fn region_letter(&self, r: usize) -> Letter {
        self.region_letter[r]
    }

    /// The regions labeled with letter `l`.
    pub fn regions_of_letter(&self, l: Letter) -> &[usize] {
        &self.letter_regions[l]
    }

    /// The Euclidean distance from `p` to the nearest point with letter `l`
    /// (0 when `p` has it; for letter 0, the way out of `p`'s region;
    /// infinite when no point has it): a lower bound of any path's length.
    pub fn distance_to_letter(&self, p: &Point, l: Letter) -> f64 {
        if self.letter_at(p) == l {
            return 0.0;
        }
        let regions = &self.workspace.regions;
        if l == 0 {
            return self
                .region_at(p)
                .map_or(0.0, |r| regions[r].polygon.boundary_distance(p));
        }
        self.letter_regions[l]
            .iter()
            .map(|&r| regions[r].polygon.boundary_distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The transition rule of the paper: no obstacle, at most one relevant boundary crossing.
    pub fn segment_ok(&self, a: &Point, b: &Point) -> bool {
        self.rule.segment_ok(a, b)
    }

    /// The regions' labels, by region index.
    pub fn region_labels(&self) -> &[String] {
        &self.region_labels
    }

    /// Why the move `a -> b` breaks the transition rule, or `None` when it is allowed.
    pub fn segment_fault(&self, a: &Point, b: &Point) -> Option<SegmentFault> {
        self.rule.segment_fault(a, b)
    }

    /// Near radius for a tree of `n` nodes: `min(gamma (ln(n+1)/n)^(1/2), step)`
    /// with `gamma = ceil(4 / sqrt(pi)) = 3`, times [`Problem::length_scale`].
    pub fn near_radius(&self, n: usize) -> f64 {
        let n = n.max(1) as f64;
        let gamma = (4.0 / std::f64::consts::PI.sqrt()).ceil();
        (gamma * ((n + 1.0).ln() / n).sqrt()).min(self.config.step_size) * self.length_scale
    }

    /// How many nearest nodes an extension in a tree of `n` nodes connects
    /// to under [`config::Neighbours::KNearest`]: `ceil(k_rrt ln(n + 1))`
    /// with `k_rrt = e (1 + 1/d)`, `d = 2` (Karaman and Frazzoli's k-nearest
    /// RRT*; OMPL's `RRTstar` with its rewire factor at 1).
    pub fn near_count(&self, n: usize) -> usize {
        let k_rrt = std::f64::consts::E * 1.5;
        (k_rrt * (n as f64 + 1.0).ln()).ceil().max(1.0) as usize
    }

    /// The steering step: `step_size` times [`Problem::length_scale`].
    pub fn step(&self) -> f64 {
        self.config.step_size * self.length_scale
    }

    /// The square root of the free area (bounds minus obstacles, measured on
    /// a 100 x 100 grid of cell centres): RRT*'s near radius scales with the
    /// free space's measure, and a 4 x 1 workspace must not steer four times
    /// as far as a 2 x 2 one (the published code scales by the width). On the
    /// 200 benchmark instances x 3 seeds this against sqrt(bounds area):
    /// median 42 -> 42, mean 75.3 -> 74.6 iterations to the first plan.
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }
}

/// Whether the robot's label can change from `a` to `b` between two
/// consecutive waypoints. Regions are pairwise disjoint closed sets and a
/// segment may change the relevant label at most once, so two distinct
/// nonempty letters are never consecutive: the empty letter lies between.
pub fn letters_adjacent(a: Letter, b: Letter) -> bool {
    a == b || a == 0 || b == 0
}

/// For each state `q`, the letters `l` such that `(q, l)` lies on a cycle of
/// the product of the automaton with the workspace's letter adjacency: nodes
/// `(q, l)` with `l` an available letter, edges `(q, l) -> (q', l')` when
/// `q' ∈ succ(q, L = l)` and [`letters_adjacent`]`(l, l')`. Only feasible
/// accepting states get bits. A waypoint sequence of a lasso plan through
/// `(x_g, q_F)` is such a cycle, so this over-approximates the workspace's
/// cycles: dropping goals outside it loses no plan.
fn goal_letters(aut: &PlanningAutomaton) -> Vec<u64> {
    let n = aut.num_states();
    let available = aut.available_letters();
    let letters: Vec<Letter> = (0..64).filter(|&l| available >> l & 1 == 1).collect();
    let nl = letters.iter().max().map_or(1, |&l| l + 1);
    let mut out = vec![0u64; n];
    let mut seen = vec![false; n * nl];
    let mut stack: Vec<(StateId, Letter)> = Vec::new();
    for &q in aut.feasible_accepting() {
        for &l in &letters {
            seen.iter_mut().for_each(|s| *s = false);
            stack.clear();
            stack.push((q, l));
            let mut closes = false;
            'search: while let Some((p, a)) = stack.pop() {
                for &p2 in aut.successors(p, a) {
                    for &b in &letters {
                        if !letters_adjacent(a, b) {
                            continue;
                        }
                        if p2 == q && b == l {
                            closes = true;
                            break 'search;
                        }
                        let k = p2 * nl + b;
                        if !seen[k] {
                            seen[k] = true;
                            stack.push((p2, b));
                        }
                    }
                }
            }
            if closes {
                out[q] |= 1 << l;
            }
        }
    }
    out
}

/// The product of the automaton with the workspace's letter adjacency, as
/// predecessor lists: node `q * nl + l` for state `q` at letter `l`, edges
/// `(q, l) -> (q', l')` when `l`, `l'` are available, `q' ∈ succ(q, l)` and
/// [`letters_adjacent`]`(l, l')`. Built once per problem.
struct ProductGraph {
    nl: usize,
    pred: Vec<Vec<u32>>,
}

impl ProductGraph {
    fn new(aut: &PlanningAutomaton) -> ProductGraph {
        let nl = aut.buchi().props.len() + 1;
        let available = aut.available_letters();
        let letters: Vec<Letter> = (0..nl).filter(|&l| available >> l & 1 == 1).collect();
        let mut pred = vec![Vec::new(); aut.num_states() * nl];
        for q in 0..aut.num_states() {
            for &a in &letters {
                let from = (q * nl + a) as u32;
                for &q2 in aut.successors(q, a) {
                    for &b in &letters {
                        if letters_adjacent(a, b) {
                            pred[q2 * nl + b].push(from);
                        }
                    }
                }
            }
        }
        ProductGraph { nl, pred }
    }

    /// Breadth-first search backwards from `seeds` (node, distance), given in
    /// nondecreasing distance: each node's fewest steps to a seed plus its distance.
    fn distances_to(&self, seeds: &[(usize, u32)]) -> Vec<u32> {
        let mut dist = vec![UNREACHABLE; self.pred.len()];
        let mut queue = std::collections::VecDeque::new();
        for &(v, d) in seeds {
            if dist[v] == UNREACHABLE {
                dist[v] = d;
                queue.push_back(v);
            }
        }
        while let Some(v) = queue.pop_front() {
            let d = dist[v] + 1;
            for &p in &self.pred[v] {
                let p = p as usize;
                if dist[p] == UNREACHABLE {
                    dist[p] = d;
                    queue.push_back(p);
                }
            }
        }
        dist
    }
}

/// The length scale of `ws` ([`Problem::length_scale`]), its free points
/// counted through `rule` (the same answers as [`Workspace::is_free`]).
fn free_length_scale(ws: &Workspace, rule: &Geometry) -> f64 {
    let (w, h) = (ws.width(), ws.height());
    let mut free = 0usize;
    for i in 0..AREA_GRID {
        for j in 0..AREA_GRID {
            let p = Point::new(
                ws.min.x + (i as f64 + 0.5) / AREA_GRID as f64 * w,
                ws.min.y + (j as f64 + 0.5) / AREA_GRID as f64 * h,
            );
            free += usize::from(rule.is_free(&p));
        }
    }
    (w * h * free.max(1) as f64 / (AREA_GRID * AREA_GRID) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::buchi::{Cube, Edge, Guard};

    #[test]
    fn goal_letters_need_the_empty_letter_between_labels() {
        let g = |pos: u64, neg: u64| Guard {
            cubes: vec![Cube { pos, neg }],
        };
        let buchi = |stutter: bool| {
            let mut from2 = vec![Edge {
                to: 1,
                guard: g(2, 1),
            }];
            let mut from1 = vec![Edge {
                to: 2,
                guard: g(1, 2),
            }];
            if stutter {
                from1.push(Edge {
                    to: 1,
                    guard: g(0, 3),
                });
                from2.push(Edge {
                    to: 2,
                    guard: g(0, 3),
                });
            }
            Buchi {
                props: vec!["a".into(), "b".into()],
                names: vec!["init".into(), "accept".into(), "mid".into()],
                initial: 0,
                accepting: vec![false, true, false],
                edges: vec![
                    vec![Edge {
                        to: 1,
                        guard: g(1, 2),
                    }],
                    from1,
                    from2,
                ],
            }
        };
        let aut = PlanningAutomaton::new(buchi(false), 0b111).expect("automaton");
        assert_eq!(aut.feasible_accepting(), &[1]);
        assert!(aut.can_cycle(1, 1), "the automaton alone closes the cycle");
        assert_eq!(goal_letters(&aut)[1], 0, "the workspace cannot");
        let aut = PlanningAutomaton::new(buchi(true), 0b111).expect("automaton");
        // At a (a, -, b, -, a) or outside every region (stay there): never at b.
        assert_eq!(goal_letters(&aut)[1], 0b011);
    }
}
