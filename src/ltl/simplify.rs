//! Simplifying rewrites, each an LTL law.

use super::Formula;

/// Most rounds of bottom-up rewriting; every rule shrinks the formula (or
/// trades a `W`/`M` for a Boolean operator), so the fixpoint comes long
/// before.
const MAX_ROUNDS: usize = 64;

impl Formula {
    /// An equivalent formula, simplified by rewriting bottom-up to a
    /// fixpoint with the laws below (`a`, `b`, `c` are any formulas, `≡` is
    /// syntactic equality after simplification).
    ///
    /// * Constants: `!true = false`, `!false = true`, `true & a = a`,
    ///   `false & a = false`, `true | a = true`, `false | a = a`,
    ///   `false -> a = true`, `true -> a = a`, `a -> true = true`,
    ///   `a -> false = !a`, `true <-> a = a`, `false <-> a = !a`,
    ///   `F true = true`, `F false = false`, `G true = true`,
    ///   `G false = false`, `a U true = true`, `a U false = false`,
    ///   `false U a = a`, `true U a = F a`, `a R false = false`,
    ///   `a R true = true`, `true R a = a`, `false R a = G a`,
    ///   `a W true = true`, `a W false = G a`, `false W a = a`,
    ///   `true W a = true`, `a M false = false`, `a M true = F a`,
    ///   `false M a = false`, `true M a = a`.
    /// * Double negation: `!!a = a`.
    /// * Idempotence: `a & a = a`, `a | a = a`, `a U a = a`, `a R a = a`,
    ///   `a W a = a`, `a M a = a`, `a -> a = true`, `a <-> a = true`,
    ///   `F F a = F a`, `G G a = G a`.
    /// * Contradiction and excluded middle: `a & !a = false`,
    ///   `a | !a = true`.
    /// * Absorption: `a & (a | b) = a`, `a | (a & b) = a`.
    /// * Reflexivity of `F`/`G` (`G a` implies `a`, `a` implies `F a`):
    ///   `a & F a = a`, `a & G a = G a`, `a | F a = F a`, `a | G a = a`.
    /// * Nested until/release: `a U (a U b) = a U b`, `(a U b) U b = a U b`,
    ///   and the same for `R`, `W`, `M`; `a U F b = F b`, `a R G b = G b`,
    ///   `F (a U b) = F b`, `F (a M b) = F (a & b)`, `G (a R b) = G b`,
    ///   `G (a W b) = G (a | b)`.
    /// * Alternation: `F G F a = G F a`, `G F G a = F G a`.
    /// * Distribution, merging two operands of a conjunction or disjunction
    ///   into one: `F a | F b = F (a | b)`, `G a & G b = G (a & b)`,
    ///   `G F a | G F b = G F (a | b)`, `F G a & F G b = F G (a & b)`,
    ///   `(a U c) & (b U c) = (a & b) U c`, `(a U b) | (a U c) = a U (b | c)`,
    ///   `(a R b) & (a R c) = a R (b & c)`, `(a R c) | (b R c) = (a | b) R c`.
    ///
    /// Chains of `&` (and of `|`) are treated as one list for these laws and
    /// rebuilt in their original order as the parser builds them
    /// ([`Formula::chain`]: left-associated up to [`crate::ltl::CHAIN_RUN`]
    /// operands, balanced beyond). `F (a | b)` is not
    /// split into `F a | F b`: the merged form is smaller.
    ///
    /// The rewrites introduce no operator outside negation normal form, so
    /// `f.nnf().simplify()` is in negation normal form.
    pub fn simplify(&self) -> Formula {
        let mut current = simplify_once(self);
        for _ in 0..MAX_ROUNDS {
            let next = simplify_once(&current);
            if next == current {
                break;
            }
            current = next;
        }
        current
    }
}

fn bx(f: Formula) -> Box<Formula> {
    Box::new(f)
}

/// Simplifies the children, then rewrites the root while a law applies.
fn simplify_once(f: &Formula) -> Formula {
    let s = |a: &Formula| bx(simplify_once(a));
    let mut current = match f {
        Formula::True | Formula::False | Formula::Atom(_) => return f.clone(),
        Formula::Not(a) => Formula::Not(s(a)),
        Formula::And(a, b) => Formula::And(s(a), s(b)),
        Formula::Or(a, b) => Formula::Or(s(a), s(b)),
        Formula::Implies(a, b) => Formula::Implies(s(a), s(b)),
        Formula::Equiv(a, b) => Formula::Equiv(s(a), s(b)),
        Formula::Until(a, b) => Formula::Until(s(a), s(b)),
        Formula::Release(a, b) => Formula::Release(s(a), s(b)),
        Formula::WeakUntil(a, b) => Formula::WeakUntil(s(a), s(b)),
        Formula::StrongRelease(a, b) => Formula::StrongRelease(s(a), s(b)),
        Formula::Eventually(a) => Formula::Eventually(s(a)),
        Formula::Globally(a) => Formula::Globally(s(a)),
    };
    while let Some(next) = rewrite_root(&current) {
        current = next;
    }
    current
}

