//! `nngtl dataset`: training data for PathNet and StateNet.
//!
//! Instance `k` of a data set with seed `S` is drawn from its own generator,
//! seeded by [`instance_seed`]`(S, k, attempt)`: a scenario from the published
//! generator ([`crate::generate`]: its workspace distribution, the formula
//! pool and its filters), its optimum ([`crate::optimum`]) as the expert, and
//! the reference's last filter, a prefix of length at least
//! [`DatasetOptions::min_prefix`]. An instance the filters reject is drawn
//! again with the next `attempt`. So the data set does not depend on the
//! number of threads, on sharding, or on restarts.
//!
//! Instances are grouped into shard files of [`DatasetOptions::per_shard`]
//! instances, `shard-00000.npz`, ..., each written as `.partial` and renamed
//! when complete; a finished shard is kept when the command runs again with
//! the same parameters, an interrupted one is redone. `manifest.json` lists
//! the shards with their SHA-256 once all are there.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::util::hex;
use thiserror::Error;

use super::encode::{
    self, GRID, MAP_CHANNELS, MAX_NODES, MAX_PROPS, MAX_STATES, MAX_TRANSITIONS, NODE_FEATURES,
};
use super::npy::{self, Array};
use crate::optimum::{OptimumOptions, optimum};
use crate::util::write_atomic;
use crate::workspace::Point;

/// Most expert waypoints stored per instance (the `expert` array's padding).
pub const MAX_EXPERT_POINTS: usize = 64;

/// Why the data set could not be written.
#[derive(Debug, Error)]
pub enum DatasetError {
    /// A parameter is out of range.
    #[error("{0}")]
    Parameter(String),
    /// The output directory cannot be used.
    #[error("{path}: {message}")]
    Directory {
        /// The directory.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The generator found no usable instance.
    #[error("instance {index}: no usable instance in {attempts} attempts ({last})")]
    Exhausted {
        /// The instance.
        index: usize,
        /// Attempts made.
        attempts: usize,
        /// The last reason.
        last: String,
    },
}

/// What to write.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetOptions {
    /// Instances in the whole data set.
    pub count: usize,
    /// The data set's seed.
    pub seed: u64,
    /// Instances per shard file.
    pub per_shard: usize,
    /// Shortest expert prefix kept (the reference's filter).
    pub min_prefix: f64,
    /// Largest roadmap resolution of the optimum.
    pub max_resolution: usize,
    /// Draw floor plans ([`crate::generate::floor_plan_task`], imported as
    /// `import-map` does) instead of the published generator's unit squares.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub floorplans: bool,
    /// Floor plans only: an instance whose traced map has more vertices is
    /// drawn again (the optimum's time grows with them; a rule on the map,
    /// so the data set does not depend on the machine).
    #[serde(
        default = "default_max_vertices",
        skip_serializing_if = "is_default_max_vertices"
    )]
    pub max_vertices: usize,
}

// A published data set's manifest reads as it did before floor plans.
fn default_max_vertices() -> usize {
    DEFAULT_MAX_VERTICES
}

fn is_default_max_vertices(v: &usize) -> bool {
    *v == DEFAULT_MAX_VERTICES
}

/// [`DatasetOptions::max_vertices`]' default.
pub const DEFAULT_MAX_VERTICES: usize = 1500;

impl Default for DatasetOptions {
    fn default() -> Self {
        DatasetOptions {
            count: 0,
            seed: 0,
            per_shard: 100,
            min_prefix: 0.5,
            max_resolution: 32,
            floorplans: false,
            max_vertices: DEFAULT_MAX_VERTICES,
        }
    }
}

pub use crate::generate::instance_seed;
pub use crate::util::Slice;

/// One training instance, encoded.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The seed it was generated from.
    pub seed: u64,
    /// The scenario, as TOML.
    pub scenario: String,
    /// `MAP_CHANNELS x GRID x GRID`.
    pub map: Vec<i8>,
    /// The automaton graph.
    pub graph: encode::GraphEncoding,
    /// `GRID x GRID` path label.
    pub path: Vec<u8>,
    /// `MAX_STATES`: 1 for states the expert run visits.
    pub states: Vec<u8>,
    /// The expert prefix.
    pub expert: Vec<Point>,
    /// Its length.
    pub cost: f64,
    /// The networks' square frame of the workspace
    /// ([`encode::frame`]: `[min x, min y, max x, max y]`), where the map's
    /// cells and the expert's points lie.
    pub frame: [f64; 4],
}

