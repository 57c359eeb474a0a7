//! The planner end to end: generated scenarios with both strategies, every
//! plan validated by the independent checker; determinism; the shipped
//! scenarios; and the command line's plan / check / error paths.

use std::path::Path;
use std::process::Command;

use nngtl::bench::{run_one, summarize};
use nngtl::check::check_plan;
use nngtl::generate::{SHIPPED_CORPUS, generate};
use nngtl::plan::PlanFile;
use nngtl::planner::observer::{CONTINUE, Flow};
use nngtl::planner::{Budget, NoopObserver, Planner};
use nngtl::problem::Scenario;
use nngtl::problem::config::Neighbours;
use nngtl::problem::problem_of;
use nngtl::sampling::Strategy;
use rand::{Rng, SeedableRng};

mod common;
use common::{fails_with, root, succeeded};

fn shipped(name: &str) -> Scenario {
    Scenario::load(&root().join("scenarios").join(name)).expect("shipped scenario is valid")
}

fn plan_file(
    sc: &Scenario,
    strategy: Strategy,
    seed: u64,
    max_iterations: u64,
    refine: u64,
) -> PlanFile {
    let problem = problem_of(sc, None).expect("problem");
    let mut budget = Budget::from_config(&problem.config);
    budget.max_iterations = max_iterations;
    budget.refine = refine;
    let sampler = strategy.sampler(&problem, None).expect("sampler");
    let mut planner = Planner::new(&problem, sampler, NoopObserver, seed, budget);
    let out = planner
        .run()
        .unwrap_or_else(|e| panic!("{} with {strategy}: {e}", sc.name));
    PlanFile::new(
        &sc.name,
        &sc.formula,
        strategy.name(),
        seed,
        &out.plan,
        &out.stats,
    )
}

/// What [`second_judge`] saw.
#[derive(Debug, Default)]
struct Judged {
    plans: usize,
    mutants_accepted: usize,
    mutants_rejected: usize,
}

/// Judges a checked plan's trace again with the formula's Büchi automaton (a
/// structurally different evaluator than `check`'s lasso evaluator), then two
/// mutants of it (one letter changed) with both; they must agree.
fn second_judge(formula: &str, v: &nngtl::check::Verdict, rng: &mut impl Rng, j: &mut Judged) {
    let f = nngtl::ltl::parse(formula).expect("formula");
    let ba = nngtl::buchi::translate(&f, &nngtl::buchi::TranslateOptions::default())
        .expect("translates");
    // Letters over check's propositions -> letters over the automaton's.
    let remap = |w: &[u64]| -> Vec<u64> {
        w.iter()
            .map(|&l| {
                let mut out = 0u64;
                for (i, p) in v.props.iter().enumerate() {
                    if l >> i & 1 == 1
                        && let Some(k) = ba.props.iter().position(|q| q == p)
                    {
                        out |= 1 << k;
                    }
                }
                out
            })
            .collect()
    };
    assert!(
        ba.accepts_lasso(&remap(&v.prefix_word), &remap(&v.cycle_word)),
        "`{formula}`: check accepted {:?} ({:?})^w, the automaton rejects it",
        v.prefix_trace,
        v.cycle_trace
    );
    j.plans += 1;
    let n = v.props.len();
    for _ in 0..2 {
        let (mut pre, mut cyc) = (v.prefix_word.clone(), v.cycle_word.clone());
        let k = rng.random_range(0..pre.len() + cyc.len());
        let letter = match rng.random_range(0..=n) {
            0 => 0,
            i => 1u64 << (i - 1),
        };
        if k < pre.len() {
            pre[k] = letter;
        } else {
            cyc[k - pre.len()] = letter;
        }
        let by_check = nngtl::ltl::lasso::holds(&f, &v.props, &pre, &cyc).expect("lasso");
        let by_automaton = ba.accepts_lasso(&remap(&pre), &remap(&cyc));
        assert_eq!(
            by_check, by_automaton,
            "`{formula}`: the judges disagree on a mutant {pre:?} ({cyc:?})^w"
        );
        if by_check {
            j.mutants_accepted += 1;
        } else {
            j.mutants_rejected += 1;
        }
    }
}

#[test]
fn generated_scenarios_every_plan_passes_check() {
    let seed = 2024;
    let count = 200;
    let budget = 4000;
    eprintln!("generating {count} scenarios with seed {seed}");
    let scenarios = generate(SHIPPED_CORPUS, count, seed).expect("generate");
    assert_eq!(scenarios.len(), count);
    let mut records = Vec::new();
    let mut judged = Judged::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for (_, sc) in &scenarios {
        for strategy in Strategy::model_free() {
            let rec = run_one(sc, strategy, seed, budget, f64::INFINITY, None);
            if let Some(plan) = &rec.plan {
                match check_plan(&sc.workspace, &sc.formula, plan) {
                    Ok(v) => second_judge(&sc.formula, &v, &mut rng, &mut judged),
                    Err(e) => panic!(
                        "{} ({}) with {strategy}: the planner's plan fails check: {e}\n{}",
                        sc.name,
                        sc.formula,
                        serde_json::to_string(plan).unwrap_or_default()
                    ),
                }
            }
            records.push(rec);
        }
    }
    eprintln!("second judge: {judged:?}");
    // Both judges saw accepted and rejected words, so agreement means something.
    assert!(judged.plans > 300, "{judged:?}");
    assert!(
        judged.mutants_accepted > 50 && judged.mutants_rejected > 50,
        "{judged:?}"
    );
    for strategy in Strategy::model_free() {
        let s = summarize(&records, strategy, None);
        eprintln!(
            "{}: {} of {} runs found a plan within {budget} iterations per tree; {} without; prefix iterations median {} mean {:.1}",
            s.strategy,
            s.found,
            s.runs,
            s.runs - s.found,
            s.iterations.median,
            s.iterations.mean
        );
        for r in records
            .iter()
            .filter(|r| r.strategy == strategy && !r.found)
        {
            eprintln!(
                "  no plan: {} [{}]: {}",
                r.scenario,
                r.formula,
                r.error.as_deref().unwrap_or("")
            );
        }
    }
    let uniform = summarize(&records, Strategy::UNIFORM, None);
    let biased = summarize(&records, Strategy::BIASED, None);
    // Biased sampling exists to find plans faster: it must do at least as well.
    assert!(
        biased.found >= uniform.found,
        "biased {} < uniform {}",
        biased.found,
        uniform.found
    );
    assert!(
        biased.found * 10 >= count * 9,
        "biased found only {} of {count}",
        biased.found
    );
}

#[test]
fn same_scenario_strategy_and_seed_give_the_same_plan() {
    for name in ["case_study.toml", "patrol.toml"] {
        let sc = shipped(name);
        for strategy in Strategy::model_free() {
            let a = plan_file(&sc, strategy, 11, 20_000, 50).without_times();
            let b = plan_file(&sc, strategy, 11, 20_000, 50).without_times();
            assert_eq!(a, b, "{name} with {strategy}");
            let c = plan_file(&sc, strategy, 12, 20_000, 50).without_times();
            assert_ne!(
                a.prefix, c.prefix,
                "{name} with {strategy}: the seed matters"
            );
        }
    }
}

#[test]
fn shipped_scenarios_plan_and_check() {
    for entry in std::fs::read_dir(root().join("scenarios")).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let sc = Scenario::load(&path).expect("valid");
        for strategy in Strategy::model_free() {
            let plan = plan_file(&sc, strategy, 1, 20_000, 0);
            check_plan(&sc.workspace, &sc.formula, &plan)
                .unwrap_or_else(|e| panic!("{}: {strategy}: {e}", path.display()));
        }
    }
}

#[test]
fn patrol_needs_a_real_suffix_cycle() {
    let sc = shipped("patrol.toml");
    let plan = plan_file(&sc, Strategy::BIASED, 5, 20_000, 0);
    assert!(
        plan.suffix.len() >= 3,
        "a cycle through l1 and l2: {:?}",
        plan.suffix
    );
    assert!(
        plan.cost.suffix > 0.5,
        "around the wall: {}",
        plan.cost.suffix
    );
}

