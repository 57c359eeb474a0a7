//! The neural networks of NNgTL: their inputs ([`encode`]), where they come
//! from ([`source`]), the training data set ([`dataset`]), `.npy`/`.npz`
//! files ([`npy`]) and, with the `nn` feature, the models themselves
//! ([`model`]: tract-onnx). `sampling` imports `nn` (the NN-guided
//! sampler), never the other way round.
//!
//! May import: `util`, `buchi`, `workspace`, `problem`, `plan`, `optimum`, `generate` (the README's code map; `tests/structure.rs` checks it).

pub mod dataset;
pub mod encode;
mod error;
#[cfg(feature = "nn")]
pub mod kernels;
#[cfg(feature = "nn")]
pub mod model;
pub mod npy;
pub mod show;
pub mod source;

pub use encode::{EncodeError, GraphEncoding, encode_automaton, encode_map, path_mask};
pub use error::ModelError;
#[cfg(feature = "nn")]
pub use model::{Models, Predictions};
pub use source::{MODELS_ENV, ModelSource};

/// The file beside the models listing the instances they were trained on.
pub const TRAINING_SEEDS_FILE: &str = "training-seeds.txt";

/// Without the `nn` feature there are no networks: this type has no values,
/// so an `Option<&Models>` is always `None`.
#[cfg(not(feature = "nn"))]
#[derive(Clone, Debug)]
pub enum Models {}

#[cfg(not(feature = "nn"))]
impl Models {
    /// The files' hashes (no models: never called).
    pub fn hashes(&self) -> Vec<(String, String)> {
        match *self {}
    }

    /// Checks the files' hashes (no models: never called).
    pub fn check_hashes(&self, _expected: &[(String, String)]) -> Result<(), ModelError> {
        match *self {}
    }
}
