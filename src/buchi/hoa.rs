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

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, HoaError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = 1;
    let err = |line: usize, m: String| HoaError { line, message: m };
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            line += 1;
            i += 1;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            // Comments nest in HOA.
            let start = line;
            let mut depth = 0;
            loop {
                if i + 1 >= b.len() {
                    return Err(err(start, "unterminated comment".into()));
                }
                if b[i] == b'/' && b[i + 1] == b'*' {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b[i + 1] == b'/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
            }
        } else if c == b'"' {
            let start = line;
            let mut s = Vec::new();
            i += 1;
            loop {
                match b.get(i) {
                    None => return Err(err(start, "unterminated string".into())),
                    Some(b'"') => {
                        i += 1;
                        break;
                    }
                    Some(b'\\') => {
                        if let Some(&n) = b.get(i + 1) {
                            s.push(n);
                            if n == b'\n' {
                                line += 1;
                            }
                        }
                        i += 2;
                    }
                    Some(&ch) => {
                        if ch == b'\n' {
                            line += 1;
                        }
                        s.push(ch);
                        i += 1;
                    }
                }
            }
            out.push((Tok::Str(String::from_utf8_lossy(&s).into_owned()), start));
        } else if c.is_ascii_digit() {
            let st = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            let s = &text[st..i];
            let v = s
                .parse::<u64>()
                .map_err(|_| err(line, format!("number {s} is too large")))?;
            out.push((Tok::Int(v), line));
        } else if c == b'-' && text[i..].starts_with("--") {
            let rest = &text[i..];
            let (tok, len) = if rest.starts_with("--BODY--") {
                (Tok::Body, 8)
            } else if rest.starts_with("--END--") {
                (Tok::End, 7)
            } else if rest.starts_with("--ABORT--") {
                (Tok::Abort, 9)
            } else {
                return Err(err(line, "unexpected `--`".into()));
            };
            out.push((tok, line));
            i += len;
        } else if c.is_ascii_alphabetic() || c == b'_' || c == b'@' {
            let st = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'-') {
                i += 1;
            }
            let word = &text[st..i];
            if c == b'@' {
                out.push((Tok::Alias(word[1..].to_string()), line));
            } else if b.get(i) == Some(&b':') {
                i += 1;
                out.push((Tok::Header(word.to_string()), line));
            } else {
                out.push((Tok::Ident(word.to_string()), line));
            }
        } else if b"!&|()[]{}".contains(&c) {
            out.push((Tok::Sym(c as char), line));
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(err(line, format!("unexpected character `{ch}`")));
        }
    }
    Ok(out)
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

