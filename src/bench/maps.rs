//! `nngtl bench --maps DIR`: the strategies on real occupancy maps (ROS
//! `map_server` YAML files and their images), each map imported as
//! `nngtl import-map` imports it, with tasks placed on it by the seed.
//!
//! Per map, `tasks` tasks: task `t` of map `m` (maps in sorted path order)
//! draws from [`instance_seed`]`(seed, m * 1000 + t, attempt)` a corpus
//! formula of at most [`MAX_PROPS`] propositions (renamed `l1`, `l2`, ...)
//! and places the start and one [`REGION_SIDE`]-metre square region per
//! proposition in the map's largest free area, clear of its walls (cells
//! with enough clearance) and spread apart (each region the farthest of
//! [`CANDIDATES`] random candidates from what is placed). The regions file
//! and the scenario are written under `OUT/maps/<map>/`, so every task can
//! be planned again with `nngtl plan`. Every strategy then plans every task
//! `repeats` times (planner seeds `seed`, `seed + 1`, ...).
//!
//! The optimum (`nngtl optimum`) is computed where it is affordable: maps of
//! at most `optimum_max_vertices` traced vertices (a deterministic rule, not
//! a time cap, so that the rows do not depend on the machine).
//!
//! A map that cannot be read, has no room for the regions or whose tasks do
//! not import is a [`MapFailure`], named in the report; the other maps run.
//! Jobs are pure functions of their settings and land in a fixed order;
//! `--shard I/N` runs the tasks `k` (counted over all maps) with
//! `k % N == I - 1`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::report::Center;
use super::{BenchError, RunRecord, StopKind, cap_of};
use crate::generate::{SHIPPED_CORPUS, instance_seed, rename_props, usable};
use crate::nn::Models;
use crate::planner::{Budget, NoopObserver, Planner, Termination};
use crate::problem::import::{ImportOptions, import_map};
use crate::problem::{Scenario, problem_of};
use crate::sampling::Strategy;
use crate::util::{Slice, write_atomic};
use crate::workspace::occupancy::{Occupancy, OccupancyMap};

/// The side of every placed region, in metres.
pub const REGION_SIDE: f64 = 0.6;
/// The most propositions a map task's formula has.
pub const MAX_PROPS: usize = 3;
/// Random candidates per placed region.
pub const CANDIDATES: usize = 64;
/// Placement attempts per task before the map is reported.
pub const ATTEMPTS: usize = 20;

/// What a map benchmark runs (`maps.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapParams {
    /// The folder searched for map YAML files.
    pub dir: PathBuf,
    /// Tasks per map.
    pub tasks: usize,
    /// Seed of the tasks and of the planners.
    pub seed: u64,
    /// Strategies, in the order of the rows.
    pub strategies: Vec<Strategy>,
    /// Planner seeds per task and strategy.
    pub repeats: usize,
    /// Iteration budget of each tree.
    pub max_iterations: u64,
    /// Wall-clock cap of one run.
    pub time_cap_seconds: f64,
    /// The optimum is computed on maps of at most this many traced vertices.
    pub optimum_max_vertices: usize,
    /// `[sampler.*] guide` for every run (auto: the default).
    #[serde(default)]
    pub guide: crate::workspace::GuideMode,
    /// `(file, sha256)` of the models, when a strategy uses them.
    pub models: Vec<(String, String)>,
    /// `--set TARGET.KEY=VALUE` (and the deprecated `--p-region` and
    /// `--heat-power` as their `--set` forms) for every run, in order,
    /// after `guide`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<crate::sampling::Assignment>,
}

impl MapParams {
    /// `scenario` as every run plans it: `guide` and then `set` applied;
    /// what is wrong with a setting, naming it.
    pub fn configure(&self, scenario: &Scenario) -> Result<Scenario, String> {
        let mut s = scenario.clone();
        if !self.guide.is_default() {
            for table in ["biased", "nn"] {
                s.samplers
                    .entry(table.to_string())
                    .or_default()
                    .insert("guide".into(), self.guide.name().into());
            }
        }
        crate::sampling::apply_all(&self.set, &mut s, &crate::sampling::Registry::current())?;
        Ok(s)
    }
}

/// A map that could not be benchmarked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapFailure {
    /// The map's YAML file.
    pub map: PathBuf,
    /// Why, naming the file (and line or item).
    pub message: String,
}

/// One task on one map.
#[derive(Clone, Debug)]
pub struct MapTask {
    /// Index over all tasks of the benchmark (maps in order, then tasks).
    pub index: usize,
    /// The map's name (its folder and stem, e.g. `nav2_depot/depot`).
    pub map: String,
    /// The map's YAML file.
    pub yaml: PathBuf,
    /// The task's index on its map.
    pub task: usize,
    /// The seed it was placed with.
    pub instance_seed: u64,
    /// The imported scenario.
    pub scenario: Scenario,
    /// Traced polygons of the map.
    pub polygons: usize,
    /// Vertices after simplification.
    pub vertices: usize,
    /// The optimal prefix length, when affordable.
    pub optimum: Option<f64>,
    /// Seconds the optimum took (when computed).
    pub optimum_seconds: Option<f64>,
    /// The map, for checking plans against its cells.
    pub grid: std::sync::Arc<OccupancyMap>,
}