#[test]
fn case_study_refinement_prefers_l2_then_l3() {
    let sc = shipped("case_study.toml");
    let plan = plan_file(&sc, Strategy::BIASED, 3, 20_000, 2000);
    // The order in which the prefix first enters l2 and l3.
    let ws = &sc.workspace;
    let first = |label: &str| {
        plan.prefix.iter().position(|p| {
            ws.region_at(&nngtl::workspace::Point::new(p[0], p[1]))
                .is_some_and(|r| ws.regions[r].label == label)
        })
    };
    let (l2, l3) = (first("l2"), first("l3"));
    assert!(
        l2.is_some() && l3.is_some(),
        "visits both: {:?}",
        plan.prefix
    );
    assert!(
        l2 < l3,
        "the refined plan goes to l2 first (the shorter order): {:?}",
        plan.prefix
    );
}

fn nngtl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nngtl"))
}

/// `nngtl plan SCENARIO --automaton HOA [EXTRA...]`.
fn plan_with_automaton(sc: &Path, hoa: &Path, extra: &[&std::ffi::OsStr]) -> std::process::Output {
    nngtl()
        .arg("plan")
        .arg(sc)
        .arg("--automaton")
        .arg(hoa)
        .args(extra)
        .output()
        .expect("run")
}

fn tmp(name: &str) -> common::ScratchFile {
    common::ScratchFile::new("planner-test", name)
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write");
}

#[test]
fn cli_plan_then_check() {
    let plan = tmp("case.json");
    let out = nngtl()
        .args([
            "plan",
            "scenarios/case_study.toml",
            "--strategy",
            "biased",
            "--seed",
            "4",
            "--plan-out",
        ])
        .arg(&plan)
        .current_dir(root())
        .output()
        .expect("run");
    succeeded(&out);
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        summary.contains("prefix:") && summary.contains("iterations"),
        "{summary}"
    );
    let check = nngtl()
        .args(["check", "scenarios/case_study.toml"])
        .arg(&plan)
        .current_dir(root())
        .output()
        .expect("run");
    succeeded(&check);
    // A tampered plan is refused with the reason.
    let text = std::fs::read_to_string(&plan).expect("plan");
    let mut file: PlanFile = serde_json::from_str(&text).expect("json");
    file.prefix.truncate(1);
    file.suffix = vec![file.prefix[0]];
    file.cost.prefix = 0.0;
    file.cost.suffix = 0.0;
    file.cost.total = 0.0;
    let bad = tmp("bad.json");
    write(&bad, &serde_json::to_string(&file).expect("json"));
    let check = nngtl()
        .args(["check", "scenarios/case_study.toml"])
        .arg(&bad)
        .current_dir(root())
        .output()
        .expect("run");
    assert!(!check.status.success());
    let err = String::from_utf8_lossy(&check.stderr);
    assert!(err.contains("does not satisfy the formula"), "{err}");
}

/// `--max-total-iterations` is a budget: a cap that comes after a plan was
/// found (here in the suffix tree, which has its goal and is refining)
/// ends the run with that plan, exit 0, the plan file saying why; a cap
/// before any plan is a clear failure.
#[test]
fn cli_a_cap_after_a_plan_returns_it() {
    let run = |cap: &str, plan: &Path| {
        nngtl()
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
                "--plan-out",
            ])
            .arg(plan)
            .current_dir(root())
            .output()
            .expect("run")
    };
    let plan = tmp("capped.json");
    let summary = succeeded(&run("2200", &plan));
    assert!(
        summary.contains("stopped early: the run's cap of 2200"),
        "{summary}"
    );
    let file: PlanFile =
        serde_json::from_str(&std::fs::read_to_string(&plan).expect("plan")).expect("json");
    assert_eq!(file.stats.total_iterations, 2200);
    assert_eq!(
        file.stats.stopped,
        Some(nngtl::planner::StopReason::TotalIterations { cap: 2200 })
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).expect("plan")).expect("json");
    assert_eq!(
        json["stats"]["stopped"]["kind"], "total-iterations",
        "{json}"
    );
    succeeded(
        &nngtl()
            .args(["check", "scenarios/patrol.toml"])
            .arg(&plan)
            .current_dir(root())
            .output()
            .expect("run"),
    );
    // The uncapped run's plan file has no `stopped`.
    let full = tmp("uncapped.json");
    succeeded(&run("1000000", &full));
    let text = std::fs::read_to_string(&full).expect("plan");
    assert!(!text.contains("stopped"), "{text}");
    // Capped while the prefix tree refines: no suffix yet, no plan.
    let none = tmp("capped-early.json");
    let _ = std::fs::remove_file(&none);
    fails_with(&run("1000", &none), &["cap of 1000 iterations"]);
    assert!(!none.exists(), "no plan file for a run without a plan");
}

#[test]
fn cli_unsatisfiable_task_fails_clearly() {
    let sc = tmp("unsat.toml");
    write(
        &sc,
        r#"formula = "<> l1 && [] !l1"
[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.1, 0.1]
[[workspace.regions]]
label = "l1"
polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]
"#,
    );
    let out = nngtl().arg("plan").arg(&sc).output().expect("run");
    fails_with(&out, &["unsatisfiable"]);
}

#[test]
fn cli_budget_exhausted_and_bad_formula_fail_clearly() {
    // l1 is walled in: no plan can exist, the budget runs out.
    let sc = tmp("walled.toml");
    write(&sc, nngtl::bench::WALLED_SCENARIO);
    let out = nngtl()
        .arg("plan")
        .arg(&sc)
        .args(["--max-iterations", "300"])
        .output()
        .expect("run");
    // The library's message, and the CLI's hint.
    fails_with(
        &out,
        &[
            "no feasible prefix within 300 iterations",
            "raise --max-iterations",
        ],
    );
    let bad = tmp("badformula.toml");
    write(
        &bad,
        &std::fs::read_to_string(&sc)
            .expect("read")
            .replace("<> l1", "<> (l1"),
    );
    let out = nngtl().arg("plan").arg(&bad).output().expect("run");
    fails_with(&out, &["badformula.toml", "^"]);
}

#[test]
fn shipped_recordings_reproduce() {
    for name in [
        "case_study_biased.rrd",
        "case_study_compare.rrd",
        "patrol_compare.rrd",
        "corridor_compare.rrd",
    ] {
        let out = nngtl()
            .arg("reproduce")
            .arg(root().join("recordings").join(name))
            .output()
            .expect("run");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("same plan"), "{name}: {text}");
    }
}

#[test]
fn cli_compare_record_reproduce_render() {
    let rrd = tmp("maze.rrd");
    let out = nngtl()
        .args([
            "compare",
            "scenarios/maze.toml",
            "--strategies",
            "uniform,biased",
            "--seed",
            "2",
            "--record",
        ])
        .arg(&rrd)
        .current_dir(root())
        .output()
        .expect("run");
    succeeded(&out);
    assert!(rrd.exists() && !nngtl::recording::partial_path(&rrd).exists());
    let out = nngtl().arg("reproduce").arg(&rrd).output().expect("run");
    let text = succeeded(&out);
    assert_eq!(text.matches("same plan").count(), 2, "{text}");
    let png = tmp("maze.png");
    let out = nngtl()
        .arg("render")
        .arg(&rrd)
        .arg("--png")
        .arg(&png)
        .output()
        .expect("run");
    succeeded(&out);
    let img = image::open(&png).expect("a PNG");
    assert!(img.width() > 100 && img.height() > 100);
    // A file that is not a recording is refused clearly.
    let junk = tmp("junk.rrd");
    write(&junk, "not a recording");
    let out = nngtl().arg("reproduce").arg(&junk).output().expect("run");
    fails_with(&out, &["junk.rrd"]);
}

/// Whether a recording file ends with Rerun's footer: its stream footer's
/// magic (`RRF2FOOT`) followed by the entry count, at the very end.
fn has_rrd_footer(path: &Path) -> bool {
    let bytes = std::fs::read(path).expect("read recording");
    let tail = &bytes[bytes.len().saturating_sub(16)..];
    tail.windows(8).any(|w| w == b"RRF2FOOT")
}

