//! `nngtl debug`, tested as a person uses it: scripted sessions stop where
//! each breakpoint says (against an independent probe of the same run),
//! `why` says what the recording's "this iteration" panel says, `back` and
//! `goto` land on the iteration asked, and whatever the breakpoints the
//! run is the run `plan` makes (every event, the plan file, the
//! recording's content); a transcript golden test, and a session driven
//! through a real terminal (tmux).

#![cfg(feature = "rerun")]

mod common;

use std::path::Path;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use common::{nngtl, root, succeeded};
use nngtl::debug::{Debugger, Ending, Replay, Script};
use nngtl::nn::{ModelSource, Models};
use nngtl::plan::Plan;
use nngtl::planner::observer::{
    CONTINUE, Extension, Flow, GoalFound, IterationDone, NodeAdded, Observer, Rewired, Sampled,
    TreeFinished, TreeStarted,
};
use nngtl::planner::{Background, Budget, Outcome, PlanError, Planner, Termination};
use nngtl::problem::{Problem, load_problem};
use nngtl::recording::reader::RecordingReader;
use nngtl::recording::{Recording, RecordingHeader, RunSpec};
use nngtl::sampling::Strategy as Kind;
use nngtl::tree::Phase;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

// ---------------------------------------------------------------- fixtures

fn problem(name: &str) -> Problem {
    load_problem(&root().join("scenarios").join(name), None)
        .expect("a shipped scenario")
        .1
}

fn termination(p: &Problem) -> Termination {
    Termination::from(Budget::from_config(&p.config))
}

/// The shipped networks, loaded once per test that needs them.
fn models() -> Models {
    ModelSource::resolve(None)
        .load()
        .expect("the embedded models")
}

/// Every event of a run, as text (wall-clock figures aside): two runs with
/// the same digest made the same trees, the same plan, the same everything.
#[derive(Default)]
struct Digest(Vec<String>);

impl Observer for Digest {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        let e = format!(
            "start {:?} at {} with {} resumed {} distance {:?}",
            ev.phase,
            ev.iteration,
            ev.tree.len(),
            ev.resumed,
            ev.goal_distance
        );
        self.0.push(e);
        CONTINUE
    }
    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        let e = format!(
            "sample {} {:?} nearest {} new {:?}",
            ev.iteration, ev.x_rand, ev.nearest, ev.x_new
        );
        self.0.push(e);
        CONTINUE
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        self.0.push(format!("node {} {:?}", ev.id, ev.node));
        CONTINUE
    }
    fn rewired(&mut self, ev: &Rewired) -> Flow {
        self.0.push(format!("{ev:?}"));
        CONTINUE
    }
    fn goal_found(&mut self, ev: &GoalFound) -> Flow {
        self.0.push(format!("{ev:?}"));
        CONTINUE
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        let e = format!(
            "done {} {:?} {:?} {} {:?}",
            ev.iteration, ev.outcome, ev.goal_distance, ev.tree_size, ev.best_cost
        );
        self.0.push(e);
        CONTINUE
    }
    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        let e = format!(
            "end {:?} at {}: {} iterations {} nodes {} goals",
            ev.phase, ev.iteration, ev.iterations, ev.nodes, ev.goals
        );
        self.0.push(e);
        CONTINUE
    }
    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        self.0.push(format!("plan {iteration} {plan:?}"));
        CONTINUE
    }
    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        self.0.push(format!("finished {iteration} {plan:?}"));
        CONTINUE
    }
}

/// What the probe saw of one iteration.
#[derive(Clone, Debug, Default)]
struct Seen {
    iteration: u64,
    /// The sample's region label.
    label: Option<String>,
    accepting: bool,
    goal: bool,
    rewired: bool,
    nothing: bool,
    /// The best goal cost changed.
    best: bool,
}

/// What an independent probe sees of a run, per iteration, to say where
/// each breakpoint must stop.
#[derive(Default)]
struct Probe {
    iterations: Vec<Seen>,
    current: Seen,
    best: Option<f64>,
    /// Where each suffix tree started, and where the plan improved.
    suffix_starts: Vec<u64>,
    plans: Vec<u64>,
    /// The tree size at the end of each iteration.
    sizes: Vec<(u64, usize)>,
    ws: Option<nngtl::workspace::Workspace>,
    accepting: Vec<bool>,
}

