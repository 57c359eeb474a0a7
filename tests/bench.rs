//! `nngtl bench`: a small benchmark end to end (the documented CSV columns,
//! the Table I layout, classes), shards merged into the unsharded result byte
//! for byte apart from times (by hand and through the Slurm script), results
//! independent of the thread count, the time cap recorded, training instances
//! refused, and the errors of `bench merge`.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{fails_with, root, succeeded};

use nngtl::bench::csv::{ANYTIME_COLUMNS, RUN_COLUMNS, parse};

/// Runs the CLI; `ok` says whether it must succeed (a failure must also
/// exit non-zero without a panic): both streams are printed when not.
fn nngtl(args: &[&str], ok: bool) -> Output {
    let out = common::nngtl(args);
    if ok {
        succeeded(&out);
    } else {
        fails_with(&out, &[]);
    }
    out
}

/// `nngtl bench merge DIRS... --out OUT`.
fn merge(dirs: &[&Path], out: &Path, ok: bool) -> Output {
    let mut args = vec!["bench", "merge"];
    args.extend(dirs.iter().map(|d| d.to_str().expect("utf-8 path")));
    args.extend(["--out", out.to_str().expect("utf-8 path")]);
    nngtl(&args, ok)
}

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("bench-{name}"), false)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The small benchmark every test runs (model-free, so it needs no networks).
const SMALL: [&str; 12] = [
    "bench",
    "--instances",
    "5",
    "--seed",
    "913",
    "--strategies",
    "uniform,biased",
    "--max-iterations",
    "3000",
    "--anytime-instances",
    "2",
    "--simple-threshold=300",
];

fn small(out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = SMALL.to_vec();
    if !extra.contains(&"--anytime-iterations") {
        args.extend_from_slice(&["--anytime-iterations", "200"]);
    }
    args.push("--out");
    let o = out.to_str().expect("utf-8 path");
    args.push(o);
    args.extend_from_slice(extra);
    nngtl(&args, true)
}

/// `runs.csv` without its time columns.
fn runs_without_times(dir: &Path) -> Vec<Vec<String>> {
    let rows = parse(&read(&dir.join("runs.csv"))).expect("csv");
    let time_cols: Vec<usize> = RUN_COLUMNS
        .iter()
        .enumerate()
        .filter(|(_, c)| c.0.contains("seconds"))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(time_cols.len(), 2, "seconds and inference_seconds");
    rows.into_iter()
        .map(|r| {
            r.into_iter()
                .enumerate()
                .filter(|(k, _)| !time_cols.contains(k))
                .map(|(_, f)| f)
                .collect()
        })
        .collect()
}

/// `summary.json` with every time (a key holding `seconds`) removed.
fn summary_without_times(dir: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| !k.contains("seconds"));
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).expect("summary.json");
    strip(&mut v);
    v
}

fn assert_same_result(a: &Path, b: &Path) {
    assert_eq!(runs_without_times(a), runs_without_times(b), "runs.csv");
    assert_eq!(
        read(&a.join("anytime.csv")),
        read(&b.join("anytime.csv")),
        "anytime.csv"
    );
    assert_eq!(
        summary_without_times(a),
        summary_without_times(b),
        "summary.json"
    );
    assert_eq!(
        read(&a.join("bench.json")),
        read(&b.join("bench.json")),
        "bench.json"
    );
    for plot in ["iterations.svg", "length-over-optimum.svg", "anytime.svg"] {
        assert_eq!(read(&a.join(plot)), read(&b.join(plot)), "{plot}");
    }
}

/// The column names of a `| column | meaning |` table under `heading` in docs/benchmark.md.
fn documented_columns(heading: &str) -> Vec<String> {
    let doc = read(&root().join("docs/benchmark.md"));
    let at = doc
        .find(heading)
        .unwrap_or_else(|| panic!("docs/benchmark.md has no '{heading}'"));
    doc[at..]
        .lines()
        .skip_while(|l| !l.starts_with("| column"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.split('|')
                .nth(1)
                .unwrap_or("")
                .trim()
                .trim_matches('`')
                .to_string()
        })
        .collect()
}