use Formula::{
    And, Equiv, Eventually, False, Globally, Implies, Not, Or, Release, StrongRelease, True, Until,
    WeakUntil,
};

/// One law applied at the root, if any applies.
fn rewrite_root(f: &Formula) -> Option<Formula> {
    match f {
        Not(a) => match &**a {
            True => Some(False),
            False => Some(True),
            Not(x) => Some((**x).clone()),
            _ => None,
        },
        And(..) => junction(f, true),
        Or(..) => junction(f, false),
        Implies(a, b) => match (&**a, &**b) {
            (False, _) | (_, True) => Some(True),
            (True, _) => Some((**b).clone()),
            (_, False) => Some(Not(a.clone())),
            _ if a == b => Some(True),
            _ => None,
        },
        Equiv(a, b) => match (&**a, &**b) {
            _ if a == b => Some(True),
            (True, _) => Some((**b).clone()),
            (_, True) => Some((**a).clone()),
            (False, _) => Some(Not(b.clone())),
            (_, False) => Some(Not(a.clone())),
            _ => None,
        },
        Until(a, b) => match (&**a, &**b) {
            (_, True) => Some(True),
            (_, False) => Some(False),
            (False, _) => Some((**b).clone()),
            (True, _) => Some(Eventually(b.clone())),
            _ if a == b => Some((**a).clone()),
            // a U (a U c) = a U c
            (_, Until(x, _)) if x == a => Some((**b).clone()),
            // (c U b) U b = c U b
            (Until(_, y), _) if y == b => Some((**a).clone()),
            // a U F c = F c
            (_, Eventually(_)) => Some((**b).clone()),
            _ => None,
        },
        Release(a, b) => match (&**a, &**b) {
            (_, True) => Some(True),
            (_, False) => Some(False),
            (True, _) => Some((**b).clone()),
            (False, _) => Some(Globally(b.clone())),
            _ if a == b => Some((**a).clone()),
            (_, Release(x, _)) if x == a => Some((**b).clone()),
            (Release(_, y), _) if y == b => Some((**a).clone()),
            // a R G c = G c
            (_, Globally(_)) => Some((**b).clone()),
            _ => None,
        },
        WeakUntil(a, b) => match (&**a, &**b) {
            (_, True) | (True, _) => Some(True),
            (_, False) => Some(Globally(a.clone())),
            (False, _) => Some((**b).clone()),
            _ if a == b => Some((**a).clone()),
            (_, WeakUntil(x, _)) if x == a => Some((**b).clone()),
            (WeakUntil(_, y), _) if y == b => Some((**a).clone()),
            _ => None,
        },
        StrongRelease(a, b) => match (&**a, &**b) {
            (_, False) | (False, _) => Some(False),
            (_, True) => Some(Eventually(a.clone())),
            (True, _) => Some((**b).clone()),
            _ if a == b => Some((**a).clone()),
            (_, StrongRelease(x, _)) if x == a => Some((**b).clone()),
            (StrongRelease(_, y), _) if y == b => Some((**a).clone()),
            _ => None,
        },
        Eventually(a) => match &**a {
            True | False => Some((**a).clone()),
            // F F c = F c
            Eventually(_) => Some((**a).clone()),
            // F G F c = G F c
            Globally(x) if matches!(**x, Eventually(_)) => Some((**a).clone()),
            // F (c U d) = F d
            Until(_, y) => Some(Eventually(y.clone())),
            // F (c M d) = F (c & d)
            StrongRelease(x, y) => Some(Eventually(bx(And(x.clone(), y.clone())))),
            _ => None,
        },
        Globally(a) => match &**a {
            True | False => Some((**a).clone()),
            Globally(_) => Some((**a).clone()),
            // G F G c = F G c
            Eventually(x) if matches!(**x, Globally(_)) => Some((**a).clone()),
            // G (c R d) = G d
            Release(_, y) => Some(Globally(y.clone())),
            // G (c W d) = G (c | d)
            WeakUntil(x, y) => Some(Globally(bx(Or(x.clone(), y.clone())))),
            _ => None,
        },
        _ => None,
    }
}

/// The operands of a chain of `&` (`conj`) or `|`, left to right.
fn flatten<'a>(f: &'a Formula, conj: bool, out: &mut Vec<&'a Formula>) {
    match (f, conj) {
        (And(a, b), true) | (Or(a, b), false) => {
            flatten(a, conj, out);
            flatten(b, conj, out);
        }
        _ => out.push(f),
    }
}

