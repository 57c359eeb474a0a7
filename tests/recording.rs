//! Tests of the Rerun recorder, reading every recording back through Rerun's own
//! decoder and store (`re_log_encoding`, `re_entity_db`, `re_chunk_store`)
//! rather than trusting the writer.
//!
//! The automata are written out by hand here (the case study's formula and a
//! two-region patrol), so these tests do not depend on the LTL translator.
//!
//! Benchmarks (bytes per iteration, recording overhead) are ignored tests:
//! `cargo test --test recording -- --ignored --nocapture bench`.

#![cfg(feature = "rerun")]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;

use nngtl::buchi::{Buchi, Cube, Edge, Guard};
use nngtl::planner::observer::{
    CONTINUE, Extension, Flow, GuidanceReady, IterationDone, NodeAdded, Observer, Rewired, Sampled,
    TreeFinished, TreeStarted,
};
use nngtl::planner::{Budget, NoopObserver, Outcome, Planner};
use nngtl::problem::Problem;
use nngtl::problem::Scenario;
use nngtl::recording::paths::{self, Entities, Stat};
use nngtl::recording::reader::{RecordedNode, RecordingReader};
use nngtl::recording::{
    LiveViewer, Recording, RecordingHeader, RunOutcome, RunSpec, SceneRef, TIMELINE, TreeLayout,
    partial_path, read_metadata,
};
use nngtl::sampling::{
    BiasedSampler, Guidance, Heatmap, Sampler, Strategy, UniformDecision, UniformSampler,
};
use nngtl::tree::Phase;
use nngtl::tree::{Node, Tree};
use nngtl::workspace::Point;

use rerun::external::re_chunk_store::external::arrow::array::Array as _;
use rerun::external::re_chunk_store::external::re_chunk::Chunk;
use rerun::external::re_entity_db::EntityDb;
use rerun::external::re_log_encoding::DecoderApp;

// ---------------------------------------------------------------- fixtures

const CASE_STUDY: &str = include_str!("../scenarios/case_study.toml");

/// A guard from literals: `(prop index, positive)`.
fn cube(lits: &[(usize, bool)]) -> Cube {
    let mut c = Cube::TRUE;
    for &(p, pos) in lits {
        if pos {
            c.pos |= 1 << p;
        } else {
            c.neg |= 1 << p;
        }
    }
    c
}

fn edge(to: usize, cubes: &[&[(usize, bool)]]) -> Edge {
    Edge {
        to,
        guard: Guard {
            cubes: cubes.iter().map(|c| cube(c)).collect(),
        },
    }
}

/// `[]<> l1 && (!l1 U l2) && <> l3`, by hand (props l1, l2, l3 = 0, 1, 2).
fn case_study_buchi() -> Buchi {
    let (l1, l2, l3) = (0, 1, 2);
    Buchi {
        props: vec!["l1".into(), "l2".into(), "l3".into()],
        names: vec![
            "T0_init".into(),
            "T1_l2".into(),
            "T2_l3".into(),
            "T3_both".into(),
            "accept_S4".into(),
        ],
        initial: 0,
        accepting: vec![false, false, false, false, true],
        edges: vec![
            vec![
                edge(0, &[&[(l1, false), (l2, false), (l3, false)]]),
                edge(1, &[&[(l2, true), (l3, false)]]),
                edge(2, &[&[(l1, false), (l2, false), (l3, true)]]),
                edge(3, &[&[(l2, true), (l3, true)]]),
            ],
            vec![edge(1, &[&[(l3, false)]]), edge(3, &[&[(l3, true)]])],
            vec![
                edge(2, &[&[(l1, false), (l2, false)]]),
                edge(3, &[&[(l2, true)]]),
            ],
            vec![edge(3, &[&[(l1, false)]]), edge(4, &[&[(l1, true)]])],
            vec![edge(3, &[&[(l1, false)]]), edge(4, &[&[(l1, true)]])],
        ],
    }
}

/// `[]<> l1 && []<> l2` by hand: the suffix must leave the goal and come back.
fn patrol_buchi() -> Buchi {
    let (l1, l2) = (0, 1);
    Buchi {
        props: vec!["l1".into(), "l2".into(), "l3".into()],
        names: vec!["T0_init".into(), "T1_seen_l1".into(), "accept_S2".into()],
        initial: 0,
        accepting: vec![false, false, true],
        edges: vec![
            vec![edge(0, &[&[(l1, false)]]), edge(1, &[&[(l1, true)]])],
            vec![edge(1, &[&[(l2, false)]]), edge(2, &[&[(l2, true)]])],
            vec![edge(0, &[&[(l1, false)]]), edge(1, &[&[(l1, true)]])],
        ],
    }
}

fn scenario() -> Scenario {
    Scenario::from_toml_str(CASE_STUDY, "scenarios/case_study.toml").expect("case study parses")
}

fn problem(buchi: Buchi) -> Problem {
    let sc = scenario();
    Problem::new(sc.name, sc.formula, sc.workspace, buchi, sc.planner).expect("problem")
}

/// A file in this binary's scratch folder, removed (with its `.partial`)
/// when dropped, so that test runs do not pile recordings up.
fn tmp(name: &str) -> common::ScratchFile {
    common::ScratchFile::new("recording-tests", name)
}

fn strategy_named(name: &str) -> Strategy {
    Strategy::parse(name).expect("a strategy")
}

fn header(strategies: &[&str]) -> RecordingHeader {
    let mut h = RecordingHeader::new(
        "case-study",
        CASE_STUDY,
        strategies.iter().map(|s| strategy_named(s)),
    );
    h.scenario_path = Some("scenarios/case_study.toml".into());
    h
}

fn spec(strategy: &str, seed: u64, budget: Budget) -> RunSpec {
    RunSpec {
        settings: None,
        strategy: strategy_named(strategy).to_string(),
        seed,
        budget,
        command_line: Some(format!(
            "nngtl plan scenarios/case_study.toml --strategy {strategy} --seed {seed}"
        )),
    }
}

fn sampler(strategy: &str, p: &Problem) -> Box<dyn Sampler> {
    match strategy {
        "uniform" => Box::new(UniformSampler),
        _ => Box::new(BiasedSampler::new(p)),
    }
}

// ---------------------------------------------------------------- the probe

/// An independent copy of the planner's trees, rebuilt from the events with the
/// planner's own [`Tree`], with snapshots at chosen iterations.
struct Probe {
    trees: Vec<(Phase, Tree)>,
    /// `(phase, iteration) -> nodes` after that iteration.
    snapshots: BTreeMap<(String, u64), Vec<Node>>,
    every: u64,
    min: Point,
    max: Point,
    iterations: u64,
}

impl Probe {
    fn new(p: &Problem, every: u64) -> Probe {
        Probe {
            trees: Vec::new(),
            snapshots: BTreeMap::new(),
            every,
            min: p.workspace.min,
            max: p.workspace.max,
            iterations: 0,
        }
    }

    fn snap(&mut self, iteration: u64) {
        if let Some((phase, tree)) = self.trees.last() {
            self.snapshots
                .insert((phase.to_string(), iteration), tree.nodes().to_vec());
        }
    }
}

impl Observer for Probe {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        let mut tree = Tree::new(ev.root.clone(), self.min, self.max);
        // A resumed tree comes with every node it has (parents before children
        // need not hold after rewiring: add all, then set the parents).
        if ev.resumed {
            for n in &ev.tree.nodes()[1..] {
                tree.add(Node {
                    parent: Some(0),
                    ..n.clone()
                });
            }
            for (id, n) in ev.tree.nodes().iter().enumerate().skip(1) {
                if let Some(p) = n.parent {
                    tree.rewire(id, p, n.cost);
                }
            }
        }
        self.trees.push((ev.phase, tree));
        self.snap(ev.iteration);
        CONTINUE
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        let (_, tree) = self.trees.last_mut().expect("a tree");
        let id = tree.add(ev.node.clone());
        assert_eq!(id, ev.id, "node ids are sequential");
        CONTINUE
    }
    fn rewired(&mut self, ev: &Rewired) -> Flow {
        let (_, tree) = self.trees.last_mut().expect("a tree");
        tree.rewire(ev.node, ev.new_parent, ev.new_cost);
        CONTINUE
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        self.iterations += 1;
        if ev.iteration.is_multiple_of(self.every) {
            self.snap(ev.iteration);
        }
        CONTINUE
    }
    fn tree_finished(&mut self, ev: &TreeFinished) -> Flow {
        self.snap(ev.iteration);
        CONTINUE
    }
}

/// Recorded nodes equal the planner's: same ids, positions (as `f32`), states,
/// letters, parents, costs (bit for bit), and edges drawn from the parents.
fn assert_same_tree(recorded: &[RecordedNode], planner: &[Node], what: &str) {
    assert_tree(recorded, planner, true, what)
}

/// As [`assert_same_tree`]; with `exact_costs` false, a recorded cost may lag
/// behind a rewiring above it: it is then at least the planner's (rewiring only
/// lowers costs).
fn assert_tree(recorded: &[RecordedNode], planner: &[Node], exact_costs: bool, what: &str) {
    assert_eq!(recorded.len(), planner.len(), "{what}: tree size");
    // One region label per letter, "none" for the free space.
    let mut labels: BTreeMap<usize, &str> = BTreeMap::new();
    for (r, n) in recorded.iter().zip(planner) {
        let id = r.id as usize;
        let p = [n.point.x as f32, n.point.y as f32];
        assert_eq!(r.point, p, "{what}: node #{id} position");
        assert_eq!(r.state as usize, n.state, "{what}: node #{id} state");
        assert_eq!(
            r.label == "none",
            n.letter == 0,
            "{what}: node #{id} label {}",
            r.label
        );
        let l = labels.entry(n.letter).or_insert(&r.label);
        assert_eq!(
            *l, r.label,
            "{what}: node #{id}: letter {} labels",
            n.letter
        );
        assert_eq!(
            r.parent.map(|x| x as usize),
            n.parent,
            "{what}: node #{id} parent"
        );
        if exact_costs {
            assert_eq!(
                r.cost.to_bits(),
                n.cost.to_bits(),
                "{what}: node #{id} cost {} vs {}",
                r.cost,
                n.cost
            );
        } else {
            assert!(
                r.cost >= n.cost,
                "{what}: node #{id} cost {} < {}",
                r.cost,
                n.cost
            );
        }
        assert_eq!(r.edge[1], p, "{what}: node #{id} edge end");
        if let Some(par) = n.parent {
            let pp = &planner[par].point;
            assert_eq!(
                r.edge[0],
                [pp.x as f32, pp.y as f32],
                "{what}: node #{id} edge start"
            );
        }
    }
}

