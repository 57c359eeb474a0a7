//! The shipped networks in Rust: the golden test against PyTorch, the
//! errors for missing, corrupt and incompatible model files, and the
//! NN-guided strategy end to end.

#![cfg(feature = "nn")]

use std::path::Path;

use nngtl::check::check_plan;
use nngtl::nn::encode::{GRID, MAX_NODES};
use nngtl::nn::model::{Net, PATHNET_FILE, STATENET_FILE};
use nngtl::nn::npy::Array;
use nngtl::nn::{ModelError, Models};
use nngtl::plan::PlanFile;
use nngtl::planner::{Budget, NoopObserver, Planner};
use nngtl::problem::Scenario;
use nngtl::problem::problem_of;
use nngtl::sampling::Strategy;

mod common;
use common::{fails_with, nngtl, root, succeeded};

fn models() -> Models {
    Models::load(&root().join("models")).unwrap_or_else(|e| panic!("shipped models: {e}"))
}

fn npy(name: &str) -> Vec<f32> {
    let path = root().join("tests/golden").join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Array::from_npy(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_f32()
}

/// The golden inputs: map, node features, adjacency, node mask.
fn golden_inputs() -> (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>) {
    (
        npy("map.npy"),
        npy("node_feat.npy"),
        npy("adj.npy"),
        npy("node_mask.npy"),
    )
}

/// Fixed inputs give PyTorch's outputs (written by `training/nngtl_train/golden.py`).
#[test]
fn golden_outputs_match_pytorch() {
    let m = models();
    let (map, feat, adj, mask) = golden_inputs();
    let heat = m
        .pathnet
        .run(&map, &feat, &adj, &mask)
        .expect("pathnet runs");
    let want = npy("heatmap.npy");
    assert_eq!(heat.len(), GRID * GRID);
    assert_eq!(want.len(), heat.len());
    let worst = heat
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "PathNet differs from PyTorch by {worst}");
    let probs = m
        .statenet
        .run(&map, &feat, &adj, &mask)
        .expect("statenet runs");
    let want = npy("state_prob.npy");
    assert_eq!(probs.len(), MAX_NODES);
    let real = mask.iter().filter(|&&v| v > 0.5).count();
    let worst = probs[..real]
        .iter()
        .zip(&want[..real])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "StateNet differs from PyTorch by {worst}");
}

/// The node buckets: each network is optimised for 32, 64 and 161 nodes,
/// and the golden input gives the same outputs in every bucket that holds
/// its real nodes (PyTorch's, checked above, at the full size).
#[test]
fn every_node_bucket_gives_the_full_size_outputs() {
    let m = models();
    let (map, feat, adj, mask) = golden_inputs();
    let real = mask.iter().filter(|&&v| v > 0.5).count();
    let buckets = nngtl::nn::model::NODE_BUCKETS;
    let smallest = buckets.iter().copied().find(|&b| b >= real).expect("fits");
    assert_eq!(nngtl::nn::model::bucket_for(&mask), smallest);
    for net in [&m.pathnet, &m.statenet] {
        assert_eq!(net.buckets(), buckets, "{}", net.path.display());
        let full = net
            .run_in(MAX_NODES, &map, &feat, &adj, &mask)
            .expect("full size");
        for b in buckets.into_iter().filter(|&b| b >= real) {
            let out = net.run_in(b, &map, &feat, &adj, &mask).expect("bucket");
            assert_eq!(out.len(), full.len());
            let n = if out.len() == MAX_NODES {
                real
            } else {
                out.len()
            };
            let worst = out[..n]
                .iter()
                .zip(&full[..n])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(
                worst < 1e-5,
                "{} at {b} nodes differs by {worst}",
                net.path.display()
            );
        }
    }
    // The smallest bucket that holds the real nodes.
    let mut big = vec![0.0f32; MAX_NODES];
    big[..20].fill(1.0);
    assert_eq!(nngtl::nn::model::bucket_for(&big), 32);
    big[40] = 1.0;
    assert_eq!(nngtl::nn::model::bucket_for(&big), 64);
    big[100] = 1.0;
    assert_eq!(nngtl::nn::model::bucket_for(&big), MAX_NODES);
}

