//! `nngtl optimum`: analytic optima, a lower bound on every planner plan, and
//! the same errors as `plan`.

use std::path::PathBuf;
use std::process::Command;

use nngtl::check::check_plan;
use nngtl::generate::{SHIPPED_CORPUS, generate};
use nngtl::optimum::{OptimumError, OptimumOptions, optimum};
use nngtl::plan::PlanFile;
use nngtl::planner::{Budget, NoopObserver, Planner};
use nngtl::problem::Scenario;
use nngtl::problem::{ProblemError, problem_of};
use nngtl::sampling::Strategy;

mod common;
use common::{fails_with, succeeded};

fn scenario(
    formula: &str,
    start: [f64; 2],
    obstacles: &[[f64; 4]],
    regions: &[(&str, [f64; 4])],
) -> Scenario {
    let rect = |r: &[f64; 4]| {
        format!(
            "[[{a}, {b}], [{c}, {b}], [{c}, {d}], [{a}, {d}]]",
            a = r[0],
            b = r[1],
            c = r[2],
            d = r[3]
        )
    };
    let mut t = format!(
        "name = \"analytic\"\nformula = \"{formula}\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [{}, {}]\n",
        start[0], start[1]
    );
    for o in obstacles {
        t.push_str(&format!("[[workspace.obstacles]]\npolygon = {}\n", rect(o)));
    }
    for (l, r) in regions {
        t.push_str(&format!(
            "[[workspace.regions]]\nlabel = \"{l}\"\npolygon = {}\n",
            rect(r)
        ));
    }
    Scenario::from_toml_str(&t, "analytic.toml").expect("valid scenario")
}

fn optimum_of(sc: &Scenario) -> nngtl::optimum::Optimum {
    let p = problem_of(sc, None).expect("problem");
    let opt = optimum(&p, &OptimumOptions::default()).expect("optimum");
    let file = PlanFile::new(&sc.name, &sc.formula, "optimum", 0, &opt.plan, &opt.stats());
    check_plan(&sc.workspace, &sc.formula, &file).expect("the optimum plan passes check");
    opt
}

#[test]
fn straight_line_to_a_region() {
    let sc = scenario("<> l1", [0.1, 0.5], &[], &[("l1", [0.8, 0.45, 0.9, 0.55])]);
    let opt = optimum_of(&sc);
    assert!((opt.prefix.cost - 0.7).abs() < 1e-6, "{}", opt.prefix.cost);
    // `<> l1` loops on true once met: no suffix, total = lambda * prefix.
    assert_eq!(opt.plan.suffix_cost, 0.0);
    assert!((opt.plan.total - 0.2 * 0.7).abs() < 1e-6);
    assert!(opt.converged);
    // The first level (vertices only) misses the edge's midpoint.
    assert!(opt.levels[0].prefix_cost > 0.7 + 1e-3);
}

#[test]
fn around_one_square_obstacle() {
    let sc = scenario(
        "<> l1",
        [0.1, 0.5],
        &[[0.4, 0.4, 0.6, 0.6]],
        &[("l1", [0.85, 0.45, 0.95, 0.55])],
    );
    let opt = optimum_of(&sc);
    let exact = 0.1f64.sqrt() + 0.2 + 0.065f64.sqrt();
    assert!(
        (opt.prefix.cost - exact).abs() < 1e-6,
        "{} vs {exact}",
        opt.prefix.cost
    );
}

#[test]
fn through_a_region_that_must_be_visited_first() {
    // Visit l1 (above the line) before l2: the path touches l1's lower edge
    // at the reflection point (0.475, 0.8) and goes on to l2's corner.
    let sc = scenario(
        "(!l2 U l1) && <> l2",
        [0.1, 0.55],
        &[],
        &[
            ("l1", [0.45, 0.8, 0.55, 0.9]),
            ("l2", [0.85, 0.45, 0.95, 0.55]),
        ],
    );
    let opt = optimum_of(&sc);
    let exact = 2.0 * (0.375f64 * 0.375 + 0.25 * 0.25).sqrt();
    assert!(
        (opt.prefix.cost - exact).abs() < 1e-6,
        "{} vs {exact}",
        opt.prefix.cost
    );
    // Straight through l1 on the diagonal: entering, crossing and leaving it.
    let sc = scenario(
        "<> (l1 && <> l2)",
        [0.1, 0.1],
        &[],
        &[
            ("l1", [0.45, 0.45, 0.55, 0.55]),
            ("l2", [0.85, 0.85, 0.95, 0.95]),
        ],
    );
    let opt = optimum_of(&sc);
    let exact = 0.75 * 2f64.sqrt();
    assert!(
        (opt.prefix.cost - exact).abs() < 1e-6,
        "{} vs {exact}",
        opt.prefix.cost
    );
}

#[test]
fn a_suffix_cycle_is_priced_with_lambda() {
    // Visit l1 and l2 infinitely often: the cycle is twice the gap's length.
    let sc = scenario(
        "[]<> l1 && []<> l2",
        [0.1, 0.5],
        &[],
        &[
            ("l1", [0.3, 0.45, 0.4, 0.55]),
            ("l2", [0.6, 0.45, 0.7, 0.55]),
        ],
    );
    let opt = optimum_of(&sc);
    assert!(
        (opt.plan.suffix_cost - 0.4).abs() < 1e-6,
        "{}",
        opt.plan.suffix_cost
    );
    let p = &opt.plan;
    assert!((p.total - (0.2 * p.prefix_cost + 0.8 * p.suffix_cost)).abs() < 1e-12);
}

