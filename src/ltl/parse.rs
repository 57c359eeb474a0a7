//! The LTL parser: paper / ltl2ba syntax and Spot syntax, mixed freely.

use super::Formula;

/// The deepest nesting the parser accepts: the formula tree may be at most
/// this deep (see [`Formula::depth`]), and the parser's own recursion at most
/// this deep (about two steps per level of parentheses, one per operator).
/// Every function of this module recurses over the formula tree, so the limit
/// keeps them well inside a thread's stack; real tasks stay far below it.
pub const MAX_DEPTH: usize = 256;

/// What kind of mistake a [`ParseError`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParseErrorKind {
    /// The input is empty or only whitespace.
    Empty,
    /// The input ends where a formula was expected (`a &`, `!`, `a U`).
    UnexpectedEnd,
    /// A token stands where it cannot (`U b`, `a b`, `()`).
    UnexpectedToken,
    /// A character or operator that no syntax uses (`#`, `^`, `-`, `<`).
    UnknownCharacter,
    /// A `(` that is never closed; the position is the `(`.
    UnclosedParenthesis,
    /// A `)` that closes nothing; the position is the `)`.
    UnmatchedParenthesis,
    /// The next operator `X`: the planner needs stutter-invariant formulas.
    NextOperator,
    /// A number other than the constants `0` and `1`, such as `12` or `3a`.
    BadNumber,
    /// A double-quoted proposition without its closing quote, or an empty one.
    BadQuote,
    /// The formula nests deeper than [`MAX_DEPTH`].
    TooDeep,
}

/// A syntax error, with the 0-based character position where it was found.
///
/// `position` counts characters (not bytes) from the start of the input;
/// for one-line input it is the 0-based column. `width` is the number of
/// characters of the offending token (at least 1, also at the end of the
/// input). The `Display` text gives the message and the 1-based column;
/// [`ParseError::render`] shows the input with a caret under the mistake.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message} (at column {})", .position + 1)]
pub struct ParseError {
    /// What kind of mistake this is.
    pub kind: ParseErrorKind,
    /// 0-based character position of the mistake in the input.
    pub position: usize,
    /// Number of characters the mistake spans (at least 1).
    pub width: usize,
    /// What was expected and what was found, in words.
    pub message: String,
}

impl ParseError {
    fn new(
        kind: ParseErrorKind,
        position: usize,
        width: usize,
        message: impl Into<String>,
    ) -> Self {
        ParseError {
            kind,
            position,
            width: width.max(1),
            message: message.into(),
        }
    }

    /// The input line holding the mistake, and under it a caret (`^`, one per
    /// character of the offending token) followed by the message:
    ///
    /// ```text
    /// G(a & )
    ///       ^ expected a formula after `&`, found `)`
    /// ```
    ///
    /// For input of several lines, only the line of the mistake is shown,
    /// preceded by `line N:` on a line of its own. Tabs in the line are kept in
    /// the caret line so that the caret stays aligned.
    pub fn render(&self, input: &str) -> String {
        let lines: Vec<&str> = input.split('\n').collect();
        let mut offset = 0;
        let mut line_no = 0;
        let mut column = self.position;
        for (i, line) in lines.iter().enumerate() {
            let len = line.chars().count();
            line_no = i;
            column = self.position.saturating_sub(offset);
            if self.position <= offset + len {
                break;
            }
            offset += len + 1;
        }
        let line = lines.get(line_no).copied().unwrap_or("");
        let line = line.strip_suffix('\r').unwrap_or(line);
        let mut out = String::new();
        if lines.len() > 1 {
            out.push_str(&format!("line {}:\n", line_no + 1));
        }
        out.push_str(line);
        out.push('\n');
        let mut chars = line.chars();
        for _ in 0..column {
            match chars.next() {
                Some('\t') => out.push('\t'),
                _ => out.push(' '),
            }
        }
        for _ in 0..self.width {
            out.push('^');
        }
        out.push(' ');
        out.push_str(&self.message);
        out
    }
}

