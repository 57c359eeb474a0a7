//! What a benchmark's rows add up to: the paper's Table I figures per task
//! class and strategy, the ratios between strategies, the anytime curve, and
//! the table as text with the paper's numbers beside ours.
//!
//! Everything here is a pure function of the rows, so a merged set of shards
//! summarises exactly as the unsharded run.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::{AnytimeRow, BenchParams, RunRecord, StopKind};
use crate::sampling::Strategy;

/// Median and mean of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Center {
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// Values (0: no data, median and mean are 0).
    pub count: usize,
}

impl Center {
    /// Of `values` (zeros when empty).
    pub fn of(values: &mut [f64]) -> Center {
        if values.is_empty() {
            return Center {
                median: 0.0,
                mean: 0.0,
                count: 0,
            };
        }
        values.sort_by(f64::total_cmp);
        Center {
            median: median_sorted(values),
            mean: values.iter().sum::<f64>() / values.len() as f64,
            count: values.len(),
        }
    }
}

/// The median of sorted, non-empty `v`.
fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The paper's split of the instances by the uniform strategy's effort.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskClass {
    /// Uniform found a first prefix within the threshold (the paper: 180 s).
    Simple,
    /// Uniform needed more, or found none within the budget.
    Complex,
    /// Uniform was not run: no split.
    Unclassified,
}

impl TaskClass {
    /// The name in `runs.csv` and the table.
    pub fn name(self) -> &'static str {
        match self {
            TaskClass::Simple => "simple",
            TaskClass::Complex => "complex",
            TaskClass::Unclassified => "-",
        }
    }

    /// Parses [`TaskClass::name`].
    pub fn parse(s: &str) -> Option<TaskClass> {
        match s {
            "simple" => Some(TaskClass::Simple),
            "complex" => Some(TaskClass::Complex),
            "-" => Some(TaskClass::Unclassified),
            _ => None,
        }
    }
}

/// The class of one instance from its uniform runs: simple when the median
/// of uniform's prefix iterations over the repeats (a run without a plan
/// counting as infinitely many) is at most `threshold`.
pub fn classify(uniform_runs: &[&RunRecord], threshold: u64) -> TaskClass {
    if uniform_runs.is_empty() {
        return TaskClass::Unclassified;
    }
    let mut v: Vec<f64> = uniform_runs
        .iter()
        .map(|r| {
            if r.found {
                r.iterations as f64
            } else {
                f64::INFINITY
            }
        })
        .collect();
    v.sort_by(f64::total_cmp);
    // The lower median: with two repeats, one success within the threshold
    // is enough (the paper ran each instance once).
    let m = v[(v.len() - 1) / 2];
    if m <= threshold as f64 {
        TaskClass::Simple
    } else {
        TaskClass::Complex
    }
}

/// Figures of one strategy on one class of instances (first feasible prefix).
/// Every time is a field whose name contains `seconds`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `all`, `simple` or `complex`.
    pub class: String,
    /// Strategy.
    pub strategy: Strategy,
    /// Runs.
    pub runs: usize,
    /// Runs with a plan (the paper's success).
    pub found: usize,
    /// `found / runs`.
    pub success_rate: f64,
    /// Plans that pass `nngtl check`.
    pub valid: usize,
    /// Runs stopped by the time cap.
    pub time_capped: usize,
    /// Prefix iterations (n), over the runs with a plan.
    pub iterations: Center,
    /// Prefix tree nodes (m).
    pub nodes: Center,
    /// T: planner seconds plus network seconds.
    pub seconds: Center,
    /// Planner seconds alone.
    pub planner_seconds: Center,
    /// First-prefix length (len).
    pub length: Center,
    /// First-prefix length over the instance's optimal prefix.
    pub length_over_optimum: Center,
}

/// Summarises the rows of `strategy` in `class` (`None`: all rows).
pub fn summarize(records: &[RunRecord], strategy: Strategy, class: Option<TaskClass>) -> Summary {
    let mine: Vec<&RunRecord> = records
        .iter()
        .filter(|r| r.strategy == strategy && class.is_none_or(|c| r.class == c))
        .collect();
    let ok: Vec<&RunRecord> = mine.iter().copied().filter(|r| r.found).collect();
    let col = |f: &dyn Fn(&RunRecord) -> Option<f64>| -> Center {
        let mut v: Vec<f64> = ok.iter().filter_map(|r| f(r)).collect();
        Center::of(&mut v)
    };
    Summary {
        class: class.map_or("all", TaskClass::name).to_string(),
        strategy,
        runs: mine.len(),
        found: ok.len(),
        success_rate: if mine.is_empty() {
            0.0
        } else {
            ok.len() as f64 / mine.len() as f64
        },
        valid: ok.iter().filter(|r| r.valid == Some(true)).count(),
        time_capped: mine.iter().filter(|r| r.stop == StopKind::TimeCap).count(),
        iterations: col(&|r| Some(r.iterations as f64)),
        nodes: col(&|r| Some(r.nodes as f64)),
        seconds: col(&|r| Some(r.seconds + r.inference_seconds)),
        planner_seconds: col(&|r| Some(r.seconds)),
        length: col(&|r| Some(r.length)),
        length_over_optimum: col(&|r| r.length_over_optimum),
    }
}

