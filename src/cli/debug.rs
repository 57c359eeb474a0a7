//! `nngtl debug`: the run `nngtl plan` makes with the same arguments, under
//! a prompt (see the library's `nngtl::debug`, and docs/debug.md). The
//! problem, the sampler, the recording and the plan file are made by the
//! functions `plan` uses; the session wraps the recording's observers.
//! Needs the `rerun` feature (the session's `why` is the recording's
//! narration).

use std::path::PathBuf;

use super::PlanArgs;
#[cfg(not(feature = "rerun"))]
use crate::sampling::Registry;

/// `nngtl debug`: plan under a prompt.
#[derive(clap::Args, Debug)]
pub struct DebugArgs {
    #[command(flatten)]
    plan: PlanArgs,
    /// Run the commands of this file first (one a line, `#` starts a
    /// comment), then those of the standard input; the end of the input
    /// means `continue`.
    #[arg(long, value_name = "FILE")]
    commands: Option<PathBuf>,
}

/// Without the `rerun` feature: says which feature `debug` needs.
#[cfg(not(feature = "rerun"))]
pub fn debug_cmd(_a: DebugArgs, _registry: &Registry) -> Result<std::process::ExitCode, String> {
    Err("debug needs the `rerun` feature, which this nngtl was built without (build with the default features)".into())
}

#[cfg(feature = "rerun")]
pub use session::debug_cmd;

#[cfg(feature = "rerun")]
mod session {
    use std::collections::VecDeque;
    use std::io::{BufRead, IsTerminal, Write};
    use std::process::ExitCode;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
    use std::time::Duration;

    use crate::debug::{Console, Debugger, Ending, Input, Poll, Replay};
    use crate::planner::Planner;
    use crate::recording::partial_path;
    use crate::sampling::Registry;

    use super::super::{out, strategy_error};
    use super::DebugArgs;

    /// Ctrl-C presses so far (the signal handler counts them).
    static INTERRUPTS: AtomicUsize = AtomicUsize::new(0);

    /// Counts Ctrl-C instead of ending the process: the session pauses at
    /// the first, ends the run at a second (or at one typed at the prompt).
    #[cfg(unix)]
    fn catch_interrupts() {
        unsafe extern "C" {
            fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
        }
        extern "C" fn on_interrupt(_signum: i32) {
            INTERRUPTS.fetch_add(1, Ordering::SeqCst);
        }
        const SIGINT: i32 = 2;
        // SAFETY: the C library's `signal`, with a handler that only adds
        // to an atomic counter (async-signal-safe); SIGINT is 2 on every
        // unix.
        unsafe {
            signal(SIGINT, on_interrupt);
        }
    }

    /// Elsewhere Ctrl-C ends the process, as it would `plan`.
    #[cfg(not(unix))]
    fn catch_interrupts() {}

    /// The terminal: the command file's lines, then the standard input's
    /// (read on a thread of its own, so that `pause` and Ctrl-C reach a
    /// running session).
    struct Terminal {
        file: VecDeque<String>,
        lines: Receiver<Option<String>>,
        /// The standard input is a terminal (it echoes what is typed;
        /// `pause` typed while the run goes stops it).
        interactive: bool,
        running: Arc<AtomicBool>,
        pause: Arc<AtomicBool>,
        /// The Ctrl-C presses answered so far.
        seen: usize,
    }

    impl Terminal {
        fn start(script: &str) -> Terminal {
            let interactive = std::io::stdin().is_terminal();
            let running = Arc::new(AtomicBool::new(false));
            let pause = Arc::new(AtomicBool::new(false));
            let (tx, lines) = channel();
            let (run, stop) = (Arc::clone(&running), Arc::clone(&pause));
            let reader = std::thread::Builder::new()
                .name("nngtl debug input".into())
                .spawn(move || {
                    let stdin = std::io::stdin();
                    for line in stdin.lock().lines() {
                        let Ok(line) = line else { break };
                        if interactive && run.load(Ordering::SeqCst) {
                            if line.trim() == "pause" {
                                stop.store(true, Ordering::SeqCst);
                                continue;
                            }
                            out!(
                                "(the run goes on: `pause` or Ctrl-C stops it; `{}` waits for the next stop)",
                                line.trim()
                            );
                        }
                        if tx.send(Some(line)).is_err() {
                            return;
                        }
                    }
                    let _ = tx.send(None);
                });
            if reader.is_err() {
                eprintln!("warning: cannot read the standard input: only --commands is read");
            }
            Terminal {
                file: script.lines().map(str::to_string).collect(),
                lines,
                interactive,
                running,
                pause,
                seen: INTERRUPTS.load(Ordering::SeqCst),
            }
        }
    }

