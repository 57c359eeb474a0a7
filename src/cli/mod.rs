//! The `nngtl` command line: a thin layer over the library that turns errors
//! into friendly messages and non-zero exits. One `*_cmd` function per
//! subcommand; what needs the `rerun` feature lives in `cli/record.rs`
//! (without it, `cli/no_record.rs` says which feature a command needs).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use std::ffi::OsString;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

use crate::buchi::{self, TranslateOptions};
use crate::check::check_plan;
use crate::nn::{ModelError, ModelSource};
use crate::plan::PlanFile;
use crate::planner::{Budget, PlanError, Planner, Termination};
use crate::problem::{Problem, Scenario};
use crate::sampling::{Assignment, Registry, Strategy, StrategyError, models_for};
use crate::util::write_atomic;

#[cfg(feature = "rerun")]
#[path = "record.rs"]
mod record;
#[cfg(not(feature = "rerun"))]
#[path = "no_record.rs"]
mod record;

mod debug;

/// `println!` that treats a closed pipe (e.g. `nngtl nba ... | head`) as the end
/// of the output rather than a panic, and never stops the command.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut stdout = std::io::stdout().lock();
        if let Err(e) = writeln!(stdout, $($arg)*) {
            // A closed pipe ends the printing, never the work (files still get written).
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                eprintln!("warning: cannot write to standard output: {e}");
            }
        }
    }};
}
// For the submodules (`record`: only with the `rerun` feature).
#[cfg_attr(not(feature = "rerun"), allow(unused_imports))]
pub(crate) use out;

/// NNgTL: TL-RRT* planning for LTL robot tasks, with a Rerun visual debugger.
#[derive(Parser, Debug)]
#[command(name = "nngtl", version, about, long_about = None)]
struct Cli {
    /// Run the networks on tract's generic kernels (x86-64 only): no
    /// CPU-specific instructions, so every x86-64 machine computes the same
    /// outputs and the same nn plans, at about 1.5x the networks' time (for
    /// comparing a plan between machines, as in a bug report).
    #[cfg(feature = "nn")]
    #[arg(long, global = true)]
    portable_kernels: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    Text,
    Hoa,
    Dot,
    Json,
}

/// Seed and budget of a planning run.
#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Seed of every random choice (the same for every strategy).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Iteration budget of each tree (default: the scenario's, else 4000).
    #[arg(long)]
    max_iterations: Option<u64>,
    /// Keep growing each tree N more iterations after its first goal; return the cheapest plan.
    #[arg(long, default_value_t = 0)]
    refine: u64,
    /// Stop the whole run (every tree together) after N iterations.
    #[arg(long)]
    max_total_iterations: Option<u64>,
    /// A strategy's setting (its `[sampler.TABLE]` key; the ablation arms
    /// read nn's table) or the planner's (`planner.KEY`), over the
    /// scenario's; repeatable. E.g. `--set nn.heat_power=2 --set biased.y_rand=0.5`.
    #[arg(long = "set", value_name = "STRATEGY.KEY=VALUE")]
    set: Vec<Assignment>,
    /// Deprecated: `--set biased.p_region=P --set nn.p_region=P`.
    #[arg(long, value_parser = unit_interval, hide = true)]
    p_region: Option<f64>,
    /// Deprecated: `--set nn.heat_power=P`.
    #[arg(long, value_parser = heat_power, hide = true)]
    heat_power: Option<f64>,
    /// The near set of each extension: RRT*'s radius, or, once a tree
    /// refines, the k nearest nodes (flat work per iteration on long
    /// refinements; overrides `[planner] neighbours`, default radius).
    #[arg(long, value_enum)]
    neighbours: Option<crate::problem::config::Neighbours>,
    /// Deprecated: `--set biased.guide=grid --set nn.guide=grid`.
    #[arg(long, value_enum, hide = true)]
    guide: Option<crate::workspace::GuideMode>,
}

/// A heatmap power on the command line.
fn heat_power(s: &str) -> Result<f64, String> {
    let max = crate::sampling::settings::MAX_HEAT_POWER;
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= max => Ok(v),
        _ => Err(format!("'{s}' is not a number in (0, {max}]")),
    }
}

/// A probability on the command line.
fn unit_interval(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a number in [0, 1]")),
    }
}

/// Runs above this many iterations at most are announced before they start.
const ANNOUNCE_ITERATIONS: u64 = 100_000;

impl RunArgs {
    /// The budget of a problem, with these overrides.
    fn budget(&self, problem: &Problem) -> Budget {
        let mut budget = Budget::from_config(&problem.config);
        if let Some(n) = self.max_iterations {
            budget.max_iterations = n;
        }
        budget.refine = self.refine;
        budget
    }

    /// Every setting the command line makes: the deprecated flags' (each
    /// with a note saying its `--set` form), then `--set`'s.
    fn assignments(&self) -> Vec<Assignment> {
        let mut out: Vec<Assignment> = Vec::new();
        for (flag, sets) in
            crate::sampling::deprecated_flags(self.p_region, self.heat_power, self.guide)
        {
            let forms: Vec<String> = sets.iter().map(|s| format!("--set {s}")).collect();
            eprintln!("note: {flag} is deprecated: it is {}", forms.join(" "));
            out.extend(sets);
        }
        out.extend(self.set.iter().cloned());
        out
    }

    /// The scenario at `path` as this command line plans it: its notes
    /// printed, `--neighbours` and every setting applied, its
    /// `[sampler.*]` tables checked against `registry`.
    fn scenario(&self, path: &Path, registry: &Registry) -> Result<Scenario, String> {
        let mut sc = Scenario::load(path).map_err(|e| e.to_string())?;
        for note in &sc.notes {
            eprintln!("note: {note}");
        }
        if let Some(n) = self.neighbours {
            sc.planner.neighbours = n;
        }
        crate::sampling::apply_all(&self.assignments(), &mut sc, registry)?;
        crate::sampling::check_tables(&sc, registry)?;
        Ok(sc)
    }

    /// The run's termination: `budget`, and `--max-total-iterations`.
    fn termination(&self, budget: Budget) -> Termination {
        let t = Termination::from(budget);
        match self.max_total_iterations {
            Some(n) => t.with_max_total_iterations(n),
            None => t,
        }
    }
}

/// The most iterations a run of `budget` may take over all its trees: the
/// prefix tree's, then each suffix tree's (the prefix tree may resume once
/// per failed round of suffix trees; not counted).
fn most_iterations(budget: Budget, problem: &Problem) -> u64 {
    let suffix_trees = match budget.max_suffix_trees {
        0 => problem.automaton.num_states().max(1) as u64,
        n => n as u64,
    };
    let per_tree = budget.max_iterations.saturating_add(budget.refine);
    per_tree.saturating_mul(suffix_trees.saturating_add(1))
}

/// Before a long run: how many iterations it may take (`runs` of them).
/// Returns the most iterations of all the runs together: `u64::MAX` when
/// the suffix trees are not limited (`max_suffix_trees = 0`, one per prefix
/// goal) and no `--max-total-iterations` caps the run.
fn announce(run: &RunArgs, budget: Budget, problem: &Problem, runs: usize) -> u64 {
    let most = most_iterations(budget, problem);
    let most = run.max_total_iterations.map_or(most, |n| n.min(most));
    let all = most.saturating_mul(runs as u64);
    let bound = match (budget.max_suffix_trees, run.max_total_iterations) {
        (0, None) => u64::MAX,
        _ => all,
    };
    if all > ANNOUNCE_ITERATIONS {
        eprintln!(
            "note: up to {most} iterations per run ({} per tree, {} suffix tree(s) at most{}); \
             cap the whole run with --max-total-iterations N",
            budget.max_iterations.saturating_add(budget.refine),
            match budget.max_suffix_trees {
                0 => "no limit: one per prefix goal".to_string(),
                n => n.to_string(),
            },
            if budget.refine > 0 {
                ", --refine counts in every tree"
            } else {
                ""
            }
        );
    }
    bound
}