struct RawState {
    line: usize,
    name: Option<String>,
    label: Option<(Expr, usize)>,
    marked: bool,
    /// (label, target, marked, line)
    edges: Vec<(Option<Expr>, u64, bool, usize)>,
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
pub fn parse_limited(text: &str, max_states: usize) -> Result<Buchi, HoaError> {
    let max_states = max_states.min(READER_MAX_STATES);
    let toks = lex(text)?;
    let last_line = text.lines().count().max(1);
    let mut p = Parser {
        toks,
        pos: 0,
        last_line,
    };
    // Header.
    match p.next() {
        Some(Tok::Header(h)) if h == "HOA" => {}
        _ => {
            p.pos = p.pos.saturating_sub(1);
            return p.err("expected `HOA: v1` first");
        }
    }
    match p.next() {
        Some(Tok::Ident(v)) if v == "v1" || v.starts_with("v1") => {}
        _ => {
            p.pos = p.pos.saturating_sub(1);
            return p.err("only HOA version v1 is supported");
        }
    }
    let mut num_states: Option<u64> = None;
    let mut starts: Vec<(u64, usize)> = Vec::new();
    let mut aps: Option<Vec<String>> = None;
    let mut acc: Option<Acc> = None;
    let mut aliases: FxMap<String, Expr> = FxMap::default();
    loop {
        let line = p.line();
        match p.next() {
            Some(Tok::Body) => break,
            Some(Tok::Header(h)) => match h.as_str() {
                "States" => {
                    let n = p.int("a number of states")?;
                    if n > max_states as u64 {
                        return Err(HoaError {
                            line,
                            message: format!(
                                "States: {n} is more than the {max_states} states accepted here"
                            ),
                        });
                    }
                    num_states = Some(n);
                }
                "Start" => {
                    let s = p.int("a start state")?;
                    if let Some(Tok::Sym('&')) = p.peek() {
                        return p.err(
                            "a conjunction of start states (alternating automaton) is not supported",
                        );
                    }
                    starts.push((s, line));
                }
                "AP" => {
                    let n = p.int("the number of atomic propositions")?;
                    if n > 64 {
                        return Err(HoaError {
                            line,
                            message: format!("{n} atomic propositions; at most 64 are supported"),
                        });
                    }
                    let mut names = Vec::new();
                    for _ in 0..n {
                        match p.next() {
                            Some(Tok::Str(s)) => names.push(s),
                            _ => {
                                p.pos = p.pos.saturating_sub(1);
                                return p.err(format!(
                                    "AP: announces {n} propositions but fewer names follow"
                                ));
                            }
                        }
                    }
                    if let Some(Tok::Str(_)) = p.peek() {
                        return p.err(format!(
                            "AP: announces {n} propositions but more names follow"
                        ));
                    }
                    aps = Some(names);
                }
                "Alias" => {
                    let name = match p.next() {
                        Some(Tok::Alias(a)) => a,
                        _ => {
                            p.pos = p.pos.saturating_sub(1);
                            return p.err("expected an @alias name");
                        }
                    };
                    let e = p.expr(0)?;
                    aliases.insert(name, e);
                }
                "Acceptance" => {
                    let n = p.int("the number of acceptance sets")?;
                    let cond_line = p.line();
                    let mut cond = String::new();
                    // The condition runs to the next header or --BODY--.
                    while let Some(t) = p.peek() {
                        match t {
                            Tok::Header(_) | Tok::Body => break,
                            Tok::Ident(w) => cond.push_str(w),
                            Tok::Int(v) => cond.push_str(&v.to_string()),
                            Tok::Sym(c) => cond.push(*c),
                            _ => cond.push('?'),
                        }
                        p.pos += 1;
                    }
                    acc = Some(match (n, cond.as_str()) {
                        (1, "Inf(0)") => Acc::Buchi,
                        (_, "t") => Acc::All,
                        (_, "f") => Acc::None,
                        _ => {
                            return Err(HoaError {
                                line: cond_line,
                                message: format!(
                                    "acceptance `{n} {cond}` is not Büchi; only `1 Inf(0)` (state- or transition-based Büchi) is supported"
                                ),
                            });
                        }
                    });
                }
                "acc-name" | "tool" | "name" | "properties" => {
                    // Informative only: skip to the next header.
                    while let Some(t) = p.peek() {
                        if matches!(t, Tok::Header(_) | Tok::Body) {
                            break;
                        }
                        p.pos += 1;
                    }
                }
                other => {
                    if other.starts_with(|c: char| c.is_ascii_uppercase()) {
                        return Err(HoaError {
                            line,
                            message: format!("unsupported header `{other}:`"),
                        });
                    }
                    while let Some(t) = p.peek() {
                        if matches!(t, Tok::Header(_) | Tok::Body) {
                            break;
                        }
                        p.pos += 1;
                    }
                }
            },
            Some(Tok::Abort) => return p.err("the automaton was aborted (--ABORT--)"),
            None => return p.err("missing --BODY--"),
            Some(_) => {
                p.pos -= 1;
                return p.err("expected a header such as `States:` or `--BODY--`");
            }
        }
    }
    let aps = aps.unwrap_or_default();
    let acc = match acc {
        Some(a) => a,
        None => return p.err("missing `Acceptance:` header"),
    };
    // Body.
    let mut states: FxMap<u64, RawState> = FxMap::default();
    let mut order: Vec<u64> = Vec::new();
    let mut current: Option<u64> = None;
    loop {
        let line = p.line();
        match p.peek() {
            Some(Tok::End) => {
                p.pos += 1;
                break;
            }
            Some(Tok::Abort) => return p.err("the automaton was aborted (--ABORT--)"),
            None => return p.err("missing --END--"),
            Some(Tok::Header(h)) if h == "State" => {
                p.pos += 1;
                let label = if let Some(Tok::Sym('[')) = p.peek() {
                    p.pos += 1;
                    let l = p.line();
                    let e = p.expr(0)?;
                    p.expect_sym(']')?;
                    Some((e, l))
                } else {
                    None
                };
                let id = p.int("a state number")?;
                if let Some(n) = num_states
                    && id >= n
                {
                    return Err(HoaError {
                        line,
                        message: format!("state {id} is out of range (States: {n})"),
                    });
                }
                if id > 10_000_000 {
                    return Err(HoaError {
                        line,
                        message: format!("state number {id} is too large"),
                    });
                }
                let name = if let Some(Tok::Str(s)) = p.peek() {
                    let s = s.clone();
                    p.pos += 1;
                    Some(s)
                } else {
                    None
                };
                let marked = read_marks(&mut p)?;
                if states.contains_key(&id) {
                    return Err(HoaError {
                        line,
                        message: format!("state {id} is defined twice"),
                    });
                }
                states.insert(
                    id,
                    RawState {
                        line,
                        name,
                        label,
                        marked,
                        edges: Vec::new(),
                    },
                );
                order.push(id);
                current = Some(id);
            }
            Some(_) => {
                let Some(cur) = current else {
                    return p.err("an edge before any `State:`");
                };
                let label = if let Some(Tok::Sym('[')) = p.peek() {
                    p.pos += 1;
                    let e = p.expr(0)?;
                    p.expect_sym(']')?;
                    Some(e)
                } else {
                    None
                };
                let to = p.int("a target state")?;
                if let Some(Tok::Sym('&')) = p.peek() {
                    return p.err(
                        "a conjunction of target states (alternating automaton) is not supported",
                    );
                }
                if let Some(n) = num_states
                    && to >= n
                {
                    return Err(HoaError {
                        line,
                        message: format!("target state {to} is out of range (States: {n})"),
                    });
                }
                if to > 10_000_000 {
                    return Err(HoaError {
                        line,
                        message: format!("state number {to} is too large"),
                    });
                }
                let marked = read_marks(&mut p)?;
                if let Some(st) = states.get_mut(&cur) {
                    st.edges.push((label, to, marked, line));
                }
            }
        }
    }
    if p.pos < p.toks.len() {
        return p.err("text after --END-- (only one automaton is read)");
    }
    // Number the states: ids as given, up to the largest mentioned.
    let mut max_id = 0u64;
    for (&id, st) in &states {
        max_id = max_id.max(id);
        for e in &st.edges {
            max_id = max_id.max(e.1);
        }
    }
    for &(s, _) in &starts {
        max_id = max_id.max(s);
    }
    let n = match num_states {
        Some(n) => n as usize,
        None => {
            if states.is_empty() && starts.is_empty() {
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
    for &(s, line) in &starts {
        if s as usize >= n {
            return Err(HoaError {
                line,
                message: format!("start state {s} is out of range (States: {n})"),
            });
        }
    }
    let mut bdd = Bdd::new();
    let num_ap = aps.len();
    // Per state: edges (target, guard, marked) and whether the state is marked.
    let mut st_edges: Vec<Vec<(usize, BddRef, bool)>> = vec![Vec::new(); n];
    let mut st_marked = vec![false; n];
    let mut names: Vec<String> = (0..n).map(|q| format!("q{q}")).collect();
    let mut edge_marks = false;
    for id in &order {
        let st = &states[id];
        let q = *id as usize;
        st_marked[q] = st.marked;
        if let Some(nm) = &st.name {
            names[q] = nm.clone();
        }
        let state_label = match &st.label {
            Some((e, l)) => Some(eval_expr(e, &mut bdd, &aliases, num_ap, *l, 0)?),
            None => None,
        };
        let implicit = st.edges.iter().filter(|e| e.0.is_none()).count();
        if implicit > 0 && implicit < st.edges.len() {
            return Err(HoaError {
                line: st.line,
                message: "state mixes labelled and unlabelled edges".into(),
            });
        }
        if implicit > 0 && state_label.is_none() {
            if num_ap > 16 {
                return Err(HoaError {
                    line: st.line,
                    message: "implicit labels with more than 16 propositions are not supported"
                        .into(),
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
        for (k, (label, to, marked, line)) in st.edges.iter().enumerate() {
            let g = match (label, state_label) {
                (Some(_), Some(_)) => {
                    return Err(HoaError {
                        line: *line,
                        message: "an edge label on a state that has a label".into(),
                    });
                }
                (Some(e), None) => eval_expr(e, &mut bdd, &aliases, num_ap, *line, 0)?,
                (None, Some(sl)) => sl,
                (None, None) => {
                    // Implicit label: the k-th letter, AP 0 as the lowest bit.
                    let mut c = Cube::TRUE;
                    for i in 0..num_ap {
                        if (k >> i) & 1 == 1 {
                            c.pos |= 1u64 << i;
                        } else {
                            c.neg |= 1u64 << i;
                        }
                    }
                    bdd.cube(c)
                }
            };
            if *marked {
                edge_marks = true;
            }
            st_edges[q].push((*to as usize, g, *marked));
        }
    }
    let buchi = build(
        n, &starts, st_edges, st_marked, edge_marks, acc, names, &mut bdd, aps,
    );
    Ok(buchi)
}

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

#[allow(clippy::too_many_arguments)]
fn build(
    n: usize,
    starts: &[(u64, usize)],
    st_edges: Vec<Vec<(usize, BddRef, bool)>>,
    st_marked: Vec<bool>,
    edge_marks: bool,
    acc: Acc,
    names: Vec<String>,
    bdd: &mut Bdd,
    aps: Vec<String>,
) -> Buchi {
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