/// Parses an LTL formula without next, in paper / ltl2ba syntax or Spot
/// syntax, mixed freely.
///
/// # Operators
///
/// | meaning | paper / ltl2ba | Spot (and others) |
/// |---|---|---|
/// | constants | `true`, `false` | `1`, `0` (`true`/`false` in any letter case) |
/// | not | `!` | `!`, `~` |
/// | and | `&&` | `&`, `/\` |
/// | or | `\|\|` | `\|`, `\/` |
/// | implies | `->` | `->`, `=>` |
/// | equivalent | `<->` | `<->`, `<=>` |
/// | eventually | `<>` | `F` |
/// | always | `[]` | `G` |
/// | until | `U` | `U` |
/// | release | `V` | `R`, `V` |
/// | weak until | | `W` |
/// | strong release | | `M` |
///
/// Precedence, from loosest to tightest: `<->`, then `->` (right
/// associative), then `|`/`||`, then `&`/`&&` (both left associative), then
/// the binary temporal operators `U R V W M` (right associative, all at one
/// level: `a U b R c` is `a U (b R c)`), then the unary operators `! F G [] <>`.
/// So `!a U b & c` is `((!a) U b) & c`. `<->` is right associative too.
///
/// # Propositions and glued operators
///
/// A *word* is a maximal run of ASCII letters, digits and `_`. Where a
/// formula is expected, a word is read as follows (Spot's rule):
///
/// * `true` / `false` (any letter case) are the constants;
/// * a word that starts with `F`, `G` or `X` followed by a digit is a
///   proposition (`F1`, `G2`, `X0`);
/// * otherwise a word that starts with `F`, `G` or `X` is split: its first
///   letter is a unary operator and the rest of the word is read again by
///   these rules. So `GFa` is `G(F(a))`, `FGb` is `F(G(b))`, `Fd` is `F(d)`,
///   `Foo` is `F(oo)`, `GF(a | b)` is `G(F(a | b))`, `Ftrue` is `F(true)`.
///   `X` is refused (see below);
/// * the single letters `U`, `R`, `V`, `W`, `M` are binary operators (so they
///   are an error where a formula is expected);
/// * any other word is an atomic proposition: `l1`, `e3`, `_x`, `aUb`,
///   `Room`, `Ua`. Binary operator letters inside a word do not split it.
///
/// After a complete operand, where a binary operator is expected, a word made
/// of one of the letters `U R V W M` is that operator, and so is the first
/// letter of a word that continues with a unary operator letter (`a UFb` is
/// `a U F b`, `a RGc` is `a R G c`, as in Spot). Any other word there, such as
/// the `Ub` of `a Ub`, is reported as a missing operator, where Spot would
/// silently read `a U b`.
///
/// Propositions can also be written in double quotes, `"x y"`, to use any
/// name that holds no `"`.
///
/// # Errors
///
/// The next operator `X` is refused with [`ParseErrorKind::NextOperator`]:
/// the planner needs stutter-invariant formulas (LTL without next). Empty
/// input, unbalanced parentheses, unknown characters, dangling operators
/// (`a &`, `U b`, `!`), missing operators (`a b`) and trailing input give a
/// [`ParseError`] naming the position, what was expected and what was found.
/// The parser never panics.
pub fn parse(input: &str) -> Result<Formula, ParseError> {
    let mut parser = Parser {
        chars: input.chars().collect(),
        pos: 0,
        prev: None,
        nesting: 0,
        open: 0,
    };
    let first = parser.peek(Mode::Operand)?;
    if first.tok == Tok::Eof {
        return Err(ParseError::new(
            ParseErrorKind::Empty,
            0,
            1,
            "empty formula: expected an LTL formula such as `G F a`",
        ));
    }
    let (formula, _) = parser.expr(1)?;
    let next = parser.peek(Mode::Operator)?;
    match next.tok {
        Tok::Eof => Ok(formula),
        Tok::RParen => Err(ParseError::new(
            ParseErrorKind::UnmatchedParenthesis,
            next.start,
            1,
            "unmatched `)`: there is no `(` for it to close",
        )),
        _ => Err(ParseError::new(
            ParseErrorKind::UnexpectedToken,
            next.start,
            next.end - next.start,
            format!(
                "expected a binary operator or end of input, found {}{}",
                parser.describe(&next),
                missing_operator_hint(&next.tok)
            ),
        )),
    }
}