/// Draws and encodes instance `k` (see the module docs); `Err` with the reasons
/// of each rejected attempt when none of `max_attempts` passes.
pub fn make_instance(
    opts: &DatasetOptions,
    k: usize,
    max_attempts: usize,
) -> Result<(Instance, Vec<String>), DatasetError> {
    let mut rejected = Vec::new();
    for attempt in 0..max_attempts {
        let s = instance_seed(opts.seed, k, attempt);
        let made = if opts.floorplans {
            floor_plan_instance(opts, k, attempt)
        } else {
            try_instance(opts, s)
        };
        match made {
            Ok(inst) => return Ok((inst, rejected)),
            Err(why) => rejected.push(why),
        }
    }
    Err(DatasetError::Exhausted {
        index: k,
        attempts: max_attempts,
        last: rejected.pop().unwrap_or_default(),
    })
}

/// The reasons an attempt is rejected, as short keys for the manifest.
fn try_instance(opts: &DatasetOptions, seed: u64) -> Result<Instance, String> {
    let scenarios = crate::generate::generate(crate::generate::SHIPPED_CORPUS, 1, seed)
        .map_err(|e| format!("generator: {e}"))?;
    let Some((_, sc)) = scenarios.into_iter().next() else {
        return Err("generator: no scenario".into());
    };
    labelled(opts, sc, seed)
}

/// Floor plan `k`, attempt `attempt`: [`crate::generate::floor_plan_task`]
/// of the shipped corpus, its map imported in memory as `import-map` does
/// (default tolerance, unknown cells as obstacles), then the filters of
/// [`labelled`].
fn floor_plan_instance(
    opts: &DatasetOptions,
    k: usize,
    attempt: usize,
) -> Result<Instance, String> {
    use crate::problem::import::{ImportOptions, import_from};
    let task =
        crate::generate::floor_plan_task(crate::generate::SHIPPED_CORPUS, opts.seed, k, attempt)
            .ok_or_else(|| "floor plan: no task fits".to_string())?;
    let map = task
        .plan
        .to_map(&task.name)
        .map_err(|e| format!("floor plan: {e}"))?;
    let regions = format!("{}.regions.toml", task.name);
    let imported = import_from(
        map,
        Path::new(&format!("{}.yaml", task.name)),
        &task.regions,
        Path::new(&regions),
        &ImportOptions::default(),
    )
    .map_err(|e| format!("import: {e}"))?;
    let vertices = imported
        .traced
        .polygons
        .iter()
        .map(|p| p.vertices.len())
        .sum::<usize>();
    if vertices > opts.max_vertices {
        return Err(format!("over max_vertices: {vertices} traced vertices"));
    }
    labelled(
        opts,
        imported.scenario,
        instance_seed(opts.seed, k, attempt),
    )
}

/// The scenario `sc` (drawn from `seed`) as a training instance, its expert
/// the optimum, if it passes the filters.
fn labelled(
    opts: &DatasetOptions,
    sc: crate::problem::Scenario,
    seed: u64,
) -> Result<Instance, String> {
    let problem = crate::problem::problem_of(&sc, None).map_err(|e| format!("problem: {e}"))?;
    encode::check_fits(&problem).map_err(|_| "too large for the networks".to_string())?;
    let opt = optimum(
        &problem,
        &OptimumOptions {
            max_resolution: opts.max_resolution,
            ..OptimumOptions::default()
        },
    )
    .map_err(|e| format!("optimum: {e}"))?;
    let prefix = &opt.prefix;
    if prefix.cost < opts.min_prefix {
        return Err("prefix shorter than the minimum".into());
    }
    if prefix.points.len() > MAX_EXPERT_POINTS {
        return Err("expert path has too many waypoints".into());
    }
    let map = encode::encode_map(&problem, &problem.workspace.start)
        .map_err(|e| format!("encoding: {e}"))?;
    let graph = encode::encode_automaton(&problem).map_err(|e| format!("encoding: {e}"))?;
    let path = encode::path_mask(&problem, &prefix.points);
    let mut states = vec![0u8; MAX_STATES];
    for &q in &prefix.visited {
        states[q] = 1;
    }
    Ok(Instance {
        seed,
        scenario: sc.to_toml(),
        map,
        graph,
        path,
        states,
        expert: prefix.points.clone(),
        cost: prefix.cost,
        frame: {
            let (min, max) = encode::frame(&problem.workspace);
            [min.x, min.y, max.x, max.y]
        },
    })
}

