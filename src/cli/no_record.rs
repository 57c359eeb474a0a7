//! Without the `rerun` feature: the commands and options that record say
//! which feature they need.

use std::path::Path;
use std::process::ExitCode;

use crate::nn::Models;
use crate::plan::Plan;
use crate::planner::{Budget, NoopObserver};
use crate::problem::Scenario;
use crate::sampling::{Registry, SettingsTable, Strategy};
use crate::workspace::Workspace;

use super::{CompareArgs, RecordArgs, RenderArgs, ReproduceArgs, RunArgs};

/// The message of every command and option this build lacks.
fn off(what: &str) -> String {
    format!(
        "{what} needs the `rerun` feature, which this nngtl was built without (build with the default features)"
    )
}

/// Nothing to write besides the plan.
pub struct Outputs;

/// No observer.
pub type Watch = NoopObserver;

/// No recording header without the `rerun` feature.
pub struct NoHeader;

impl NoHeader {
    /// Nothing to follow.
    pub fn following(self, _live: bool) -> NoHeader {
        self
    }
}

/// See the `rerun` build's `header`.
pub fn header(
    _sc: &Scenario,
    _path: &Path,
    _strategies: &[Strategy],
    _automaton: Option<&Path>,
    _models: Option<&Models>,
) -> Result<NoHeader, String> {
    Ok(NoHeader)
}

impl Outputs {
    /// Refuses a recording or a picture.
    pub fn open(
        args: &RecordArgs,
        png: Option<&Path>,
        _most_iterations: u64,
        _header: impl FnOnce() -> Result<NoHeader, String>,
    ) -> Result<Outputs, String> {
        if args.record.is_some() || args.connect.is_some() || args.spawn {
            return Err(off("recording (--record, --connect, --spawn)"));
        }
        if png.is_some() {
            return Err(off("--png"));
        }
        Ok(Outputs)
    }

    /// No observer.
    pub fn watch(
        &self,
        _strategy: Strategy,
        _settings: &SettingsTable,
        _run: &RunArgs,
        _budget: Budget,
    ) -> Watch {
        NoopObserver
    }

    /// Nothing to finish.
    pub fn finish(
        self,
        _watch: Watch,
        _ws: &Workspace,
        _plan: Option<&Plan>,
        _quiet: bool,
    ) -> Result<(), String> {
        Ok(())
    }
}

/// `nngtl compare`.
pub fn compare_cmd(_a: CompareArgs, _registry: &Registry) -> Result<ExitCode, String> {
    Err(off("compare"))
}

/// `nngtl render`.
pub fn render_cmd(_a: RenderArgs) -> Result<ExitCode, String> {
    Err(off("render"))
}

/// `nngtl reproduce`.
pub fn reproduce_cmd(_a: ReproduceArgs, _registry: &Registry) -> Result<ExitCode, String> {
    Err(off("reproduce"))
}