#[test]
fn small_bench_writes_the_documented_outputs() {
    let out = tmp("small");
    let o = small(&out, &["--threads", "2"]);
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    // The Table I layout with the paper's numbers beside ours.
    assert!(stdout.contains("Table I"), "{stdout}");
    assert!(stdout.contains("paper T"), "{stdout}");
    for f in nngtl::bench::OUTPUT_FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The CSV header is the documented column list, in order.
    let rows = parse(&read(&out.join("runs.csv"))).expect("runs.csv parses");
    let header: Vec<&str> = rows[0].iter().map(String::as_str).collect();
    let names: Vec<&str> = RUN_COLUMNS.iter().map(|c| c.0).collect();
    assert_eq!(header, names);
    assert_eq!(documented_columns("### runs.csv"), names);
    let any_names: Vec<&str> = ANYTIME_COLUMNS.iter().map(|c| c.0).collect();
    assert_eq!(documented_columns("### anytime.csv"), any_names);
    // One row per instance and strategy, in the canonical order.
    assert_eq!(rows.len() - 1, 5 * 2);
    let col = |name: &str| names.iter().position(|c| *c == name).expect("column");
    for (k, r) in rows[1..].iter().enumerate() {
        assert_eq!(r[col("instance")], (k / 2).to_string());
        assert_eq!(r[col("strategy")], ["uniform", "biased"][k % 2]);
        // Every plan found passes check; a run without a plan says why.
        match r[col("found")].as_str() {
            "true" => {
                assert_eq!(r[col("valid")], "true", "{r:?}");
                assert_eq!(r[col("stop")], "found");
                let len: f64 = r[col("length")].parse().expect("length");
                let opt: f64 = r[col("optimum")].parse().expect("optimum");
                // The optimum is a lower bound of every plan (up to its resolution).
                assert!(len >= opt - 1e-6, "{r:?}");
            }
            _ => {
                assert_ne!(r[col("stop")], "found");
                assert!(!r[col("error")].is_empty(), "{r:?}");
            }
        }
    }
    // Classes follow uniform's iterations against the threshold (300).
    for pair in rows[1..].chunks(2) {
        let uni = &pair[0];
        let simple =
            uni[col("found")] == "true" && uni[col("iterations")].parse::<u64>().expect("n") <= 300;
        let want = if simple { "simple" } else { "complex" };
        assert_eq!(uni[col("class")], want, "{uni:?}");
        assert_eq!(pair[1][col("class")], want, "both rows of an instance");
    }
    // The summary counts what the rows say.
    let s: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).expect("summary");
    let all_biased = s["summaries"]
        .as_array()
        .expect("summaries")
        .iter()
        .find(|x| x["class"] == "all" && x["strategy"] == "biased")
        .expect("all/biased");
    let found = rows[1..]
        .iter()
        .filter(|r| r[col("strategy")] == "biased" && r[col("found")] == "true")
        .count();
    assert_eq!(all_biased["found"].as_u64(), Some(found as u64));
    assert_eq!(s["paper"].as_array().map(Vec::len), Some(6));
    // The anytime curve never gets worse as iterations go on.
    let any = parse(&read(&out.join("anytime.csv"))).expect("anytime.csv");
    assert!(any.len() > 1);
    for w in any[1..].windows(2) {
        if w[0][0] == w[1][0] && w[0][1] == w[1][1] && !w[0][3].is_empty() {
            let (a, b): (f64, f64) = (
                w[0][3].parse().expect("best"),
                w[1][3].parse().expect("best"),
            );
            assert!(b <= a + 1e-12, "{w:?}");
        }
    }
}

