//! The Hanoi Omega-Automata format, version 1: a writer ([`Buchi::to_hoa`]) and
//! a reader ([`parse`]) for Büchi automata, so that automata made by Spot or
//! Owl can be planned with.
//!
//! The reader takes state-based or transition-based Büchi acceptance
//! (`Acceptance: 1 Inf(0)`; marks on states, on edges or both; edge marks are
//! turned into state-based acceptance by a copy of each state entered through
//! a marked edge), and the trivial conditions `0 t` (every run accepts) and
//! `0 f` (none does). Several `Start:` states get a fresh initial state.
//! Labels are Boolean expressions over AP indices and `@aliases`, on edges or
//! on states; implicit labels (unlabelled edges, one per letter in order) are
//! understood. Anything else (other acceptance conditions, alternation,
//! unknown semantic headers) is refused with the line it is on.

use super::automaton::{Buchi, Cube, Guard};
use super::bdd::{Bdd, BddRef, FxMap};
use super::reduce::Nba;

/// Why a HOA text could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("HOA line {line}: {message}")]
pub struct HoaError {
    /// 1-based line of the offending item.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl Buchi {
    /// HOA v1 text (readable by Spot's `autfilt`): `name:` (when `name` is not
    /// empty, e.g. the formula), one `AP:` line, `Start:`,
    /// `Acceptance: 1 Inf(0)` with the mark `{0}` on accepting states, edge
    /// labels as Boolean expressions over AP indices (`0&!1 | 2`, `t`), and
    /// the state names as HOA state names.
    pub fn to_hoa(&self, name: &str) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        s.push_str("HOA: v1\n");
        if !name.is_empty() {
            let _ = writeln!(s, "name: \"{}\"", hoa_escape(name));
        }
        s.push_str("tool: \"nngtl\"\n");
        let _ = writeln!(s, "States: {}", self.num_states());
        if self.initial < self.num_states() {
            let _ = writeln!(s, "Start: {}", self.initial);
        }
        let _ = write!(s, "AP: {}", self.props.len());
        for p in &self.props {
            let _ = write!(s, " \"{}\"", hoa_escape(p));
        }
        s.push('\n');
        s.push_str("acc-name: Buchi\n");
        s.push_str("Acceptance: 1 Inf(0)\n");
        s.push_str("properties: trans-labels explicit-labels state-acc\n");
        s.push_str("--BODY--\n");
        for q in 0..self.num_states() {
            let _ = write!(s, "State: {q}");
            if let Some(n) = self.names.get(q)
                && !n.is_empty()
            {
                let _ = write!(s, " \"{}\"", hoa_escape(n));
            }
            if self.accepting.get(q).copied().unwrap_or(false) {
                s.push_str(" {0}");
            }
            s.push('\n');
            for e in &self.edges[q] {
                let _ = writeln!(s, "[{}] {}", hoa_label(&e.guard), e.to);
            }
        }
        s.push_str("--END--\n");
        s
    }
}