fn missing_operator_hint(tok: &Tok) -> &'static str {
    match tok {
        Tok::Atom(_) | Tok::True | Tok::False | Tok::Not | Tok::F | Tok::G | Tok::LParen => {
            " (is an operator such as `&` or `U` missing?)"
        }
        _ => "",
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    LParen,
    RParen,
    Not,
    F,
    G,
    And,
    Or,
    Implies,
    Equiv,
    U,
    R,
    W,
    M,
    True,
    False,
    Atom(String),
    Eof,
}

#[derive(Clone, Debug)]
struct Lexed {
    tok: Tok,
    start: usize,
    end: usize,
}

/// Where the parser stands: expecting a formula, or after a complete operand
/// (expecting a binary operator, `)` or the end).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Operand,
    Operator,
}

struct Parser {
    chars: Vec<char>,
    pos: usize,
    /// The last token consumed, for "after `&`" messages.
    prev: Option<(usize, usize)>,
    nesting: usize,
    /// Parentheses opened and not yet closed.
    open: usize,
}

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn binary_letter(c: char) -> Option<Tok> {
    match c {
        'U' => Some(Tok::U),
        'R' | 'V' => Some(Tok::R),
        'W' => Some(Tok::W),
        'M' => Some(Tok::M),
        _ => None,
    }
}

/// Binding power and right-associativity of a binary operator token.
fn binary_power(tok: &Tok) -> Option<(u8, bool)> {
    match tok {
        Tok::Equiv => Some((1, true)),
        Tok::Implies => Some((2, true)),
        Tok::Or => Some((3, false)),
        Tok::And => Some((4, false)),
        Tok::U | Tok::R | Tok::W | Tok::M => Some((5, true)),
        _ => None,
    }
}

fn next_operator_error(position: usize) -> ParseError {
    ParseError::new(
        ParseErrorKind::NextOperator,
        position,
        1,
        "the next operator `X` is not supported: the planner needs stutter-invariant \
         formulas (LTL without next)",
    )
}

impl Parser {
    fn text(&self, start: usize, end: usize) -> String {
        self.chars
            .get(start..end.min(self.chars.len()))
            .map(|s| s.iter().collect())
            .unwrap_or_default()
    }

    fn describe(&self, lexed: &Lexed) -> String {
        let text = self.text(lexed.start, lexed.end);
        match &lexed.tok {
            Tok::Eof => "end of input".to_string(),
            Tok::Atom(name) => format!("proposition `{name}`"),
            Tok::True | Tok::False => format!("constant `{text}`"),
            Tok::U | Tok::R | Tok::W | Tok::M => format!("binary operator `{text}`"),
            Tok::And | Tok::Or | Tok::Implies | Tok::Equiv => format!("binary operator `{text}`"),
            Tok::Not | Tok::F | Tok::G => format!("operator `{text}`"),
            Tok::LParen | Tok::RParen => format!("`{text}`"),
        }
    }

