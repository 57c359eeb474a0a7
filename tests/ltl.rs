//! Tests of the LTL module: parser (both syntaxes, precedence, glued
//! operators, errors), printers, NNF, simplification, the lasso evaluator and
//! the random generator.

use std::path::Path;

use nngtl::ltl::lasso::{self, LassoError};
use nngtl::ltl::random::{self, Weights};
use nngtl::ltl::{Formula, MAX_DEPTH, ParseErrorKind, parse};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- helpers

fn p(s: &str) -> Formula {
    match parse(s) {
        Ok(f) => f,
        Err(e) => panic!("`{s}` should parse:\n{}", e.render(s)),
    }
}

fn at(name: &str) -> Formula {
    Formula::atom(name)
}

fn a() -> Formula {
    at("a")
}
fn b() -> Formula {
    at("b")
}
fn c() -> Formula {
    at("c")
}
fn d() -> Formula {
    at("d")
}

use Formula as L;

fn names(n: usize) -> Vec<String> {
    random::prop_names(n)
}

/// The seed of the randomised tests: `NNGTL_TEST_SEED` or a fixed default.
fn seed(default: u64) -> u64 {
    let seed = std::env::var("NNGTL_TEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default);
    println!("seed = {seed} (set NNGTL_TEST_SEED to change it)");
    seed
}

fn word_string(props: &[String], prefix: &[u64], cycle: &[u64]) -> String {
    let letter = |l: &u64| {
        let held: Vec<&str> = props
            .iter()
            .enumerate()
            .filter(|(i, _)| (l >> i) & 1 == 1)
            .map(|(_, n)| n.as_str())
            .collect();
        format!("{{{}}}", held.join(","))
    };
    let pre: Vec<String> = prefix.iter().map(letter).collect();
    let cyc: Vec<String> = cycle.iter().map(letter).collect();
    format!("{} ({})^ω", pre.join(" "), cyc.join(" "))
}

// ------------------------------------------------- precedence and syntax

#[test]
fn precedence_and_associativity() {
    let table: Vec<(&str, Formula)> = vec![
        ("a & b | c", L::or(L::and(a(), b()), c())),
        ("a | b & c", L::or(a(), L::and(b(), c()))),
        ("a && b || c", L::or(L::and(a(), b()), c())),
        ("a || b && c", L::or(a(), L::and(b(), c()))),
        ("a & b & c", L::and(L::and(a(), b()), c())),
        ("a | b | c", L::or(L::or(a(), b()), c())),
        ("a -> b | c", L::implies(a(), L::or(b(), c()))),
        ("a | b -> c", L::implies(L::or(a(), b()), c())),
        ("a -> b -> c", L::implies(a(), L::implies(b(), c()))),
        ("a <-> b -> c", L::equiv(a(), L::implies(b(), c()))),
        ("a -> b <-> c", L::equiv(L::implies(a(), b()), c())),
        ("a <-> b <-> c", L::equiv(a(), L::equiv(b(), c()))),
        ("a <-> b | c", L::equiv(a(), L::or(b(), c()))),
        ("a U b & c", L::and(L::until(a(), b()), c())),
        ("a & b U c", L::and(a(), L::until(b(), c()))),
        ("a | b U c", L::or(a(), L::until(b(), c()))),
        ("a U b U c", L::until(a(), L::until(b(), c()))),
        ("a U b R c", L::until(a(), L::release(b(), c()))),
        ("a R b U c", L::release(a(), L::until(b(), c()))),
        (
            "a R b W c M d",
            L::release(a(), L::weak_until(b(), L::strong_release(c(), d()))),
        ),
        ("a V b U c", L::release(a(), L::until(b(), c()))),
        ("(a U b) U c", L::until(L::until(a(), b()), c())),
        ("!a U b", L::until(L::not(a()), b())),
        ("F a U b", L::until(L::eventually(a()), b())),
        ("a U G b", L::until(a(), L::globally(b()))),
        (
            "<> a U [] b",
            L::until(L::eventually(a()), L::globally(b())),
        ),
        ("!a & b", L::and(L::not(a()), b())),
        ("!F a", L::not(L::eventually(a()))),
        ("G a | b", L::or(L::globally(a()), b())),
        ("!(a & b)", L::not(L::and(a(), b()))),
        ("(a | b) & c", L::and(L::or(a(), b()), c())),
        ("!a U b & c", L::and(L::until(L::not(a()), b()), c())),
        (
            "a -> b U c & d",
            L::implies(a(), L::and(L::until(b(), c()), d())),
        ),
        (
            "[]<> l1 && (!l1 U l2) && <> l3",
            L::and(
                L::and(
                    L::globally(L::eventually(at("l1"))),
                    L::until(L::not(at("l1")), at("l2")),
                ),
                L::eventually(at("l3")),
            ),
        ),
        (
            "[]<> l1 && !l1 U l2 && <> l3",
            L::and(
                L::and(
                    L::globally(L::eventually(at("l1"))),
                    L::until(L::not(at("l1")), at("l2")),
                ),
                L::eventually(at("l3")),
            ),
        ),
    ];
    for (input, expected) in table {
        assert_eq!(p(input), expected, "parsing `{input}`");
    }
}

#[test]
fn every_syntax_form() {
    let table: Vec<(&str, Formula)> = vec![
        ("true", L::True),
        ("false", L::False),
        ("1", L::True),
        ("0", L::False),
        ("TRUE", L::True),
        ("False", L::False),
        ("a", a()),
        ("l1", at("l1")),
        ("e3", at("e3")),
        ("_x", at("_x")),
        ("x_1_y", at("x_1_y")),
        ("\"x y\"", at("x y")),
        ("\"G\"", at("G")),
        ("\"Xray\"", at("Xray")),
        ("!a", L::not(a())),
        ("~a", L::not(a())),
        ("a & b", L::and(a(), b())),
        ("a && b", L::and(a(), b())),
        ("a /\\ b", L::and(a(), b())),
        ("a | b", L::or(a(), b())),
        ("a || b", L::or(a(), b())),
        ("a \\/ b", L::or(a(), b())),
        ("a -> b", L::implies(a(), b())),
        ("a => b", L::implies(a(), b())),
        ("a <-> b", L::equiv(a(), b())),
        ("a <=> b", L::equiv(a(), b())),
        ("F a", L::eventually(a())),
        ("<> a", L::eventually(a())),
        ("<>a", L::eventually(a())),
        ("G a", L::globally(a())),
        ("[] a", L::globally(a())),
        ("[]a", L::globally(a())),
        ("a U b", L::until(a(), b())),
        ("a R b", L::release(a(), b())),
        ("a V b", L::release(a(), b())),
        ("a W b", L::weak_until(a(), b())),
        ("a M b", L::strong_release(a(), b())),
        ("  a\t&\n b  ", L::and(a(), b())),
        ("((a))", a()),
        ("a&&b", L::and(a(), b())),
        ("a&b|c", L::or(L::and(a(), b()), c())),
        ("a->b", L::implies(a(), b())),
        ("a<->b", L::equiv(a(), b())),
        ("!!a", L::not(L::not(a()))),
        ("~!a", L::not(L::not(a()))),
        ("[]<>a", L::globally(L::eventually(a()))),
        ("<>[]a", L::eventually(L::globally(a()))),
        ("[]!a", L::globally(L::not(a()))),
        ("(a)U(b)", L::until(a(), b())),
        ("a U!b", L::until(a(), L::not(b()))),
        ("a U(b)", L::until(a(), b())),
        ("true U a", L::until(L::True, a())),
        ("1 U 0", L::until(L::True, L::False)),
        // mixed syntaxes
        ("[] (a -> <> b) & G !c || F(d)", {
            L::or(
                L::and(
                    L::globally(L::implies(a(), L::eventually(b()))),
                    L::globally(L::not(c())),
                ),
                L::eventually(d()),
            )
        }),
    ];
    for (input, expected) in table {
        assert_eq!(p(input), expected, "parsing `{input}`");
    }
}

#[test]
fn glued_operators() {
    let table: Vec<(&str, Formula)> = vec![
        ("GFa", L::globally(L::eventually(a()))),
        ("FGb", L::eventually(L::globally(b()))),
        ("G!a", L::globally(L::not(a()))),
        ("Fd", L::eventually(d())),
        ("GF(a | b)", L::globally(L::eventually(L::or(a(), b())))),
        ("F!Gb", L::eventually(L::not(L::globally(b())))),
        ("GFGFa", {
            L::globally(L::eventually(L::globally(L::eventually(a()))))
        }),
        ("Foo", L::eventually(at("oo"))),
        ("GFoo", L::globally(L::eventually(at("oo")))),
        ("F_x", L::eventually(at("_x"))),
        ("Fl1", L::eventually(at("l1"))),
        ("Ftrue", L::eventually(L::True)),
        ("GFfalse", L::globally(L::eventually(L::False))),
        ("FALSE", L::False),
        ("GF[]a", { L::globally(L::eventually(L::globally(a()))) }),
        ("G<>a", L::globally(L::eventually(a()))),
        // F, G, X followed by a digit: a proposition, as in Spot
        ("F1", at("F1")),
        ("G2x", at("G2x")),
        ("X0", at("X0")),
        ("FG1", L::eventually(at("G1"))),
        ("GX1", L::globally(at("X1"))),
        // other words are propositions, even with operator letters inside
        ("aUb", at("aUb")),
        ("Room", at("Room")),
        ("Ua", at("Ua")),
        ("Mall U Wall", L::until(at("Mall"), at("Wall"))),
        ("FUa", L::eventually(at("Ua"))),
        ("aFb", at("aFb")),
        // after an operand, a binary letter glued to unary letters
        ("a UFb", L::until(a(), L::eventually(b()))),
        ("a RGc", L::release(a(), L::globally(c()))),
        ("a UGFb", L::until(a(), L::globally(L::eventually(b())))),
        ("(a)UFb", L::until(a(), L::eventually(b()))),
        ("Fa UGb", L::until(L::eventually(a()), L::globally(b()))),
        ("GFa&FGb", {
            L::and(
                L::globally(L::eventually(a())),
                L::eventually(L::globally(b())),
            )
        }),
        ("G(e | f) & Fd U !G(g | Fd | F!Gb)", {
            L::and(
                L::globally(L::or(at("e"), at("f"))),
                L::until(
                    L::eventually(d()),
                    L::not(L::globally(L::or(
                        L::or(at("g"), L::eventually(d())),
                        L::eventually(L::not(L::globally(b()))),
                    ))),
                ),
            )
        }),
    ];
    for (input, expected) in table {
        assert_eq!(p(input), expected, "parsing `{input}`");
    }
}

// --------------------------------------------------------------- errors

#[test]
fn malformed_inputs_give_positioned_errors() {
    use ParseErrorKind::*;
    // (input, kind, 0-based position, words the message must contain)
    let table: Vec<(&str, ParseErrorKind, usize, &str)> = vec![
        ("", Empty, 0, "empty"),
        ("   ", Empty, 0, "empty"),
        ("(a & b", UnclosedParenthesis, 0, "unclosed `(`"),
        ("((a) & b", UnclosedParenthesis, 0, "unclosed `(`"),
        ("G(a & (b | c)", UnclosedParenthesis, 1, "unclosed `(`"),
        ("a & b)", UnmatchedParenthesis, 5, "unmatched `)`"),
        (")", UnmatchedParenthesis, 0, "unmatched `)`"),
        ("(a))", UnmatchedParenthesis, 3, "unmatched `)`"),
        ("GFa )", UnmatchedParenthesis, 4, "unmatched `)`"),
        ("a & )", UnmatchedParenthesis, 4, "unmatched `)`"),
        (
            "(a & )",
            UnexpectedToken,
            5,
            "expected a formula after `&`, found `)`",
        ),
        ("()", UnexpectedToken, 1, "empty parentheses"),
        ("(a b)", UnexpectedToken, 3, "found proposition `b`"),
        ("a # b", UnknownCharacter, 2, "unexpected character `#`"),
        ("a ^ b", UnknownCharacter, 2, "`^`"),
        ("a - > b", UnknownCharacter, 2, "did you mean `->`"),
        ("a <- b", UnknownCharacter, 2, "`<`"),
        ("[a]", UnknownCharacter, 0, "`[`"),
        ("a = b", UnknownCharacter, 2, "`=`"),
        ("a ∧ b", UnknownCharacter, 2, "`∧`"),
        ("é U a", UnknownCharacter, 0, "`é`"),
        ("a, b", UnknownCharacter, 1, "`,`"),
        ("X a", NextOperator, 0, "stutter-invariant"),
        ("G X a", NextOperator, 2, "LTL without next"),
        ("GXa", NextOperator, 1, "next operator `X`"),
        ("Xray", NextOperator, 0, "double quotes"),
        ("a U X b", NextOperator, 4, "stutter-invariant"),
        ("a X b", NextOperator, 2, "stutter-invariant"),
        ("XFa", NextOperator, 0, "stutter-invariant"),
        ("a UXb", NextOperator, 3, "stutter-invariant"),
        (
            "a &",
            UnexpectedEnd,
            3,
            "expected a formula after `&`, found end of input",
        ),
        ("a U", UnexpectedEnd, 3, "after `U`"),
        ("a -> ", UnexpectedEnd, 5, "after `->`"),
        ("!", UnexpectedEnd, 1, "after `!`"),
        ("F", UnexpectedEnd, 1, "after `F`"),
        ("[]", UnexpectedEnd, 2, "after `[]`"),
        ("G(", UnexpectedEnd, 2, "after `(`"),
        ("U b", UnexpectedToken, 0, "binary operator `U`"),
        ("& b", UnexpectedToken, 0, "binary operator `&`"),
        (
            "a & & b",
            UnexpectedToken,
            4,
            "expected a formula after `&`",
        ),
        ("a U U b", UnexpectedToken, 4, "binary operator `U`"),
        ("FU", UnexpectedToken, 1, "binary operator `U`"),
        ("a b", UnexpectedToken, 2, "found proposition `b`"),
        ("a U b c", UnexpectedToken, 6, "operator such as"),
        ("a Ub", UnexpectedToken, 2, "found proposition `Ub`"),
        ("a !b", UnexpectedToken, 2, "found operator `!`"),
        ("a (b)", UnexpectedToken, 2, "found `(`"),
        ("12", BadNumber, 0, "`12`"),
        ("a & 2b", BadNumber, 4, "cannot start with a digit"),
        ("\"abc", BadQuote, 0, "unclosed"),
        ("a U \"\"", BadQuote, 4, "empty"),
    ];
    for (input, kind, position, words) in table {
        let err = match parse(input) {
            Ok(f) => panic!("`{input}` should not parse, got {f:?}"),
            Err(e) => e,
        };
        assert_eq!(
            (err.kind, err.position),
            (kind, position),
            "`{input}`: {err}\n{}",
            err.render(input)
        );
        assert!(
            err.message.contains(words),
            "`{input}`: message `{}` lacks `{words}`",
            err.message
        );
        assert!(err.width >= 1);
        // the rendering holds the input line and a caret at the position
        let rendered = err.render(input);
        let caret_line = rendered.lines().last().unwrap_or("");
        assert_eq!(
            caret_line
                .find('^')
                .map(|byte| caret_line[..byte].chars().count()),
            Some(position),
            "`{input}` rendered as\n{rendered}"
        );
        assert!(rendered.contains(&err.message));
    }
}

#[test]
fn render_shows_a_caret_under_the_mistake() {
    let input = "G(a & )";
    let err = parse(input).unwrap_err();
    assert_eq!(
        err.render(input),
        "G(a & )\n      ^ expected a formula after `&`, found `)`"
    );
    assert_eq!(
        err.to_string(),
        "expected a formula after `&`, found `)` (at column 7)"
    );
    let input = "a U\tb Ub";
    let err = parse(input).unwrap_err();
    assert_eq!(err.position, 6);
    assert_eq!(err.width, 2);
    assert!(err.render(input).starts_with("a U\tb Ub\n   \t  ^^ "));
    let input = "a &\nb &\n(c";
    let err = parse(input).unwrap_err();
    assert_eq!(err.kind, ParseErrorKind::UnclosedParenthesis);
    assert_eq!(err.position, 8);
    assert!(err.render(input).starts_with("line 3:\n(c\n^ unclosed"));
    // rendering against another string or an empty one does not panic
    let _ = err.render("");
    let _ = err.render("x");
}

#[test]
fn nesting_is_bounded_and_errors_do_not_overflow_the_stack() {
    let deep_parens = format!("{}a{}", "(".repeat(5000), ")".repeat(5000));
    let deep_nots = format!("{}a", "!".repeat(5000));
    let glued = format!("{}a", "GF".repeat(5000));
    let right_chain = format!("{}a", "a U ".repeat(5000));
    for input in [deep_parens, deep_nots, glued, right_chain] {
        let err = parse(&input).unwrap_err();
        assert_eq!(err.kind, ParseErrorKind::TooDeep, "{}", &input[..20]);
        assert!(err.message.contains("too deeply"));
    }
    // A flat chain of `&` is not nesting (`Formula::chain`): it parses shallow.
    let left_chain = format!("{}a", "a & ".repeat(5000));
    let f = parse(&left_chain).expect("a chain parses");
    assert!(f.depth() < 32, "depth {}", f.depth());
    // formulas close to the limit work with every function, on a test
    // thread's default stack
    let near = MAX_DEPTH - 10;
    let inputs = [
        format!("{}a", "!".repeat(near)),
        format!("{}a", "G".repeat(near)),
        format!("{}a", "a U ".repeat(near)),
        format!("{}a", "b & ".repeat(near)),
        format!("{}a{}", "(a R ".repeat(near / 4), ")".repeat(near / 4)),
    ];
    let props = names(2);
    for input in inputs {
        let f = p(&input);
        assert!(f.depth() <= MAX_DEPTH);
        assert_eq!(parse(&f.to_string()).as_ref(), Ok(&f));
        let _ = parse(&f.to_ltl2ba());
        let n = f.nnf();
        let s = f.simplify();
        assert_eq!(
            lasso::holds(&f, &props, &[1, 2], &[3, 0]),
            lasso::holds(&n, &props, &[1, 2], &[3, 0])
        );
        assert_eq!(
            lasso::holds(&f, &props, &[1, 2], &[3, 0]),
            lasso::holds(&s, &props, &[1, 2], &[3, 0])
        );
        assert!(!f.props().is_empty() && f.size() > near / 4);
    }
}

// ------------------------------------------------------------- printing

#[test]
fn display_prints_spot_syntax_with_needed_parentheses() {
    let table: Vec<(Formula, &str)> = vec![
        (L::and(L::and(a(), b()), c()), "a & b & c"),
        (L::and(a(), L::and(b(), c())), "a & (b & c)"),
        (L::or(L::and(a(), b()), c()), "a & b | c"),
        (L::and(L::or(a(), b()), c()), "(a | b) & c"),
        (L::until(a(), L::until(b(), c())), "a U b U c"),
        (L::until(L::until(a(), b()), c()), "(a U b) U c"),
        (L::until(L::and(a(), b()), c()), "(a & b) U c"),
        (L::and(L::until(a(), b()), c()), "a U b & c"),
        (L::implies(L::implies(a(), b()), c()), "(a -> b) -> c"),
        (L::implies(a(), L::implies(b(), c())), "a -> b -> c"),
        (L::equiv(L::implies(a(), b()), c()), "a -> b <-> c"),
        (L::implies(L::equiv(a(), b()), c()), "(a <-> b) -> c"),
        (L::not(L::and(a(), b())), "!(a & b)"),
        (L::globally(L::eventually(a())), "GFa"),
        (L::eventually(L::not(L::globally(b()))), "F!Gb"),
        (L::globally(L::or(a(), b())), "G(a | b)"),
        (L::not(L::until(a(), b())), "!(a U b)"),
        (L::release(a(), b()), "a R b"),
        (L::weak_until(a(), b()), "a W b"),
        (L::strong_release(a(), b()), "a M b"),
        (L::True, "1"),
        (L::False, "0"),
        (L::eventually(L::True), "F 1"),
        (L::not(L::False), "!0"),
        (at("F1"), "F1"),
        (L::globally(at("F1")), "GF1"),
        (at("Foo"), "\"Foo\""),
        (at("true"), "\"true\""),
        (at("U"), "\"U\""),
        (at("x y"), "\"x y\""),
        (at("1a"), "\"1a\""),
        (at(""), "\"\""),
    ];
    for (f, expected) in table {
        assert_eq!(f.to_string(), expected, "{f:?}");
        if !matches!(&f, Formula::Atom(n) if n.is_empty()) {
            assert_eq!(p(expected), f, "`{expected}` reads back");
        }
    }
}

#[test]
fn ltl2ba_printing_parenthesises_every_binary_operator() {
    let table = [
        ("a | b & c", "(a || (b && c))"),
        ("a & b | c", "((a && b) || c)"),
        (
            "[]<> l1 && (!l1 U l2) && <> l3",
            "(([]<>l1 && (!l1 U l2)) && <>l3)",
        ),
        ("G(a -> F b)", "[](a -> <>b)"),
        ("a R b", "(a V b)"),
        ("a <-> !b", "(a <-> !b)"),
        ("a W b", "(b V (a || b))"),
        ("a M b", "(b U (a && b))"),
        ("1 U 0", "(true U false)"),
        ("!F!a", "!<>!a"),
    ];
    for (input, expected) in table {
        let f = p(input);
        assert_eq!(f.to_ltl2ba(), expected, "`{input}`");
        let back = p(expected);
        if input.contains('W') || input.contains('M') {
            assert_eq!(back, f.nnf(), "`{input}`");
        } else {
            assert_eq!(back, f, "`{input}`");
        }
    }
}

#[test]
fn print_parse_round_trips_on_random_formulas() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed(1));
    // plain names, and names that need quoting or look like operators
    let odd = [
        "F1", "Ua", "x y", "true", "U", "Foo", "G", "aUb", "_", "X0", "m",
    ];
    let props = names(4);
    let props: Vec<&str> = props.iter().map(String::as_str).collect();
    for i in 0..4000 {
        let size = 1 + i % 40;
        let f = if i % 4 == 3 {
            random::random_formula_with(&mut rng, &odd, size, &Weights::default())
        } else {
            random::random_formula_with(&mut rng, &props, size, &Weights::default())
        };
        let text = f.to_string();
        match parse(&text) {
            Ok(g) => assert_eq!(g, f, "`{text}` read back differently"),
            Err(e) => panic!("`{text}` ({f:?}) does not read back:\n{}", e.render(&text)),
        }
        if i % 4 != 3 {
            let text = f.to_ltl2ba();
            let g = match parse(&text) {
                Ok(g) => g,
                Err(e) => panic!("`{text}` does not read back:\n{}", e.render(&text)),
            };
            if !text.contains('W') && !text.contains('M') && f == g {
                continue;
            }
            // W and M are expanded: same meaning
            let names = names(4);
            for _ in 0..5 {
                let (pre, cyc) = random::random_lasso(&mut rng, 4, 3, 3);
                assert_eq!(
                    lasso::holds(&f, &names, &pre, &cyc),
                    lasso::holds(&g, &names, &pre, &cyc),
                    "{f} vs its ltl2ba form {text} on {}",
                    word_string(&names, &pre, &cyc)
                );
            }
        }
    }
}

