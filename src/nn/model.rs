//! PathNet and StateNet in Rust: the ONNX files of `models/` loaded with
//! tract-onnx and checked against the encodings ([`super::encode`]); each
//! node bucket is optimised when it is first needed (a process optimises
//! only its automaton's bucket, beside the sampler's other set-up: see
//! [`Models::prepare`]); then run once per tree root.
//!
//! The input/output contract (written by `training/nngtl_train/export.py`):
//! inputs `map` `[1, 8, 200, 200]`, `node_feat` `[1, MAX_NODES, 13]`, `adj`
//! `[1, MAX_NODES, MAX_NODES]`, `node_mask` `[1, MAX_NODES]`, all `f32`;
//! PathNet's output `heatmap` `[1, 200, 200]` (probability that a cell lies
//! on the optimal path), StateNet's `state_prob` `[1, MAX_NODES]`
//! (probability that a node's automaton state is on the optimal run; only the
//! state nodes `0..num_states` are read).
//!
//! # Node buckets
//!
//! The real automaton nodes are a prefix of the padded `MAX_NODES` (states,
//! guard cubes, the pooling node) and both networks ignore the padding (the
//! training code checks it), so each network is also optimised for fewer
//! nodes, [`NODE_BUCKETS`]: a graph of `n` real nodes runs in the smallest
//! bucket that holds it, its inputs cut to that size. The graph attention
//! costs O(nodes^2), and the benchmark's graphs have 24 nodes on average.
//! `tests/nn.rs` checks that every bucket gives the full size's outputs.

use std::path::{Path, PathBuf};

use std::sync::{Arc, Mutex, OnceLock};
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

/// The padded node counts a network is optimised for, smallest first (the
/// last one is [`MAX_NODES`]).
pub const NODE_BUCKETS: [usize; 3] = [32, 64, MAX_NODES];

/// A node bucket's plan, optimised on first use (`None` inside: the graph
/// cannot be typed for that many nodes).
type Bucket = OnceLock<Option<Arc<TypedRunnableModel>>>;

/// One loaded network.
///
/// Loading parses and checks the file (opset, metadata, the inputs' and the
/// output's shapes) but optimises nothing: each node bucket is typed and
/// optimised for tract on first use ([`Net::prepare`], or the first
/// [`Net::run`] that needs it), so a process optimises only the bucket its
/// automaton needs. Clones share the prepared buckets.
#[derive(Clone)]
pub struct Net {
    /// The parsed file, kept to type a bucket when it is first needed.
    proto: Arc<tract_onnx::pb::ModelProto>,
    /// Per node bucket, smallest first (the last one has [`MAX_NODES`]
    /// nodes): its plan once prepared; `None` inside when the graph cannot
    /// be typed for that many nodes (a shape fixed inside the model), so it
    /// runs in the next bucket.
    plans: Arc<[(usize, Bucket)]>,
    /// The full-size model as typed by the checks, taken by the first
    /// preparation of the full bucket.
    full: Arc<Mutex<Option<TypedModel>>>,
    /// Why the full bucket could not be optimised, once it was tried.
    full_error: Arc<OnceLock<String>>,
    /// Whether the output has one value per node (StateNet).
    per_node: bool,
    /// The file it came from.
    pub path: PathBuf,
    /// SHA-256 of the file, hex.
    pub sha256: String,
    /// Seconds the load took (parse, checks), optimisation excluded.
    pub load_seconds: f64,
    output: Vec<usize>,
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
    input_shapes_for(MAX_NODES)
}