fn hoa_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn hoa_label(g: &Guard) -> String {
    if g.cubes.is_empty() {
        return "f".into();
    }
    if g.is_true() {
        return "t".into();
    }
    g.cubes
        .iter()
        .map(|c: &Cube| {
            let mut lits = Vec::new();
            for i in 0..64 {
                if (c.pos >> i) & 1 == 1 {
                    lits.push(format!("{i}"));
                } else if (c.neg >> i) & 1 == 1 {
                    lits.push(format!("!{i}"));
                }
            }
            lits.join("&")
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

/// A token of a HOA text.
#[derive(Clone, Debug, PartialEq)]
enum Tok {
    /// A header name with its colon, e.g. `States:`.
    Header(String),
    Ident(String),
    Alias(String),
    Str(String),
    Int(u64),
    Sym(char),
    Body,
    End,
    Abort,
}

/// The lexer's state: the text, the position in it and the current line.
struct Lexer<'a> {
    text: &'a str,
    b: &'a [u8],
    i: usize,
    /// 1-based line of `b[i]`.
    line: usize,
}

/// Splits a HOA text into tokens, each with the (1-based) line it starts on;
/// comments (`/* ... */`, nesting) and whitespace separate them.
fn lex(text: &str) -> Result<Vec<(Tok, usize)>, HoaError> {
    let mut lx = Lexer {
        text,
        b: text.as_bytes(),
        i: 0,
        line: 1,
    };
    let mut out = Vec::new();
    while lx.i < lx.b.len() {
        let start = lx.line;
        if let Some(tok) = lx.token()? {
            out.push((tok, start));
        }
    }
    Ok(out)
}

impl Lexer<'_> {
    /// An error on `line`.
    fn err(line: usize, message: String) -> HoaError {
        HoaError { line, message }
    }

    /// Reads what starts at `b[i]`: a token, or `None` for whitespace and
    /// comments.
    fn token(&mut self) -> Result<Option<Tok>, HoaError> {
        let (b, i) = (self.b, self.i);
        let c = b[i];
        if c == b'\n' {
            self.line += 1;
            self.i += 1;
        } else if c.is_ascii_whitespace() {
            self.i += 1;
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            self.comment()?;
        } else if c == b'"' {
            return self.string().map(Some);
        } else if c.is_ascii_digit() {
            return self.number().map(Some);
        } else if c == b'-' && self.text[i..].starts_with("--") {
            return self.dashes().map(Some);
        } else if c.is_ascii_alphabetic() || c == b'_' || c == b'@' {
            return Ok(Some(self.word()));
        } else if b"!&|()[]{}".contains(&c) {
            self.i += 1;
            return Ok(Some(Tok::Sym(c as char)));
        } else {
            let ch = self.text[i..].chars().next().unwrap_or('?');
            return Err(Self::err(self.line, format!("unexpected character `{ch}`")));
        }
        Ok(None)
    }

    /// A comment, from its `/*` to the matching `*/` (comments nest in HOA).
    fn comment(&mut self) -> Result<(), HoaError> {
        let b = self.b;
        let start = self.line;
        let mut depth = 0;
        loop {
            let i = self.i;
            if i + 1 >= b.len() {
                return Err(Self::err(start, "unterminated comment".into()));
            }
            if b[i] == b'/' && b[i + 1] == b'*' {
                depth += 1;
                self.i += 2;
            } else if b[i] == b'*' && b[i + 1] == b'/' {
                depth -= 1;
                self.i += 2;
                if depth == 0 {
                    return Ok(());
                }
            } else {
                if b[i] == b'\n' {
                    self.line += 1;
                }
                self.i += 1;
            }
        }
    }

    /// A double-quoted string; a backslash takes the next byte as it is.
    fn string(&mut self) -> Result<Tok, HoaError> {
        let b = self.b;
        let start = self.line;
        let mut s = Vec::new();
        self.i += 1;
        loop {
            match b.get(self.i) {
                None => return Err(Self::err(start, "unterminated string".into())),
                Some(b'"') => {
                    self.i += 1;
                    break;
                }
                Some(b'\\') => {
                    if let Some(&n) = b.get(self.i + 1) {
                        s.push(n);
                        if n == b'\n' {
                            self.line += 1;
                        }
                    }
                    self.i += 2;
                }
                Some(&ch) => {
                    if ch == b'\n' {
                        self.line += 1;
                    }
                    s.push(ch);
                    self.i += 1;
                }
            }
        }
        Ok(Tok::Str(String::from_utf8_lossy(&s).into_owned()))
    }

    /// A decimal number (refused beyond `u64`).
    fn number(&mut self) -> Result<Tok, HoaError> {
        let (b, st) = (self.b, self.i);
        while self.i < b.len() && b[self.i].is_ascii_digit() {
            self.i += 1;
        }
        let s = &self.text[st..self.i];
        let v = s
            .parse::<u64>()
            .map_err(|_| Self::err(self.line, format!("number {s} is too large")))?;
        Ok(Tok::Int(v))
    }

    /// `--BODY--`, `--END--` or `--ABORT--`.
    fn dashes(&mut self) -> Result<Tok, HoaError> {
        let rest = &self.text[self.i..];
        let (tok, len) = if rest.starts_with("--BODY--") {
            (Tok::Body, 8)
        } else if rest.starts_with("--END--") {
            (Tok::End, 7)
        } else if rest.starts_with("--ABORT--") {
            (Tok::Abort, 9)
        } else {
            return Err(Self::err(self.line, "unexpected `--`".into()));
        };
        self.i += len;
        Ok(tok)
    }

    /// A word (letters, digits, `_` and `-`): an `@alias`, a header name
    /// when a colon follows (taken with it), else an identifier.
    fn word(&mut self) -> Tok {
        let b = self.b;
        let st = self.i;
        self.i += 1;
        while self.i < b.len()
            && (b[self.i].is_ascii_alphanumeric() || b[self.i] == b'_' || b[self.i] == b'-')
        {
            self.i += 1;
        }
        let word = &self.text[st..self.i];
        if b[st] == b'@' {
            Tok::Alias(word[1..].to_string())
        } else if b.get(self.i) == Some(&b':') {
            self.i += 1;
            Tok::Header(word.to_string())
        } else {
            Tok::Ident(word.to_string())
        }
    }
}

/// A label expression, parsed.
#[derive(Clone, Debug)]
enum Expr {
    True,
    False,
    Ap(u32),
    Alias(String),
    Not(Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
}

/// The tokens being parsed, the position in them, and the text's last line
/// (for errors at its end).
struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    last_line: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .map(|t| t.1)
            .unwrap_or(self.last_line)
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).cloned();
        if t.is_some() {
            self.pos += 1;
        }
        t.map(|t| t.0)
    }

    fn err<T>(&self, message: impl Into<String>) -> Result<T, HoaError> {
        Err(HoaError {
            line: self.line(),
            message: message.into(),
        })
    }

    fn expect_sym(&mut self, c: char) -> Result<(), HoaError> {
        match self.peek() {
            Some(Tok::Sym(x)) if *x == c => {
                self.pos += 1;
                Ok(())
            }
            _ => self.err(format!("expected `{c}`")),
        }
    }

    fn int(&mut self, what: &str) -> Result<u64, HoaError> {
        match self.peek() {
            Some(Tok::Int(v)) => {
                let v = *v;
                self.pos += 1;
                Ok(v)
            }
            _ => self.err(format!("expected {what}")),
        }
    }

    fn expr(&mut self, depth: usize) -> Result<Expr, HoaError> {
        if depth > 200 {
            return self.err("label expression nested too deeply");
        }
        let mut l = self.conj(depth)?;
        while let Some(Tok::Sym('|')) = self.peek() {
            self.pos += 1;
            let r = self.conj(depth)?;
            l = Expr::Or(Box::new(l), Box::new(r));
        }
        Ok(l)
    }

    fn conj(&mut self, depth: usize) -> Result<Expr, HoaError> {
        let mut l = self.atom(depth)?;
        while let Some(Tok::Sym('&')) = self.peek() {
            self.pos += 1;
            let r = self.atom(depth)?;
            l = Expr::And(Box::new(l), Box::new(r));
        }
        Ok(l)
    }

    fn atom(&mut self, depth: usize) -> Result<Expr, HoaError> {
        if depth > 200 {
            return self.err("label expression nested too deeply");
        }
        match self.next() {
            Some(Tok::Sym('!')) => Ok(Expr::Not(Box::new(self.atom(depth + 1)?))),
            Some(Tok::Sym('(')) => {
                let e = self.expr(depth + 1)?;
                self.expect_sym(')')?;
                Ok(e)
            }
            Some(Tok::Ident(w)) if w == "t" => Ok(Expr::True),
            Some(Tok::Ident(w)) if w == "f" => Ok(Expr::False),
            Some(Tok::Int(v)) => {
                if v >= 64 {
                    self.pos -= 1;
                    return self.err(format!("AP index {v} is out of range"));
                }
                Ok(Expr::Ap(v as u32))
            }
            Some(Tok::Alias(a)) => Ok(Expr::Alias(a)),
            _ => {
                self.pos = self.pos.saturating_sub(1);
                self.err("expected a label expression (AP index, t, f, @alias, !, parentheses)")
            }
        }
    }
}

