//! `nngtl bench --ompl-log FILE`: the benchmark in OMPL's benchmark log
//! format (OMPL's `doc/markdown/benchmark.md`), which
//! `ompl_benchmark_statistics` loads into an SQLite database and Planner
//! Arena (plannerarena.org) plots.
//!
//! One experiment per benchmark. Each strategy gets a planner section named
//! after it, holding one run per `runs.csv` row, in that file's order
//! (instance, then repeat). Its properties are `time REAL` (the planner's
//! seconds plus the networks', the paper's T), `solved BOOLEAN`, `valid
//! BOOLEAN`, `iterations INTEGER` (the paper's n), `nodes INTEGER` (m),
//! `prefix cost REAL` (the first feasible prefix's length), `cost REAL`
//! (the plan's weighted total), `length over optimum REAL`, `suffix
//! iterations INTEGER`, `status ENUM` (the `stop` column), `instance
//! INTEGER`, `repeat INTEGER` and `seed INTEGER`.
//!
//! The anytime runs (`anytime.csv`) are runs of their own: a planner section
//! `<strategy>_anytime` per strategy that has them, one run per instance,
//! with progress properties `time REAL` (the planner's seconds so far),
//! `best cost REAL` (the cheapest prefix so far) and `iterations INTEGER`.
//! A value the run lacks is left empty, which the reader stores as NULL.
//! The runs' times are wall-clock figures; everything else is the
//! benchmark's, deterministic from its seed.

use std::fmt::Write as _;

use super::{AnytimeRow, BenchParams, RunRecord, StopKind};
use crate::sampling::Strategy;

/// The `status` enum's values, in the order of their codes.
const STATUS: [StopKind; 6] = [
    StopKind::Found,
    StopKind::Budget,
    StopKind::TimeCap,
    StopKind::TotalIterations,
    StopKind::Stopped,
    StopKind::Error,
];

/// The run properties of a strategy's section, in the order of a run's values.
const RUN_PROPERTIES: [&str; 13] = [
    "time REAL",
    "solved BOOLEAN",
    "valid BOOLEAN",
    "iterations INTEGER",
    "nodes INTEGER",
    "prefix cost REAL",
    "cost REAL",
    "length over optimum REAL",
    "suffix iterations INTEGER",
    "status ENUM",
    "instance INTEGER",
    "repeat INTEGER",
    "seed INTEGER",
];

/// Where and when the benchmark ran, for the log's header.
#[derive(Clone, Debug)]
pub struct Provenance {
    /// The machine's name.
    pub hostname: String,
    /// When the benchmark started, as `YYYY-MM-DD HH:MM:SS` (UTC).
    pub date: String,
    /// The wall-clock seconds of the whole benchmark.
    pub total_seconds: f64,
}

impl Provenance {
    /// This machine, now (the start), and the benchmark's total time.
    pub fn here(started: std::time::SystemTime, total_seconds: f64) -> Provenance {
        let hostname = std::fs::read_to_string("/etc/hostname")
            .ok()
            .map(|h| h.trim().to_string())
            .filter(|h| !h.is_empty())
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_else(|| "unknown".into());
        let secs = started
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        Provenance {
            hostname: one_token(&hostname),
            date: utc_date(secs),
            total_seconds,
        }
    }
}

/// A name the log's reader takes as one token (it splits on spaces).
fn one_token(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    if t.is_empty() { "unknown".into() } else { t }
}

