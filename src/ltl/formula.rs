//! The LTL formula tree.

/// An LTL formula without the next operator.
///
/// The tree keeps every operator of the input syntaxes so that a formula can be
/// printed back as written; [`Formula::nnf`] reduces it to the core used by the
/// translator (`True`, `False`, `Atom`, `Not(Atom)`, `And`, `Or`, `Until`,
/// `Release`, `Eventually`, `Globally`).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Formula {
    /// `true`, `1`.
    True,
    /// `false`, `0`.
    False,
    /// An atomic proposition such as `l1`.
    Atom(String),
    /// `!f`.
    Not(Box<Formula>),
    /// `f & g`, `f && g`.
    And(Box<Formula>, Box<Formula>),
    /// `f | g`, `f || g`.
    Or(Box<Formula>, Box<Formula>),
    /// `f -> g`.
    Implies(Box<Formula>, Box<Formula>),
    /// `f <-> g`.
    Equiv(Box<Formula>, Box<Formula>),
    /// `f U g`: g eventually holds and f holds until then.
    Until(Box<Formula>, Box<Formula>),
    /// `f R g`, `f V g`: g holds up to and including the first point where f holds (or forever).
    Release(Box<Formula>, Box<Formula>),
    /// `f W g`: weak until, `(f U g) | G f`.
    WeakUntil(Box<Formula>, Box<Formula>),
    /// `f M g`: strong release, `(f R g) & F f`.
    StrongRelease(Box<Formula>, Box<Formula>),
    /// `F f`, `<> f`.
    Eventually(Box<Formula>),
    /// `G f`, `[] f`.
    Globally(Box<Formula>),
}

/// A chain of `&` (or of `|`) of up to this many operands is built
/// left-associated, `((a & b) & c) & d`, as written; a longer one balanced,
/// so that its depth grows with the logarithm of its length: a conjunction
/// of 1,000 clauses is not 1,000 levels deep (see [`Formula::chain`]).
pub const CHAIN_RUN: usize = 8;

impl Formula {
    /// The conjunction (`conj`) or disjunction of `operands`, in the shape
    /// the parser gives `a & b & c & ...`: up to [`CHAIN_RUN`] operands
    /// left-associated, more split in two halves (the first `n / 2`
    /// operands, then the rest), each built the same way. `true` (`false`)
    /// for no operand.
    pub fn chain(conj: bool, mut operands: Vec<Formula>) -> Formula {
        let join = |a: Formula, b: Formula| {
            if conj {
                Formula::and(a, b)
            } else {
                Formula::or(a, b)
            }
        };
        let n = operands.len();
        if n == 0 {
            return if conj { Formula::True } else { Formula::False };
        }
        if n <= CHAIN_RUN {
            let mut iter = operands.into_iter();
            let first = iter.next().unwrap_or(Formula::True);
            return iter.fold(first, join);
        }
        let right = operands.split_off(n / 2);
        join(Formula::chain(conj, operands), Formula::chain(conj, right))
    }

    /// The operands `o_1 .. o_n` (`n >= 2`, as many as possible) with
    /// `Formula::chain(conj, [o_1, .., o_n]) == *self`, when `self` is a `&`
    /// (`conj`) or `|`; `None` for other operators. An operand may be a
    /// `&` itself (written in parentheses).
    pub fn chain_operands(&self, conj: bool) -> Option<Vec<&Formula>> {
        let is_op = |f: &Formula| {
            if conj {
                matches!(f, Formula::And(..))
            } else {
                matches!(f, Formula::Or(..))
            }
        };
        if !is_op(self) {
            return None;
        }
        // The number of operands when every nested `&` is one.
        let mut total = 0usize;
        let mut stack = vec![self];
        while let Some(f) = stack.pop() {
            if is_op(f) {
                stack.extend(f.children());
            } else {
                total += 1;
            }
        }
        (2..=total)
            .rev()
            .find_map(|n| unchain(self, n, conj).filter(|v| v.len() == n))
    }

    /// The atomic proposition `name`.
    pub fn atom(name: impl Into<String>) -> Formula {
        Formula::Atom(name.into())
    }

    /// `!f`.
    // An associated constructor like `and`/`or`, not `std::ops::Not`.
    #[allow(clippy::should_implement_trait)]
    pub fn not(f: Formula) -> Formula {
        Formula::Not(Box::new(f))
    }

    /// `f & g`.
    pub fn and(f: Formula, g: Formula) -> Formula {
        Formula::And(Box::new(f), Box::new(g))
    }

    /// `f | g`.
    pub fn or(f: Formula, g: Formula) -> Formula {
        Formula::Or(Box::new(f), Box::new(g))
    }

