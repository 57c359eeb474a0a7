//! The commands and options that need the `rerun` feature: recordings
//! (`plan --record`, `compare`, `reproduce`, `render`) and `plan --png`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::nn::{ModelSource, Models};
use crate::plan::Plan;
use crate::planner::{Background, Budget, NoopObserver, Planner};
use crate::problem::{Scenario, problem_of, problem_with_hoa};
use crate::recording::png::{self, RenderOptions, TreeCollector};
use crate::recording::{
    FileIndex, LiveViewer, RecordedRun, Recording, RecordingHeader, RerunRecorder, RunOutcome,
    RunSpec, read_metadata,
};
use crate::sampling::{Registry, SettingsTable, Strategy, models_for};
use crate::workspace::Workspace;

use super::{
    CompareArgs, INDEX_ITERATIONS, RecordArgs, RecordIndex, RenderArgs, ReproduceArgs, RunArgs,
    models_error, plan_error, strategy_error,
};

/// What `plan` writes besides the plan: a recording, a picture.
pub struct Outputs {
    rec: Option<Recording>,
    png: Option<PathBuf>,
    /// `--record-every`.
    every: u64,
}

/// The observers that feed [`Outputs`]: the recorder runs on a thread of
/// its own, beside the planner.
pub type Watch = (Option<Background<RerunRecorder>>, Option<TreeCollector>);

/// The header of a recording of `strategies` on scenario `sc` (read from `path`).
pub fn header(
    sc: &Scenario,
    path: &Path,
    strategies: &[Strategy],
    automaton: Option<&Path>,
    models: Option<&Models>,
) -> Result<RecordingHeader, String> {
    let mut h = RecordingHeader::new(sc.name.clone(), sc.source.clone(), strategies);
    h.scenario_path = Some(path.display().to_string());
    h.map = scenario_map(sc);
    if let Some(m) = models {
        h.model_hashes = m.hashes();
        h.kernels = kernels();
    }
    if let Some(a) = automaton {
        h.automaton_source = Some(
            std::fs::read_to_string(a).map_err(|e| format!("{}: cannot read: {e}", a.display()))?,
        );
    }
    Ok(h)
}

/// The scenario's occupancy map, for the recording to draw; a map that
/// cannot be read is a note (the recording hatches the obstacles instead).
pub fn scenario_map(
    sc: &Scenario,
) -> Option<std::sync::Arc<crate::workspace::occupancy::OccupancyMap>> {
    let path = sc.map_path()?;
    match crate::workspace::occupancy::OccupancyMap::load(&path) {
        Ok(m) => Some(std::sync::Arc::new(m)),
        Err(e) => {
            eprintln!(
                "note: {}: [workspace] map: {e}; the recording hatches the obstacles instead",
                sc.origin
            );
            None
        }
    }
}

impl RecordArgs {
    fn wanted(&self) -> bool {
        self.record.is_some() || self.connect.is_some() || self.spawn
    }

    /// Opens the recording for runs of at most `most_iterations` in all.
    fn open(
        &self,
        header: RecordingHeader,
        most_iterations: u64,
    ) -> Result<Option<Recording>, String> {
        if !self.wanted() {
            return Ok(None);
        }
        let index = match self.record_index {
            RecordIndex::Always => FileIndex::Write,
            RecordIndex::Never => FileIndex::Skip,
            RecordIndex::Auto if most_iterations <= INDEX_ITERATIONS => FileIndex::Write,
            RecordIndex::Auto => {
                if let Some(path) = &self.record {
                    let most = match most_iterations {
                        u64::MAX => "unbounded suffix trees".to_string(),
                        n => format!("up to {n} iterations"),
                    };
                    eprintln!(
                        "note: {} is written without its chunk index ({most}: the index would \
                         grow the recorder's memory with every chunk); \
                         `rerun rrd merge FILE -o OUT` writes a copy with it, --record-index always keeps it",
                        path.display()
                    );
                }
                FileIndex::Skip
            }
        };
        let live = match (&self.connect, self.spawn) {
            (Some(url), _) => Some(LiveViewer::Connect((!url.is_empty()).then(|| url.clone()))),
            (None, true) => Some(LiveViewer::Spawn),
            (None, false) => None,
        };
        Recording::create_with(self.record.as_deref(), live.as_ref(), header, index)
            .map(Some)
            .map_err(|e| e.to_string())
    }
}

impl Outputs {
    /// Opens the recording `args` asks for (with `header`), and notes the picture.
    pub fn open(
        args: &RecordArgs,
        png: Option<&Path>,
        most_iterations: u64,
        header: impl FnOnce() -> Result<RecordingHeader, String>,
    ) -> Result<Outputs, String> {
        let rec = if args.wanted() {
            args.open(header()?, most_iterations)?
        } else {
            None
        };
        Ok(Outputs {
            rec,
            png: png.map(Path::to_path_buf),
            every: args.record_every,
        })
    }