/// `--record-index`: `always` ends the file with the chunk index, `never`
/// leaves it out, `auto` keeps it for a short run and drops it, saying so,
/// when the announced cap is above 200,000 iterations or there is none
/// (unlimited suffix trees, no `--max-total-iterations`); every file
/// reproduces its plan.
#[test]
fn cli_record_index_writes_or_skips_the_footer() {
    // The case study with no limit on its suffix trees: no bound to announce.
    let unbounded = tmp("case-unbounded.toml");
    let text = std::fs::read_to_string(root().join("scenarios/case_study.toml")).expect("read");
    write(
        &unbounded,
        &format!("{text}\n[planner]\nmax_suffix_trees = 0\n"),
    );
    let case = root().join("scenarios/case_study.toml");
    let cases: [(&str, &Path, &[&str], bool); 6] = [
        ("always", &case, &["--record-index", "always"], true),
        ("never", &case, &["--record-index", "never"], false),
        ("auto-short", &case, &[], true),
        ("auto-long", &case, &["--max-iterations", "300000"], false),
        ("auto-unbounded", &unbounded, &[], false),
        (
            "auto-unbounded-capped",
            &unbounded,
            &["--max-total-iterations", "50000"],
            true,
        ),
    ];
    for (name, scenario, extra, footer) in cases {
        let rrd = tmp(&format!("index-{name}.rrd"));
        let out = nngtl()
            .arg("plan")
            .arg(scenario)
            .args(["--strategy", "biased", "--seed", "3"])
            .args(extra)
            .arg("--record")
            .arg(&rrd)
            .current_dir(root())
            .output()
            .expect("run");
        succeeded(&out);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(has_rrd_footer(&rrd), footer, "{name}: {stderr}");
        assert_eq!(
            stderr.contains("without its chunk index"),
            name == "auto-long" || name == "auto-unbounded",
            "{name}: {stderr}"
        );
        let out = nngtl().arg("reproduce").arg(&rrd).output().expect("run");
        let text = succeeded(&out);
        assert!(text.contains("same plan"), "{name}: {text}");
    }
}

#[test]
fn cli_generate_is_deterministic_and_valid() {
    let a = tmp("gen-a");
    let b = tmp("gen-b");
    for dir in [&a, &b] {
        let out = nngtl()
            .arg("generate")
            .arg(dir)
            .args(["--count", "5", "--seed", "9"])
            .output()
            .expect("run");
        succeeded(&out);
    }
    let mut names: Vec<_> = std::fs::read_dir(&a)
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 5);
    for n in &names {
        let ta = std::fs::read_to_string(a.join(n)).expect("a");
        let tb = std::fs::read_to_string(b.join(n)).expect("b");
        assert_eq!(ta, tb, "{n:?}");
        let sc = Scenario::load(&a.join(n)).expect("a generated scenario is valid");
        problem_of(&sc, None).expect("and plannable");
    }
}

#[test]
fn cli_nba_formats_and_errors() {
    let f = "[]<> l1 && (!l1 U l2) && <> l3";
    for format in ["text", "hoa", "dot", "json"] {
        let out = nngtl()
            .args(["nba", f, "--exclusive", "--format", format])
            .output()
            .expect("run");
        assert!(
            out.status.success(),
            "{format}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        match format {
            "hoa" => {
                let aut = nngtl::buchi::hoa::parse(&text).expect("our HOA reads back");
                assert!(aut.num_states() <= 5, "{text}");
            }
            "dot" => assert!(text.starts_with("digraph"), "{text}"),
            "json" => {
                serde_json::from_str::<serde_json::Value>(&text).expect("valid JSON");
            }
            _ => assert!(text.contains("accept"), "{text}"),
        }
    }
    for (bad, needle) in [
        ("a U X b", "stutter"),
        ("(a U b", "^"),
        ("a &&", "^"),
        ("", "empty"),
    ] {
        let out = nngtl().args(["nba", bad]).output().expect("run");
        assert!(!out.status.success(), "{bad:?} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{bad:?}: {err}"
        );
    }
}

#[test]
fn planner_parameters_out_of_range_are_refused() {
    let base = std::fs::read_to_string(root().join("scenarios/case_study.toml")).expect("read");
    // The planner's own keys: refused when the scenario is read.
    for (line, key) in [
        ("lambda = -0.1", "planner.lambda"),
        ("step_size = 0.0", "planner.step_size"),
    ] {
        let text = format!("{base}\n[planner]\n{line}\n");
        let err = Scenario::from_toml_str(&text, "bad.toml").expect_err(line);
        let msg = err.to_string();
        assert!(
            msg.contains("bad.toml") && msg.contains(key) && msg.contains("out of range"),
            "{line}: {msg}"
        );
    }
    // A strategy's keys: refused by the command line before it plans,
    // whether in their own table or (deprecated) in [planner], naming the
    // file, the table and the key, whichever strategy runs.
    for (table, line, key, needle) in [
        (
            "sampler.biased",
            "p_closest = 1.5",
            "[sampler.biased] p_closest",
            "not in [0, 1]",
        ),
        (
            "planner",
            "p_closest = 1.5",
            "[sampler.biased] p_closest",
            "not in [0, 1]",
        ),
        (
            "planner",
            "y_rand = nan",
            "[sampler.biased] y_rand",
            "not in [0, 1]",
        ),
        (
            "sampler.biased",
            "distance_sd = inf",
            "[sampler.biased] distance_sd",
            "finite",
        ),
        (
            "sampler.nn",
            "heat_power = 0.0",
            "[sampler.nn] heat_power",
            "(0, 16]",
        ),
        (
            "planner",
            "heat_power = 17.0",
            "[sampler.nn] heat_power",
            "(0, 16]",
        ),
        (
            "sampler.nn",
            "alpah = 0.5",
            "[sampler.nn]",
            "unknown field `alpah`",
        ),
        (
            "sampler.biasd",
            "p_closest = 0.5",
            "[sampler.biasd]",
            "no strategy reads",
        ),
    ] {
        let path = tmp(&format!(
            "bad-{}.toml",
            line.split(' ').next().unwrap_or("x")
        ));
        std::fs::write(&path, format!("{base}\n[{table}]\n{line}\n")).expect("write");
        let out = nngtl()
            .args([
                "plan",
                path.to_str().expect("utf-8"),
                "--strategy",
                "uniform",
            ])
            .output()
            .expect("run");
        let p = path.display().to_string();
        fails_with(&out, &[&p, key, needle]);
    }
}

#[test]
fn check_refuses_bad_lambda_and_missing_stats_is_fine() {
    let sc = shipped("case_study.toml");
    let mut plan = plan_file(&sc, Strategy::BIASED, 1, 20_000, 0);
    let mut json: serde_json::Value = serde_json::to_value(&plan).expect("json");
    json.as_object_mut().expect("object").remove("stats");
    let reread: PlanFile = serde_json::from_value(json).expect("stats are optional");
    check_plan(&sc.workspace, &sc.formula, &reread).expect("valid without stats");
    plan.cost.lambda = 1e308;
    let err = check_plan(&sc.workspace, &sc.formula, &plan).expect_err("lambda");
    assert!(err.to_string().contains("lambda"), "{err}");
}

#[test]
fn cli_plan_with_an_automaton_from_hoa() {
    let sc = root().join("scenarios/case_study.toml");
    let out = nngtl()
        .args(["nba", "[]<> l1 && (!l1 U l2) && <> l3", "--format", "hoa"])
        .output()
        .expect("run");
    assert!(out.status.success());
    let hoa = tmp("case.hoa");
    std::fs::write(&hoa, &out.stdout).expect("write");
    let plan = tmp("case-hoa.json");
    let out = plan_with_automaton(&sc, &hoa, &["--plan-out".as_ref(), plan.as_os_str()]);
    succeeded(&out);
    let check = nngtl()
        .arg("check")
        .arg(&sc)
        .arg(&plan)
        .output()
        .expect("run");
    succeeded(&check);
    // An automaton over a proposition the scenario lacks is refused, naming it.
    let out = nngtl()
        .args(["nba", "F zz", "--format", "hoa"])
        .output()
        .expect("run");
    std::fs::write(&hoa, &out.stdout).expect("write");
    let out = plan_with_automaton(&sc, &hoa, &[]);
    fails_with(&out, &["zz"]);
    // A file that is not HOA is refused with its name.
    std::fs::write(&hoa, "HOA: v2\n--BODY--\n").expect("write");
    let out = plan_with_automaton(&sc, &hoa, &[]);
    fails_with(&out, &["case.hoa"]);
    // An automaton of another formula over the scenario's propositions: the
    // planner meets it, but the plan is checked against the scenario's
    // formula and refused, naming both; no plan file is written.
    let out = nngtl()
        .args(["nba", "F l2", "--format", "hoa"])
        .output()
        .expect("run");
    std::fs::write(&hoa, &out.stdout).expect("write");
    let wrong_plan = tmp("case-wrong.json");
    let out = plan_with_automaton(&sc, &hoa, &["--plan-out".as_ref(), wrong_plan.as_os_str()]);
    fails_with(&out, &["case.hoa", "[]<> l1 && (!l1 U l2) && <> l3"]);
    assert!(!wrong_plan.exists(), "no plan file for a rejected plan");
    // The size cap holds while reading: a huge `States:` is refused at once.
    std::fs::write(
        &hoa,
        "HOA: v1\nStates: 99999999\nStart: 0\nAP: 1 \"l1\"\nAcceptance: 1 Inf(0)\n--BODY--\n--END--\n",
    )
    .expect("write");
    let out = plan_with_automaton(&sc, &hoa, &[]);
    fails_with(&out, &["line 2", "10000"]);
}