/// One run on a map task: the bench's run record, and the process-level
/// times beside it.
#[derive(Clone, Debug, PartialEq)]
pub struct MapRun {
    /// The map's name.
    pub map: String,
    /// The task's index on its map.
    pub task: usize,
    /// The run (instance: the task's global index).
    pub run: RunRecord,
    /// Seconds building the problem and the sampler (automaton, visibility
    /// graph or grid guide, encodings).
    pub setup_seconds: f64,
    /// Seconds optimising the networks' node bucket (nn strategies; 0 once
    /// the benchmark's shared models have it).
    pub model_seconds: f64,
    /// Seconds of the whole run: set-up, planning (both trees), inference
    /// and the check.
    pub wall_seconds: f64,
    /// The guide S-5 used ([`crate::sampling::Sampler::guide`]: what
    /// `guide = "auto"` chose), where one was built.
    pub guide: Option<crate::workspace::GuideMode>,
    /// Whether every segment of the plan stays off the open squares of the
    /// map's obstacle cells (occupied and unknown), when a plan was found.
    pub clear_of_cells: Option<bool>,
    /// Seconds the task's optimum took, when computed (the same in every
    /// run of the task).
    pub optimum_seconds: Option<f64>,
}

/// The YAML files under `dir` (and its subfolders), sorted.
pub fn find_maps(dir: &Path) -> Result<Vec<PathBuf>, BenchError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|source| BenchError::Io {
            path: d.clone(),
            source,
        })?;
        for e in entries {
            let e = e.map_err(|source| BenchError::Io {
                path: d.clone(),
                source,
            })?;
            let p = e.path();
            // Folders are entered, symlinked ones not (no cycles).
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_dir {
                stack.push(p);
            } else if p
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("yaml") || x.eq_ignore_ascii_case("yml"))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(BenchError::Options(format!(
            "{}: no map YAML files (*.yaml) in it or its subfolders",
            dir.display()
        )));
    }
    Ok(out)
}

/// A map's name: its path below `dir` without the extension.
pub fn map_name(dir: &Path, yaml: &Path) -> String {
    let rel = yaml.strip_prefix(dir).unwrap_or(yaml);
    let s = rel.with_extension("").to_string_lossy().replace('\\', "/");
    if s.is_empty() { "map".into() } else { s }
}

/// Free cells of the largest 4-connected free area of `map`, with their
/// clearance: 8-connected steps to the nearest cell that is not free
/// (occupied or unknown) or to the map's edge; `None` elsewhere.
pub fn clearance(map: &OccupancyMap) -> Vec<Option<u32>> {
    let (w, h) = (map.width, map.height);
    let mut dist = vec![u32::MAX; w * h];
    let mut queue = std::collections::VecDeque::new();
    // Breadth first from the cells that are not free (0), then from the
    // free cells on the map's edge (1): the queue stays in level order.
    let mut edges = Vec::new();
    for (k, d) in dist.iter_mut().enumerate() {
        let (r, c) = (k / w, k % w);
        let edge = r == 0 || c == 0 || r + 1 == h || c + 1 == w;
        if map.cells[k] != Occupancy::Free {
            *d = 0;
            queue.push_back(k);
        } else if edge {
            *d = 1;
            edges.push(k);
        }
    }
    queue.extend(edges);
    while let Some(k) = queue.pop_front() {
        let (r, c) = ((k / w) as i64, (k % w) as i64);
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                let (nr, nc) = (r + dr, c + dc);
                if (dr, dc) == (0, 0) || nr < 0 || nc < 0 || nr >= h as i64 || nc >= w as i64 {
                    continue;
                }
                let n = nr as usize * w + nc as usize;
                if dist[n] == u32::MAX {
                    dist[n] = dist[k] + 1;
                    queue.push_back(n);
                }
            }
        }
    }
    // The largest 4-connected free area (the first of the largest).
    let label = crate::workspace::occupancy::components4(w, h, |k| dist[k] > 0);
    let mut sizes: Vec<usize> = Vec::new();
    for &l in label
        .iter()
        .filter(|&&l| l != crate::workspace::occupancy::NO_COMPONENT)
    {
        if sizes.len() <= l as usize {
            sizes.resize(l as usize + 1, 0);
        }
        sizes[l as usize] += 1;
    }
    let best = (0..sizes.len()).max_by_key(|&l| (sizes[l], std::cmp::Reverse(l)));
    (0..w * h)
        .map(|k| (Some(label[k] as usize) == best && dist[k] > 0).then_some(dist[k]))
        .collect()
}

/// The centre of cell `k` (row-major, row 0 at the top), in metres.
fn cell_centre(map: &OccupancyMap, k: usize) -> (f64, f64) {
    let (r, c) = (k / map.width, k % map.width);
    let res = map.meta.resolution;
    let o = map.meta.origin;
    (
        o.x + (c as f64 + 0.5) * res,
        o.y + ((map.height - 1 - r) as f64 + 0.5) * res,
    )
}

/// The corpus formulas a map task draws from: with at most [`MAX_PROPS`]
/// propositions, renamed `l1`, `l2`, ..., and usable as the generator's
/// tasks are ([`usable`]: a feasible accepting state at least two
/// transitions from the initial state).
pub fn map_formulas() -> Vec<String> {
    SHIPPED_CORPUS
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .filter_map(rename_props)
        .filter(|f| {
            crate::ltl::parse(f).is_ok_and(|p| {
                let props = p.props();
                !props.is_empty() && props.len() <= MAX_PROPS
            })
        })
        .filter(|f| usable(f))
        .collect()
}