    /// The observers for one run.
    pub fn watch(
        &self,
        strategy: Strategy,
        settings: &SettingsTable,
        run: &RunArgs,
        budget: Budget,
    ) -> Watch {
        let recorder = recorder_for(
            self.rec.as_ref(),
            strategy.name(),
            settings,
            run.seed,
            budget,
            self.every,
        );
        (
            recorder.map(Background::new),
            self.png.as_ref().map(|_| TreeCollector::new()),
        )
    }

    /// Finishes the recording and draws the picture (whether or not a plan was found).
    pub fn finish(
        self,
        watch: Watch,
        ws: &Workspace,
        plan: Option<&Plan>,
        quiet: bool,
    ) -> Result<(), String> {
        let (recorder, collector) = watch;
        drop(recorder);
        finish_recording(self.rec, quiet)?;
        if let (Some(path), Some(collector)) = (&self.png, &collector) {
            let img = png::render(ws, &collector.edges(), plan, &RenderOptions::default());
            png::save(&img, path).map_err(|e| e.to_string())?;
            if !quiet {
                super::out!("  picture written to {}", path.display());
            }
        }
        Ok(())
    }
}

fn finish_recording(rec: Option<Recording>, quiet: bool) -> Result<(), String> {
    let Some(rec) = rec else { return Ok(()) };
    let done = rec.finish().map_err(|e| format!("recording: {e}"))?;
    if let Some(e) = done.live_error {
        eprintln!("warning: the live viewer may have missed data: {e}");
    }
    if let (Some(path), false) = (done.path, quiet) {
        super::out!(
            "  recording written to {} (open it with `rerun {}`)",
            path.display(),
            path.display()
        );
    }
    Ok(())
}

/// A recorder for one run, when there is a recording, recording every
/// `every`-th iteration of a refinement (`--record-every`).
fn recorder_for(
    rec: Option<&Recording>,
    strategy: &str,
    settings: &SettingsTable,
    seed: u64,
    budget: Budget,
    every: u64,
) -> Option<RerunRecorder> {
    rec.map(|r| {
        r.recorder(RunSpec {
            strategy: strategy.to_string(),
            seed,
            budget,
            command_line: Some(std::env::args().collect::<Vec<_>>().join(" ")),
            settings: Some(settings.clone()),
        })
        .recording_every(every)
    })
}

/// `nngtl compare`.
pub fn compare_cmd(a: CompareArgs, registry: &Registry) -> Result<ExitCode, String> {
    let strategies = super::distinct(&a.strategies, registry)?;
    if !a.record.wanted() {
        return Err("compare needs --record FILE.rrd, --connect or --spawn".into());
    }
    let sc = a.run.scenario(&a.scenario, registry)?;
    let problem = problem_of(&sc, None).map_err(|e| e.to_string())?;
    let source = ModelSource::resolve(a.models.as_deref());
    let models = models_for(&strategies, &source).map_err(|e| models_error(&e))?;
    let strategy_err = |e| format!("{}: {}", sc.origin, strategy_error(&e));
    let mut runs = Vec::with_capacity(strategies.len());
    for &s in &strategies {
        let settings = s.settings(&problem.samplers).map_err(strategy_err)?;
        let sampler = super::set_up_note(&problem, s, &settings, || {
            s.sampler_with(&problem, &settings, models.as_ref())
        })
        .map_err(strategy_err)?;
        runs.push((s, settings, sampler));
    }
    let budget = a.run.budget(&problem);
    let most = super::announce(&a.run, budget, &problem, strategies.len());
    let rec = a.record.open(
        header(&sc, &a.scenario, &strategies, None, models.as_ref())?,
        most,
    )?;
    for (strategy, settings, sampler) in runs {
        let recorder = recorder_for(
            rec.as_ref(),
            strategy.name(),
            &settings,
            a.run.seed,
            budget,
            a.record.record_every,
        );
        let mut planner = Planner::new(
            &problem,
            sampler,
            recorder.map(Background::new),
            a.run.seed,
            a.run.termination(budget),
        );
        match planner.run() {
            Ok(o) => super::out!(
                "{strategy}: prefix {} iterations, {} nodes; suffix {} iterations; cost {:.4}",
                o.stats.prefix.iterations,
                o.stats.prefix.nodes,
                o.stats.suffix.iterations,
                o.plan.total
            ),
            Err(e) => super::out!("{strategy}: no plan: {}", plan_error(&e)),
        }
    }
    finish_recording(rec, false)?;
    Ok(ExitCode::SUCCESS)
}

/// `nngtl render`.
pub fn render_cmd(a: RenderArgs) -> Result<ExitCode, String> {
    let opts = RenderOptions {
        size: a.size,
        ..RenderOptions::default()
    };
    let img = png::render_recording(&a.recording, a.strategy.as_deref(), &opts)
        .map_err(|e| e.to_string())?;
    png::save(&img, &a.png).map_err(|e| e.to_string())?;
    super::out!("picture written to {}", a.png.display());
    Ok(ExitCode::SUCCESS)
}

