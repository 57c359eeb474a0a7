//! `nngtl generate --floorplans`: floor plans drawn as ROS maps, each with a
//! regions file and its imported scenario; the same seed gives the same
//! files, every scenario plans and checks, and `bench --maps` takes the
//! folder as it is.

use std::path::{Path, PathBuf};

mod common;
use common::{fails_with, succeeded};

fn tmp(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("floor-{name}"), false)
}

fn generate(out: &Path, count: &str, seed: &str) -> std::process::Output {
    common::nngtl([
        "generate",
        out.to_str().unwrap(),
        "--count",
        count,
        "--seed",
        seed,
        "--floorplans",
    ])
}

#[test]
fn floor_plans_are_maps_that_import_plan_and_benchmark() {
    let (a, b) = (tmp("a"), tmp("b"));
    succeeded(&generate(&a, "3", "2"));
    succeeded(&generate(&b, "3", "2"));
    let mut names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 12, "{names:?}"); // pgm, yaml, regions, scenario x 3
    // The same files (a scenario's header comment names its folder).
    let content = |p: PathBuf| {
        let bytes = std::fs::read(&p).unwrap();
        match String::from_utf8(bytes.clone()) {
            Ok(t) => t
                .lines()
                .filter(|l| !l.starts_with('#'))
                .collect::<Vec<_>>()
                .join("\n")
                .into_bytes(),
            Err(_) => bytes,
        }
    };
    for n in &names {
        assert!(
            content(a.join(n)) == content(b.join(n)),
            "{n}: same seed, same file"
        );
    }
    for k in 0..3 {
        let sc = a.join(format!("floor-2-{k:04}.toml"));
        let text = std::fs::read_to_string(&sc).unwrap();
        assert!(
            text.contains(&format!("map = \"floor-2-{k:04}.yaml\"")),
            "{text}"
        );
        let plan = a.join(format!("plan-{k}.json"));
        succeeded(&common::nngtl([
            "plan",
            sc.to_str().unwrap(),
            "--strategy",
            "biased",
            "--seed",
            "1",
            "--max-iterations",
            "20000",
            "--plan-out",
            plan.to_str().unwrap(),
            "--quiet",
        ]));
        succeeded(&common::nngtl([
            "check",
            sc.to_str().unwrap(),
            plan.to_str().unwrap(),
        ]));
    }
    for f in std::fs::read_dir(&a).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            std::fs::remove_file(p).unwrap();
        }
    }
    let out = tmp("bench");
    let o = succeeded(&common::nngtl([
        "bench",
        "--maps",
        a.to_str().unwrap(),
        "--tasks",
        "1",
        "--strategies",
        "biased",
        "--max-iterations",
        "20000",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(o.contains("0 map(s) failed"), "{o}");
    let csv = std::fs::read_to_string(out.join("maps.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    for d in [a, b, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_pool_without_usable_formulas_is_refused() {
    let d = tmp("pool");
    std::fs::create_dir_all(&d).unwrap();
    let pool = d.join("pool.txt");
    std::fs::write(&pool, "a & !a\n").unwrap();
    let o = common::nngtl([
        "generate",
        d.join("out").to_str().unwrap(),
        "--count",
        "1",
        "--floorplans",
        "--corpus",
        pool.to_str().unwrap(),
    ]);
    fails_with(&o, &["floor plan 0", "no task placed"]);
    let _ = std::fs::remove_dir_all(&d);
}