/// A regions file (formula, start, regions) for task `seed` on `map`, or
/// why none fits.
fn place(
    map: &OccupancyMap,
    clear: &[Option<u32>],
    formulas: &[String],
    seed: u64,
) -> Result<String, String> {
    let res = map.meta.resolution;
    let half = REGION_SIDE / 2.0;
    // A region's square stays half a cell plus the tracing tolerance (one
    // cell) and a margin clear of every cell that is not free.
    let need = ((half / res).ceil() as u32).saturating_add(3);
    let roomy: Vec<usize> = (0..clear.len())
        .filter(|&k| clear[k].is_some_and(|c| c >= need))
        .collect();
    let open: Vec<usize> = (0..clear.len())
        .filter(|&k| clear[k].is_some_and(|c| c >= 3))
        .collect();
    if roomy.len() < 2 || open.is_empty() {
        return Err(format!(
            "no room for the regions: the largest free area has {} cells {:.2} m or more from every wall (a {REGION_SIDE} m region needs them)",
            roomy.len(),
            f64::from(need) * res
        ));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let formula = formulas
        .choose(&mut rng)
        .ok_or("no formula of the corpus fits a map task")?;
    let mut props = crate::ltl::parse(formula)
        .map_err(|e| e.to_string())?
        .props()
        .into_iter()
        .collect::<Vec<_>>();
    props.sort();
    let start = open[rng.random_range(0..open.len())];
    let mut picks = vec![cell_centre(map, start)];
    let mut text = format!(
        "# Placed by `nngtl bench --maps` (seed {seed}).\nformula = {formula:?}\n\n[workspace]\nstart = [{}, {}]\n",
        picks[0].0, picks[0].1
    );
    for p in &props {
        let far = (0..CANDIDATES)
            .map(|_| cell_centre(map, roomy[rng.random_range(0..roomy.len())]))
            .max_by(|a, b| {
                let d = |q: &(f64, f64)| {
                    picks
                        .iter()
                        .map(|s| (s.0 - q.0).hypot(s.1 - q.1))
                        .fold(f64::INFINITY, f64::min)
                };
                d(a).total_cmp(&d(b))
            })
            .ok_or("no candidate")?;
        picks.push(far);
        let (x, y) = far;
        let _ = write!(
            text,
            "\n[[workspace.regions]]\nlabel = {p:?}\npolygon = [[{}, {}], [{}, {}], [{}, {}], [{}, {}]]\n",
            x - half,
            y - half,
            x + half,
            y - half,
            x + half,
            y + half,
            x - half,
            y + half
        );
    }
    Ok(text)
}

/// The tasks of every map under `params.dir` (this shard's, when sharded),
/// their files written under `out/maps/`, and the maps that failed.
pub fn map_tasks(
    params: &MapParams,
    out: &Path,
    shard: Option<Slice>,
) -> Result<(Vec<MapTask>, Vec<MapFailure>), BenchError> {
    let yamls = find_maps(&params.dir)?;
    let formulas = map_formulas();
    let per_map: Vec<Result<Vec<MapTask>, MapFailure>> = yamls
        .par_iter()
        .enumerate()
        .map(|(m, yaml)| map_tasks_of(params, out, shard, &formulas, m, yaml))
        .collect();
    let mut tasks = Vec::new();
    let mut failures = Vec::new();
    for r in per_map {
        match r {
            Ok(t) => tasks.extend(t),
            Err(f) => failures.push(f),
        }
    }
    Ok((tasks, failures))
}

fn map_tasks_of(
    params: &MapParams,
    out: &Path,
    shard: Option<Slice>,
    formulas: &[String],
    m: usize,
    yaml: &Path,
) -> Result<Vec<MapTask>, MapFailure> {
    let fail = |message: String| MapFailure {
        map: yaml.to_path_buf(),
        message,
    };
    let name = map_name(&params.dir, yaml);
    let map = std::sync::Arc::new(OccupancyMap::load(yaml).map_err(|e| fail(e.to_string()))?);
    let clear = clearance(&map);
    let folder = out.join("maps").join(&name);
    std::fs::create_dir_all(&folder)
        .map_err(|e| fail(format!("{}: cannot create: {e}", folder.display())))?;
    let mut tasks = Vec::new();
    for t in 0..params.tasks {
        let index = m * params.tasks + t;
        // Every shard places every task of the map (placement is cheap and
        // decides whether the map fails), and keeps its own.
        let owned = shard.is_none_or(|s| s.owns(index));
        let mut last = String::new();
        let mut placed = None;
        for attempt in 0..ATTEMPTS {
            let seed = instance_seed(params.seed, m * 1000 + t, attempt);
            let text = place(&map, &clear, formulas, seed).map_err(|e| fail(e.clone()))?;
            let regions = folder.join(format!("task-{t}.regions.toml"));
            write_atomic(&regions, text.as_bytes())
                .map_err(|e| fail(format!("{}: cannot write: {e}", regions.display())))?;
            let imported = import_map(yaml, &regions, &ImportOptions::default())
                .map_err(|e| e.to_string())
                .and_then(|im| {
                    // A task the start cannot begin (its first letter is
                    // asked for at once), or one met at the start (its
                    // first prefix needs no iteration), is drawn again.
                    let problem = problem_of(&im.scenario, None).map_err(|e| e.to_string())?;
                    problem.check_feasible().map_err(|e| e.to_string())?;
                    if met_at_start(&problem) {
                        return Err("the task is met at the start".to_string());
                    }
                    Ok(im)
                });
            match imported {
                Ok(mut im) => {
                    let scenario_path = folder.join(format!("task-{t}.toml"));
                    im.scenario.name = format!("{}-t{t}", name.replace('/', "-"));
                    im.refer_to_map(crate::problem::import::relative_to(&folder, yaml));
                    write_atomic(&scenario_path, im.text.as_bytes()).map_err(|e| {
                        fail(format!("{}: cannot write: {e}", scenario_path.display()))
                    })?;
                    placed = Some((seed, im));
                    break;
                }
                Err(e) => last = e,
            }
        }
        let Some((seed, im)) = placed else {
            return Err(fail(format!(
                "task {t}: no placement imports in {ATTEMPTS} attempts; the last: {last}"
            )));
        };
        if !owned {
            continue;
        }
        let t_opt = Instant::now();
        let optimum = if im.traced.vertices <= params.optimum_max_vertices {
            problem_of(&im.scenario, None).ok().and_then(|p| {
                crate::optimum::optimum(&p, &crate::optimum::OptimumOptions::default())
                    .ok()
                    .map(|o| o.prefix.cost)
            })
        } else {
            None
        };
        let optimum_seconds = optimum.map(|_| t_opt.elapsed().as_secs_f64());
        tasks.push(MapTask {
            index,
            map: name.clone(),
            yaml: yaml.to_path_buf(),
            task: t,
            instance_seed: seed,
            polygons: im.traced.polygons.len(),
            vertices: im.traced.vertices,
            scenario: im.scenario,
            optimum,
            optimum_seconds,
            grid: std::sync::Arc::clone(&map),
        });
    }
    Ok(tasks)
}

/// Whether the first feasible prefix of `problem` is its start (the
/// prefix tree ends with a goal after no iteration: a task that measures
/// nothing, whatever its suffix needs).
fn met_at_start(problem: &crate::problem::Problem) -> bool {
    /// Notes how the prefix tree ended.
    struct Prefix(Option<(u64, usize)>);
    impl crate::planner::Observer for Prefix {
        fn tree_finished(
            &mut self,
            ev: &crate::planner::observer::TreeFinished<'_>,
        ) -> crate::planner::Flow {
            if ev.phase == crate::tree::Phase::Prefix && self.0.is_none() {
                self.0 = Some((ev.iterations, ev.goals));
            }
            crate::planner::observer::CONTINUE
        }
    }
    let Ok(sampler) = Strategy::UNIFORM.sampler(problem, None) else {
        return false;
    };
    let mut budget = Budget::from_config(&problem.config);
    budget.max_iterations = 1;
    budget.max_suffix_trees = 1;
    let mut planner = Planner::new(problem, sampler, Prefix(None), 0, budget);
    let _ = planner.run();
    matches!(planner.into_observer().0, Some((0, goals)) if goals > 0)
}

/// Plans `task` with `strategy` and `seed`, timing the set-up and the whole
/// run apart from the planner's own seconds.
pub fn run_map_one(
    task: &MapTask,
    strategy: Strategy,
    repeat: usize,
    params: &MapParams,
    models: Option<&Models>,
) -> MapRun {
    let seed = params.seed.wrapping_add(repeat as u64);
    let t0 = Instant::now();
    // Checked before any run (`bench_maps`), so an error here is not
    // expected; it is the run's error if it comes.
    let (configured, config_error) = match (!params.guide.is_default() || !params.set.is_empty())
        .then(|| params.configure(&task.scenario))
        .transpose()
    {
        Ok(s) => (s, None),
        Err(e) => (None, Some(e)),
    };
    let sc = configured.as_ref().unwrap_or(&task.scenario);
    let mut rec = RunRecord::empty(sc, strategy, seed);
    rec.instance = task.index;
    rec.instance_seed = task.instance_seed;
    rec.repeat = repeat;
    let mut clear_of_cells = None;
    let done = |mut rec: RunRecord, setup: f64, model_seconds: f64, clear: Option<bool>| {
        super::set_optimum(&mut rec, task.optimum);
        rec.plan = None;
        MapRun {
            map: task.map.clone(),
            task: task.task,
            run: rec,
            setup_seconds: setup,
            model_seconds,
            wall_seconds: t0.elapsed().as_secs_f64(),
            guide: None,
            clear_of_cells: clear,
            optimum_seconds: task.optimum_seconds,
        }
    };
    if let Some(e) = config_error {
        rec.error = Some(e);
        return done(rec, 0.0, 0.0, None);
    }
    let problem = match problem_of(sc, None) {
        Ok(p) => p,
        Err(e) => {
            rec.error = Some(e.to_string());
            return done(rec, t0.elapsed().as_secs_f64(), 0.0, None);
        }
    };
    // The networks' bucket, optimised on its first use in the benchmark
    // (the models are shared): timed apart from the set-up.
    let mut model_seconds = 0.0;
    if let (true, Some(m)) = (strategy.needs_models(), models) {
        let t = Instant::now();
        #[cfg(feature = "nn")]
        if let Ok(g) = crate::nn::encode::encode_automaton(&problem) {
            let _ = m.prepare(g.num_nodes);
        }
        #[cfg(not(feature = "nn"))]
        let _ = m;
        model_seconds = t.elapsed().as_secs_f64();
    }
    let sampler = match strategy.sampler(&problem, models) {
        Ok(s) => s,
        Err(e) => {
            rec.error = Some(e.to_string());
            return done(
                rec,
                t0.elapsed().as_secs_f64() - model_seconds,
                model_seconds,
                None,
            );
        }
    };
    let setup = t0.elapsed().as_secs_f64() - model_seconds;
    let mut budget = Budget::from_config(&problem.config);
    budget.max_iterations = params.max_iterations;
    let until = Termination::from(budget).with_time_cap(cap_of(params.time_cap_seconds));
    let mut planner = Planner::new(&problem, sampler, NoopObserver, seed, until);
    let result = planner.run();
    let guide = planner.sampler().guide();
    rec.record(sc, &result);
    if let Ok(out) = &result {
        // Valid: `check`, and off every obstacle cell of the map itself.
        let clear = [&out.plan.prefix, &out.plan.suffix].iter().all(|path| {
            path.windows(2).all(|w| {
                task.grid
                    .segment_meets_obstacle_cell(&w[0], &w[1], true)
                    .is_none()
            })
        });
        clear_of_cells = Some(clear);
        rec.valid = rec.valid.map(|v| v && clear);
    }
    MapRun {
        guide,
        ..done(rec, setup, model_seconds, clear_of_cells)
    }
}

/// Every run of the benchmark on `tasks`, in a fixed order (task, strategy,
/// repeat) whatever the threads; `tick` after each.
pub fn run_maps(
    params: &MapParams,
    tasks: &[MapTask],
    models: Option<&Models>,
    tick: &(dyn Fn() + Sync),
) -> Vec<MapRun> {
    let jobs: Vec<(usize, Strategy, usize)> = (0..tasks.len())
        .flat_map(|k| {
            params
                .strategies
                .iter()
                .flat_map(move |&s| (0..params.repeats).map(move |r| (k, s, r)))
        })
        .collect();
    jobs.par_iter()
        .map(|&(k, s, r)| {
            let run = run_map_one(&tasks[k], s, r, params, models);
            tick();
            run
        })
        .collect()
}

/// The columns of `maps.csv`, in order, with their meaning.
pub const MAP_COLUMNS: [(&str, &str); 25] = [
    ("map", "the map's path below the folder, without `.yaml`"),
    ("task", "the task's index on its map"),
    ("instance", "the task's index over all maps"),
    (
        "instance_seed",
        "the seed its formula and regions were placed with",
    ),
    ("formula", "the LTL task"),
    ("strategy", "the strategy"),
    ("repeat", "repeat index, from 0"),
    ("seed", "the planner's seed"),
    ("found", "whether a plan was found"),
    (
        "valid",
        "whether it passes `nngtl check` and stays off the map's obstacle cells (empty without a plan)",
    ),
    (
        "clear_of_cells",
        "whether every segment stays off the open squares of the map's occupied and unknown cells (empty without a plan)",
    ),
    (
        "stop",
        "`found`, `budget`, `time-cap`, `total-iterations`, `stopped` or `error`",
    ),
    (
        "iterations",
        "prefix iterations to the first feasible prefix",
    ),
    ("nodes", "prefix tree nodes then"),
    (
        "planner_seconds",
        "planner seconds to the first feasible prefix",
    ),
    (
        "inference_seconds",
        "network seconds for the prefix tree (nn)",
    ),
    (
        "setup_seconds",
        "building the problem and the sampler (automaton, visibility graph or grid guide, encodings)",
    ),
    (
        "model_seconds",
        "optimising the networks' node bucket (nn; 0 once the shared models have it)",
    ),
    (
        "wall_seconds",
        "the whole run: set-up, the networks' bucket, both trees, inference, the check",
    ),
    (
        "guide",
        "the guide S-5 used, graph or grid (what guide = \"auto\" chose); empty where none was built (uniform; nn before a waypoint)",
    ),
    ("length", "length of the first feasible prefix"),
    (
        "optimum",
        "the task's optimal prefix length, where affordable",
    ),
    (
        "optimum_seconds",
        "seconds `nngtl optimum`'s search took for the task (empty where not run)",
    ),
    ("length_over_optimum", "length / optimum"),
    ("error", "the planner's message when no plan was found"),
];

/// `maps.csv`'s text.
pub fn map_csv(runs: &[MapRun]) -> String {
    let mut s = String::new();
    let head: Vec<String> = MAP_COLUMNS.iter().map(|c| c.0.to_string()).collect();
    super::csv::line(&mut s, &head);
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for m in runs {
        let r = &m.run;
        let fields = [
            m.map.clone(),
            m.task.to_string(),
            r.instance.to_string(),
            r.instance_seed.to_string(),
            r.formula.clone(),
            r.strategy.name().to_string(),
            r.repeat.to_string(),
            r.seed.to_string(),
            r.found.to_string(),
            r.valid.map(|v| v.to_string()).unwrap_or_default(),
            m.clear_of_cells.map(|v| v.to_string()).unwrap_or_default(),
            r.stop.name().to_string(),
            r.iterations.to_string(),
            r.nodes.to_string(),
            r.seconds.to_string(),
            r.inference_seconds.to_string(),
            m.setup_seconds.to_string(),
            m.model_seconds.to_string(),
            m.wall_seconds.to_string(),
            m.guide.map(|g| g.name().to_string()).unwrap_or_default(),
            r.length.to_string(),
            opt(r.optimum),
            opt(m.optimum_seconds),
            opt(r.length_over_optimum),
            r.error.clone().unwrap_or_default(),
        ];
        super::csv::line(&mut s, &fields);
    }
    s
}

/// One strategy's figures over a set of runs (medians over found runs for
/// iterations and seconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapSummary {
    /// The map (or `all`).
    pub map: String,
    /// The strategy.
    pub strategy: Strategy,
    /// Runs.
    pub runs: usize,
    /// Runs that found a plan.
    pub found: usize,
    /// Found plans that pass the check.
    pub valid: usize,
    /// Prefix iterations (found runs).
    pub iterations: Center,
    /// Planner seconds to the first prefix (found runs).
    pub planner_seconds: Center,
    /// Set-up seconds (every run).
    pub setup_seconds: Center,
    /// Whole-run seconds (every run).
    pub wall_seconds: Center,
    /// First prefix over the optimum (found runs with an optimum).
    pub length_over_optimum: Center,
    /// The optimum's seconds, one per task that has one.
    pub optimum_seconds: Center,
}