/// Runs a planner with a recorder and a probe (a snapshot every `every`
/// iterations), writing `path`.
fn record_run(
    path: &Path,
    buchi: Buchi,
    strategy: &str,
    seed: u64,
    budget: Budget,
    layout: TreeLayout,
    every: u64,
) -> (Result<Outcome, nngtl::planner::PlanError>, Probe) {
    record_run_every(path, buchi, strategy, seed, budget, layout, every, 1)
}

/// [`record_run`], the recorder recording every `record_every`-th iteration
/// of a refinement.
#[allow(clippy::too_many_arguments)]
fn record_run_every(
    path: &Path,
    buchi: Buchi,
    strategy: &str,
    seed: u64,
    budget: Budget,
    layout: TreeLayout,
    every: u64,
    record_every: u64,
) -> (Result<Outcome, nngtl::planner::PlanError>, Probe) {
    let p = problem(buchi);
    let rec = Recording::save(path, header(&[strategy])).expect("recording");
    let recorder = rec
        .recorder_with_layout(spec(strategy, seed, budget), layout)
        .recording_every(record_every);
    let mut planner = Planner::new(
        &p,
        sampler(strategy, &p),
        (recorder, Probe::new(&p, every)),
        seed,
        budget,
    );
    let outcome = planner.run();
    let (recorder, probe) = planner.into_observer();
    drop(recorder);
    let done = rec.finish().expect("finish");
    assert_eq!(done.path.as_deref(), Some(path));
    assert_eq!(done.live_error, None);
    assert!(!partial_path(path).exists(), "the partial file was renamed");
    (outcome, probe)
}

fn first_feasible() -> Budget {
    Budget {
        max_iterations: 4000,
        refine: 0,
        max_suffix_trees: 8,
    }
}

// ---------------------------------------------------------------- tests

#[test]
fn recording_reads_back_with_entities_archetypes_timeline_and_tree() {
    let path = tmp("biased.rrd");
    let budget = Budget {
        max_iterations: 600,
        refine: 150,
        max_suffix_trees: 1,
    };
    let (outcome, probe) = record_run(
        &path,
        patrol_buchi(),
        "biased",
        7,
        budget,
        TreeLayout::default(),
        25,
    );
    let outcome = outcome.expect("a plan");
    let r = RecordingReader::open(&path).expect("decodes");
    assert!(!r.truncated);
    assert!(r.blueprints >= 1, "the blueprint is in the file");
    assert_eq!(
        r.timelines(),
        vec![TIMELINE.to_string()],
        "only the iteration timeline"
    );
    assert_eq!(r.last_iteration(), Some(probe.iterations as i64));

    let entities = r.entity_paths();
    let b = Entities::of("biased");
    let expected = [
        paths::WORLD,
        paths::WORKSPACE_BOUNDS,
        paths::WORKSPACE_OBSTACLES,
        paths::WORKSPACE_REGIONS,
        paths::WORKSPACE_START,
        paths::TASK_FORMULA,
        paths::TASK_SCENARIO,
        paths::TASK_DESCRIPTION,
        paths::META_RECORDING,
        &b.run,
        &b.result,
        &b.automaton,
        &b.log,
        &b.phase,
        &b.stat(Stat::TreeSize),
        &b.stat(Stat::BestCost),
        &b.stat(Stat::IterationMs),
        &b.stat(Stat::PlanCost),
        &b.points,
        &b.lines,
        &b.plan_best,
        &b.plan_final,
        &b.goal_bucket(0),
        &b.tree_cell(0),
        &b.finished_tree_of(0),
        &b.finished_tree_of(1),
        &b.finished_goals,
        &b.why,
    ];
    // The paths as the entity table of the module documentation spells them.
    assert_eq!(b.tree_cell(0), "biased/world/tree/0");
    assert_eq!(b.stat(Stat::PlanCost), "biased/stats/plan_cost");
    for e in expected {
        assert!(
            entities.iter().any(|x| x == e),
            "missing entity {e}; have {entities:?}"
        );
    }
    let arch = |e: &str| r.archetypes(e);
    assert!(arch(paths::WORKSPACE_OBSTACLES).contains("LineStrips3D"));
    assert!(arch(paths::WORKSPACE_START).contains("Points3D"));
    assert!(arch(paths::TASK_DESCRIPTION).contains("TextDocument"));
    assert!(arch(&b.automaton).contains("GraphNodes"));
    assert!(arch(&b.automaton).contains("GraphEdges"));
    assert!(arch(&b.log).contains("TextLog"));
    assert!(arch(&b.phase).contains("StateChange"));
    assert!(arch(&b.stat(Stat::TreeSize)).contains("Scalars"));
    assert!(arch(&b.stat(Stat::TreeSize)).contains("SeriesLines"));
    let first_finished = b.finished_tree_of(0);
    for bucket in [b.tree_cell(0).as_str(), first_finished.as_str()] {
        // Edges only (a node is where its edge ends): one visualizer per
        // entity (a cell that split is cleared, which draws nothing).
        let mut drawn = arch(bucket);
        drawn.remove("Clear");
        assert_eq!(
            drawn,
            BTreeSet::from(["LineStrips3D".to_string()]),
            "{bucket}"
        );
        // The node's data in one struct column beside the strips and the
        // class ids: the viewer's hover card shows an instance's data only
        // for at most 3 per-instance components.
        let components = r.components(bucket);
        for c in ["LineStrips3D:strips", "LineStrips3D:class_ids", "node"] {
            assert!(
                components.contains(c),
                "tree nodes carry {c}: {components:?}"
            );
        }
        let per_node = r.per_instance_components(bucket);
        assert!(per_node.len() <= 3, "{bucket}: {per_node:?}");
    }
    // The description links to entities, as Rerun's examples do.
    let doc = r
        .latest_string(paths::TASK_DESCRIPTION, "TextDocument:text", None)
        .expect("description");
    assert!(doc.contains(&format!("recording://{}", b.tree)), "{doc}");
    let scen = r
        .latest_string(paths::TASK_SCENARIO, "TextDocument:text", None)
        .unwrap();
    assert!(scen.contains("[[workspace.regions]]"));

    // The automaton graph: every state and one label node per usable edge.
    let p = problem(patrol_buchi());
    let usable: usize = (0..p.automaton.num_states())
        .map(|q| p.automaton.edges_from(q).count())
        .sum();
    assert_eq!(
        r.latest_len(&b.automaton, "GraphNodes:node_ids", None),
        p.automaton.num_states() + usable
    );
    assert_eq!(
        r.latest_len(&b.automaton, "GraphEdges:edges", None),
        2 * usable
    );

    // Both trees, rebuilt from the recording at their last iteration, equal the planner's.
    let phases = r.phases("biased");
    assert!(
        phases.contains(&paths::phase_name(Phase::Prefix))
            && phases.contains(&paths::phase_name(Phase::Suffix(0))),
        "{phases:?}"
    );
    // The growing tree's phase, the `<S>/phase` state and the log spell a tree alike.
    let states: BTreeSet<String> = content(&path)
        .into_iter()
        .filter(|row| row.0.trim_start_matches('/') == b.phase)
        .map(|row| row.3)
        .collect();
    assert!(states.iter().any(|v| v == "Utf8[suffix_0]"), "{states:?}");
    assert!(!states.iter().any(|v| v.contains("suffix 0")), "{states:?}");
    for (phase, tree) in &probe.trees {
        let last = probe
            .snapshots
            .keys()
            .filter(|(ph, _)| *ph == phase.to_string())
            .map(|k| k.1)
            .max()
            .unwrap();
        let rec = r
            .tree_at("biased", &phase.to_string(), last as i64)
            .expect("tree");
        assert_same_tree(&rec, tree.nodes(), &format!("{phase} at {last}"));
        // And again at the very end of the recording.
        let end = r
            .tree_at("biased", &phase.to_string(), i64::MAX)
            .expect("tree");
        assert_same_tree(&end, tree.nodes(), &format!("{phase} at the end"));
    }
    // Two levels of "why" per iteration: a short headline in the log, and
    // a Markdown document with every step.
    let lines = r.log_lines("biased");
    assert!(
        lines
            .iter()
            .any(|(_, l)| l.starts_with("suffix_0 tree started at")),
        "the log names a tree as its entities do"
    );
    let headlines: Vec<&(i64, String)> = lines.iter().filter(|(_, l)| l.starts_with('[')).collect();
    assert_eq!(headlines.len() as u64, probe.iterations);
    let docs = r.documents("biased");
    assert_eq!(
        docs.len() as u64,
        probe.iterations,
        "one document per iteration"
    );
    let mut nothing_added = 0;
    for ((t, headline), (td, doc)) in headlines.iter().zip(&docs) {
        assert_eq!(t, td, "headline and document of the same iteration");
        assert!(headline.len() < 160, "a short headline at {t}: {headline}");
        let text = headline.split_once("] ").expect("[phase #k] headline").1;
        assert!(
            doc.contains(text),
            "the document repeats its headline at {t}"
        );
        assert!(
            doc.contains("- **S-1 · the goal.**") || doc.contains("uniform"),
            "{doc}"
        );
        assert_eq!(
            doc.matches("- **Extend.**").count(),
            1,
            "one outcome at {t}: {doc}"
        );
        assert!(
            doc.lines().all(|l| l.len() < 400),
            "bullets, not one long line: {doc}"
        );
        if doc.contains("**Extend.** Nothing added") {
            // Every iteration that adds nothing says which check failed.
            nothing_added += 1;
            assert!(headline.contains("; nothing added: "), "{headline}");
            assert!(
                ["obstacle", "label", "workspace", "tree node", "automaton"]
                    .iter()
                    .any(|w| doc.contains(w)),
                "{doc}"
            );
        } else {
            assert!(headline.contains("; added "), "{headline}");
        }
    }
    if std::env::var_os("NNGTL_PRINT_DOCS").is_some() {
        for (t, d) in docs.iter().take(12) {
            eprintln!("--- {t}\n{d}");
        }
    }
    assert!(
        nothing_added > 0,
        "some iterations add nothing (the patrol's wall)"
    );
    assert!(
        lines.iter().any(|(_, l)| l.starts_with("[suffix_0")),
        "the phase is visible"
    );
    // The final plan is in the recording.
    assert_eq!(
        r.latest_len(&b.plan_final, "LineStrips3D:strips", Some(i64::MAX)),
        2
    );
    let md = read_metadata(&path).expect("metadata");
    assert!(md.complete);
    assert!(
        md.run(Strategy::BIASED)
            .unwrap()
            .final_plan()
            .unwrap()
            .same_as(&outcome.plan)
    );
}