impl Probe {
    fn new(p: &Problem) -> Probe {
        Probe {
            ws: Some(p.workspace.clone()),
            accepting: (0..p.automaton.num_states())
                .map(|q| p.automaton.is_accepting(q))
                .collect(),
            ..Probe::default()
        }
    }

    /// The first iteration at which `f` holds, after `after`.
    fn first(&self, after: u64, f: impl Fn(&Seen) -> bool) -> Option<u64> {
        self.iterations
            .iter()
            .filter(|i| i.iteration > after)
            .find(|i| f(i))
            .map(|i| i.iteration)
    }
}

impl Observer for Probe {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        if ev.phase != Phase::Prefix {
            self.suffix_starts.push(ev.iteration);
        }
        self.best = if ev.resumed { self.best } else { None };
        CONTINUE
    }
    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        let label = self.ws.as_ref().and_then(|ws| {
            ws.region_at(&ev.x_rand)
                .map(|r| ws.regions[r].label.clone())
        });
        self.current = Seen {
            label,
            ..Seen::default()
        };
        CONTINUE
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        self.current.accepting |= self.accepting[ev.node.state];
        CONTINUE
    }
    fn goal_found(&mut self, _ev: &GoalFound) -> Flow {
        self.current.goal = true;
        CONTINUE
    }
    fn rewired(&mut self, _ev: &Rewired) -> Flow {
        self.current.rewired = true;
        CONTINUE
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        let nothing = !matches!(ev.outcome, Extension::Added { .. });
        let best = ev.best_cost != self.best;
        self.best = ev.best_cost;
        let c = std::mem::take(&mut self.current);
        self.iterations.push(Seen {
            iteration: ev.iteration,
            nothing,
            best,
            ..c
        });
        self.sizes.push((ev.iteration, ev.tree_size));
        CONTINUE
    }
    fn plan_improved(&mut self, iteration: u64, _plan: &Plan) -> Flow {
        self.plans.push(iteration);
        CONTINUE
    }
}

/// The sampler of `strategy` (`models` for the networks').
fn sampler(
    strategy: &str,
    p: &Problem,
    models: Option<&Models>,
) -> Box<dyn nngtl::sampling::Sampler> {
    Kind::parse(strategy)
        .expect("a strategy")
        .sampler(p, models)
        .expect("a sampler")
}

/// A plain run (no session) into `observer`.
fn plain<O: Observer>(
    p: &Problem,
    strategy: &str,
    seed: u64,
    models: Option<&Models>,
    observer: O,
) -> (Result<Outcome, PlanError>, O) {
    let mut planner = Planner::new(
        p,
        sampler(strategy, p, models),
        observer,
        seed,
        termination(p),
    );
    let result = planner.run();
    (result, planner.into_observer())
}

/// A session of `script` on a run into `observer`: the run's result, the
/// observer, the transcript, how it ended.
fn session<O: Observer>(
    p: &Problem,
    strategy: &str,
    seed: u64,
    models: Option<&Models>,
    observer: O,
    script: &str,
) -> (Result<Outcome, PlanError>, O, String, Ending) {
    let replay = Replay {
        sampler: Box::new(move || {
            Kind::parse(strategy)
                .map_err(|e| e.to_string())?
                .sampler(p, models)
                .map_err(|e| e.to_string())
        }),
        termination: Box::new(|| termination(p)),
        seed,
    };
    let debugger = Debugger::new(p, observer, Script::new(script), Some(replay));
    let mut planner = Planner::new(
        p,
        sampler(strategy, p, models),
        debugger,
        seed,
        termination(p),
    );
    let result = planner.run();
    let (observer, console, ending) = planner.into_observer().into_parts();
    (result, observer, console.transcript().to_string(), ending)
}

/// The iterations the transcript says the session stopped at, in order
/// (the start, at 0, aside).
fn stops(transcript: &str) -> Vec<u64> {
    transcript
        .lines()
        .filter_map(|l| {
            l.strip_prefix("paused at ")
                .or_else(|| l.strip_prefix("the run ended at "))
        })
        .filter_map(|rest| {
            rest.split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|n| n.parse().ok())
        })
        .skip(1)
        .collect()
}

// ---------------------------------------------------------------- sessions