/// The summary of `runs` per map and over all maps, strategies in `order`.
pub fn summarize_maps(runs: &[MapRun], order: &[Strategy]) -> Vec<MapSummary> {
    let mut maps: Vec<&str> = runs.iter().map(|r| r.map.as_str()).collect();
    maps.sort_unstable();
    maps.dedup();
    let mut out = Vec::new();
    for map in maps.iter().copied().map(Some).chain([None]) {
        for &s in order {
            let rs: Vec<&MapRun> = runs
                .iter()
                .filter(|r| r.run.strategy == s && map.is_none_or(|m| r.map == m))
                .collect();
            let found: Vec<&&MapRun> = rs.iter().filter(|r| r.run.found).collect();
            let c = |f: &dyn Fn(&MapRun) -> Option<f64>, from: &[&MapRun]| {
                let mut v: Vec<f64> = from.iter().filter_map(|r| f(r)).collect();
                Center::of(&mut v)
            };
            let found_runs: Vec<&MapRun> = found.iter().map(|r| **r).collect();
            out.push(MapSummary {
                map: map.unwrap_or("all").to_string(),
                strategy: s,
                runs: rs.len(),
                found: found.len(),
                valid: found.iter().filter(|r| r.run.valid == Some(true)).count(),
                iterations: c(&|r| Some(r.run.iterations as f64), &found_runs),
                planner_seconds: c(&|r| Some(r.run.seconds), &found_runs),
                setup_seconds: c(&|r| Some(r.setup_seconds), &rs),
                wall_seconds: c(&|r| Some(r.wall_seconds), &rs),
                length_over_optimum: c(&|r| r.run.length_over_optimum, &found_runs),
                optimum_seconds: {
                    let mut v: Vec<f64> = rs
                        .iter()
                        .filter(|r| r.run.repeat == 0)
                        .filter_map(|r| r.optimum_seconds)
                        .collect();
                    Center::of(&mut v)
                },
            });
        }
    }
    out
}