/// A shard file's name.
pub fn shard_name(f: usize) -> String {
    format!("shard-{f:05}.npz")
}

/// The `.npz` bytes of a shard.
pub fn shard_bytes(instances: &[Instance]) -> Result<Vec<u8>, npy::NpyError> {
    let n = instances.len();
    let cat_i8 = |f: &dyn Fn(&Instance) -> &[i8]| -> Vec<i8> {
        instances
            .iter()
            .flat_map(|i| f(i).iter().copied())
            .collect()
    };
    let cat_u8 = |f: &dyn Fn(&Instance) -> &[u8]| -> Vec<u8> {
        instances
            .iter()
            .flat_map(|i| f(i).iter().copied())
            .collect()
    };
    let map = Array::i8(vec![n, MAP_CHANNELS, GRID, GRID], &cat_i8(&|i| &i.map));
    let path = Array::u8(vec![n, GRID, GRID], cat_u8(&|i| &i.path));
    let feat: Vec<f32> = instances
        .iter()
        .flat_map(|i| i.graph.node_feat.iter().copied())
        .collect();
    let node_feat = Array::f32(vec![n, MAX_NODES, NODE_FEATURES], &feat);
    let adj = Array::u8(vec![n, MAX_NODES, MAX_NODES], cat_u8(&|i| &i.graph.adj));
    let node_mask = Array::u8(vec![n, MAX_NODES], cat_u8(&|i| &i.graph.node_mask));
    let state_label = Array::u8(vec![n, MAX_STATES], cat_u8(&|i| &i.states));
    let num_states: Vec<i32> = instances
        .iter()
        .map(|i| i.graph.num_states as i32)
        .collect();
    let num_nodes: Vec<i32> = instances.iter().map(|i| i.graph.num_nodes as i32).collect();
    let seeds: Vec<u64> = instances.iter().map(|i| i.seed).collect();
    let cost: Vec<f32> = instances.iter().map(|i| i.cost as f32).collect();
    let mut expert = vec![0f32; n * MAX_EXPERT_POINTS * 2];
    for (k, i) in instances.iter().enumerate() {
        for (j, p) in i.expert.iter().enumerate() {
            expert[(k * MAX_EXPERT_POINTS + j) * 2] = p.x as f32;
            expert[(k * MAX_EXPERT_POINTS + j) * 2 + 1] = p.y as f32;
        }
    }
    let expert_points: Vec<i32> = instances.iter().map(|i| i.expert.len() as i32).collect();
    let frame: Vec<f64> = instances.iter().flat_map(|i| i.frame).collect();
    let arrays = [
        ("map", map),
        ("path", path),
        ("node_feat", node_feat),
        ("adj", adj),
        ("node_mask", node_mask),
        ("state_label", state_label),
        ("num_states", Array::i32(vec![n], &num_states)),
        ("num_nodes", Array::i32(vec![n], &num_nodes)),
        ("seed", Array::u64(vec![n], &seeds)),
        ("expert_cost", Array::f32(vec![n], &cost)),
        ("expert", Array::f32(vec![n, MAX_EXPERT_POINTS, 2], &expert)),
        ("expert_points", Array::i32(vec![n], &expert_points)),
    ];
    let frame = Array::f64(vec![n, 4], &frame);
    let mut members: Vec<(&str, &Array)> = arrays.iter().map(|(k, a)| (*k, a)).collect();
    // Only floor plans have frames other than the unit square (a published
    // data set's shards stay as they were).
    if instances.iter().any(|i| i.frame != [0.0, 0.0, 1.0, 1.0]) {
        members.push(("frame", &frame));
    }
    npy::write_npz(&members)
}

/// One shard's entry in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardEntry {
    /// File name in the data set directory.
    pub file: String,
    /// Instances in it.
    pub count: usize,
    /// First instance index.
    pub first: usize,
    /// SHA-256 of the file, hex.
    pub sha256: String,
}

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format marker.
    pub format: String,
    /// The nngtl version that wrote it.
    pub nngtl_version: String,
    /// Instances.
    pub count: usize,
    /// The data set's seed.
    pub seed: u64,
    /// Parameters.
    pub options: DatasetOptions,
    /// How instance seeds are derived.
    pub instance_seeds: String,
    /// The generator and its filters, in words.
    pub generator: String,
    /// Encoding maxima.
    pub maxima: BTreeMap<String, usize>,
    /// Shards, in order.
    pub shards: Vec<ShardEntry>,
    /// Rejected attempts by reason (over the shards written by this run and earlier ones).
    pub rejected: BTreeMap<String, usize>,
}

