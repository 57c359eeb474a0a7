//! The debugger's commands, as typed at its prompt or read from a command
//! file: [`parse`] turns a line into a [`Command`], or says what is wrong
//! with it ([`CommandError`]).

use thiserror::Error;

/// Which trees a `break tree` stops at the start of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeKind {
    /// Every tree (the prefix tree, a resumed prefix tree, every suffix tree).
    Any,
    /// The prefix tree (and its resumption after every suffix failed).
    Prefix,
    /// Every suffix tree.
    Suffix,
}

/// Where the run stops: a breakpoint, or the `best-cost` watchpoint.
#[derive(Clone, Debug, PartialEq)]
pub enum Breakpoint {
    /// At the end of iteration `N` (the global counter, the recording's
    /// `iteration` timeline).
    Iteration(u64),
    /// At the end of an iteration whose sample (`x_rand`) lies in a region
    /// with this label.
    SampleIn(String),
    /// At the end of an iteration that added a node in an accepting state.
    StateAccepting,
    /// Where a goal was found (an accepting prefix node, or a node closing
    /// a suffix cycle).
    Goal,
    /// Where the best complete plan improved (the first plan too).
    Plan,
    /// At the end of an iteration that rewired a node.
    Rewire,
    /// At the end of an iteration that added no node (its failed check in
    /// the reason).
    NothingAdded,
    /// At the start of a tree of this kind.
    Tree(TreeKind),
    /// `watch best-cost`: at the end of an iteration that changed the
    /// growing tree's best goal cost (its first goal included).
    BestCost,
}

impl std::fmt::Display for Breakpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Breakpoint::Iteration(n) => write!(f, "break iteration {n}"),
            Breakpoint::SampleIn(l) => write!(f, "break when sample in {l}"),
            Breakpoint::StateAccepting => f.write_str("break when state accepting"),
            Breakpoint::Goal => f.write_str("break goal"),
            Breakpoint::Plan => f.write_str("break plan"),
            Breakpoint::Rewire => f.write_str("break rewire"),
            Breakpoint::NothingAdded => f.write_str("break nothing-added"),
            Breakpoint::Tree(TreeKind::Any) => f.write_str("break tree"),
            Breakpoint::Tree(TreeKind::Prefix) => f.write_str("break tree prefix"),
            Breakpoint::Tree(TreeKind::Suffix) => f.write_str("break tree suffix"),
            Breakpoint::BestCost => f.write_str("watch best-cost"),
        }
    }
}

/// One command of the debugger.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `break ...`, `watch best-cost`: add a breakpoint.
    Break(Breakpoint),
    /// `info break`: list the breakpoints.
    InfoBreak,
    /// `delete N` (one), `delete` (all).
    Delete(Option<usize>),
    /// `step [N]`: run N iterations (1 by default).
    Step(u64),
    /// `next-event`: run to the next event (a goal, a tree's start or end,
    /// a better plan, the run's end).
    NextEvent,
    /// `continue`: run to the next breakpoint, or the end.
    Continue,
    /// `finish`: run to the end of the current tree.
    Finish,
    /// `pause`: stop a running run (at a prompt: nothing to do).
    Pause,
    /// `why`: the current draw's headline and its step-by-step account.
    Why,
    /// `tree`: the trees' sizes, best goals, states reached.
    Tree,
    /// `node N`: a node of the current tree and its path to the root.
    Node(usize),
    /// `back N`: to N iterations earlier (replayed from the seed).
    Back(u64),
    /// `goto K`: to iteration K (earlier: replayed from the seed).
    Goto(u64),
    /// `goto cursor`: to the iteration selected in the viewer.
    GotoCursor,
    /// `help`.
    Help,
    /// `quit`: end the run here.
    Quit,
}

/// A line that is not a command.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum CommandError {
    /// No command of that name.
    #[error("unknown command '{command}' (`help` lists the commands)")]
    Unknown {
        /// The line's first word.
        command: String,
    },
    /// A command with arguments it does not take.
    #[error("{command}: {message}")]
    Usage {
        /// The command, as typed.
        command: String,
        /// What is wrong, and how it is written.
        message: String,
    },
}

/// The commands in one screen (`help`).
pub const HELP: &str = "\
breakpoints: break iteration N | break when sample in LABEL | break when state accepting
             break goal | break plan | break rewire | break nothing-added
             break tree [prefix|suffix] | watch best-cost | info break | delete [N]
running:     step [N] (s) | next-event (n) | continue (c) | finish | pause (while running; Ctrl-C too)
looking:     why | tree | node N
travelling:  back [N] | goto K | goto cursor (replayed from the seed: the planner is deterministic)
             quit (q; a second Ctrl-C too) ends the run; the end of the input means continue";

/// A number argument.
fn number<T: std::str::FromStr>(command: &str, word: &str, what: &str) -> Result<T, CommandError> {
    word.parse().map_err(|_| CommandError::Usage {
        command: command.to_string(),
        message: format!("'{word}' is not {what}"),
    })
}

