//! Where a debugging session's commands come from and its answers go: a
//! [`Console`]. The command line's is a terminal (or a piped script); the
//! tests' is a [`Script`], which keeps the transcript.

use std::collections::VecDeque;

/// What the prompt got.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A line (a command, a blank line, a comment).
    Line(String),
    /// The end of the input: the session goes on as after `continue`.
    End,
    /// Stop the run now (e.g. Ctrl-C at the prompt), in words.
    Quit(String),
}

/// What a running session is asked, polled at every point it may stop at.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Poll {
    /// Nothing: go on.
    Run,
    /// Stop here (e.g. `pause` typed, Ctrl-C), in words.
    Pause(String),
    /// End the run (e.g. a second Ctrl-C), in words.
    Quit(String),
}

/// The debugger's terminal.
pub trait Console {
    /// Shows `prompt` and waits for the next line.
    fn read(&mut self, prompt: &str) -> Input;
    /// Shows `text` (one line or more, without the last newline).
    fn print(&mut self, text: &str);
    /// While the run goes: whether to pause or quit (default: never). Called
    /// at every point the run may stop at, so it must be cheap.
    fn poll(&mut self) -> Poll {
        Poll::Run
    }
    /// The run goes (`true`) or waits at the prompt (`false`).
    fn running(&mut self, _running: bool) {}
}

/// A console that reads a script's lines and writes the transcript into a
/// string: each command after the prompt, as a terminal would show it.
#[derive(Clone, Debug, Default)]
pub struct Script {
    lines: VecDeque<String>,
    transcript: String,
}

impl Script {
    /// A console reading the lines of `text`.
    pub fn new(text: &str) -> Script {
        Script {
            lines: text.lines().map(str::to_string).collect(),
            transcript: String::new(),
        }
    }

    /// What the session printed, commands included.
    pub fn transcript(&self) -> &str {
        &self.transcript
    }
}

impl Console for Script {
    fn read(&mut self, prompt: &str) -> Input {
        match self.lines.pop_front() {
            Some(line) => {
                self.transcript.push_str(prompt);
                self.transcript.push_str(&line);
                self.transcript.push('\n');
                Input::Line(line)
            }
            None => Input::End,
        }
    }

    fn print(&mut self, text: &str) {
        self.transcript.push_str(text);
        self.transcript.push('\n');
    }
}
