//! A strategy from outside the crate reaches every harness with one
//! registration: `examples/goal_biased.rs` is the whole `nngtl` command line
//! (`nngtl::cli::main_with`) with `goal-biased` added. Its binary plans with
//! it (its `[sampler.goal-biased]` settings and `--set` read), compares it
//! beside biased and nn in one recording, benchmarks it in Table I and
//! reproduces it from its recording; the plain `nngtl` names what it lacks.

#![cfg(feature = "rerun")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{fails_with, root, succeeded};

use nngtl::bench::csv::{RUN_COLUMNS, parse};
use nngtl::recording::read_metadata;

/// The example's binary, which `cargo test` builds beside `nngtl`.
fn goal_biased_bin() -> PathBuf {
    let nngtl = Path::new(env!("CARGO_BIN_EXE_nngtl"));
    let dir = nngtl.parent().expect("the binary's folder");
    let bin = dir
        .join("examples")
        .join(format!("goal_biased{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} is missing: `cargo test` builds the examples (or run `cargo build --example goal_biased`)",
        bin.display()
    );
    bin
}

fn goal_biased(args: &[&str]) -> Output {
    Command::new(goal_biased_bin())
        .current_dir(root())
        .args(args)
        .output()
        .expect("run the goal_biased example")
}

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("outside-{name}"), true)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn plan_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("plan JSON")
}

#[test]
fn the_outside_strategy_plans_with_its_own_settings() {
    let dir = tmp("plan");
    let (a, b, c) = (dir.join("a.json"), dir.join("b.json"), dir.join("c.json"));
    for (out, extra) in [
        (&a, None),
        (&b, None),
        (&c, Some("goal-biased.goal_bias=0.9")),
    ] {
        let mut args = vec![
            "plan",
            "scenarios/case_study.toml",
            "--strategy",
            "goal-biased",
            "--seed",
            "3",
            "--quiet",
            "--plan-out",
            s(out),
        ];
        if let Some(set) = extra {
            args.extend(["--set", set]);
        }
        succeeded(&goal_biased(&args));
    }
    let (pa, pb, pc) = (plan_json(&a), plan_json(&b), plan_json(&c));
    assert_eq!(pa["strategy"], "goal-biased");
    let run = |p: &serde_json::Value| {
        (
            p["prefix"].clone(),
            p["suffix"].clone(),
            p["cost"].clone(),
            p["stats"]["total_iterations"].clone(),
        )
    };
    assert_eq!(run(&pa), run(&pb), "same seed, same plan");
    // Its setting reaches its sampler: a different bias, a different run.
    assert_ne!(
        run(&pa),
        run(&pc),
        "goal_bias = 0.9 planned as the default 0.1 did"
    );
    // Its table is checked like the crate's: unknown keys and bad values named.
    let e = fails_with(
        &goal_biased(&[
            "plan",
            "scenarios/case_study.toml",
            "--strategy",
            "goal-biased",
            "--set",
            "goal-biased.goal_bais=0.5",
        ]),
        &["goal-biased", "goal_bais"],
    );
    assert!(e.contains("unknown field"), "{e}");
    fails_with(
        &goal_biased(&[
            "plan",
            "scenarios/case_study.toml",
            "--strategy",
            "goal-biased",
            "--set",
            "goal-biased.goal_bias=2",
        ]),
        &["goal_bias", "not in [0, 1]"],
    );
    // The plain nngtl does not know it, and says which strategies it has.
    fails_with(
        &common::nngtl([
            "plan",
            "scenarios/case_study.toml",
            "--strategy",
            "goal-biased",
        ]),
        &["goal-biased", "biased"],
    );
}