/// One row of the paper's Table I (Python, i7-13700K, first feasible prefix;
/// `shared/reference-notes.md`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperRow {
    /// `simple` or `complex`.
    pub class: &'static str,
    /// The strategy.
    pub strategy: Strategy,
    /// T, mean seconds.
    pub seconds: f64,
    /// n, mean iterations.
    pub iterations: f64,
    /// len, mean first-prefix length (not given for complex uniform).
    pub length: Option<f64>,
    /// m, mean nodes.
    pub nodes: f64,
}

/// Table I of the paper (means over the runs of each class).
pub const PAPER_TABLE: [PaperRow; 6] = [
    PaperRow {
        class: "simple",
        strategy: Strategy::UNIFORM,
        seconds: 54.25,
        iterations: 1908.1,
        length: Some(0.788),
        nodes: 3167.6,
    },
    PaperRow {
        class: "simple",
        strategy: Strategy::BIASED,
        seconds: 1.033,
        iterations: 101.0,
        length: Some(0.808),
        nodes: 200.3,
    },
    PaperRow {
        class: "simple",
        strategy: Strategy::NN,
        seconds: 0.095,
        iterations: 22.9,
        length: Some(0.905),
        nodes: 48.1,
    },
    PaperRow {
        class: "complex",
        strategy: Strategy::UNIFORM,
        seconds: 1401.8,
        iterations: 7401.3,
        length: None,
        nodes: 21501.2,
    },
    PaperRow {
        class: "complex",
        strategy: Strategy::BIASED,
        seconds: 15.56,
        iterations: 321.6,
        length: Some(1.086),
        nodes: 704.1,
    },
    PaperRow {
        class: "complex",
        strategy: Strategy::NN,
        seconds: 2.195,
        iterations: 44.9,
        length: Some(1.126),
        nodes: 182.7,
    },
];

/// The paper's row for `class` and `strategy`.
pub fn paper_row(class: &str, strategy: Strategy) -> Option<&'static PaperRow> {
    PAPER_TABLE
        .iter()
        .find(|p| p.class == class && p.strategy == strategy)
}

/// One strategy against another on one class: ratios of means and medians
/// of n and T, ours and the paper's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ratio {
    /// `all`, `simple` or `complex`.
    pub class: String,
    /// The strategy on top.
    pub numerator: Strategy,
    /// The strategy below.
    pub denominator: Strategy,
    /// Mean n over mean n.
    pub iterations_mean_ratio: f64,
    /// Median n over median n.
    pub iterations_median_ratio: f64,
    /// Mean T over mean T.
    pub seconds_mean_ratio: f64,
    /// Median T over median T.
    pub seconds_median_ratio: f64,
    /// The paper's mean n over mean n, when the paper has the class.
    pub paper_iterations_ratio: Option<f64>,
    /// The paper's mean T over mean T.
    pub paper_seconds_ratio: Option<f64>,
    /// Paired: the median over (instance, repeat) pairs where both found a
    /// plan of `n_a / n_b` (pairs with `n_b = 0` left out).
    #[serde(default)]
    pub paired_median_ratio: Option<f64>,
    /// How many pairs that median is over.
    #[serde(default)]
    pub pairs: usize,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::NAN }
}

/// The ratios `a / b` from two summaries of the same class.
pub fn ratio_of(a: &Summary, b: &Summary) -> Ratio {
    let pa = paper_row(&a.class, a.strategy);
    let pb = paper_row(&b.class, b.strategy);
    Ratio {
        class: a.class.clone(),
        numerator: a.strategy,
        denominator: b.strategy,
        iterations_mean_ratio: ratio(a.iterations.mean, b.iterations.mean),
        iterations_median_ratio: ratio(a.iterations.median, b.iterations.median),
        seconds_mean_ratio: ratio(a.seconds.mean, b.seconds.mean),
        seconds_median_ratio: ratio(a.seconds.median, b.seconds.median),
        paper_iterations_ratio: pa.zip(pb).map(|(x, y)| x.iterations / y.iterations),
        paper_seconds_ratio: pa.zip(pb).map(|(x, y)| x.seconds / y.seconds),
        paired_median_ratio: None,
        pairs: 0,
    }
}

