//! How long `nngtl optimum` takes, and how far biased TL-RRT*'s plans are
//! from it, on the generated instances of the planner test.
//!
//! ```text
//! cargo run --example optimum_bench -- [INSTANCES] [SEED] [REFINE]
//! ```
//!
//! Defaults: 200 instances, seed 2024, refinement to 10,000 iterations (the
//! paper's expert). Prints the optimum's time per instance (median, p95) and
//! the resolution it stopped at, and for biased (planner seed = SEED): the
//! first plan's prefix length over the optimal prefix, and the prefix of the
//! plan after REFINE more iterations per tree over the optimal prefix, each
//! as median and p90 over the instances where both exist.

use std::time::Instant;

use nngtl::generate::{SHIPPED_CORPUS, generate};
use nngtl::optimum::{OptimumOptions, optimum};
use nngtl::planner::{Budget, NoopObserver, Planner};
use nngtl::problem::problem_of;
use nngtl::sampling::Strategy;

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: u64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (n, seed, refine) = (arg(0, 200) as usize, arg(1, 2024), arg(2, 10_000));
    let scenarios = match generate(SHIPPED_CORPUS, n, seed) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let mut times = Vec::new();
    let mut ks = Vec::new();
    let mut first = Vec::new();
    let mut refined = Vec::new();
    let mut failed = 0;
    let mut zero = 0;
    for (_, sc) in &scenarios {
        let Ok(p) = problem_of(sc, None) else {
            failed += 1;
            continue;
        };
        let t0 = Instant::now();
        let opt = optimum(&p, &OptimumOptions::default());
        times.push(t0.elapsed().as_secs_f64());
        let Ok(opt) = opt else {
            failed += 1;
            continue;
        };
        ks.push(opt.resolution as f64);
        if opt.prefix.cost < 1e-6 {
            zero += 1;
            continue;
        }
        let best = opt.prefix.cost;
        for (k, out) in [(0u64, &mut first), (refine, &mut refined)] {
            let mut budget = Budget::from_config(&p.config);
            budget.refine = k;
            let Ok(s) = Strategy::BIASED.sampler(&p, None) else {
                continue;
            };
            if let Ok(o) = Planner::new(&p, s, NoopObserver, seed, budget).run() {
                out.push(o.plan.prefix_cost / best);
            }
        }
    }
    let ms = |mut v: Vec<f64>, q: f64| quantile(&mut v, q) * 1e3;
    println!(
        "{} instances (seed {seed}); optimum failed on {failed} (no plan exists in the roadmap); {zero} met at the start (optimal prefix 0, left out of the ratios)",
        scenarios.len()
    );
    println!(
        "optimum time per instance: median {:.2} ms, p95 {:.2} ms, max {:.2} ms; K stopped at: median {}, max {}",
        ms(times.clone(), 0.5),
        ms(times.clone(), 0.95),
        ms(times, 1.0),
        quantile(&mut ks.clone(), 0.5),
        quantile(&mut ks, 1.0)
    );
    println!(
        "biased first plan prefix / optimal prefix ({} runs): median {:.3}, p90 {:.3}",
        first.len(),
        quantile(&mut first.clone(), 0.5),
        quantile(&mut first, 0.9)
    );
    println!(
        "biased prefix after --refine {refine} / optimal prefix ({} runs): median {:.3}, p90 {:.3}",
        refined.len(),
        quantile(&mut refined.clone(), 0.5),
        quantile(&mut refined, 0.9)
    );
}
