//! LTL without next: the formula type, parsing (paper/ltl2ba and Spot syntax),
//! printing, negation normal form, simplifying rewrites, a direct lasso
//! evaluator and a random formula generator.
//!
//! ```
//! use nngtl::ltl::{self, Formula};
//! let f = ltl::parse("[]<> l1 && (!l1 U l2) && <> l3").unwrap();
//! assert_eq!(f.to_string(), "GFl1 & !l1 U l2 & Fl3");
//! assert_eq!(f.props(), ["l1", "l2", "l3"]);
//! assert!(f.nnf().is_nnf());
//! assert_eq!(ltl::parse("true U a").unwrap().simplify(), ltl::parse("F a").unwrap());
//! let err = ltl::parse("a U X b").unwrap_err();
//! assert_eq!(err.position, 4);
//! ```
//!
//! May import: nothing of the crate (the README's code map; `tests/structure.rs` checks it).

mod formula;
pub mod lasso;
mod nnf;
mod parse;
mod print;
pub mod random;
mod simplify;

pub use formula::{CHAIN_RUN, Formula};
pub use parse::{MAX_DEPTH, ParseError, ParseErrorKind, parse};
