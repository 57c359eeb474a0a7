//! `nngtl`: TL-RRT* planning for LTL tasks in 2D workspaces, with uniform,
//! biased and neural-network-guided sampling, and a Rerun visual debugger.
//!
//! The crate is organised by concept, each module importing only those
//! before it in this list (the README's code map; `tests/structure.rs`):
//! - [`util`]: atomic writes and hashes;
//! - [`ltl`]: formulas, parsing, normal forms, a direct lasso evaluator;
//! - [`buchi`]: LTL to Büchi translation, pruning, distances, HOA/DOT/JSON;
//! - [`workspace`]: polygons, the broad phase, labeling, the transition rule, the generator of workspaces, ROS occupancy maps;
//! - [`problem`]: scenario files, planner parameters, the planning problem and its product distances;
//! - [`plan`], [`tree`]: plans and plan files; the TL-RRT* tree and its index;
//! - [`check`], [`optimum`], [`generate`]: the plan checker, the exact optimum, the scenario generator;
//! - [`nn`]: the networks' encodings, models (tract-onnx) and training data;
//! - [`sampling`]: the sampler trait, the strategies and their steps, decisions that explain and draw themselves;
//! - [`planner`]: TL-RRT* and the observer trait;
//! - [`progress`], `recording`, [`bench`](mod@bench): observers and harnesses (progress bar, Rerun recorder, benchmark).
//!
//! Features (both default): `rerun` (the [`recording`](crate) module: recordings,
//! `compare`, `reproduce`, `render`, `plan --png`) and `nn` (the trained networks
//! through tract-onnx: `--strategy nn`, `models check`). Without them the crate
//! is the translator, the planner with uniform and biased sampling, the checker,
//! the optimum, the generator, the data set and the benchmark.

#![warn(missing_docs)]

pub mod bench;
pub mod buchi;
pub mod check;
pub mod cli;
#[cfg(feature = "rerun")]
pub mod debug;
pub mod generate;
pub mod ltl;
pub mod nn;
pub mod optimum;
pub mod plan;
pub mod planner;
pub mod problem;
pub mod progress;
#[cfg(feature = "rerun")]
pub mod recording;
pub mod sampling;
pub mod tree;
pub mod util;
pub mod workspace;