#[test]
fn unsatisfiable_tasks_get_the_planners_errors() {
    let sc = scenario(
        "<> l1 && [] !l1",
        [0.1, 0.5],
        &[],
        &[("l1", [0.8, 0.45, 0.9, 0.55])],
    );
    let p = problem_of(&sc, None).expect("problem");
    let e = optimum(&p, &OptimumOptions::default()).expect_err("unsatisfiable");
    assert!(
        matches!(
            e,
            OptimumError::Problem(ProblemError::NoFeasibleAcceptingState)
        ),
        "{e}"
    );
    // Satisfiable over words, not by a robot: `l1 U l2` from inside l1 needs
    // the label to jump from l1 to l2, and disjoint regions put "none" between.
    let sc = scenario(
        "<> (l1 && (l1 U l2))",
        [0.1, 0.5],
        &[],
        &[
            ("l1", [0.4, 0.45, 0.5, 0.55]),
            ("l2", [0.8, 0.45, 0.9, 0.55]),
        ],
    );
    let p = problem_of(&sc, None).expect("problem");
    let e = optimum(&p, &OptimumOptions::default()).expect_err("no robot can");
    // Refused before any search: the infeasible-start test runs over the
    // product with the label adjacency, which knows that l1 and l2 are never
    // read at consecutive waypoints.
    assert!(
        matches!(e, OptimumError::Problem(ProblemError::InfeasibleStart(_))),
        "{e}"
    );
    // The search itself agrees when the start test is bypassed (a start that
    // is already inside l1: the adjacency still forbids l1 -> l2).
    let mut sc_in = sc.clone();
    sc_in.workspace.start = nngtl::workspace::Point::new(0.45, 0.5);
    let p = problem_of(&sc_in, None).expect("problem");
    let e = optimum(&p, &OptimumOptions::default()).expect_err("no robot can");
    assert!(
        matches!(
            e,
            OptimumError::NoPrefix { .. } | OptimumError::Problem(ProblemError::InfeasibleStart(_))
        ),
        "{e}"
    );
    let e = optimum(
        &problem_of(&sc, None).expect("problem"),
        &OptimumOptions {
            resolution: Some(0),
            ..OptimumOptions::default()
        },
    )
    .expect_err("K = 0");
    assert!(matches!(e, OptimumError::BadResolution));
}

/// The optimum is a lower bound: no plan of a refining biased planner is
/// cheaper, on the 200 generated instances of the planner test.
#[test]
fn optimum_is_below_every_refined_biased_plan() {
    let scenarios = generate(SHIPPED_CORPUS, 200, 2024).expect("generate");
    let mut compared = 0;
    let mut ratios = Vec::new();
    for (_, sc) in &scenarios {
        let p = problem_of(sc, None).expect("problem");
        let mut budget = Budget::from_config(&p.config);
        budget.refine = 2000;
        let sampler = Strategy::BIASED.sampler(&p, None).expect("sampler");
        let planned = Planner::new(&p, sampler, NoopObserver, 2024, budget).run();
        let opt = match (optimum(&p, &OptimumOptions::default()), &planned) {
            (Ok(o), _) => o,
            (Err(e), Err(_)) => {
                eprintln!("{}: neither the optimum nor the planner: {e}", sc.name);
                continue;
            }
            (Err(e), Ok(_)) => panic!(
                "{}: the planner found a plan, the optimum none: {e}",
                sc.name
            ),
        };
        let file = PlanFile::new(&sc.name, &sc.formula, "optimum", 0, &opt.plan, &opt.stats());
        check_plan(&sc.workspace, &sc.formula, &file)
            .unwrap_or_else(|e| panic!("{}: optimum plan invalid: {e}", sc.name));
        let Ok(out) = planned else {
            continue;
        };
        compared += 1;
        let tol = 1e-9 * (1.0 + out.plan.total);
        assert!(
            opt.plan.total <= out.plan.total + tol,
            "{}: optimum {} above a planner plan {}",
            sc.name,
            opt.plan.total,
            out.plan.total
        );
        ratios.push(out.plan.total / opt.plan.total.max(1e-12));
    }
    assert!(
        compared >= 190,
        "only {compared} planner plans to compare with"
    );
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "refined biased total / optimum over {compared}: median {:.3}, max {:.3}",
        ratios[ratios.len() / 2],
        ratios[ratios.len() - 1]
    );
}

#[test]
fn cli_prints_levels_and_writes_a_checked_plan() {
    let dir = common::Scratch::new("optimum", true);
    let plan = dir.join("opt.json");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .arg("optimum")
        .arg(root.join("scenarios/case_study.toml"))
        .arg("--plan-out")
        .arg(&plan)
        .arg("--resolution")
        .arg("4")
        .output()
        .expect("run");
    let text = succeeded(&out);
    assert!(
        text.contains("K =    4") && text.contains("K =    8"),
        "{text}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .arg("check")
        .arg(root.join("scenarios/case_study.toml"))
        .arg(&plan)
        .output()
        .expect("run");
    succeeded(&out);
    let out = Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .args(["optimum", "no/such/file.toml"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(1));
    fails_with(&out, &["no/such/file.toml"]);
    let _ = std::fs::remove_dir_all(&dir);
}