/// Loading optimises nothing; a sampler optimises the one bucket its
/// automaton needs (both nets, shared by every clone of the models); the
/// other buckets wait until something needs them.
#[test]
fn a_net_optimises_only_the_bucket_it_needs_when_it_needs_it() {
    let m = models();
    assert!(
        m.pathnet.prepared().is_empty(),
        "{:?}",
        m.pathnet.prepared()
    );
    assert!(m.statenet.prepared().is_empty());
    assert!(m.pathnet.load_seconds > 0.0 && m.load_seconds() >= m.pathnet.load_seconds);
    let sc = Scenario::load(&root().join("scenarios/case_study.toml")).expect("scenario");
    let p = problem_of(&sc, None).expect("problem");
    let nodes = nngtl::nn::encode::encode_automaton(&p)
        .expect("fits")
        .num_nodes;
    assert!(
        nodes <= 32,
        "the case study fits the smallest bucket ({nodes})"
    );
    let s = Strategy::NN.sampler(&p, Some(&m)).expect("sampler");
    assert_eq!(m.pathnet.prepared(), vec![32], "set-up prepared the bucket");
    assert_eq!(m.statenet.prepared(), vec![32]);
    Planner::new(&p, s, NoopObserver, 1, Budget::from_config(&p.config))
        .run()
        .expect("plan");
    assert_eq!(
        m.pathnet.prepared(),
        vec![32],
        "the run needed no other bucket"
    );
    assert_eq!(m.prepare(40).expect("bigger"), 64);
    assert_eq!(m.statenet.prepared(), vec![32, 64]);
}

fn copy_models(to: &Path) {
    std::fs::create_dir_all(to).expect("dir");
    for f in [PATHNET_FILE, STATENET_FILE] {
        std::fs::copy(root().join("models").join(f), to.join(f)).expect("copy");
    }
}