#[test]
fn scrubbing_shows_the_tree_as_it_was_small_buckets_and_per_node() {
    // Small buckets and sub-buckets: many buckets close, tails get cleared.
    for layout in [
        TreeLayout {
            cell_size: 8,
            exact_costs: true,
        },
        TreeLayout {
            cell_size: 1,
            exact_costs: true,
        },
        TreeLayout::default(),
        TreeLayout {
            cell_size: 8,
            exact_costs: false,
        },
    ] {
        let path = tmp(&format!(
            "scrub-{}-{}.rrd",
            layout.cell_size, layout.exact_costs
        ));
        let budget = Budget {
            max_iterations: 300,
            refine: 300,
            max_suffix_trees: 1,
        };
        let (_, probe) = record_run(&path, patrol_buchi(), "uniform", 3, budget, layout, 7);
        let r = RecordingReader::open(&path).expect("decodes");
        let mut checked = 0;
        let mut lagging = 0;
        for ((phase, it), nodes) in &probe.snapshots {
            let rec = r.tree_at("uniform", phase, *it as i64).expect("tree");
            let last = probe
                .snapshots
                .keys()
                .filter(|k| k.0 == *phase)
                .map(|k| k.1)
                .max();
            // Costs are exact with exact costs, and for every layout at the end of a tree.
            let exact = layout.exact_costs || last == Some(*it);
            assert_tree(&rec, nodes, exact, &format!("{layout:?} {phase} at {it}"));
            lagging += rec
                .iter()
                .zip(nodes)
                .filter(|(r, n)| r.cost != n.cost)
                .count();
            checked += 1;
        }
        assert!(checked > 40, "{checked} snapshots");
        if layout.exact_costs {
            assert_eq!(lagging, 0);
        } else {
            assert!(
                lagging > 0,
                "the run exercises costs lagging behind a rewiring"
            );
        }
    }
}

#[test]
fn recording_every_kth_iteration_keeps_the_tree_whole_where_recorded() {
    let path = tmp("every.rrd");
    let budget = Budget {
        max_iterations: 600,
        refine: 400,
        max_suffix_trees: 1,
    };
    let k = 25;
    let (_, probe) = record_run_every(
        &path,
        patrol_buchi(),
        "biased",
        7,
        budget,
        TreeLayout::default(),
        1,
        k,
    );
    let r = RecordingReader::open(&path).expect("decodes");
    let lines = r.log_lines("biased");
    let recorded: Vec<i64> = lines
        .iter()
        .filter(|(_, l)| l.starts_with('['))
        .map(|(t, _)| *t)
        .collect();
    let first_goals: Vec<i64> = lines
        .iter()
        .filter(|(_, l)| l.starts_with("first goal"))
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(first_goals.len(), 2, "prefix and suffix: {first_goals:?}");
    // Up to its first goal every iteration of the prefix tree is recorded
    // (iterations 1 to the goal's), then one in `k` of the refinement and
    // every iteration that found a goal or a cheaper one.
    let prefix_goal = first_goals[0];
    assert!(
        (1..=prefix_goal).all(|t| recorded.contains(&t)),
        "before the first goal"
    );
    for t in &first_goals {
        assert!(recorded.contains(t), "the first goal's iteration {t}");
    }
    let n = probe.iterations as usize;
    assert!(
        recorded.len() < n / 2 && recorded.len() > (n - 2 * prefix_goal as usize) / k as usize,
        "{} of {n} iterations recorded",
        recorded.len()
    );
    let docs = r.documents("biased");
    assert_eq!(
        docs.len(),
        recorded.len(),
        "a document per iteration recorded"
    );
    // At every iteration recorded, the tree is the planner's, whole.
    let mut checked = 0;
    for ((phase, it), nodes) in &probe.snapshots {
        if !recorded.contains(&(*it as i64)) {
            continue;
        }
        let rec = r.tree_at("biased", phase, *it as i64).expect("tree");
        assert_tree(&rec, nodes, false, &format!("{phase} at {it}"));
        checked += 1;
    }
    assert!(checked > 20, "{checked} recorded iterations checked");
    // The finished trees hold every tree whole.
    for (phase, tree) in &probe.trees {
        let end = r
            .tree_at("biased", &paths::phase_name(*phase), i64::MAX)
            .expect("tree");
        assert_same_tree(&end, tree.nodes(), &format!("{phase} at the end"));
    }
}

#[test]
fn a_plan_recording_embeds_what_reproduce_needs() {
    let path = tmp("meta.rrd");
    let budget = first_feasible();
    let (outcome, _) = record_run(
        &path,
        case_study_buchi(),
        "biased",
        11,
        budget,
        TreeLayout::default(),
        1000,
    );
    let outcome = outcome.expect("plan");
    let md = read_metadata(&path).expect("metadata");
    assert_eq!(md.scenario_source, CASE_STUDY);
    assert_eq!(md.scenario_name, "case-study");
    assert_eq!(
        md.scenario_path.as_deref(),
        Some("scenarios/case_study.toml")
    );
    assert_eq!(md.strategies, vec!["biased".to_string()]);
    assert_eq!(md.nngtl_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(md.rerun_version, "0.36.3");
    assert!(md.model_hashes.is_empty());
    assert_eq!(md.kernels, None, "no networks, no kernels");
    assert_eq!(md.automaton_source, None);
    let run = md.run(Strategy::BIASED).expect("run");
    assert_eq!(run.seed, 11);
    assert_eq!(run.budget, budget);
    assert_eq!(run.config, scenario().planner, "parameters exactly");
    assert!(run.command_line.as_deref().unwrap().contains("--seed 11"));
    let recorded = run.final_plan().expect("final plan");
    assert!(recorded.same_as(&outcome.plan), "bit-for-bit plan");
    assert_eq!(recorded.to_plan(), outcome.plan);
    assert_eq!(run.final_iteration, Some(outcome.stats.total_iterations));

    // Reproduce from the recording alone: same plan.
    let sc = Scenario::from_toml_str(&md.scenario_source, "recording").unwrap();
    let p2 = Problem::new(
        sc.name,
        sc.formula,
        sc.workspace,
        case_study_buchi(),
        run.config.clone(),
    )
    .unwrap();
    let again = Planner::new(
        &p2,
        sampler(&run.strategy, &p2),
        NoopObserver,
        run.seed,
        run.budget,
    )
    .run()
    .expect("plan again");
    assert!(recorded.same_as(&again.plan));
}

#[test]
fn same_seed_same_logical_content() {
    let digest = |name: &str| {
        let path = tmp(name);
        let budget = Budget {
            max_iterations: 400,
            refine: 100,
            max_suffix_trees: 2,
        };
        let _ = record_run(
            &path,
            patrol_buchi(),
            "biased",
            5,
            budget,
            TreeLayout::default(),
            1000,
        );
        content(&path)
    };
    let a = digest("same-a.rrd");
    let b = digest("same-b.rrd");
    assert!(a.len() > 1000, "{} rows", a.len());
    if a != b {
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        panic!(
            "recordings differ (rows {} vs {}), first at {first:?}",
            a.len(),
            b.len()
        );
    }
}

/// The first store of `kind` in an `.rrd` file, decoded with the rerun crates.
fn store_of(path: &Path, kind: rerun::StoreKind) -> Option<EntityDb> {
    let file = std::fs::File::open(path).unwrap();
    let mut db: Option<EntityDb> = None;
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.unwrap();
        if msg.store_id().kind() != kind {
            continue;
        }
        db.get_or_insert_with(|| EntityDb::new(msg.store_id().clone()))
            .add_log_msg(&msg)
            .unwrap();
    }
    db
}

/// Every row of the recording store, decoded with the rerun crates directly:
/// `(entity, iteration or static, component, value)`, sorted; wall-clock data
/// (`*/stats/iteration_ms`) and the recording properties (`__properties`) aside.
/// The values of one row of a component, as text: what they mean, not how
/// they are stored (a dictionary-coded column prints its values).
fn values(v: &dyn rerun::external::arrow::array::Array) -> String {
    use rerun::external::arrow::util::display::{ArrayFormatter, FormatOptions};
    let options = FormatOptions::default().with_null("null");
    match ArrayFormatter::try_new(v, &options) {
        Ok(f) => {
            let items: Vec<String> = (0..v.len()).map(|i| f.value(i).to_string()).collect();
            format!("{}[{}]", v.data_type(), items.join(", "))
        }
        Err(e) => format!("{e}: {v:?}"),
    }
}