#[test]
fn corpus_formulas_parse_and_round_trip() {
    // The shipped copy: the same bytes as shared/corpus (next test).
    let text = nngtl::generate::SHIPPED_CORPUS;
    assert!(text.lines().count() > 29_000, "the whole corpus");
    let allowed = names(7);
    let mut count = 0;
    for (line_no, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f = match parse(line) {
            Ok(f) => f,
            Err(e) => panic!("corpus line {}:\n{}", line_no + 1, e.render(line)),
        };
        assert!(f.props().iter().all(|n| allowed.contains(n)), "{line}");
        assert_eq!(p(&f.to_string()), f, "line {}", line_no + 1);
        assert_eq!(p(&f.to_ltl2ba()), f, "line {}", line_no + 1);
        count += 1;
    }
    assert!(count > 29_000, "only {count} corpus formulas");
}

// ------------------------------------------------------------ fuzzing

const SOUP: &[&str] = &[
    "a", "b", "l1", "Room", "(", ")", "!", "~", "&", "&&", "|", "||", "->", "<->", "=>", "<=>",
    "[]", "<>", "F", "G", "U", "R", "V", "W", "M", "X", "true", "false", "0", "1", "GF", "Fa",
    "FGb", "UF", "\"p q\"", "aUb", "-", "<", "[", "#", "/\\", "\\/", "12", "\"", "é", "\t",
];

fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec((0..SOUP.len(), prop::bool::ANY), 0..24).prop_map(|tokens| {
        let mut s = String::new();
        for (i, space) in tokens {
            s.push_str(SOUP[i]);
            if space {
                s.push(' ');
            }
        }
        s
    })
}

/// What must hold for any input: no panic, a sane error, or a formula that
/// prints and reads back and keeps its meaning through nnf and simplify.
fn check_any_input(input: &str) -> Result<(), TestCaseError> {
    match parse(input) {
        Err(e) => {
            prop_assert!(e.position <= input.chars().count());
            prop_assert!(!e.message.is_empty());
            let _ = e.render(input);
        }
        Ok(f) => {
            prop_assert_eq!(parse(&f.to_string()), Ok(f.clone()));
            let props = f.props();
            let props: Vec<String> = props.into_iter().take(64).collect();
            let (n, s) = (f.nnf(), f.simplify());
            prop_assert!(n.is_nnf());
            for (pre, cyc) in [
                (vec![], vec![0u64]),
                (vec![1, 2], vec![3, 5]),
                (vec![7], vec![0, u64::MAX]),
            ] {
                let want = lasso::holds(&f, &props, &pre, &cyc);
                prop_assert_eq!(&lasso::holds(&n, &props, &pre, &cyc), &want);
                prop_assert_eq!(&lasso::holds(&s, &props, &pre, &cyc), &want);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn parser_never_panics_on_arbitrary_strings(input in ".{0,40}") {
        check_any_input(&input)?;
    }

    #[test]
    fn parser_never_panics_on_ascii(input in "[ -~\t\n]{0,40}") {
        check_any_input(&input)?;
    }

    #[test]
    fn parser_never_panics_on_token_soup(input in token_soup()) {
        check_any_input(&input)?;
    }
}

// ------------------------------------------------------- lasso evaluator

#[test]
fn lasso_evaluator_hand_checks() {
    // letters over [a, b, c]: a = 1, b = 2, c = 4
    let props = names(3);
    let table: Vec<(&str, &[u64], &[u64], bool)> = vec![
        ("true", &[], &[0], true),
        ("false", &[], &[7], false),
        ("a", &[1], &[0], true),
        ("a", &[0], &[1], false),
        ("a", &[], &[1], true),
        ("z", &[], &[7], false),
        ("!a", &[0], &[1], true),
        ("!a", &[1], &[0], false),
        ("a & b", &[3], &[0], true),
        ("a & b", &[1], &[3], false),
        ("a | b", &[2], &[0], true),
        ("a | b", &[4], &[3], false),
        ("a -> b", &[0], &[0], true),
        ("a -> b", &[1], &[0], false),
        ("a -> b", &[3], &[0], true),
        ("a <-> b", &[3], &[0], true),
        ("a <-> b", &[0], &[3], true),
        ("a <-> b", &[2], &[0], false),
        ("F a", &[0, 0], &[1], true),
        ("F a", &[1], &[0], true),
        ("F a", &[], &[0], false),
        ("F a", &[0, 0, 0], &[0, 2], false),
        ("F a", &[0], &[0, 0, 1], true),
        ("G a", &[1, 1], &[1], true),
        ("G a", &[1], &[1, 0], false),
        ("G a", &[0], &[1], false),
        ("G a", &[], &[1, 1, 1], true),
        ("GF a", &[], &[0, 0, 1], true),
        ("GF a", &[1, 1], &[0], false),
        ("FG a", &[0], &[1], true),
        ("FG a", &[1], &[1, 0], false),
        ("a U b", &[1, 1], &[2], true),
        ("a U b", &[1, 0], &[2], false),
        ("a U b", &[], &[1], false),
        ("a U b", &[2], &[0], true),
        ("a U b", &[0], &[1, 2], false),
        ("a U b", &[], &[1, 1, 2], true),
        ("a R b", &[], &[2], true),
        ("a R b", &[2, 3], &[0], true),
        ("a R b", &[2, 1], &[0], false),
        ("a R b", &[2, 2, 0], &[2], false),
        ("a R b", &[3], &[0], true),
        ("a R b", &[], &[2, 6], true),
        ("a W b", &[], &[1], true),
        ("a W b", &[1], &[0], false),
        ("a W b", &[1, 2], &[0], true),
        ("a W b", &[0], &[2], false),
        ("a M b", &[], &[2], false),
        ("a M b", &[2, 3], &[0], true),
        ("a M b", &[2], &[3], true),
        ("a M b", &[0], &[3], false),
        ("a M b", &[2, 1], &[3], false),
        ("G(a -> F b)", &[], &[1, 0, 2], true),
        ("G(a -> F b)", &[2], &[1], false),
        ("G(a -> F b)", &[1], &[0, 2], true),
        ("G(a | b)", &[4], &[1, 2], false),
        ("G(a | b)", &[1], &[1, 2], true),
        ("F G b", &[1, 2], &[2, 2], true),
        ("!a U (b & c)", &[0, 0], &[6], true),
        ("!a U (b & c)", &[0, 1], &[6], false),
        ("F(a & F(b & F c))", &[4, 2, 1], &[0], false),
        ("F(a & F(b & F c))", &[], &[1, 2, 4], true),
    ];
    for (input, prefix, cycle, expected) in table {
        let f = p(input);
        assert_eq!(
            lasso::holds(&f, &props, prefix, cycle),
            Ok(expected),
            "`{input}` on {}",
            word_string(&props, prefix, cycle)
        );
        // and its negation the other way
        assert_eq!(
            lasso::holds(&Formula::not(f), &props, prefix, cycle),
            Ok(!expected),
            "`!({input})` on {}",
            word_string(&props, prefix, cycle)
        );
    }
}

#[test]
fn lasso_evaluate_gives_every_position_and_errors_are_reported() {
    let props = names(2);
    // positions: 0 {a}, 1 {}, then cycle 2 {a}, 3 {b}, back to 2
    let f = p("a U b");
    assert_eq!(
        lasso::evaluate(&f, &props, &[1, 0], &[1, 2]),
        Ok(vec![false, false, true, true])
    );
    assert_eq!(
        lasso::evaluate(&p("G F b"), &props, &[1, 0], &[1, 2]),
        Ok(vec![true; 4])
    );
    assert_eq!(
        lasso::evaluate(&p("F !a"), &props, &[1, 1], &[1]),
        Ok(vec![false; 3])
    );
    assert_eq!(
        lasso::holds(&f, &props, &[1], &[]),
        Err(LassoError::EmptyCycle)
    );
    let many: Vec<String> = (0..65).map(|i| format!("p{i}")).collect();
    assert_eq!(
        lasso::holds(&f, &many, &[], &[0]),
        Err(LassoError::TooManyProps { count: 65 })
    );
    // the paper's case study: l2, then l3, then l1 forever
    let case = p("[]<> l1 && (!l1 U l2) && <> l3");
    let props = ["l1".to_string(), "l2".to_string(), "l3".to_string()];
    assert_eq!(
        lasso::holds(&case, &props, &[0b010, 0b100], &[0b001]),
        Ok(true)
    );
    assert_eq!(
        lasso::holds(&case, &props, &[0b001, 0b010, 0b100], &[0b001]),
        Ok(false)
    );
    assert_eq!(lasso::holds(&case, &props, &[0b010], &[0b001]), Ok(false));
    // props listed twice: the first index counts; bits beyond props ignored
    let twice = ["a".to_string(), "a".to_string()];
    assert_eq!(lasso::holds(&p("a"), &twice, &[], &[0b10]), Ok(false));
    assert_eq!(lasso::holds(&p("G a"), &names(1), &[], &[0b11]), Ok(true));
}

/// An evaluator written straight from the definitions with bounded
/// quantifiers, independent of the fixpoint one: from position i the word
/// has no suffixes other than those at positions i..max(i, |prefix|) + |cycle|.
fn brute(f: &Formula, props: &[String], prefix: &[u64], cycle: &[u64], i: usize) -> bool {
    let ev = |g: &Formula, k: usize| brute(g, props, prefix, cycle, k);
    let horizon = i.max(prefix.len()) + cycle.len();
    let until =
        |x: &Formula, y: &Formula| (i..horizon).any(|k| ev(y, k) && (i..k).all(|j| ev(x, j)));
    let release =
        |x: &Formula, y: &Formula| (i..horizon).all(|k| ev(y, k) || (i..k).any(|j| ev(x, j)));
    match f {
        Formula::True => true,
        Formula::False => false,
        Formula::Atom(name) => {
            let letter = if i < prefix.len() {
                prefix[i]
            } else {
                cycle[(i - prefix.len()) % cycle.len()]
            };
            props
                .iter()
                .position(|n| n == name)
                .is_some_and(|bit| (letter >> bit) & 1 == 1)
        }
        Formula::Not(x) => !ev(x, i),
        Formula::And(x, y) => ev(x, i) && ev(y, i),
        Formula::Or(x, y) => ev(x, i) || ev(y, i),
        Formula::Implies(x, y) => !ev(x, i) || ev(y, i),
        Formula::Equiv(x, y) => ev(x, i) == ev(y, i),
        Formula::Until(x, y) => until(x, y),
        Formula::Release(x, y) => release(x, y),
        // x W y: x U y, or x forever
        Formula::WeakUntil(x, y) => until(x, y) || (i..horizon).all(|k| ev(x, k)),
        // x M y: y up to and including a point where x and y hold
        Formula::StrongRelease(x, y) => {
            (i..horizon).any(|k| ev(x, k) && ev(y, k) && (i..k).all(|j| ev(y, j)))
        }
        Formula::Eventually(x) => (i..horizon).any(|k| ev(x, k)),
        Formula::Globally(x) => (i..horizon).all(|k| ev(x, k)),
    }
}

#[test]
fn lasso_evaluator_agrees_with_the_definitions() {
    let mut rng = ChaCha8Rng::seed_from_u64(seed(2));
    let props = names(3);
    for i in 0..1500 {
        let f = random::random_formula(&mut rng, 3, 1 + i % 12);
        for _ in 0..6 {
            let (pre, cyc) = random::random_lasso(&mut rng, 3, 3, 3);
            let fast = lasso::evaluate(&f, &props, &pre, &cyc).unwrap();
            for (pos, &value) in fast.iter().enumerate() {
                assert_eq!(
                    value,
                    brute(&f, &props, &pre, &cyc, pos),
                    "`{f}` at position {pos} of {}",
                    word_string(&props, &pre, &cyc)
                );
            }
        }
    }
}

// ------------------------------------------------------- nnf, simplify

#[test]
fn nnf_of_each_operator() {
    let table = [
        ("!(a U b)", "!a R !b"),
        ("!(a R b)", "!a U !b"),
        ("a W b", "b R (a | b)"),
        ("!(a W b)", "!b U (!a & !b)"),
        ("a M b", "b U (a & b)"),
        ("!(a M b)", "!b R (!a | !b)"),
        ("a -> b", "!a | b"),
        ("!(a -> b)", "a & !b"),
        ("a <-> b", "a & b | !a & !b"),
        ("!(a <-> b)", "a & !b | !a & b"),
        ("!F a", "G !a"),
        ("!G a", "F !a"),
        ("!!a", "a"),
        ("!true", "false"),
        ("!false", "true"),
        ("!(a & !b)", "!a | b"),
        ("!(a | b)", "!a & !b"),
        ("!GF(a -> b)", "FG(a & !b)"),
        ("G(a -> F b)", "G(!a | F b)"),
    ];
    for (input, expected) in table {
        let n = p(input).nnf();
        assert_eq!(n, p(expected), "nnf(`{input}`) = `{n}`");
        assert!(n.is_nnf());
    }
    assert!(!p("a W b").is_nnf() && !p("!(a & b)").is_nnf() && p("!a U F b").is_nnf());
}

#[test]
fn simplify_applies_each_law() {
    let table = [
        // constants
        ("!true", "false"),
        ("a & true", "a"),
        ("a & false", "false"),
        ("a | true", "true"),
        ("false | a", "a"),
        ("false -> a", "true"),
        ("true -> a", "a"),
        ("a -> true", "true"),
        ("a -> false", "!a"),
        ("true <-> a", "a"),
        ("a <-> false", "!a"),
        ("F true", "true"),
        ("G false", "false"),
        ("a U true", "true"),
        ("a U false", "false"),
        ("false U a", "a"),
        ("true U a", "F a"),
        ("a R false", "false"),
        ("a R true", "true"),
        ("true R a", "a"),
        ("false R a", "G a"),
        ("a W true", "true"),
        ("a W false", "G a"),
        ("false W a", "a"),
        ("true W a", "true"),
        ("a M false", "false"),
        ("a M true", "F a"),
        ("false M a", "false"),
        ("true M a", "a"),
        // double negation, idempotence
        ("!!a", "a"),
        ("a & a", "a"),
        ("a | b | a", "a | b"),
        ("a U a", "a"),
        ("a R a", "a"),
        ("a -> a", "true"),
        ("a <-> a", "true"),
        ("F F a", "F a"),
        ("G G a", "G a"),
        // contradiction, excluded middle, absorption, reflexivity
        ("a & !a", "false"),
        ("a & b & !a", "false"),
        ("G b | !G b", "true"),
        ("a & (a | b)", "a"),
        ("a | a & b", "a"),
        ("a & F a", "a"),
        ("a & G a", "G a"),
        ("a | F a", "F a"),
        ("a | G a", "a"),
        // nested until / release
        ("a U (a U b)", "a U b"),
        ("(a U b) U b", "a U b"),
        ("a R (a R b)", "a R b"),
        ("(a R b) R b", "a R b"),
        ("a W (a W b)", "a W b"),
        ("(a M b) M b", "a M b"),
        ("a U F b", "F b"),
        ("a R G b", "G b"),
        ("F(a U b)", "F b"),
        ("F(a M b)", "F(a & b)"),
        ("G(a R b)", "G b"),
        ("G(a W b)", "G(a | b)"),
        // alternation
        ("F G F a", "G F a"),
        ("G F G a", "F G a"),
        ("F F G F a", "G F a"),
        // merging
        ("F a | F b", "F(a | b)"),
        ("G a & G b", "G(a & b)"),
        ("GF a | GF b", "GF(a | b)"),
        ("FG a & FG b", "FG(a & b)"),
        ("GF a & GF b", "G(F a & F b)"),
        ("(a U c) & (b U c)", "(a & b) U c"),
        ("(a U b) | (a U c)", "a U (b | c)"),
        ("(a R b) & (a R c)", "a R (b & c)"),
        ("(a R c) | (b R c)", "(a | b) R c"),
        // several at once, to a fixpoint
        ("G(true U (a & a)) | false", "GF a"),
        ("(a & true) U ((a | false) U b)", "a U b"),
        ("!(!a) & G(b R (c R true))", "a"),
        ("F a | b | F c", "F(a | c) | b"),
    ];
    let props = names(3);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (input, expected) in table {
        let f = p(input);
        let s = f.simplify();
        assert_eq!(s, p(expected), "simplify(`{input}`) = `{s}`");
        // every law is an equivalence
        for _ in 0..50 {
            let (pre, cyc) = random::random_lasso(&mut rng, 3, 3, 3);
            assert_eq!(
                lasso::holds(&f, &props, &pre, &cyc),
                lasso::holds(&s, &props, &pre, &cyc),
                "`{input}` = `{s}` fails on {}",
                word_string(&props, &pre, &cyc)
            );
        }
    }
    // things that must stay
    for keep in [
        "a U b",
        "a & b",
        "G F a",
        "F G a",
        "a R b",
        "F(a & G b)",
        "a U !a",
    ] {
        assert_eq!(p(keep).simplify(), p(keep), "`{keep}` is already simple");
    }
}

#[test]
fn nnf_and_simplify_preserve_semantics_on_random_formulas() {
    let seed = seed(4);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let props = names(3);
    let weights = [Weights::default(), Weights::corpus_like()];
    for i in 0..3000 {
        // one to three propositions: with few, repeated subformulas (and so
        // the idempotence, absorption and merging laws) are common
        let prop_refs: Vec<&str> = props.iter().take(1 + i % 3).map(String::as_str).collect();
        let f = random::random_formula_with(&mut rng, &prop_refs, 1 + i % 30, &weights[i % 2]);
        let n = f.nnf();
        let s = f.simplify();
        let ns = n.simplify();
        assert!(n.is_nnf(), "nnf(`{f}`) = `{n}`");
        assert!(ns.is_nnf(), "simplify(nnf(`{f}`)) = `{ns}`");
        assert!(s.size() <= f.size(), "simplify(`{f}`) = `{s}` grew");
        assert_eq!(s.simplify(), s, "simplify is not idempotent on `{f}`");
        for _ in 0..12 {
            let (pre, cyc) = random::random_lasso(&mut rng, 3, 4, 4);
            let want = lasso::holds(&f, &props, &pre, &cyc).unwrap();
            for (what, g) in [("nnf", &n), ("simplify", &s), ("simplify(nnf)", &ns)] {
                assert_eq!(
                    lasso::holds(g, &props, &pre, &cyc).unwrap(),
                    want,
                    "seed {seed}: {what}(`{f}`) = `{g}` differs on {}",
                    word_string(&props, &pre, &cyc)
                );
            }
        }
    }
}

// ------------------------------------------------ props, size, random

#[test]
fn props_size_and_depth() {
    assert_eq!(p("b U (a & b) | G c1 | Fb").props(), ["a", "b", "c1"]);
    assert!(p("true U false").props().is_empty());
    assert_eq!(p("a U !b").size(), 4);
    assert_eq!(p("GFa").size(), 3);
    assert_eq!(p("a").size(), 1);
    assert_eq!(p("a U !b").depth(), 3);
    assert!(p("a").is_literal() && p("!a").is_literal() && !p("!!a").is_literal());
    assert_eq!("G F a".parse::<Formula>(), Ok(p("GFa")));
    assert_eq!(p("a U b").children(), [&a(), &b()]);
}

#[test]
fn random_formulas_have_the_asked_size_and_are_deterministic() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for size in 1..60 {
        for _ in 0..20 {
            let f = random::random_formula(&mut rng, 7, size);
            assert_eq!(f.size(), size, "{f}");
            assert!(
                f.props()
                    .iter()
                    .all(|n| ["a", "b", "c", "d", "e", "f", "g"].contains(&n.as_str()))
            );
        }
    }
    let draw = |seed: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..50)
            .map(|_| random::random_formula(&mut rng, 4, 15))
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(9), draw(9));
    assert_ne!(draw(9), draw(10));
    // every operator shows up
    let all: Vec<Formula> = draw(11);
    let text: String = all.iter().map(|f| f.to_string()).collect();
    for op in [
        "!", "F", "G", "&", "|", "->", "<->", " U ", " R ", " W ", " M ",
    ] {
        assert!(text.contains(op), "no `{op}` in 50 random formulas");
    }
    // edge cases: no props, size 0, all weights zero
    assert!(random::random_formula(&mut rng, 0, 5).props().is_empty());
    assert_eq!(random::random_formula(&mut rng, 3, 0).size(), 1);
    let zero = Weights {
        props: 0,
        true_: 0,
        false_: 0,
        not: 0,
        eventually: 0,
        globally: 0,
        and: 0,
        or: 0,
        implies: 0,
        equiv: 0,
        until: 0,
        release: 0,
        weak_until: 0,
        strong_release: 0,
    };
    assert_eq!(
        random::random_formula_with(&mut rng, &["a"], 4, &zero).size(),
        4
    );
    // corpus-like weights use only the corpus operators
    let f = random::random_formula_with(&mut rng, &["a", "b"], 40, &Weights::corpus_like());
    let text = f.to_string();
    for op in ["->", " R ", " W ", " M ", "1", "0"] {
        assert!(!text.contains(op), "`{op}` in `{text}`");
    }
    assert_eq!(random::prop_names(3), ["a", "b", "c"]);
    assert_eq!(random::prop_names(27)[26], "p26");
}