/// Parses one line: `Ok(None)` for a blank line or a comment (`# ...`).
pub fn parse(line: &str) -> Result<Option<Command>, CommandError> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let words: Vec<&str> = line.split_whitespace().collect();
    let usage = |message: &str| CommandError::Usage {
        command: line.to_string(),
        message: message.to_string(),
    };
    let command = match words.as_slice() {
        ["break" | "b", rest @ ..] => Command::Break(breakpoint(line, rest)?),
        ["watch", "best-cost"] => Command::Break(Breakpoint::BestCost),
        ["watch", ..] => return Err(usage("the one watchpoint is `watch best-cost`")),
        ["info", "break" | "breakpoints" | "b"] => Command::InfoBreak,
        ["info", ..] => return Err(usage("`info break` lists the breakpoints")),
        ["delete" | "d"] => Command::Delete(None),
        ["delete" | "d", n] => Command::Delete(Some(number(line, n, "a breakpoint number")?)),
        ["step" | "s"] => Command::Step(1),
        ["step" | "s", n] => match number::<u64>(line, n, "a number of iterations")? {
            0 => return Err(usage("step at least 1 iteration")),
            n => Command::Step(n),
        },
        ["next-event" | "next" | "n"] => Command::NextEvent,
        ["continue" | "c"] => Command::Continue,
        ["finish"] => Command::Finish,
        ["pause"] => Command::Pause,
        ["why"] => Command::Why,
        ["tree"] => Command::Tree,
        ["node", n] => Command::Node(number(line, n, "a node number")?),
        ["node"] => return Err(usage("which node? `node N`")),
        ["back"] => Command::Back(1),
        ["back", n] => Command::Back(number(line, n, "a number of iterations")?),
        ["goto", "cursor"] => Command::GotoCursor,
        ["goto", k] => Command::Goto(number(line, k, "an iteration number")?),
        ["goto"] => return Err(usage("which iteration? `goto K`, or `goto cursor`")),
        ["help" | "h" | "?"] => Command::Help,
        ["quit" | "q" | "exit"] => Command::Quit,
        [
            first @ ("step" | "s" | "next-event" | "next" | "n" | "continue" | "c" | "finish"
            | "pause" | "why" | "tree" | "node" | "back" | "delete" | "d" | "help"
            | "quit" | "q"),
            ..,
        ] => {
            return Err(usage(&format!(
                "too many words after `{first}` (`help` lists the commands)"
            )));
        }
        [first, ..] => {
            return Err(CommandError::Unknown {
                command: (*first).to_string(),
            });
        }
        [] => return Ok(None),
    };
    Ok(Some(command))
}

/// The breakpoint of `break WORDS...`.
fn breakpoint(line: &str, words: &[&str]) -> Result<Breakpoint, CommandError> {
    let usage = |message: &str| CommandError::Usage {
        command: line.to_string(),
        message: message.to_string(),
    };
    Ok(match words {
        ["iteration", n] => Breakpoint::Iteration(number(line, n, "an iteration number")?),
        ["when", "sample", "in", label] => Breakpoint::SampleIn((*label).to_string()),
        ["when", "state", "accepting"] => Breakpoint::StateAccepting,
        ["goal"] => Breakpoint::Goal,
        ["plan"] => Breakpoint::Plan,
        ["rewire"] => Breakpoint::Rewire,
        ["nothing-added"] => Breakpoint::NothingAdded,
        ["tree"] => Breakpoint::Tree(TreeKind::Any),
        ["tree", "prefix"] => Breakpoint::Tree(TreeKind::Prefix),
        ["tree", "suffix"] => Breakpoint::Tree(TreeKind::Suffix),
        ["iteration"] => return Err(usage("which iteration? `break iteration N`")),
        ["when", "sample", "in"] => {
            return Err(usage("in which region? `break when sample in LABEL`"));
        }
        ["when", ..] => {
            return Err(usage(
                "`break when sample in LABEL` or `break when state accepting`",
            ));
        }
        ["tree", ..] => {
            return Err(usage(
                "`break tree`, `break tree prefix` or `break tree suffix`",
            ));
        }
        _ => {
            return Err(usage(
                "break iteration N | when sample in LABEL | when state accepting | goal | plan | rewire | nothing-added | tree [prefix|suffix]",
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_parses_and_prints_back() {
        for (line, cmd) in [
            (
                "break iteration 50",
                Command::Break(Breakpoint::Iteration(50)),
            ),
            (
                "  break when sample in l2 ",
                Command::Break(Breakpoint::SampleIn("l2".into())),
            ),
            ("watch best-cost", Command::Break(Breakpoint::BestCost)),
            ("step", Command::Step(1)),
            ("s 5", Command::Step(5)),
            ("delete", Command::Delete(None)),
            ("delete 2", Command::Delete(Some(2))),
            ("goto cursor", Command::GotoCursor),
            ("back", Command::Back(1)),
            ("node 0", Command::Node(0)),
        ] {
            assert_eq!(parse(line), Ok(Some(cmd)), "{line}");
        }
        for b in [
            Breakpoint::Iteration(3),
            Breakpoint::SampleIn("l1".into()),
            Breakpoint::StateAccepting,
            Breakpoint::Tree(TreeKind::Suffix),
            Breakpoint::BestCost,
        ] {
            assert_eq!(parse(&b.to_string()), Ok(Some(Command::Break(b))));
        }
        assert_eq!(parse("# a comment"), Ok(None));
        assert_eq!(parse("   "), Ok(None));
    }

    #[test]
    fn bad_lines_say_what_is_wrong() {
        let e = parse("frobnicate 3").unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown command 'frobnicate' (`help` lists the commands)"
        );
        let e = parse("step x").unwrap_err().to_string();
        assert!(e.contains("'x' is not a number of iterations"), "{e}");
        let e = parse("step 0").unwrap_err().to_string();
        assert!(e.contains("at least 1"), "{e}");
        let e = parse("break tree sideways").unwrap_err().to_string();
        assert!(e.contains("break tree suffix"), "{e}");
        let e = parse("why not").unwrap_err().to_string();
        assert!(e.contains("too many words after `why`"), "{e}");
    }
}