/// Where the networks come from.
#[derive(clap::Args, Debug)]
struct ModelArgs {
    /// Directory of the neural-network models (NN strategy); default:
    /// $NNGTL_MODELS, else the models embedded in this binary.
    #[arg(long)]
    models: Option<PathBuf>,
}

/// Where a recording goes.
#[derive(clap::Args, Debug)]
struct RecordArgs {
    /// Record every iteration into this Rerun file (`FILE.rrd.partial` until the run ends).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Stream live to a running Rerun viewer (optionally at this URL).
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    connect: Option<String>,
    /// Start a Rerun viewer (`pip install rerun-sdk==0.36.3`) and stream to it.
    #[arg(long, conflicts_with = "connect")]
    spawn: bool,
    /// Record only every K-th iteration of each tree's refinement (after its
    /// first goal), plus every iteration that finds a goal or improves the
    /// tree's best goal cost; the tree is whole at every iteration recorded.
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    #[cfg_attr(not(feature = "rerun"), allow(dead_code))]
    record_every: u64,
    /// Whether the file ends with its chunk index (Rerun's RRD footer, which
    /// lets viewers seek; the recorder holds about 6.8 KB per chunk of it
    /// until the file is finished). `auto`: for runs of at most 200,000
    /// iterations in all (the announced cap, all strategies; none with
    /// `max_suffix_trees = 0` and no --max-total-iterations); without it the
    /// recorder's memory stays bounded and `rerun rrd merge FILE -o OUT` writes a copy with it.
    #[arg(long, value_enum, default_value_t = RecordIndex::Auto)]
    #[cfg_attr(not(feature = "rerun"), allow(dead_code))]
    record_index: RecordIndex,
}

/// `--record-index`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
enum RecordIndex {
    /// Write it when the run is at most [`INDEX_ITERATIONS`] iterations.
    Auto,
    /// Always write it.
    Always,
    /// Never write it.
    Never,
}

/// Above this many iterations in all, `--record-index auto` leaves the
/// chunk index out (about 11,000 chunks, 75 MB of it, at this size on patrol).
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
const INDEX_ITERATIONS: u64 = 200_000;

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the Büchi automaton of an LTL formula.
    Nba(NbaArgs),
    /// Plan a path satisfying the scenario's task.
    Plan(PlanArgs),
    /// Plan under a prompt: break on an event or a condition, step, ask why, go back; a live viewer follows.
    Debug(debug::DebugArgs),
    /// Run several strategies on one scenario into one recording, side by side.
    #[cfg_attr(
        not(feature = "rerun"),
        command(
            about = "Run several strategies into one recording (needs the `rerun` feature, off in this build)"
        )
    )]
    Compare(CompareArgs),
    /// Rerun the planner from what a recording holds and say whether it gets the same plan.
    #[cfg_attr(
        not(feature = "rerun"),
        command(about = "Rerun a recording's runs (needs the `rerun` feature, off in this build)")
    )]
    Reproduce(ReproduceArgs),
    /// Draw a recording's workspace, trees and plan into a PNG, without a viewer.
    #[cfg_attr(
        not(feature = "rerun"),
        command(about = "Draw a recording (needs the `rerun` feature, off in this build)")
    )]
    Render(RenderArgs),
    /// Validate a plan against its scenario (geometry and LTL semantics), independently of the planner.
    Check(CheckArgs),
    /// Write random scenarios from the published generator.
    Generate(GenerateArgs),
    /// The cheapest prefix and plan under the planner's transition rule (a roadmap search).
    Optimum(OptimumArgs),
    /// Training data for the networks: `.npz` shards and a `manifest.json`.
    Dataset(DatasetArgs),
    /// Model files: which models are used, and that they load and run in tract.
    #[command(subcommand)]
    #[cfg_attr(
        not(feature = "nn"),
        command(about = "Model files (needs the `nn` feature, off in this build)")
    )]
    Models(ModelsCommand),
    /// The paper's Table I on generated instances, against each instance's
    /// optimum; `bench merge` combines shards.
    Bench(BenchArgs),
    /// Import a ROS occupancy map (map_server / Nav2 YAML with a PGM or PNG) and a regions file as a scenario.
    ImportMap(ImportMapArgs),
}

/// `nngtl nba`: print the Büchi automaton of an LTL formula.
#[derive(clap::Args, Debug)]
struct NbaArgs {
    /// The formula, in paper/ltl2ba or Spot syntax (quote it).
    formula: String,
    /// The planning automaton: propositions are pairwise exclusive.
    #[arg(long)]
    exclusive: bool,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Refuse formulas whose automata would exceed this many states.
    #[arg(long, default_value_t = TranslateOptions::default().max_states)]
    max_states: usize,
}

/// `nngtl plan`: plan a path satisfying the scenario's task.
#[derive(clap::Args, Debug)]
struct PlanArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Sampling strategy.
    #[arg(long, default_value = "biased")]
    strategy: String,
    #[command(flatten)]
    run: RunArgs,
    /// Write the plan as JSON.
    #[arg(long)]
    plan_out: Option<PathBuf>,
    /// Use this automaton (HOA v1, e.g. from Spot) instead of translating the formula.
    #[arg(long)]
    automaton: Option<PathBuf>,
    #[command(flatten)]
    models: ModelArgs,
    #[command(flatten)]
    record: RecordArgs,
    /// Also draw the workspace, the trees and the plan into this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Print only errors.
    #[arg(long, short)]
    quiet: bool,
}

/// `nngtl compare`: run several strategies on one scenario into one recording, side by side.
#[derive(clap::Args, Debug)]
struct CompareArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Strategies, comma separated (default: the paper's three, uniform,
    /// biased, nn; the ablation arms and any other registered strategy on request).
    #[arg(long, value_delimiter = ',')]
    strategies: Vec<String>,
    #[command(flatten)]
    run: RunArgs,
    /// Directory of the neural-network models (NN strategy); default:
    /// $NNGTL_MODELS, else the models embedded in this binary.
    #[arg(long)]
    models: Option<PathBuf>,
    #[command(flatten)]
    record: RecordArgs,
}

/// `nngtl reproduce`: rerun the planner from what a recording holds and say whether it gets the same plan.
#[derive(clap::Args, Debug)]
struct ReproduceArgs {
    /// A recording written by `plan --record` or `compare` (an interrupted run's `.rrd.partial` too).
    recording: PathBuf,
    /// Directory of the neural-network models (NN runs; their hashes must
    /// match the recording's); default: $NNGTL_MODELS, else the embedded models.
    #[arg(long)]
    models: Option<PathBuf>,
}

/// `nngtl render`: draw a recording's workspace, trees and plan into a PNG, without a viewer.
#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// The recording.
    recording: PathBuf,
    /// The picture to write.
    #[arg(long)]
    png: PathBuf,
    /// Which run of a `compare` recording (default: the first).
    #[arg(long)]
    strategy: Option<String>,
    /// Pixels along the workspace's longer side.
    #[arg(long, default_value_t = 800, value_parser = clap::value_parser!(u32).range(16..=8192))]
    size: u32,
}

/// `nngtl check`: validate a plan against its scenario (geometry and LTL semantics), independently of the planner.
#[derive(clap::Args, Debug)]
struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Plan file (JSON), as written by `plan --plan-out`.
    plan: PathBuf,
}

/// `nngtl generate`: write random scenarios from the published generator.
#[derive(clap::Args, Debug)]
struct GenerateArgs {
    /// Output directory.
    out_dir: PathBuf,
    /// How many scenarios.
    #[arg(long)]
    count: usize,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Formula pool (one formula per line, propositions a..g); default: the shipped corpus.
    #[arg(long)]
    corpus: Option<PathBuf>,
    /// Draw floor plans instead (rooms, corridors, doors, shelving,
    /// pillars, sensor noise; 10-100 m at 5-10 cm): per plan a ROS map
    /// (PGM + YAML), a regions file and the imported scenario, ready for
    /// `plan` and `bench --maps OUT_DIR`.
    #[arg(long)]
    floorplans: bool,
}