/// The summary as a plain-text table, with the failed maps below it.
pub fn maps_table(
    summary: &[MapSummary],
    failures: &[MapFailure],
    model_load_seconds: Option<f64>,
) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:<28} {:<10} {:>9} {:>10} {:>11} {:>9} {:>9} {:>9}",
        "map", "strategy", "found", "iter med", "planner ms", "setup ms", "wall ms", "len/opt"
    );
    for s in summary {
        let lo = if s.length_over_optimum.count > 0 {
            format!("{:.3}", s.length_over_optimum.median)
        } else {
            "-".into()
        };
        let _ = writeln!(
            t,
            "{:<28} {:<10} {:>9} {:>10} {:>11.1} {:>9.1} {:>9.1} {:>9}",
            s.map,
            s.strategy.name(),
            format!("{}/{}", s.found, s.runs),
            s.iterations.median.round(),
            s.planner_seconds.median * 1e3,
            s.setup_seconds.median * 1e3,
            s.wall_seconds.median * 1e3,
            lo
        );
    }
    // The exact search per map (the same tasks for every strategy).
    let mut done: Vec<&str> = Vec::new();
    for s in summary {
        if s.map == "all" || done.contains(&s.map.as_str()) || s.optimum_seconds.count == 0 {
            continue;
        }
        done.push(&s.map);
        let _ = writeln!(
            t,
            "{:<28} optimum    {:>9} {:>10} {:>11.1} (median ms per task of `nngtl optimum`'s search)",
            s.map,
            format!("{} tasks", s.optimum_seconds.count),
            "-",
            s.optimum_seconds.median * 1e3,
        );
    }
    if let Some(l) = model_load_seconds {
        let _ = writeln!(
            t,
            "models loaded once for every run in {:.1} ms (not in the set-up above)",
            l * 1e3
        );
    }
    for f in failures {
        let _ = writeln!(t, "map failed: {}: {}", f.map.display(), f.message);
    }
    let _ = writeln!(t, "{} map(s) failed", failures.len());
    t
}

