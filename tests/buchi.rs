//! Tests of the LTL to Büchi translation, the exclusive (planning) automaton,
//! the writers and the HOA reader.
//!
//! The translation is checked against the independent lasso evaluator
//! `ltl::lasso::holds` on random formulas and random lasso words. Seeds are
//! printed; set `NNGTL_SEED` to replay one, `NNGTL_FORMULAS` to change how
//! many formulas each cross-check draws.

use nngtl::buchi::{self, Buchi, TranslateError, TranslateOptions};
use nngtl::ltl::{self, Formula, lasso, random};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LASSOS_PER_FORMULA: usize = 20;

fn seed(default: u64) -> u64 {
    std::env::var("NNGTL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn formulas(default: usize) -> usize {
    std::env::var("NNGTL_FORMULAS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn word_text(props: &[String], prefix: &[u64], cycle: &[u64]) -> String {
    let letter = |l: u64| {
        let v: Vec<&str> = props
            .iter()
            .enumerate()
            .filter(|(i, _)| (l >> i) & 1 == 1)
            .map(|(_, p)| p.as_str())
            .collect();
        format!("{{{}}}", v.join(","))
    };
    let p: Vec<String> = prefix.iter().map(|&l| letter(l)).collect();
    let c: Vec<String> = cycle.iter().map(|&l| letter(l)).collect();
    format!("{} ({})^w", p.join(" "), c.join(" "))
}

/// Draws `count` random formulas and checks each automaton against the lasso
/// evaluator on `LASSOS_PER_FORMULA` random lassos.
fn cross_check(name: &str, default_seed: u64, count: usize, exclusive: bool) {
    let s = seed(default_seed);
    println!(
        "{name}: seed {s} (NNGTL_SEED={s} replays), {count} formulas x {LASSOS_PER_FORMULA} lassos"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(s);
    let opts = TranslateOptions {
        exclusive,
        ..TranslateOptions::default()
    };
    let mut states = 0usize;
    let (mut run_lassos, mut accepted, mut rejected) = (0usize, 0usize, 0usize);
    for i in 0..count {
        let num_props = rng.random_range(1..=7usize);
        let size = rng.random_range(1..=15usize);
        let f = random::random_formula(&mut rng, num_props, size);
        let ba = match buchi::translate(&f, &opts) {
            Ok(b) => b,
            Err(e) => panic!("{name}: formula #{i} `{f}` failed to translate: {e}"),
        };
        states += ba.num_states();
        check_well_formed(&ba, &f);
        if exclusive {
            check_exclusive_shape(&ba, &f);
        }
        // Evaluate over the automaton's propositions plus the generator's, so
        // that propositions simplified away still appear in the words.
        let mut props = ba.props.clone();
        for p in random::prop_names(num_props) {
            if !props.contains(&p) {
                props.push(p);
            }
        }
        // Lassos from the automaton's own accepting runs (the formula must
        // hold on them), and two mutants of each (one letter changed).
        if let Some((prefix, cycle)) = accepting_run_lasso(&ba, props.len(), exclusive, &mut rng) {
            run_lassos += 1;
            assert!(
                ba.accepts_lasso(&prefix, &cycle),
                "{name}: formula #{i}: the run lasso {} is not accepted",
                word_text(&props, &prefix, &cycle)
            );
            let mut words = vec![(prefix.clone(), cycle.clone())];
            for _ in 0..2 {
                let (mut p, mut c) = (prefix.clone(), cycle.clone());
                let k = rng.random_range(0..p.len() + c.len());
                let l = if exclusive {
                    match rng.random_range(0..=props.len()) {
                        0 => 0,
                        j => 1u64 << (j - 1),
                    }
                } else {
                    rng.random::<u64>() & ((1u64 << props.len()) - 1)
                };
                if k < p.len() {
                    p[k] = l;
                } else {
                    c[k - p.len()] = l;
                }
                words.push((p, c));
            }
            for (prefix, cycle) in words {
                let expected = lasso::holds(&f, &props, &prefix, &cycle).expect("valid lasso");
                let got = ba.accepts_lasso(&prefix, &cycle);
                assert_eq!(
                    got,
                    expected,
                    "{name}: seed {s}, formula #{i}: `{f}`\nword (from an accepting run or its mutant): {}\nautomaton accepts: {got}, formula holds: {expected}\n{}",
                    word_text(&props, &prefix, &cycle),
                    ba.to_text()
                );
                if expected {
                    accepted += 1;
                } else {
                    rejected += 1;
                }
            }
        }
        for _ in 0..LASSOS_PER_FORMULA {
            let (prefix, cycle) = if exclusive {
                random::random_exclusive_lasso(&mut rng, props.len(), 4, 4)
            } else {
                random::random_lasso(&mut rng, props.len(), 4, 4)
            };
            let expected = lasso::holds(&f, &props, &prefix, &cycle).expect("valid lasso");
            let got = ba.accepts_lasso(&prefix, &cycle);
            if expected {
                accepted += 1;
            } else {
                rejected += 1;
            }
            assert_eq!(
                got,
                expected,
                "{name}: seed {s}, formula #{i}: `{f}`\nword: {}\nautomaton accepts: {got}, formula holds: {expected}\n{}",
                word_text(&props, &prefix, &cycle),
                ba.to_text()
            );
        }
    }
    println!(
        "{name}: {count} formulas passed, {states} automaton states in total; \
         {run_lassos} lassos from accepting runs, {accepted} accepted and {rejected} rejected words judged"
    );
    // Random lassos alone are mostly rejected: the runs drawn from the
    // automaton make sure both answers were compared, many times.
    // (About 1 in 5 random formulas has an empty language: no run lasso.)
    assert!(
        run_lassos * 10 >= count * 7,
        "{run_lassos} run lassos for {count} formulas"
    );
    assert!(accepted >= run_lassos, "{accepted} accepted < {run_lassos}");
    assert!(rejected * 10 >= count, "only {rejected} rejected words");
}

/// A random letter over `n` propositions that `guard` takes (for an
/// exclusive automaton: at most one proposition), if any.
fn letter_for(guard: &buchi::Guard, n: usize, exclusive: bool, rng: &mut impl Rng) -> Option<u64> {
    if exclusive {
        let ok: Vec<u64> = std::iter::once(0)
            .chain((0..n).map(|i| 1u64 << i))
            .filter(|&l| guard.eval(l))
            .collect();
        (!ok.is_empty()).then(|| ok[rng.random_range(0..ok.len())])
    } else {
        let c = guard
            .cubes
            .get(rng.random_range(0..guard.cubes.len().max(1)))?;
        let mask = if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
        let l = (rng.random::<u64>() & mask | c.pos) & !c.neg;
        guard.eval(l).then_some(l)
    }
}

/// Letters along a shortest path (random tie order) from `from` to `to`
/// over edges some letter takes, at least one step; `None` when there is none.
fn path_letters(
    ba: &Buchi,
    from: usize,
    to: usize,
    n: usize,
    exclusive: bool,
    rng: &mut impl Rng,
) -> Option<Vec<u64>> {
    let mut parent: Vec<Option<(usize, u64)>> = vec![None; ba.num_states()];
    let mut seen = vec![false; ba.num_states()];
    // `from` is not marked when it is the target: a cycle back to it is wanted.
    seen[from] = from != to;
    let mut queue = std::collections::VecDeque::from([from]);
    'search: while let Some(q) = queue.pop_front() {
        let mut order: Vec<usize> = (0..ba.edges[q].len()).collect();
        for k in (1..order.len()).rev() {
            order.swap(k, rng.random_range(0..=k));
        }
        for k in order {
            let e = &ba.edges[q][k];
            if seen[e.to] {
                continue;
            }
            let Some(l) = letter_for(&e.guard, n, exclusive, rng) else {
                continue;
            };
            seen[e.to] = true;
            parent[e.to] = Some((q, l));
            if e.to == to {
                break 'search;
            }
            queue.push_back(e.to);
        }
    }
    parent[to]?;
    let mut letters = Vec::new();
    let mut cur = to;
    loop {
        let (p, l) = parent[cur]?;
        letters.push(l);
        if p == from {
            break;
        }
        cur = p;
    }
    letters.reverse();
    Some(letters)
}

/// A lasso the automaton accepts by construction: a path to an accepting
/// state on a cycle, then that cycle (random choices all along).
fn accepting_run_lasso(
    ba: &Buchi,
    n: usize,
    exclusive: bool,
    rng: &mut impl Rng,
) -> Option<(Vec<u64>, Vec<u64>)> {
    let mut acc: Vec<usize> = (0..ba.num_states()).filter(|&q| ba.accepting[q]).collect();
    for k in (1..acc.len()).rev() {
        acc.swap(k, rng.random_range(0..=k));
    }
    for q in acc {
        let Some(cycle) = path_letters(ba, q, q, n, exclusive, rng) else {
            continue;
        };
        let prefix = if q == ba.initial {
            Vec::new()
        } else {
            match path_letters(ba, ba.initial, q, n, exclusive, rng) {
                Some(p) => p,
                None => continue,
            }
        };
        return Some((prefix, cycle));
    }
    None
}

fn check_well_formed(ba: &Buchi, f: &Formula) {
    let n = ba.num_states();
    assert!(n >= 1, "`{f}`: no state");
    assert!(ba.initial < n, "`{f}`: initial state out of range");
    assert_eq!(ba.accepting.len(), n, "`{f}`: accepting length");
    assert_eq!(ba.names.len(), n, "`{f}`: names length");
    for es in &ba.edges {
        for e in es {
            assert!(e.to < n, "`{f}`: edge target out of range");
            assert!(!e.guard.is_false(), "`{f}`: edge with a false guard");
        }
    }
}

/// Every edge is taken by some letter with at most one proposition and by no
/// letter with two or more.
fn check_exclusive_shape(ba: &Buchi, f: &Formula) {
    let np = ba.props.len();
    for es in &ba.edges {
        for e in es {
            let some = (0..=np).any(|i| {
                let l = if i == np { 0 } else { 1u64 << i };
                e.guard.eval(l)
            });
            assert!(some, "`{f}`: an edge only two-proposition letters take");
            for i in 0..np {
                for j in i + 1..np {
                    let l = (1u64 << i) | (1u64 << j);
                    assert!(
                        !e.guard.eval(l),
                        "`{f}`: guard not intersected with exclusivity"
                    );
                }
            }
        }
    }
}

#[test]
fn random_formulas_agree_with_lasso_evaluator() {
    cross_check("cross-check", 0x5eed_0001, formulas(10_000), false);
}

#[test]
fn random_formulas_agree_with_lasso_evaluator_exclusive() {
    cross_check("exclusive cross-check", 0x5eed_0002, formulas(10_000), true);
}

#[test]
fn every_corpus_formula_translates() {
    // The shipped copy of shared/corpus/spot-randltl.txt (tests/ltl.rs checks
    // that the two are the same), so the test never skips.
    let text = nngtl::generate::SHIPPED_CORPUS;
    assert!(text.lines().count() > 29_000, "the whole corpus");
    let mut count = 0usize;
    let mut states = [0usize; 2];
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f = ltl::parse(line)
            .unwrap_or_else(|e| panic!("corpus line {}: `{line}` does not parse: {e}", i + 1));
        for (k, exclusive) in [false, true].into_iter().enumerate() {
            let opts = TranslateOptions {
                exclusive,
                ..TranslateOptions::default()
            };
            let ba = buchi::translate(&f, &opts).unwrap_or_else(|e| {
                panic!(
                    "corpus line {}: `{line}` (exclusive: {exclusive}) fails: {e}",
                    i + 1
                )
            });
            check_well_formed(&ba, &f);
            states[k] += ba.num_states();
        }
        count += 1;
    }
    println!(
        "corpus: {count} formulas translated, {} states in total, {} with --exclusive",
        states[0], states[1]
    );
    assert!(count > 29_000, "only {count} corpus formulas");
}

#[test]
fn case_study_has_at_most_five_states() {
    let f = ltl::parse("[]<> l1 && (!l1 U l2) && <> l3").unwrap();
    for exclusive in [false, true] {
        let opts = TranslateOptions {
            exclusive,
            ..TranslateOptions::default()
        };
        let ba = buchi::translate(&f, &opts).unwrap();
        println!(
            "case study (exclusive: {exclusive}): {} states\n{}",
            ba.num_states(),
            ba.to_text()
        );
        assert!(ba.num_states() <= 5, "{} states", ba.num_states());
        assert_eq!(ba.props, ["l1", "l2", "l3"]);
        assert!(ba.num_accepting() >= 1);
        // l2, then l3 and l1 forever.
        assert!(ba.accepts_lasso(&[0b010], &[0b100, 0b001]));
        // l1 before l2: rejected.
        assert!(!ba.accepts_lasso(&[0b001, 0b010], &[0b100, 0b001]));
    }
}

#[test]
fn constant_and_empty_languages() {
    let opts = TranslateOptions::default();
    let t = buchi::translate(&ltl::parse("true").unwrap(), &opts).unwrap();
    assert_eq!(t.num_states(), 1);
    assert!(t.accepting[0]);
    assert!(t.accepts_lasso(&[], &[0]));
    for text in ["false", "a & !a", "F a & G !a"] {
        let b = buchi::translate(&ltl::parse(text).unwrap(), &opts).unwrap();
        assert_eq!(b.num_states(), 1, "{text}");
        assert!(!b.accepting[0], "{text}");
        assert_eq!(b.num_edges(), 0, "{text}");
    }
    // Empty only on exclusive letters.
    let f = ltl::parse("G F (a & b)").unwrap();
    let plain = buchi::translate(&f, &opts).unwrap();
    assert!(plain.accepts_lasso(&[], &[0b11]));
    let excl = buchi::translate(
        &f,
        &TranslateOptions {
            exclusive: true,
            ..TranslateOptions::default()
        },
    )
    .unwrap();
    assert_eq!((excl.num_states(), excl.num_edges()), (1, 0));
    assert!(!excl.accepting[excl.initial]);
}

#[test]
fn limits_give_errors_not_hangs() {
    // Many independent eventualities: large automata at every stage.
    let f = ltl::parse(
        "G(F a & F b & F c & F d & F e & F f & F g & F h) & (a U (b U (c U (d U (e U (f U g))))))",
    )
    .unwrap();
    for limit in [1usize, 3, 5, 8, 20] {
        let opts = TranslateOptions {
            max_states: limit,
            ..TranslateOptions::default()
        };
        match buchi::translate(&f, &opts) {
            Err(e @ TranslateError::TooManyStates { .. }) => {
                println!("max_states {limit}: {e}");
                assert!(e.to_string().contains("state limit"));
            }
            Ok(b) => assert!(
                b.num_states() <= limit,
                "limit {limit}: {} states",
                b.num_states()
            ),
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    let opts = TranslateOptions {
        max_transitions: 50,
        ..TranslateOptions::default()
    };
    assert!(matches!(
        buchi::translate(&f, &opts),
        Err(TranslateError::TooManyTransitions { .. })
    ));
    // Too many propositions.
    let mut big = Formula::Atom("p0".into());
    for i in 1..70 {
        big = Formula::And(Box::new(big), Box::new(Formula::Atom(format!("p{i}"))));
    }
    let e = buchi::translate(&big, &TranslateOptions::default()).unwrap_err();
    assert!(
        matches!(e, TranslateError::TooManyPropositions { count: 70, .. }),
        "{e}"
    );
    // Too deep (built directly: the parser refuses it earlier).
    let mut deep = Formula::Atom("a".into());
    for _ in 0..600 {
        deep = Formula::Eventually(Box::new(deep));
    }
    let e = buchi::translate(&deep, &TranslateOptions::default()).unwrap_err();
    assert!(matches!(e, TranslateError::TooDeep { .. }), "{e}");
    // Deeply nested, but within the parser's limit and simple: translated.
    let mut text = String::from("a");
    for i in 0..80 {
        text = if i % 2 == 0 {
            format!("(b{} | {text})", i % 5)
        } else {
            format!("(c{} & {text})", i % 3)
        };
    }
    let f = ltl::parse(&format!("G F {text}")).unwrap_or_else(|e| panic!("{e}"));
    let b = buchi::translate(&f, &TranslateOptions::default()).unwrap();
    assert!(b.num_states() >= 1);
    // Deeply nested alternations of F and G: a limit error, quickly.
    let mut text = String::from("a");
    for i in 0..50 {
        text = if i % 2 == 0 {
            format!("G(b{} | {text})", i % 5)
        } else {
            format!("F(c{} & {text})", i % 3)
        };
    }
    let f = ltl::parse(&text).unwrap_or_else(|e| panic!("{e}"));
    let t0 = std::time::Instant::now();
    let e = buchi::translate(&f, &TranslateOptions::default()).unwrap_err();
    println!("nested F/G: {e} after {:?}", t0.elapsed());
    assert!(matches!(
        e,
        TranslateError::TooManyStates { .. } | TranslateError::TooManyTransitions { .. }
    ));
}

#[test]
fn hoa_round_trip_accepts_the_same_lassos() {
    let s = seed(0x5eed_0003);
    let count = formulas(10_000) / 5;
    println!("HOA round trip: seed {s}, {count} formulas x 10 lassos");
    let mut rng = ChaCha8Rng::seed_from_u64(s);
    for i in 0..count {
        let num_props = rng.random_range(1..=5usize);
        let size = rng.random_range(1..=12usize);
        let f = random::random_formula(&mut rng, num_props, size);
        let exclusive = i % 2 == 1;
        let ba = buchi::translate(
            &f,
            &TranslateOptions {
                exclusive,
                ..TranslateOptions::default()
            },
        )
        .unwrap();
        let text = ba.to_hoa(&f.to_string());
        let back = buchi::hoa::parse(&text)
            .unwrap_or_else(|e| panic!("seed {s}, `{f}`: HOA does not read back: {e}\n{text}"));
        assert_eq!(back.props, ba.props, "`{f}`");
        assert_eq!(back.num_states(), ba.num_states(), "`{f}`\n{text}");
        for _ in 0..10 {
            let (u, v) = random::random_lasso(&mut rng, ba.props.len(), 3, 3);
            assert_eq!(
                back.accepts_lasso(&u, &v),
                ba.accepts_lasso(&u, &v),
                "seed {s}, `{f}`, word {}\n{text}",
                word_text(&ba.props, &u, &v)
            );
        }
    }
}

#[test]
fn hoa_reader_takes_transition_based_and_spot_style_input() {
    // GF a with a mark on the edge (as Spot's ltl2tgba writes it).
    let text = r#"HOA: v1
name: "GFa"
States: 1
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels trans-acc complete
--BODY--
State: 0
[0] 0 {0}
[!0] 0
--END--
"#;
    let b = buchi::hoa::parse(text).unwrap();
    assert!(b.accepts_lasso(&[], &[0, 1]));
    assert!(!b.accepts_lasso(&[1], &[0]));
    assert_eq!(b.initial, 0);
    // Several start states, aliases, comments, state labels, implicit labels.
    let text = r#"HOA: v1 /* comment */
States: 3
Start: 0
Start: 1
AP: 2 "p" "q"
Alias: @p 0
Alias: @q 1
Acceptance: 1 Inf(0)
--BODY--
State: 0
[@p & !@q] 2
State: [1] 1 {0}
1
State: 2 {0}
2
2
2
2
--END--
"#;
    let b = buchi::hoa::parse(text).unwrap();
    assert_eq!(b.props, ["p", "q"]);
    assert!(b.accepts_lasso(&[0b01], &[0b00]));
    assert!(b.accepts_lasso(&[], &[0b10]));
    assert!(!b.accepts_lasso(&[0b11], &[0b00]));
    assert!(!b.accepts_lasso(&[0b10, 0b00], &[0b10]));
    // Trivial acceptance: every run accepts.
    let text = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 0 t\n--BODY--\nState: 0\n[0] 0\n--END--\n";
    let b = buchi::hoa::parse(text).unwrap();
    assert!(b.accepts_lasso(&[], &[1]));
    assert!(!b.accepts_lasso(&[], &[0]));
}

#[test]
fn hoa_reader_refuses_other_input_naming_the_line() {
    let base = |acc: &str, body: &str| {
        format!("HOA: v1\nStates: 2\nStart: 0\nAP: 2 \"a\" \"b\"\n{acc}\n--BODY--\n{body}--END--\n")
    };
    let cases: Vec<(String, usize, &str)> = vec![
        (
            base(
                "Acceptance: 2 Inf(0) & Inf(1)",
                "State: 0\n[0] 1\nState: 1\n[t] 1\n",
            ),
            5,
            "not Büchi",
        ),
        (
            base("Acceptance: 1 Fin(0)", "State: 0\n[0] 1\n"),
            5,
            "not Büchi",
        ),
        (
            base(
                "acc-name: parity min even 3\nAcceptance: 3 Inf(0) | (Fin(1) & Inf(2))",
                "",
            ),
            6,
            "not Büchi",
        ),
        (
            base("Acceptance: 1 Inf(0)", "State: 0\n[0] 0&1\n"),
            8,
            "alternating",
        ),
        (
            base("Acceptance: 1 Inf(0)", "State: 0\n[2] 1\n"),
            8,
            "out of range",
        ),
        (
            base("Acceptance: 1 Inf(0)", "State: 0\n[0] 5\n"),
            8,
            "out of range",
        ),
        (
            base("Acceptance: 1 Inf(0)", "State: 0 {1}\n"),
            7,
            "acceptance set 1",
        ),
        (
            base("Acceptance: 1 Inf(0)", "State: 0\n[0 & ] 1\n"),
            8,
            "label expression",
        ),
        (
            base("Acceptance: 1 Inf(0)\nFoo: 1", ""),
            6,
            "unsupported header",
        ),
        (base("", ""), 7, "missing `Acceptance:`"),
        ("States: 1\n".to_string(), 1, "HOA: v1"),
        (
            "HOA: v1\nStates: 1\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n".to_string(),
            5,
            "missing --END--",
        ),
    ];
    for (text, line, needle) in cases {
        let e = buchi::hoa::parse(&text).expect_err(&text);
        println!("{e}");
        assert_eq!(e.line, line, "{e}\n{text}");
        assert!(
            e.to_string().contains(needle),
            "`{e}` lacks `{needle}`\n{text}"
        );
        assert!(e.to_string().contains(&format!("line {line}")));
    }
}

#[test]
fn restricting_to_exclusive_letters_keeps_their_words() {
    let s = seed(0x5eed_0004);
    let count = formulas(10_000) / 10;
    println!("restrict_exclusive: seed {s}, {count} formulas x 10 lassos");
    let mut rng = ChaCha8Rng::seed_from_u64(s);
    for _ in 0..count {
        let num_props = rng.random_range(2..=6usize);
        let size = rng.random_range(1..=12usize);
        let f = random::random_formula(&mut rng, num_props, size);
        let plain = buchi::translate(&f, &TranslateOptions::default()).unwrap();
        let restricted = plain.restrict_exclusive();
        check_well_formed(&restricted, &f);
        check_exclusive_shape(&restricted, &f);
        for _ in 0..10 {
            let (u, v) = random::random_exclusive_lasso(&mut rng, plain.props.len(), 3, 3);
            assert_eq!(
                restricted.accepts_lasso(&u, &v),
                plain.accepts_lasso(&u, &v),
                "seed {s}, `{f}`, word {}",
                word_text(&plain.props, &u, &v)
            );
        }
    }
}

#[test]
fn writers_are_readable() {
    let f = ltl::parse("[]<> l1 && (!l1 U l2) && <> l3").unwrap();
    let ba = buchi::translate(&f, &TranslateOptions::default()).unwrap();
    let dot = ba.to_dot();
    assert!(dot.starts_with("digraph"));
    assert!(dot.contains("doublecircle"));
    assert!(dot.contains("__init -> q0"));
    assert!(dot.contains("l1"));
    let json: serde_json::Value = serde_json::from_str(&ba.to_json()).unwrap();
    assert_eq!(json["propositions"], serde_json::json!(["l1", "l2", "l3"]));
    assert_eq!(json["states"].as_array().unwrap().len(), ba.num_states());
    assert_eq!(json["initial"], 0);
    let text = ba.to_text();
    assert!(text.contains("initial") && text.contains("accepting"));
    let hoa = ba.to_hoa("case study");
    assert!(hoa.contains("name: \"case study\""));
    assert!(hoa.contains("AP: 3 \"l1\" \"l2\" \"l3\""));
    assert!(hoa.contains("Acceptance: 1 Inf(0)"));
    // Exclusive automata are shown on the exclusive letters.
    let ex = buchi::translate(
        &f,
        &TranslateOptions {
            exclusive: true,
            ..TranslateOptions::default()
        },
    )
    .unwrap();
    assert!(ex.is_exclusive());
    assert!(ex.to_dot().contains("at most one proposition"));
    assert!(!ex.to_dot_with(false).contains("at most one proposition"));
    // Guard display.
    let g = buchi::Guard {
        cubes: vec![
            buchi::Cube {
                pos: 0b001,
                neg: 0b010,
            },
            buchi::Cube { pos: 0b100, neg: 0 },
        ],
    };
    let props = ["l1".to_string(), "l2".to_string(), "l3".to_string()];
    assert_eq!(g.display(&props).to_string(), "(l1 && !l2) || l3");
    assert_eq!(buchi::Guard::tautology().to_text(&props), "true");
    assert_eq!(buchi::Guard::never().to_text(&props), "false");
}

#[test]
fn lasso_acceptance_on_a_handmade_automaton() {
    // F G a over one proposition: 0 --true--> 0, 0 --a--> 1 (accepting), 1 --a--> 1.
    let g = |pos: u64, neg: u64| buchi::Guard {
        cubes: vec![buchi::Cube { pos, neg }],
    };
    let ba = Buchi {
        props: vec!["a".into()],
        names: vec!["init".into(), "accept_S1".into()],
        initial: 0,
        accepting: vec![false, true],
        edges: vec![
            vec![
                buchi::Edge {
                    to: 0,
                    guard: g(0, 0),
                },
                buchi::Edge {
                    to: 1,
                    guard: g(1, 0),
                },
            ],
            vec![buchi::Edge {
                to: 1,
                guard: g(1, 0),
            }],
        ],
    };
    assert!(ba.accepts_lasso(&[0, 0, 1], &[1]));
    assert!(ba.accepts_lasso(&[], &[1]));
    assert!(!ba.accepts_lasso(&[1, 1], &[1, 0]));
    assert!(!ba.accepts_lasso(&[1], &[]));
}