#[test]
fn unbacked_propositions_are_refused_unless_allowed() {
    let base = std::fs::read_to_string(root().join("scenarios/corridor.toml")).expect("read");
    let text = base.replace("<> l1 && [] !l2", "<> l1 && [] !l9");
    let sc = Scenario::from_toml_str(&text, "unbacked.toml").expect("valid file");
    let err = problem_of(&sc, None)
        .expect_err("l9 has no region")
        .to_string();
    assert!(
        err.contains("l9") && err.contains("allow_unbacked"),
        "{err}"
    );
    let text = format!("{text}\n[planner]\nallow_unbacked = true\n");
    let sc = Scenario::from_toml_str(&text, "allowed.toml").expect("valid file");
    let plan = plan_file(&sc, Strategy::BIASED, 1, 20_000, 0);
    check_plan(&sc.workspace, &sc.formula, &plan).expect("l9 is never true: the plan is valid");
}

/// Checks the growing tree after every iteration against a fresh
/// recomputation from the problem (never the tree's own bookkeeping): each
/// node's label is its point's, its state a successor of its parent's for the
/// parent's label, its segment allowed (or of length 0: the stutter closure),
/// its cost its parent's plus the edge length, and no parent chain loops.
struct InvariantProbe<'p> {
    problem: &'p nngtl::problem::Problem,
    iterations: u64,
    nodes_checked: u64,
    stutter_edges: u64,
    rewired: u64,
}

impl nngtl::planner::Observer for InvariantProbe<'_> {
    fn rewired(&mut self, _ev: &nngtl::planner::observer::Rewired) -> Flow {
        self.rewired += 1;
        CONTINUE
    }

    fn iteration_done(&mut self, ev: &nngtl::planner::observer::IterationDone) -> Flow {
        self.iterations += 1;
        let p = self.problem;
        let nodes = ev.tree.nodes();
        let n = nodes.len();
        let mut fresh: Vec<Option<f64>> = vec![None; n];
        fresh[0] = Some(0.0);
        assert!(nodes[0].parent.is_none() && nodes[0].cost == 0.0, "root");
        for i in 0..n {
            let node = &nodes[i];
            assert_eq!(node.letter, p.letter_at(&node.point), "node {i}: label");
            // Walk up to the first node with a fresh cost; no more than n steps.
            let mut chain = vec![i];
            while fresh[*chain.last().expect("non-empty")].is_none() {
                let at = *chain.last().expect("non-empty");
                let parent = nodes[at].parent.expect("only the root has no parent");
                chain.push(parent);
                assert!(chain.len() <= n + 1, "node {i}: its parent chain loops");
            }
            let mut cost = fresh[*chain.last().expect("non-empty")].expect("fresh");
            for w in chain.windows(2).rev() {
                let (child, parent) = (&nodes[w[0]], &nodes[w[1]]);
                cost += (child.point - parent.point).norm();
                fresh[w[0]] = Some(cost);
            }
            if let Some(pid) = node.parent {
                let parent = &nodes[pid];
                assert!(
                    p.automaton
                        .has_transition(parent.state, parent.letter, node.state),
                    "node {i}: no transition {} -{}-> {}",
                    parent.state,
                    parent.letter,
                    node.state
                );
                if parent.point == node.point {
                    self.stutter_edges += 1;
                } else {
                    assert!(
                        p.segment_ok(&parent.point, &node.point),
                        "node {i}: its segment breaks the transition rule"
                    );
                }
                let f = fresh[i].expect("computed");
                assert!(
                    (node.cost - f).abs() <= 1e-9 * (1.0 + f),
                    "node {i}: cost {} but the path from the root is {f}",
                    node.cost
                );
            }
            self.nodes_checked += 1;
        }
        CONTINUE
    }
}

#[test]
fn tree_invariants_hold_after_every_iteration() {
    let scenarios = generate(SHIPPED_CORPUS, 12, 77).expect("generate");
    let mut total = (0u64, 0u64, 0u64, 0u64);
    for (_, sc) in &scenarios {
        let problem = problem_of(sc, None).expect("problem");
        for strategy in Strategy::model_free() {
            let probe = InvariantProbe {
                problem: &problem,
                iterations: 0,
                nodes_checked: 0,
                stutter_edges: 0,
                rewired: 0,
            };
            let budget = Budget {
                max_iterations: 600,
                refine: 300,
                max_suffix_trees: 2,
            };
            let sampler = strategy.sampler(&problem, None).expect("sampler");
            let mut planner = Planner::new(&problem, sampler, probe, 3, budget);
            let _ = planner.run();
            let probe = planner.into_observer();
            total.0 += probe.iterations;
            total.1 += probe.nodes_checked;
            total.2 += probe.stutter_edges;
            total.3 += probe.rewired;
        }
    }
    eprintln!(
        "invariants: {} iterations, {} node checks, {} stutter edges seen, {} rewirings",
        total.0, total.1, total.2, total.3
    );
    // The runs exercised what the invariants are about.
    assert!(total.0 > 5_000 && total.2 > 0 && total.3 > 100, "{total:?}");
}

/// Checks every extension against a brute force over the whole tree (not
/// the spatial index): each new node reached from a node at another point
/// has the cheapest valid parent among the tree's nodes within the near
/// radius (or the nearest node), ties to the lower id, and after the
/// iteration no such near node is dearer than a new node that moves to its
/// state, plus the segment between them.
#[derive(Default)]
struct RrtStarProbe {
    /// Before the iteration: the tree's nodes (point, state, letter, cost,
    /// has a parent), their parents, and the new point.
    before: Vec<(nngtl::workspace::Point, usize, usize, f64, bool)>,
    before_parent: Vec<Option<usize>>,
    x_new: Option<nngtl::workspace::Point>,
    nearest: usize,
    /// The new nodes as created: id, state, cost, parent.
    added: Vec<(usize, usize, f64, usize)>,
    /// The iteration's rewirings, in order: node, new parent, new cost, old cost.
    rewired: Vec<(usize, usize, f64, f64)>,
    parents_checked: u64,
    pairs_checked: u64,
    /// New nodes that got cheaper in their own iteration before their
    /// rewiring turn (an earlier new node rewired one of their ancestors).
    cheapened: u64,
    /// Whether the growing tree had a goal before this iteration, and
    /// whether it has one now.
    refining: bool,
    goal_seen: bool,
    /// Iterations checked with the k-nearest rule.
    k_nearest_checked: u64,
}