#[test]
fn a_scripted_session_stops_where_each_breakpoint_says() {
    for (scenario, strategy, seed) in [
        ("case_study.toml", "uniform", 1),
        ("case_study.toml", "biased", 1),
        ("patrol.toml", "biased", 3),
    ] {
        let p = problem(scenario);
        let (result, probe) = plain(&p, strategy, seed, None, Probe::new(&p));
        let end = result.expect("a plan").stats.total_iterations;
        let label = |l: &'static str| move |i: &Seen| i.label.as_deref() == Some(l);
        let cases: Vec<(String, Option<u64>)> = vec![
            ("break iteration 7".into(), Some(7)),
            (
                "break when sample in l1".into(),
                probe.first(0, label("l1")),
            ),
            (
                "break when sample in l2".into(),
                probe.first(0, label("l2")),
            ),
            (
                "break when sample in l3".into(),
                probe.first(0, label("l3")),
            ),
            (
                "break when state accepting".into(),
                probe.first(0, |i| i.accepting),
            ),
            ("break goal".into(), probe.first(0, |i| i.goal)),
            ("break rewire".into(), probe.first(0, |i| i.rewired)),
            ("break nothing-added".into(), probe.first(0, |i| i.nothing)),
            ("watch best-cost".into(), probe.first(0, |i| i.best)),
            (
                "break tree suffix".into(),
                probe.suffix_starts.first().copied(),
            ),
            ("break plan".into(), probe.plans.first().copied()),
        ];
        for (command, want) in cases {
            let script = format!("{command}\ncontinue\nquit\n");
            let (_, _, transcript, _) =
                session(&p, strategy, seed, None, Digest::default(), &script);
            let got = stops(&transcript).first().copied();
            match want {
                Some(k) => assert_eq!(
                    got,
                    Some(k),
                    "{scenario} {strategy}: {command}\n{transcript}"
                ),
                // Nothing to stop at: the session stops at the run's end.
                None => assert_eq!(
                    got,
                    Some(end),
                    "{scenario} {strategy}: {command}\n{transcript}"
                ),
            }
        }
        // A second hit of the same breakpoint: the next iteration it holds.
        let script = "break when sample in l1\ncontinue\ncontinue\nquit\n";
        let (_, _, transcript, _) = session(&p, strategy, seed, None, Digest::default(), script);
        let s = stops(&transcript);
        let first = probe.first(0, label("l1"));
        let second = first.and_then(|f| probe.first(f, label("l1")));
        if let (Some(f), Some(g)) = (first, second) {
            assert_eq!(&s[..2], &[f, g], "{transcript}");
        }
    }
}

#[test]
fn step_next_event_and_finish_stop_where_they_say() {
    let p = problem("patrol.toml");
    let (result, probe) = plain(&p, "biased", 3, None, Probe::new(&p));
    let outcome = result.expect("a plan");
    let prefix = outcome.stats.prefix.iterations;
    let script = "step\nstep 4\nfinish\nstep\nquit\n";
    let (_, _, t, ending) = session(&p, "biased", 3, None, Digest::default(), script);
    // `finish` stops where the prefix tree ends: after its last iteration,
    // which (first feasible) is the iteration of its first goal.
    let s = stops(&t);
    assert_eq!(&s[..4], &[1, 5, prefix, prefix + 1], "{t}");
    assert!(
        t.contains(&format!("paused at {prefix}: finish: prefix tree finished")),
        "{t}"
    );
    assert!(
        matches!(ending, Ending::Quit { iteration, .. } if iteration == prefix + 1),
        "{ending:?}"
    );
    // `next-event`: the first goal, then the prefix tree's end, the suffix
    // tree's start.
    let goal = probe.first(0, |i| i.goal).expect("a goal");
    let (_, _, t, _) = session(
        &p,
        "biased",
        3,
        None,
        Digest::default(),
        "next-event\nnext-event\nnext-event\nnext-event\nquit\n",
    );
    assert_eq!(&stops(&t)[..3], &[goal, prefix, prefix], "{t}");
    assert!(
        t.contains("next event: first goal in the prefix tree"),
        "{t}"
    );
    assert!(t.contains("next event: prefix tree finished"), "{t}");
    assert!(t.contains("next event: suffix_0 tree started"), "{t}");
}