/// `nngtl bench`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
struct BenchArgs {
    #[command(subcommand)]
    action: Option<BenchAction>,
    /// Generated instances to run (drawn independently of the training set).
    #[arg(long, default_value_t = 240)]
    instances: usize,
    /// Seed of the instances and of the planners.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Strategies, comma separated (default: the paper's three, uniform,
    /// biased, nn; the ablation arms and any other registered strategy on request).
    #[arg(long, value_delimiter = ',')]
    strategies: Vec<String>,
    /// A strategy's setting (`STRATEGY.KEY=VALUE`, its `[sampler.TABLE]`
    /// key) for every run; repeatable.
    #[arg(long = "set", value_name = "STRATEGY.KEY=VALUE")]
    set: Vec<Assignment>,
    /// Deprecated: `--set biased.p_region=P --set nn.p_region=P`.
    #[arg(long, value_parser = unit_interval, hide = true)]
    p_region: Option<f64>,
    /// Deprecated: `--set nn.heat_power=P`.
    #[arg(long, value_parser = heat_power, hide = true)]
    heat_power: Option<f64>,
    /// `[planner] neighbours` for every run and every `--tree-sizes`
    /// workload: RRT*'s radius (the default, the paper's) or the k nearest.
    #[arg(long, value_enum)]
    neighbours: Option<crate::problem::config::Neighbours>,
    /// Where biased and nn find the next vertex toward a target in every
    /// run: `auto` (the default: the exact visibility graph up to 2,500
    /// obstacle corners, the grid guide on maps of more), `graph` or `grid`
    /// (`--set biased.guide=grid --set nn.guide=grid` for generated instances).
    #[arg(long, value_enum)]
    guide: Option<crate::workspace::GuideMode>,
    /// Planner seeds per instance and strategy (seed, seed+1, ...).
    #[arg(long, default_value_t = 1)]
    repeats: usize,
    /// Iteration budget of each tree.
    #[arg(long, default_value_t = 10000)]
    max_iterations: u64,
    /// Wall-clock cap of one run, in seconds; a run it stops is recorded as `time-cap`.
    #[arg(long, default_value_t = 600.0)]
    time_cap: f64,
    /// Uniform iterations that still make an instance simple (the paper's 180 s; see docs/benchmark.md).
    #[arg(long, default_value_t = 3000)]
    simple_threshold: u64,
    /// The shortest optimal prefix an instance may have (as `dataset --min-prefix`: the training distribution).
    #[arg(long, default_value_t = 0.5)]
    min_optimum: f64,
    /// Instances (the first ones) with an anytime run (`--refine` cost against iterations).
    #[arg(long, default_value_t = 24)]
    anytime_instances: usize,
    /// Prefix iterations of each anytime run (0: no anytime curve).
    #[arg(long, default_value_t = 2000)]
    anytime_iterations: u64,
    /// Run one slice of the instances, I of N (instances k with k % N == I - 1).
    #[arg(long)]
    shard: Option<crate::util::Slice>,
    /// Worker threads (0: every core). Results do not depend on it; times do.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Tree sizes at which to time iterations, e.g. 1000,10000,100000 (none: skip).
    #[arg(long, value_delimiter = ',')]
    tree_sizes: Vec<usize>,
    /// Output folder: bench.json, runs.csv, anytime.csv, summary.json, table.txt, plots.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// Also write the benchmark as OMPL's benchmark log (one experiment; a
    /// planner per strategy, and one per strategy's anytime runs with their
    /// progress), for `ompl_benchmark_statistics` and Planner Arena.
    #[arg(long, value_name = "FILE")]
    ompl_log: Option<PathBuf>,
    /// Benchmark real maps instead of generated instances: every ROS map
    /// YAML file (and its image) in DIR or its subfolders, imported as
    /// `import-map` does, with --tasks tasks placed on each (maps.csv,
    /// maps_table.txt, maps_summary.json, maps.json, maps_iterations.svg).
    #[arg(long, value_name = "DIR")]
    maps: Option<PathBuf>,
    /// With --maps: tasks per map (a corpus formula of at most 3
    /// propositions, the start and 0.6 m regions placed by the seed).
    #[arg(long, default_value_t = 3)]
    tasks: usize,
    /// With --maps: the optimum is computed on maps of at most this many
    /// traced vertices (where it is affordable).
    #[arg(long, default_value_t = 5000)]
    optimum_max_vertices: usize,
    #[command(flatten)]
    models: ModelArgs,
}