/// The paired ratios of `a`'s to `b`'s iterations on the same instance and
/// repeat (same planner seed), both found, `b`'s above 0: their median and count.
pub fn paired_ratio(
    rows: &[RunRecord],
    a: Strategy,
    b: Strategy,
    class: Option<TaskClass>,
) -> (Option<f64>, usize) {
    let key = |r: &RunRecord| (r.instance, r.repeat);
    let of = |s: Strategy| -> std::collections::BTreeMap<(usize, usize), u64> {
        rows.iter()
            .filter(|r| r.strategy == s && r.found && class.is_none_or(|c| r.class == c))
            .map(|r| (key(r), r.iterations))
            .collect()
    };
    let (xa, xb) = (of(a), of(b));
    let mut v: Vec<f64> = xa
        .iter()
        .filter_map(|(k, &na)| {
            let nb = *xb.get(k)?;
            (nb > 0).then(|| na as f64 / nb as f64)
        })
        .collect();
    let n = v.len();
    let c = Center::of(&mut v);
    ((n > 0).then_some(c.median), n)
}

/// One point of the anytime curve: after `iteration` prefix iterations, the
/// median over the curve's instances of (best prefix so far / optimum).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnytimePoint {
    /// Strategy.
    pub strategy: Strategy,
    /// Prefix iterations run.
    pub iteration: u64,
    /// Instances of the curve with a plan by then.
    pub with_plan: usize,
    /// Instances of the curve.
    pub instances: usize,
    /// Median of best / optimum over the instances, a run without a plan yet
    /// counting as infinite (`None` while that is at least half of them).
    pub median_over_optimum: Option<f64>,
}

/// The anytime curve of each strategy from the anytime rows.
pub fn anytime_curve(rows: &[AnytimeRow], strategies: &[Strategy]) -> Vec<AnytimePoint> {
    let mut out = Vec::new();
    for &s in strategies {
        let mine: Vec<&AnytimeRow> = rows.iter().filter(|r| r.strategy == s).collect();
        let mut iterations: Vec<u64> = mine.iter().map(|r| r.iteration).collect();
        iterations.sort_unstable();
        iterations.dedup();
        for it in iterations {
            let mut v: Vec<f64> = mine
                .iter()
                .filter(|r| r.iteration == it)
                .map(|r| r.best_over_optimum.unwrap_or(f64::INFINITY))
                .collect();
            v.sort_by(f64::total_cmp);
            let m = median_sorted(&v);
            out.push(AnytimePoint {
                strategy: s,
                iteration: it,
                with_plan: v.iter().filter(|x| x.is_finite()).count(),
                instances: v.len(),
                median_over_optimum: m.is_finite().then_some(m),
            });
        }
    }
    out
}

/// Everything `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// What ran.
    pub params: BenchParams,
    /// Instances in the rows.
    pub instances: usize,
    /// Simple instances (uniform within the threshold).
    pub simple_instances: usize,
    /// Complex instances.
    pub complex_instances: usize,
    /// Per class (`all`, then `simple` and `complex` when uniform ran) and strategy.
    pub summaries: Vec<Summary>,
    /// nn / biased and biased / uniform (those that ran), per class.
    pub ratios: Vec<Ratio>,
    /// The anytime curves.
    pub anytime: Vec<AnytimePoint>,
    /// The paper's Table I.
    pub paper: Vec<PaperRow>,
}