/// The four inputs' shapes with `n` padded nodes.
fn input_shapes_for(n: usize) -> [(&'static str, Vec<usize>); 4] {
    [
        ("map", vec![1, MAP_CHANNELS, GRID, GRID]),
        ("node_feat", vec![1, n, NODE_FEATURES]),
        ("adj", vec![1, n, n]),
        ("node_mask", vec![1, n]),
    ]
}

/// The smallest bucket of [`NODE_BUCKETS`] holding the real nodes of
/// `node_mask` (a `MAX_NODES` mask whose real nodes are a prefix).
pub fn bucket_for(node_mask: &[f32]) -> usize {
    let real = node_mask
        .iter()
        .rposition(|&v| v != 0.0)
        .map_or(0, |i| i + 1);
    NODE_BUCKETS
        .iter()
        .copied()
        .find(|&b| b >= real)
        .unwrap_or(MAX_NODES)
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
        let t0 = Instant::now();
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
        let per_node = output == [1, MAX_NODES];
        let net = |full: Option<TypedModel>, proto| Net {
            proto: Arc::new(proto),
            plans: NODE_BUCKETS.iter().map(|&b| (b, OnceLock::new())).collect(),
            full: Arc::new(Mutex::new(full)),
            full_error: Arc::new(OnceLock::new()),
            per_node,
            path: path.to_path_buf(),
            sha256: sha256.clone(),
            load_seconds: t0.elapsed().as_secs_f64(),
            output: output.to_vec(),
            output_len: output.iter().product(),
        };
        // The shapes the file declares, when it declares them all: checked
        // without typing the graph (typing waits for the first bucket).
        if let Some((inputs, outputs)) = declared_shapes(&proto) {
            check_declared(&inputs, &outputs, output).map_err(incompatible)?;
            return Ok(net(None, proto));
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
        Ok(net(Some(typed), proto))
    }

    /// The plan of bucket `k` of [`NODE_BUCKETS`], typed and optimised now
    /// if it was not yet (`None`: the graph cannot run at that size).
    fn plan(&self, k: usize) -> Option<&Arc<TypedRunnableModel>> {
        let (nodes, cell) = &self.plans[k];
        cell.get_or_init(|| {
            if *nodes == MAX_NODES {
                // The model as the checks typed it (or typed again, should
                // a clone have taken it).
                let typed = self.full.lock().unwrap_or_else(|e| e.into_inner()).take();
                let typed = match typed {
                    Some(t) => Ok(t),
                    None => tract_onnx::onnx()
                        .model_for_proto_model(&self.proto)
                        .and_then(|m| m.into_typed()),
                };
                match typed
                    .and_then(|m| m.into_optimized())
                    .and_then(|m| m.into_runnable())
                {
                    Ok(p) => Some(p),
                    Err(e) => {
                        let _ = self.full_error.set(e.to_string());
                        None
                    }
                }
            } else {
                // The smaller buckets: the same graph typed for fewer nodes.
                let out = if self.per_node {
                    vec![1, *nodes]
                } else {
                    self.output.clone()
                };
                bucket_plan(&tract_onnx::onnx(), &self.proto, *nodes, &out)
            }
        })
        .as_ref()
    }

    /// Types and optimises the bucket a graph of `nodes` real nodes runs in
    /// (see [`bucket_for`]), so that the first [`Net::run`] does not; a
    /// no-op when it is ready. Fails when the network cannot run at all
    /// (tract cannot type or optimise it), or `nodes` is over [`MAX_NODES`].
    pub fn prepare(&self, nodes: usize) -> Result<usize, ModelError> {
        for k in 0..self.plans.len() {
            if self.plans[k].0 >= nodes && self.plan(k).is_some() {
                return Ok(self.plans[k].0);
            }
        }
        Err(ModelError::Corrupt {
            path: self.path.clone(),
            message: self
                .full_error
                .get()
                .cloned()
                .unwrap_or_else(|| format!("cannot run a graph of {nodes} nodes")),
        })
    }

    /// The node buckets optimised so far, smallest first (none after
    /// loading; see [`Net::prepare`]).
    pub fn prepared(&self) -> Vec<usize> {
        self.plans
            .iter()
            .filter(|(_, c)| c.get().is_some_and(Option::is_some))
            .map(|(n, _)| *n)
            .collect()
    }

    /// The node buckets this network runs in, smallest first. Prepares
    /// every bucket (see [`Net::prepare`]): for checks, not for planning.
    pub fn buckets(&self) -> Vec<usize> {
        (0..self.plans.len())
            .filter(|&k| self.plan(k).is_some())
            .map(|k| self.plans[k].0)
            .collect()
    }

    /// Runs the network on encoded inputs (at `MAX_NODES` nodes), in the
    /// smallest bucket that holds the real nodes; returns its output,
    /// flattened, at the full size (a per-node output padded with 0).
    pub fn run(
        &self,
        map: &[f32],
        node_feat: &[f32],
        adj: &[f32],
        node_mask: &[f32],
    ) -> Result<Vec<f32>, ModelError> {
        self.run_in(bucket_for(node_mask), map, node_feat, adj, node_mask)
    }

    /// [`Net::run`] in the bucket of `nodes` nodes (at least the real ones;
    /// the next bucket this network has if it has none of that size).
    pub fn run_in(
        &self,
        nodes: usize,
        map: &[f32],
        node_feat: &[f32],
        adj: &[f32],
        node_mask: &[f32],
    ) -> Result<Vec<f32>, ModelError> {
        let fail = |e: &dyn std::fmt::Display| ModelError::Inference {
            path: self.path.clone(),
            message: e.to_string(),
        };
        let full = input_shapes();
        for ((name, shape), data) in full.iter().zip([map, node_feat, adj, node_mask]) {
            if data.len() != shape.iter().product::<usize>() {
                return Err(fail(&format!(
                    "{name} has {} values, expected {shape:?}",
                    data.len()
                )));
            }
        }
        let Some((n, plan)) = (0..self.plans.len())
            .filter(|&k| self.plans[k].0 >= nodes)
            .find_map(|k| self.plan(k).map(|p| (self.plans[k].0, p)))
        else {
            return Err(fail(&match self.full_error.get() {
                Some(e) => format!("cannot be optimised: {e}"),
                None => format!("no bucket of {nodes} nodes"),
            }));
        };
        let f = NODE_FEATURES;
        let feat: Vec<f32> = node_feat[..n * f].to_vec();
        let mut a = Vec::with_capacity(n * n);
        for row in adj.chunks_exact(MAX_NODES).take(n) {
            a.extend_from_slice(&row[..n]);
        }
        let mask = &node_mask[..n];
        let shapes = input_shapes_for(n);
        let mut inputs: TVec<TValue> = tvec!();
        for ((_, shape), data) in shapes.iter().zip([map, &feat[..], &a[..], mask]) {
            let t = Tensor::from_shape(shape, data).map_err(|e| fail(&e))?;
            inputs.push(t.into_tvalue());
        }
        let out = plan.run(inputs).map_err(|e| fail(&e))?;
        let view = out[0].to_plain_array_view::<f32>().map_err(|e| fail(&e))?;
        let mut values: Vec<f32> = view.iter().copied().collect();
        if self.per_node && values.len() == n {
            values.resize(MAX_NODES, 0.0);
        }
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

/// A declared value: its name, ONNX element type and concrete dimensions.
type Declared = (String, i32, Vec<i64>);

/// The graph's inputs (initialisers left out) and outputs as the file
/// declares them, or `None` when a type or a dimension is not declared as
/// a number.
fn declared_shapes(proto: &tract_onnx::pb::ModelProto) -> Option<(Vec<Declared>, Vec<Declared>)> {
    use tract_onnx::pb::tensor_shape_proto::dimension::Value as Dim;
    use tract_onnx::pb::type_proto::Value as Type;
    let graph = proto.graph.as_ref()?;
    let inits: std::collections::HashSet<&str> =
        graph.initializer.iter().map(|t| t.name.as_str()).collect();
    let one = |v: &tract_onnx::pb::ValueInfoProto| -> Option<Declared> {
        let Type::TensorType(t) = v.r#type.as_ref()?.value.as_ref()?;
        let dims = t
            .shape
            .as_ref()?
            .dim
            .iter()
            .map(|d| match d.value.as_ref()? {
                Dim::DimValue(n) => Some(*n),
                Dim::DimParam(_) => None,
            })
            .collect::<Option<Vec<i64>>>()?;
        Some((v.name.clone(), t.elem_type, dims))
    };
    let inputs = graph
        .input
        .iter()
        .filter(|v| !inits.contains(v.name.as_str()))
        .map(one)
        .collect::<Option<Vec<_>>>()?;
    let outputs = graph.output.iter().map(one).collect::<Option<Vec<_>>>()?;
    Some((inputs, outputs))
}

/// The declared inputs and output against the contract (see the module docs).
fn check_declared(
    inputs: &[Declared],
    outputs: &[Declared],
    output: &[usize],
) -> Result<(), String> {
    /// ONNX's element type of `f32`.
    const FLOAT: i32 = 1;
    let expected = input_shapes();
    if inputs.len() != expected.len() {
        return Err(format!(
            "{} inputs, expected {} (map, node_feat, adj, node_mask)",
            inputs.len(),
            expected.len()
        ));
    }
    let as_i64 = |s: &[usize]| s.iter().map(|&d| d as i64).collect::<Vec<_>>();
    for (i, ((node, ty, dims), (name, shape))) in inputs.iter().zip(&expected).enumerate() {
        if *ty != FLOAT || *dims != as_i64(shape) {
            return Err(format!(
                "input {i} ({node}) is of ONNX type {ty} {dims:?}, expected {name} f32 {shape:?}"
            ));
        }
    }
    if outputs.len() != 1 {
        return Err(format!("{} outputs, expected 1", outputs.len()));
    }
    if outputs[0].2 != as_i64(output) {
        return Err(format!("output is {:?}, expected {output:?}", outputs[0].2));
    }
    Ok(())
}

/// `proto` typed and optimised for `nodes` padded nodes, if its output is
/// then `output`; `None` if it cannot be.
fn bucket_plan(
    onnx: &tract_onnx::Onnx,
    proto: &tract_onnx::pb::ModelProto,
    nodes: usize,
    output: &[usize],
) -> Option<Arc<TypedRunnableModel>> {
    let mut model = onnx.model_for_proto_model(proto).ok()?;
    for (i, (_, shape)) in input_shapes_for(nodes).iter().enumerate() {
        model = model
            .with_input_fact(i, f32::fact(shape.as_slice()).into())
            .ok()?;
    }
    let typed = model.into_typed().ok()?;
    if typed.output_fact(0).ok()?.shape.as_concrete() != Some(output) {
        return None;
    }
    typed.into_optimized().and_then(|m| m.into_runnable()).ok()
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

impl Predictions {
    /// The SHA-256 of the outputs' bits (the heatmap, then the state
    /// probabilities, little-endian): equal on two machines exactly when
    /// their networks computed the same outputs.
    pub fn sha256(&self) -> String {
        let mut h = Sha256::new();
        for v in self.heatmap.iter().chain(&self.state_prob) {
            h.update(v.to_le_bytes());
        }
        hex(&h.finalize())
    }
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

    /// Optimises both networks for a graph of `nodes` real nodes, side by
    /// side (see [`Net::prepare`]); returns the bucket's size.
    pub fn prepare(&self, nodes: usize) -> Result<usize, ModelError> {
        let (a, b) = rayon::join(
            || self.pathnet.prepare(nodes),
            || self.statenet.prepare(nodes),
        );
        b?;
        a
    }

    /// Seconds both files took to load and check (optimisation excluded).
    pub fn load_seconds(&self) -> f64 {
        self.pathnet.load_seconds + self.statenet.load_seconds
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
        let raster = encode::raster(&problem.workspace);
        let graph = encode::encode_automaton(problem)?;
        self.predict_from(problem, &raster, &graph, root)
    }

    /// [`Models::predict`] from the problem's raster at [`GRID`] cells and
    /// its automaton's encoding, made once per problem (the NN sampler
    /// keeps them for every tree root of a run).
    pub fn predict_from(
        &self,
        problem: &Problem,
        raster: &crate::workspace::raster::Raster,
        g: &encode::GraphEncoding,
        root: &Point,
    ) -> Result<Predictions, ModelError> {
        let t0 = Instant::now();
        let map: Vec<f32> = encode::encode_map_from(problem, raster, root)?
            .into_iter()
            .map(f32::from)
            .collect();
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
