//! `nngtl`: TL-RRT* planning for LTL tasks in 2D workspaces, with uniform,
//! biased and neural-network-guided sampling, and a Rerun visual debugger.
//!
//! The crate is organised by concept:
//! - [`ltl`]: formulas, parsing, normal forms, a direct lasso evaluator;
//! - [`buchi`]: LTL to Büchi translation, pruning, distances, HOA/DOT/JSON;
//! - [`workspace`]: polygons, labeling, the transition rule, scenario files, generator;
//! - [`planner`]: TL-RRT* trees, the spatial index, plans, the observer trait;
//! - [`sampling`]: the sampler trait and its strategies;
//! - [`optimum`]: the exact optimum of a task (roadmap x automaton);
//! - [`nn`]: the networks' encodings, models (tract-onnx) and training data.

#![warn(missing_docs)]

pub mod bench;
pub mod buchi;
pub mod check;
pub mod generate;
pub mod ltl;
pub mod nn;
pub mod optimum;
pub mod plan;
pub mod planner;
pub mod problem;
pub mod progress;
pub mod recording;
pub mod sampling;
pub mod tree;
pub mod util;
pub mod workspace;