/// The BDD of the label expression `e` over `num_ap` propositions, aliases
/// expanded (at most 400 deep); `line` names the label in errors.
fn eval_expr(
    e: &Expr,
    bdd: &mut Bdd,
    aliases: &FxMap<String, Expr>,
    num_ap: usize,
    line: usize,
    depth: usize,
) -> Result<BddRef, HoaError> {
    if depth > 400 {
        return Err(HoaError {
            line,
            message: "aliases nested too deeply (or recursive)".into(),
        });
    }
    Ok(match e {
        Expr::True => BddRef::TRUE,
        Expr::False => BddRef::FALSE,
        Expr::Ap(i) => {
            if *i as usize >= num_ap {
                return Err(HoaError {
                    line,
                    message: format!("AP index {i} is out of range (AP: {num_ap})"),
                });
            }
            bdd.var(*i)
        }
        Expr::Alias(a) => match aliases.get(a) {
            Some(x) => eval_expr(x, bdd, aliases, num_ap, line, depth + 1)?,
            None => {
                return Err(HoaError {
                    line,
                    message: format!("unknown alias @{a}"),
                });
            }
        },
        Expr::Not(x) => {
            let v = eval_expr(x, bdd, aliases, num_ap, line, depth + 1)?;
            bdd.not(v)
        }
        Expr::And(x, y) => {
            let a = eval_expr(x, bdd, aliases, num_ap, line, depth + 1)?;
            let b = eval_expr(y, bdd, aliases, num_ap, line, depth + 1)?;
            bdd.and(a, b)
        }
        Expr::Or(x, y) => {
            let a = eval_expr(x, bdd, aliases, num_ap, line, depth + 1)?;
            let b = eval_expr(y, bdd, aliases, num_ap, line, depth + 1)?;
            bdd.or(a, b)
        }
    })
}

