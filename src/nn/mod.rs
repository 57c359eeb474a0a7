//! The neural networks of NNgTL: their inputs ([`encode`]), the training data
//! set ([`dataset`]) and `.npy`/`.npz` files ([`npy`]).
//!
//! May import: `buchi`, `workspace`, `planner` (the problem); `dataset` also
//! `generate`, `task` and `optimum` (it draws instances and their optima).
//! `sampling` imports `nn` (the NN-guided sampler), never the other way round.
//!
//! May import: `util`, `buchi`, `workspace`, `problem`, `plan`, `optimum`, `generate` (the README's code map; `tests/structure.rs` checks it).

pub mod dataset;
pub mod encode;
pub mod model;
pub mod npy;
pub mod show;

pub use encode::{EncodeError, GraphEncoding, encode_automaton, encode_map, path_mask};
pub use model::{ModelError, Models, Predictions};