/// Writes `maps.json` (parameters and failures), `maps.csv`,
/// `maps_summary.json`, `maps_table.txt` and `maps_iterations.svg` to `out`
/// (each to a temporary name, then renamed). Returns the table's text.
pub fn write_map_outputs(
    out: &Path,
    params: &MapParams,
    shard: Option<Slice>,
    runs: &[MapRun],
    failures: &[MapFailure],
    model_load_seconds: Option<f64>,
) -> Result<String, BenchError> {
    std::fs::create_dir_all(out).map_err(|source| BenchError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let summary = summarize_maps(runs, &params.strategies);
    let table = maps_table(&summary, failures, model_load_seconds);
    let io = |p: PathBuf, bytes: &[u8]| {
        write_atomic(&p, bytes).map_err(|source| BenchError::Io { path: p, source })
    };
    let file = MapsFile {
        format: MAPS_FORMAT.to_string(),
        params: params.clone(),
        failures: failures.to_vec(),
        model_load_seconds,
        shard: shard.map(|s| format!("{}/{}", s.index, s.of)),
    };
    io(out.join("maps.json"), json(&file).as_bytes())?;
    io(out.join("maps.csv"), map_csv(runs).as_bytes())?;
    io(out.join("maps_summary.json"), json(&summary).as_bytes())?;
    io(out.join("maps_table.txt"), table.as_bytes())?;
    let rows: Vec<super::plot::BoxRow> = summary
        .iter()
        .filter(|s| s.map != "all")
        .map(|s| super::plot::BoxRow {
            label: format!("{} {}", s.map, s.strategy.name()),
            strategy: s.strategy,
            values: runs
                .iter()
                .filter(|r| r.map == s.map && r.run.strategy == s.strategy && r.run.found)
                .map(|r| r.run.iterations as f64)
                .collect(),
        })
        .collect();
    io(
        out.join("maps_iterations.svg"),
        super::plot::box_plot(
            "First-prefix iterations per map",
            "iterations (log)",
            true,
            &rows,
        )
        .as_bytes(),
    )?;
    Ok(table)
}

/// Reads `maps.csv` text (from `path`, for messages) back into runs.
pub fn read_map_csv(path: &Path, text: &str) -> Result<Vec<MapRun>, BenchError> {
    let rows = super::csv::rows_of(path, text, &MAP_COLUMNS)?;
    let mut out = Vec::new();
    for (line, r) in rows {
        let bad = |col: &str| BenchError::Csv {
            path: path.to_path_buf(),
            line,
            message: format!("column {col}: cannot read '{}'", field(&r, col)),
        };
        let num = |col: &str| field(&r, col).parse::<f64>().map_err(|_| bad(col));
        let int = |col: &str| field(&r, col).parse::<u64>().map_err(|_| bad(col));
        let opt_f = |col: &str| match field(&r, col) {
            "" => Ok(None),
            v => v.parse::<f64>().map(Some).map_err(|_| bad(col)),
        };
        let opt_b = |col: &str| match field(&r, col) {
            "" => Ok(None),
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            _ => Err(bad(col)),
        };
        let map = field(&r, "map").to_string();
        let task = int("task")? as usize;
        let strategy = Strategy::parse(field(&r, "strategy")).map_err(|_| bad("strategy"))?;
        let error = field(&r, "error");
        out.push(MapRun {
            run: RunRecord {
                instance: int("instance")? as usize,
                scenario: format!("{}-t{task}", map.replace('/', "-")),
                formula: field(&r, "formula").to_string(),
                instance_seed: int("instance_seed")?,
                class: super::TaskClass::Unclassified,
                strategy,
                repeat: int("repeat")? as usize,
                seed: int("seed")?,
                found: opt_b("found")?.ok_or_else(|| bad("found"))?,
                valid: opt_b("valid")?,
                stop: StopKind::parse(field(&r, "stop")).ok_or_else(|| bad("stop"))?,
                error: (!error.is_empty()).then(|| error.to_string()),
                iterations: int("iterations")?,
                nodes: int("nodes")? as usize,
                seconds: num("planner_seconds")?,
                inference_seconds: num("inference_seconds")?,
                length: num("length")?,
                optimum: opt_f("optimum")?,
                length_over_optimum: opt_f("length_over_optimum")?,
                suffix_iterations: 0,
                total_cost: 0.0,
                plan: None,
            },
            map,
            task,
            setup_seconds: num("setup_seconds")?,
            model_seconds: num("model_seconds")?,
            wall_seconds: num("wall_seconds")?,
            guide: match field(&r, "guide") {
                "" => None,
                "graph" => Some(crate::workspace::GuideMode::Graph),
                "grid" => Some(crate::workspace::GuideMode::Grid),
                _ => return Err(bad("guide")),
            },
            clear_of_cells: opt_b("clear_of_cells")?,
            optimum_seconds: opt_f("optimum_seconds")?,
        });
    }
    Ok(out)
}

/// The value of column `col` in a `maps.csv` row.
fn field<'a>(r: &'a [String], col: &str) -> &'a str {
    MAP_COLUMNS
        .iter()
        .position(|c| c.0 == col)
        .and_then(|k| r.get(k))
        .map_or("", String::as_str)
}