#[test]
fn back_and_goto_land_on_the_asked_iteration() {
    let p = problem("case_study.toml");
    let (result, probe) = plain(&p, "uniform", 1, None, Probe::new(&p));
    let end = result.expect("a plan").stats.total_iterations;
    assert!(end > 30, "{end}");
    let size = |k: u64| {
        probe
            .sizes
            .iter()
            .find(|s| s.0 == k)
            .map(|s| s.1)
            .expect("an iteration")
    };
    let script = "break iteration 20\ncontinue\ndelete 1\nback 4\ntree\ngoto 10\ntree\ngoto 25\ntree\nback 26\nback 25\ngoto 27\ncontinue\ngoto 5\ngoto 99999\ncontinue\n";
    let (result, _, t, ending) = session(&p, "uniform", 1, None, Digest::default(), script);
    assert!(result.is_ok(), "{t}");
    assert_eq!(ending, Ending::Ended);
    assert_eq!(stops(&t), vec![20, 16, 10, 25, 0, 27, end, 5, end], "{t}");
    assert!(
        t.contains("paused at 16 (replayed from the seed): goto 16"),
        "{t}"
    );
    // The tree where each landed is the run's tree there.
    for k in [16, 10, 25] {
        let line = format!(
            "the prefix tree, growing: {} nodes after {k} iterations",
            size(k)
        );
        assert!(t.contains(&line), "{line}\n{t}");
    }
    assert!(
        t.contains("back 26: the run is at iteration 25; `back 25` goes to its start"),
        "{t}"
    );
    assert!(
        t.contains("paused at 0 (replayed from the seed): the start"),
        "{t}"
    );
    assert!(t.contains("paused at 27: goto 27"), "{t}");
    assert!(
        t.contains(&format!(
            "goto 99999: past the run's end (it ended at iteration {end})"
        )),
        "{t}"
    );
}

