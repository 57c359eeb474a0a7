//! Printing formulas: Spot syntax (`Display`) and ltl2ba syntax.

use std::fmt;

use super::Formula;
use super::parse::is_plain_atom;

/// Binding power of the root operator, as the parser sees it (higher binds
/// tighter).
fn power(f: &Formula) -> u8 {
    match f {
        Formula::Equiv(..) => 1,
        Formula::Implies(..) => 2,
        Formula::Or(..) => 3,
        Formula::And(..) => 4,
        Formula::Until(..)
        | Formula::Release(..)
        | Formula::WeakUntil(..)
        | Formula::StrongRelease(..) => 5,
        Formula::Not(_) | Formula::Eventually(_) | Formula::Globally(_) => 6,
        Formula::True | Formula::False | Formula::Atom(_) => 7,
    }
}

fn write_operand(f: &Formula, out: &mut fmt::Formatter<'_>, parens: bool) -> fmt::Result {
    if parens {
        write!(out, "({f})")
    } else {
        write!(out, "{f}")
    }
}

/// Spot syntax, with parentheses only where the parser needs them, so that
/// `parse(&f.to_string()) == Ok(f)` for every formula whose propositions
/// hold no `"`: `G(e | f) & Fd U !G(g | Fd)`, `a U (b U c)`, `(a U b) U c`,
/// `a & (b & c)`, `a & b & c` (that is `(a & b) & c`). A chain of `&` (or
/// `|`) prints as the operands [`Formula::chain`] builds it from, so a long
/// balanced chain prints flat and a tree of another shape gets the
/// parentheses that rebuild it.
///
/// Constants print as `1` and `0`; unary operators are glued to their operand
/// (`GFa`, `F!b`, `G(a | b)`), except that a space separates `F`/`G` from a
/// constant (`G 1`, since `G1` is a proposition). A proposition that would not
/// read back as itself (`true`, `U`, `Foo`, `x y`, `1a`) is printed in double
/// quotes, which Spot reads too.
impl fmt::Display for Formula {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unary = |out: &mut fmt::Formatter<'_>, op: &str, a: &Formula| {
            out.write_str(op)?;
            if op != "!" && matches!(a, Formula::True | Formula::False) {
                out.write_str(" ")?;
            }
            write_operand(a, out, power(a) < 6)
        };
        let binary = |out: &mut fmt::Formatter<'_>, op: &str, a: &Formula, b: &Formula| {
            let p = power(self);
            // `&` and `|` associate to the left, the others to the right.
            let left_assoc = p == 3 || p == 4;
            let (left_parens, right_parens) = if left_assoc {
                (power(a) < p, power(b) <= p)
            } else {
                (power(a) <= p, power(b) < p)
            };
            write_operand(a, out, left_parens)?;
            write!(out, " {op} ")?;
            write_operand(b, out, right_parens)
        };
        match self {
            Formula::True => out.write_str("1"),
            Formula::False => out.write_str("0"),
            Formula::Atom(name) => {
                if is_plain_atom(name) {
                    out.write_str(name)
                } else {
                    write!(out, "\"{name}\"")
                }
            }
            Formula::Not(a) => unary(out, "!", a),
            Formula::Eventually(a) => unary(out, "F", a),
            Formula::Globally(a) => unary(out, "G", a),
            Formula::And(..) | Formula::Or(..) => {
                // As one chain (the parser's shape, `Formula::chain`): its
                // operands, `&` (`|`) ones in parentheses.
                let conj = matches!(self, Formula::And(..));
                let p = power(self);
                let ops = self.chain_operands(conj).unwrap_or_default();
                for (k, o) in ops.iter().enumerate() {
                    if k > 0 {
                        out.write_str(if conj { " & " } else { " | " })?;
                    }
                    write_operand(o, out, power(o) <= p)?;
                }
                Ok(())
            }
            Formula::Implies(a, b) => binary(out, "->", a, b),
            Formula::Equiv(a, b) => binary(out, "<->", a, b),
            Formula::Until(a, b) => binary(out, "U", a, b),
            Formula::Release(a, b) => binary(out, "R", a, b),
            Formula::WeakUntil(a, b) => binary(out, "W", a, b),
            Formula::StrongRelease(a, b) => binary(out, "M", a, b),
        }
    }
}

impl Formula {
    /// The formula in the syntax of the paper and of ltl2ba (`[]`, `<>`, `U`,
    /// `V`, `!`, `&&`, `||`, `->`, `<->`, `true`, `false`), with every binary
    /// operation in parentheses, because ltl2ba gives `&&` and `||` the same
    /// precedence: `([]<>l1 && ((!l1 U l2) && <>l3))`.
    ///
    /// ltl2ba has no `W` and no `M`; they are expanded with
    /// `a W b = b V (a || b)` and `a M b = b U (a && b)`, so the result is
    /// equivalent to the formula but may be larger. Propositions are printed
    /// as they are; ltl2ba itself only accepts names that start with a
    /// lowercase letter. [`crate::ltl::parse`] reads the output back.
    pub fn to_ltl2ba(&self) -> String {
        let mut out = String::new();
        self.write_ltl2ba(&mut out);
        out
    }

    fn write_ltl2ba(&self, out: &mut String) {
        let binary = |out: &mut String, a: &Formula, op: &str, b: &Formula| {
            out.push('(');
            a.write_ltl2ba(out);
            out.push(' ');
            out.push_str(op);
            out.push(' ');
            b.write_ltl2ba(out);
            out.push(')');
        };
        match self {
            Formula::True => out.push_str("true"),
            Formula::False => out.push_str("false"),
            Formula::Atom(name) => out.push_str(name),
            Formula::Not(a) => {
                out.push('!');
                a.write_ltl2ba(out);
            }
            Formula::Eventually(a) => {
                out.push_str("<>");
                a.write_ltl2ba(out);
            }
            Formula::Globally(a) => {
                out.push_str("[]");
                a.write_ltl2ba(out);
            }
            Formula::And(a, b) => binary(out, a, "&&", b),
            Formula::Or(a, b) => binary(out, a, "||", b),
            Formula::Implies(a, b) => binary(out, a, "->", b),
            Formula::Equiv(a, b) => binary(out, a, "<->", b),
            Formula::Until(a, b) => binary(out, a, "U", b),
            Formula::Release(a, b) => binary(out, a, "V", b),
            Formula::WeakUntil(a, b) => {
                // a W b = b V (a || b)
                out.push('(');
                b.write_ltl2ba(out);
                out.push_str(" V (");
                a.write_ltl2ba(out);
                out.push_str(" || ");
                b.write_ltl2ba(out);
                out.push_str("))");
            }
            Formula::StrongRelease(a, b) => {
                // a M b = b U (a && b)
                out.push('(');
                b.write_ltl2ba(out);
                out.push_str(" U (");
                a.write_ltl2ba(out);
                out.push_str(" && ");
                b.write_ltl2ba(out);
                out.push_str("))");
            }
        }
    }
}