/// Whether `dir` holds a map benchmark (`maps.json`).
pub fn is_maps_dir(dir: &Path) -> bool {
    dir.join("maps.json").is_file()
}

/// Combines the directories of `bench --maps ... --shard I/N` runs: the same
/// parameters in each, every row once, in the benchmark's order (task,
/// strategy, repeat); the maps that failed, once each.
pub fn merge_maps(dirs: &[PathBuf]) -> Result<MergedMaps, BenchError> {
    let mut params: Option<MapParams> = None;
    let mut runs: Vec<MapRun> = Vec::new();
    let mut failures: Vec<MapFailure> = Vec::new();
    let mut load = None;
    let mut shards: Option<(usize, Vec<bool>)> = None;
    let mut keys = std::collections::HashSet::new();
    for dir in dirs {
        let json = dir.join("maps.json");
        let text = std::fs::read_to_string(&json).map_err(|source| BenchError::Io {
            path: json.clone(),
            source,
        })?;
        let file: MapsFile = serde_json::from_str(&text).map_err(|e| BenchError::Dir {
            path: json.clone(),
            message: format!("not a map benchmark's maps.json: {e}"),
        })?;
        if file.format != MAPS_FORMAT {
            return Err(BenchError::Dir {
                path: json,
                message: format!("format '{}', expected '{MAPS_FORMAT}'", file.format),
            });
        }
        match &params {
            None => params = Some(file.params.clone()),
            Some(p) if *p != file.params => {
                return Err(BenchError::Dir {
                    path: dir.clone(),
                    message: format!(
                        "ran with other parameters than {} (compare their maps.json)",
                        dirs[0].display()
                    ),
                });
            }
            Some(_) => {}
        }
        load = load.or(file.model_load_seconds);
        for f in file.failures {
            if !failures.iter().any(|g| g.map == f.map) {
                failures.push(f);
            }
        }
        match (file.shard.as_deref(), &mut shards) {
            (Some(s), shards) => {
                let s: Slice = s.parse().map_err(|e: String| BenchError::Dir {
                    path: json.clone(),
                    message: e,
                })?;
                match shards {
                    None => *shards = Some((s.of, vec![false; s.of])),
                    Some((n, _)) if *n != s.of => {
                        return Err(BenchError::Dir {
                            path: dir.clone(),
                            message: format!("a shard of {} where the others are of {n}", s.of),
                        });
                    }
                    Some(_) => {}
                }
                if let Some((_, seen)) = shards {
                    if seen[s.index - 1] {
                        return Err(BenchError::Dir {
                            path: dir.clone(),
                            message: format!(
                                "shard {}/{} is in another directory too",
                                s.index, s.of
                            ),
                        });
                    }
                    seen[s.index - 1] = true;
                }
            }
            (None, _) => {
                return Err(BenchError::Dir {
                    path: dir.clone(),
                    message: "not a shard (maps.json has no shard); merge takes the directories of sharded runs".into(),
                });
            }
        }
        let csv = dir.join("maps.csv");
        let text = std::fs::read_to_string(&csv).map_err(|source| BenchError::Io {
            path: csv.clone(),
            source,
        })?;
        for run in read_map_csv(&csv, &text)? {
            let key = (run.run.instance, run.run.strategy.name(), run.run.repeat);
            if !keys.insert(key) {
                return Err(BenchError::Dir {
                    path: csv.clone(),
                    message: format!(
                        "task {} ({} task {}) {} repeat {} is in another shard too",
                        run.run.instance,
                        run.map,
                        run.task,
                        run.run.strategy.name(),
                        run.run.repeat
                    ),
                });
            }
            runs.push(run);
        }
    }
    let params = params.ok_or_else(|| BenchError::Options("no directories to merge".into()))?;
    if let Some((n, seen)) = &shards
        && let Some(k) = seen.iter().position(|s| !s)
    {
        return Err(BenchError::Options(format!(
            "shard {}/{n} is missing: merge takes every shard's directory",
            k + 1
        )));
    }
    if let Some(r) = runs
        .iter()
        .find(|r| !params.strategies.contains(&r.run.strategy))
    {
        return Err(BenchError::Options(format!(
            "a run of {}, which the benchmark's strategies do not list",
            r.run.strategy.name()
        )));
    }
    let order = |s: Strategy| params.strategies.iter().position(|&x| x == s);
    runs.sort_by_key(|r| (r.run.instance, order(r.run.strategy), r.run.repeat));
    failures.sort_by(|a, b| a.map.cmp(&b.map));
    Ok(MergedMaps {
        params,
        runs,
        failures,
        model_load_seconds: load,
    })
}

/// What [`merge_maps`] combines.
#[derive(Clone, Debug)]
pub struct MergedMaps {
    /// The shards' parameters.
    pub params: MapParams,
    /// Every run, in the benchmark's order.
    pub runs: Vec<MapRun>,
    /// The maps that failed, once each.
    pub failures: Vec<MapFailure>,
    /// The first shard's model load time.
    pub model_load_seconds: Option<f64>,
}

/// Pretty JSON (of plain data, which cannot fail to serialise).
fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_default()
}

/// The format tag of `maps.json`.
pub const MAPS_FORMAT: &str = "nngtl-bench-maps-1";

/// `maps.json`: what the benchmark ran and which maps failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapsFile {
    /// [`MAPS_FORMAT`].
    pub format: String,
    /// The parameters.
    pub params: MapParams,
    /// The maps that could not be benchmarked.
    pub failures: Vec<MapFailure>,
    /// Seconds the models took to load, once for every run.
    pub model_load_seconds: Option<f64>,
    /// `I/N` when this directory is one shard of the benchmark.
    #[serde(default)]
    pub shard: Option<String>,
}