/// The laws for a conjunction (`conj`) or a disjunction, on the whole chain.
fn junction(f: &Formula, conj: bool) -> Option<Formula> {
    let (unit, zero) = if conj { (True, False) } else { (False, True) };
    let mut flat = Vec::new();
    flatten(f, conj, &mut flat);
    let mut ops: Vec<Formula> = Vec::with_capacity(flat.len());
    for op in flat {
        if *op == zero {
            return Some(zero);
        }
        // unit and idempotence
        if *op != unit && !ops.contains(op) {
            ops.push(op.clone());
        }
    }
    // contradiction / excluded middle: a and !a
    for op in &ops {
        if let Not(x) = op
            && ops.contains(x)
        {
            return Some(zero);
        }
    }
    // absorption, and the reflexivity of F and G
    let mut i = 0;
    while i < ops.len() {
        let redundant = ops
            .iter()
            .enumerate()
            .any(|(j, other)| j != i && implied_operand_is_redundant(&ops[i], other, conj));
        if redundant {
            ops.remove(i);
        } else {
            i += 1;
        }
    }
    // merging two operands into one
    'merge: loop {
        for i in 0..ops.len() {
            for j in i + 1..ops.len() {
                if let Some(m) = merge(&ops[i], &ops[j], conj) {
                    ops[i] = m;
                    ops.remove(j);
                    continue 'merge;
                }
            }
        }
        break;
    }
    let rebuilt = Formula::chain(conj, ops);
    (rebuilt != *f).then_some(rebuilt)
}

/// Whether operand `x` can be dropped from a conjunction (`conj`) or
/// disjunction that also holds `other`.
fn implied_operand_is_redundant(x: &Formula, other: &Formula, conj: bool) -> bool {
    let mut inner = Vec::new();
    if conj {
        // a & (a | b) = a: drop x = (a | b) when other = a
        if let Or(..) = x {
            flatten(x, false, &mut inner);
            if inner.contains(&other) {
                return true;
            }
        }
        match (x, other) {
            // a & F a = a
            (Eventually(a), _) if **a == *other => true,
            // a & G a = G a
            (_, Globally(a)) if **a == *x => true,
            _ => false,
        }
    } else {
        // a | (a & b) = a
        if let And(..) = x {
            flatten(x, true, &mut inner);
            if inner.contains(&other) {
                return true;
            }
        }
        match (x, other) {
            // a | F a = F a
            (_, Eventually(a)) if **a == *x => true,
            // a | G a = a
            (Globally(a), _) if **a == *other => true,
            _ => false,
        }
    }
}

/// Two operands of a conjunction (`conj`) or disjunction merged into one.
fn merge(x: &Formula, y: &Formula, conj: bool) -> Option<Formula> {
    // `a & b`, or one chain of both operands' operands when long (merging
    // many clauses in turn must not nest them deeper and deeper).
    let op = |a: &Formula, b: &Formula| {
        let mut ops = Vec::new();
        flatten(a, conj, &mut ops);
        flatten(b, conj, &mut ops);
        if ops.len() > super::CHAIN_RUN {
            Formula::chain(conj, ops.into_iter().cloned().collect())
        } else if conj {
            And(bx(a.clone()), bx(b.clone()))
        } else {
            Or(bx(a.clone()), bx(b.clone()))
        }
    };
    match (x, y, conj) {
        // G F a | G F b = G F (a | b)
        (Globally(a), Globally(b), false) => match (&**a, &**b) {
            (Eventually(a), Eventually(b)) => Some(Globally(bx(Eventually(bx(op(a, b)))))),
            _ => None,
        },
        // F G a & F G b = F G (a & b)
        (Eventually(a), Eventually(b), true) => match (&**a, &**b) {
            (Globally(a), Globally(b)) => Some(Eventually(bx(Globally(bx(op(a, b)))))),
            _ => None,
        },
        // F a | F b = F (a | b)
        (Eventually(a), Eventually(b), false) => Some(Eventually(bx(op(a, b)))),
        // G a & G b = G (a & b)
        (Globally(a), Globally(b), true) => Some(Globally(bx(op(a, b)))),
        // (a U c) & (b U c) = (a & b) U c
        (Until(a, c), Until(b, d), true) if c == d => Some(Until(bx(op(a, b)), c.clone())),
        // (a U b) | (a U c) = a U (b | c)
        (Until(a, b), Until(c, d), false) if a == c => Some(Until(a.clone(), bx(op(b, d)))),
        // (a R b) & (a R c) = a R (b & c)
        (Release(a, b), Release(c, d), true) if a == c => Some(Release(a.clone(), bx(op(b, d)))),
        // (a R c) | (b R c) = (a | b) R c
        (Release(a, c), Release(b, d), false) if c == d => Some(Release(bx(op(a, b)), c.clone())),
        _ => None,
    }
}