impl RrtStarProbe {
    fn check(&mut self, p: &nngtl::problem::Problem, tree: &nngtl::tree::Tree) {
        let Some(x) = self.x_new else { return };
        let aut = &p.automaton;
        let letter = p.letter_at(&x);
        let r2 = match p.config.neighbours {
            Neighbours::KNearest if self.refining => {
                // The k-th smallest squared distance over the whole tree,
                // at most a step.
                let mut d2: Vec<f64> = self
                    .before
                    .iter()
                    .map(|b| (b.0 - x).norm_squared())
                    .collect();
                d2.sort_by(f64::total_cmp);
                let k = p.near_count(self.before.len()).min(d2.len());
                d2[k - 1].min(p.step() * p.step())
            }
            Neighbours::Radius | Neighbours::KNearest => {
                let r = p.near_radius(self.before.len());
                r * r
            }
        };
        let near: Vec<usize> = (0..self.before.len())
            .filter(|&k| k == self.nearest || (self.before[k].0 - x).norm_squared() <= r2)
            .collect();
        // The cheapest parent per state, brute force.
        let mut best: Vec<Option<(f64, usize)>> = vec![None; aut.num_states()];
        for &k in &near {
            let (pt, q, l, cost, _) = self.before[k];
            let d = (pt - x).norm();
            if d <= 0.0 || !p.segment_ok(&pt, &x) {
                continue;
            }
            for &q2 in aut.successors(q, l) {
                let c = cost + d;
                if best[q2].is_none_or(|(bc, bid)| c < bc || (c == bc && k < bid)) {
                    best[q2] = Some((c, k));
                }
            }
        }
        for &(id, q, cost, parent) in &self.added {
            if parent < self.before.len() {
                let (c, k) = best[q].expect("a new node from an old parent has a candidate");
                assert!(
                    parent == k && cost == c,
                    "node {id} (state {q}): parent {parent} at {cost}, brute force {k} at {c}"
                );
                self.parents_checked += 1;
            } else {
                // Reached by re-reading the label at the new point: never
                // dearer than its cheapest parent elsewhere.
                assert!(
                    best[q].is_none_or(|(c, _)| cost <= c),
                    "node {id}: stutter copy dearer"
                );
            }
        }
        // The rewirings replayed on a copy of the tree, new node by new node
        // (the planner's order): each new node's cost when its turn came.
        let n = tree.len();
        let mut parent: Vec<Option<usize>> = self.before_parent.clone();
        let mut cost: Vec<f64> = self.before.iter().map(|b| b.3).collect();
        parent.resize(n, None);
        cost.resize(n, f64::NAN);
        for &(id, _, c, par) in &self.added {
            parent[id] = Some(par);
            cost[id] = c;
        }
        let mut turn_cost = Vec::with_capacity(self.added.len());
        let mut events = self.rewired.iter().peekable();
        for &(id, _, created, _) in &self.added {
            turn_cost.push(cost[id]);
            if cost[id] < created {
                self.cheapened += 1;
            }
            while let Some(&&(node, new_parent, new_cost, old_cost)) = events.peek() {
                if new_parent != id {
                    break;
                }
                events.next();
                assert!(
                    (cost[node] - old_cost).abs() <= 1e-12 * (1.0 + old_cost.abs()),
                    "rewired node {node}: replayed cost {} but the event says {old_cost}",
                    cost[node]
                );
                let delta = cost[node] - new_cost;
                cost[node] = new_cost;
                parent[node] = Some(new_parent);
                // Every node below `node` drops by the same amount.
                for k in 0..n {
                    let (mut a, mut steps) = (parent[k], 0);
                    while let Some(x) = a {
                        if x == node {
                            cost[k] -= delta;
                            break;
                        }
                        steps += 1;
                        assert!(steps <= n, "node {k}: its parent chain loops");
                        a = parent[x];
                    }
                }
            }
        }
        assert!(
            events.next().is_none(),
            "a rewiring to a node that is not new"
        );
        for (k, &c) in cost.iter().enumerate() {
            let t = tree.node(k).cost;
            assert!(
                (c - t).abs() <= 1e-9 * (1.0 + t.abs()),
                "node {k}: replayed {c}, tree {t}"
            );
        }
        // No near node is left that a new node, at its cost when its turn
        // came, would make cheaper.
        for (&(id, qa, _, _), &ca) in self.added.iter().zip(&turn_cost) {
            for &k in &near {
                let (pt, q, _, _, has_parent) = self.before[k];
                let d = (pt - x).norm();
                let now = tree.node(k).cost;
                if !has_parent
                    || d <= 0.0
                    || !aut.has_transition(qa, letter, q)
                    || !p.segment_ok(&pt, &x)
                {
                    continue;
                }
                assert!(
                    now <= ca + d + 1e-9 * (1.0 + now.abs()),
                    "near node {k} costs {now}, through new node {id} it would cost {}",
                    ca + d
                );
                self.pairs_checked += 1;
            }
        }
    }
}

struct RrtStarCheck<'p> {
    problem: &'p nngtl::problem::Problem,
    probe: RrtStarProbe,
}

impl nngtl::planner::Observer for RrtStarCheck<'_> {
    fn sampled(&mut self, ev: &nngtl::planner::observer::Sampled<'_>) -> Flow {
        let b = &mut self.probe;
        b.before.clear();
        b.before.extend(
            ev.tree
                .nodes()
                .iter()
                .map(|n| (n.point, n.state, n.letter, n.cost, n.parent.is_some())),
        );
        b.before_parent.clear();
        b.before_parent
            .extend(ev.tree.nodes().iter().map(|n| n.parent));
        b.x_new = ev.x_new;
        b.nearest = ev.nearest;
        b.added.clear();
        b.rewired.clear();
        b.refining = b.goal_seen;
        if b.refining && self.problem.config.neighbours == Neighbours::KNearest {
            b.k_nearest_checked += 1;
        }
        CONTINUE
    }

    fn tree_started(&mut self, ev: &nngtl::planner::observer::TreeStarted<'_>) -> Flow {
        if !ev.resumed {
            self.probe.goal_seen = false;
        }
        CONTINUE
    }

    fn goal_found(&mut self, _: &nngtl::planner::observer::GoalFound) -> Flow {
        self.probe.goal_seen = true;
        CONTINUE
    }

    fn rewired(&mut self, ev: &nngtl::planner::observer::Rewired) -> Flow {
        self.probe
            .rewired
            .push((ev.node, ev.new_parent, ev.new_cost, ev.old_cost));
        CONTINUE
    }

    fn node_added(&mut self, ev: &nngtl::planner::observer::NodeAdded<'_>) -> Flow {
        let n = ev.node;
        let parent = n.parent.expect("a new node has a parent");
        self.probe.added.push((ev.id, n.state, n.cost, parent));
        CONTINUE
    }

    fn iteration_done(&mut self, ev: &nngtl::planner::observer::IterationDone) -> Flow {
        self.probe.check(self.problem, ev.tree);
        CONTINUE
    }
}

#[test]
fn extensions_choose_parents_and_rewire_as_a_brute_force_does() {
    let mut scenarios = generate(SHIPPED_CORPUS, 30, 91).expect("generate");
    scenarios.push(("patrol".into(), shipped("patrol.toml")));
    let total = brute_force_runs(&scenarios, Neighbours::Radius);
    assert!(total.0 > 5_000 && total.1 > 50_000, "{total:?}");
}

/// The same with `neighbours = "k-nearest"`: once a tree has a goal, the
/// near set is the nodes within the k-th smallest distance (at most a
/// step), found by the index's ring search; checked against a sort of the
/// whole tree's distances (and the radius before the first goal).
#[test]
fn k_nearest_extensions_choose_parents_and_rewire_as_a_brute_force_does() {
    let mut scenarios = generate(SHIPPED_CORPUS, 10, 92).expect("generate");
    scenarios.push(("patrol".into(), shipped("patrol.toml")));
    let total = brute_force_runs(&scenarios, Neighbours::KNearest);
    assert!(
        total.0 > 2_000 && total.1 > 5_000 && total.3 > 10_000,
        "{total:?}"
    );
}

/// Runs every model-free strategy on each scenario with the brute-force
/// check; the totals of parents, rewiring pairs and cheapened new nodes.
fn brute_force_runs(
    scenarios: &[(String, Scenario)],
    neighbours: Neighbours,
) -> (u64, u64, u64, u64) {
    let mut total = (0u64, 0u64, 0u64, 0u64);
    for (_, sc) in scenarios {
        let mut problem = problem_of(sc, None).expect("problem");
        problem.config.neighbours = neighbours;
        for strategy in Strategy::model_free() {
            let check = RrtStarCheck {
                problem: &problem,
                probe: RrtStarProbe::default(),
            };
            let budget = Budget {
                max_iterations: 800,
                refine: 1500,
                max_suffix_trees: 2,
            };
            let sampler = strategy.sampler(&problem, None).expect("sampler");
            let mut planner = Planner::new(&problem, sampler, check, 5, budget);
            let _ = planner.run();
            let probe = planner.into_observer().probe;
            total.0 += probe.parents_checked;
            total.1 += probe.pairs_checked;
            total.2 += probe.cheapened;
            total.3 += probe.k_nearest_checked;
        }
    }
    eprintln!(
        "brute force ({neighbours:?}): {} parents, {} rewiring pairs checked, {} new nodes cheaper by their turn, {} iterations with the k nearest",
        total.0, total.1, total.2, total.3
    );
    total
}

