//! `nngtl bench --ompl-log FILE`, read by OMPL's own reader:
//! `ompl_benchmark_statistics` (Debian's `ompl-demos`; `.ci/run` unpacks it
//! and names it in `$OMPL_BENCHMARK_STATISTICS`) loads the log into an
//! SQLite database whose `runs` and `progress` tables hold every run of
//! `runs.csv` and every point of `anytime.csv`, value for value.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{fails_with, succeeded};

use nngtl::bench::csv::parse;

/// OMPL's reader: `$OMPL_BENCHMARK_STATISTICS`, else on the PATH's usual
/// place. Where neither is, the test says so and passes only when
/// `$NNGTL_REQUIRE_OMPL` is unset (CI sets it).
fn reader() -> Option<PathBuf> {
    let found = std::env::var_os("OMPL_BENCHMARK_STATISTICS")
        .map(PathBuf::from)
        .or_else(|| Some(PathBuf::from("/usr/bin/ompl_benchmark_statistics")))
        .filter(|p| p.exists());
    if found.is_none() {
        assert!(
            std::env::var_os("NNGTL_REQUIRE_OMPL").is_none(),
            "ompl_benchmark_statistics not found (set OMPL_BENCHMARK_STATISTICS; .ci/run unpacks Debian's ompl-demos)"
        );
        eprintln!("skipped: ompl_benchmark_statistics not found (Debian's ompl-demos)");
    }
    found
}

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("ompl-{name}"), true)
}

/// The database's tables as JSON: `runs` and `progress` joined to their
/// planner's name, in insertion order.
fn tables(db: &Path) -> serde_json::Value {
    let script = r#"
import json, sqlite3, sys
c = sqlite3.connect(sys.argv[1])
c.row_factory = sqlite3.Row
runs = [dict(r) for r in c.execute(
    "SELECT plannerConfigs.name AS planner, runs.* FROM runs JOIN plannerConfigs "
    "ON runs.plannerid = plannerConfigs.id ORDER BY runs.id")]
progress = [dict(r) for r in c.execute(
    "SELECT plannerConfigs.name AS planner, runs.instance AS run_instance, progress.* "
    "FROM progress JOIN runs ON progress.runid = runs.id "
    "JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id ORDER BY progress.runid, progress.time")]
enums = [dict(r) for r in c.execute("SELECT * FROM enums ORDER BY value")]
experiments = [dict(r) for r in c.execute("SELECT * FROM experiments")]
print(json.dumps({"runs": runs, "progress": progress, "enums": enums, "experiments": experiments}))
"#;
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(db)
        .output()
        .expect("python3 runs");
    let text = succeeded(&out);
    serde_json::from_str(&text).expect("JSON")
}

fn csv_rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).expect("csv");
    let rows = parse(&text).expect("csv parses");
    let header = rows[0].clone();
    rows[1..]
        .iter()
        .map(|r| header.iter().cloned().zip(r.iter().cloned()).collect())
        .collect()
}

fn num(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => s.parse().ok(),
        _ => None,
    }
}

fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
        (None, None) => true,
        _ => false,
    }
}