fn content(path: &Path) -> Vec<(String, Option<i64>, String, String)> {
    let db = store_of(path, rerun::StoreKind::Recording).expect("a recording store");
    let engine = db.storage_engine();
    let mut rows = Vec::new();
    let timeline = rerun::TimelineName::from(TIMELINE);
    for chunk in engine.store().iter_physical_chunks() {
        let chunk: &Chunk = chunk.as_ref();
        let entity = chunk.entity_path().to_string();
        if entity.contains("__properties")
            || entity.ends_with("stats/iteration_ms")
            || entity.ends_with("/checkpoint")
        {
            continue;
        }
        for (component, column) in chunk.components().iter() {
            let list = &column.list_array;
            let times: Vec<Option<i64>> = if chunk.is_static() {
                vec![None; list.len()]
            } else {
                let t = chunk.timelines().get(&timeline).expect("iteration column");
                t.times_raw().iter().map(|&x| Some(x)).collect()
            };
            for (row, t) in times.iter().enumerate() {
                if list.is_null(row) {
                    continue;
                }
                rows.push((
                    entity.clone(),
                    *t,
                    component.to_string(),
                    values(&list.value(row)),
                ));
            }
        }
    }
    rows.sort();
    rows
}

#[test]
fn compare_puts_strategies_side_by_side_in_one_recording() {
    let path = tmp("compare.rrd");
    let p = problem(case_study_buchi());
    let strategies = ["uniform", "biased"];
    let rec = Recording::save(&path, header(&strategies)).unwrap();
    let mut plans = Vec::new();
    for s in strategies {
        let recorder = rec.recorder(spec(s, 1, first_feasible()));
        let mut planner = Planner::new(&p, sampler(s, &p), recorder, 1, first_feasible());
        plans.push(planner.run().expect("plan").plan);
    }
    rec.finish().unwrap();
    let r = RecordingReader::open(&path).unwrap();
    assert!(r.blueprints >= 1);
    assert_eq!(r.timelines(), vec![TIMELINE.to_string()]);
    let entities = r.entity_paths();
    for s in strategies {
        assert!(
            entities
                .iter()
                .any(|e| Entities::of(s).is_tree_node_entity(e)),
            "{s} tree"
        );
        assert!(
            entities
                .iter()
                .any(|e| e == &Entities::of(s).stat(Stat::TreeSize)),
            "{s} series"
        );
        assert!(
            entities.iter().any(|e| e == &Entities::of(s).automaton),
            "{s} automaton"
        );
    }
    // Static scene logged once, shared.
    assert!(entities.iter().any(|e| e == "world/workspace/obstacles"));
    let md = read_metadata(&path).unwrap();
    assert_eq!(md.runs.len(), 2);
    for (run, plan) in md.runs.iter().zip(&plans) {
        assert!(run.final_plan().unwrap().same_as(plan), "{}", run.strategy);
    }
}

/// The case study's scenario and automaton, for recordings of hand-made events.
fn synthetic_parts() -> (Scenario, nngtl::buchi::PlanningAutomaton) {
    let aut = nngtl::buchi::PlanningAutomaton::new(case_study_buchi(), 0b1111).unwrap();
    (scenario(), aut)
}

/// The scene of [`synthetic_parts`], without a problem.
fn synthetic_scene<'a>(sc: &'a Scenario, aut: &'a nngtl::buchi::PlanningAutomaton) -> SceneRef<'a> {
    SceneRef {
        name: &sc.name,
        formula: &sc.formula,
        workspace: &sc.workspace,
        automaton: aut,
        config: &sc.planner,
        length_scale: 1.0,
    }
}

#[test]
fn synthetic_events_without_a_problem() {
    // The recorder against hand-made events: a rewire that lowers a subtree
    // spanning closed buckets and the open tail.
    let (sc, aut) = synthetic_parts();
    let scene = synthetic_scene(&sc, &aut);
    let path = tmp("synthetic.rrd");
    let rec = Recording::save(&path, header(&["uniform"])).unwrap();
    rec.log_scene(&scene);
    let layout = TreeLayout {
        cell_size: 4,
        exact_costs: true,
    };
    let budget = first_feasible();
    let mut recorder = rec.recorder_with_layout(spec("uniform", 0, budget), layout);
    recorder.begin(&scene);
    let n = |x: f64, parent: Option<usize>, cost: f64| Node {
        point: Point::new(x, 0.5),
        state: 0,
        letter: 0,
        parent,
        cost,
    };
    let root = n(0.0, None, 0.0);
    let mut tree = Tree::new(root.clone(), sc.workspace.min, sc.workspace.max);
    let mut expected = BTreeMap::new();
    let _ = recorder.tree_started(&TreeStarted {
        phase: Phase::Prefix,
        iteration: 0,
        root: &root,
        cycle_state: None,
        tree: &tree,
        resumed: false,
        goal_distance: Some(4),
    });
    expected.insert(0, tree.nodes().to_vec());
    // A chain 0 <- 1 <- 2 <- ... <- 9, one node per iteration.
    for it in 1..=9u64 {
        let id = it as usize;
        let node = n(id as f64 * 0.05, Some(id - 1), id as f64);
        let x_rand = node.point;
        let _ = recorder.sampled(&Sampled {
            phase: Phase::Prefix,
            iteration: it,
            tree_iteration: it,
            x_rand,
            decision: &UniformDecision,
            nearest: id - 1,
            tree: &tree,
            x_new: Some(node.point),
        });
        tree.add(node.clone());
        let _ = recorder.node_added(&NodeAdded {
            phase: Phase::Prefix,
            iteration: it,
            id,
            node: tree.node(id),
            parent_point: tree.node(id - 1).point,
        });
        if it == 9 {
            // Node 2 moves under the root: nodes 3..9 (buckets 0, 1 and the tail) get cheaper.
            let old = tree.node(2).cost;
            tree.rewire(2, 0, 0.5);
            let _ = recorder.rewired(&Rewired {
                phase: Phase::Prefix,
                iteration: it,
                node: 2,
                old_parent: 1,
                new_parent: 0,
                new_cost: 0.5,
                old_cost: old,
                points: [tree.node(2).point, tree.node(1).point, tree.node(0).point],
            });
        }
        let _ = recorder.iteration_done(&IterationDone {
            phase: Phase::Prefix,
            tree: &tree,
            iteration: it,
            outcome: Extension::Added {
                nodes: 1,
                rewired: 0,
            },
            goal_distance: Some(3),
            tree_size: tree.len(),
            best_cost: None,
            seconds: 0.0,
        });
        expected.insert(it, tree.nodes().to_vec());
    }
    recorder.guidance(&GuidanceReady {
        phase: Phase::Prefix,
        iteration: 9,
        guidance: &Guidance {
            source: "a test",
            heatmap: Some(Heatmap {
                width: 3,
                height: 2,
                values: vec![0.0, 0.5, 1.0, 0.25, 0.75, 0.1],
                frame: (sc.workspace.min, sc.workspace.max),
            }),
            state_weights: Some(vec![0.1, 0.2, 0.3, 0.2, 0.2]),
            seconds: 0.0,
        },
    });
    drop(recorder);
    rec.finish().unwrap();
    let r = RecordingReader::open(&path).unwrap();
    for (it, nodes) in &expected {
        let got = r.tree_at("uniform", "prefix", *it as i64).unwrap();
        assert_same_tree(&got, nodes, &format!("iteration {it}"));
    }
    // The heatmap: a textured rectangle on the workspace (3D views draw no
    // images outside a camera), 3 x 2 texels.
    let u = Entities::of("uniform");
    assert_eq!(u.heatmap, "uniform/world/guidance/heatmap");
    assert_eq!(u.state_weights, "uniform/guidance/state_weights");
    assert!(r.archetypes(&u.heatmap).contains("Mesh3D"));
    assert_eq!(
        r.latest_len(&u.heatmap, "Mesh3D:vertex_positions", Some(9)),
        4
    );
    assert_eq!(
        r.latest_len(&u.state_weights, "BarChart:values", Some(9)),
        1
    );
    // No entity names a network.
    assert!(
        !r.entity_paths().iter().any(|e| e.contains("nn/")),
        "{:?}",
        r.entity_paths()
    );
    assert_eq!(r.latest_len(&u.automaton, "GraphNodes:colors", Some(9)), 5);
    let lines = r.log_lines("uniform");
    assert!(
        lines
            .iter()
            .any(|(t, l)| *t == 3 && l.contains("uniform sample over the free space; added 1 node"))
    );
    let docs = r.documents("uniform");
    assert!(
        docs.iter().any(|(t, d)| *t == 3
            && d.contains("- **Uniform.**")
            && d.contains("- **Extend.** Added")),
        "{docs:?}"
    );
    // The run never finished: no outcome.
    let md = read_metadata(&path).unwrap();
    assert_eq!(md.run(Strategy::UNIFORM).unwrap().outcome, None);
}

#[test]
fn a_failed_run_is_recorded_as_failed() {
    let path = tmp("failed.rrd");
    let budget = Budget {
        max_iterations: 5,
        refine: 0,
        max_suffix_trees: 1,
    };
    let (outcome, _) = record_run(
        &path,
        case_study_buchi(),
        "uniform",
        0,
        budget,
        TreeLayout::default(),
        1,
    );
    assert!(outcome.is_err());
    let md = read_metadata(&path).unwrap();
    assert_eq!(
        md.run(Strategy::UNIFORM).unwrap().outcome,
        Some(RunOutcome::Failed)
    );
}

#[test]
fn reading_errors_are_errors_not_panics() {
    let missing = tmp("missing.rrd");
    assert!(matches!(
        read_metadata(&missing),
        Err(nngtl::recording::RecordingError::Io { .. })
    ));
    let junk = tmp("junk.rrd");
    std::fs::write(&junk, b"this is not an rrd file at all").unwrap();
    assert!(read_metadata(&junk).is_err());
    assert!(RecordingReader::open(&junk).is_err());
}

const CHILD_ENV: &str = "NNGTL_RECORDING_CHILD";

/// The child of `a_killed_run_leaves_a_loadable_partial_recording`: records a
/// run that would go on for a long time, until it is killed.
#[test]
fn killed_child_process() {
    let Ok(path) = std::env::var(CHILD_ENV) else {
        return;
    };
    let p = problem(patrol_buchi());
    let budget = Budget {
        max_iterations: 10_000_000,
        refine: 10_000_000,
        max_suffix_trees: 1,
    };
    let rec = Recording::save(&path, header(&["uniform"])).unwrap();
    let recorder = rec.recorder(spec("uniform", 1, budget));
    let _ = Planner::new(&p, UniformSampler, recorder, 1, budget).run();
    unreachable!("the parent kills this process");
}