#[test]
fn why_says_what_the_recordings_panel_says_and_the_viewer_log_says_why_it_stopped() {
    let p = problem("case_study.toml");
    let path = std::env::temp_dir().join(format!("nngtl-debug-why-{}.rrd", std::process::id()));
    let header = RecordingHeader::new(
        "case-study",
        include_str!("../scenarios/case_study.toml"),
        ["biased"],
    );
    let rec = Recording::save(&path, header).expect("a recording");
    let recorder = rec.recorder(RunSpec {
        strategy: "biased".into(),
        seed: 1,
        budget: Budget::from_config(&p.config),
        command_line: None,
        settings: None,
    });
    let script =
        "break iteration 5\nbreak when state accepting\ncontinue\nwhy\ncontinue\nwhy\ncontinue\n";
    let (result, watch, t, _) = session(&p, "biased", 1, None, Background::new(recorder), script);
    result.expect("a plan");
    drop(watch);
    rec.finish().expect("finished");
    let r = RecordingReader::open(&path).expect("readable");
    let docs = r.documents("biased");
    let stopped = stops(&t);
    assert_eq!(stopped.len(), 3, "{t}");
    let line = |k: u64| {
        r.latest_string("biased/log/debug", "TextLog:text", Some(k as i64))
            .expect("the debugger's log")
    };
    assert!(
        line(5).starts_with("paused at 5: iteration 5 (breakpoint 1)"),
        "{}",
        line(5)
    );
    assert!(
        line(stopped[2]).starts_with("the run ended at"),
        "{}",
        line(stopped[2])
    );
    for k in [5, stopped[1]] {
        let (_, page) = docs.iter().find(|d| d.0 == k as i64).expect("a document");
        // The panel's page: the headline in bold, then the steps.
        let (headline, steps) = page.split_once("\n\n").expect("headline and steps");
        let mut want = headline.trim_matches('*').to_string();
        for step in steps.lines() {
            want.push_str("\n  ");
            want.push_str(&step.replace("**", ""));
        }
        assert!(
            t.contains(&format!("(nngtl) why\n{want}\n")),
            "{want}\n---\n{t}"
        );
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn bad_input_is_named_and_the_session_goes_on() {
    let p = problem("case_study.toml");
    let script = "frobnicate\nbreak when sample in l9\nbreak iteration x\nnode 999\ndelete 7\ngoto cursor\nstep\ncontinue\ngoto 9999\nstep\n";
    let (result, _, t, ending) = session(&p, "biased", 1, None, Digest::default(), script);
    result.expect("a plan");
    assert_eq!(ending, Ending::Ended);
    for want in [
        "unknown command 'frobnicate' (`help` lists the commands)",
        "break when sample in l9: the scenario has no region labelled l9 (its labels: l1, l2, l3)",
        "break iteration x: 'x' is not an iteration number",
        "node 999: the prefix tree has 1 node (#0 to #0)",
        "delete 7: there is no breakpoint 7",
        "goto cursor: not available",
        "paused at 1: step",
        "goto 9999: past the run's end (it ended at iteration 15)",
        "step 1: the run has ended",
    ] {
        assert!(t.contains(want), "{want}\n---\n{t}");
    }
}

// ---------------------------------------------------------------- the same run

/// A script of commands drawn at random (from every command that moves or
/// looks; labels of the case study and the patrol).
fn script() -> impl proptest::strategy::Strategy<Value = Vec<String>> {
    let command = prop_oneof![
        (1u64..130).prop_map(|k| format!("break iteration {k}")),
        prop::sample::select(vec!["l1", "l2", "l3"])
            .prop_map(|l| format!("break when sample in {l}")),
        prop::sample::select(vec![
            "break when state accepting",
            "break goal",
            "break plan",
            "break rewire",
            "break nothing-added",
            "break tree",
            "break tree suffix",
            "watch best-cost",
            "next-event",
            "continue",
            "finish",
            "why",
            "tree",
            "info break",
            "pause",
        ])
        .prop_map(str::to_string),
        (1u64..20).prop_map(|n| format!("step {n}")),
        (1u64..40).prop_map(|n| format!("back {n}")),
        (0u64..130).prop_map(|k| format!("goto {k}")),
        (0usize..80).prop_map(|n| format!("node {n}")),
        (1usize..6).prop_map(|n| format!("delete {n}")),
    ];
    prop::collection::vec(command, 0..24)
}

/// Whatever the script, the session's run is the plain run: every event
/// (so every tree) and the plan.
fn same_run(
    p: &Problem,
    strategy: &str,
    seed: u64,
    models: Option<&Models>,
    cases: u32,
    rng_seed: u8,
) {
    let (plain_result, plain) = plain(p, strategy, seed, models, Digest::default());
    let plan = plain_result.map(|o| o.plan).map_err(|e| e.to_string());
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[rng_seed; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    runner
        .run(&script(), |lines| {
            let script = lines.join("\n");
            let (result, digest, t, ending) =
                session(p, strategy, seed, models, Digest::default(), &script);
            if let Ending::Quit { .. } = ending {
                return Ok(());
            }
            prop_assert_eq!(
                result.map(|o| o.plan).map_err(|e| e.to_string()),
                plan.clone(),
                "{}",
                t
            );
            prop_assert!(
                digest.0 == plain.0,
                "events differ from the plain run's\n{}",
                t
            );
            Ok(())
        })
        .expect("the same run");
}

#[test]
fn whatever_the_breakpoints_the_run_is_the_plain_run() {
    same_run(&problem("case_study.toml"), "uniform", 1, None, 24, 1);
    same_run(&problem("case_study.toml"), "biased", 2, None, 24, 2);
    same_run(&problem("patrol.toml"), "uniform", 1, None, 12, 3);
    same_run(&problem("patrol.toml"), "biased", 3, None, 12, 4);
}

#[cfg(feature = "nn")]
#[test]
fn whatever_the_breakpoints_the_nn_run_is_the_plain_run() {
    let m = models();
    same_run(&problem("case_study.toml"), "nn", 2, Some(&m), 8, 5);
}

// ---------------------------------------------------------------- the command line

/// A file in this process's temporary directory (with its `.partial`), removed when dropped.
fn tmp(name: &str) -> common::ScratchFile {
    common::ScratchFile::new("debug-tests", name)
}

/// A plan file without its wall-clock figures.
fn plan_file(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("a plan file");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| !k.contains("seconds"));
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

#[test]
fn debug_plan_out_is_plan_plan_out() {
    let script = tmp("commands.txt");
    std::fs::write(
        &script.0,
        "break when state accepting\nwatch best-cost\nbreak rewire\ncontinue\nback 3\nstep 2\ngoto 1\nnext-event\ncontinue\ncontinue\n",
    )
    .expect("written");
    let strategies: &[&str] = if cfg!(feature = "nn") {
        &["uniform", "biased", "nn"]
    } else {
        &["uniform", "biased"]
    };
    for &strategy in strategies {
        for scenario in ["scenarios/case_study.toml", "scenarios/patrol.toml"] {
            let (a, b) = (tmp("plan.json"), tmp("debug.json"));
            let plan = |out: &Path| {
                let args = [
                    "plan",
                    scenario,
                    "--strategy",
                    strategy,
                    "--seed",
                    "4",
                    "--quiet",
                    "--plan-out",
                ];
                succeeded(&nngtl(args.iter().map(Path::new).chain([out])));
            };
            plan(&a.0);
            let out = nngtl(
                [
                    "debug",
                    scenario,
                    "--strategy",
                    strategy,
                    "--seed",
                    "4",
                    "--quiet",
                    "--commands",
                ]
                .iter()
                .map(Path::new)
                .chain([
                    script.0.as_path(),
                    Path::new("--plan-out"),
                    b.0.as_path(),
                ]),
            );
            let t = succeeded(&out);
            assert!(t.contains("paused at"), "{t}");
            assert_eq!(
                plan_file(&a.0),
                plan_file(&b.0),
                "{strategy} {scenario}\n{t}"
            );
        }
    }
}

/// Every row of a recording store, as `(entity, iteration or static,
/// component, value)`, sorted; wall-clock data, the checkpoints, the
/// recording properties and the debugger's own log aside; the run's
/// command line blanked (`debug` is not `plan`). As `tests/recording.rs`'s
/// `content`.
fn content(path: &Path) -> Vec<(String, Option<i64>, String, String)> {
    use rerun::external::arrow::util::display::{ArrayFormatter, FormatOptions};
    use rerun::external::re_chunk_store::external::arrow::array::Array as _;
    use rerun::external::re_entity_db::EntityDb;
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("a recording");
    let mut db: Option<EntityDb> = None;
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.expect("decodes");
        if msg.store_id().kind() != rerun::StoreKind::Recording {
            continue;
        }
        db.get_or_insert_with(|| EntityDb::new(msg.store_id().clone()))
            .add_log_msg(&msg)
            .expect("added");
    }
    let db = db.expect("a recording store");
    let engine = db.storage_engine();
    let timeline = rerun::TimelineName::from(nngtl::recording::TIMELINE);
    let options = FormatOptions::default().with_null("null");
    let command_line = regex_free_blank("\"command_line\":");
    let mut rows = Vec::new();
    for chunk in engine.store().iter_physical_chunks() {
        let entity = chunk.entity_path().to_string();
        if entity.contains("__properties")
            || entity.ends_with("stats/iteration_ms")
            || entity.ends_with("/checkpoint")
            || entity.ends_with("/log/debug")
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
                let v = list.value(row);
                let text = match ArrayFormatter::try_new(&v, &options) {
                    Ok(f) => (0..v.len())
                        .map(|i| f.value(i).to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    Err(e) => format!("{e}"),
                };
                rows.push((
                    entity.clone(),
                    *t,
                    component.to_string(),
                    command_line(&text),
                ));
            }
        }
    }
    rows.sort();
    rows
}

/// Blanks the JSON string value after `key` in a text.
fn regex_free_blank(key: &'static str) -> impl Fn(&str) -> String {
    move |text: &str| match text.find(key) {
        Some(i) => {
            // Past the key and any space after it (pretty JSON has one).
            let after = &text[i + key.len()..];
            let start = i + key.len() + (after.len() - after.trim_start().len());
            let rest = &text[start..];
            // A JSON string: up to the next unescaped quote after the first.
            let mut end = rest.len();
            let mut escaped = false;
            for (j, c) in rest.char_indices().skip(1) {
                match c {
                    '\\' if !escaped => escaped = true,
                    '"' if !escaped => {
                        end = j + 1;
                        break;
                    }
                    _ => escaped = false,
                }
            }
            format!("{}\"\"{}", &text[..start], &rest[end..])
        }
        None => text.to_string(),
    }
}

#[test]
fn the_recording_of_a_session_is_the_recording_of_plan() {
    let script = tmp("record-commands.txt");
    std::fs::write(
        &script.0,
        "break when sample in l1\nbreak tree suffix\nbreak plan\ncontinue\nstep 3\ncontinue\nback 20\ngoto 10\ncontinue\ncontinue\nwhy\ncontinue\n",
    )
    .expect("written");
    for strategy in ["uniform", "biased"] {
        let (a, b) = (
            tmp(&format!("plan-{strategy}.rrd")),
            tmp(&format!("debug-{strategy}.rrd")),
        );
        let base = [
            "scenarios/patrol.toml",
            "--strategy",
            strategy,
            "--seed",
            "2",
            "--quiet",
            "--record",
        ];
        succeeded(&nngtl(
            ["plan"]
                .iter()
                .chain(&base)
                .map(Path::new)
                .chain([a.0.as_path()]),
        ));
        let t =
            succeeded(&nngtl(["debug"].iter().chain(&base).map(Path::new).chain(
                [b.0.as_path(), Path::new("--commands"), script.0.as_path()],
            )));
        let (ra, rb) = (content(&a.0), content(&b.0));
        assert!(ra.len() > 1000, "{} rows", ra.len());
        if ra != rb {
            let only_a: Vec<_> = ra.iter().filter(|r| !rb.contains(r)).take(5).collect();
            let only_b: Vec<_> = rb.iter().filter(|r| !ra.contains(r)).take(5).collect();
            panic!(
                "{strategy}: the recordings differ: plan only {only_a:?}\ndebug only {only_b:?}\n{t}"
            );
        }
        // The debugger's log is there besides: where it paused, and why.
        let r = RecordingReader::open(&b.0).expect("readable");
        let first = stops(&t)[0];
        let line = r
            .latest_string(
                &format!("{strategy}/log/debug"),
                "TextLog:text",
                Some(first as i64),
            )
            .expect("the debugger's log");
        // (the last pause there: a replay may have paused there again)
        assert!(line.starts_with(&format!("paused at {first}")), "{line}");
    }
}

#[test]
fn quit_ends_the_run_and_keeps_the_recordings_partial_name() {
    let (rrd, json) = (tmp("quit.rrd"), tmp("quit.json"));
    let script = tmp("quit-commands.txt");
    std::fs::write(&script.0, "step 5\nquit\n").expect("written");
    let out = nngtl(
        [
            "debug",
            "scenarios/case_study.toml",
            "--strategy",
            "uniform",
            "--seed",
            "1",
            "--record",
        ]
        .iter()
        .map(Path::new)
        .chain([
            rrd.0.as_path(),
            Path::new("--plan-out"),
            json.0.as_path(),
            Path::new("--commands"),
            script.0.as_path(),
        ]),
    );
    let t = succeeded(&out);
    assert!(
        t.contains("quit: the run ends at iteration 5, without a plan"),
        "{t}"
    );
    assert!(!json.0.exists() && !rrd.0.exists(), "{t}");
    let partial = nngtl::recording::partial_path(&rrd.0);
    let md = nngtl::recording::read_metadata(&partial).expect("the partial file reads");
    assert_eq!(md.runs.len(), 1);
    assert!(
        md.runs[0].outcome.is_none(),
        "an interrupted run's: {:?}",
        md.runs[0].outcome
    );
    let again = nngtl([Path::new("reproduce"), partial.as_path()]);
    let again = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.contains("interrupted before this run ended"),
        "{again}"
    );
}