    /// `f -> g`.
    pub fn implies(f: Formula, g: Formula) -> Formula {
        Formula::Implies(Box::new(f), Box::new(g))
    }

    /// `f <-> g`.
    pub fn equiv(f: Formula, g: Formula) -> Formula {
        Formula::Equiv(Box::new(f), Box::new(g))
    }

    /// `f U g`.
    pub fn until(f: Formula, g: Formula) -> Formula {
        Formula::Until(Box::new(f), Box::new(g))
    }

    /// `f R g`.
    pub fn release(f: Formula, g: Formula) -> Formula {
        Formula::Release(Box::new(f), Box::new(g))
    }

    /// `f W g`.
    pub fn weak_until(f: Formula, g: Formula) -> Formula {
        Formula::WeakUntil(Box::new(f), Box::new(g))
    }

    /// `f M g`.
    pub fn strong_release(f: Formula, g: Formula) -> Formula {
        Formula::StrongRelease(Box::new(f), Box::new(g))
    }

    /// `F f`.
    pub fn eventually(f: Formula) -> Formula {
        Formula::Eventually(Box::new(f))
    }

    /// `G f`.
    pub fn globally(f: Formula) -> Formula {
        Formula::Globally(Box::new(f))
    }

    /// The direct subformulas, left to right (none for constants and atoms).
    pub fn children(&self) -> Vec<&Formula> {
        match self {
            Formula::True | Formula::False | Formula::Atom(_) => Vec::new(),
            Formula::Not(a) | Formula::Eventually(a) | Formula::Globally(a) => vec![a],
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Implies(a, b)
            | Formula::Equiv(a, b)
            | Formula::Until(a, b)
            | Formula::Release(a, b)
            | Formula::WeakUntil(a, b)
            | Formula::StrongRelease(a, b) => vec![a, b],
        }
    }

    /// The atomic propositions occurring in the formula, sorted and without
    /// duplicates.
    pub fn props(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.collect_props(&mut out);
        out.sort();
        out.dedup();
        out
    }

    fn collect_props(&self, out: &mut Vec<String>) {
        if let Formula::Atom(name) = self {
            out.push(name.clone());
        }
        for child in self.children() {
            child.collect_props(out);
        }
    }

    /// The number of nodes of the tree: every constant, atom and operator
    /// counts one (`a U !b` has size 4). This is the size Spot's `randltl`
    /// uses, and the size [`crate::ltl::random::random_formula`] produces.
    pub fn size(&self) -> usize {
        1 + self.children().iter().map(|c| c.size()).sum::<usize>()
    }

    /// The height of the tree: 1 for a constant or an atom.
    pub fn depth(&self) -> usize {
        1 + self.children().iter().map(|c| c.depth()).max().unwrap_or(0)
    }

    /// Whether the formula is in the negation normal form that
    /// [`Formula::nnf`] produces: only `True`, `False`, `Atom`, `Not(Atom)`,
    /// `And`, `Or`, `Until`, `Release`, `Eventually` and `Globally`.
    pub fn is_nnf(&self) -> bool {
        match self {
            Formula::True | Formula::False | Formula::Atom(_) => true,
            Formula::Not(a) => matches!(**a, Formula::Atom(_)),
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Until(a, b)
            | Formula::Release(a, b) => a.is_nnf() && b.is_nnf(),
            Formula::Eventually(a) | Formula::Globally(a) => a.is_nnf(),
            Formula::Implies(..)
            | Formula::Equiv(..)
            | Formula::WeakUntil(..)
            | Formula::StrongRelease(..) => false,
        }
    }

    /// Whether the formula is a literal: an atom or a negated atom.
    pub fn is_literal(&self) -> bool {
        match self {
            Formula::Atom(_) => true,
            Formula::Not(a) => matches!(**a, Formula::Atom(_)),
            _ => false,
        }
    }
}

/// The `n` operands of `f` as a chain built by [`Formula::chain`], if it is one.
fn unchain(f: &Formula, n: usize, conj: bool) -> Option<Vec<&Formula>> {
    if n == 1 {
        return Some(vec![f]);
    }
    let (l, r) = match (f, conj) {
        (Formula::And(l, r), true) | (Formula::Or(l, r), false) => (&**l, &**r),
        _ => return None,
    };
    if n <= CHAIN_RUN {
        let mut v = unchain(l, n - 1, conj)?;
        v.push(r);
        Some(v)
    } else {
        let mut v = unchain(l, n / 2, conj)?;
        v.extend(unchain(r, n - n / 2, conj)?);
        Some(v)
    }
}

impl std::str::FromStr for Formula {
    type Err = super::ParseError;

    /// Parses with [`super::parse`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        super::parse(s)
    }
}