#[test]
fn a_killed_run_leaves_a_loadable_partial_recording() {
    let path = tmp("killed.rrd");
    let partial = partial_path(&path);
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "killed_child_process",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, path.as_os_str())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn the child");
    let t0 = Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 300_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the child recorded nothing"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the child ended on its own"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Until a checkpoint past iteration 10 is in the file (the growing
    // tree's rows go out in windows); then kill.
    let t1 = Instant::now();
    loop {
        std::thread::sleep(Duration::from_secs_f64(nngtl::recording::FLUSH_SECONDS));
        let at = RecordingReader::open(&partial)
            .ok()
            .and_then(|r| r.checkpoint("uniform"));
        if at.is_some_and(|c| c > 10) {
            break;
        }
        assert!(
            t1.elapsed() < Duration::from_secs_f64(20.0 * nngtl::recording::FLUSH_SECONDS + 30.0),
            "no checkpoint"
        );
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the child ended on its own"
    );
    child.kill().expect("kill");
    child.wait().unwrap();
    assert!(!path.exists(), "no final file for a killed run");
    let r = RecordingReader::open(&partial).expect("the partial recording loads");
    let last = r.last_iteration().expect("some iterations");
    // The last flush may be cut short: the checkpoint says up to where the file is whole.
    let checkpoint = r.checkpoint("uniform").expect("a checkpoint");
    assert!(
        checkpoint > 10 && checkpoint <= last,
        "{checkpoint} / {last}"
    );
    let tree = r
        .tree_at("uniform", "prefix", checkpoint)
        .expect("a consistent tree");
    assert!(tree.len() > 10, "{} nodes at {checkpoint}", tree.len());
    for (i, n) in tree.iter().enumerate() {
        assert_eq!(n.id as usize, i, "ids without gaps at {checkpoint}");
        let parent = n.parent.map(|p| &tree[p as usize]);
        assert!(n.parent.is_none_or(|p| (p as usize) < tree.len()));
        if let Some(parent) = parent {
            assert_eq!(n.edge[0], parent.point, "edge from the parent");
        }
    }
    // The explanation lines are there up to the checkpoint.
    let lines = r.log_lines("uniform");
    let explained = lines
        .iter()
        .filter(|(t, l)| *t <= checkpoint && l.starts_with('['))
        .count();
    assert_eq!(
        explained as i64, checkpoint,
        "one line per iteration up to the checkpoint"
    );
    let md = read_metadata(&partial).expect("metadata of the partial recording");
    assert!(!md.complete);
    assert_eq!(md.scenario_source, CASE_STUDY);
    let run = md.run(Strategy::UNIFORM).unwrap();
    assert_eq!(run.outcome, None, "interrupted");
    assert_eq!(run.checkpoint, Some(checkpoint as u64));
}

#[test]
fn png_of_a_recorded_tree_and_plan() {
    let path = tmp("png.rrd");
    let (outcome, probe) = record_run(
        &path,
        case_study_buchi(),
        "biased",
        2,
        first_feasible(),
        TreeLayout::default(),
        1000,
    );
    let outcome = outcome.unwrap();
    let r = RecordingReader::open(&path).unwrap();
    // The planner's trees, as the probe saw them, drawn as edges.
    let planner_edges: Vec<Vec<nngtl::recording::png::Edge>> = probe
        .trees
        .iter()
        .map(|(_, t)| {
            t.nodes()
                .iter()
                .filter_map(|n| {
                    let p = &t.node(n.parent?).point;
                    Some(nngtl::recording::png::Edge {
                        from: [p.x as f32 as f64, p.y as f32 as f64],
                        to: [n.point.x as f32 as f64, n.point.y as f32 as f64],
                        state: n.state,
                    })
                })
                .collect()
        })
        .collect();
    let nodes = r.tree_at("biased", "prefix", i64::MAX).unwrap();
    assert_eq!(nngtl::recording::png::edges_of(&nodes), planner_edges[0]);
    let sc = scenario();
    let img = nngtl::recording::png::render(
        &sc.workspace,
        &planner_edges,
        Some(&outcome.plan),
        &nngtl::recording::png::RenderOptions::default(),
    );
    assert_eq!(img.width(), 800 + 24);
    let out = tmp("plan.png");
    nngtl::recording::png::save(&img, &out).unwrap();
    let back = image::open(&out).unwrap().to_rgb8();
    assert_eq!(back.dimensions(), img.dimensions());
    // Straight from the recording file (`nngtl render`): the same picture.
    let again = nngtl::recording::png::render_recording(
        &path,
        Some("biased"),
        &nngtl::recording::png::RenderOptions::default(),
    )
    .unwrap();
    assert!(
        again == img,
        "the recording renders like the planner's trees"
    );
    assert!(
        nngtl::recording::png::render_recording(&path, Some("nn"), &Default::default()).is_err()
    );
}

// ---------------------------------------------------------------- benchmarks

/// Counts iterations and nothing else: the no-op baseline.
#[derive(Default)]
struct Count(u64);

impl Observer for Count {
    fn iteration_done(&mut self, _: &IterationDone) -> Flow {
        self.0 += 1;
        CONTINUE
    }
}

enum Bench {
    /// No recording: the planner with a counting observer.
    Noop,
    /// A recorder whose stream is disabled: our own work and Rerun's serialization, no batching or I/O.
    Disabled(TreeLayout),
    /// A file recording.
    File(TreeLayout),
}

/// One benchmark run: (seconds, iterations, bytes, node records).
fn bench_run(iterations: u64, what: &Bench, name: &str) -> (f64, u64, u64, u64) {
    let p = problem(case_study_buchi());
    let budget = Budget {
        max_iterations: iterations,
        refine: iterations,
        max_suffix_trees: 1,
    };
    let t0 = Instant::now();
    let (layout, rec, path) = match what {
        Bench::Noop => {
            let mut count = Count::default();
            let _ = Planner::new(&p, UniformSampler, &mut count, 9, budget).run();
            return (t0.elapsed().as_secs_f64(), count.0, 0, 0);
        }
        Bench::Disabled(layout) => (
            *layout,
            Recording::from_stream(rerun::RecordingStream::disabled(), header(&["uniform"])),
            None,
        ),
        Bench::File(layout) => {
            let path = tmp(name);
            (
                *layout,
                Recording::save(&path, header(&["uniform"])).unwrap(),
                Some(path),
            )
        }
    };
    let recorder = rec.recorder_with_layout(spec("uniform", 9, budget), layout);
    let mut planner = Planner::new(&p, UniformSampler, recorder, 9, budget);
    let _ = planner.run();
    let stats = planner.into_observer().stats();
    rec.finish().unwrap();
    let seconds = t0.elapsed().as_secs_f64();
    let bytes = path.map_or(0, |p| std::fs::metadata(p).unwrap().len());
    (seconds, stats.iterations, bytes, stats.node_records)
}

#[test]
#[ignore = "benchmark: cargo test --test recording -- --ignored --nocapture bench"]
fn bench_bytes_per_iteration_and_overhead() {
    let layout = |cell_size, exact_costs| TreeLayout {
        cell_size,
        exact_costs,
    };
    let runs = [
        ("no-op observer", Bench::Noop),
        (
            "recorder, disabled stream (default)",
            Bench::Disabled(TreeLayout::default()),
        ),
        ("file: one node per cell", Bench::File(layout(1, false))),
        ("file: cells of 16", Bench::File(layout(16, false))),
        ("file: cells of 32", Bench::File(layout(32, false))),
        (
            "file: cells of 64 (default)",
            Bench::File(TreeLayout::default()),
        ),
        ("file: cells of 128", Bench::File(layout(128, false))),
        (
            "file: cells of 64, exact costs",
            Bench::File(layout(64, true)),
        ),
    ];
    let sizes: Vec<u64> = std::env::var("NNGTL_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![1_000, 10_000]);
    println!(
        "| budget | iterations | run | seconds | bytes | bytes/iteration | node records/iteration |"
    );
    println!("|---|---|---|---|---|---|---|");
    for n in sizes {
        for (name, what) in &runs {
            if let Bench::File(l) = what
                && l.cell_size == 1
                && n > 1_000
            {
                continue; // far too big: see the 1k row
            }
            let (t, iters, bytes, records) = bench_run(n, what, &format!("bench-{n}.rrd"));
            println!(
                "| {n} | {iters} | {name} | {t:.2} | {bytes} | {:.0} | {:.1} |",
                bytes as f64 / iters as f64,
                records as f64 / iters as f64
            );
        }
    }
}

/// Where the bytes go, entity by entity (`K`, `T`, `EXACT`, `N` set the layout and budget).
#[test]
#[ignore = "benchmark: cargo test --test recording -- --ignored --nocapture bench"]
fn bench_bytes_by_entity() {
    let path = tmp("growth.rrd");
    let p = problem(patrol_buchi());
    let n: u64 = std::env::var("N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let budget = Budget {
        max_iterations: n,
        refine: n,
        max_suffix_trees: 1,
    };
    let rec = Recording::save(&path, header(&["uniform"])).unwrap();
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let layout = TreeLayout {
        cell_size: env("K", 64),
        exact_costs: env("EXACT", 0) == 1,
    };
    let recorder = rec.recorder_with_layout(spec("uniform", 1, budget), layout);
    let mut planner = Planner::new(&p, UniformSampler, recorder, 1, budget);
    let _ = planner.run();
    let it = planner.observer_mut().stats();
    drop(planner);
    rec.finish().unwrap();
    let len = std::fs::metadata(&path).unwrap().len();
    println!(
        "{len} bytes, {it:?}, {:.0} bytes/iteration",
        len as f64 / it.iterations as f64
    );
    let file = std::fs::File::open(&path).unwrap();
    let mut by: BTreeMap<String, (u64, u64, u64)> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.unwrap();
        let mut enc = rerun::external::re_log_encoding::Encoder::local().unwrap();
        let b = enc.append(&msg).unwrap();
        let key = match &msg {
            rerun::log::LogMsg::ArrowMsg(s, a) if s.kind() == rerun::StoreKind::Recording => {
                let c = Chunk::from_arrow_msg(a).unwrap();
                let e = c.entity_path().to_string();
                let e = if e.contains("/tree/") {
                    e.split("/tree/").next().unwrap().to_string() + "/tree/*"
                } else {
                    e
                };
                let rows = c.num_rows() as u64;
                let ent = by.entry(e).or_default();
                ent.0 += b;
                ent.1 += 1;
                ent.2 += rows;
                continue;
            }
            _ => "other".to_string(),
        };
        let ent = by.entry(key).or_default();
        ent.0 += b;
        ent.1 += 1;
    }
    for (k, (b, m, r)) in &by {
        println!(
            "{k:50} {b:>10} bytes {m:>6} chunks {r:>8} rows  {:.1} B/it",
            *b as f64 / it.iterations as f64
        );
    }
}

