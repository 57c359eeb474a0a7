//! `nngtl dataset` and the network encodings: values by hand on the case
//! study, shards read back, determinism across threads and restarts, and the
//! errors for bad parameters and directories.

use std::path::{Path, PathBuf};

use nngtl::nn::dataset::read_instance;
use nngtl::nn::encode::{self, GRID, MAX_NODES, NODE_FEATURES};
use nngtl::problem::Scenario;
use nngtl::problem::problem_of;
use nngtl::workspace::Point;

mod common;
use common::{fails_with, nngtl, root, succeeded};

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("dataset-{name}"), false)
}

fn case_study() -> nngtl::problem::Problem {
    let sc = Scenario::load(&root().join("scenarios/case_study.toml")).expect("scenario");
    problem_of(&sc, None).expect("problem")
}

#[test]
fn map_encoding_of_the_case_study_by_hand() {
    let p = case_study();
    let map = encode::encode_map(&p, &p.workspace.start).expect("fits");
    let plane = GRID * GRID;
    assert_eq!(map.len(), 8 * plane);
    let at = |c: usize, row: usize, col: usize| map[c * plane + row * GRID + col];
    // Start (0.1, 0.1): column floor(0.1 * 200) = 20, row floor(0.9 * 200) = 180.
    assert_eq!(at(0, 180, 20), -1);
    assert_eq!(map[..plane].iter().filter(|&&v| v == -1).count(), 1);
    // The obstacle [0.4, 0.55] x [0, 0.3]: the cell of (0.45, 0.1).
    assert_eq!(at(0, 180, 90), 1);
    // l1 [0.82, 0.9] x [0.72, 0.8] is proposition 0 of the automaton: channel 1.
    assert_eq!(p.automaton.buchi().props, vec!["l1", "l2", "l3"]);
    assert_eq!(at(1, 48, 172), 1);
    assert_eq!(at(2, 48, 172), 0);
    // 0.08 x 0.08 = 16 x 16 cells (centres strictly inside or on the edge).
    let l1_cells = map[plane..2 * plane].iter().filter(|&&v| v == 1).count();
    assert_eq!(l1_cells, 16 * 16);
    // Propositions 4..7 are not used: their channels stay empty.
    assert!(map[4 * plane..].iter().all(|&v| v == 0));
    // Another root moves only the start cell.
    let m2 = encode::encode_map(&p, &Point::new(0.95, 0.05)).expect("fits");
    assert_eq!(m2[190 * GRID + 190], -1);
    assert_eq!(m2[180 * GRID + 20], 0, "the first start cell is free again");
}

#[test]
fn graph_encoding_of_the_case_study_by_hand() {
    let p = case_study();
    let g = encode::encode_automaton(&p).expect("fits");
    let aut = &p.automaton;
    let n = aut.num_states();
    assert_eq!(g.num_states, n);
    let f = NODE_FEATURES;
    let row = |v: usize| &g.node_feat[v * f..(v + 1) * f];
    // Exactly one initial state, node q0; every state node has the state type.
    for q in 0..n {
        assert_eq!(row(q)[0], if q == aut.initial() { 1.0 } else { 0.0 });
        assert_eq!(&row(q)[10..13], &[1.0, 0.0, 0.0]);
        let goal = p.goal_states().contains(&q);
        assert_eq!(row(q)[1], if goal { 1.0 } else { 0.0 });
        if goal {
            assert_eq!(row(q)[2], 0.0);
        }
    }
    // One transition node per guard cube, with the cube's literals.
    let cubes: usize = (0..n)
        .map(|q| {
            aut.edges_from(q)
                .map(|(_, _, gd)| gd.cubes.len())
                .sum::<usize>()
        })
        .sum();
    assert_eq!(g.num_nodes, n + cubes + 1);
    let mut t = n;
    for q in 0..n {
        for (to, _, guard) in aut.edges_from(q) {
            for cube in &guard.cubes {
                let r = row(t);
                for k in 0..3 {
                    let want = if cube.pos >> k & 1 == 1 {
                        1.0
                    } else if cube.neg >> k & 1 == 1 {
                        -1.0
                    } else {
                        0.0
                    };
                    assert_eq!(r[3 + k], want);
                }
                assert_eq!(&r[10..13], &[0.0, 1.0, 0.0]);
                assert_eq!(g.adj[t * MAX_NODES + q], 1, "state -> transition");
                assert_eq!(g.adj[to * MAX_NODES + t], 1, "transition -> target");
                t += 1;
            }
        }
    }
    let pool = g.num_nodes - 1;
    assert_eq!(&row(pool)[10..13], &[0.0, 0.0, 1.0]);
    for v in 0..MAX_NODES {
        let real = v < g.num_nodes;
        assert_eq!(g.node_mask[v], u8::from(real));
        assert_eq!(g.adj[v * MAX_NODES + v], u8::from(real), "self-loop");
        assert_eq!(g.adj[pool * MAX_NODES + v], u8::from(real), "to the pool");
    }
    // Padding is all zeros.
    assert!(g.node_feat[g.num_nodes * f..].iter().all(|&x| x == 0.0));
    // Edges: n + cubes self-loops... every edge counted once.
    let edges: usize = g.adj.iter().map(|&a| a as usize).sum();
    assert_eq!(edges, 2 * cubes + g.num_nodes + (g.num_nodes - 1));
}