#[test]
fn the_ompl_log_loads_into_a_database_whose_runs_are_runs_csv() {
    let Some(reader) = reader() else { return };
    let dir = tmp("log");
    let (out, log, db) = (
        dir.join("bench"),
        dir.join("bench.log"),
        dir.join("bench.db"),
    );
    succeeded(&common::nngtl([
        "bench",
        "--instances",
        "5",
        "--seed",
        "913",
        "--strategies",
        "uniform,biased",
        "--repeats",
        "2",
        "--max-iterations",
        "3000",
        "--anytime-instances",
        "2",
        "--anytime-iterations",
        "200",
        "--simple-threshold=300",
        "--out",
        out.to_str().expect("utf-8"),
        "--ompl-log",
        log.to_str().expect("utf-8"),
    ]));
    let loaded = Command::new("python3")
        .arg(&reader)
        .arg(&log)
        .arg("-d")
        .arg(&db)
        .output()
        .expect("ompl_benchmark_statistics runs");
    let said = succeeded(&loaded);
    assert!(said.contains("Parsing data for biased_anytime"), "{said}");
    let t = tables(&db);
    assert_eq!(t["experiments"].as_array().map(Vec::len), Some(1));
    assert_eq!(t["experiments"][0]["seed"], "913");
    let status: Vec<String> = t["enums"]
        .as_array()
        .expect("enums")
        .iter()
        .map(|e| e["description"].as_str().unwrap_or_default().to_string())
        .collect();
    assert_eq!(
        status,
        [
            "found",
            "budget",
            "time-cap",
            "total-iterations",
            "stopped",
            "error"
        ]
    );

    // Every run of runs.csv, in its order within each strategy, value for value.
    let csv = csv_rows(&out.join("runs.csv"));
    let runs: Vec<&serde_json::Value> = t["runs"]
        .as_array()
        .expect("runs")
        .iter()
        .filter(|r| {
            !r["planner"]
                .as_str()
                .unwrap_or_default()
                .ends_with("_anytime")
        })
        .collect();
    assert_eq!(runs.len(), csv.len(), "one run per runs.csv row");
    assert_eq!(csv.len(), 20);
    for s in ["uniform", "biased"] {
        let want: Vec<_> = csv.iter().filter(|r| r["strategy"] == s).collect();
        let got: Vec<_> = runs.iter().filter(|r| r["planner"] == s).collect();
        assert_eq!(want.len(), got.len(), "{s}");
        for (w, g) in want.iter().zip(&got) {
            let f = |k: &str| w[k].parse::<f64>().ok();
            let found = w["found"] == "true";
            assert_eq!(
                num(&g["solved"]),
                Some(if found { 1.0 } else { 0.0 }),
                "{g}"
            );
            for (col, key) in [
                ("iterations", "iterations"),
                ("nodes", "nodes"),
                ("suffix_iterations", "suffix_iterations"),
                ("instance", "instance"),
                ("repeat", "repeat"),
                ("seed", "seed"),
                ("length_over_optimum", "length_over_optimum"),
            ] {
                assert!(
                    close(num(&g[col]), f(key)),
                    "{s} {col}: {} vs {:?}",
                    g[col],
                    f(key)
                );
            }
            let t_csv = f("seconds").zip(f("inference_seconds")).map(|(a, b)| a + b);
            assert!(
                close(num(&g["time"]), t_csv),
                "{s} time: {} vs {t_csv:?}",
                g["time"]
            );
            let (length, cost) = if found {
                (f("length"), f("total_cost"))
            } else {
                (None, None)
            };
            assert!(close(num(&g["prefix_cost"]), length), "{s} prefix cost");
            assert!(close(num(&g["cost"]), cost), "{s} cost");
            let valid = match w["valid"].as_str() {
                "true" => Some(1.0),
                "false" => Some(0.0),
                _ => None,
            };
            assert!(close(num(&g["valid"]), valid), "{s} valid");
            let code = num(&g["status"]).expect("a status") as usize;
            assert_eq!(status[code], w["stop"], "{s} status");
        }
    }

    // Every anytime point, as progress of its strategy's anytime run.
    let anytime = csv_rows(&out.join("anytime.csv"));
    let progress = t["progress"].as_array().expect("progress");
    assert_eq!(
        progress.len(),
        anytime.len(),
        "one progress row per anytime point"
    );
    assert!(!anytime.is_empty());
    for s in ["uniform", "biased"] {
        let want: Vec<_> = anytime.iter().filter(|r| r["strategy"] == s).collect();
        let got: Vec<_> = progress
            .iter()
            .filter(|p| p["planner"] == format!("{s}_anytime").as_str())
            .collect();
        assert_eq!(want.len(), got.len(), "{s}");
        for (w, g) in want.iter().zip(&got) {
            assert!(close(num(&g["iterations"]), w["iteration"].parse().ok()));
            assert!(close(num(&g["best_cost"]), w["best_length"].parse().ok()));
            assert!(close(num(&g["run_instance"]), w["instance"].parse().ok()));
            assert!(num(&g["time"]).is_some_and(|t| t > 0.0), "{g}");
        }
    }
}

#[test]
fn ompl_log_refuses_maps_and_an_unwritable_file() {
    fails_with(
        &common::nngtl(["bench", "--maps", "maps/public", "--ompl-log", "x.log"]),
        &["--ompl-log", "--maps"],
    );
    let dir = tmp("bad");
    let log = dir.join("no-such-folder").join("x.log");
    fails_with(
        &common::nngtl([
            "bench",
            "--instances",
            "1",
            "--strategies",
            "uniform",
            "--anytime-instances",
            "0",
            "--out",
            dir.join("out").to_str().expect("utf-8"),
            "--ompl-log",
            log.to_str().expect("utf-8"),
        ]),
        &[log.to_str().expect("utf-8"), "cannot write"],
    );
}