#[test]
fn shards_merge_into_the_unsharded_result_whatever_the_threads() {
    let whole = tmp("whole");
    small(&whole, &["--threads", "2"]);
    let s1 = tmp("shard1");
    let s2 = tmp("shard2");
    small(&s1, &["--shard", "1/2", "--threads", "1"]);
    small(&s2, &["--shard", "2/2", "--threads", "1"]);
    let merged = tmp("merged");
    merge(&[&s1, &s2], &merged, true);
    assert_same_result(&whole, &merged);
    // The shards hold their own instances only.
    let r1 = parse(&read(&s1.join("runs.csv"))).expect("csv");
    assert!(
        r1[1..]
            .iter()
            .all(|r| r[0].parse::<usize>().expect("k") % 2 == 0)
    );

    // Errors name the directory or file and exit non-zero.
    let e = merge(&[&s1], &merged, false);
    assert!(stderr(&e).contains("2/2 missing"), "{}", stderr(&e));
    let e = merge(&[&s1, &s1], &merged, false);
    assert!(stderr(&e).contains("is also in"), "{}", stderr(&e));
    let e = merge(&[&whole], &merged, false);
    assert!(stderr(&e).contains("not a shard"), "{}", stderr(&e));
    // A corrupt runs.csv: the file and the line.
    let broken = tmp("broken");
    std::fs::create_dir_all(&broken).expect("mkdir");
    for f in ["bench.json", "anytime.csv"] {
        std::fs::copy(s2.join(f), broken.join(f)).expect("copy");
    }
    let text = read(&s2.join("runs.csv"));
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1] = "1,bench-913-0001,F l1";
    std::fs::write(broken.join("runs.csv"), lines.join("\n")).expect("write");
    let e = merge(&[&s1, &broken], &merged, false);
    let msg = stderr(&e);
    assert!(
        msg.contains("runs.csv: line 2: 3 fields, expected 21"),
        "{msg}"
    );
    assert!(!msg.contains("panicked"), "{msg}");
    // Shards of another benchmark do not mix.
    let other = tmp("other");
    let mut args: Vec<&str> = SMALL.to_vec();
    args[4] = "914";
    args.extend_from_slice(&["--anytime-iterations", "200", "--shard", "2/2", "--out"]);
    args.push(other.to_str().expect("p"));
    nngtl(&args, true);
    let e = merge(&[&s1, &other], &merged, false);
    assert!(stderr(&e).contains("other parameters"), "{}", stderr(&e));
}