#[test]
fn path_mask_covers_the_polyline_and_its_neighbours() {
    let p = case_study();
    let path = [Point::new(0.1, 0.1), Point::new(0.3, 0.5)];
    let mask = encode::path_mask(&p, &path);
    for k in 0..=100 {
        let t = k as f64 / 100.0;
        let x = 0.1 + 0.2 * t;
        let y = 0.1 + 0.4 * t;
        let col = (x * 200.0).floor() as usize;
        let row = ((1.0 - y) * 200.0).floor() as usize;
        assert_eq!(mask[row * GRID + col], 1, "({x}, {y})");
        assert_eq!(mask[row * GRID + col + 1], 1, "right neighbour");
    }
    let on: usize = mask.iter().map(|&m| m as usize).sum();
    // About 3 cells wide along ~ 80 rows.
    assert!((200..600).contains(&on), "{on}");
}

fn read(dir: &Path) -> Vec<u8> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "npz"))
        .collect();
    files.sort();
    files
        .iter()
        .flat_map(|f| std::fs::read(f).expect("read"))
        .collect()
}

#[test]
fn dataset_is_deterministic_restartable_and_reads_back() {
    let a = tmp("a");
    let b = tmp("b");
    let a_s = a.to_str().expect("utf8");
    let b_s = b.to_str().expect("utf8");
    let out = nngtl([
        "dataset",
        a_s,
        "--count",
        "5",
        "--seed",
        "3",
        "--per-shard",
        "3",
        "--threads",
        "1",
    ]);
    succeeded(&out);
    // Two slices with two threads give the same files.
    for slice in ["1/2", "2/2"] {
        let out = nngtl([
            "dataset",
            b_s,
            "--count",
            "5",
            "--seed",
            "3",
            "--per-shard",
            "3",
            "--threads",
            "2",
            "--shard",
            slice,
        ]);
        succeeded(&out);
    }
    assert_eq!(read(&a), read(&b));
    let manifest = |d: &Path| std::fs::read_to_string(d.join("manifest.json")).expect("manifest");
    assert_eq!(manifest(&a), manifest(&b));
    // An interrupted shard (a .partial) and a missing one are redone; the rest kept.
    let shard1 = a.join("shard-00001.npz");
    let before = std::fs::read(&shard1).expect("shard");
    std::fs::remove_file(&shard1).expect("rm");
    std::fs::write(a.join("shard-00001.npz.partial"), b"half").expect("partial");
    let out = nngtl([
        "dataset",
        a_s,
        "--count",
        "5",
        "--seed",
        "3",
        "--per-shard",
        "3",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("1 shard(s) written, 1 kept"),
        "{text}"
    );
    assert_eq!(std::fs::read(&shard1).expect("shard"), before);
    assert!(!a.join("shard-00001.npz.partial").exists());
    // Read back: shapes, and the label covers the expert path.
    for k in 0..5 {
        let inst = read_instance(&a, k).expect("instance");
        assert_eq!(inst["map"].shape, vec![8, GRID, GRID]);
        assert_eq!(inst["path"].shape, vec![GRID, GRID]);
        assert_eq!(inst["node_feat"].shape, vec![MAX_NODES, NODE_FEATURES]);
        assert_eq!(inst["adj"].shape, vec![MAX_NODES, MAX_NODES]);
        let cost = inst["expert_cost"].to_f32()[0];
        assert!(cost >= 0.5, "the reference's length filter: {cost}");
        let n = inst["expert_points"].to_f32()[0] as usize;
        let xy = inst["expert"].to_f32();
        let mask = inst["path"].to_f32();
        let map = inst["map"].to_f32();
        for j in 0..n {
            // Waypoints often lie on grid lines (region edges, obstacle
            // corners), stored as f32: accept any cell the point touches.
            let (x, y) = (xy[2 * j] as f64, xy[2 * j + 1] as f64);
            let covered = [(-1e-5, -1e-5), (-1e-5, 1e-5), (1e-5, -1e-5), (1e-5, 1e-5)]
                .iter()
                .any(|(dx, dy)| {
                    let col = (((x + dx) * 200.0).floor().max(0.0) as usize).min(199);
                    let row = (((1.0 - y - dy) * 200.0).floor().max(0.0) as usize).min(199);
                    mask[row * GRID + col] > 0.5
                });
            assert!(covered, "waypoint {j} ({x}, {y}) of instance {k}");
        }
        // The expert starts at the start cell.
        let col = ((xy[0] as f64 * 200.0).floor() as usize).min(199);
        let row = (((1.0 - xy[1] as f64) * 200.0).floor() as usize).min(199);
        assert_eq!(map[row * GRID + col], -1.0);
        // The initial state is on every expert run.
        let labels = inst["state_label"].to_f32();
        let feat = inst["node_feat"].to_f32();
        let q0 = (0..MAX_NODES)
            .find(|&v| feat[v * NODE_FEATURES] == 1.0)
            .expect("initial");
        assert_eq!(labels[q0], 1.0);
    }
    let png = a.join("one.png");
    let out = nngtl([
        "dataset",
        a_s,
        "--show",
        "2",
        "--png",
        png.to_str().expect("utf8"),
    ]);
    succeeded(&out);
    assert!(std::fs::metadata(&png).expect("png").len() > 1000);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn bad_parameters_and_directories_are_refused() {
    let d = tmp("bad");
    let d_s = d.to_str().expect("utf8");
    let check = |args: &[&str], needle: &str| {
        fails_with(&nngtl(args), &[needle]);
    };
    check(
        &["dataset", d_s, "--count", "0"],
        "--count must be at least 1",
    );
    check(&["dataset", d_s, "--count", "2", "--shard", "3/2"], "3/2");
    check(&["dataset", d_s, "--count", "2", "--shard", "0/2"], "0/2");
    check(
        &["dataset", "/no/such/parent/data", "--count", "2"],
        "/no/such/parent",
    );
    std::fs::create_dir_all(&d).expect("dir");
    std::fs::write(d.join("notes.txt"), "mine").expect("file");
    check(&["dataset", d_s, "--count", "2"], "is not empty");
    assert_eq!(
        std::fs::read_to_string(d.join("notes.txt")).expect("kept"),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&d);
    // Another data set's parameters: refused, its files kept.
    let e = tmp("other");
    let e_s = e.to_str().expect("utf8");
    let out = nngtl(["dataset", e_s, "--count", "1", "--seed", "1"]);
    succeeded(&out);
    check(
        &["dataset", e_s, "--count", "1", "--seed", "2"],
        "other parameters",
    );
    assert!(e.join("shard-00000.npz").exists());
    let _ = std::fs::remove_dir_all(&e);
}

/// `dataset --floorplans`: the same files whatever the threads, frames that
/// are squares around the bounds with the pad read as obstacle, the label
/// and the start cell where the expert's points fall in that frame, and the
/// manifest saying what was drawn.
#[test]
fn floor_plan_datasets_are_deterministic_and_framed() {
    let a = tmp("fa");
    let b = tmp("fb");
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let out = nngtl([
            "dataset",
            dir.to_str().expect("utf8"),
            "--count",
            "4",
            "--seed",
            "5",
            "--per-shard",
            "2",
            "--floorplans",
            "--threads",
            threads,
        ]);
        succeeded(&out);
    }
    assert_eq!(read(&a), read(&b));
    let manifest = std::fs::read_to_string(a.join("manifest.json")).expect("manifest");
    assert!(manifest.contains("\"floorplans\": true") && manifest.contains("floor plans ("));
    for k in 0..4 {
        let inst = read_instance(&a, k).expect("instance");
        let f = inst["frame"].to_f32();
        let (w, h) = (f[2] - f[0], f[3] - f[1]);
        assert!((w - h).abs() < 1e-3 * w, "a square frame: {f:?}");
        assert!(w >= 10.0, "a building of 10 m or more: {f:?}");
        let map = inst["map"].to_f32();
        let mask = inst["path"].to_f32();
        let xy = inst["expert"].to_f32();
        let n = inst["expert_points"].to_f32()[0] as usize;
        let cell = |x: f32, y: f32| {
            let col = (((x - f[0]) / w * 200.0).floor().max(0.0) as usize).min(199);
            let row = (((f[3] - y) / h * 200.0).floor().max(0.0) as usize).min(199);
            row * GRID + col
        };
        assert_eq!(
            map[cell(xy[0], xy[1])],
            -1.0,
            "the start cell, instance {k}"
        );
        // A waypoint (often an obstacle corner) is on the label, or in an
        // obstacle cell (the label leaves those out) next to it.
        let step = w / 200.0;
        for j in 0..n {
            let (x, y) = (xy[2 * j], xy[2 * j + 1]);
            let on = mask[cell(x, y)] > 0.5
                || (map[cell(x, y)] == 1.0
                    && [(-step, 0.0), (step, 0.0), (0.0, -step), (0.0, step)]
                        .iter()
                        .any(|(dx, dy)| mask[cell(x + dx, y + dy)] > 0.5));
            assert!(on, "waypoint {j} of instance {k} is on the label");
        }
        // The pad: the first or last row (or column) lies outside a
        // non-square building's bounds and reads as obstacle.
        let row_blocked = |r: usize| (0..GRID).all(|c| map[r * GRID + c] == 1.0);
        let col_blocked = |c: usize| (0..GRID).all(|r| map[r * GRID + c] == 1.0);
        assert!(
            (row_blocked(0) && row_blocked(199)) || (col_blocked(0) && col_blocked(199)),
            "instance {k}: the frame's edges are obstacle (the map's unknown margin or the pad)"
        );
    }
    let png = a.join("fp.png");
    let out = nngtl([
        "dataset",
        a.to_str().expect("utf8"),
        "--show",
        "1",
        "--png",
        png.to_str().expect("utf8"),
    ]);
    succeeded(&out);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}