#[test]
fn random_lassos() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..200 {
        let (pre, cyc) = random::random_lasso(&mut rng, 3, 4, 5);
        assert!(pre.len() <= 4 && (1..=5).contains(&cyc.len()));
        assert!(pre.iter().chain(&cyc).all(|l| *l < 8));
        let (pre, cyc) = random::random_exclusive_lasso(&mut rng, 3, 4, 5);
        assert!(!cyc.is_empty());
        assert!(
            pre.iter()
                .chain(&cyc)
                .all(|l| l.count_ones() <= 1 && *l < 8)
        );
    }
    let (_, cyc) = random::random_lasso(&mut rng, 0, 0, 0);
    assert_eq!(cyc, [0]);
}

#[test]
fn shipped_corpus_is_the_shared_one() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/spot-randltl.txt");
    match std::fs::read_to_string(&path) {
        Ok(text) => assert!(
            text == nngtl::generate::SHIPPED_CORPUS,
            "data/spot-randltl.txt differs from {}",
            path.display()
        ),
        // Under CI the shared folder must be there: a missing one is a
        // broken checkout, not a reason to pass.
        Err(e) if std::env::var_os("CI").is_some_and(|v| v == "true") => {
            panic!("CI=true but {} cannot be read: {e}", path.display())
        }
        Err(e) => println!(
            "skipped: {} cannot be read ({e}); under CI=true this fails",
            path.display()
        ),
    }
}
