//! Why a model cannot be used (with or without the `nn` feature).

use std::path::PathBuf;

use thiserror::Error;

use super::EncodeError;

/// Why a model cannot be used.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The file is not there.
    #[error("{}: model file not found", path.display())]
    Missing {
        /// The model file.
        path: PathBuf,
    },
    /// The file is not a readable ONNX model.
    #[error("{}: not a usable ONNX model: {message}", path.display())]
    Corrupt {
        /// The model file.
        path: PathBuf,
        /// What tract said.
        message: String,
    },
    /// A model, but not one this version of nngtl can feed.
    #[error("{}: incompatible model: {message}", path.display())]
    Incompatible {
        /// The model file.
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// The model's hash differs from the one a recording was made with.
    #[error("{}: SHA-256 {found} differs from the recording's {expected}", path.display())]
    HashMismatch {
        /// The model file.
        path: PathBuf,
        /// The recording's hash.
        expected: String,
        /// This file's hash.
        found: String,
    },
    /// The problem does not fit the networks.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// This nngtl was built without the networks.
    #[error(
        "this nngtl was built without the `nn` feature: the networks cannot run (build with the default features)"
    )]
    FeatureOff,
    /// Running the model failed.
    #[error("{}: inference failed: {message}", path.display())]
    Inference {
        /// The model file.
        path: PathBuf,
        /// What tract said.
        message: String,
    },
}