/// Counts what a run with failing suffix trees does.
#[derive(Default)]
struct ResumeProbe {
    resumed: u64,
    suffix_trees: u64,
    prefix_goals_after_resume: u64,
    in_resumed_prefix: bool,
    prefix_iterations: u64,
}

impl nngtl::planner::Observer for ResumeProbe {
    fn tree_started(&mut self, ev: &nngtl::planner::observer::TreeStarted<'_>) -> Flow {
        match ev.phase {
            nngtl::tree::Phase::Prefix if ev.resumed => {
                self.resumed += 1;
                self.in_resumed_prefix = true;
                assert!(ev.tree.len() > 1, "a resumed tree comes with its nodes");
            }
            nngtl::tree::Phase::Prefix => {}
            nngtl::tree::Phase::Suffix(_) => {
                self.suffix_trees += 1;
                self.in_resumed_prefix = false;
            }
        }
        CONTINUE
    }
    fn goal_found(&mut self, ev: &nngtl::planner::observer::GoalFound) -> Flow {
        if self.in_resumed_prefix && ev.phase == nngtl::tree::Phase::Prefix {
            self.prefix_goals_after_resume += 1;
        }
        CONTINUE
    }
    fn iteration_done(&mut self, ev: &nngtl::planner::observer::IterationDone) -> Flow {
        if ev.phase == nngtl::tree::Phase::Prefix {
            self.prefix_iterations += 1;
        }
        CONTINUE
    }
}

#[test]
fn failed_suffixes_resume_the_prefix_tree() {
    // The patrol's suffix needs a real cycle around a wall; with 150
    // iterations per tree most suffix trees fail, and the prefix tree must
    // then grow on for further goals instead of giving up.
    let sc = shipped("patrol.toml");
    let problem = problem_of(&sc, None).expect("problem");
    let mut resumed_runs = 0;
    for seed in 0..6 {
        let budget = Budget {
            max_iterations: 150,
            refine: 0,
            max_suffix_trees: 0,
        };
        let sampler = Strategy::UNIFORM.sampler(&problem, None).expect("sampler");
        let mut planner = Planner::new(&problem, sampler, ResumeProbe::default(), seed, budget);
        let out = planner.run();
        let probe = planner.into_observer();
        if probe.resumed > 0 {
            resumed_runs += 1;
            assert!(probe.suffix_trees >= 2, "seed {seed}: a suffix per goal");
            // It resumed only with budget left, and found another goal each time
            // (or used the prefix budget up).
            assert!(
                probe.prefix_goals_after_resume >= 1 || probe.prefix_iterations >= 150,
                "seed {seed}"
            );
        }
        match out {
            Ok(o) => {
                let file = PlanFile::new(&sc.name, &sc.formula, "uniform", seed, &o.plan, &o.stats);
                check_plan(&sc.workspace, &sc.formula, &file).expect("valid plan");
            }
            // Giving up only once the prefix budget is spent.
            Err(e) => {
                assert!(probe.prefix_iterations >= 150, "seed {seed}: {e}");
            }
        }
    }
    assert!(resumed_runs > 0, "no run needed a resumed prefix tree");
}

/// Keeps a copy of the prefix tree at a given iteration.
struct TreeAt {
    at: u64,
    tree: Option<nngtl::tree::Tree>,
}

impl nngtl::planner::Observer for TreeAt {
    fn iteration_done(&mut self, ev: &nngtl::planner::observer::IterationDone) -> Flow {
        if ev.phase == nngtl::tree::Phase::Prefix && ev.iteration == self.at {
            self.tree = Some(ev.tree.clone());
        }
        CONTINUE
    }
}

#[test]
fn each_biased_step_does_what_the_paper_says() {
    use nngtl::buchi::UNREACHABLE;
    use nngtl::sampling::{BiasedDecision, BiasedSampler, SampleContext, Sampler};
    let scenarios = generate(SHIPPED_CORPUS, 20, 31).expect("generate");
    let (mut draws, mut in_d_min, mut with_succ, mut with_region) = (0, 0, 0, 0);
    for (_, sc) in &scenarios {
        let problem = problem_of(sc, None).expect("problem");
        // A prefix tree as the planner grew it after 60 uniform iterations.
        let budget = Budget {
            max_iterations: 60,
            refine: 0,
            max_suffix_trees: 1,
        };
        let sampler = Strategy::UNIFORM.sampler(&problem, None).expect("sampler");
        let mut planner = Planner::new(&problem, sampler, TreeAt { at: 60, tree: None }, 1, budget);
        let _ = planner.run();
        let Some(tree) = planner.into_observer().tree else {
            continue; // met before 60 iterations
        };
        let ctx = SampleContext {
            problem: &problem,
            tree: &tree,
            phase: nngtl::tree::Phase::Prefix,
            cycle: None,
            explain: true,
        };
        let nl = problem.num_letters();
        let aut = &problem.automaton;
        let mut biased = BiasedSampler::new(&problem);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let x_rand = biased.sample(&ctx, &mut rng);
            let any: &dyn std::any::Any = biased.decision();
            let Some(d) = any.downcast_ref::<BiasedDecision>() else {
                panic!("the biased sampler explains a draw with a BiasedDecision");
            };
            draws += 1;
            // S-1: a prefix-goal state.
            assert!(problem.goal_states().contains(&d.accepting));
            let dist = problem.approach_distances(d.accepting).expect("goal state");
            let d_of = |i: usize| {
                let n = tree.node(i);
                dist[n.state * nl + n.letter]
            };
            // S-2: D_min recomputed from the tree; the chosen node is in it
            // when the p_closest coin says so.
            let d_min = (0..tree.len()).map(d_of).min().unwrap_or(UNREACHABLE);
            assert_eq!(d.d_min, d_min);
            let node = tree.node(d.closest);
            assert_eq!((d.q_closest, d.letter_closest), (node.state, node.letter));
            if d.from_d_min && d_min != UNREACHABLE {
                assert_eq!(d_of(d.closest), d_min, "the node is in D_min");
                in_d_min += 1;
            }
            // S-3: s1 follows q_closest on its own label, s2 follows s1 on some letter.
            if let Some((s1, s2)) = d.succ {
                assert!(aut.successors(d.q_closest, d.letter_closest).contains(&s1));
                let next_ok =
                    s2 == d.accepting || (0..nl).any(|l| aut.successors(s1, l).contains(&s2));
                assert!(next_ok, "s2 is a successor of s1");
                with_succ += 1;
            }
            // S-4, S-5: the region carries the letter; the waypoint is the target
            // when the visibility graph has no path.
            if let Some(t) = &d.target {
                if let (Some(r), Some(l)) = (t.region, t.letter) {
                    assert_eq!(problem.region_letter(r), l, "the region carries the letter");
                    with_region += 1;
                }
                if !t.path {
                    assert_eq!(t.waypoint, t.point);
                }
            }
            // S-6: a free sample.
            assert!(problem.workspace.is_free(&x_rand));
        }
    }
    eprintln!(
        "{draws} draws: {in_d_min} from D_min, {with_succ} with S-3, {with_region} with a region"
    );
    assert!(
        draws >= 2000 && in_d_min > draws / 2 && with_succ > draws / 3 && with_region > draws / 4
    );
}

/// Stops the run at a chosen iteration: asking to (`Requested`), or failing.
struct StopAt {
    at: u64,
    fail: bool,
    samples_after: usize,
    stopped: bool,
}

impl nngtl::planner::Observer for StopAt {
    fn sampled(&mut self, ev: &nngtl::planner::observer::Sampled<'_>) -> Flow {
        if self.stopped {
            self.samples_after += 1;
        }
        if ev.iteration < self.at {
            return CONTINUE;
        }
        self.stopped = true;
        std::ops::ControlFlow::Break(if self.fail {
            nngtl::planner::Stop::Failed(nngtl::planner::ObserverError {
                observer: "a test",
                message: "disk full".into(),
            })
        } else {
            nngtl::planner::Stop::Requested {
                reason: "enough".into(),
            }
        })
    }
}

