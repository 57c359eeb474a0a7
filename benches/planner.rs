//! Criterion benchmarks of whole planning runs on the shipped scenarios, with
//! the no-op observer and with an observer that does a little work per event
//! (what an observer costs). Run: `cargo bench --bench planner`.

use criterion::{Criterion, criterion_group, criterion_main};

use nngtl::planner::observer::{CONTINUE, Flow, IterationDone, NodeAdded};
use nngtl::planner::{Budget, NoopObserver, Observer, Planner};
use nngtl::problem::Scenario;
use nngtl::problem::problem_of;
use nngtl::sampling::Strategy;

/// Counts events: the cheapest observer that is not a no-op.
#[derive(Default)]
struct Counter {
    nodes: u64,
    iterations: u64,
}

impl Observer for Counter {
    fn node_added(&mut self, _: &NodeAdded<'_>) -> Flow {
        self.nodes += 1;
        CONTINUE
    }
    fn iteration_done(&mut self, _: &IterationDone) -> Flow {
        self.iterations += 1;
        CONTINUE
    }
}

fn bench(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/");
    for name in ["case_study", "patrol"] {
        let sc = Scenario::load(std::path::Path::new(&format!("{dir}{name}.toml")))
            .expect("shipped scenario");
        let problem = problem_of(&sc, None).expect("problem");
        let budget = Budget::from_config(&problem.config);
        for strategy in Strategy::model_free() {
            c.bench_function(&format!("plan/{name}/{strategy}/noop"), |b| {
                let mut seed = 0;
                b.iter(|| {
                    seed += 1;
                    let s = strategy.sampler(&problem, None).expect("sampler");
                    let mut p = Planner::new(&problem, s, NoopObserver, seed, budget);
                    p.run().ok()
                })
            });
            c.bench_function(&format!("plan/{name}/{strategy}/counter"), |b| {
                let mut seed = 0;
                b.iter(|| {
                    seed += 1;
                    let s = strategy.sampler(&problem, None).expect("sampler");
                    let mut p = Planner::new(&problem, s, Counter::default(), seed, budget);
                    p.run().ok()
                })
            });
        }
    }
}

/// Both networks once (what the NN strategy pays per tree root): encoding
/// included, on the case study, one thread (tract runs single-threaded).
/// The models of `$NNGTL_MODELS` when set, else the shipped `models/`.
#[cfg(feature = "nn")]
fn inference(c: &mut Criterion) {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::var(nngtl::nn::source::MODELS_ENV)
        .ok()
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| format!("{root}/models"));
    let Ok(models) = nngtl::nn::Models::load(std::path::Path::new(&dir)) else {
        eprintln!("no models in {dir}: inference benchmark skipped");
        return;
    };
    let sc = Scenario::load(std::path::Path::new(&format!(
        "{root}/scenarios/case_study.toml"
    )))
    .expect("shipped scenario");
    let problem = problem_of(&sc, None).expect("problem");
    let start = problem.workspace.start;
    c.bench_function("nn/case_study/pathnet+statenet", |b| {
        b.iter(|| models.predict(&problem, &start).expect("inference"))
    });
    // Each network alone, at the full padded size (161 nodes, as before the
    // buckets) and in the bucket `run` picks for the case study's graph.
    let map: Vec<f32> = nngtl::nn::encode::encode_map(&problem, &start)
        .expect("map")
        .into_iter()
        .map(f32::from)
        .collect();
    let g = nngtl::nn::encode::encode_automaton(&problem).expect("graph");
    let adj: Vec<f32> = g.adj.iter().map(|&v| f32::from(v)).collect();
    let mask: Vec<f32> = g.node_mask.iter().map(|&v| f32::from(v)).collect();
    let bucket = nngtl::nn::model::bucket_for(&mask);
    for (name, net) in [("pathnet", &models.pathnet), ("statenet", &models.statenet)] {
        for nodes in [nngtl::nn::encode::MAX_NODES, bucket] {
            c.bench_function(&format!("nn/case_study/{name}/{nodes}_nodes"), |b| {
                b.iter(|| {
                    net.run_in(nodes, &map, &g.node_feat, &adj, &mask)
                        .expect("inference")
                })
            });
        }
    }
}

/// Without the `nn` feature there is nothing to time.
#[cfg(not(feature = "nn"))]
fn inference(_c: &mut Criterion) {}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench, inference
}
criterion_main!(benches);