/// The golden transcript: the case study stopped where the first
/// accepting node appears, `why`, the tree, a node, back and goto, and bad
/// input. `NNGTL_BLESS=1` rewrites it.
#[test]
fn the_case_study_transcript_is_the_golden_one() {
    let dir = root().join("tests/debug");
    let out = nngtl([
        "debug",
        "scenarios/case_study.toml",
        "--strategy",
        "biased",
        "--seed",
        "1",
        "--quiet",
        "--commands",
        "tests/debug/case_study.commands",
    ]);
    let t = succeeded(&out);
    let golden = dir.join("case_study.transcript");
    if std::env::var_os("NNGTL_BLESS").is_some() {
        std::fs::write(&golden, &t).expect("blessed");
    }
    let want = std::fs::read_to_string(&golden).expect("the golden transcript");
    assert_eq!(
        t, want,
        "the transcript changed (NNGTL_BLESS=1 rewrites it)"
    );
    // No wall-clock figure in it.
    assert!(!t.contains(" s\n") && !t.contains(" ms"), "{t}");
}

// ---------------------------------------------------------------- a terminal

/// tmux, when it is installed.
fn tmux() -> Option<()> {
    let ok = Process::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: tmux is not installed (the terminal test needs it)");
    }
    ok.then_some(())
}

