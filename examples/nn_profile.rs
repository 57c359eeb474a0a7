//! Where a network's inference time goes, op by op, in tract (one thread):
//!
//! ```text
//! cargo run --profile dev --example nn_profile -- models/pathnet.onnx [NODES] [RUNS]
//! ```
//!
//! Types the model for `NODES` padded automaton nodes (default 32, the
//! bucket most graphs run in), runs it `RUNS` times (default 30) on
//! constant inputs after three warm-up runs, and prints the mean time per
//! run by op kind and the slowest nodes. Used to size the compact networks
//! (`training/nngtl_train/models.py`).

use std::collections::HashMap;
use std::time::Instant;

use tract_onnx::prelude::*;
use tract_onnx::tract_core::plan::{SimpleState, eval};

fn main() -> TractResult<()> {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: nn_profile MODEL.onnx [NODES] [RUNS]");
        std::process::exit(2);
    };
    let number = |i: usize, default: usize| -> TractResult<usize> {
        match args.get(i) {
            None => Ok(default),
            Some(s) => s
                .parse()
                .map_err(|e| TractError::msg(format!("argument {i} ({s:?}): {e}"))),
        }
    };
    let nodes = number(2, 32)?;
    let runs = number(3, 30)?.max(1);
    let g = nngtl::nn::encode::GRID;
    let f = nngtl::nn::encode::NODE_FEATURES;
    let shapes: [Vec<usize>; 4] = [
        vec![1, 8, g, g],
        vec![1, nodes, f],
        vec![1, nodes, nodes],
        vec![1, nodes],
    ];
    let mut model = tract_onnx::onnx().model_for_path(path)?;
    for (i, s) in shapes.iter().enumerate() {
        model = model.with_input_fact(i, f32::fact(s.as_slice()).into())?;
    }
    let plan = model.into_typed()?.into_optimized()?.into_runnable()?;
    let mut spent: HashMap<usize, f64> = HashMap::new();
    for run in 0..runs + 3 {
        let mut inputs: TVec<TValue> = tvec!();
        for s in &shapes {
            let values = vec![0.5f32; s.iter().product()];
            inputs.push(Tensor::from_shape(s, &values)?.into_tvalue());
        }
        let mut state = SimpleState::new(&plan)?;
        state.run_plan_with_eval(inputs, |ctx, op_state, node, input| {
            let t = Instant::now();
            let out = eval(ctx, op_state, node, input);
            if run >= 3 {
                *spent.entry(node.id).or_default() += t.elapsed().as_secs_f64();
            }
            out
        })?;
    }
    let ms = |s: f64| s / runs as f64 * 1e3;
    let graph = plan.model();
    let mut by_node: Vec<(usize, f64)> = spent.into_iter().collect();
    by_node.sort_by(|a, b| b.1.total_cmp(&a.1));
    let total: f64 = by_node.iter().map(|x| x.1).sum();
    println!(
        "{path}: {:.3} ms per run at {nodes} nodes ({} ops)",
        ms(total),
        graph.nodes.len()
    );
    let mut by_op: HashMap<String, f64> = HashMap::new();
    for (id, t) in &by_node {
        *by_op
            .entry(graph.nodes[*id].op().name().to_string())
            .or_default() += t;
    }
    let mut by_op: Vec<(String, f64)> = by_op.into_iter().collect();
    by_op.sort_by(|a, b| b.1.total_cmp(&a.1));
    println!("by op:");
    for (op, t) in by_op.iter().take(12) {
        println!("  {:7.3} ms  {op}", ms(*t));
    }
    println!("slowest nodes:");
    for (id, t) in by_node.iter().take(15) {
        let node = &graph.nodes[*id];
        println!("  {:7.3} ms  {} {}", ms(*t), node.op().name(), node.name);
    }
    Ok(())
}