/// `nngtl reproduce`: rerun the planner from what a recording holds.
pub fn reproduce_cmd(a: ReproduceArgs, registry: &Registry) -> Result<ExitCode, String> {
    let path = a.recording.as_path();
    let md = read_metadata(path).map_err(|e| e.to_string())?;
    let sc = Scenario::from_toml_str(
        &md.scenario_source,
        &format!("{} (embedded scenario)", path.display()),
    )
    .map_err(|e| e.to_string())?;
    if md.nngtl_version != env!("CARGO_PKG_VERSION") {
        eprintln!(
            "note: recorded with nngtl {}, reproducing with {}",
            md.nngtl_version,
            env!("CARGO_PKG_VERSION")
        );
    }
    super::out!(
        "{}: scenario {}, {} run(s)",
        path.display(),
        md.scenario_name,
        md.runs.len()
    );
    let strategies = md
        .runs
        .iter()
        .map(|r| {
            registry
                .get(&r.strategy)
                .map_err(|e| unregistered(path, &r.strategy, &e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let source = ModelSource::resolve(a.models.as_deref());
    let models = models_for(&strategies, &source).map_err(|e| models_error(&e))?;
    if let Some(m) = &models {
        m.check_hashes(&md.model_hashes)
            .map_err(|e| models_error(&e))?;
        if let (Some(then), Some(now)) = (&md.kernels, kernels())
            && *then != now
        {
            super::out!(
                "  note: recorded with tract's kernels for {then}, run here with those for {now}: the networks' outputs may differ in their last bits, and an nn run then in a rare draw (--portable-kernels on both machines, x86-64, computes the same bits)"
            );
        }
    }
    let mut all_same = true;
    for (run, &strategy) in md.runs.iter().zip(&strategies) {
        // The run's problem: the embedded scenario with the recorded
        // planner settings (keys of older recordings that now belong to a
        // strategy's table moved there, as when a scenario is loaded).
        let mut run_sc = sc.clone();
        run_sc.planner = run.config.clone();
        run_sc.move_deprecated_keys();
        run_sc
            .planner
            .validate()
            .map_err(|(key, e)| format!("{}: recorded planner.{key}: {e}", path.display()))?;
        let problem = match &md.automaton_source {
            Some(hoa) => problem_with_hoa(&run_sc, hoa, path),
            None => problem_of(&run_sc, None),
        }
        .map_err(|e| e.to_string())?;
        let strategy_err = |e| format!("{}: {}", path.display(), strategy_error(&e));
        let settings = match &run.settings {
            Some(recorded) => recorded.clone(),
            None => strategy.settings(&problem.samplers).map_err(strategy_err)?,
        };
        let sampler = strategy
            .sampler_with(&problem, &settings, models.as_ref())
            .map_err(strategy_err)?;
        let result = Planner::new(&problem, sampler, NoopObserver, run.seed, run.budget).run();
        let (same, verdict) = verdict(run, &result);
        all_same &= same;
        super::out!("  {} seed {}: {verdict}", run.strategy, run.seed);
    }
    Ok(if all_same {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The message when a recording's strategy is not in this program's registry.
fn unregistered(path: &Path, name: &str, e: &crate::sampling::StrategyError) -> String {
    format!(
        "{}: recorded with strategy '{name}', which this program's registry lacks ({e}); \
         rerun it with the program that registers '{name}' (a binary built on \
         `nngtl::cli::main_with`, e.g. `cargo run --example goal_biased -- reproduce FILE.rrd` \
         for the goal-biased example)",
        path.display()
    )
}

/// Whether a rerun gave what a run recorded, and the verdict in words.
fn verdict(
    run: &RecordedRun,
    result: &Result<crate::planner::Outcome, crate::planner::PlanError>,
) -> (bool, String) {
    match (&run.outcome, result) {
        (None, _) => (
            false,
            "the recording was interrupted before this run ended: nothing to compare".into(),
        ),
        (Some(RunOutcome::Failed), Err(e)) => (true, format!("same: no plan, as recorded ({e})")),
        (Some(RunOutcome::Planned(p)), Ok(o)) if p.same_as(&o.plan) => {
            (true, format!("same plan (cost {:.6})", o.plan.total))
        }
        (Some(RunOutcome::Planned(p)), Ok(o)) => (
            false,
            format!(
                "DIFFERENT plan: recorded cost {:.6}, now {:.6}",
                p.total, o.plan.total
            ),
        ),
        (Some(RunOutcome::Planned(_)), Err(e)) => {
            (false, format!("DIFFERENT: recorded a plan, now none ({e})"))
        }
        (Some(RunOutcome::Failed), Ok(o)) => (
            false,
            format!("DIFFERENT: recorded no plan, now cost {:.6}", o.plan.total),
        ),
    }
}

/// The instruction set tract's kernels use in this process (none without
/// the `nn` feature).
fn kernels() -> Option<String> {
    #[cfg(feature = "nn")]
    return Some(crate::nn::kernels::kernels());
    #[cfg(not(feature = "nn"))]
    None
}
