//! PathNet and StateNet in Rust: the ONNX files of `models/` loaded with
//! tract-onnx, checked against the encodings ([`super::encode`]) and
//! optimised once; then run once per tree root.
//!
//! The input/output contract (written by `training/nngtl_train/export.py`):
//! inputs `map` `[1, 8, 200, 200]`, `node_feat` `[1, MAX_NODES, 13]`, `adj`
//! `[1, MAX_NODES, MAX_NODES]`, `node_mask` `[1, MAX_NODES]`, all `f32`;
//! PathNet's output `heatmap` `[1, 200, 200]` (probability that a cell lies
//! on the optimal path), StateNet's `state_prob` `[1, MAX_NODES]`
//! (probability that a node's automaton state is on the optimal run; only the
//! state nodes `0..num_states` are read).

use std::path::{Path, PathBuf};

use std::sync::Arc;
use std::time::Instant;

use sha2::{Digest, Sha256};

use crate::util::hex;
use tract_onnx::prelude::*;

use super::ModelError;

use super::encode::{self, GRID, MAP_CHANNELS, MAX_NODES, NODE_FEATURES};
use crate::problem::Problem;
use crate::workspace::Point;

/// File name of PathNet in a models directory.
pub const PATHNET_FILE: &str = "pathnet.onnx";
/// File name of StateNet in a models directory.
pub const STATENET_FILE: &str = "statenet.onnx";
/// How errors name the embedded models' folder.
pub const EMBEDDED: &str = "<embedded>";
/// The shipped PathNet, `models/pathnet.onnx` as built.
const SHIPPED_PATHNET: &[u8] = include_bytes!("../../models/pathnet.onnx");
/// The shipped StateNet, `models/statenet.onnx` as built.
const SHIPPED_STATENET: &[u8] = include_bytes!("../../models/statenet.onnx");
/// ONNX opsets (default domain) the models may use.
pub const OPSETS: std::ops::RangeInclusive<i64> = 11..=18;

/// One loaded network.
#[derive(Clone)]
pub struct Net {
    plan: Arc<TypedRunnableModel>,
    /// The file it came from.
    pub path: PathBuf,
    /// SHA-256 of the file, hex.
    pub sha256: String,
    output_len: usize,
}

impl std::fmt::Debug for Net {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Net")
            .field("path", &self.path)
            .field("sha256", &self.sha256)
            .finish()
    }
}