/// Acceptance condition kinds the reader understands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Acc {
    Buchi,
    All,
    None,
}

/// A state of the body as written: its line, name, state label (with its
/// line), whether it is marked, and its edges.
struct RawState {
    line: usize,
    name: Option<String>,
    label: Option<(Expr, usize)>,
    marked: bool,
    edges: Vec<RawEdge>,
}

/// An edge of the body as written: `(label, target, marked, line)`.
type RawEdge = (Option<Expr>, u64, bool, usize);

/// What the header says (the items this reader uses).
#[derive(Default)]
struct Header {
    /// `States:`, if given.
    num_states: Option<u64>,
    /// Each `Start:` state, with its line.
    starts: Vec<(u64, usize)>,
    /// The `AP:` names, if given.
    aps: Option<Vec<String>>,
    /// `Acceptance:`, if given.
    acc: Option<Acc>,
    /// Each `Alias:`'s expression, by name.
    aliases: FxMap<String, Expr>,
}

/// The body's states by id, and their ids in the order given.
#[derive(Default)]
struct Body {
    states: FxMap<u64, RawState>,
    order: Vec<u64>,
}

/// Reads a HOA v1 automaton with Büchi acceptance (state- or transition-based)
/// into a state-based [`Buchi`] with one initial state.
///
/// # Errors
///
/// A [`HoaError`] naming the line for malformed input, an acceptance
/// condition other than `Inf(0)` (or the trivial `t` / `f`), alternation
/// (`&` between states), a state or AP index out of range, more than 64
/// propositions, or an unknown header whose name starts with a capital.
pub fn parse(text: &str) -> Result<Buchi, HoaError> {
    parse_limited(text, READER_MAX_STATES)
}

/// The most states [`parse`] accepts.
pub const READER_MAX_STATES: usize = 10_000_000;

/// [`parse`], refusing more than `max_states` states (from the `States:`
/// header or the state ids used) before anything per state is allocated.
///
/// The productions in order: `HOA: v1`, the header items up to `--BODY--`,
/// the body's states and edges up to `--END--`; then the states are
/// numbered, the labels evaluated and the automaton built.
pub fn parse_limited(text: &str, max_states: usize) -> Result<Buchi, HoaError> {
    let max_states = max_states.min(READER_MAX_STATES);
    let toks = lex(text)?;
    let last_line = text.lines().count().max(1);
    let mut p = Parser {
        toks,
        pos: 0,
        last_line,
    };
    p.format_version()?;
    let header = p.header(max_states)?;
    let aps = header.aps.clone().unwrap_or_default();
    let Some(acc) = header.acc else {
        return p.err("missing `Acceptance:` header");
    };
    let body = p.body(header.num_states)?;
    if p.pos < p.toks.len() {
        return p.err("text after --END-- (only one automaton is read)");
    }
    let n = number_states(&header, &body, max_states, last_line)?;
    let mut bdd = Bdd::new();
    let mut labels = Labels {
        bdd: &mut bdd,
        aliases: &header.aliases,
        num_ap: aps.len(),
    };
    let states = States::resolve(n, &body, &mut labels)?;
    Ok(build(&header.starts, states, acc, &mut bdd, aps))
}

impl Parser {
    /// `HOA: v1` (or a later v1 revision), first.
    fn format_version(&mut self) -> Result<(), HoaError> {
        match self.next() {
            Some(Tok::Header(h)) if h == "HOA" => {}
            _ => {
                self.pos = self.pos.saturating_sub(1);
                return self.err("expected `HOA: v1` first");
            }
        }
        match self.next() {
            Some(Tok::Ident(v)) if v == "v1" || v.starts_with("v1") => Ok(()),
            _ => {
                self.pos = self.pos.saturating_sub(1);
                self.err("only HOA version v1 is supported")
            }
        }
    }

