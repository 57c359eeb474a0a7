//! Where the networks come from: a models directory, or the models shipped
//! in `models/` and embedded in the binary, so that an installed `nngtl`
//! finds them from any folder.
//!
//! The rule, in order: `--models DIR`; else the environment variable
//! [`MODELS_ENV`] (`NNGTL_MODELS=DIR`); else the embedded models.

use std::path::{Path, PathBuf};

use super::{ModelError, Models};

/// The environment variable naming a models directory.
pub const MODELS_ENV: &str = "NNGTL_MODELS";

/// The shipped `models/training-seeds.txt` (the instances the shipped models
/// were trained on, which `bench` refuses), embedded with the models.
pub const SHIPPED_TRAINING_SEEDS: &str = include_str!("../../models/training-seeds.txt");

/// Where to load the networks from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelSource {
    /// A directory holding `pathnet.onnx` and `statenet.onnx`.
    Dir(PathBuf),
    /// The shipped models, embedded in the binary.
    Shipped,
}

impl ModelSource {
    /// The source by the documented rule: `flag` (`--models DIR`) when
    /// given, else `NNGTL_MODELS` when set and not empty, else the
    /// embedded models.
    pub fn resolve(flag: Option<&Path>) -> ModelSource {
        match flag {
            Some(dir) => ModelSource::Dir(dir.to_path_buf()),
            None => match std::env::var_os(MODELS_ENV) {
                Some(v) if !v.is_empty() => ModelSource::Dir(PathBuf::from(v)),
                _ => ModelSource::Shipped,
            },
        }
    }

    /// Loads both networks.
    pub fn load(&self) -> Result<Models, ModelError> {
        #[cfg(feature = "nn")]
        match self {
            ModelSource::Dir(dir) => Models::load(dir),
            ModelSource::Shipped => Models::shipped(),
        }
        #[cfg(not(feature = "nn"))]
        Err(ModelError::FeatureOff)
    }

    /// The text of the training-seeds file that goes with the models:
    /// `Ok(None)` when a directory has none.
    pub fn training_seeds(&self) -> std::io::Result<Option<(PathBuf, String)>> {
        match self {
            ModelSource::Dir(dir) => {
                let path = dir.join(super::TRAINING_SEEDS_FILE);
                match std::fs::read_to_string(&path) {
                    Ok(t) => Ok(Some((path, t))),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
                    Err(e) => Err(e),
                }
            }
            ModelSource::Shipped => Ok(Some((
                Path::new("<embedded>").join(super::TRAINING_SEEDS_FILE),
                SHIPPED_TRAINING_SEEDS.to_string(),
            ))),
        }
    }
}

impl std::fmt::Display for ModelSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelSource::Dir(d) => write!(f, "{}", d.display()),
            ModelSource::Shipped => {
                f.write_str("the models embedded in this binary (models/ as built)")
            }
        }
    }
}
