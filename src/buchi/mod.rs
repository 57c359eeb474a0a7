//! Büchi automata: LTL translation, pruning for exclusive labels, distances,
//! and HOA / DOT / JSON input and output.
//!
//! May import: `ltl` (the README's code map; `tests/structure.rs` checks it).

mod automaton;
mod bdd;
mod graph;
pub mod hoa;
mod logic;
mod output;
mod planning;
mod reduce;
mod translate;

pub use automaton::{Buchi, Cube, Edge, Guard, GuardDisplay, StateId};
pub use hoa::HoaError;
pub use planning::{Letter, PlanningAutomaton, UNREACHABLE};
pub use translate::{MAX_PROPS, Stage, TranslateError, TranslateOptions, translate};