    /// The header items, up to and with `--BODY--`.
    fn header(&mut self, max_states: usize) -> Result<Header, HoaError> {
        let mut header = Header::default();
        loop {
            let line = self.line();
            match self.next() {
                Some(Tok::Body) => return Ok(header),
                Some(Tok::Header(h)) => self.header_item(&h, line, max_states, &mut header)?,
                Some(Tok::Abort) => return self.err("the automaton was aborted (--ABORT--)"),
                None => return self.err("missing --BODY--"),
                Some(_) => {
                    self.pos -= 1;
                    return self.err("expected a header such as `States:` or `--BODY--`");
                }
            }
        }
    }

    /// The header item `name:` (read), on `line`, into `header`.
    fn header_item(
        &mut self,
        name: &str,
        line: usize,
        max_states: usize,
        header: &mut Header,
    ) -> Result<(), HoaError> {
        match name {
            "States" => header.num_states = Some(self.states_item(line, max_states)?),
            "Start" => header.starts.push((self.start_item()?, line)),
            "AP" => header.aps = Some(self.ap_item(line)?),
            "Alias" => {
                let (name, e) = self.alias_item()?;
                header.aliases.insert(name, e);
            }
            "Acceptance" => header.acc = Some(self.acceptance_item()?),
            // Informative only.
            "acc-name" | "tool" | "name" | "properties" => self.skip_item(),
            other => {
                if other.starts_with(|c: char| c.is_ascii_uppercase()) {
                    return Err(HoaError {
                        line,
                        message: format!("unsupported header `{other}:`"),
                    });
                }
                self.skip_item();
            }
        }
        Ok(())
    }

    /// Skips an item's values, to the next header or `--BODY--`.
    fn skip_item(&mut self) {
        while let Some(t) = self.peek() {
            if matches!(t, Tok::Header(_) | Tok::Body) {
                break;
            }
            self.pos += 1;
        }
    }

    /// `States: n`, at most `max_states`.
    fn states_item(&mut self, line: usize, max_states: usize) -> Result<u64, HoaError> {
        let n = self.int("a number of states")?;
        if n > max_states as u64 {
            return Err(HoaError {
                line,
                message: format!("States: {n} is more than the {max_states} states accepted here"),
            });
        }
        Ok(n)
    }

    /// `Start: s`, one state (no conjunction).
    fn start_item(&mut self) -> Result<u64, HoaError> {
        let s = self.int("a start state")?;
        if let Some(Tok::Sym('&')) = self.peek() {
            return self
                .err("a conjunction of start states (alternating automaton) is not supported");
        }
        Ok(s)
    }

    /// `AP: n "name" ...`: at most 64, with exactly `n` names.
    fn ap_item(&mut self, line: usize) -> Result<Vec<String>, HoaError> {
        let n = self.int("the number of atomic propositions")?;
        if n > 64 {
            return Err(HoaError {
                line,
                message: format!("{n} atomic propositions; at most 64 are supported"),
            });
        }
        let mut names = Vec::new();
        for _ in 0..n {
            match self.next() {
                Some(Tok::Str(s)) => names.push(s),
                _ => {
                    self.pos = self.pos.saturating_sub(1);
                    return self.err(format!(
                        "AP: announces {n} propositions but fewer names follow"
                    ));
                }
            }
        }
        if let Some(Tok::Str(_)) = self.peek() {
            return self.err(format!(
                "AP: announces {n} propositions but more names follow"
            ));
        }
        Ok(names)
    }

    /// `Alias: @name expression`.
    fn alias_item(&mut self) -> Result<(String, Expr), HoaError> {
        let name = match self.next() {
            Some(Tok::Alias(a)) => a,
            _ => {
                self.pos = self.pos.saturating_sub(1);
                return self.err("expected an @alias name");
            }
        };
        Ok((name, self.expr(0)?))
    }

