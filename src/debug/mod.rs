//! A live debugging session on the planner (`nngtl debug`): the run stops
//! at breakpoints (an iteration, a sample in a region, an accepting node, a
//! goal, a better plan, a rewiring, an iteration that added nothing, a
//! tree's start, a change of the best goal cost), steps, goes on, says why
//! a draw was made as the recording's "this iteration" panel says it, and
//! goes back by replaying the run from its seed. A live viewer follows: at
//! every pause the recording is sent up to there ([`Observer::paused`](crate::planner::Observer::paused)).
//!
//! - [`command`]: the commands, parsed;
//! - [`console`]: where the commands come from and the answers go (a
//!   terminal; in tests, a [`Script`]);
//! - [`Debugger`]: the observer that does it, wrapping the run's own
//!   observers. The planner is not changed: a session gets the plan, the
//!   trees and the recording of a run without one, whatever its
//!   breakpoints (`tests/debug.rs` checks it).
//!
//! May import: `util`, `buchi`, `workspace`, `problem`, `tree`, `plan`,
//! `sampling`, `planner`, `recording` (the narration); needs the `rerun`
//! feature, as `recording` does.

pub mod command;
pub mod console;
mod session;

pub use command::{Breakpoint, Command, CommandError, TreeKind, parse};
pub use console::{Console, Input, Poll, Script};
pub use session::{Debugger, Ending, GOTO_CURSOR, PROMPT, Replay};