#[test]
fn a_planner_runs_again_from_scratch_and_any_event_can_stop_it() {
    let sc = shipped("patrol.toml");
    let problem = problem_of(&sc, None).expect("problem");
    let budget = Budget::from_config(&problem.config);
    // run() twice on one planner: the same plan and the same counters.
    let sampler = Strategy::BIASED.sampler(&problem, None).expect("sampler");
    let mut planner = Planner::new(&problem, sampler, NoopObserver, 3, budget);
    let a = planner.run().expect("plan");
    let b = planner.run().expect("plan again");
    assert_eq!(a.plan, b.plan);
    assert_eq!(a.stats.total_iterations, b.stats.total_iterations);
    assert_eq!(a.stats.prefix.iterations, b.stats.prefix.iterations);
    // An observer's stop from `sampled` ends the run after that iteration:
    // the error names the reason, or the observer's typed error.
    for fail in [false, true] {
        let sampler = Strategy::BIASED.sampler(&problem, None).expect("sampler");
        let obs = StopAt {
            at: 5,
            fail,
            samples_after: 0,
            stopped: false,
        };
        let mut planner = Planner::new(&problem, sampler, obs, 3, budget);
        let e = planner.run().expect_err("stopped");
        match (&e, fail) {
            (
                nngtl::planner::PlanError::Stopped {
                    reason, iteration, ..
                },
                false,
            ) => {
                let want = nngtl::planner::StopReason::Observer {
                    reason: "enough".to_string(),
                };
                assert_eq!((reason, *iteration), (&want, 5));
            }
            (
                nngtl::planner::PlanError::Observer {
                    source, iteration, ..
                },
                true,
            ) => {
                assert_eq!(source.message, "disk full");
                assert_eq!(*iteration, 5);
                assert!(e.to_string().contains("a test: disk full"), "{e}");
            }
            _ => panic!("unexpected: {e}"),
        }
        // Only the rest of iteration 5 ran: no other sample was drawn.
        assert_eq!(planner.into_observer().samples_after, 0);
    }
    // The termination: a cap on the whole run, and a condition of the caller's.
    let sampler = Strategy::UNIFORM.sampler(&problem, None).expect("sampler");
    let until = nngtl::planner::Termination::from(budget).with_max_total_iterations(7);
    let e = Planner::new(&problem, sampler, NoopObserver, 1, until)
        .run()
        .expect_err("capped");
    assert!(e.to_string().contains("cap of 7 iterations"), "{e}");
    let sampler = Strategy::UNIFORM.sampler(&problem, None).expect("sampler");
    let until = nngtl::planner::Termination::from(budget)
        .or(|p| (p.tree_iterations >= 3).then(|| "three is plenty".to_string()));
    let e = Planner::new(&problem, sampler, NoopObserver, 1, until)
        .run()
        .expect_err("stopped by the condition");
    match e {
        nngtl::planner::PlanError::Stopped {
            reason, iteration, ..
        } => {
            let want = nngtl::planner::StopReason::Condition {
                reason: "three is plenty".to_string(),
            };
            assert_eq!((reason, iteration), (want, 3));
        }
        e => panic!("unexpected: {e}"),
    }
}

/// The samplers draw uniform points through the problem's indexed geometry:
/// the same points, from the same generator states, as the workspace's scan
/// of every obstacle (a grid dense enough for the broad phase).
#[test]
fn problem_sample_free_draws_as_the_workspace_does() {
    let mut toml = String::from(
        "name = \"grid\"\nformula = \"<> l1\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.001, 0.001]\n",
    );
    for i in 0..20 {
        for j in 1..20 {
            let (x, y) = (i as f64 * 0.05 + 0.01, j as f64 * 0.05 + 0.01);
            toml += &format!(
                "[[workspace.obstacles]]\npolygon = [[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]\n",
                x + 0.03,
                x + 0.03,
                y + 0.03,
                y + 0.03
            );
        }
    }
    toml += "[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[0.9, 0.001], [0.99, 0.001], [0.99, 0.009], [0.9, 0.009]]\n";
    let sc = Scenario::from_toml_str(&toml, "grid.toml").expect("grid scenario");
    let problem = problem_of(&sc, None).expect("problem");
    let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..2000 {
        let p = problem.sample_free(&mut a);
        assert_eq!(p, sc.workspace.sample_free(&mut b));
        assert!(sc.workspace.is_free(&p));
    }
    assert_eq!(a.random::<u64>(), b.random::<u64>(), "same draws consumed");
}

/// `--neighbours k-nearest` and `[planner] neighbours = "k-nearest"` give
/// the same valid plan, one that differs from the radius rule's; a value
/// that is neither is refused with its position in the file named.
#[test]
fn k_nearest_neighbours_from_the_command_line_or_the_scenario() {
    let sc = root().join("scenarios/patrol.toml");
    let run = |scenario: &Path, extra: &[&str], out: &Path| {
        let o = nngtl()
            .arg("plan")
            .arg(scenario)
            .args([
                "--strategy",
                "biased",
                "--seed",
                "2",
                "--refine",
                "300",
                "-q",
            ])
            .args(extra)
            .arg("--plan-out")
            .arg(out)
            .output()
            .expect("run");
        succeeded(&o);
        let check = nngtl()
            .arg("check")
            .arg(scenario)
            .arg(out)
            .output()
            .expect("run");
        succeeded(&check);
        let mut plan: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).expect("read")).expect("json");
        plan.as_object_mut().expect("object").remove("stats");
        plan
    };
    let radius = run(&sc, &[], &tmp("nb-radius.json"));
    let flag = run(&sc, &["--neighbours", "k-nearest"], &tmp("nb-flag.json"));
    let text = std::fs::read_to_string(&sc).expect("read");
    let keyed = tmp("patrol-knn.toml");
    write(
        &keyed,
        &text.replace("[planner]\n", "[planner]\nneighbours = \"k-nearest\"\n"),
    );
    assert!(
        std::fs::read_to_string(&keyed)
            .expect("read")
            .contains("neighbours")
    );
    let key = run(&keyed, &[], &tmp("nb-key.json"));
    assert_eq!(flag, key, "the flag and the key plan alike");
    assert_ne!(flag, radius, "k-nearest changes the plan");
    let bad = tmp("patrol-bad-nb.toml");
    write(
        &bad,
        &text.replace("[planner]\n", "[planner]\nneighbours = \"knn\"\n"),
    );
    let o = nngtl().arg("plan").arg(&bad).output().expect("run");
    // The file, line and column, the bad value and the accepted ones.
    fails_with(
        &o,
        &["patrol-bad-nb.toml:", "`knn`", "`radius` or `k-nearest`"],
    );
}

/// Every event as a line: its numbers, the decision, and a digest of the
/// tree it lends (every node's point, state, letter, parent and cost bits,
/// and every children list in order).
#[derive(Default)]
struct Trace {
    lines: Vec<String>,
}

fn tree_digest(t: &nngtl::tree::Tree) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        h ^= v;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    for (i, n) in t.nodes().iter().enumerate() {
        eat(n.point.x.to_bits());
        eat(n.point.y.to_bits());
        eat(n.state as u64);
        eat(n.letter as u64);
        eat(n.parent.map_or(u64::MAX, |p| p as u64));
        eat(n.cost.to_bits());
        for &c in t.children(i) {
            eat(c as u64);
        }
    }
    h
}

impl nngtl::planner::Observer for Trace {
    fn tree_started(&mut self, ev: &nngtl::planner::observer::TreeStarted<'_>) -> Flow {
        self.lines.push(format!(
            "start {:?} {} {:?} {:?} {} {:?} {}",
            ev.phase,
            ev.iteration,
            ev.root,
            ev.cycle_state,
            ev.resumed,
            ev.goal_distance,
            tree_digest(ev.tree)
        ));
        CONTINUE
    }
    fn sampled(&mut self, ev: &nngtl::planner::observer::Sampled<'_>) -> Flow {
        self.lines.push(format!(
            "sampled {} {} {:?} {:?} {} {:?} {}",
            ev.iteration,
            ev.tree_iteration,
            ev.x_rand,
            ev.decision,
            ev.nearest,
            ev.x_new,
            tree_digest(ev.tree)
        ));
        CONTINUE
    }
    fn node_added(&mut self, ev: &nngtl::planner::observer::NodeAdded<'_>) -> Flow {
        self.lines.push(format!(
            "added {} {:?} {:?}",
            ev.id, ev.node, ev.parent_point
        ));
        CONTINUE
    }
    fn rewired(&mut self, ev: &nngtl::planner::observer::Rewired) -> Flow {
        self.lines.push(format!("rewired {ev:?}"));
        CONTINUE
    }
    fn goal_found(&mut self, ev: &nngtl::planner::observer::GoalFound) -> Flow {
        self.lines.push(format!("goal {ev:?}"));
        CONTINUE
    }
    fn iteration_done(&mut self, ev: &nngtl::planner::observer::IterationDone) -> Flow {
        self.lines.push(format!(
            "done {} {:?} {:?} {} {:?} {}",
            ev.iteration,
            ev.outcome,
            ev.goal_distance,
            ev.tree_size,
            ev.best_cost,
            tree_digest(ev.tree)
        ));
        CONTINUE
    }
    fn tree_finished(&mut self, ev: &nngtl::planner::observer::TreeFinished<'_>) -> Flow {
        self.lines.push(format!(
            "finished tree {} {} {} {} {}",
            ev.iteration,
            ev.iterations,
            ev.nodes,
            ev.goals,
            tree_digest(ev.tree)
        ));
        CONTINUE
    }
    fn plan_improved(&mut self, iteration: u64, plan: &nngtl::plan::Plan) -> Flow {
        self.lines.push(format!("plan {iteration} {plan:?}"));
        CONTINUE
    }
    fn finished(&mut self, iteration: u64, plan: Option<&nngtl::plan::Plan>) -> Flow {
        self.lines.push(format!("end {iteration} {plan:?}"));
        CONTINUE
    }
}