    /// The token at the current position, without consuming it.
    fn peek(&self, mode: Mode) -> Result<Lexed, ParseError> {
        let chars = &self.chars;
        let mut pos = self.pos;
        while pos < chars.len() && chars[pos].is_whitespace() {
            pos += 1;
        }
        let at = |i: usize| chars.get(i).copied();
        let lexed = |tok: Tok, len: usize| {
            Ok(Lexed {
                tok,
                start: pos,
                end: pos + len,
            })
        };
        let Some(c) = at(pos) else {
            return lexed(Tok::Eof, 0);
        };
        let unknown = |width: usize, message: String| {
            Err(ParseError::new(
                ParseErrorKind::UnknownCharacter,
                pos,
                width,
                message,
            ))
        };
        match c {
            '(' => lexed(Tok::LParen, 1),
            ')' => lexed(Tok::RParen, 1),
            '!' | '~' => lexed(Tok::Not, 1),
            '&' => lexed(Tok::And, if at(pos + 1) == Some('&') { 2 } else { 1 }),
            '|' => lexed(Tok::Or, if at(pos + 1) == Some('|') { 2 } else { 1 }),
            '/' if at(pos + 1) == Some('\\') => lexed(Tok::And, 2),
            '\\' if at(pos + 1) == Some('/') => lexed(Tok::Or, 2),
            '-' if at(pos + 1) == Some('>') => lexed(Tok::Implies, 2),
            '=' if at(pos + 1) == Some('>') => lexed(Tok::Implies, 2),
            '<' if at(pos + 1) == Some('>') => lexed(Tok::F, 2),
            '<' if at(pos + 1) == Some('-') && at(pos + 2) == Some('>') => lexed(Tok::Equiv, 3),
            '<' if at(pos + 1) == Some('=') && at(pos + 2) == Some('>') => lexed(Tok::Equiv, 3),
            '[' if at(pos + 1) == Some(']') => lexed(Tok::G, 2),
            '-' => unknown(1, "unknown operator `-` (did you mean `->`?)".into()),
            '=' => unknown(
                1,
                "unknown operator `=` (did you mean `=>` or `<->`?)".into(),
            ),
            '<' => unknown(
                1,
                "unknown operator `<` (expected `<>`, `<->` or `<=>`)".into(),
            ),
            '[' => unknown(
                1,
                "unknown operator `[` (`[]` is the always operator)".into(),
            ),
            '^' => unknown(
                1,
                "unknown operator `^` (exclusive or is not supported; write `!(a <-> b)`)".into(),
            ),
            '"' => {
                let mut end = pos + 1;
                while end < chars.len() && chars[end] != '"' {
                    end += 1;
                }
                if end >= chars.len() {
                    Err(ParseError::new(
                        ParseErrorKind::BadQuote,
                        pos,
                        end - pos,
                        "unclosed `\"`: a quoted proposition needs a closing `\"`",
                    ))
                } else if end == pos + 1 {
                    Err(ParseError::new(
                        ParseErrorKind::BadQuote,
                        pos,
                        2,
                        "empty quoted proposition `\"\"`",
                    ))
                } else {
                    lexed(Tok::Atom(self.text(pos + 1, end)), end + 1 - pos)
                }
            }
            c if c.is_ascii_digit() => {
                let mut end = pos;
                while end < chars.len() && is_word_char(chars[end]) {
                    end += 1;
                }
                match self.text(pos, end).as_str() {
                    "0" => lexed(Tok::False, 1),
                    "1" => lexed(Tok::True, 1),
                    word => Err(ParseError::new(
                        ParseErrorKind::BadNumber,
                        pos,
                        end - pos,
                        format!(
                            "unexpected `{word}`: the only numbers are the constants `0` and `1`, \
                             and a proposition cannot start with a digit"
                        ),
                    )),
                }
            }
            c if c.is_ascii_alphabetic() || c == '_' => {
                let mut end = pos;
                while end < chars.len() && is_word_char(chars[end]) {
                    end += 1;
                }
                let len = end - pos;
                let second = at(pos + 1).filter(|_| len > 1);
                if mode == Mode::Operator
                    && let Some(tok) = binary_letter(c)
                    && (len == 1 || matches!(second, Some('F' | 'G' | 'X')))
                {
                    return lexed(tok, 1);
                }
                let word = self.text(pos, end);
                if word.eq_ignore_ascii_case("true") {
                    return lexed(Tok::True, len);
                }
                if word.eq_ignore_ascii_case("false") {
                    return lexed(Tok::False, len);
                }
                match c {
                    'F' | 'G' | 'X' if second.is_some_and(|s| s.is_ascii_digit()) => {
                        lexed(Tok::Atom(word), len)
                    }
                    'F' => lexed(Tok::F, 1),
                    'G' => lexed(Tok::G, 1),
                    'X' => {
                        let mut err = next_operator_error(pos);
                        if len > 1 {
                            err.message.push_str(&format!(
                                "; `{word}` reads as `X` applied to `{}`: to name a proposition \
                                 that starts with `X`, `F` or `G`, put it in double quotes",
                                self.text(pos + 1, end)
                            ));
                        }
                        Err(err)
                    }
                    _ => match binary_letter(c) {
                        Some(tok) if len == 1 => lexed(tok, 1),
                        _ => lexed(Tok::Atom(word), len),
                    },
                }
            }
            c => {
                let hint = match c {
                    ',' | ';' => " (join formulas with `&` or `|`)",
                    '{' | '}' => " (use `(` and `)` for grouping)",
                    _ => "",
                };
                unknown(1, format!("unexpected character `{c}`{hint}"))
            }
        }
    }