    /// `Acceptance: n condition`, the condition running to the next header
    /// or `--BODY--`: `1 Inf(0)`, `t` or `f`.
    fn acceptance_item(&mut self) -> Result<Acc, HoaError> {
        let n = self.int("the number of acceptance sets")?;
        let cond_line = self.line();
        let mut cond = String::new();
        while let Some(t) = self.peek() {
            match t {
                Tok::Header(_) | Tok::Body => break,
                Tok::Ident(w) => cond.push_str(w),
                Tok::Int(v) => cond.push_str(&v.to_string()),
                Tok::Sym(c) => cond.push(*c),
                _ => cond.push('?'),
            }
            self.pos += 1;
        }
        match (n, cond.as_str()) {
            (1, "Inf(0)") => Ok(Acc::Buchi),
            (_, "t") => Ok(Acc::All),
            (_, "f") => Ok(Acc::None),
            _ => Err(HoaError {
                line: cond_line,
                message: format!(
                    "acceptance `{n} {cond}` is not Büchi; only `1 Inf(0)` (state- or transition-based Büchi) is supported"
                ),
            }),
        }
    }

    /// The body's states and edges, up to and with `--END--`; ids checked
    /// against `States:` (`num_states`) where it was given.
    fn body(&mut self, num_states: Option<u64>) -> Result<Body, HoaError> {
        let mut body = Body::default();
        let mut current: Option<u64> = None;
        loop {
            let line = self.line();
            match self.peek() {
                Some(Tok::End) => {
                    self.pos += 1;
                    return Ok(body);
                }
                Some(Tok::Abort) => return self.err("the automaton was aborted (--ABORT--)"),
                None => return self.err("missing --END--"),
                Some(Tok::Header(h)) if h == "State" => {
                    self.pos += 1;
                    let (id, st) = self.state_line(line, num_states)?;
                    if body.states.contains_key(&id) {
                        return Err(HoaError {
                            line,
                            message: format!("state {id} is defined twice"),
                        });
                    }
                    body.states.insert(id, st);
                    body.order.push(id);
                    current = Some(id);
                }
                Some(_) => {
                    let Some(cur) = current else {
                        return self.err("an edge before any `State:`");
                    };
                    let edge = self.edge_line(line, num_states)?;
                    if let Some(st) = body.states.get_mut(&cur) {
                        st.edges.push(edge);
                    }
                }
            }
        }
    }

    /// An optional label `[expression]`, with the line it starts on.
    fn label(&mut self) -> Result<Option<(Expr, usize)>, HoaError> {
        if let Some(Tok::Sym('[')) = self.peek() {
            self.pos += 1;
            let l = self.line();
            let e = self.expr(0)?;
            self.expect_sym(']')?;
            Ok(Some((e, l)))
        } else {
            Ok(None)
        }
    }

    /// After `State:` on `line`: `[label]? id "name"? {marks}?`.
    fn state_line(
        &mut self,
        line: usize,
        num_states: Option<u64>,
    ) -> Result<(u64, RawState), HoaError> {
        let label = self.label()?;
        let id = self.int("a state number")?;
        state_in_range("state", id, line, num_states)?;
        let name = if let Some(Tok::Str(s)) = self.peek() {
            let s = s.clone();
            self.pos += 1;
            Some(s)
        } else {
            None
        };
        let marked = read_marks(self)?;
        let st = RawState {
            line,
            name,
            label,
            marked,
            edges: Vec::new(),
        };
        Ok((id, st))
    }

    /// An edge on `line`: `[label]? target {marks}?` (one target, no
    /// conjunction).
    fn edge_line(&mut self, line: usize, num_states: Option<u64>) -> Result<RawEdge, HoaError> {
        let label = self.label()?.map(|(e, _)| e);
        let to = self.int("a target state")?;
        if let Some(Tok::Sym('&')) = self.peek() {
            return self
                .err("a conjunction of target states (alternating automaton) is not supported");
        }
        state_in_range("target state", to, line, num_states)?;
        let marked = read_marks(self)?;
        Ok((label, to, marked, line))
    }
}

/// Refuses the state `id` (named `what` in the message) at or beyond
/// `States:` where it was given, and beyond ten million.
fn state_in_range(
    what: &str,
    id: u64,
    line: usize,
    num_states: Option<u64>,
) -> Result<(), HoaError> {
    if let Some(n) = num_states
        && id >= n
    {
        return Err(HoaError {
            line,
            message: format!("{what} {id} is out of range (States: {n})"),
        });
    }
    if id > 10_000_000 {
        return Err(HoaError {
            line,
            message: format!("state number {id} is too large"),
        });
    }
    Ok(())
}

