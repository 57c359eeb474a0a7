//! Long `&` / `|` chains are not nesting: a 1,000-clause chain parses,
//! prints back, goes through NNF, simplification and translation on a test
//! thread's stack; a 300-clause conjunction over 63 propositions plans; the
//! proposition limits are refused with their numbers.

use std::process::Command;

mod common;

use nngtl::buchi::{self, TranslateOptions};
use nngtl::ltl::{CHAIN_RUN, Formula, MAX_DEPTH, parse};

fn atom(s: &str) -> Formula {
    Formula::atom(s)
}

#[test]
fn short_chains_keep_their_left_associated_shape() {
    let f = parse("a & b & c").unwrap();
    assert_eq!(
        f,
        Formula::and(Formula::and(atom("a"), atom("b")), atom("c"))
    );
    assert_eq!(f.to_string(), "a & b & c");
    let g = parse("a & (b & c)").unwrap();
    assert_eq!(
        g,
        Formula::and(atom("a"), Formula::and(atom("b"), atom("c")))
    );
    assert_eq!(g.to_string(), "a & (b & c)");
    let h = parse("a & b & (c & d)").unwrap();
    assert_eq!(h.to_string(), "a & b & (c & d)");
    let mixed = parse("a | b & c | d").unwrap();
    assert_eq!(mixed.to_string(), "a | b & c | d");
    let names: Vec<String> = (0..CHAIN_RUN).map(|i| format!("p{i}")).collect();
    let f = parse(&names.join(" && ")).unwrap();
    assert_eq!(
        f.depth(),
        CHAIN_RUN,
        "a run of CHAIN_RUN operands is left-deep"
    );
}

#[test]
fn a_thousand_clause_chain_is_shallow_and_round_trips() {
    let clauses: Vec<String> = (0..1000).map(|i| format!("[] !o{}", i % 60)).collect();
    let text = format!("<> l1 && {}", clauses.join(" && "));
    let f = parse(&text).expect("a flat chain is not nesting");
    assert!(f.depth() < 20, "depth {}", f.depth());
    assert_eq!(parse(&f.to_string()).as_ref(), Ok(&f));
    assert_eq!(parse(&f.to_ltl2ba()).as_ref(), Ok(&f));
    let n = f.nnf();
    assert!(n.depth() < 20);
    let s = f.simplify();
    assert!(s.depth() < 30, "simplified depth {}", s.depth());
    // G !a & G !b & ... merges into one G of a chain.
    assert!(s.size() < f.size() / 2, "{} vs {}", s.size(), f.size());
    let aut = buchi::translate(
        &f,
        &TranslateOptions {
            exclusive: true,
            ..TranslateOptions::default()
        },
    )
    .expect("translates");
    assert!(aut.num_states() <= 4, "{} states", aut.num_states());
    // A disjunction chain too, and a deep one inside a chain.
    let or = parse(
        &(0..1000)
            .map(|i| format!("F x{}", i % 7))
            .collect::<Vec<_>>()
            .join(" || "),
    )
    .unwrap();
    assert_eq!(parse(&or.to_string()).as_ref(), Ok(&or));
    let _ = or.nnf().simplify();
}

#[test]
fn trees_of_other_shapes_print_with_the_parentheses_that_rebuild_them() {
    // Left-deep and right-deep trees longer than a run, built directly.
    let mut left = atom("x0");
    let mut right = atom("y0");
    for i in 1..40 {
        left = Formula::and(left, atom(&format!("x{i}")));
        right = Formula::or(atom(&format!("y{i}")), right);
    }
    for f in [left, right] {
        assert_eq!(parse(&f.to_string()).as_ref(), Ok(&f), "{f}");
    }
}

#[test]
fn real_nesting_is_still_bounded() {
    let deep = format!(
        "{}a{}",
        "(a U ".repeat(MAX_DEPTH + 5),
        ")".repeat(MAX_DEPTH + 5)
    );
    assert!(parse(&deep).is_err());
}

fn nngtl(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .args(args)
        .output()
        .expect("nngtl runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The scenario of `formula` in a scratch folder of its own (its plan goes
/// beside it).
fn scenario(formula: &str) -> common::Scratch {
    let text = format!(
        "formula = \"{formula}\"\n\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.1, 0.1]\n\n\
         [[workspace.regions]]\nlabel = \"l1\"\npolygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]\n\n\
         [planner]\nallow_unbacked = true\n"
    );
    let dir = common::Scratch::new(&format!("chain-{}", formula.len()), true);
    std::fs::write(dir.join("scenario.toml"), text).unwrap();
    dir
}

#[test]
fn a_300_clause_conjunction_over_63_propositions_plans() {
    // l1 and o1..o62: 63 propositions; the o's label no region (never true).
    let clauses: Vec<String> = (0..299).map(|i| format!("[] !o{}", i % 62 + 1)).collect();
    let formula = format!("<> l1 && {}", clauses.join(" && "));
    assert_eq!(parse(&formula).unwrap().props().len(), 63);
    let dir = scenario(&formula);
    let path = dir.join("scenario.toml");
    let plan = dir.join("plan.json");
    let (code, out, err) = nngtl(&[
        "plan",
        path.to_str().unwrap(),
        "--seed",
        "1",
        "--plan-out",
        plan.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let (code, _, err) = nngtl(&["check", path.to_str().unwrap(), plan.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn propositions_past_the_limits_are_refused_naming_them() {
    // plan: 63.
    let clauses: Vec<String> = (1..64).map(|i| format!("[] !o{i}")).collect();
    let formula = format!("<> l1 && {}", clauses.join(" && "));
    let dir = scenario(&formula);
    let path = dir.join("scenario.toml");
    let (code, _, err) = nngtl(&["plan", path.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("64 atomic propositions") && err.contains("at most 63"),
        "{err}"
    );
    // nba: 64.
    let any = |n: usize| {
        let ps: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        format!("G({})", ps.join(" | "))
    };
    let (code, _, err) = nngtl(&["nba", &any(65)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("65") && err.contains("at most 64"), "{err}");
    let (code, _, err) = nngtl(&["nba", &any(64), "--format", "hoa"]);
    assert_eq!(code, 0, "{err}");
}