/// A terminal of its own (a tmux server of this test's, its one pane
/// running nngtl directly; the pane stays when nngtl ends, to be read).
struct Tty {
    socket: String,
}

impl Tty {
    fn start(tag: &str, args: &[&str]) -> Tty {
        let socket = format!("nngtl-debug-{tag}-{}", std::process::id());
        let root = root();
        let status = Process::new("tmux")
            .args([
                "-L",
                &socket,
                "-f",
                "/dev/null",
                "new-session",
                "-d",
                "-s",
                "main",
            ])
            .args(["-x", "220", "-y", "60", "-c"])
            .arg(&root)
            // Through a shell that says how nngtl exited: tmux itself was
            // seen to leave an ended pane process unreaped (a zombie, the
            // pane never "dead") when started from the test harness.
            // (The shell ignores Ctrl-C, which nngtl catches itself.)
            .args([
                "sh",
                "-c",
                "trap '' INT; \"$0\" \"$@\"; echo \"[nngtl exited with status $?]\"",
            ])
            .arg(env!("CARGO_BIN_EXE_nngtl"))
            .args(args)
            .args([";", "set-option", "-g", "remain-on-exit", "on"])
            .status()
            .expect("tmux runs");
        assert!(status.success(), "tmux new-session");
        Tty { socket }
    }