/// `secs` since the epoch as `YYYY-MM-DD HH:MM:SS` (UTC; the proleptic
/// Gregorian calendar).
fn utc_date(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// A REAL value (empty when absent or not finite: NULL in the database).
fn real(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

/// A BOOLEAN value.
fn boolean(v: Option<bool>) -> String {
    v.map_or(String::new(), |b| u8::from(b).to_string())
}

/// One run's values, in [`RUN_PROPERTIES`]' order.
fn run_values(r: &RunRecord) -> [String; 13] {
    let status = STATUS
        .iter()
        .position(|k| *k == r.stop)
        .unwrap_or(STATUS.len() - 1);
    [
        real(Some(r.seconds + r.inference_seconds)),
        boolean(Some(r.found)),
        boolean(r.valid),
        r.iterations.to_string(),
        r.nodes.to_string(),
        real(r.found.then_some(r.length)),
        real(r.found.then_some(r.total_cost)),
        real(r.length_over_optimum),
        r.suffix_iterations.to_string(),
        status.to_string(),
        r.instance.to_string(),
        r.repeat.to_string(),
        r.seed.to_string(),
    ]
}

/// The benchmark as OMPL's benchmark log: the experiment's header, then a
/// planner section per strategy and one per strategy's anytime runs.
pub fn ompl_log(
    params: &BenchParams,
    runs: &[RunRecord],
    anytime: &[AnytimeRow],
    at: &Provenance,
) -> String {
    let mut out = String::new();
    let o = &mut out;
    let _ = writeln!(o, "nngtl version {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(
        o,
        "Experiment nngtl_bench_seed{}_instances{}",
        params.seed, params.instances
    );
    let _ = writeln!(o, "Running on {}", at.hostname);
    let _ = writeln!(o, "Starting at {}", at.date);
    let _ = writeln!(o, "<<<|");
    let _ = writeln!(o, "{}", setup(params).trim_end());
    let _ = writeln!(o, "|>>>");
    let _ = writeln!(o, "{} is the random seed", params.seed);
    let _ = writeln!(o, "{} seconds per run", params.time_cap_seconds);
    let _ = writeln!(o, "0 MB per run");
    let _ = writeln!(o, "{} runs per planner", params.instances * params.repeats);
    let _ = writeln!(o, "{} seconds spent to collect the data", at.total_seconds);
    let _ = writeln!(o, "1 enum types");
    let names: Vec<&str> = STATUS.iter().map(|k| k.name()).collect();
    let _ = writeln!(o, "status|{}", names.join("|"));
    let with_anytime: Vec<Strategy> = params
        .strategies
        .iter()
        .copied()
        .filter(|s| anytime.iter().any(|a| a.strategy == *s))
        .collect();
    let _ = writeln!(
        o,
        "{} planners",
        params.strategies.len() + with_anytime.len()
    );
    for &s in &params.strategies {
        let mine: Vec<&RunRecord> = runs.iter().filter(|r| r.strategy == s).collect();
        planner_runs(o, s, params, &mine);
    }
    for &s in &with_anytime {
        let mine: Vec<&AnytimeRow> = anytime.iter().filter(|a| a.strategy == s).collect();
        planner_anytime(o, s, params, &mine);
    }
    out
}

/// The experiment's setup: what was run, as `nngtl bench` was asked.
fn setup(params: &BenchParams) -> String {
    let strategies: Vec<&str> = params.strategies.iter().map(|s| s.name()).collect();
    let mut s = format!(
        "nngtl bench: TL-RRT* with {} sampling on {} generated instances (seed {}), {} repeat(s), \
         at most {} iterations per tree, first feasible prefix; anytime runs on {} instance(s) \
         of {} iterations\n",
        strategies.join(", "),
        params.instances,
        params.seed,
        params.repeats,
        params.max_iterations,
        params.anytime_instances,
        params.anytime_iterations
    );
    for a in params.assignments() {
        let _ = writeln!(s, "--set {a}");
    }
    s
}

/// The common properties of a strategy's sections.
fn common(o: &mut String, s: Strategy, params: &BenchParams, extra: &[String]) {
    let mut lines = vec![
        format!("strategy = {}", s.name()),
        format!("max_iterations = {}", params.max_iterations),
    ];
    lines.extend(extra.iter().cloned());
    let _ = writeln!(o, "{} common properties", lines.len());
    for l in lines {
        let _ = writeln!(o, "{l}");
    }
}

/// A strategy's section of the benchmark's runs.
fn planner_runs(o: &mut String, s: Strategy, params: &BenchParams, runs: &[&RunRecord]) {
    let _ = writeln!(o, "{}", s.name());
    common(o, s, params, &[format!("repeats = {}", params.repeats)]);
    let _ = writeln!(o, "{} properties for each run", RUN_PROPERTIES.len());
    for p in RUN_PROPERTIES {
        let _ = writeln!(o, "{p}");
    }
    let _ = writeln!(o, "{} runs", runs.len());
    for r in runs {
        for v in run_values(r) {
            let _ = write!(o, "{v}; ");
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o, ".");
}

/// A strategy's section of its anytime runs: one run per instance, the
/// curve as progress data.
fn planner_anytime(o: &mut String, s: Strategy, params: &BenchParams, rows: &[&AnytimeRow]) {
    let mut instances: Vec<usize> = rows.iter().map(|r| r.instance).collect();
    instances.dedup();
    let _ = writeln!(o, "{}_anytime", s.name());
    common(
        o,
        s,
        params,
        &[format!(
            "anytime_iterations = {}",
            params.anytime_iterations
        )],
    );
    let props = [
        "time REAL",
        "best cost REAL",
        "iterations INTEGER",
        "instance INTEGER",
    ];
    let _ = writeln!(o, "{} properties for each run", props.len());
    for p in props {
        let _ = writeln!(o, "{p}");
    }
    let _ = writeln!(o, "{} runs", instances.len());
    let of = |k: usize| rows.iter().filter(move |r| r.instance == k);
    for &k in &instances {
        let last = of(k).next_back();
        let _ = writeln!(
            o,
            "{}; {}; {}; {k}; ",
            real(last.and_then(|r| r.seconds)),
            real(last.and_then(|r| r.best_length)),
            last.map_or(String::new(), |r| r.iteration.to_string()),
        );
    }
    let _ = writeln!(o, "3 progress properties");
    for p in ["time REAL", "best cost REAL", "iterations INTEGER"] {
        let _ = writeln!(o, "{p}");
    }
    let _ = writeln!(o, "{} runs", instances.len());
    for &k in &instances {
        // The reader keys progress by (run, time): times strictly increase
        // (a sample timed equal to the one before, below the clock's
        // resolution, is placed a nanosecond after it).
        let mut before = f64::NEG_INFINITY;
        for r in of(k) {
            let t = r.seconds.map(|t| {
                let t = t.max(before + 1e-9);
                before = t;
                t
            });
            let _ = write!(o, "{},{},{},;", real(t), real(r.best_length), r.iteration);
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o, ".");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_utc_calendar_dates() {
        assert_eq!(utc_date(0), "1970-01-01 00:00:00");
        assert_eq!(utc_date(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(utc_date(1_798_105_230), "2026-12-24 09:40:30");
    }

    #[test]
    fn names_are_one_token() {
        assert_eq!(one_token("my host\tname"), "my_host_name");
        assert_eq!(one_token(""), "unknown");
    }
}
