//! `nngtl bench --maps DIR`: real maps benchmarked end to end (tasks placed
//! by the seed, plans checked, the same rows again, shards that add up),
//! and the maps that cannot run named in the report while the others run.

use std::path::{Path, PathBuf};

mod common;
use common::{fails_with, root, succeeded};

use nngtl::bench::csv::parse;

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("maps-{name}"), true)
}

/// A folder of maps: the shipped office (in a subfolder), a YAML that does
/// not parse, a map in colour, and a map too small for a region.
fn map_folder(d: &Path) -> PathBuf {
    let maps = d.join("maps");
    let office = maps.join("office");
    std::fs::create_dir_all(&office).expect("dir");
    for f in ["office.yaml", "office.pgm"] {
        std::fs::copy(root().join("maps").join(f), office.join(f)).expect("copy");
    }
    std::fs::write(
        maps.join("broken.yaml"),
        "image: [unclosed\nresolution: x\n",
    )
    .expect("write");
    image::RgbImage::from_pixel(8, 8, image::Rgb([10, 200, 30]))
        .save(maps.join("colour.png"))
        .expect("png");
    let yaml = |image: &str| {
        format!(
            "image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        )
    };
    std::fs::write(maps.join("colour.yaml"), yaml("colour.png")).expect("write");
    // 12 x 12 free cells of 5 cm: no room for a 0.6 m region.
    image::GrayImage::from_pixel(12, 12, image::Luma([254]))
        .save(maps.join("cupboard.png"))
        .expect("png");
    std::fs::write(maps.join("cupboard.yaml"), yaml("cupboard.png")).expect("write");
    maps
}

fn bench(maps: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "bench",
        "--maps",
        maps.to_str().expect("utf-8"),
        "--tasks",
        "2",
        "--strategies",
        "uniform,biased",
        "--max-iterations",
        "30000",
        "--seed",
        "3",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    common::nngtl(&args)
}

/// The rows of `maps.csv` without the columns that hold seconds.
fn rows_without_times(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("maps.csv")).expect("maps.csv");
    let rows = parse(&text).expect("csv");
    let head = rows[0].clone();
    let keep: Vec<usize> = (0..head.len())
        .filter(|&k| !head[k].ends_with("seconds"))
        .collect();
    rows.iter()
        .map(|r| keep.iter().map(|&k| r[k].clone()).collect())
        .collect()
}