    impl Console for Terminal {
        fn read(&mut self, prompt: &str) -> Input {
            {
                let mut out = std::io::stdout().lock();
                let _ = write!(out, "{prompt}");
                let _ = out.flush();
            }
            if let Some(line) = self.file.pop_front() {
                out!("{line}");
                return Input::Line(line);
            }
            loop {
                let n = INTERRUPTS.load(Ordering::SeqCst);
                if n > self.seen {
                    self.seen = n;
                    out!();
                    return Input::Quit("interrupted (Ctrl-C at the prompt)".into());
                }
                match self.lines.recv_timeout(Duration::from_millis(100)) {
                    Ok(Some(line)) => {
                        if !self.interactive {
                            out!("{line}");
                        }
                        return Input::Line(line);
                    }
                    Ok(None) | Err(RecvTimeoutError::Disconnected) => {
                        out!();
                        return Input::End;
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            }
        }

        fn print(&mut self, text: &str) {
            out!("{text}");
        }

        fn poll(&mut self) -> Poll {
            let n = INTERRUPTS.load(Ordering::Relaxed);
            if n >= self.seen + 2 {
                self.seen = n;
                return Poll::Quit("interrupted twice (Ctrl-C)".into());
            }
            if n > self.seen {
                self.seen = n;
                return Poll::Pause("interrupted (Ctrl-C; a second one ends the run)".into());
            }
            if self.pause.swap(false, Ordering::SeqCst) {
                return Poll::Pause("pause typed".into());
            }
            Poll::Run
        }

        fn running(&mut self, running: bool) {
            self.running.store(running, Ordering::SeqCst);
        }
    }

    /// `nngtl debug`.
    pub fn debug_cmd(a: DebugArgs, registry: &Registry) -> Result<ExitCode, String> {
        let DebugArgs { plan: p, commands } = a;
        let script = match &commands {
            Some(path) => std::fs::read_to_string(path)
                .map_err(|e| format!("{}: cannot read: {e}", path.display()))?,
            None => String::new(),
        };
        // As `plan` makes them: the problem, the sampler, the recording.
        let run = p.set_up(registry)?;
        let sampler = run.first_sampler()?;
        let outputs = run.outputs(&p, true)?;
        let budget = run.budget;
        let watch = outputs.watch(run.strategy, &run.settings, &p.run, budget);
        catch_interrupts();
        let console = Terminal::start(&script);
        let replay = Replay {
            sampler: Box::new(|| run.sampler().map_err(|e| strategy_error(&e))),
            termination: Box::new(|| p.run.termination(budget)),
            seed: p.run.seed,
        };
        let debugger = Debugger::new(&run.problem, watch, console, Some(replay));
        let seed = p.run.seed;
        let mut planner = Planner::new(
            &run.problem,
            sampler,
            debugger,
            seed,
            p.run.termination(budget),
        );
        let t0 = std::time::Instant::now();
        let outcome = planner.run();
        let (watch, _console, ending) = planner.into_observer().into_parts();
        if let Ending::Quit { iteration, .. } = ending {
            // Not finished: a file keeps its `.partial` name, as the file
            // of an interrupted run does (readable, `reproduce` says so).
            drop(watch);
            drop(outputs);
            if let Some(path) = &p.record.record {
                out!(
                    "  the recording up to iteration {iteration}: {} (an interrupted run's file)",
                    partial_path(path).display()
                );
            }
            if p.plan_out.is_some() {
                out!("  no plan file written: the run did not end");
            }
            return Ok(ExitCode::SUCCESS);
        }
        // As `plan` ends: the summary, the recording and picture, the plan file.
        run.finish(&p, outcome, outputs, watch, t0.elapsed().as_secs_f64())
    }
}