fn short_run(rec: &Recording) -> Outcome {
    let p = problem(case_study_buchi());
    let recorder = rec.recorder(spec("biased", 4, first_feasible()));
    Planner::new(&p, BiasedSampler::new(&p), recorder, 4, first_feasible())
        .run()
        .expect("plan")
}

#[test]
fn no_viewer_listening_does_not_hang_the_run() {
    // `--record FILE --connect` with nothing listening: the run completes, the
    // file is finished, and the unreachable viewer is reported, not waited for.
    let path = tmp("no-viewer.rrd");
    let live = LiveViewer::Connect(Some("rerun+http://127.0.0.1:9/proxy".into()));
    let rec = Recording::create(Some(&path), Some(&live), header(&["biased"])).unwrap();
    let t0 = Instant::now();
    let outcome = short_run(&rec);
    let done = rec.finish().expect("the file is finished");
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    assert_eq!(done.path.as_deref(), Some(&*path));
    assert!(
        done.live_error.is_some(),
        "the unreachable viewer is reported"
    );
    let md = read_metadata(&path).expect("the file is complete");
    assert!(
        md.run(Strategy::BIASED)
            .unwrap()
            .final_plan()
            .unwrap()
            .same_as(&outcome.plan)
    );
}

/// Streams to a real Rerun gRPC server (`rerun --serve-grpc`, from
/// `pip install rerun-sdk==0.36.3`) and to a file at once.
#[test]
#[ignore = "needs the rerun binary: cargo test --test recording -- --ignored live"]
fn live_streaming_to_a_rerun_server() {
    let port = 9_899;
    let mut server = std::process::Command::new("rerun")
        .args(["--serve-grpc", "--port", &port.to_string()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rerun on PATH");
    std::thread::sleep(Duration::from_secs(3));
    let path = tmp("live.rrd");
    let live = LiveViewer::Connect(Some(format!("rerun+http://127.0.0.1:{port}/proxy")));
    let rec = Recording::create(Some(&path), Some(&live), header(&["biased"])).unwrap();
    let t0 = Instant::now();
    let outcome = short_run(&rec);
    let done = rec.finish();
    let elapsed = t0.elapsed();
    server.kill().ok();
    server.wait().ok();
    let done = done.expect("flushed to the server and the file");
    assert_eq!(done.live_error, None);
    assert!(elapsed < Duration::from_secs(30), "{elapsed:?}");
    let md = read_metadata(&path).unwrap();
    assert!(
        md.run(Strategy::BIASED)
            .unwrap()
            .final_plan()
            .unwrap()
            .same_as(&outcome.plan)
    );
}

/// The blueprint store of a recording: `(entity, component, value)` rows.
fn blueprint_rows(path: &Path) -> Vec<(String, String, String)> {
    let db = store_of(path, rerun::StoreKind::Blueprint).expect("a blueprint");
    let mut rows = Vec::new();
    for chunk in db.storage_engine().store().iter_physical_chunks() {
        let chunk: &Chunk = chunk.as_ref();
        for (component, column) in chunk.components().iter() {
            let list = &column.list_array;
            for row in 0..list.len() {
                if !list.is_null(row) {
                    rows.push((
                        chunk.entity_path().to_string(),
                        component.to_string(),
                        format!("{:?}", list.value(row)),
                    ));
                }
            }
        }
    }
    rows
}

#[test]
fn the_recording_opens_paused_with_the_panels_collapsed() {
    let path = tmp("layout.rrd");
    let p = problem(case_study_buchi());
    let budget = Budget {
        max_iterations: 50,
        refine: 0,
        max_suffix_trees: 1,
    };
    let rec = Recording::save(&path, header(&["biased"])).unwrap();
    let recorder = rec.recorder(spec("biased", 1, budget));
    let _ = Planner::new(&p, BiasedSampler::new(&p), recorder, 1, budget).run();
    rec.finish().unwrap();
    let rows = blueprint_rows(&path);
    let find = |entity: &str, component: &str| -> Vec<String> {
        rows.iter()
            .filter(|(e, c, _)| e.ends_with(entity) && c.contains(component))
            .map(|(_, _, v)| v.clone())
            .collect()
    };
    // PlayState: Paused = 1; PanelState: Collapsed = 2 (rerun's enums).
    let value = |v: &str| -> String { v.split_whitespace().collect::<String>() };
    let play = find("time_panel", "play_state");
    assert!(
        play.iter().any(|v| value(v).contains("[1,]")),
        "play state {play:?}"
    );
    for panel in ["time_panel", "blueprint_panel", "selection_panel"] {
        let state = find(panel, ":state");
        assert!(
            state.iter().any(|v| value(v).contains("[2,]")),
            "{panel}: {state:?} in {rows:#?}"
        );
    }
    let timeline = find("time_panel", "timeline");
    assert!(
        timeline.iter().any(|v| v.contains("iteration")),
        "{timeline:?}"
    );
    // The plots' x axes are linked (LinkToGlobal = 2), their legends in a
    // corner (LeftTop = 1 for the tree size, RightTop = 2 for the costs).
    let links = find("TimeAxis", "link");
    assert_eq!(links.len(), 5, "one per plot: {links:?}");
    assert!(links.iter().all(|v| value(v).contains("[2,]")), "{links:?}");
    let corners = find("PlotLegend", "corner");
    assert_eq!(corners.len(), 5, "{corners:?}");
    // The workspace view is a 3D view (its drawings get no depth offset)
    // whose camera looks straight down, y up, without the 3D grid.
    let classes = find("", "class_identifier");
    assert!(classes.iter().any(|v| v.contains("\"3D\"")), "{classes:?}");
    assert_eq!(find("EyeControls3D", "position").len(), 1, "{rows:#?}");
    assert_eq!(find("EyeControls3D", "look_target").len(), 1);
    let up = find("EyeControls3D", "eye_up");
    assert!(
        up.len() == 1 && value(&up[0]).contains("[0.0,1.0,0.0,]"),
        "{up:?}"
    );
    let grid = find("LineGrid3D", "visible");
    assert!(
        grid.len() == 1 && value(&grid[0]).contains("false"),
        "{grid:?}"
    );
    // A per-iteration document view shows `<S>/why`.
    let origins: Vec<String> = rows
        .iter()
        .filter(|(_, c, _)| c.contains("space_origin"))
        .map(|(_, _, v)| v.clone())
        .collect();
    assert!(
        origins
            .iter()
            .any(|v| v.contains(&Entities::of("biased").why)),
        "{origins:?}"
    );
}

/// A file shipped with the project.
fn shipped(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The documented bound on what one strategy's workspace view holds
/// (`recordings/README.md`, "Entities per view"), in (entity, visualizer)
/// pairs, as the viewer counts them: at most 12 for the workspace, the
/// iteration's markers, the plans, the heatmap and the finished trees' goals;
/// one entity per finished tree (each logged once, when it finishes); and the
/// growing tree's entities, shared by every tree of the run: at most
/// 4 ceil(n / 64) quadtree cells for the largest tree's n nodes (a cell of 64
/// nodes splits in four), and ceil(g / 64) goal buckets for its g goals.
fn entity_bound(trees: usize, nodes: usize, goals: usize) -> usize {
    12 + trees + 4 * nodes.div_ceil(64) + goals.div_ceil(64)
}

/// What the hover card needs to show a tree node's data without a click: at
/// most 3 per-instance components on a tree entity (the viewer's limit), and
/// one row per iteration (else the card says "logged 2 times" instead of the
/// values). Checked on the shipped recordings.
#[test]
fn a_tree_node_hovers_with_its_data() {
    for file in [
        "case_study_compare",
        "patrol_compare",
        "corridor_compare",
        "case_study_biased",
    ] {
        let r = RecordingReader::open(shipped(&format!("recordings/{file}.rrd"))).expect("decodes");
        let trees: Vec<String> = r
            .entity_paths()
            .into_iter()
            .filter(|e| {
                let s = Entities::of(e.split('/').next().unwrap_or(""));
                s.is_tree_node_entity(e) || s.is_finished_tree_entity(e)
            })
            .filter(|e| r.components(e).contains("node"))
            .collect();
        assert!(trees.len() > 4, "{file}: tree entities {trees:?}");
        for e in &trees {
            let per_node = r.per_instance_components(e);
            assert!(per_node.len() <= 3, "{file} {e}: {per_node:?}");
            let times = r.row_times(e, "node");
            assert!(!times.is_empty(), "{file} {e}");
            assert!(
                times.windows(2).all(|w| w[0] < w[1]),
                "{file} {e}: rows at the same iteration: {times:?}"
            );
        }
    }
}

/// A workspace view draws nothing that the viewer gives a depth offset (the
/// 2D kinds, whose offsets shift drawings on WebGL, the more the more
/// entities), and few entities whatever the number of trees.
#[test]
fn a_view_draws_in_3d_and_holds_few_entities_whatever_the_number_of_trees() {
    for (file, strategies) in [
        ("case_study_compare", &["uniform", "biased", "nn"][..]),
        ("patrol_compare", &["uniform", "biased"][..]),
        ("corridor_compare", &["uniform", "biased"][..]),
        ("case_study_biased", &["biased"][..]),
    ] {
        let r = RecordingReader::open(shipped(&format!("recordings/{file}.rrd"))).expect("decodes");
        let last = r.last_iteration().expect("iterations");
        for s in strategies {
            let ents = Entities::of(s);
            let root = format!("{}/", ents.world);
            let phases = r.phases(s);
            assert!(!phases.is_empty(), "{file} {s}: no trees");
            let (mut nodes, mut goals) = (0, 0);
            for ph in &phases {
                let tree = r.tree_at(s, ph, last).expect("tree");
                nodes = nodes.max(tree.len());
            }
            let labels = r
                .latest(&ents.finished_goals, "Points3D:labels", Some(last))
                .map_or(0, |a| a.len());
            goals = goals.max(labels);
            let held = r.view_entities(&[&format!("{}/", paths::WORLD), &root]);
            let offset: Vec<_> = held.iter().filter(|d| d.depth_offset).collect();
            assert!(offset.is_empty(), "{file} {s}: 2D drawings: {offset:#?}");
            for kind in ["points", "lines"] {
                assert!(held.iter().any(|d| d.kind == kind), "{file} {s}: no {kind}");
            }
            if std::env::var_os("NNGTL_PRINT_COUNTS").is_some() {
                eprintln!(
                    "{file} {s}: {} pairs, bound {}",
                    held.len(),
                    entity_bound(phases.len(), nodes, goals)
                );
            }
            let bound = entity_bound(phases.len(), nodes, goals);
            assert!(
                held.len() <= bound,
                "{file} {s}: {} pairs > {bound} ({} trees, largest {nodes} nodes): {held:#?}",
                held.len(),
                phases.len()
            );
            // Trees do not add entities: every tree shares the growing
            // tree's entities, the finished ones are one entity.
            let per_phase = held
                .iter()
                .filter(|d| {
                    phases
                        .iter()
                        .any(|ph| d.entity.contains(&format!("/{ph}/")))
                })
                .count();
            assert_eq!(per_phase, 0, "{file} {s}: entities per tree: {held:#?}");
            // At the end the growing tree's entities are cleared and every
            // tree is in the finished entity.
            let finished = r.tree_at(s, &phases[0], last).expect("tree");
            assert!(!finished.is_empty());
            for d in &held {
                let e = &d.entity;
                if ents.is_tree_node_entity(e) {
                    assert_eq!(
                        r.latest_len(e, "LineStrips3D:strips", Some(last)),
                        0,
                        "{e} at the end"
                    );
                }
            }
        }
    }
}

/// The colours of an entity's instances at `at` (RGBA), and their labels
/// (empty where none), from its `archetype`'s columns.
fn colored_labels(
    r: &RecordingReader,
    entity: &str,
    archetype: &str,
    at: i64,
) -> Vec<([u8; 4], String)> {
    use rerun::external::re_chunk_store::external::arrow::array::{StringArray, UInt32Array};
    let Some(colors) = r.latest(entity, &format!("{archetype}:colors"), Some(at)) else {
        return Vec::new();
    };
    let colors = colors
        .as_any()
        .downcast_ref::<UInt32Array>()
        .expect("colours are u32");
    let labels = r.latest(entity, &format!("{archetype}:labels"), Some(at));
    let labels = labels
        .as_ref()
        .and_then(|l| l.as_any().downcast_ref::<StringArray>().cloned());
    (0..colors.len())
        .map(|i| {
            let c = colors.value(i).to_be_bytes();
            let l = labels
                .as_ref()
                .filter(|l| i < l.len())
                .map_or(String::new(), |l| l.value(i).to_string());
            (c, l)
        })
        .collect()
}

/// The palette, read back from the shipped recordings: every marker, line,
/// goal, plan, workspace part and strategy is drawn in its documented colour
/// (`recordings/README.md`, "Palette"), at every iteration.
#[test]
fn the_palette_is_used_consistently() {
    use nngtl::recording::palette as pal;
    let role = |label: &str| -> Option<[u8; 4]> {
        // A shared label (`x_nearest = q_closest`) is the first marker's.
        let first = label.split(" = ").next().unwrap_or("");
        Some(match first {
            "x_rand" => pal::X_RAND,
            "x_nearest" => pal::NEAREST,
            "x_new" => pal::X_NEW,
            "q_closest" => pal::Q_CLOSEST,
            "x^L" | "waypoint" => pal::TARGET,
            l if l.starts_with("steering") => pal::STEER,
            l if l.starts_with("rewired: old") => pal::REWIRED_OLD,
            l if l.starts_with("rewired: new") => pal::REWIRED_NEW,
            _ => return None,
        })
    };
    for (file, strategies) in [
        ("case_study_biased", &["biased"][..]),
        ("case_study_compare", &["uniform", "biased", "nn"][..]),
    ] {
        let r = RecordingReader::open(shipped(&format!("recordings/{file}.rrd"))).expect("decodes");
        let last = r.last_iteration().expect("iterations");
        let mut seen = BTreeSet::new();
        for s in strategies {
            for at in 0..=last {
                for (entity, arch) in [
                    (Entities::of(s).points, "Points3D"),
                    (Entities::of(s).lines, "LineStrips3D"),
                ] {
                    for (c, label) in colored_labels(&r, &entity, arch, at) {
                        if let Some(want) = role(&label) {
                            assert_eq!(c, want, "{file} {entity} at {at}: {label}");
                            seen.insert(label.split(" = ").next().unwrap_or("").to_string());
                        } else if label.starts_with("new edge") {
                            // A new edge is in its node's state colour.
                            assert!(
                                (0..64).any(|q| pal::state_color(q) == c),
                                "{file} {entity} at {at}: new edge {c:?}"
                            );
                        }
                    }
                }
                let goals = Entities::of(s).goal_bucket(0);
                for (c, _) in colored_labels(&r, &goals, "Points3D", at) {
                    assert_eq!(c, pal::GOAL, "{file} {s} goal at {at}");
                }
            }
            let at = last;
            let e = Entities::of(s);
            let plan = colored_labels(&r, &e.plan_final, "LineStrips3D", at);
            let plan: Vec<[u8; 4]> = plan.into_iter().map(|(c, _)| c).collect();
            assert_eq!(
                plan,
                [pal::PLAN_PREFIX, pal::PLAN_SUFFIX],
                "{file} {s} plan"
            );
            // Each finished tree is an entity of its own, in one colour.
            let finished: Vec<([u8; 4], String)> = r
                .entity_paths()
                .into_iter()
                .filter(|p| e.is_finished_tree_entity(p))
                .flat_map(|p| colored_labels(&r, &p, "LineStrips3D", at))
                .collect();
            assert!(
                !finished.is_empty() && finished.iter().all(|(c, _)| *c == pal::FINISHED_TREE),
                "{file} {s}: finished trees {finished:?}"
            );
            let series = colored_labels(&r, &e.stat(Stat::TreeSize), "SeriesLines", at);
            assert_eq!(
                series.first().map(|x| x.0),
                Some(pal::strategy(s)),
                "{file} {s}: one colour per strategy"
            );
        }
        for (entity, arch, want) in [
            ("world/workspace/bounds", "LineStrips3D", pal::BOUNDS),
            ("world/workspace/obstacles", "LineStrips3D", pal::OBSTACLE),
            ("world/workspace/start", "Points3D", pal::START),
        ] {
            let got = colored_labels(&r, entity, arch, last);
            assert!(
                !got.is_empty() && got.iter().all(|(c, _)| *c == want),
                "{file} {entity}: {got:?}"
            );
        }
        // The roles the recordings show at all (each checked above).
        for name in [
            "x_rand",
            "x_nearest",
            "q_closest",
            "x^L",
            "steering toward x_rand",
        ] {
            assert!(
                seen.iter()
                    .any(|s| s.starts_with(name.split(' ').next().unwrap_or(name))),
                "{file}: no {name} in {seen:?}"
            );
        }
    }
}

/// Writes `lone-node.rrd` into `$NNGTL_QA_OUT` (default: the system's
/// temporary folder) for the hover check of `recordings/README.md`: a
/// synthetic run whose last node, #64 (parent: the root), splits the first
/// cell (65 nodes) and sits alone in its quarter's entity; one more
/// iteration adds nothing, so that the iteration's "new edge" line is gone.
/// Its edge runs from (0.1, 0.1) to (0.75, 0.8).
#[test]
#[ignore = "QA: NNGTL_QA_OUT=DIR cargo test --test recording lone_node -- --ignored"]
fn make_lone_node_recording() {
    let (sc, aut) = synthetic_parts();
    let scene = synthetic_scene(&sc, &aut);
    let dir = std::env::var_os("NNGTL_QA_OUT").map_or_else(std::env::temp_dir, PathBuf::from);
    let path = dir.join("lone-node.rrd");
    let rec = Recording::save(&path, header(&["uniform"])).unwrap();
    rec.log_scene(&scene);
    let mut recorder = rec.recorder(spec("uniform", 0, first_feasible()));
    recorder.begin(&scene);
    let node = |p: Point, parent: Option<usize>, cost: f64| Node {
        point: p,
        state: 0,
        letter: 0,
        parent,
        cost,
    };
    let root = node(Point::new(0.1, 0.1), None, 0.0);
    let mut tree = Tree::new(root.clone(), sc.workspace.min, sc.workspace.max);
    let _ = recorder.tree_started(&TreeStarted {
        phase: Phase::Prefix,
        iteration: 0,
        root: &root,
        cycle_state: None,
        tree: &tree,
        resumed: false,
        goal_distance: Some(4),
    });
    let last = 64u64;
    for it in 1..=last + 1 {
        let id = it as usize;
        let (p, parent) = match it {
            64 => (Point::new(0.75, 0.8), 0),
            65 => (Point::new(0.9, 0.9), 0),
            // The chain in the upper left quarter, the root in the lower left.
            _ => (
                Point::new(0.05 + 0.006 * id as f64, 0.95 - 0.003 * id as f64),
                id - 1,
            ),
        };
        let x_rand = p;
        let _ = recorder.sampled(&Sampled {
            phase: Phase::Prefix,
            iteration: it,
            tree_iteration: it,
            x_rand,
            decision: &UniformDecision,
            nearest: parent,
            tree: &tree,
            x_new: Some(p),
        });
        let outcome = if it <= last {
            tree.add(node(p, Some(parent), id as f64));
            let _ = recorder.node_added(&NodeAdded {
                phase: Phase::Prefix,
                iteration: it,
                id,
                node: tree.node(id),
                parent_point: tree.node(parent).point,
            });
            Extension::Added {
                nodes: 1,
                rewired: 0,
            }
        } else {
            Extension::Duplicate
        };
        let _ = recorder.iteration_done(&IterationDone {
            phase: Phase::Prefix,
            tree: &tree,
            iteration: it,
            outcome,
            goal_distance: Some(3),
            tree_size: tree.len(),
            best_cost: None,
            seconds: 0.0,
        });
    }
    drop(recorder);
    rec.finish().unwrap();
    let r = RecordingReader::open(&path).unwrap();
    let u = Entities::of("uniform");
    let at = Some(last as i64 + 1);
    let alone: Vec<String> = r
        .entity_paths()
        .into_iter()
        .filter(|e| u.is_tree_node_entity(e))
        .filter(|e| {
            r.latest(e, "node", at).is_some_and(|a| {
                let node = a
                    .as_any()
                    .downcast_ref::<rerun::external::arrow::array::StructArray>()
                    .expect("node is a struct");
                let ids = node
                    .column_by_name("id")
                    .and_then(|c| {
                        c.as_any()
                            .downcast_ref::<rerun::external::arrow::array::UInt32Array>()
                            .map(|c| c.values().to_vec())
                    })
                    .unwrap_or_default();
                ids == [64]
            })
        })
        .collect();
    assert_eq!(alone.len(), 1, "node #64 alone in a cell entity");
    println!("{} ({})", path.display(), alone[0]);
}

/// Where the bytes of any recording go (`NNGTL_RRD=FILE.rrd`): encoded bytes,
/// chunks and rows by entity group (the growing tree's buckets as
/// `<S>/world/tree/*`), and the number of tree rows per iteration.
#[test]
#[ignore = "analysis: NNGTL_RRD=FILE.rrd cargo test --test recording bytes_of_a_file -- --ignored --nocapture"]
fn bench_bytes_of_a_file() {
    let Some(path) = std::env::var_os("NNGTL_RRD") else {
        return;
    };
    let file = std::fs::File::open(&path).unwrap();
    let mut by: BTreeMap<String, (u64, u64, u64)> = BTreeMap::new();
    let (mut total, mut chunks) = (0u64, 0u64);
    let mut rows_hist: BTreeMap<usize, (u64, u64)> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let Ok(msg) = msg else { break };
        let mut enc = rerun::external::re_log_encoding::Encoder::local().unwrap();
        let b = enc.append(&msg).unwrap();
        total += b;
        let (key, rows) = match &msg {
            rerun::log::LogMsg::ArrowMsg(s, a) if s.kind() == rerun::StoreKind::Recording => {
                let c = Chunk::from_arrow_msg(a).unwrap();
                chunks += 1;
                let e = c.entity_path().to_string();
                let e = match e.split_once("/tree/") {
                    Some((head, rest)) if rest.starts_with("open") => {
                        head.to_string() + "/tree/open/*"
                    }
                    Some((head, _)) => head.to_string() + "/tree/<b>",
                    None => match e.split_once("/goals/") {
                        Some((head, _)) => head.to_string() + "/goals/*",
                        None => e,
                    },
                };
                if std::env::var_os("NNGTL_ENTITIES").is_some() && e.contains("/tree/") {
                    println!("chunk {} rows {} bytes {b}", c.entity_path(), c.num_rows());
                }
                if e.contains("/tree/<b>") && std::env::var_os("NNGTL_ROWS").is_some() {
                    let n = c.num_rows();
                    let slot = rows_hist.entry(n.min(20)).or_insert((0u64, 0u64));
                    slot.0 += 1;
                    slot.1 += b;
                }
                (e, c.num_rows() as u64)
            }
            _ => ("other".to_string(), 0),
        };
        let ent = by.entry(key).or_default();
        ent.0 += b;
        ent.1 += 1;
        ent.2 += rows;
    }
    println!("{total} bytes, {chunks} recording chunks");
    for (n, (c, b)) in &rows_hist {
        println!(
            "bucket chunks of {n} rows: {c}, {} bytes each",
            b / c.max(&1)
        );
    }
    for (k, (b, m, r)) in &by {
        println!("{k:40} {b:>11} bytes {m:>7} chunks {r:>9} rows");
    }
}

/// The logical content of two recordings (`NNGTL_RRD_A`, `NNGTL_RRD_B`)
/// compared row by row (wall-clock data aside, as in
/// `same_seed_same_logical_content`): prints the rows only one has.
#[test]
#[ignore = "analysis: NNGTL_RRD_A=A.rrd NNGTL_RRD_B=B.rrd cargo test --test recording content_of_two -- --ignored --nocapture"]
fn bench_content_of_two_files() {
    let (Some(a), Some(b)) = (
        std::env::var_os("NNGTL_RRD_A"),
        std::env::var_os("NNGTL_RRD_B"),
    ) else {
        return;
    };
    let (a, b) = (content(Path::new(&a)), content(Path::new(&b)));
    let (sa, sb): (BTreeSet<_>, BTreeSet<_>) = (a.iter().collect(), b.iter().collect());
    let only_a: Vec<_> = sa.difference(&sb).collect();
    let only_b: Vec<_> = sb.difference(&sa).collect();
    println!(
        "{} and {} rows; {} only in A, {} only in B",
        a.len(),
        b.len(),
        only_a.len(),
        only_b.len()
    );
    let mut by: BTreeMap<(char, String), usize> = BTreeMap::new();
    for (side, rows) in [('A', &only_a), ('B', &only_b)] {
        for r in rows.iter() {
            *by.entry((side, format!("{} {}", r.0, r.2))).or_default() += 1;
        }
    }
    for ((side, k), n) in &by {
        println!("{side} {k}: {n}");
    }
    let pick = std::env::var("NNGTL_PICK").unwrap_or_default();
    for r in only_a
        .iter()
        .filter(|r| r.0.contains(&pick))
        .take(1)
        .chain(only_b.iter().filter(|r| r.0.contains(&pick)).take(1))
    {
        println!("{r:?}");
    }
}

/// A run of many trees sends a cell entity's rows in few chunks: a tree's
/// last rows of an entity wait for the next trees' rows of the same entity
/// (the outbox), so the chunks follow the rows (one per 256 of an entity),
/// not the number of (entity, tree) pairs; and the trees still read back
/// as they were at every snapshot (the rows carried over come before the
/// next tree's clear in row order).
#[test]
fn a_run_of_many_trees_sends_few_chunks_per_cell_entity() {
    let path = tmp("outbox.rrd");
    let budget = Budget {
        max_iterations: 3000,
        refine: 300,
        max_suffix_trees: 4,
    };
    let layout = TreeLayout {
        cell_size: 16,
        exact_costs: true,
    };
    let (outcome, probe) = record_run(&path, patrol_buchi(), "biased", 5, budget, layout, 50);
    assert!(outcome.is_ok(), "{outcome:?}");
    let r = RecordingReader::open(&path).expect("decodes");
    // (A suffix tree that starts at the prefix's last iteration shows its
    // root from its first iteration on, with that iteration's nodes: its
    // start's snapshot, the root alone, is not in the recording.)
    for ((phase, it), nodes) in probe.snapshots.iter().filter(|(_, n)| n.len() > 1) {
        let rec = r.tree_at("biased", phase, *it as i64).expect("tree");
        assert_tree(&rec, nodes, true, &format!("{phase} at {it}"));
    }
    let file = std::fs::File::open(&path).unwrap();
    // Per cell entity: chunks, rows.
    let mut cells: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.unwrap();
        if let rerun::log::LogMsg::ArrowMsg(s, a) = &msg
            && s.kind() == rerun::StoreKind::Recording
        {
            let c = Chunk::from_arrow_msg(a).unwrap();
            let e = c.entity_path().to_string();
            let cell = e
                .rsplit_once("/world/tree/")
                .is_some_and(|(head, k)| !head.contains("finished") && k.parse::<u32>().is_ok());
            if cell {
                let entry = cells.entry(e).or_default();
                entry.0 += 1;
                entry.1 += c.num_rows();
            }
        }
    }
    let trees: BTreeSet<_> = probe.snapshots.keys().map(|k| k.0.clone()).collect();
    assert!(trees.len() >= 3, "{trees:?}");
    let chunks: usize = cells.values().map(|c| c.0).sum();
    let rows: usize = cells.values().map(|c| c.1).sum();
    // Checkpoints (every 2 s of wall clock) may send an entity's rows early.
    let bound = 2 * cells.len() + rows / 256 + 4;
    assert!(
        chunks <= bound,
        "{chunks} chunks of {rows} rows in {} cell entities over {} trees (bound {bound})",
        cells.len(),
        trees.len()
    );
}

/// A run a cap stopped says why in its recording, typed (`stopped` of the
/// run's result), and a run that ran its course says nothing there.
#[test]
fn a_recording_stores_why_its_run_stopped() {
    let exe = env!("CARGO_BIN_EXE_nngtl");
    let run = |cap: &str, path: &Path| {
        let out = std::process::Command::new(exe)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "plan",
                "scenarios/patrol.toml",
                "--strategy",
                "biased",
                "--seed",
                "1",
                "--refine",
                "2000",
                "--max-total-iterations",
                cap,
                "--quiet",
                "--record",
            ])
            .arg(path)
            .output()
            .expect("run");
        assert!(out.status.success(), "{out:?}");
    };
    let capped = tmp("capped.rrd");
    run("2200", capped.as_ref());
    let md = read_metadata(&capped).expect("metadata");
    let r = &md.runs[0];
    assert_eq!(
        r.stopped,
        Some(nngtl::planner::StopReason::TotalIterations { cap: 2200 })
    );
    assert!(r.final_plan().is_some());
    let full = tmp("full.rrd");
    run("1000000", full.as_ref());
    let md = read_metadata(&full).expect("metadata");
    assert_eq!(md.runs[0].stopped, None);
}