#[test]
fn an_observer_on_its_own_thread_sees_the_same_events_and_trees() {
    // Patrol with biased draws refines 8 suffix trees (rewirings all
    // along); uniform with 150 iterations a tree resumes its prefix tree
    // for some seeds (see `failed_suffixes_resume_the_prefix_tree`), which
    // comes to the thread whole.
    let sc = shipped("patrol.toml");
    let problem = problem_of(&sc, None).expect("problem");
    let short = Budget {
        max_iterations: 150,
        refine: 0,
        max_suffix_trees: 0,
    };
    let mut runs = vec![(
        Strategy::BIASED,
        2,
        Budget {
            refine: 300,
            ..Budget::from_config(&problem.config)
        },
    )];
    runs.extend((0..6).map(|seed| (Strategy::UNIFORM, seed, short)));
    let mut resumed = false;
    for (strategy, seed, budget) in runs {
        let sampler = strategy.sampler(&problem, None).expect("sampler");
        let mut direct = Planner::new(&problem, sampler, Trace::default(), seed, budget);
        let a = direct.run().map(|o| o.plan);
        let here = direct.into_observer().lines;
        let sampler = strategy.sampler(&problem, None).expect("sampler");
        let bg = nngtl::planner::Background::new(Trace::default());
        let mut threaded = Planner::new(&problem, sampler, bg, seed, budget);
        let b = threaded.run().map(|o| o.plan);
        let there = threaded
            .into_observer()
            .into_inner()
            .expect("the observer back")
            .lines;
        assert_eq!(a.ok(), b.ok(), "{strategy:?}: the same plan");
        assert!(
            here.len() > 300,
            "{strategy:?} {seed}: {} events",
            here.len()
        );
        assert_eq!(here.len(), there.len(), "{strategy:?}: as many events");
        for (i, (x, y)) in here.iter().zip(&there).enumerate() {
            assert_eq!(x, y, "{strategy:?}: event {i}");
        }
        resumed |= here
            .iter()
            .any(|l| l.starts_with("start Prefix") && l.contains(" true "));
    }
    assert!(resumed, "no run resumed its prefix tree");
    // A stop the observer asks for on its thread still ends the run, with
    // the observer's error; the observer comes back either way.
    let sampler = Strategy::BIASED.sampler(&problem, None).expect("sampler");
    let stop = StopAt {
        at: 5,
        fail: true,
        samples_after: 0,
        stopped: false,
    };
    let budget = Budget::from_config(&problem.config);
    let bg = nngtl::planner::Background::new(stop);
    let mut planner = Planner::new(&problem, sampler, bg, 3, budget);
    let e = planner.run().expect_err("stopped");
    assert!(e.to_string().contains("disk full"), "{e}");
    let back = planner.into_observer().into_inner().expect("observer");
    assert!(back.stopped);
}

/// Stop reasons are typed: each names its kind, reads back from the plan
/// file, and a plan file written before they were typed (a sentence) still
/// reads; the benchmark's outcome classes follow the reason, so that a run
/// an observer stopped is not counted as a time cap.
#[test]
fn stop_reasons_are_typed_in_plan_files_and_benchmark_classes() {
    use nngtl::bench::StopKind;
    use nngtl::planner::StopReason;
    let reasons = [
        (StopReason::IterationBudget { iterations: 9 }, "budget"),
        (StopReason::TimeCap { seconds: 2.5 }, "time-cap"),
        (StopReason::TotalIterations { cap: 7 }, "total-iterations"),
        (
            StopReason::Observer {
                reason: "interrupted".into(),
            },
            "stopped",
        ),
        (
            StopReason::Condition {
                reason: "enough".into(),
            },
            "stopped",
        ),
    ];
    for (reason, class) in reasons {
        assert_eq!(StopKind::of(&reason).name(), class, "{reason:?}");
        assert_eq!(StopKind::parse(class), Some(StopKind::of(&reason)));
        let mut file: PlanFile = serde_json::from_str(
            r#"{"scenario":"s","formula":"<> a","strategy":"biased","seed":1,
                "prefix":[[0,0]],"suffix":[[0,0]],
                "cost":{"prefix":0,"suffix":0,"lambda":0.2,"total":0},
                "stats":{"prefix":{"iterations":1,"nodes":1,"seconds":0},
                         "suffix":{"iterations":1,"nodes":1,"seconds":0}}}"#,
        )
        .expect("plan file");
        file.stats.stopped = Some(reason.clone());
        let text = serde_json::to_string(&file).expect("json");
        assert!(
            text.contains(&format!("\"kind\":\"{}\"", reason.kind())),
            "{text}"
        );
        let back: PlanFile = serde_json::from_str(&text).expect("back");
        assert_eq!(back.stats.stopped, Some(reason));
    }
    let old = r#"{"scenario":"s","formula":"<> a","strategy":"biased","seed":1,
        "prefix":[[0,0]],"suffix":[[0,0]],
        "cost":{"prefix":0,"suffix":0,"lambda":0.2,"total":0},
        "stats":{"prefix":{"iterations":1,"nodes":1,"seconds":0},
                 "suffix":{"iterations":1,"nodes":1,"seconds":0},
                 "stopped":"time cap of 2 s reached"}}"#;
    let file: PlanFile = serde_json::from_str(old).expect("an old plan file");
    assert_eq!(
        file.stats.stopped,
        Some(StopReason::Condition {
            reason: "time cap of 2 s reached".into()
        })
    );
}

/// A uniform sampler that cannot draw its `fail_at`-th point.
struct FailsAt {
    fail_at: u64,
    draws: u64,
    failed: Option<String>,
    inner: nngtl::sampling::UniformSampler,
}

impl nngtl::sampling::Sampler for FailsAt {
    fn name(&self) -> &'static str {
        "fails-at"
    }
    fn sample(
        &mut self,
        ctx: &nngtl::sampling::SampleContext<'_>,
        rng: &mut nngtl::sampling::PlannerRng,
    ) -> nngtl::workspace::Point {
        self.draws += 1;
        if self.draws == self.fail_at {
            self.failed = Some("the strategy's code raised".into());
        }
        self.inner.sample(ctx, rng)
    }
    fn decision(&self) -> &dyn nngtl::sampling::Decision {
        self.inner.decision()
    }
    fn failure(&mut self) -> Option<String> {
        self.failed.take()
    }
}

#[test]
fn a_sampler_that_cannot_draw_stops_the_run_with_its_message() {
    let (_, problem) =
        nngtl::problem::load_problem(&root().join("scenarios/maze.toml"), None).expect("maze");
    let sampler = FailsAt {
        fail_at: 5,
        draws: 0,
        failed: None,
        inner: nngtl::sampling::UniformSampler,
    };
    let budget = Budget::from_config(&problem.config);
    let err = Planner::new(&problem, sampler, NoopObserver, 1, budget)
        .run()
        .expect_err("the fifth draw failed");
    assert!(
        matches!(
            err,
            nngtl::planner::PlanError::Sampler {
                strategy: "fails-at",
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("at iteration 5") && msg.contains("the strategy's code raised"),
        "{msg}"
    );
}