/// The report of a set of rows.
pub fn report(params: &BenchParams, rows: &[RunRecord], anytime: &[AnytimeRow]) -> Report {
    let mut instances: Vec<(usize, TaskClass)> =
        rows.iter().map(|r| (r.instance, r.class)).collect();
    instances.sort_unstable();
    instances.dedup();
    let classified = params.strategies.contains(&Strategy::UNIFORM);
    let mut classes = vec![None];
    if classified {
        classes.push(Some(TaskClass::Simple));
        classes.push(Some(TaskClass::Complex));
    }
    let mut summaries = Vec::new();
    let mut ratios = Vec::new();
    for class in classes {
        let of_class: Vec<Summary> = params
            .strategies
            .iter()
            .map(|&s| summarize(rows, s, class))
            .collect();
        let find = |s: Strategy| of_class.iter().find(|x| x.strategy == s);
        // Every guided strategy against biased (the ablation arms too), and
        // biased and nn against uniform.
        let mut pairs: Vec<(Strategy, Strategy)> = params
            .strategies
            .iter()
            .filter(|&&s| s != Strategy::BIASED && s != Strategy::UNIFORM)
            .map(|&s| (s, Strategy::BIASED))
            .collect();
        pairs.push((Strategy::BIASED, Strategy::UNIFORM));
        pairs.push((Strategy::NN, Strategy::UNIFORM));
        for (a, b) in pairs {
            if let (Some(x), Some(y)) = (find(a), find(b)) {
                let mut q = ratio_of(x, y);
                (q.paired_median_ratio, q.pairs) = paired_ratio(rows, a, b, class);
                ratios.push(q);
            }
        }
        summaries.extend(of_class);
    }
    Report {
        params: params.clone(),
        instances: instances.len(),
        simple_instances: instances
            .iter()
            .filter(|i| i.1 == TaskClass::Simple)
            .count(),
        complex_instances: instances
            .iter()
            .filter(|i| i.1 == TaskClass::Complex)
            .count(),
        summaries,
        ratios,
        anytime: anytime_curve(anytime, &params.strategies),
        paper: PAPER_TABLE.to_vec(),
    }
}

fn num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "-".into()
    }
}

/// `mean / median`, or `-` without data.
fn pair(c: &Center, mean_digits: usize, median_digits: usize) -> String {
    if c.count == 0 {
        "-".into()
    } else {
        format!(
            "{} / {}",
            num(c.mean, mean_digits),
            num(c.median, median_digits)
        )
    }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "-".into(), |x| num(x, digits))
}

/// The Table I layout: per class and strategy, our means and medians beside
/// the paper's means, then the ratios.
pub fn table_text(r: &Report) -> String {
    let p = &r.params;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Table I, first feasible prefix: {} instances (seed {}), {} repeat(s), budget {} iterations, time cap {} s; \
simple = uniform within {} iterations ({} simple, {} complex). \
Ours: mean / median over the runs with a plan; paper: mean (Python, i7-13700K).",
        r.instances,
        p.seed,
        p.repeats,
        p.max_iterations,
        p.time_cap_seconds,
        p.simple_threshold,
        r.simple_instances,
        r.complex_instances
    );
    let _ = writeln!(
        t,
        "{:<8} {:<8} {:>9} {:>5} | {:>21} {:>9} | {:>15} {:>8} | {:>13} {:>6} | {:>15} {:>8} | {:>13}",
        "tasks",
        "method",
        "success",
        "valid",
        "T (s) mean / median",
        "paper T",
        "n mean / median",
        "paper n",
        "len mean / med",
        "paper",
        "m mean / median",
        "paper m",
        "len/opt mean/med"
    );
    for s in &r.summaries {
        let paper = paper_row(&s.class, s.strategy);
        let _ = writeln!(
            t,
            "{:<8} {:<8} {:>9} {:>5} | {:>21} {:>9} | {:>15} {:>8} | {:>13} {:>6} | {:>15} {:>8} | {:>13}",
            s.class,
            s.strategy.name(),
            format!("{}/{}", s.found, s.runs),
            s.valid,
            pair(&s.seconds, 5, 5),
            opt(paper.map(|p| p.seconds), 3),
            pair(&s.iterations, 1, 0),
            opt(paper.map(|p| p.iterations), 1),
            pair(&s.length, 3, 3),
            opt(paper.and_then(|p| p.length), 3),
            pair(&s.nodes, 1, 0),
            opt(paper.map(|p| p.nodes), 1),
            pair(&s.length_over_optimum, 3, 3),
        );
    }
    if !r.ratios.is_empty() {
        let _ = writeln!(
            t,
            "ratios (ours: of means / of medians / median of paired per-run ratios; paper: of means):"
        );
        for q in &r.ratios {
            let _ = writeln!(
                t,
                "  {:<8} {:>10}/{:<8} n {} / {} / {} ({} pairs) (paper {}), T {} / {} (paper {})",
                q.class,
                q.numerator.name(),
                q.denominator.name(),
                num(q.iterations_mean_ratio, 3),
                num(q.iterations_median_ratio, 3),
                opt(q.paired_median_ratio, 3),
                q.pairs,
                opt(q.paper_iterations_ratio, 3),
                num(q.seconds_mean_ratio, 4),
                num(q.seconds_median_ratio, 4),
                opt(q.paper_seconds_ratio, 4),
            );
        }
    }
    t
}