    fn tmux(&self, args: &[&str]) -> String {
        let out = Process::new("tmux")
            .args(["-L", &self.socket])
            .args(args)
            .output()
            .expect("tmux runs");
        assert!(
            out.status.success(),
            "tmux {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.tmux(&["capture-pane", "-p", "-J", "-S", "-3000", "-t", "main"])
    }

    /// Waits until the screen holds `text`; the screen.
    fn wait(&self, text: &str) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(text) {
                return s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "no {text:?} on the screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits until the screen holds `text` `n` times.
    fn wait_count(&self, text: &str, n: usize) {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if s.matches(text).count() >= n {
                return;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "{text:?} not {n} times on the screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits until nngtl ended; its exit status.
    fn exit_status(&self) -> String {
        let marker = "[nngtl exited with status ";
        let screen = self.wait(marker);
        let at = screen.rfind(marker).map_or(0, |i| i + marker.len());
        screen[at..]
            .split(']')
            .next()
            .unwrap_or_default()
            .to_string()
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "main"];
        args.extend_from_slice(keys);
        self.tmux(&args);
    }

    /// Types `text` and Enter.
    fn line(&self, text: &str) {
        self.keys(&["-l", text]);
        self.keys(&["Enter"]);
    }
}

impl Drop for Tty {
    fn drop(&mut self) {
        let _ = Process::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .status();
    }
}

#[test]
fn a_person_at_a_terminal_steps_through_the_tree() {
    if tmux().is_none() {
        return;
    }
    let tty = Tty::start(
        "steps",
        &[
            "debug",
            "scenarios/case_study.toml",
            "--strategy",
            "biased",
            "--seed",
            "1",
            "--quiet",
        ],
    );
    tty.wait("paused at 0: the start");
    tty.wait("(nngtl) ");
    tty.line("break when state accepting");
    tty.wait("breakpoint 1: break when state accepting");
    tty.line("continue");
    tty.wait("paused at 15: node in an accepting state added: #13 (accept_S4) (breakpoint 1)");
    tty.line("why");
    tty.wait("- S-1 · the goal.");
    tty.line("node 13");
    tty.wait("node #13 of the prefix tree");
    tty.line("back 5");
    tty.wait("paused at 10 (replayed from the seed): goto 10");
    tty.line("step");
    tty.wait("paused at 11 (replayed from the seed): step");
    // The breakpoint still holds: the replayed run stops there again.
    tty.line("continue");
    tty.wait_count("paused at 15: node in an accepting state added", 2);
    tty.line("delete 1");
    tty.wait("deleted 1: break when state accepting");
    tty.line("continue");
    tty.wait("the run ended at 15");
    tty.line("continue");
    assert_eq!(tty.exit_status(), "0", "{}", tty.screen());
    assert!(!tty.screen().contains("panicked"));
}

#[test]
fn at_a_terminal_pause_and_ctrl_c_stop_a_running_run_and_a_second_ctrl_c_ends_it() {
    if tmux().is_none() {
        return;
    }
    // A run that goes on for long: refining without end.
    let tty = Tty::start(
        "interrupt",
        &[
            "debug",
            "scenarios/maze.toml",
            "--strategy",
            "uniform",
            "--seed",
            "1",
            "--refine",
            "100000000",
            "--quiet",
        ],
    );
    tty.wait("(nngtl) ");
    tty.line("continue");
    std::thread::sleep(Duration::from_millis(300));
    tty.line("pause");
    tty.wait(": pause typed");
    tty.line("tree");
    tty.wait("the prefix tree, growing");
    tty.line("continue");
    std::thread::sleep(Duration::from_millis(300));
    tty.keys(&["C-c"]);
    tty.wait("interrupted (Ctrl-C; a second one ends the run)");
    tty.keys(&["C-c"]);
    tty.wait("interrupted (Ctrl-C at the prompt): the run ends at iteration");
    assert_eq!(tty.exit_status(), "0", "{}", tty.screen());
    assert!(!tty.screen().contains("panicked"));
}