    fn bump(&mut self, lexed: &Lexed) {
        self.pos = lexed.end;
        self.prev = Some((lexed.start, lexed.end));
    }

    fn enter(&mut self, at: usize) -> Result<(), ParseError> {
        self.nesting += 1;
        if self.nesting > MAX_DEPTH {
            return Err(too_deep(at));
        }
        Ok(())
    }

    /// A formula whose binary operators bind at least as tightly as
    /// `min_power`; returns it with its tree depth. A run of the same `&` or
    /// `|` is one chain ([`Formula::chain`]): its length is not nesting.
    fn expr(&mut self, min_power: u8) -> Result<(Formula, usize), ParseError> {
        let start = self.peek(Mode::Operand)?.start;
        self.enter(start)?;
        let (mut lhs, mut depth) = self.unary()?;
        // The chain being read: `&` (true) or `|`, its operands and the
        // position of its first operator.
        let mut chain: Option<(bool, Vec<Formula>, usize)> = None;
        loop {
            let op = self.peek(Mode::Operator)?;
            let Some((power, right_assoc)) = binary_power(&op.tok) else {
                break;
            };
            if power < min_power {
                break;
            }
            self.bump(&op);
            let (rhs, rhs_depth) = self.expr(if right_assoc { power } else { power + 1 })?;
            let junction = match op.tok {
                Tok::And => Some(true),
                Tok::Or => Some(false),
                _ => None,
            };
            if let Some(conj) = junction {
                if let Some((c, ops, _)) = &mut chain
                    && *c == conj
                {
                    ops.push(rhs);
                } else {
                    let (l, d) = finish_chain(chain.take(), lhs, depth)?;
                    lhs = l;
                    depth = d;
                    chain = Some((conj, vec![rhs], op.start));
                }
                continue;
            }
            let (l, d) = finish_chain(chain.take(), lhs, depth)?;
            depth = d.max(rhs_depth) + 1;
            if depth > MAX_DEPTH {
                return Err(too_deep(op.start));
            }
            let (l, r) = (Box::new(l), Box::new(rhs));
            lhs = match op.tok {
                Tok::Equiv => Formula::Equiv(l, r),
                Tok::Implies => Formula::Implies(l, r),
                Tok::U => Formula::Until(l, r),
                Tok::R => Formula::Release(l, r),
                Tok::W => Formula::WeakUntil(l, r),
                _ => Formula::StrongRelease(l, r),
            };
        }
        let (lhs, depth) = finish_chain(chain, lhs, depth)?;
        self.nesting -= 1;
        Ok((lhs, depth))
    }