#[test]
fn cluster_slurm_shard_loop() {
    // The Slurm array script run for each task id, then the merge script:
    // what a cluster does, here in a loop.
    let base = tmp("slurm");
    let args = "--instances 5 --seed 913 --strategies uniform,biased --max-iterations 3000 \
                --anytime-instances 2 --simple-threshold=300 --anytime-iterations 200";
    for i in 1..=3 {
        let st = Command::new("bash")
            .arg(root().join("docs/cluster/bench.slurm"))
            .current_dir(root())
            .env("NNGTL", env!("CARGO_BIN_EXE_nngtl"))
            .env("BENCH_OUT", &base)
            .env("BENCH_ARGS", args)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .expect("bash");
        assert!(st.status.success(), "shard {i}: {}", stderr(&st));
    }
    let st = Command::new("bash")
        .arg(root().join("docs/cluster/merge.slurm"))
        .current_dir(root())
        .env("NNGTL", env!("CARGO_BIN_EXE_nngtl"))
        .env("BENCH_OUT", &base)
        .output()
        .expect("bash");
    assert!(st.status.success(), "merge: {}", stderr(&st));
    let whole = tmp("slurm-whole");
    small(&whole, &[]);
    assert_same_result(&whole, &base.join("merged"));
    // Outside an array job the script refuses to guess its shard.
    let o = Command::new("bash")
        .arg(root().join("docs/cluster/bench.slurm"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env("NNGTL", env!("CARGO_BIN_EXE_nngtl"))
        .output()
        .expect("bash");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not an array task"), "{}", stderr(&o));
}

#[test]
fn time_cap_is_recorded_not_silent() {
    let out = tmp("cap");
    let o = small(
        &out,
        &["--time-cap", "0.000001", "--anytime-iterations", "0"],
    );
    let rows = parse(&read(&out.join("runs.csv"))).expect("csv");
    let names: Vec<&str> = RUN_COLUMNS.iter().map(|c| c.0).collect();
    let col = |name: &str| names.iter().position(|c| *c == name).expect("column");
    // Runs met at their root finish before any iteration; every other run hits the cap.
    let capped: Vec<&Vec<String>> = rows[1..]
        .iter()
        .filter(|r| r[col("stop")] == "time-cap")
        .collect();
    assert!(!capped.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    for r in &capped {
        assert_eq!(r[col("found")], "false");
        assert!(
            r[col("error")].contains("time cap of 0.000001 s reached"),
            "{r:?}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).expect("summary");
    let total: u64 = s["summaries"]
        .as_array()
        .expect("summaries")
        .iter()
        .filter(|x| x["class"] == "all")
        .map(|x| x["time_capped"].as_u64().unwrap_or(0))
        .sum();
    assert_eq!(total, capped.len() as u64);
}

#[test]
fn training_instances_are_refused() {
    // A models directory whose training seeds include instance 3 of seed 913.
    let models = tmp("models");
    std::fs::create_dir_all(&models).expect("mkdir");
    let seed = nngtl::bench::instance(913, 3, 0.5)
        .expect("instance 3")
        .seed;
    std::fs::write(
        models.join(nngtl::bench::TRAINING_SEEDS_FILE),
        format!("# test\n1\n{seed}\n"),
    )
    .expect("write");
    let out = tmp("refused");
    let m = models.to_str().expect("p");
    let o = common::nngtl([
        "bench",
        "--instances",
        "5",
        "--seed",
        "913",
        "--strategies",
        "uniform",
        "--models",
        m,
        "--out",
        out.to_str().expect("p"),
    ]);
    // The library's message, and the CLI's hint.
    fails_with(
        &o,
        &[
            "instance 3 of seed 913",
            "training-seeds.txt",
            "choose another --seed",
        ],
    );
    assert!(!out.join("runs.csv").exists(), "nothing written");
    // The shipped list: the benchmark's documented seed is unseen.
    let (seeds, _) =
        nngtl::bench::training_seeds(&nngtl::nn::ModelSource::Dir(root().join("models")))
            .expect("readable")
            .expect("models/ lists its training seeds");
    assert_eq!(
        seeds.len(),
        24_000,
        "12,000 published instances and 12,000 floor plans"
    );
    // The embedded list is the same file.
    let (embedded, _) = nngtl::bench::training_seeds(&nngtl::nn::ModelSource::Shipped)
        .expect("readable")
        .expect("embedded");
    assert_eq!(embedded, seeds);
    let inst: Vec<nngtl::bench::Instance> = (0..240)
        .map(|k| nngtl::bench::instance(4242, k, 0.5).expect("instance"))
        .collect();
    nngtl::bench::check_unseen(&inst, 4242, &seeds, Path::new("models/training-seeds.txt"))
        .expect("seed 4242 is unseen");
    let other: Vec<nngtl::bench::Instance> = (0..240)
        .map(|k| nngtl::bench::instance(777, k, 0.5).expect("instance"))
        .collect();
    nngtl::bench::check_unseen(&other, 777, &seeds, Path::new("models/training-seeds.txt"))
        .expect("seed 777 (the ablation's second instance set) is unseen");
    // And the data set's own seed would not be.
    let train: Vec<nngtl::bench::Instance> = (0..3)
        .map(|k| nngtl::bench::Instance {
            index: k,
            seed: seeds[k],
            ..inst[0].clone()
        })
        .collect();
    assert!(nngtl::bench::check_unseen(&train, 1, &seeds, Path::new("x")).is_err());
}

#[test]
fn bad_bench_options_are_refused() {
    for (args, says) in [
        (vec!["bench", "--instances", "0"], "--instances"),
        (vec!["bench", "--repeats", "0"], "--repeats"),
        (vec!["bench", "--time-cap=-1"], "--time-cap"),
        (vec!["bench", "--shard", "3/2"], "shard"),
        (
            vec!["bench", "--strategies", "uniform,fast"],
            "invalid value 'fast' for '--strategies",
        ),
        (
            vec!["bench", "--strategies", "biased,biased"],
            "biased is listed twice",
        ),
        (
            vec!["bench", "--tree-sizes", "1000,many"],
            "invalid value 'many' for '--tree-sizes",
        ),
        (
            vec!["bench", "--shard", "1/2", "--tree-sizes", "1000"],
            "not sharded",
        ),
    ] {
        let o = nngtl(&args, false);
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// `--neighbours` and `--p-region` reach the anytime runs as well as the
/// runs (the anytime runs once read the instance's own `[planner]` table):
/// with the k nearest the refining prefix trees of the anytime curves
/// change while the first plans stay the radius rule's; the region draw
/// changes both.
#[test]
fn bench_overrides_reach_the_anytime_runs() {
    // The small bench with 2,000 anytime iterations and `extra`, into `name`.
    let bench = |name: &str, extra: &[&str]| {
        let dir = tmp(name);
        let mut args = vec!["--anytime-iterations", "2000"];
        args.extend_from_slice(extra);
        small(&dir, &args);
        dir
    };
    let anytime = |dir: &Path| read(&dir.join("anytime.csv"));
    let base = bench("anytime-radius", &[]);
    let knn = bench("anytime-knn", &["--neighbours", "k-nearest"]);
    let region = bench("anytime-region", &["--p-region", "0.5"]);
    assert_ne!(
        anytime(&base),
        anytime(&knn),
        "k-nearest changes the anytime curves"
    );
    assert_eq!(
        runs_without_times(&base),
        runs_without_times(&knn),
        "the same first plans"
    );
    assert_ne!(
        anytime(&base),
        anytime(&region),
        "the region draw changes the anytime curves"
    );
}