/// The number of states: `States:` where given, else the largest id
/// mentioned (by a state, an edge or `Start:`) plus one, at most
/// `max_states`; every start state must be below it.
fn number_states(
    header: &Header,
    body: &Body,
    max_states: usize,
    last_line: usize,
) -> Result<usize, HoaError> {
    let mut max_id = 0u64;
    for (&id, st) in &body.states {
        max_id = max_id.max(id);
        for e in &st.edges {
            max_id = max_id.max(e.1);
        }
    }
    for &(s, _) in &header.starts {
        max_id = max_id.max(s);
    }
    let n = match header.num_states {
        Some(n) => n as usize,
        None => {
            if body.states.is_empty() && header.starts.is_empty() {
                0
            } else {
                if max_id >= max_states as u64 {
                    return Err(HoaError {
                        line: last_line,
                        message: format!(
                            "state id {max_id} needs more than the {max_states} states accepted here"
                        ),
                    });
                }
                max_id as usize + 1
            }
        }
    };
    for &(s, line) in &header.starts {
        if s as usize >= n {
            return Err(HoaError {
                line,
                message: format!("start state {s} is out of range (States: {n})"),
            });
        }
    }
    Ok(n)
}

/// What label expressions are evaluated with: the BDD they are built in,
/// the header's aliases and the number of propositions.
struct Labels<'a> {
    bdd: &'a mut Bdd,
    aliases: &'a FxMap<String, Expr>,
    num_ap: usize,
}

impl Labels<'_> {
    /// The expression `e` (on `line`) as a BDD.
    fn eval(&mut self, e: &Expr, line: usize) -> Result<BddRef, HoaError> {
        eval_expr(e, self.bdd, self.aliases, self.num_ap, line, 0)
    }

    /// The implicit label of a state's `k`-th edge: the `k`-th letter, AP 0
    /// as the lowest bit.
    fn letter(&mut self, k: usize) -> BddRef {
        let mut c = Cube::TRUE;
        for i in 0..self.num_ap {
            if (k >> i) & 1 == 1 {
                c.pos |= 1u64 << i;
            } else {
                c.neg |= 1u64 << i;
            }
        }
        self.bdd.cube(c)
    }
}

/// The states numbered `0..n`, with their edges' guards evaluated.
struct States {
    /// Per state: edges `(target, guard, marked)`.
    edges: Vec<Vec<(usize, BddRef, bool)>>,
    /// Per state: whether it is marked.
    marked: Vec<bool>,
    /// Per state: its name (`q<id>` where none is given).
    names: Vec<String>,
    /// Whether some edge is marked (transition-based acceptance).
    edge_marks: bool,
}

impl States {
    /// The `n` states of `body`, each given state's guards evaluated in the
    /// order the states were given.
    fn resolve(n: usize, body: &Body, labels: &mut Labels<'_>) -> Result<States, HoaError> {
        let mut out = States {
            edges: vec![Vec::new(); n],
            marked: vec![false; n],
            names: (0..n).map(|q| format!("q{q}")).collect(),
            edge_marks: false,
        };
        for id in &body.order {
            out.add(*id as usize, &body.states[id], labels)?;
        }
        Ok(out)
    }

    /// State `q` as written in `st`: its mark, name and edges, each edge's
    /// guard its own label, the state's label, or the implicit one.
    fn add(&mut self, q: usize, st: &RawState, labels: &mut Labels<'_>) -> Result<(), HoaError> {
        self.marked[q] = st.marked;
        if let Some(nm) = &st.name {
            self.names[q] = nm.clone();
        }
        let state_label = match &st.label {
            Some((e, l)) => Some(labels.eval(e, *l)?),
            None => None,
        };
        check_implicit(st, state_label.is_some(), labels.num_ap)?;
        for (k, (label, to, marked, line)) in st.edges.iter().enumerate() {
            let g = match (label, state_label) {
                (Some(_), Some(_)) => {
                    return Err(HoaError {
                        line: *line,
                        message: "an edge label on a state that has a label".into(),
                    });
                }
                (Some(e), None) => labels.eval(e, *line)?,
                (None, Some(sl)) => sl,
                (None, None) => labels.letter(k),
            };
            if *marked {
                self.edge_marks = true;
            }
            self.edges[q].push((*to as usize, g, *marked));
        }
        Ok(())
    }
}