    /// A unary operator applied to a unary formula, or a primary formula.
    fn unary(&mut self) -> Result<(Formula, usize), ParseError> {
        let tok = self.peek(Mode::Operand)?;
        self.enter(tok.start)?;
        let result = match tok.tok {
            Tok::Not | Tok::F | Tok::G => {
                self.bump(&tok);
                let (child, depth) = self.unary()?;
                let child = Box::new(child);
                let f = match tok.tok {
                    Tok::Not => Formula::Not(child),
                    Tok::F => Formula::Eventually(child),
                    _ => Formula::Globally(child),
                };
                (f, depth + 1)
            }
            Tok::LParen => {
                self.bump(&tok);
                self.open += 1;
                let inner = self.expr(1)?;
                self.open -= 1;
                let close = self.peek(Mode::Operator)?;
                match close.tok {
                    Tok::RParen => self.bump(&close),
                    Tok::Eof => {
                        return Err(ParseError::new(
                            ParseErrorKind::UnclosedParenthesis,
                            tok.start,
                            1,
                            "unclosed `(`: expected a matching `)` before the end of input",
                        ));
                    }
                    _ => {
                        return Err(ParseError::new(
                            ParseErrorKind::UnexpectedToken,
                            close.start,
                            close.end - close.start,
                            format!(
                                "expected a binary operator or `)` (closing the `(` at column {}), \
                                 found {}{}",
                                tok.start + 1,
                                self.describe(&close),
                                missing_operator_hint(&close.tok)
                            ),
                        ));
                    }
                }
                inner
            }
            Tok::True => {
                self.bump(&tok);
                (Formula::True, 1)
            }
            Tok::False => {
                self.bump(&tok);
                (Formula::False, 1)
            }
            Tok::Atom(ref name) => {
                let f = Formula::Atom(name.clone());
                self.bump(&tok);
                (f, 1)
            }
            Tok::Eof => {
                let after = match self.prev {
                    Some((s, e)) => format!(" after `{}`", self.text(s, e)),
                    None => String::new(),
                };
                return Err(ParseError::new(
                    ParseErrorKind::UnexpectedEnd,
                    tok.start,
                    1,
                    format!("expected a formula{after}, found end of input"),
                ));
            }
            Tok::RParen if self.open == 0 => {
                return Err(ParseError::new(
                    ParseErrorKind::UnmatchedParenthesis,
                    tok.start,
                    1,
                    "unmatched `)`: there is no `(` for it to close",
                ));
            }
            _ => {
                let after = match self.prev {
                    Some((s, e)) => format!(" after `{}`", self.text(s, e)),
                    None => " at the start".to_string(),
                };
                let hint = if binary_power(&tok.tok).is_some() {
                    " (a binary operator needs a formula on each side)"
                } else if tok.tok == Tok::RParen
                    && self.prev.is_some_and(|(s, e)| self.text(s, e) == "(")
                {
                    " (empty parentheses)"
                } else {
                    ""
                };
                return Err(ParseError::new(
                    ParseErrorKind::UnexpectedToken,
                    tok.start,
                    tok.end - tok.start,
                    format!(
                        "expected a formula{after}, found {}{hint}",
                        self.describe(&tok)
                    ),
                ));
            }
        };
        self.nesting -= 1;
        if result.1 > MAX_DEPTH {
            return Err(too_deep(tok.start));
        }
        Ok(result)
    }
}

/// `first` and the chain's operands as one formula ([`Formula::chain`]),
/// with its depth; `first` alone without a chain.
fn finish_chain(
    chain: Option<(bool, Vec<Formula>, usize)>,
    first: Formula,
    first_depth: usize,
) -> Result<(Formula, usize), ParseError> {
    let Some((conj, ops, at)) = chain else {
        return Ok((first, first_depth));
    };
    let mut all = Vec::with_capacity(ops.len() + 1);
    all.push(first);
    all.extend(ops);
    let f = Formula::chain(conj, all);
    let depth = f.depth();
    if depth > MAX_DEPTH {
        return Err(too_deep(at));
    }
    Ok((f, depth))
}

fn too_deep(at: usize) -> ParseError {
    ParseError::new(
        ParseErrorKind::TooDeep,
        at,
        1,
        format!("formula nested too deeply (more than {MAX_DEPTH} levels)"),
    )
}

/// Whether `name` prints as itself in Spot syntax and reads back as the same
/// proposition (otherwise the printer double-quotes it).
pub(super) fn is_plain_atom(name: &str) -> bool {
    let parser = Parser {
        chars: name.chars().collect(),
        pos: 0,
        prev: None,
        nesting: 0,
        open: 0,
    };
    if name.is_empty() || !name.chars().all(is_word_char) {
        return false;
    }
    matches!(parser.peek(Mode::Operand), Ok(Lexed { tok: Tok::Atom(ref n), end, .. }) if n == name && end == parser.chars.len())
}