/// The encoding maxima as the manifest lists them.
pub fn maxima() -> BTreeMap<String, usize> {
    [
        ("states", MAX_STATES),
        ("transitions", MAX_TRANSITIONS),
        ("nodes", MAX_NODES),
        ("props", MAX_PROPS),
        ("node_features", NODE_FEATURES),
        ("grid", GRID),
        ("map_channels", MAP_CHANNELS),
        ("expert_points", MAX_EXPERT_POINTS),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Shards written now.
    pub written: usize,
    /// Shards already there and kept.
    pub kept: usize,
    /// Shards of other slices, not touched.
    pub skipped: usize,
    /// Whether every shard is now present and the manifest was written.
    pub complete: bool,
}

const PARAMS_FILE: &str = "dataset.json";

fn file_err(path: &Path, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes the data set (see the module docs); `on_instance` is called once per
/// instance finished (for a progress bar).
pub fn write_dataset(
    dir: &Path,
    opts: &DatasetOptions,
    slice: Option<Slice>,
    on_instance: &(dyn Fn() + Sync),
) -> Result<Report, DatasetError> {
    if opts.count == 0 {
        return Err(DatasetError::Parameter("--count must be at least 1".into()));
    }
    if opts.per_shard == 0 {
        return Err(DatasetError::Parameter(
            "--per-shard must be at least 1".into(),
        ));
    }
    prepare_dir(dir, opts)?;
    let files = opts.count.div_ceil(opts.per_shard);
    let mut report = Report {
        written: 0,
        kept: 0,
        skipped: 0,
        complete: false,
    };
    let rejected_path = dir.join("rejected.json");
    let mut rejected: BTreeMap<String, usize> = std::fs::read_to_string(&rejected_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    for f in 0..files {
        let path = dir.join(shard_name(f));
        if slice.is_some_and(|s| !s.owns(f)) {
            report.skipped += 1;
            continue;
        }
        if path.exists() {
            report.kept += 1;
            continue;
        }
        let first = f * opts.per_shard;
        let last = (first + opts.per_shard).min(opts.count);
        let made: Vec<Result<(Instance, Vec<String>), DatasetError>> = (first..last)
            .into_par_iter()
            .map(|k| {
                let r = make_instance(opts, k, 1000);
                on_instance();
                r
            })
            .collect();
        let mut instances = Vec::with_capacity(made.len());
        for r in made {
            let (inst, why) = r?;
            for w in why {
                let key = w.split(':').next().unwrap_or(&w).to_string();
                *rejected.entry(key).or_default() += 1;
            }
            instances.push(inst);
        }
        let bytes = shard_bytes(&instances).map_err(|e| file_err(&path, e))?;
        write_atomic(&path, &bytes).map_err(|e| file_err(&path, format!("cannot write: {e}")))?;
        let text = serde_json::to_string_pretty(&rejected).unwrap_or_default();
        write_atomic(&rejected_path, text.as_bytes())
            .map_err(|e| file_err(&rejected_path, format!("cannot write: {e}")))?;
        report.written += 1;
    }
    // The manifest, once every shard is there.
    let mut shards = Vec::new();
    for f in 0..files {
        let path = dir.join(shard_name(f));
        let Ok(bytes) = std::fs::read(&path) else {
            return Ok(report);
        };
        let first = f * opts.per_shard;
        shards.push(ShardEntry {
            file: shard_name(f),
            count: (first + opts.per_shard).min(opts.count) - first,
            first,
            sha256: hex(&Sha256::digest(&bytes)),
        });
    }
    let manifest = Manifest {
        format: "nngtl-dataset-1".into(),
        nngtl_version: env!("CARGO_PKG_VERSION").into(),
        count: opts.count,
        seed: opts.seed,
        options: opts.clone(),
        instance_seeds: "instance k, attempt a: splitmix64(splitmix64(splitmix64(seed) ^ k) ^ a), the seed of `nngtl generate --count 1`".into(),
        generator: generator_text(opts).into(),
        maxima: maxima(),
        shards,
        rejected,
    };
    let path = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| file_err(&path, e))?;
    write_atomic(&path, format!("{text}\n").as_bytes())
        .map_err(|e| file_err(&path, format!("cannot write: {e}")))?;
    report.complete = true;
    Ok(report)
}

/// The manifest's `generator`: what drew the instances and the filters.
fn generator_text(opts: &DatasetOptions) -> &'static str {
    if opts.floorplans {
        "floor plans (`nngtl generate --floorplans`: buildings of 10 to 100 m with corridors, rooms, doors, shelving, pillars and noise, drawn as occupancy grids and imported as `import-map` does) with formulas of at most 4 propositions from the shipped randltl pool, regions of 0.6 to 1 m in rooms; kept when the traced map has at most max_vertices vertices, the automaton fits the networks, and the optimal prefix (`nngtl optimum`) is at least min_prefix long"
    } else {
        "the published generator (unit square, two rectangle obstacles, regions l1..l7 of 3x3 cells, start outside obstacles) with formulas from the shipped randltl pool (a..g as l1..l7); kept when a feasible accepting state exists at least 2 transitions from the initial state, the start's label does not rule the task out, the automaton fits the networks, and the optimal prefix (`nngtl optimum`) is at least min_prefix long"
    }
}

/// Creates `dir` (its parent must exist), or checks that it holds a data set
/// with the same parameters (or nothing); removes interrupted shards.
fn prepare_dir(dir: &Path, opts: &DatasetOptions) -> Result<(), DatasetError> {
    let derr = |message: String| DatasetError::Directory {
        path: dir.to_path_buf(),
        message,
    };
    if !dir.exists() {
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(derr(format!(
                "cannot create: its parent {} does not exist",
                parent.display()
            )));
        }
        std::fs::create_dir(dir).map_err(|e| derr(format!("cannot create: {e}")))?;
    }
    if !dir.is_dir() {
        return Err(derr("exists and is not a directory".into()));
    }
    let params = serde_json::json!({
        "format": "nngtl-dataset-1",
        "nngtl_version": env!("CARGO_PKG_VERSION"),
        "options": opts,
        "maxima": maxima(),
    });
    let params_text = format!(
        "{}\n",
        serde_json::to_string_pretty(&params).unwrap_or_default()
    );
    let params_path = dir.join(PARAMS_FILE);
    let entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| derr(format!("cannot read: {e}")))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    match std::fs::read_to_string(&params_path) {
        Ok(existing) => {
            if existing != params_text {
                return Err(derr(format!(
                    "holds a data set with other parameters (see {PARAMS_FILE}); use another directory or remove it"
                )));
            }
        }
        Err(_) if entries.is_empty() => {
            write_atomic(&params_path, params_text.as_bytes())
                .map_err(|e| file_err(&params_path, format!("cannot write: {e}")))?;
        }
        Err(_) => {
            return Err(derr(
                "is not empty and holds no nngtl data set; use an empty or new directory".into(),
            ));
        }
    }
    for p in entries {
        if p.extension().is_some_and(|e| e == "partial") {
            std::fs::remove_file(&p).map_err(|e| file_err(&p, format!("cannot remove: {e}")))?;
        }
    }
    Ok(())
}