fn input_shapes() -> [(&'static str, Vec<usize>); 4] {
    [
        ("map", vec![1, MAP_CHANNELS, GRID, GRID]),
        ("node_feat", vec![1, MAX_NODES, NODE_FEATURES]),
        ("adj", vec![1, MAX_NODES, MAX_NODES]),
        ("node_mask", vec![1, MAX_NODES]),
    ]
}

impl Net {
    /// Loads and checks `path`: the ONNX opset, the `nngtl_model` metadata
    /// (`kind`), the four inputs and the output shape `output`.
    pub fn load(path: &Path, kind: &str, output: &[usize]) -> Result<Net, ModelError> {
        let bytes = std::fs::read(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => ModelError::Missing {
                path: path.to_path_buf(),
            },
            _ => ModelError::Corrupt {
                path: path.to_path_buf(),
                message: format!("cannot read: {e}"),
            },
        })?;
        Net::from_bytes(&bytes, path, kind, output)
    }

    /// Checks and loads a model from its bytes; `path` names it in errors
    /// (for the embedded models, `<embedded>/pathnet.onnx`).
    pub fn from_bytes(
        bytes: &[u8],
        path: &Path,
        kind: &str,
        output: &[usize],
    ) -> Result<Net, ModelError> {
        let sha256 = hex(&Sha256::digest(bytes));
        let corrupt = |e: &dyn std::fmt::Display| ModelError::Corrupt {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let incompatible = |message: String| ModelError::Incompatible {
            path: path.to_path_buf(),
            message,
        };
        let onnx = tract_onnx::onnx();
        let proto = onnx
            .proto_model_for_read(&mut &bytes[..])
            .map_err(|e| corrupt(&e))?;
        let opset = proto
            .opset_import
            .iter()
            .find(|o| o.domain.is_empty() || o.domain == "ai.onnx")
            .map(|o| o.version);
        match opset {
            Some(v) if OPSETS.contains(&v) => {}
            Some(v) => {
                return Err(incompatible(format!(
                    "ONNX opset {v}; nngtl runs opsets {} to {}",
                    OPSETS.start(),
                    OPSETS.end()
                )));
            }
            None => return Err(incompatible("no ONNX opset declared".into())),
        }
        let meta = |key: &str| {
            proto
                .metadata_props
                .iter()
                .find(|m| m.key == key)
                .map(|m| m.value.clone())
        };
        match meta("nngtl_model") {
            Some(k) if k == kind => {}
            Some(k) => return Err(incompatible(format!("it is a {k}, expected a {kind}"))),
            None => {
                return Err(incompatible(format!(
                    "no nngtl_model metadata: not exported by training/ as a {kind}"
                )));
            }
        }
        if let Some(n) = meta("nmax")
            && n.trim() != MAX_NODES.to_string()
        {
            return Err(incompatible(format!(
                "made for {n} padded automaton nodes; this nngtl encodes {MAX_NODES}"
            )));
        }
        let model = onnx
            .model_for_proto_model(&proto)
            .map_err(|e| corrupt(&e))?;
        let typed = model.into_typed().map_err(|e| corrupt(&e))?;
        let expected = input_shapes();
        if typed.inputs.len() != expected.len() {
            return Err(incompatible(format!(
                "{} inputs, expected {} (map, node_feat, adj, node_mask)",
                typed.inputs.len(),
                expected.len()
            )));
        }
        for (i, (name, shape)) in expected.iter().enumerate() {
            let fact = typed.input_fact(i).map_err(|e| corrupt(&e))?;
            let node = &typed.nodes[typed.inputs[i].node].name;
            let concrete = fact.shape.as_concrete().map(<[usize]>::to_vec);
            if concrete.as_deref() != Some(shape.as_slice()) || fact.datum_type != f32::datum_type()
            {
                return Err(incompatible(format!(
                    "input {i} ({node}) is {:?} {:?}, expected {name} f32 {shape:?}",
                    fact.datum_type, fact.shape
                )));
            }
        }
        if typed.outputs.len() != 1 {
            return Err(incompatible(format!(
                "{} outputs, expected 1",
                typed.outputs.len()
            )));
        }
        let out_fact = typed.output_fact(0).map_err(|e| corrupt(&e))?;
        if out_fact.shape.as_concrete() != Some(output) {
            return Err(incompatible(format!(
                "output is {:?}, expected {output:?}",
                out_fact.shape
            )));
        }
        let plan = typed
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(|e| corrupt(&e))?;
        Ok(Net {
            plan,
            path: path.to_path_buf(),
            sha256,
            output_len: output.iter().product(),
        })
    }

    /// Runs the network on encoded inputs; returns its output, flattened.
    pub fn run(
        &self,
        map: &[f32],
        node_feat: &[f32],
        adj: &[f32],
        node_mask: &[f32],
    ) -> Result<Vec<f32>, ModelError> {
        let fail = |e: &dyn std::fmt::Display| ModelError::Inference {
            path: self.path.clone(),
            message: e.to_string(),
        };
        let shapes = input_shapes();
        let mut inputs: TVec<TValue> = tvec!();
        for ((_, shape), data) in shapes.iter().zip([map, node_feat, adj, node_mask]) {
            let t = Tensor::from_shape(shape, data).map_err(|e| fail(&e))?;
            inputs.push(t.into_tvalue());
        }
        let out = self.plan.run(inputs).map_err(|e| fail(&e))?;
        let view = out[0].to_plain_array_view::<f32>().map_err(|e| fail(&e))?;
        let values: Vec<f32> = view.iter().copied().collect();
        if values.len() != self.output_len {
            return Err(fail(&format!(
                "{} output values, expected {}",
                values.len(),
                self.output_len
            )));
        }
        Ok(values)
    }
}

/// Both networks of a models directory.
#[derive(Clone, Debug)]
pub struct Models {
    /// PathNet.
    pub pathnet: Net,
    /// StateNet.
    pub statenet: Net,
    /// The directory they were loaded from; `None` for the embedded ones.
    pub dir: Option<PathBuf>,
}

/// What the networks said for one tree root.
#[derive(Clone, Debug, PartialEq)]
pub struct Predictions {
    /// PathNet's heatmap, `GRID x GRID` row-major, row 0 at the top.
    pub heatmap: Vec<f32>,
    /// StateNet's probability of each automaton state, by state id.
    pub state_prob: Vec<f32>,
    /// Seconds spent encoding and running both networks.
    pub seconds: f64,
}

impl Models {
    /// Loads and checks both networks of `dir` (see [`Net::load`]).
    pub fn load(dir: &Path) -> Result<Models, ModelError> {
        let pathnet = Net::load(&dir.join(PATHNET_FILE), "pathnet", &[1, GRID, GRID])?;
        let statenet = Net::load(&dir.join(STATENET_FILE), "statenet", &[1, MAX_NODES])?;
        Ok(Models {
            pathnet,
            statenet,
            dir: Some(dir.to_path_buf()),
        })
    }

    /// The models shipped in `models/`, embedded in the binary at build
    /// time (the same bytes, so the same SHA-256).
    pub fn shipped() -> Result<Models, ModelError> {
        let at = |file: &str| Path::new(EMBEDDED).join(file);
        let pathnet = Net::from_bytes(
            SHIPPED_PATHNET,
            &at(PATHNET_FILE),
            "pathnet",
            &[1, GRID, GRID],
        )?;
        let statenet = Net::from_bytes(
            SHIPPED_STATENET,
            &at(STATENET_FILE),
            "statenet",
            &[1, MAX_NODES],
        )?;
        Ok(Models {
            pathnet,
            statenet,
            dir: None,
        })
    }

    /// The files' hashes, `(file name, sha256)`, PathNet first.
    pub fn hashes(&self) -> Vec<(String, String)> {
        vec![
            (PATHNET_FILE.to_string(), self.pathnet.sha256.clone()),
            (STATENET_FILE.to_string(), self.statenet.sha256.clone()),
        ]
    }

    /// Checks the files' hashes against `expected` (`(file name, sha256)`, as
    /// a recording embeds them).
    pub fn check_hashes(&self, expected: &[(String, String)]) -> Result<(), ModelError> {
        for (file, hash) in expected {
            let net = match file.as_str() {
                PATHNET_FILE => &self.pathnet,
                STATENET_FILE => &self.statenet,
                _ => continue,
            };
            if &net.sha256 != hash {
                return Err(ModelError::HashMismatch {
                    path: net.path.clone(),
                    expected: hash.clone(),
                    found: net.sha256.clone(),
                });
            }
        }
        Ok(())
    }

    /// Runs both networks for a tree rooted at `root` of `problem`.
    pub fn predict(&self, problem: &Problem, root: &Point) -> Result<Predictions, ModelError> {
        let t0 = Instant::now();
        let map: Vec<f32> = encode::encode_map(problem, root)?
            .into_iter()
            .map(f32::from)
            .collect();
        let g = encode::encode_automaton(problem)?;
        let adj: Vec<f32> = g.adj.iter().map(|&v| f32::from(v)).collect();
        let mask: Vec<f32> = g.node_mask.iter().map(|&v| f32::from(v)).collect();
        let heatmap = self.pathnet.run(&map, &g.node_feat, &adj, &mask)?;
        let probs = self.statenet.run(&map, &g.node_feat, &adj, &mask)?;
        Ok(Predictions {
            heatmap,
            state_prob: probs[..g.num_states].to_vec(),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}