#[test]
fn missing_corrupt_and_incompatible_models_are_named() {
    let dir = common::Scratch::new("models", false);
    let e = Models::load(&dir).expect_err("missing");
    assert!(matches!(e, ModelError::Missing { .. }), "{e}");
    assert!(e.to_string().contains(PATHNET_FILE), "{e}");
    copy_models(&dir);
    // Truncated: not an ONNX model any more.
    let bytes = std::fs::read(dir.join(STATENET_FILE)).expect("read");
    std::fs::write(dir.join(STATENET_FILE), &bytes[..bytes.len() / 3]).expect("write");
    let e = Models::load(&dir).expect_err("corrupt");
    assert!(matches!(e, ModelError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains(STATENET_FILE), "{e}");
    // PathNet where StateNet should be: the metadata says so.
    std::fs::copy(dir.join(PATHNET_FILE), dir.join(STATENET_FILE)).expect("copy");
    let e = Models::load(&dir).expect_err("wrong kind");
    assert!(matches!(e, ModelError::Incompatible { .. }), "{e}");
    // A model whose output shape differs from what nngtl reads.
    let e = Net::load(&dir.join(PATHNET_FILE), "pathnet", &[1, 100, 100]).expect_err("shape");
    assert!(e.to_string().contains("output"), "{e}");
    // The CLI stops before planning, naming the file.
    let plan_with = |models: &Path| {
        let sc = root().join("scenarios/case_study.toml");
        let args: [&std::ffi::OsStr; 6] = [
            "plan".as_ref(),
            sc.as_os_str(),
            "--strategy".as_ref(),
            "nn".as_ref(),
            "--models".as_ref(),
            models.as_os_str(),
        ];
        nngtl(args)
    };
    let out = plan_with(&dir);
    assert_eq!(out.status.code(), Some(1));
    fails_with(&out, &[STATENET_FILE, "incompatible"]);
    // No models there: the file, and the CLI's hint on getting some.
    let none = dir.join("none");
    let out = plan_with(&none);
    fails_with(
        &out,
        &["model file not found", "training/train.sh", "--models DIR"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nn_strategy_plans_validly_and_deterministically() {
    let m = models();
    for name in [
        "case_study.toml",
        "maze.toml",
        "patrol.toml",
        "corridor.toml",
    ] {
        let sc = Scenario::load(&root().join("scenarios").join(name)).expect("scenario");
        let p = problem_of(&sc, None).expect("problem");
        let run = || {
            let s = Strategy::NN.sampler(&p, Some(&m)).expect("sampler");
            Planner::new(&p, s, NoopObserver, 5, Budget::from_config(&p.config))
                .run()
                .unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        let (a, b) = (run(), run());
        assert_eq!(a.plan, b.plan, "{name}: same seed, same plan");
        assert!(a.stats.inference_seconds > 0.0, "{name}: the networks ran");
        let file = PlanFile::new(&sc.name, &sc.formula, "nn", 5, &a.plan, &a.stats);
        check_plan(&sc.workspace, &sc.formula, &file).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn a_problem_over_the_maxima_is_refused_by_the_nn_strategy() {
    let text = "formula = \"<> p1 && <> p2 && <> p3 && <> p4 && <> p5 && <> p6 && <> p7 && <> p8\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.5, 0.5]\n[planner]\nallow_unbacked = true\n";
    let sc = Scenario::from_toml_str(text, "eight.toml").expect("scenario");
    let p = problem_of(&sc, None).expect("problem");
    let e = Strategy::NN
        .sampler(&p, Some(&models()))
        .err()
        .expect("refused");
    assert!(e.to_string().contains("at most 7"), "{e}");
}

/// `reproduce` checks the recording's model hashes before planning.
#[test]
fn reproduce_refuses_models_other_than_the_recorded_ones() {
    let dir = common::Scratch::new("nn-repro", false);
    copy_models(&dir);
    let rrd = dir.join("cs.rrd");
    let sc = root().join("scenarios/case_study.toml");
    let out = nngtl([
        "plan".as_ref(),
        sc.as_os_str(),
        "--strategy".as_ref(),
        "nn".as_ref(),
        "--models".as_ref(),
        dir.as_os_str(),
        "--record".as_ref(),
        rrd.as_os_str(),
    ]);
    succeeded(&out);
    let repro = |models: &Path| {
        nngtl([
            "reproduce".as_ref(),
            rrd.as_os_str(),
            "--models".as_ref(),
            models.as_os_str(),
        ])
    };
    let out = repro(&dir);
    assert!(succeeded(&out).contains("nn seed 0: same plan"));
    // The same network with one unknown protobuf field appended: it loads,
    // but its hash is not the recording's.
    let path = dir.join(STATENET_FILE);
    let mut bytes = std::fs::read(&path).expect("read");
    bytes.extend_from_slice(&[0xA2, 0x06, 0x01, b'x']);
    std::fs::write(&path, &bytes).expect("write");
    Models::load(&dir).expect("still a valid model");
    let out = repro(&dir);
    assert_eq!(out.status.code(), Some(1));
    fails_with(
        &out,
        &[
            STATENET_FILE,
            "differs from the recording",
            "reproduce with the models the recording was made with",
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_binary_run_from_anywhere_finds_the_shipped_models() {
    // The built binary copied out of the crate and run from an empty folder,
    // without --models and NNGTL_MODELS: the models embedded in it.
    let dir = common::Scratch::new("anywhere", true);
    let bin = dir.join("nngtl");
    std::fs::copy(env!("CARGO_BIN_EXE_nngtl"), &bin).expect("copy the binary");
    let run = |args: &[&std::ffi::OsStr], models_env: Option<&Path>| {
        let mut c = std::process::Command::new(&bin);
        c.current_dir(&dir)
            .args(args)
            .env_remove(nngtl::nn::MODELS_ENV);
        if let Some(m) = models_env {
            c.env(nngtl::nn::MODELS_ENV, m);
        }
        c.output().expect("run the copied binary")
    };
    let out = run(&["models".as_ref(), "check".as_ref()], None);
    let text = succeeded(&out);
    assert!(text.contains("embedded"), "{text}");
    // The embedded bytes are the shipped files: same hashes.
    for (file, hash) in models().hashes() {
        assert!(text.contains(&hash), "{file} {hash} in:\n{text}");
    }
    let sc = root().join("scenarios/case_study.toml");
    let plan_file = dir.join("plan.json");
    let out = run(
        &[
            "plan".as_ref(),
            sc.as_os_str(),
            "--strategy".as_ref(),
            "nn".as_ref(),
            "--seed".as_ref(),
            "1".as_ref(),
            "--plan-out".as_ref(),
            plan_file.as_os_str(),
        ],
        None,
    );
    assert!(succeeded(&out).contains("nn plan found"));
    let file: PlanFile =
        serde_json::from_str(&std::fs::read_to_string(&plan_file).expect("plan")).expect("json");
    let scenario = Scenario::load(&sc).expect("scenario");
    check_plan(&scenario.workspace, &scenario.formula, &file).expect("a valid plan");
    // NNGTL_MODELS names a folder: used (and an empty one is an error naming it).
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let out = run(&["models".as_ref(), "check".as_ref()], Some(&empty));
    fails_with(&out, &["empty", PATHNET_FILE, "model file not found"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Keeps every guidance a run gets, and counts the draws whose decision
/// says the `p_region` coin placed them.
#[derive(Default)]
struct GuidanceProbe {
    heatmaps: Vec<Vec<f32>>,
    sources: Vec<&'static str>,
    in_region: usize,
    draws: usize,
}

impl nngtl::planner::Observer for GuidanceProbe {
    fn guidance(
        &mut self,
        ev: &nngtl::planner::observer::GuidanceReady<'_>,
    ) -> nngtl::planner::Flow {
        self.sources.push(ev.guidance.source);
        if let Some(h) = &ev.guidance.heatmap {
            self.heatmaps.push(h.values.clone());
        }
        nngtl::planner::observer::CONTINUE
    }
    fn sampled(&mut self, ev: &nngtl::planner::observer::Sampled<'_>) -> nngtl::planner::Flow {
        let any: &dyn std::any::Any = ev.decision;
        if let Some(d) = any.downcast_ref::<nngtl::sampling::NnDecision>() {
            self.draws += 1;
            self.in_region += usize::from(d.steps.in_region);
        }
        nngtl::planner::observer::CONTINUE
    }
}

#[test]
fn the_ablation_arms_swap_out_one_part_each_and_plan_validly() {
    let m = models();
    let sc = Scenario::load(&root().join("scenarios/case_study.toml")).expect("scenario");
    let p = problem_of(&sc, None).expect("problem");
    let run = |s: Strategy, p: &nngtl::problem::Problem| {
        let sampler = s.sampler(p, Some(&m)).expect("sampler");
        assert_eq!(sampler.name(), s.name());
        let mut planner = Planner::new(
            p,
            sampler,
            GuidanceProbe::default(),
            5,
            Budget::from_config(&p.config),
        );
        let out = planner.run().unwrap_or_else(|e| panic!("{s}: {e}"));
        let file = PlanFile::new(&sc.name, &sc.formula, s.name(), 5, &out.plan, &out.stats);
        check_plan(&sc.workspace, &sc.formula, &file).unwrap_or_else(|e| panic!("{s}: {e}"));
        (out, planner.into_observer())
    };
    let (full, g_full) = run(Strategy::NN, &p);
    assert!(g_full.sources[0].starts_with("PathNet"));
    // nn-flat: one constant heatmap.
    let (_, g) = run(Strategy::NN_FLAT, &p);
    assert!(g.heatmaps.iter().all(|h| h.iter().all(|&v| v == 1.0)));
    // nn-regions: the hand prior, hot on the regions, not PathNet's.
    let (_, g) = run(Strategy::NN_REGIONS, &p);
    assert_eq!(g.heatmaps[0], nngtl::sampling::ablation::region_prior(&p));
    assert_ne!(g.heatmaps[0], g_full.heatmaps[0]);
    let prior = g.heatmaps[0].clone();
    // nn-weighted: the prior's blobs scaled by PathNet's heat in each
    // region: the same shape, the hottest region at 1, another lower.
    let (_, g) = run(Strategy::NN_WEIGHTED, &p);
    let blobs = nngtl::sampling::ablation::RegionBlobs::of(&p);
    assert_eq!(g.heatmaps[0], blobs.weighted(&g_full.heatmaps[0]));
    assert!(g.heatmaps[0].iter().zip(&prior).all(|(w, r)| w <= r));
    assert_eq!(g.heatmaps[0].iter().copied().fold(0.0f32, f32::max), 1.0);
    assert_ne!(
        g.heatmaps[0], prior,
        "PathNet weighs the case study's regions unequally"
    );
    // nn-oracle: the optimal prefix's cells at 1, the rest at the floor.
    let (_, g) = run(Strategy::NN_ORACLE, &p);
    let h = &g.heatmaps[0];
    assert!(
        h.iter()
            .all(|&v| v == 1.0 || v == nngtl::sampling::ablation::ORACLE_FLOOR)
    );
    assert!(
        h.iter().filter(|&&v| v == 1.0).count() > 20,
        "a path of cells"
    );
    // nn-nostate: PathNet's heatmap, StateNet never weighs a choice.
    let (nostate, g) = run(Strategy::NN_NOSTATE, &p);
    assert_eq!(g.heatmaps[0], g_full.heatmaps[0]);
    assert_ne!(
        (nostate.stats.prefix.iterations, nostate.plan.prefix_cost),
        (full.stats.prefix.iterations, full.plan.prefix_cost),
        "the alpha coin changes the draws"
    );
    // nn-reuse: the networks run at the prefix tree's root only; every
    // suffix tree draws from that prediction (full nn predicts anew there).
    // (The patrol, whose plans grow suffix trees.)
    let patrol = Scenario::load(&root().join("scenarios/patrol.toml")).expect("scenario");
    let pp = problem_of(&patrol, None).expect("problem");
    let probe = |s: Strategy| {
        let sampler = s.sampler(&pp, Some(&m)).expect("sampler");
        let mut planner = Planner::new(
            &pp,
            sampler,
            GuidanceProbe::default(),
            5,
            Budget::from_config(&pp.config),
        );
        let out = planner.run().unwrap_or_else(|e| panic!("{s}: {e}"));
        let file = PlanFile::new(
            &patrol.name,
            &patrol.formula,
            s.name(),
            5,
            &out.plan,
            &out.stats,
        );
        check_plan(&patrol.workspace, &patrol.formula, &file)
            .unwrap_or_else(|e| panic!("{s}: {e}"));
        planner.into_observer()
    };
    let (reuse, rerun) = (probe(Strategy::NN_REUSE), probe(Strategy::NN));
    assert!(reuse.heatmaps.len() >= 2, "a suffix tree");
    assert!(reuse.heatmaps.iter().all(|h| h == &rerun.heatmaps[0]));
    assert!(reuse.sources[1..].iter().all(|s| s.contains("not rerun")));
    assert!(
        rerun.heatmaps[1..].iter().any(|h| h != &rerun.heatmaps[0]),
        "full nn predicts at the suffix roots"
    );
    // p_region: 0 by default (no draw inside a region); at 0.5 about half
    // the draws that aim at a region land inside it.
    assert_eq!(g_full.in_region, 0);
    let with = |set: &str| {
        let mut sc = sc.clone();
        let a: nngtl::sampling::Assignment = set.parse().expect("an assignment");
        a.apply(&mut sc, &nngtl::sampling::Registry::builtin())
            .expect("a valid setting");
        problem_of(&sc, None).expect("problem")
    };
    let p1 = with("nn.p_region=0.5");
    let (_, g) = run(Strategy::NN, &p1);
    assert!(
        g.in_region > 0 && g.in_region <= g.draws,
        "{} of {}",
        g.in_region,
        g.draws
    );
    // heat_power: 1 by default (PathNet's heatmap as it is); at 2, C-2 draws
    // from its square, for PathNet's heatmap and a stand-in's alike, and
    // the draws change.
    let p2 = with("nn.heat_power=2");
    let (sharp, g2) = run(Strategy::NN, &p2);
    let squared: Vec<f32> = g_full.heatmaps[0].iter().map(|v| v * v).collect();
    assert_eq!(g2.heatmaps[0].len(), squared.len());
    assert!(
        g2.heatmaps[0]
            .iter()
            .zip(&squared)
            .all(|(a, b)| (a - b).abs() <= 1e-6 * b.max(1e-6)),
        "the heatmap drawn from is PathNet's squared"
    );
    assert_ne!(
        (sharp.stats.prefix.iterations, sharp.plan.prefix_cost),
        (full.stats.prefix.iterations, full.plan.prefix_cost),
        "the sharper heatmap changes the draws"
    );
    // rect: C-2's rectangle reaches to S-5's waypoint instead of the
    // target point: other draws; a value that is neither is refused by name.
    // On the maze (walls between the start and the targets) the paper's
    // rectangle finds a prefix in 698 iterations at seed 2; the waypoint's
    // finds none in 1,000 (docs/real-maps.md: worse on every map too).
    let maze = |extra: &[&str]| {
        let mut args = vec![
            "plan",
            "scenarios/maze.toml",
            "--strategy",
            "nn",
            "--seed",
            "2",
            "--max-iterations",
            "1000",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        nngtl(&args)
    };
    succeeded(&maze(&[]));
    assert!(!maze(&["--set", "nn.rect=waypoint"]).status.success());
    let bad: nngtl::sampling::Assignment = "nn.rect=door".parse().expect("an assignment");
    let err = bad
        .apply(&mut sc.clone(), &nngtl::sampling::Registry::builtin())
        .expect_err("not a rect");
    assert!(err.contains("rect"), "{err}");
    let (_, g3) = run(Strategy::NN_REGIONS, &p2);
    let prior = nngtl::sampling::ablation::region_prior(&p2);
    assert!(
        g3.heatmaps[0]
            .iter()
            .zip(&prior)
            .all(|(a, b)| (a - b * b).abs() <= 1e-6),
        "the stand-in's heatmap is squared too"
    );
}

/// `[sampler.nn] out_of_sight` below 1: where x^L is behind walls, some
/// draws head for S-5's waypoint instead of C-2's rectangle. On the office
/// the plan checks, is the same for the same seed and differs from the
/// paper's C-2; a value out of [0, 1] is refused by name.
#[test]
fn c2_out_of_sight_plans_validly_and_deterministically() {
    let d = common::Scratch::new("oos", true);
    let sc = root().join("scenarios/office.toml");
    let sc = sc.to_str().expect("utf-8");
    let plan = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec![
            "plan",
            sc,
            "--strategy",
            "nn",
            "--seed",
            "1",
            "--quiet",
            "--plan-out",
            out.to_str().expect("utf-8"),
        ];
        args.extend_from_slice(extra);
        succeeded(&nngtl(&args));
        succeeded(&nngtl(["check", sc, out.to_str().expect("utf-8")]));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).expect("plan")).expect("json");
        (v["prefix"].clone(), v["suffix"].clone())
    };
    let paper = plan("paper.json", &[]);
    let half = plan("half.json", &["--set", "nn.out_of_sight=0.5"]);
    assert_ne!(half, paper, "the waypoint draws changed the plan");
    assert_eq!(half, plan("again.json", &["--set", "nn.out_of_sight=0.5"]));
    assert_eq!(paper, plan("one.json", &["--set", "nn.out_of_sight=1"]));
    fails_with(
        &nngtl(["plan", sc, "--strategy", "nn", "--set", "nn.out_of_sight=2"]),
        &["out_of_sight", "not in [0, 1]"],
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `nngtl [--portable-kernels] ARGS...` with `TRACT_CPU_ISA` = `isa`
/// (tract's kernels for a CPU with fewer features).
fn nngtl_on(isa: &str, portable: bool, args: &[&str]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_nngtl"));
    cmd.current_dir(common::root()).env("TRACT_CPU_ISA", isa);
    if portable {
        cmd.arg("--portable-kernels");
    }
    cmd.args(args).output().expect("run nngtl")
}

/// `models check` as [`nngtl_on`] runs it: the instruction set its kernels
/// use and the hash of its outputs on the case study.
fn kernels_and_outputs(isa: &str, portable: bool) -> (String, String) {
    let out = nngtl_on(isa, portable, &["models", "check"]);
    let text = common::succeeded(&out);
    let after = |key: &str| {
        let line = text
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key:?} line in:\n{text}"));
        line.split(' ').next().unwrap_or_default().to_string()
    };
    (
        after("tract kernels: "),
        after("case study outputs: sha256 "),
    )
}

/// With `--portable-kernels` the networks run on tract's generic kernels,
/// whatever the CPU offers (here as if it had no AVX-512, FMA or AVX2), and
/// compute the same bits; without it tract takes what the CPU offers, and
/// where that differs the outputs' last bits do (README, "Determinism").
#[cfg(target_arch = "x86_64")]
#[test]
fn portable_kernels_compute_the_same_outputs_whatever_the_cpu_offers() {
    let fewer = "-avx512f,-avx512vnni,-avx512fp16,-fma,-avx2";
    let (k_all, o_all) = kernels_and_outputs("", true);
    let (k_fewer, o_fewer) = kernels_and_outputs(fewer, true);
    assert_eq!((k_all.as_str(), k_fewer.as_str()), ("x86_64", "x86_64"));
    assert_eq!(o_all, o_fewer, "portable kernels, different bits");
    let (n_all, p_all) = kernels_and_outputs("", false);
    let (n_fewer, p_fewer) = kernels_and_outputs(fewer, false);
    assert!(n_all.starts_with("x86_64"), "{n_all}");
    if n_all.contains("fma") && !n_fewer.contains("fma") {
        assert_ne!(p_all, p_fewer, "FMA kernels and others gave the same bits");
    }
}

/// Elsewhere the flag is refused by name (tract's ARM kernels are the
/// architecture's baseline and cannot be taken out).
#[cfg(not(target_arch = "x86_64"))]
#[test]
fn portable_kernels_are_refused_off_x86_64() {
    let out = common::nngtl(["--portable-kernels", "models", "check"]);
    common::fails_with(&out, &["--portable-kernels is for x86-64 only"]);
}

/// An nn recording names the kernels its networks ran on, and `reproduce`
/// on kernels for a CPU with fewer features says so (x86-64, where the
/// features can be taken out), then reproduces as usual.
#[cfg(all(feature = "rerun", target_arch = "x86_64"))]
#[test]
fn a_recording_names_its_kernels_and_reproduce_notes_others() {
    let dir = common::Scratch::new("kernels", true);
    let rrd = dir.join("nn.rrd");
    let out = common::nngtl([
        "plan",
        "scenarios/case_study.toml",
        "--strategy",
        "nn",
        "--seed",
        "2",
        "--quiet",
        "--record",
        rrd.to_str().expect("utf-8 path"),
    ]);
    common::succeeded(&out);
    let md = nngtl::recording::read_metadata(&rrd).expect("metadata");
    let then = md.kernels.clone().expect("kernels recorded");
    assert_eq!(then, nngtl::nn::kernels::kernels());
    let fewer = "-avx512f,-avx512vnni,-avx512fp16,-fma,-avx2";
    let out = nngtl_on(
        fewer,
        false,
        &["reproduce", rrd.to_str().expect("utf-8 path")],
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let (noted, differ) = (
        text.contains(&format!("note: recorded with tract's kernels for {then}")),
        then.contains("fma"),
    );
    assert_eq!(noted, differ, "{text}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `TRACT_CPU_ISA` naming another architecture's feature (which tract
/// would stop at) is refused by name, with or without the flag; names
/// tract does not know are ignored, as tract ignores them.
#[test]
fn a_foreign_feature_in_tract_cpu_isa_is_refused_by_name() {
    let foreign = if cfg!(target_arch = "x86_64") {
        "-fma,+neon"
    } else {
        "-avx2"
    };
    for portable in [false, true] {
        let out = nngtl_on(foreign, portable, &["models", "check"]);
        common::fails_with(
            &out,
            &["TRACT_CPU_ISA: ", "is a feature of", "this machine is"],
        );
    }
    common::succeeded(&nngtl_on("-no-such-feature", false, &["models", "check"]));
}