/// Reads instance `index` of a data set directory: its arrays by name.
pub fn read_instance(dir: &Path, index: usize) -> Result<BTreeMap<String, Array>, DatasetError> {
    let mpath = dir.join("manifest.json");
    let text = std::fs::read_to_string(&mpath).map_err(|e| file_err(&mpath, e))?;
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| file_err(&mpath, format!("not a manifest: {e}")))?;
    let shard = manifest
        .shards
        .iter()
        .find(|s| s.first <= index && index < s.first + s.count)
        .ok_or_else(|| {
            DatasetError::Parameter(format!(
                "instance {index} is not in the data set ({} instances)",
                manifest.count
            ))
        })?;
    let spath = dir.join(&shard.file);
    let bytes = std::fs::read(&spath).map_err(|e| file_err(&spath, e))?;
    if hex(&Sha256::digest(&bytes)) != shard.sha256 {
        return Err(file_err(&spath, "checksum differs from manifest.json"));
    }
    let members = npy::read_npz(&bytes).map_err(|e| file_err(&spath, e))?;
    let at = index - shard.first;
    let mut out = BTreeMap::new();
    for (name, a) in members {
        let n = a.shape.first().copied().unwrap_or(0);
        if n != shard.count {
            return Err(file_err(
                &spath,
                format!("{name}: {n} rows, expected {}", shard.count),
            ));
        }
        let row = a.len() / n.max(1) * a.dtype.size();
        out.insert(
            name,
            Array {
                dtype: a.dtype,
                shape: a.shape[1..].to_vec(),
                data: a.data[at * row..(at + 1) * row].to_vec(),
            },
        );
    }
    Ok(out)
}