/// A state's unlabelled edges: all its edges or none, and, without a state
/// label, one per letter (at most 16 propositions).
fn check_implicit(st: &RawState, state_labelled: bool, num_ap: usize) -> Result<(), HoaError> {
    let implicit = st.edges.iter().filter(|e| e.0.is_none()).count();
    if implicit > 0 && implicit < st.edges.len() {
        return Err(HoaError {
            line: st.line,
            message: "state mixes labelled and unlabelled edges".into(),
        });
    }
    if implicit > 0 && !state_labelled {
        if num_ap > 16 {
            return Err(HoaError {
                line: st.line,
                message: "implicit labels with more than 16 propositions are not supported".into(),
            });
        }
        let letters = 1usize << num_ap;
        if implicit != letters {
            return Err(HoaError {
                line: st.line,
                message: format!(
                    "implicit labels need one edge per letter ({letters}), found {implicit}"
                ),
            });
        }
    }
    Ok(())
}

/// Optional acceptance marks `{0 ...}`: whether set 0 is named (the only
/// set there is).
fn read_marks(p: &mut Parser) -> Result<bool, HoaError> {
    let mut marked = false;
    if let Some(Tok::Sym('{')) = p.peek() {
        p.pos += 1;
        loop {
            match p.next() {
                Some(Tok::Sym('}')) => break,
                Some(Tok::Int(0)) => marked = true,
                Some(Tok::Int(v)) => {
                    p.pos -= 1;
                    return p.err(format!("acceptance set {v} does not exist (only set 0)"));
                }
                _ => {
                    p.pos = p.pos.saturating_sub(1);
                    return p.err("expected acceptance set numbers and `}`");
                }
            }
        }
    }
    Ok(marked)
}

/// The automaton of the `states` (state-based acceptance, one initial
/// state): under transition-based Büchi acceptance each state gets an
/// accepting copy entered through marked edges; several `starts` get a
/// fresh initial state with all their edges, none an empty language.
fn build(
    starts: &[(u64, usize)],
    states: States,
    acc: Acc,
    bdd: &mut Bdd,
    aps: Vec<String>,
) -> Buchi {
    let States {
        edges: st_edges,
        marked: st_marked,
        names,
        edge_marks,
    } = states;
    let n = st_edges.len();
    // State-based acceptance over `m` states.
    type Parts = (Vec<bool>, Vec<Vec<(usize, BddRef)>>, Vec<String>);
    let (mut acc_v, mut edges, mut nm): Parts = match acc {
        Acc::All | Acc::None => (
            vec![acc == Acc::All; n],
            st_edges
                .iter()
                .map(|es| es.iter().map(|&(t, g, _)| (t, g)).collect())
                .collect(),
            names.clone(),
        ),
        Acc::Buchi if !edge_marks => (
            st_marked.clone(),
            st_edges
                .iter()
                .map(|es| es.iter().map(|&(t, g, _)| (t, g)).collect())
                .collect(),
            names.clone(),
        ),
        Acc::Buchi => {
            // Transition-based: copy (q, 1) is entered through a marked edge
            // (or an edge of a marked state) and is accepting.
            let mut a = vec![false; 2 * n];
            let mut e = vec![Vec::new(); 2 * n];
            let mut nms = vec![String::new(); 2 * n];
            for q in 0..n {
                a[2 * q + 1] = true;
                nms[2 * q] = names[q].clone();
                nms[2 * q + 1] = format!("{}'", names[q]);
                for &(t, g, m) in &st_edges[q] {
                    let tgt = 2 * t + usize::from(m || st_marked[q]);
                    e[2 * q].push((tgt, g));
                    e[2 * q + 1].push((tgt, g));
                }
            }
            (a, e, nms)
        }
    };
    let scale = if acc == Acc::Buchi && edge_marks {
        2
    } else {
        1
    };
    let init = match starts.len() {
        0 => {
            // No initial state: the empty language.
            acc_v.push(false);
            edges.push(Vec::new());
            nm.push("init".into());
            acc_v.len() - 1
        }
        1 => starts[0].0 as usize * scale,
        _ => {
            let mut es = Vec::new();
            for &(s, _) in starts {
                es.extend(edges[s as usize * scale].iter().copied());
            }
            acc_v.push(false);
            edges.push(es);
            nm.push("init".into());
            acc_v.len() - 1
        }
    };
    if acc_v.is_empty() {
        acc_v.push(false);
        edges.push(Vec::new());
        nm.push("init".into());
    }
    let mut nba = Nba {
        init,
        acc: acc_v,
        edges,
        names: nm,
    };
    nba.merge_parallel(bdd);
    if scale == 2 {
        nba.trim();
    }
    nba.into_buchi(bdd, aps, false)
}