/// `nngtl bench ...` subcommands.
#[derive(Subcommand, Debug)]
enum BenchAction {
    /// Combine the directories of `bench --shard I/N` runs into the unsharded result.
    Merge {
        /// The shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `nngtl models ...`.
#[derive(Subcommand, Debug)]
enum ModelsCommand {
    /// Say which models are used (DIR, else $NNGTL_MODELS, else the ones
    /// embedded in this binary), load PathNet and StateNet with tract, check
    /// their inputs and outputs, and run both once on a built-in scenario.
    Check {
        /// The models directory.
        dir: Option<PathBuf>,
    },
}

/// `nngtl optimum`.
#[derive(clap::Args, Debug)]
struct OptimumArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Write the cheapest plan as JSON (strategy "optimum").
    #[arg(long)]
    plan_out: Option<PathBuf>,
    /// Roadmap points per region edge; default: double from 1 until the prefix
    /// cost changes by less than 1e-4 (relative).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    resolution: Option<u32>,
    /// Largest resolution the doubling tries.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=4096))]
    max_resolution: u32,
}

/// `nngtl dataset`.
#[derive(clap::Args, Debug)]
struct DatasetArgs {
    /// Output directory (created if its parent exists; a rerun with the same
    /// parameters keeps the finished shards).
    out_dir: PathBuf,
    /// Instances in the whole data set.
    #[arg(long, required_unless_present = "show")]
    count: Option<usize>,
    /// Seed of the data set.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write only the shard files of slice I of N (files f with f mod N = I - 1).
    #[arg(long)]
    shard: Option<crate::nn::dataset::Slice>,
    /// Instances per shard file.
    #[arg(long, default_value_t = 100)]
    per_shard: usize,
    /// Shortest expert prefix kept.
    #[arg(long, default_value_t = 0.5)]
    min_prefix: f64,
    /// Largest roadmap resolution of the optimum.
    #[arg(long, default_value_t = 32)]
    max_resolution: usize,
    /// Floor plans (as `generate --floorplans` draws them, imported in
    /// memory) instead of the published generator's unit squares.
    #[arg(long)]
    floorplans: bool,
    /// With --floorplans: a plan whose traced map has more vertices is drawn again.
    #[arg(long, default_value_t = crate::nn::dataset::DEFAULT_MAX_VERTICES)]
    max_vertices: usize,
    /// Worker threads (0: every core; the output does not depend on it).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Draw instance K of an existing data set (map, expert path, path label) into --png, instead of writing.
    #[arg(long, requires = "png")]
    show: Option<usize>,
    /// The picture for --show.
    #[arg(long)]
    png: Option<PathBuf>,
}

fn optimum_cmd(a: OptimumArgs) -> Result<ExitCode, String> {
    use crate::optimum::{OptimumOptions, optimum};
    let (sc, problem) =
        crate::problem::load_problem(&a.scenario, None).map_err(|e| e.to_string())?;
    let opts = OptimumOptions {
        resolution: a.resolution.map(|k| k as usize),
        max_resolution: a.max_resolution as usize,
        ..OptimumOptions::default()
    };
    let t0 = std::time::Instant::now();
    let opt = optimum(&problem, &opts).map_err(|e| match e {
        crate::optimum::OptimumError::BadResolution => format!("--resolution: {e}"),
        e => format!("{}: {e}", sc.origin),
    })?;
    let secs = t0.elapsed().as_secs_f64();
    let how = match (a.resolution, opt.converged) {
        (Some(_), _) => "as asked".to_string(),
        (None, true) => "the prefix cost changed by less than 1e-4 from the half resolution".into(),
        (None, false) => format!(
            "NOT converged: stopped at --max-resolution {}",
            a.max_resolution
        ),
    };
    out!(
        "{}: optimum at resolution K = {} ({how}), {:.3} s",
        sc.name,
        opt.resolution,
        secs
    );
    for l in &opt.levels {
        out!(
            "  K = {:>4}: {:>5} roadmap points, cheapest prefix {:.6}, cheapest plan {:.6}",
            l.resolution,
            l.points,
            l.prefix_cost,
            l.total
        );
    }
    let p = &opt.plan;
    out!(
        "  cheapest prefix: length {:.6}, {} waypoints\n  cheapest plan: prefix {:.6}, suffix {:.6}, cost {:.6} (lambda {})",
        opt.prefix.cost,
        opt.prefix.points.len(),
        p.prefix_cost,
        p.suffix_cost,
        p.total,
        p.lambda
    );
    if let Some(path) = &a.plan_out {
        let file = PlanFile::new(&sc.name, &sc.formula, "optimum", 0, p, &opt.stats());
        write_json(path, &file)?;
        out!("  plan written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn nba_cmd(a: NbaArgs) -> Result<ExitCode, String> {
    let NbaArgs {
        formula,
        exclusive,
        format,
        max_states,
    } = a;
    let f = crate::ltl::parse(&formula).map_err(|e| format!("{e}\n{}", e.render(&formula)))?;
    let opts = TranslateOptions {
        exclusive,
        max_states,
        ..TranslateOptions::default()
    };
    let aut = buchi::translate(&f, &opts).map_err(|e| e.to_string())?;
    let out = match format {
        Format::Text => aut.to_text_with(exclusive),
        Format::Hoa => aut.to_hoa(&formula),
        Format::Dot => aut.to_dot_with(exclusive),
        Format::Json => aut.to_json(),
    };
    out!("{}", out.trim_end());
    Ok(ExitCode::SUCCESS)
}

fn check_cmd(a: CheckArgs) -> Result<ExitCode, String> {
    let CheckArgs { scenario, plan } = a;
    let sc = Scenario::load(&scenario).map_err(|e| e.to_string())?;
    if let Err(e) = crate::ltl::parse(&sc.formula) {
        return Err(format!(
            "{}: formula: {e}\n{}",
            sc.origin,
            e.render(&sc.formula)
        ));
    }
    let text = std::fs::read_to_string(&plan)
        .map_err(|e| format!("{}: cannot read: {e}", plan.display()))?;
    let file: PlanFile = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a plan file: {e}", plan.display()))?;
    match check_plan(&sc.workspace, &sc.formula, &file) {
        Ok(v) => {
            out!(
                "valid: {} satisfies {}\n  trace: {} ( {} )^omega",
                plan.display(),
                sc.formula,
                v.prefix_trace.join(" "),
                v.cycle_trace.join(" ")
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("invalid: {}: {e}", plan.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn generate_cmd(a: GenerateArgs) -> Result<ExitCode, String> {
    let GenerateArgs {
        out_dir,
        count,
        seed,
        corpus,
        floorplans,
    } = a;
    let pool = match corpus {
        Some(p) => {
            std::fs::read_to_string(&p).map_err(|e| format!("{}: cannot read: {e}", p.display()))?
        }
        None => crate::generate::SHIPPED_CORPUS.to_string(),
    };
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| format!("{}: cannot create: {e}", out_dir.display()))?;
    if floorplans {
        return generate_floor_plans(&pool, &out_dir, count, seed);
    }
    let scenarios = crate::generate::generate(&pool, count, seed).map_err(|e| e.to_string())?;
    for (name, sc) in &scenarios {
        let path = out_dir.join(format!("{name}.toml"));
        write_atomic(&path, sc.to_toml().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    }
    out!(
        "wrote {} scenarios to {}",
        scenarios.len(),
        out_dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `nngtl generate --floorplans`: maps, regions files and scenarios.
fn generate_floor_plans(
    pool: &str,
    out: &Path,
    count: usize,
    seed: u64,
) -> Result<ExitCode, String> {
    use crate::problem::import::{ImportOptions, import_map};
    const ATTEMPTS: usize = 20;
    let write = |p: &Path, bytes: &[u8]| {
        write_atomic(p, bytes).map_err(|e| format!("{}: cannot write: {e}", p.display()))
    };
    for k in 0..count {
        let mut last = String::from("no formula of the pool fits a floor plan");
        let mut done = false;
        for attempt in 0..ATTEMPTS {
            let Some(task) = crate::generate::floor_plan_task(pool, seed, k, attempt) else {
                continue;
            };
            let (pgm, yaml, regions, toml) = (
                out.join(format!("{}.pgm", task.name)),
                out.join(format!("{}.yaml", task.name)),
                out.join(format!("{}.regions.toml", task.name)),
                out.join(format!("{}.toml", task.name)),
            );
            write(&pgm, &task.plan.to_pgm())?;
            write(
                &yaml,
                task.plan.yaml(&format!("{}.pgm", task.name)).as_bytes(),
            )?;
            write(&regions, task.regions.as_bytes())?;
            let imported = import_map(&yaml, &regions, &ImportOptions::default())
                .map_err(|e| e.to_string())
                .and_then(|mut im| {
                    let p = crate::problem::problem_of(&im.scenario, None)
                        .map_err(|e| e.to_string())?;
                    p.check_feasible().map_err(|e| e.to_string())?;
                    im.refer_to_map(format!("{}.yaml", task.name));
                    Ok(im)
                });
            match imported {
                Ok(im) => {
                    write(&toml, im.text.as_bytes())?;
                    out!(
                        "{}: {} x {} cells of {} m, {} rooms, {} polygons ({} vertices); {}",
                        task.name,
                        task.plan.width,
                        task.plan.height,
                        task.plan.resolution,
                        task.plan.rooms.len(),
                        im.traced.polygons.len(),
                        im.traced.vertices,
                        im.scenario.formula
                    );
                    done = true;
                    break;
                }
                Err(e) => last = e,
            }
        }
        if !done {
            return Err(format!(
                "floor plan {k} of seed {seed}: no task placed in {ATTEMPTS} attempts; the last: {last}"
            ));
        }
    }
    out!("wrote {count} floor plans to {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// The `nngtl` command line with the crate's strategies.
pub fn main() -> ExitCode {
    main_with(Registry::builtin())
}

/// The `nngtl` command line with `registry`'s strategies: every subcommand
/// (`plan`, `compare`, `bench`, `reproduce`, `render`) takes them by name.
/// A program of its own strategies calls this from its `main` (see
/// `examples/goal_biased.rs`).
pub fn main_with(registry: Registry) -> ExitCode {
    run_with(registry, std::env::args_os())
}

/// The command line `args` (the program's name first) run with
/// `registry`'s strategies, as [`main_with`] runs the process's: what a
/// test or an embedding program calls. Errors are printed; the exit code
/// says how it went.
pub fn run_with(registry: Registry, args: impl IntoIterator<Item = OsString>) -> ExitCode {
    registry.clone().install();
    let cli = match parse_args(&registry, args) {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are "errors" that print to stdout and succeed.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match run(cli, &registry) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// As [`run_with`], with the error's message returned instead of printed
/// (a malformed command line's too): what an embedding program raises (the
/// Python package does). What a command prints on success still goes to
/// standard output.
pub fn try_run_with(
    registry: Registry,
    args: impl IntoIterator<Item = OsString>,
) -> Result<ExitCode, String> {
    registry.clone().install();
    let cli = parse_args(&registry, args).map_err(|e| e.to_string().trim_end().to_string())?;
    run(cli, &registry)
}

/// Parses `args` with `registry`'s names as the values of every strategy
/// option that plans (`--strategy`, `--strategies`), so that `--help` lists
/// them and a wrong name is refused with them (`render --strategy` picks a
/// run of a recording, whatever its strategy).
fn parse_args(
    registry: &Registry,
    args: impl IntoIterator<Item = OsString>,
) -> Result<Cli, clap::Error> {
    let names = registry.names();
    let mut cmd = Cli::command();
    for (sub, arg) in [
        ("plan", "strategy"),
        ("compare", "strategies"),
        ("bench", "strategies"),
        ("debug", "strategy"),
    ] {
        let values = clap::builder::PossibleValuesParser::new(names.clone());
        cmd = cmd.mut_subcommand(sub, |s| s.mut_arg(arg, |a| a.value_parser(values)));
    }
    let matches = cmd.try_get_matches_from(args)?;
    Cli::from_arg_matches(&matches)
}

fn run(cli: Cli, registry: &Registry) -> Result<ExitCode, String> {
    #[cfg(feature = "nn")]
    {
        crate::nn::kernels::check_env().map_err(|e| e.to_string())?;
        if cli.portable_kernels {
            crate::nn::kernels::use_portable().map_err(|e| e.to_string())?;
        }
    }
    match cli.command {
        Command::Nba(a) => nba_cmd(a),
        Command::Plan(a) => plan_cmd(a, registry),
        Command::Debug(a) => debug::debug_cmd(a, registry),
        Command::Compare(a) => record::compare_cmd(a, registry),
        Command::Reproduce(a) => record::reproduce_cmd(a, registry),
        Command::Optimum(a) => optimum_cmd(a),
        Command::Dataset(a) => dataset_cmd(a),
        Command::Models(c) => models_cmd(c),
        Command::Render(a) => record::render_cmd(a),
        Command::Check(a) => check_cmd(a),
        Command::Generate(a) => generate_cmd(a),
        Command::Bench(a) => bench_cmd(a, registry),
        Command::ImportMap(a) => import_map_cmd(a),
    }
}

/// What `plan` and `debug` make before a run: the scenario, the problem,
/// the strategy with its resolved settings and its models, the sampler,
/// the budget and the outputs (a recording, a picture).
struct PlanRun {
    sc: Scenario,
    problem: Problem,
    strategy: Strategy,
    settings: crate::sampling::SettingsTable,
    models: Option<crate::nn::Models>,
    budget: Budget,
}

impl PlanArgs {
    /// The run these arguments ask for, set up as far as the sampler.
    fn set_up(&self, registry: &Registry) -> Result<PlanRun, String> {
        let strategy = registry.get(&self.strategy).map_err(|e| e.to_string())?;
        let sc = self.run.scenario(&self.scenario, registry)?;
        let problem = crate::problem::problem_of(&sc, self.automaton.as_deref())
            .map_err(|e| e.to_string())?;
        let source = ModelSource::resolve(self.models.models.as_deref());
        let models = models_for(&[strategy], &source).map_err(|e| models_error(&e))?;
        let settings = strategy
            .settings(&problem.samplers)
            .map_err(|e| format!("{}: {}", sc.origin, strategy_error(&e)))?;
        let budget = self.run.budget(&problem);
        Ok(PlanRun {
            sc,
            problem,
            strategy,
            settings,
            models,
            budget,
        })
    }
}

impl PlanRun {
    /// A fresh sampler of the run's strategy.
    fn sampler(&self) -> Result<Box<dyn crate::sampling::Sampler>, StrategyError> {
        self.strategy
            .sampler_with(&self.problem, &self.settings, self.models.as_ref())
    }

    /// The sampler, with the set-up's progress line when it is slow; the
    /// error names the scenario.
    fn first_sampler(&self) -> Result<Box<dyn crate::sampling::Sampler>, String> {
        set_up_note(&self.problem, self.strategy, &self.settings, || {
            self.sampler()
        })
        .map_err(|e| format!("{}: {}", self.sc.origin, strategy_error(&e)))
    }

    /// The outputs `a` asks for (the run announced first when it may be
    /// long); `follow_live`: a live viewer follows the newest iteration.
    fn outputs(&self, a: &PlanArgs, follow_live: bool) -> Result<record::Outputs, String> {
        let most = announce(&a.run, self.budget, &self.problem, 1);
        record::Outputs::open(&a.record, a.png.as_deref(), most, || {
            record::header(
                &self.sc,
                &a.scenario,
                &[self.strategy],
                a.automaton.as_deref(),
                self.models.as_ref(),
            )
            .map(|h| h.following(follow_live))
        })
    }

    /// The end of a run, as `plan` ends one: the summary, the recording
    /// and picture (whether or not a plan was found), the formula's check
    /// of a plan found with a given automaton, the plan file.
    fn finish(
        &self,
        a: &PlanArgs,
        outcome: Result<crate::planner::Outcome, PlanError>,
        outputs: record::Outputs,
        watch: record::Watch,
        seconds: f64,
    ) -> Result<ExitCode, String> {
        let (sc, strategy, seed) = (&self.sc, self.strategy.name(), a.run.seed);
        let file = outcome
            .as_ref()
            .ok()
            .map(|o| PlanFile::new(&sc.name, &sc.formula, strategy, seed, &o.plan, &o.stats));
        if let (Ok(outcome), false) = (&outcome, a.quiet) {
            print_summary(&sc.name, strategy, outcome, seconds, self.budget);
        }
        // The recording is the bug report: finish it whether or not a plan was found.
        let plan = outcome.as_ref().ok().map(|o| &o.plan);
        outputs.finish(watch, &self.problem.workspace, plan, a.quiet)?;
        // With a given automaton nothing ties it to the formula: the
        // plan must pass the formula's own check before it counts.
        if let (Some(hoa), Some(file)) = (&a.automaton, &file)
            && let Err(e) = check_plan(&sc.workspace, &sc.formula, file)
        {
            return Err(format!(
                "{}: the plan found with the automaton {} does not satisfy the scenario's formula '{}': {e}\n  (is {} an automaton of this formula? no plan file was written)",
                sc.origin,
                hoa.display(),
                sc.formula,
                hoa.display()
            ));
        }
        if let (Some(out), Some(file)) = (&a.plan_out, &file) {
            write_json(out, file)?;
            if !a.quiet {
                out!("  plan written to {}", out.display());
            }
        }
        outcome.map_err(|e| format!("{}: {}", sc.origin, plan_error(&e)))?;
        Ok(ExitCode::SUCCESS)
    }
}

fn plan_cmd(a: PlanArgs, registry: &Registry) -> Result<ExitCode, String> {
    let run = a.set_up(registry)?;
    let sampler = run.first_sampler()?;
    let outputs = run.outputs(&a, false)?;
    let observer = (
        crate::progress::Progress::new(a.quiet),
        outputs.watch(run.strategy, &run.settings, &a.run, run.budget),
    );
    let termination = a.run.termination(run.budget);
    let mut planner = Planner::new(&run.problem, sampler, observer, a.run.seed, termination);
    let t0 = std::time::Instant::now();
    let outcome = planner.run();
    let (mut progress, watch) = planner.into_observer();
    progress.finish();
    run.finish(&a, outcome, outputs, watch, t0.elapsed().as_secs_f64())
}

/// What `plan` prints after a plan was found.
fn print_summary(
    name: &str,
    strategy: &str,
    outcome: &crate::planner::Outcome,
    seconds: f64,
    budget: Budget,
) {
    let s = &outcome.stats;
    out!(
        "{name}: {strategy} plan found in {seconds:.3} s\n  prefix: {} iterations, {} nodes, {:.4} s, length {:.4}\n  suffix: {} iterations, {} nodes, {:.4} s, length {:.4}\n  cost: {:.4} (lambda {})",
        s.prefix.iterations,
        s.prefix.nodes,
        s.prefix.seconds,
        outcome.plan.prefix_cost,
        s.suffix.iterations,
        s.suffix.nodes,
        s.suffix.seconds,
        outcome.plan.suffix_cost,
        outcome.plan.total,
        outcome.plan.lambda,
    );
    if budget.refine > 0 {
        out!(
            "  refined: {} iterations past the first goals (--refine {} per tree, apart from the {} of --max-iterations); {} iterations in all",
            s.refine_iterations,
            budget.refine,
            budget.max_iterations,
            s.total_iterations
        );
    }
    if let Some(reason) = &s.stopped {
        out!("  stopped early: {reason}; the plan is the cheapest found by then");
    }
}

#[cfg(feature = "nn")]
fn models_cmd(c: ModelsCommand) -> Result<ExitCode, String> {
    let ModelsCommand::Check { dir } = c;
    let source = ModelSource::resolve(dir.as_deref());
    out!("models: {source}");
    out!(
        "tract kernels: {} (the instruction set they use; `--portable-kernels`: x86_64 alone)",
        crate::nn::kernels::kernels()
    );
    let t = std::time::Instant::now();
    let models = source.load().map_err(|e| models_error(&e))?;
    out!(
        "loaded and checked in {:.1} ms (parse, opset, metadata, shapes; nothing optimised yet)",
        t.elapsed().as_secs_f64() * 1e3
    );
    let sc = case_study()?;
    let problem = crate::problem::problem_of(&sc, None).map_err(|e| e.to_string())?;
    let nodes = crate::nn::encode::encode_automaton(&problem)
        .map_err(|e| e.to_string())?
        .num_nodes;
    let t = std::time::Instant::now();
    let bucket = models.prepare(nodes).map_err(|e| models_error(&e))?;
    out!(
        "case study ({nodes} automaton nodes): its {bucket}-node bucket optimised in {:.1} ms (both nets side by side)",
        t.elapsed().as_secs_f64() * 1e3
    );
    let p = models
        .predict(&problem, &problem.workspace.start)
        .map_err(|e| e.to_string())?;
    let finite = p.heatmap.iter().chain(&p.state_prob).all(|v| v.is_finite());
    if !finite {
        return Err(format!("{source}: the models output non-finite values"));
    }
    out!(
        "case study outputs: sha256 {} (equal on two machines only if their networks computed the same bits)",
        p.sha256()
    );
    for (net, (file, hash)) in [&models.pathnet, &models.statenet]
        .into_iter()
        .zip(models.hashes())
    {
        out!("{} ({file}): sha256 {hash}", net.path.display());
    }
    // Every bucket, so that a check covers the sizes other automata need.
    let t = std::time::Instant::now();
    let (a, b) = (models.pathnet.buckets(), models.statenet.buckets());
    out!(
        "node buckets: PathNet {a:?}, StateNet {b:?} (all optimised in {:.1} ms more)",
        t.elapsed().as_secs_f64() * 1e3
    );
    out!(
        "both models load and run: case study heatmap max {:.3}, state probabilities {:?}, {:.1} ms",
        p.heatmap.iter().copied().fold(0.0f32, f32::max),
        p.state_prob
            .iter()
            .map(|v| (v * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        p.seconds * 1e3
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "nn"))]
fn models_cmd(_c: ModelsCommand) -> Result<ExitCode, String> {
    Err(models_error(&ModelError::FeatureOff))
}

/// The shipped case study, built into the binary.
fn case_study() -> Result<Scenario, String> {
    Scenario::from_toml_str(
        include_str!("../../scenarios/case_study.toml"),
        "case_study.toml",
    )
    .map_err(|e| e.to_string())
}

/// A thread pool of `threads` workers (0: every core).
fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start worker threads: {e}"))
}

/// A progress bar of `len` steps with the `{bar} {pos}/{len}` template `what`.
fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!("{{bar:40}} {{pos}}/{{len}} {what}"))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn dataset_cmd(a: DatasetArgs) -> Result<ExitCode, String> {
    use crate::nn::dataset::{DatasetOptions, write_dataset};
    if let (Some(k), Some(png_path)) = (a.show, &a.png) {
        let img = crate::nn::show::render_instance(&a.out_dir, k).map_err(|e| e.to_string())?;
        crate::util::save_png(&img, png_path)
            .map_err(|e| format!("{}: cannot write: {e}", png_path.display()))?;
        out!(
            "instance {k} of {} drawn to {}",
            a.out_dir.display(),
            png_path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if !(a.min_prefix.is_finite() && a.min_prefix >= 0.0) {
        return Err(format!(
            "--min-prefix {} must be a number >= 0",
            a.min_prefix
        ));
    }
    let count = a.count.unwrap_or(0);
    let opts = DatasetOptions {
        count,
        seed: a.seed,
        per_shard: a.per_shard,
        min_prefix: a.min_prefix,
        max_resolution: a.max_resolution.max(1),
        floorplans: a.floorplans,
        max_vertices: a.max_vertices,
    };
    let total = match a.shard {
        Some(s) => (0..count.div_ceil(a.per_shard.max(1)))
            .filter(|&f| s.owns(f))
            .map(|f| (count - f * a.per_shard).min(a.per_shard))
            .sum(),
        None => count,
    };
    let bar = progress_bar(total as u64, "instances, {elapsed} elapsed, ETA {eta}");
    let t0 = std::time::Instant::now();
    let report = pool(a.threads)?
        .install(|| write_dataset(&a.out_dir, &opts, a.shard, &|| bar.inc(1)))
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    out!(
        "{}: {} shard(s) written, {} kept from an earlier run, {} left to other slices, {:.1} s",
        a.out_dir.display(),
        report.written,
        report.kept,
        report.skipped,
        t0.elapsed().as_secs_f64()
    );
    if report.complete {
        out!("  complete: manifest.json lists {count} instances");
    } else {
        out!(
            "  not complete yet: run the other slices; the manifest is written when every shard is there"
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// A model error with what to do about it on the command line (the
/// library's messages name the file and the fault, not the flags).
fn models_error(e: &ModelError) -> String {
    let hint = match e {
        ModelError::Missing { .. } => {
            " (train them with `training/train.sh`, or pass --models DIR, or leave --models and NNGTL_MODELS out for the embedded models)"
        }
        ModelError::HashMismatch { .. } => {
            ": reproduce with the models the recording was made with (--models DIR)"
        }
        _ => "",
    };
    format!("{e}{hint}")
}

/// A benchmark error with its command-line hint.
fn bench_error(e: &crate::bench::BenchError) -> String {
    use crate::bench::BenchError;
    match e {
        BenchError::NoInstance { .. } => format!("{e} (lower --min-optimum)"),
        BenchError::TrainingInstance { .. } => format!("{e}; choose another --seed"),
        _ => e.to_string(),
    }
}

/// A strategy error with its command-line hint.
fn strategy_error(e: &StrategyError) -> String {
    match e {
        StrategyError::NoModels(_) => format!("{e} (pass --models DIR)"),
        StrategyError::Model(m) => models_error(m),
        StrategyError::Settings { .. } => {
            format!("{e} (see `--set STRATEGY.KEY=VALUE` and the README's strategy settings)")
        }
        _ => e.to_string(),
    }
}

/// A planning error with its command-line hint.
fn plan_error(e: &PlanError) -> String {
    match e {
        PlanError::PrefixBudget { .. } | PlanError::SuffixBudget { .. } => {
            format!("{e}; raise --max-iterations")
        }
        _ => e.to_string(),
    }
}

/// The strategies of `names` in `registry` without repeats (a name twice is
/// an error); none named: the registry's main ones.
fn distinct(names: &[String], registry: &Registry) -> Result<Vec<Strategy>, String> {
    if names.is_empty() {
        return Ok(registry.main());
    }
    let mut out: Vec<Strategy> = Vec::new();
    for name in names {
        let s = registry
            .get(name)
            .map_err(|e| format!("--strategies: {e}"))?;
        if out.contains(&s) {
            return Err(format!("--strategies: {s} is listed twice"));
        }
        out.push(s);
    }
    if out.is_empty() {
        return Err("--strategies: no strategy given (e.g. uniform,biased)".into());
    }
    Ok(out)
}

fn bench_cmd(a: BenchArgs, registry: &Registry) -> Result<ExitCode, String> {
    use crate::bench::{self, BenchParams};
    if let Some(BenchAction::Merge { dirs, out }) = &a.action {
        return bench_merge(dirs, out);
    }
    let strategies = distinct(&a.strategies, registry)?;
    if a.shard.is_some() && !a.tree_sizes.is_empty() {
        return Err("--tree-sizes times one tree on this machine and is not sharded: run it without --shard".into());
    }
    if a.instances == 0 {
        return Err("--instances must be at least 1".into());
    }
    if a.repeats == 0 {
        return Err("--repeats must be at least 1".into());
    }
    if a.time_cap.is_nan() || a.time_cap <= 0.0 {
        return Err(format!(
            "--time-cap {}: must be a positive number of seconds",
            a.time_cap
        ));
    }
    if let Some(dir) = &a.maps {
        if a.ompl_log.is_some() {
            return Err("--ompl-log writes the Table I benchmark; run it without --maps".into());
        }
        return bench_maps(&a, dir, &strategies);
    }
    let started = (std::time::SystemTime::now(), std::time::Instant::now());
    let source = ModelSource::resolve(a.models.models.as_deref());
    let models = models_for(&strategies, &source).map_err(|e| models_error(&e))?;
    let params = BenchParams {
        instances: a.instances,
        seed: a.seed,
        strategies: strategies.clone(),
        repeats: a.repeats,
        max_iterations: a.max_iterations,
        time_cap_seconds: a.time_cap,
        simple_threshold: a.simple_threshold,
        min_optimum: a.min_optimum,
        anytime_instances: a.anytime_instances,
        anytime_iterations: a.anytime_iterations,
        models: models.as_ref().map(|m| m.hashes()).unwrap_or_default(),
        p_region: a.p_region.unwrap_or(0.0),
        heat_power: a.heat_power.unwrap_or(1.0),
        neighbours: a.neighbours.unwrap_or_default(),
        guide: a.guide.unwrap_or_default(),
        set: a.set.clone(),
    };
    // The settings are checked once, on the case study, before any run.
    params.configure(&case_study()?)?;
    let rows = pool(a.threads)?.install(|| -> Result<_, String> {
        let instances = bench::instances(&params, a.shard).map_err(|e| bench_error(&e))?;
        bench_check_unseen(&instances, a.seed, &source, models.is_some())?;
        let bar = progress_bar(
            bench::job_count(&params, &instances) as u64,
            "runs, {elapsed} elapsed, ~{eta} left",
        );
        let rows = bench::run(&params, &instances, models.as_ref(), &|| bar.inc(1))
            .map_err(|e| bench_error(&e))?;
        bar.finish_and_clear();
        Ok(rows)
    })?;
    let rep = bench::write_outputs(&a.out, &params, a.shard, &rows).map_err(|e| e.to_string())?;
    if let Some(path) = &a.ompl_log {
        let at = bench::ompl::Provenance::here(started.0, started.1.elapsed().as_secs_f64());
        let log = bench::ompl::ompl_log(&params, &rows.runs, &rows.anytime, &at);
        write_atomic(path, log.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
        out!("OMPL benchmark log in {}", path.display());
    }
    out!("{}", bench::report::table_text(&rep).trim_end());
    if !a.tree_sizes.is_empty() {
        bench_timing(&a, &strategies, models.as_ref())?;
    }
    out!(
        "{} runs{}; rows in {}, summary in {}, plots *.svg",
        rows.runs.len(),
        a.shard
            .map(|s| format!(" (shard {}/{})", s.index, s.of))
            .unwrap_or_default(),
        a.out.join("runs.csv").display(),
        a.out.join("summary.json").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `nngtl bench --maps DIR`.
fn bench_maps(a: &BenchArgs, dir: &Path, strategies: &[Strategy]) -> Result<ExitCode, String> {
    use crate::bench::maps::{self, MapParams};
    if a.tasks == 0 || a.tasks > 1000 {
        return Err(format!("--tasks {}: must be from 1 to 1000", a.tasks));
    }
    if !a.tree_sizes.is_empty() {
        return Err("--tree-sizes times generated workloads: run it without --maps".into());
    }
    let source = ModelSource::resolve(a.models.models.as_deref());
    let t = std::time::Instant::now();
    let models = models_for(strategies, &source).map_err(|e| models_error(&e))?;
    let load = models.as_ref().map(|_| t.elapsed().as_secs_f64());
    let params = MapParams {
        dir: dir.to_path_buf(),
        tasks: a.tasks,
        seed: a.seed,
        strategies: strategies.to_vec(),
        repeats: a.repeats,
        max_iterations: a.max_iterations,
        time_cap_seconds: a.time_cap,
        optimum_max_vertices: a.optimum_max_vertices,
        guide: a.guide.unwrap_or_default(),
        models: models.as_ref().map(|m| m.hashes()).unwrap_or_default(),
        set: crate::sampling::deprecated_flags(a.p_region, a.heat_power, None)
            .into_iter()
            .flat_map(|(_, sets)| sets)
            .chain(a.set.iter().cloned())
            .collect(),
    };
    // The settings are checked once, on the case study, before any run.
    params.configure(&case_study()?)?;
    let (runs, failures) = pool(a.threads)?.install(|| -> Result<_, String> {
        let (tasks, failures) =
            maps::map_tasks(&params, &a.out, a.shard).map_err(|e| bench_error(&e))?;
        for f in &failures {
            eprintln!("map failed: {}: {}", f.map.display(), f.message);
        }
        let bar = progress_bar(
            (tasks.len() * strategies.len() * a.repeats) as u64,
            "runs, {elapsed} elapsed, ~{eta} left",
        );
        let runs = maps::run_maps(&params, &tasks, models.as_ref(), &|| bar.inc(1));
        bar.finish_and_clear();
        Ok((runs, failures))
    })?;
    let table = maps::write_map_outputs(&a.out, &params, a.shard, &runs, &failures, load)
        .map_err(|e| e.to_string())?;
    out!("{}", table.trim_end());
    out!(
        "{} runs; rows in {}, tasks in {}",
        runs.len(),
        a.out.join("maps.csv").display(),
        a.out.join("maps").display()
    );
    Ok(if runs.is_empty() {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

/// `nngtl bench merge`.
fn bench_merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode, String> {
    use crate::bench;
    if dirs.iter().any(|d| bench::maps::is_maps_dir(d)) {
        let m = bench::maps::merge_maps(dirs).map_err(|e| e.to_string())?;
        let (runs, table) = (
            &m.runs,
            bench::maps::write_map_outputs(
                out,
                &m.params,
                None,
                &m.runs,
                &m.failures,
                m.model_load_seconds,
            )
            .map_err(|e| e.to_string())?,
        );
        out!("{}", table.trim_end());
        out!(
            "merged {} map shard(s): {} runs; outputs in {}",
            dirs.len(),
            runs.len(),
            out.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let (params, rows) = bench::merge(dirs).map_err(|e| e.to_string())?;
    let rep = bench::write_outputs(out, &params, None, &rows).map_err(|e| e.to_string())?;
    out!("{}", bench::report::table_text(&rep).trim_end());
    out!(
        "merged {} shard(s): {} runs; outputs in {}",
        dirs.len(),
        rows.runs.len(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Refuses instances the models were trained on (when their seeds are known).
fn bench_check_unseen(
    instances: &[crate::bench::Instance],
    seed: u64,
    source: &ModelSource,
    models_loaded: bool,
) -> Result<(), String> {
    use crate::bench;
    match bench::training_seeds(source).map_err(|e| e.to_string())? {
        Some((seeds, file)) => {
            bench::check_unseen(instances, seed, &seeds, &file).map_err(|e| bench_error(&e))
        }
        None if models_loaded => {
            eprintln!(
                "note: {source} has no {}: cannot check that the instances are unseen",
                bench::TRAINING_SEEDS_FILE
            );
            Ok(())
        }
        None => Ok(()),
    }
}

/// `bench --tree-sizes`: time per iteration against the tree size.
fn bench_timing(
    a: &BenchArgs,
    strategies: &[Strategy],
    models: Option<&crate::nn::Models>,
) -> Result<(), String> {
    use crate::bench;
    let mut timings = Vec::new();
    use bench::Workload;
    for (what, text, workload) in [
        (
            "a tree that never reaches its goal",
            bench::WALLED_SCENARIO,
            Workload::Grow,
        ),
        (
            "a refining tree, about half its nodes goals",
            bench::GOALS_SCENARIO,
            Workload::Refine,
        ),
        (
            "a refining tree, several automaton states per point",
            bench::STATES_SCENARIO,
            Workload::Refine,
        ),
        (
            "a refining suffix tree of a recurrence task (timed alone)",
            bench::CYCLE_SCENARIO,
            Workload::RefineSuffix,
        ),
    ] {
        let mut sc = Scenario::from_toml_str(text, "<built-in>").map_err(|e| e.to_string())?;
        if let Some(n) = a.neighbours {
            sc.planner.neighbours = n;
        }
        out!("time per iteration (median of 200 iterations), {what}:");
        for &s in strategies {
            let t = bench::time_per_iteration(&sc, s, &a.tree_sizes, 200, a.seed, models, workload)
                .map_err(|e| e.to_string())?;
            for (size, secs) in &t {
                out!(
                    "  {:<8} {:>7} nodes: {:>9.2} us",
                    s.name(),
                    size,
                    secs * 1e6
                );
            }
            timings.push(serde_json::json!({"workload": sc.name, "strategy": s.name(), "per_iteration_seconds": t}));
        }
    }
    write_json(&a.out.join("timing.json"), &timings)
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), String> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Runs `f`, a strategy's set-up on `problem` (the visibility graph, the
/// networks' bucket), with a progress line on stderr once it has taken a
/// second: the strategy and the workspace's size, then the time it took.
fn set_up_note(
    problem: &Problem,
    strategy: Strategy,
    settings: &crate::sampling::SettingsTable,
    f: impl FnOnce() -> Result<Box<dyn crate::sampling::Sampler>, StrategyError>,
) -> Result<Box<dyn crate::sampling::Sampler>, StrategyError> {
    let note = |line: String| eprintln!("{line}");
    set_up_note_after(
        problem,
        strategy,
        settings,
        std::time::Duration::from_secs(1),
        note,
        f,
    )
}

/// [`set_up_note`] with its lines passed to `note` once the set-up has
/// taken `after`.
fn set_up_note_after(
    problem: &Problem,
    strategy: Strategy,
    settings: &crate::sampling::SettingsTable,
    after: std::time::Duration,
    note: impl Fn(String) + Send + Clone + 'static,
    f: impl FnOnce() -> Result<Box<dyn crate::sampling::Sampler>, StrategyError>,
) -> Result<Box<dyn crate::sampling::Sampler>, StrategyError> {
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let vertices: usize = problem
        .workspace
        .obstacles
        .iter()
        .map(|o| o.vertices.len())
        .sum();
    let guide = settings
        .get("guide")
        .and_then(|g| g.as_str().map(str::to_string));
    let line = format!(
        "{strategy}: setting up on {} obstacles ({vertices} vertices{})",
        problem.workspace.obstacles.len(),
        guide.map_or(String::new(), |g| format!("; guide {g}"))
    );
    let t0 = std::time::Instant::now();
    let first = note.clone();
    let watcher = std::thread::Builder::new()
        .name("nngtl-setup-note".into())
        .spawn(move || {
            if rx.recv_timeout(after).is_err() {
                first(format!("{line} ..."));
                let _ = rx.recv();
                true
            } else {
                false
            }
        });
    let out = f();
    let _ = tx.send(());
    if let Ok(h) = watcher
        && h.join().unwrap_or(false)
    {
        // Which guide `auto` chose, where the strategy built one.
        let chose = match out.as_ref().ok().and_then(|s| s.guide()) {
            Some(crate::workspace::GuideMode::Grid) => " (S-5's guide: the grid guide)",
            Some(_) => " (S-5's guide: the visibility graph)",
            None => "",
        };
        note(format!(
            "{strategy}: set up in {:.1} s{chose}",
            t0.elapsed().as_secs_f64()
        ));
    }
    out
}

/// `nngtl import-map`: a ROS occupancy map and a regions file to a scenario.
#[derive(clap::Args, Debug)]
struct ImportMapArgs {
    /// The map's YAML file (image, resolution, origin, negate, occupied_thresh, free_thresh; mode).
    map: PathBuf,
    /// The regions file: a scenario without bounds and obstacles (formula, start, regions, [planner]), in map coordinates (metres).
    #[arg(long)]
    regions: PathBuf,
    /// Where to write the scenario (TOML).
    #[arg(long)]
    out: PathBuf,
    /// Simplification tolerance in cells: an obstacle grows by at most this much (0: no simplification).
    #[arg(long, default_value_t = 1.0)]
    tolerance: f64,
    /// How to read unknown cells.
    #[arg(long, value_parser = ["obstacle", "free"], default_value = "obstacle")]
    unknown: String,
}

fn import_map_cmd(a: ImportMapArgs) -> Result<ExitCode, String> {
    use crate::problem::import::{ImportOptions, import_map};
    use crate::workspace::occupancy::{MapMode, TraceOptions};
    let opts = ImportOptions {
        trace: TraceOptions {
            tolerance: a.tolerance,
            unknown_is_obstacle: a.unknown == "obstacle",
        },
    };
    let mut im = import_map(&a.map, &a.regions, &opts).map_err(|e| e.to_string())?;
    let out_dir = match a.out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    im.refer_to_map(crate::problem::import::relative_to(&out_dir, &a.map));
    let meta = &im.map.meta;
    for (key, line) in &meta.ignored {
        eprintln!("note: {}:{line}: key `{key}` is not used", a.map.display());
    }
    if meta.mode == MapMode::Scale {
        eprintln!("note: {}: mode `scale` is read as trinary", a.map.display());
    }
    write_atomic(&a.out, im.text.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", a.out.display()))?;
    let (free, occupied, unknown) = im.map.counts();
    let t = &im.traced;
    out!(
        "map {}: {} x {} cells of {} m; {free} free, {occupied} occupied, {unknown} unknown (read as {})",
        a.map.display(),
        im.map.width,
        im.map.height,
        meta.resolution,
        a.unknown
    );
    out!(
        "traced {} components ({} holes, {} thin ones filled; {} specks; {} corner contacts joined) into {} polygons ({} cuts through the holes)",
        t.components,
        t.holes,
        t.filled_holes,
        t.specks,
        t.corner_contacts,
        t.polygons.len(),
        t.cuts
    );
    out!(
        "vertices: {} traced, {} after simplification (tolerance {} cells)",
        t.vertices_traced,
        t.vertices,
        a.tolerance
    );
    out!(
        "wrote {} ({} regions) in {:.3} s",
        a.out.display(),
        im.scenario.workspace.regions.len(),
        im.seconds
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};
    use std::time::Duration;

    /// The lines a set-up of `sleep` writes with the note due `after`.
    fn lines(after: Duration, sleep: Duration) -> Vec<String> {
        let sc = Scenario::load(Path::new("scenarios/office.toml")).expect("the shipped scenario");
        let problem = crate::problem::load::problem_of(&sc, None).expect("its problem");
        let settings = crate::sampling::SettingsTable::new();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&seen);
        let note = move |l: String| sink.lock().expect("not poisoned").push(l);
        let sampler = set_up_note_after(&problem, Strategy::BIASED, &settings, after, note, || {
            std::thread::sleep(sleep);
            Strategy::BIASED.sampler_with(&problem, &settings, None)
        });
        assert!(sampler.is_ok());
        seen.lock().expect("not poisoned").clone()
    }

    /// A slow set-up says what it is setting up, then how long it took and
    /// which guide it built; a quick one says nothing.
    #[test]
    fn a_slow_set_up_has_a_progress_line_and_a_quick_one_none() {
        let slow = lines(Duration::from_millis(10), Duration::from_millis(300));
        assert_eq!(slow.len(), 2, "{slow:?}");
        assert!(
            slow[0].starts_with("biased: setting up on ") && slow[0].ends_with(" ..."),
            "{slow:?}"
        );
        assert!(slow[0].contains("obstacles (") && slow[0].contains(" vertices"));
        assert!(
            slow[1].starts_with("biased: set up in ")
                && slow[1].ends_with("(S-5's guide: the visibility graph)"),
            "{slow:?}"
        );
        let quick = lines(Duration::from_secs(30), Duration::ZERO);
        assert!(quick.is_empty(), "{quick:?}");
    }
}