#[test]
fn maps_are_benchmarked_and_the_ones_that_cannot_run_are_named() {
    let d = tmp("run");
    let maps = map_folder(&d);
    let out = d.join("out");
    let o = bench(&maps, &out, &["--threads", "2"]);
    succeeded(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Three maps fail, each named with why; the office runs.
    for (file, why) in [
        ("broken.yaml", "broken.yaml"),
        ("colour.yaml", "8-bit grey"),
        ("cupboard.yaml", "no room for the regions"),
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with("map failed") && l.contains(file))
            .unwrap_or_else(|| panic!("{file} not reported:\n{stdout}\n{stderr}"));
        assert!(line.contains(why), "{line}");
    }
    assert!(stdout.contains("3 map(s) failed"), "{stdout}");
    let rows = rows_without_times(&out);
    let head = &rows[0];
    let col = |name: &str| head.iter().position(|h| h == name).expect(name);
    // 1 map x 2 tasks x 2 strategies x 1 repeat.
    assert_eq!(rows.len() - 1, 4, "{rows:?}");
    for r in &rows[1..] {
        assert_eq!(r[col("map")], "office/office");
        assert_eq!(r[col("found")], "true", "{r:?}");
        assert_eq!(r[col("valid")], "true", "{r:?}");
        assert_eq!(r[col("clear_of_cells")], "true", "{r:?}");
        assert!(
            !r[col("optimum")].is_empty(),
            "the office's optimum is affordable"
        );
        // The guide `auto` chose: the graph on a map of few corners; none
        // for uniform.
        let guide = if r[col("strategy")] == "biased" {
            "graph"
        } else {
            ""
        };
        assert_eq!(r[col("guide")], guide, "{r:?}");
    }
    // Each task was written as a scenario that plans and checks again, and
    // that names its map (drawn under the workspace in recordings).
    let task = out.join("maps/office/office/task-0.toml");
    let text = std::fs::read_to_string(&task).expect("task scenario");
    assert!(text.contains("map = "), "{text}");
    let sc = nngtl::problem::Scenario::load(&task).expect("task loads");
    let map = sc.map_path().expect("map key");
    assert!(map.is_file(), "{}", map.display());
    let plan = d.join("plan.json");
    succeeded(&common::nngtl([
        "plan",
        task.to_str().unwrap(),
        "--strategy",
        "biased",
        "--plan-out",
        plan.to_str().unwrap(),
        "--quiet",
    ]));
    succeeded(&common::nngtl([
        "check",
        task.to_str().unwrap(),
        plan.to_str().unwrap(),
    ]));
    // Same seed, same rows (one thread now); two shards hold them all.
    let again = d.join("again");
    succeeded(&bench(&maps, &again, &["--threads", "1"]));
    assert_eq!(rows_without_times(&again), rows);
    let mut shards = Vec::new();
    for s in ["1/2", "2/2"] {
        let o = d.join(format!("shard{}", &s[..1]));
        succeeded(&bench(&maps, &o, &["--shard", s]));
        assert!(
            rows_without_times(&o).len() < rows.len(),
            "{s} holds a part"
        );
        shards.push(o);
    }
    // `bench merge` of the shards gives the unsharded rows, in its order.
    let merged = d.join("merged");
    let o = succeeded(&common::nngtl([
        "bench",
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]));
    assert!(o.contains("3 map(s) failed"), "{o}");
    assert_eq!(rows_without_times(&merged), rows);
    // A shard twice is refused, naming the run.
    let o = common::nngtl([
        "bench",
        "merge",
        shards[0].to_str().unwrap(),
        shards[0].to_str().unwrap(),
        "--out",
        d.join("twice").to_str().unwrap(),
    ]);
    fails_with(&o, &["shard 1/2 is in another directory too"]);
    // A shard missing is refused too.
    let o = common::nngtl([
        "bench",
        "merge",
        shards[0].to_str().unwrap(),
        "--out",
        d.join("half").to_str().unwrap(),
    ]);
    fails_with(&o, &["shard 2/2 is missing"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_folder_without_maps_is_refused_by_name() {
    let d = tmp("empty");
    let o = bench(&d, &d.join("out"), &[]);
    fails_with(&o, &[d.to_str().unwrap(), "no map YAML files"]);
    let missing = d.join("nowhere");
    let o = bench(&missing, &d.join("out"), &[]);
    fails_with(&o, &["nowhere"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// The grid guide plans the shipped office validly, the same plan for the
/// same seed, and `--guide grid` is what the run used (a different plan
/// from the exact graph's on this map).
#[test]
fn the_grid_guide_plans_validly_and_deterministically() {
    let d = tmp("grid");
    let plan = |guide: &str, name: &str| {
        let out = d.join(name);
        succeeded(&common::nngtl([
            "plan",
            "scenarios/office.toml",
            "--strategy",
            "biased",
            "--seed",
            "4",
            "--guide",
            guide,
            "--plan-out",
            out.to_str().unwrap(),
            "--quiet",
        ]));
        succeeded(&common::nngtl([
            "check",
            "scenarios/office.toml",
            out.to_str().unwrap(),
        ]));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        (v["prefix"].clone(), v["suffix"].clone())
    };
    let a = plan("grid", "a.json");
    assert_eq!(a, plan("grid", "b.json"), "same seed, same plan");
    assert_ne!(a, plan("graph", "c.json"), "the grid guide was used");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--set` reaches every run of `bench --maps` (it was once read only by the
/// Table I benchmark): a setting that changes biased's draws changes its
/// rows, the same setting twice gives the same rows, and a key no strategy
/// has is refused by name before any run.
#[test]
fn settings_reach_the_map_runs() {
    let d = tmp("set");
    let maps = d.join("maps");
    std::fs::create_dir_all(&maps).expect("dir");
    for f in ["office.yaml", "office.pgm"] {
        std::fs::copy(root().join("maps").join(f), maps.join(f)).expect("copy");
    }
    let run = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec!["--repeats", "1"];
        args.extend_from_slice(extra);
        succeeded(&bench(&maps, &out, &args));
        rows_without_times(&out)
    };
    let plain = run("plain", &[]);
    let aimed = run("aimed", &["--set", "biased.y_rand=0.2"]);
    assert_ne!(plain, aimed, "--set biased.y_rand changed the draws");
    assert_eq!(aimed, run("again", &["--set", "biased.y_rand=0.2"]));
    // The guide asked for is the guide the rows say was used.
    let grid = run("grid", &["--set", "biased.guide=grid"]);
    let col = grid[0].iter().position(|h| h == "guide").expect("guide");
    let strategy = grid[0]
        .iter()
        .position(|h| h == "strategy")
        .expect("strategy");
    for r in &grid[1..] {
        let want = if r[strategy] == "biased" { "grid" } else { "" };
        assert_eq!(r[col], want, "{r:?}");
    }
    let bad = bench(&maps, &d.join("bad"), &["--set", "biased.no_such_key=1"]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("no_such_key"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