#[test]
fn the_outside_strategy_is_compared_beside_biased_and_nn_and_reproduced() {
    let dir = tmp("compare");
    let rec = dir.join("side_by_side.rrd");
    let out = succeeded(&goal_biased(&[
        "compare",
        "scenarios/case_study.toml",
        "--strategies",
        "goal-biased,biased,nn",
        "--seed",
        "2",
        "--set",
        "goal-biased.goal_bias=0.25",
        "--record",
        s(&rec),
    ]));
    for name in ["goal-biased:", "biased:", "nn:"] {
        assert!(out.contains(name), "compare printed no {name} line:\n{out}");
    }
    let md = read_metadata(&rec).expect("the recording's metadata");
    let names: Vec<&str> = md.runs.iter().map(|r| r.strategy.as_str()).collect();
    assert_eq!(names, ["goal-biased", "biased", "nn"]);
    // Each run stores its strategy's resolved settings.
    let gb = md.runs[0]
        .settings
        .as_ref()
        .expect("goal-biased's settings");
    assert_eq!(gb.get("goal_bias").and_then(|v| v.as_float()), Some(0.25));
    assert_eq!(gb.get("tries").and_then(|v| v.as_integer()), Some(64));
    let biased = md.runs[1].settings.as_ref().expect("biased's settings");
    assert_eq!(
        biased.get("p_closest").and_then(|v| v.as_float()),
        Some(0.9)
    );
    assert!(
        md.runs[2]
            .settings
            .as_ref()
            .expect("nn's")
            .contains_key("alpha")
    );

    // Reproduced by the program that registers it, with the recorded settings.
    let again = succeeded(&goal_biased(&["reproduce", s(&rec)]));
    assert_eq!(again.matches("same plan").count(), 3, "{again}");
    // The plain nngtl names the strategy and the program it needs.
    fails_with(
        &common::nngtl(["reproduce", s(&rec)]),
        &["goal-biased", "registry", "main_with"],
    );
}

#[test]
fn the_outside_strategy_is_benchmarked_in_table_one() {
    let dir = tmp("bench");
    let (with, without) = (dir.join("with"), dir.join("without"));
    let args = |strategies: &'static str, out: &Path| -> Vec<String> {
        [
            "bench",
            "--instances",
            "3",
            "--seed",
            "913",
            "--strategies",
            strategies,
            "--max-iterations",
            "3000",
            "--anytime-instances",
            "0",
            "--out",
            s(out),
        ]
        .map(String::from)
        .to_vec()
    };
    let out = succeeded(
        &Command::new(goal_biased_bin())
            .current_dir(root())
            .args(args("uniform,goal-biased,biased", &with))
            .output()
            .expect("run"),
    );
    assert!(out.contains("goal-biased"), "the table lacks it:\n{out}");
    succeeded(&common::nngtl(args("uniform,biased", &without)));
    let read = |d: &Path| {
        let text = std::fs::read_to_string(d.join("runs.csv")).expect("runs.csv");
        parse(&text).expect("csv")
    };
    let col = |name: &str| {
        RUN_COLUMNS
            .iter()
            .position(|c| c.0 == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (strategy, instance, iterations) = (col("strategy"), col("instance"), col("iterations"));
    let rows = read(&with);
    let gb: Vec<_> = rows
        .iter()
        .filter(|r| r[strategy] == "goal-biased")
        .collect();
    assert!(!gb.is_empty(), "no goal-biased rows");
    let instances = |rs: &[&Vec<String>]| {
        let mut v: Vec<String> = rs.iter().map(|r| r[instance].clone()).collect();
        v.dedup();
        v
    };
    let ub: Vec<_> = rows.iter().filter(|r| r[strategy] == "uniform").collect();
    assert_eq!(
        instances(&gb),
        instances(&ub),
        "goal-biased ran every instance"
    );
    // Registering a strategy changes nothing of the others' runs.
    let key = |r: &Vec<String>| {
        (
            r[strategy].clone(),
            r[instance].clone(),
            r[iterations].clone(),
        )
    };
    let others: Vec<_> = rows
        .iter()
        .filter(|r| r[strategy] != "goal-biased")
        .map(key)
        .collect();
    let plain: Vec<_> = read(&without).iter().map(key).collect();
    assert_eq!(others, plain);
}
