//! `nngtl._nngtl`: the native module of the `nngtl` Python package. It is
//! kept small: scenarios, the LTL translation and the plan check in
//! process; everything that plans (`plan`, `compare`, `bench`, `optimum`,
//! `reproduce`) goes through the command line's own code
//! (`nngtl::cli::try_run_with`), with the GIL released, so Python gets the
//! CLI's behaviour and messages. A strategy written in Python is a
//! registered strategy like any other (`PyStrategy`): the planner asks its
//! `sample(context)` for each point, with the GIL held only for that call.

use std::ffi::OsString;
use std::path::PathBuf;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rand::Rng;

use nngtl::plan::PlanFile;
use nngtl::problem::Problem;
use nngtl::sampling::sketch::{Frame, Sketch};
use nngtl::sampling::{
    Decision, Names, PlannerRng, Registry, Resources, SampleContext, Sampler, SettingsTable,
    StrategyError as CrateStrategyError, StrategyFactory,
};
use nngtl::tree::Phase;
use nngtl::workspace::Point;

create_exception!(_nngtl, Error, PyException, "Every error of nngtl.");
create_exception!(
    _nngtl,
    ScenarioError,
    Error,
    "A scenario that cannot be read or breaks a rule."
);
create_exception!(_nngtl, FormulaError, Error, "A malformed LTL formula.");
create_exception!(
    _nngtl,
    PlanError,
    Error,
    "No plan: a budget used up, an unsatisfiable task, a plan that fails the check."
);
create_exception!(
    _nngtl,
    StrategyError,
    Error,
    "An unknown strategy, a bad setting, or a strategy whose sample() failed."
);
create_exception!(
    _nngtl,
    ModelError,
    Error,
    "Networks that are missing, corrupt or do not fit."
);

/// A scenario: the workspace, the task and the planner's settings, read and
/// checked as `nngtl plan` reads them.
#[pyclass(frozen, module = "nngtl._nngtl")]
struct Scenario {
    inner: nngtl::problem::Scenario,
    /// The file it was read from, if any (the CLI plans from files).
    path: Option<PathBuf>,
}

fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

#[pymethods]
impl Scenario {
    /// Reads and checks a scenario file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scenario> {
        let inner = nngtl::problem::Scenario::load(&path).map_err(scenario_error)?;
        Ok(Scenario {
            inner,
            path: Some(path),
        })
    }

    /// Parses and checks scenario TOML; `origin` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Scenario> {
        let inner =
            nngtl::problem::Scenario::from_toml_str(text, origin).map_err(scenario_error)?;
        Ok(Scenario { inner, path: None })
    }

    /// The scenario as TOML, as it was read.
    fn to_toml(&self) -> String {
        self.inner.source.clone()
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Its LTL task.
    #[getter]
    fn formula(&self) -> String {
        self.inner.formula.clone()
    }

    /// The file it was read from, or None.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// Where it came from, as messages name it.
    #[getter]
    fn origin(&self) -> String {
        self.inner.origin.clone()
    }

    /// `((xmin, ymin), (xmax, ymax))`.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let w = &self.inner.workspace;
        ((w.min.x, w.min.y), (w.max.x, w.max.y))
    }

    /// The start.
    #[getter]
    fn start(&self) -> (f64, f64) {
        let s = self.inner.workspace.start;
        (s.x, s.y)
    }

    /// The obstacles' vertices.
    #[getter]
    fn obstacles(&self) -> Vec<Vec<(f64, f64)>> {
        let ws = &self.inner.workspace;
        ws.obstacles
            .iter()
            .map(|o| o.vertices.iter().map(|p| (p.x, p.y)).collect())
            .collect()
    }

    /// The labelled regions: label -> vertices.
    #[getter]
    fn regions(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let ws = &self.inner.workspace;
        ws.regions
            .iter()
            .map(|r| {
                let v = r.polygon.vertices.iter().map(|p| (p.x, p.y)).collect();
                (r.label.clone(), v)
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, formula={:?}, origin={:?})",
            self.inner.name, self.inner.formula, self.inner.origin
        )
    }
}

/// The Büchi automaton of `formula` as JSON, HOA and DOT text.
#[pyfunction]
#[pyo3(signature = (formula, exclusive = false))]
fn translate(formula: &str, exclusive: bool) -> PyResult<(String, String, String)> {
    let f = nngtl::ltl::parse(formula)
        .map_err(|e| FormulaError::new_err(format!("{e}\n{}", e.render(formula))))?;
    let opts = nngtl::buchi::TranslateOptions {
        exclusive,
        ..nngtl::buchi::TranslateOptions::default()
    };
    let aut =
        nngtl::buchi::translate(&f, &opts).map_err(|e| FormulaError::new_err(e.to_string()))?;
    Ok((
        aut.to_json(),
        aut.to_hoa(formula),
        aut.to_dot_with(exclusive),
    ))
}

/// Checks a plan (the plan file's JSON) against the scenario's formula and
/// workspace, independently of the planner: the traces it read (prefix,
/// cycle: the labels along each); raises PlanError if it fails.
#[pyfunction]
fn check(scenario: &Scenario, plan_json: &str) -> PyResult<(Vec<String>, Vec<String>)> {
    let plan: PlanFile = serde_json::from_str(plan_json)
        .map_err(|e| PlanError::new_err(format!("the plan is not a plan file: {e}")))?;
    let v = nngtl::check::check_plan(&scenario.inner.workspace, &scenario.inner.formula, &plan)
        .map_err(|e| PlanError::new_err(format!("{}: invalid plan: {e}", scenario.inner.origin)))?;
    Ok((v.prefix_trace, v.cycle_trace))
}

/// A strategy written in Python, registered under `name`. A registry's
/// factories live as long as the program, but the Python object only as
/// long as the call that registered it: it is held in [`OBJECTS`] at
/// `slot`, which the call empties when it returns.
struct PyStrategy {
    name: &'static str,
    color: [u8; 3],
    slot: usize,
}

/// The Python strategies' objects of the calls running now, by slot.
static OBJECTS: std::sync::Mutex<Vec<Option<Py<PyAny>>>> = std::sync::Mutex::new(Vec::new());

/// Holds `obj` in a free slot of [`OBJECTS`]; the slot.
fn hold(obj: Py<PyAny>) -> usize {
    let mut slots = OBJECTS.lock().unwrap_or_else(|e| e.into_inner());
    match slots.iter().position(Option::is_none) {
        Some(k) => {
            slots[k] = Some(obj);
            k
        }
        None => {
            slots.push(Some(obj));
            slots.len() - 1
        }
    }
}

/// Lets go of the objects in `held` (the Python side frees them).
fn release(held: &[usize]) {
    let mut slots = OBJECTS.lock().unwrap_or_else(|e| e.into_inner());
    for &k in held {
        if let Some(s) = slots.get_mut(k) {
            *s = None;
        }
    }
}

impl StrategyFactory for PyStrategy {
    fn name(&self) -> &'static str {
        self.name
    }
    fn doc(&self) -> &'static str {
        "a strategy written in Python (its sample(context) method)"
    }
    fn color(&self) -> [u8; 3] {
        self.color
    }
    fn resolve(&self, table: Option<&toml::Table>) -> Result<SettingsTable, String> {
        // Its settings are its own object's; a [sampler.NAME] table is
        // passed on as it is (the context's `settings`).
        Ok(table.cloned().unwrap_or_default())
    }
    fn build(
        &self,
        problem: &Problem,
        settings: &SettingsTable,
        _resources: Resources<'_>,
    ) -> Result<Box<dyn Sampler>, CrateStrategyError> {
        let ws = &problem.workspace;
        let statics = Python::with_gil(|py| -> PyResult<Py<PyDict>> {
            let d = PyDict::new(py);
            d.set_item("bounds", ((ws.min.x, ws.min.y), (ws.max.x, ws.max.y)))?;
            d.set_item("start", (ws.start.x, ws.start.y))?;
            let regions = PyDict::new(py);
            for r in &ws.regions {
                let b = r.polygon.aabb();
                regions.set_item(&r.label, ((b.min.x, b.min.y), (b.max.x, b.max.y)))?;
            }
            d.set_item("regions", regions)?;
            let aut = &problem.automaton;
            let accepting: Vec<usize> = (0..aut.num_states())
                .filter(|&q| aut.is_accepting(q))
                .collect();
            d.set_item("states", aut.num_states())?;
            d.set_item("accepting", accepting)?;
            let s = serde_json::to_string(settings).unwrap_or_else(|_| "{}".into());
            d.set_item("settings_json", s)?;
            Ok(d.unbind())
        })
        .map_err(|e| CrateStrategyError::Settings {
            table: self.name.to_string(),
            message: format!("the strategy's context cannot be made: {e}"),
        })?;
        let obj = Python::with_gil(|py| {
            let slots = OBJECTS.lock().unwrap_or_else(|e| e.into_inner());
            slots
                .get(self.slot)
                .and_then(|o| o.as_ref())
                .map(|o| o.clone_ref(py))
        })
        .ok_or_else(|| CrateStrategyError::Settings {
            table: self.name.to_string(),
            message: "the Python strategy's call has returned: pass the object again".into(),
        })?;
        Ok(Box::new(PySampler {
            name: self.name,
            obj,
            statics,
            counts: Counts::default(),
            last: PyDecision::default(),
            failure: None,
        }))
    }
}

/// The tree's node counts per automaton state and its cheapest accepting
/// node, kept up to date from the nodes added since the last draw (trees
/// only grow; a new tree starts the count again).
#[derive(Default)]
struct Counts {
    phase: Option<Phase>,
    seen: usize,
    per_state: Vec<usize>,
    best: Option<(usize, f64)>,
}

impl Counts {
    fn update(&mut self, ctx: &SampleContext<'_>) {
        let aut = &ctx.problem.automaton;
        if self.phase != Some(ctx.phase) || ctx.tree.len() < self.seen {
            *self = Counts {
                phase: Some(ctx.phase),
                per_state: vec![0; aut.num_states()],
                ..Counts::default()
            };
        }
        for id in self.seen..ctx.tree.len() {
            let n = ctx.tree.node(id);
            if let Some(c) = self.per_state.get_mut(n.state) {
                *c += 1;
            }
            if aut.is_accepting(n.state) && self.best.is_none_or(|(_, c)| n.cost < c) {
                self.best = Some((id, n.cost));
            }
        }
        self.seen = ctx.tree.len();
    }
}

/// What the planner shows a Python strategy before each draw.
#[pyclass(frozen, name = "SampleContext", module = "nngtl._nngtl")]
struct SampleContextPy {
    /// The tree's size.
    #[pyo3(get)]
    tree_size: usize,
    /// The tree's root.
    #[pyo3(get)]
    root: (f64, f64),
    /// `prefix`, or `suffix_K`.
    #[pyo3(get)]
    phase: String,
    /// The tree's node count in each automaton state.
    #[pyo3(get)]
    state_counts: Vec<usize>,
    /// The cheapest node in an accepting state so far: (node, cost), or None.
    #[pyo3(get)]
    best_goal: Option<(usize, f64)>,
    /// A point drawn uniformly over the free space with the planner's
    /// generator (what a uniform strategy would draw).
    #[pyo3(get)]
    free_point: (f64, f64),
    /// A random generator seeded from the planner's (deterministic).
    #[pyo3(get)]
    rng: Py<PyAny>,
    /// bounds, start, regions (label -> bounding box), states, accepting,
    /// settings_json.
    #[pyo3(get)]
    problem: Py<PyDict>,
}

#[pymethods]
impl SampleContextPy {
    fn __repr__(&self) -> String {
        format!(
            "SampleContext(phase={:?}, tree_size={}, best_goal={:?})",
            self.phase, self.tree_size, self.best_goal
        )
    }
}

/// Why a Python strategy drew its point: the reason it returned.
#[derive(Clone, Debug, Default)]
struct PyDecision {
    reason: String,
}

impl Decision for PyDecision {
    fn headline(&self, _names: &Names<'_>) -> String {
        if self.reason.is_empty() {
            "(the Python strategy gave no reason)".into()
        } else {
            self.reason.clone()
        }
    }
    fn details(&self, _names: &Names<'_>, out: &mut String) {
        out.push_str("- **Python strategy.** ");
        out.push_str(&self.headline(_names));
        out.push('\n');
    }
    fn sketch(&self, _frame: &Frame<'_>, _out: &mut dyn Sketch) {}
}

struct PySampler {
    name: &'static str,
    obj: Py<PyAny>,
    statics: Py<PyDict>,
    counts: Counts,
    last: PyDecision,
    failure: Option<String>,
}

/// `(x, y)`, `((x, y), reason)` or `(x, y, reason)`.
fn read_point(v: &Bound<'_, PyAny>) -> Result<(f64, f64, String), String> {
    let what = || {
        let r = v
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into());
        format!("sample() returned {r}, not (x, y), ((x, y), reason) or (x, y, reason)")
    };
    let t = v.downcast::<PyTuple>().map_err(|_| what())?;
    match t.len() {
        2 => {
            if let Ok((x, y)) = t.extract::<(f64, f64)>() {
                return Ok((x, y, String::new()));
            }
            let ((x, y), r) = t.extract::<((f64, f64), String)>().map_err(|_| what())?;
            Ok((x, y, r))
        }
        3 => t.extract::<(f64, f64, String)>().map_err(|_| what()),
        _ => Err(what()),
    }
}

impl Sampler for PySampler {
    fn name(&self) -> &'static str {
        self.name
    }

    fn decision(&self) -> &dyn Decision {
        &self.last
    }

    fn failure(&mut self) -> Option<String> {
        self.failure.take()
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        self.counts.update(ctx);
        let seed: u64 = rng.random();
        let free = ctx.problem.workspace.sample_free(rng);
        let root = ctx.tree.node(0).point;
        let ws = &ctx.problem.workspace;
        let result = Python::with_gil(|py| -> Result<(f64, f64, String), String> {
            let random = py
                .import("random")
                .and_then(|m| m.getattr("Random"))
                .and_then(|c| c.call1((seed,)))
                .map_err(|e| e.to_string())?;
            let context = SampleContextPy {
                tree_size: ctx.tree.len(),
                root: (root.x, root.y),
                phase: ctx.phase.to_string(),
                state_counts: self.counts.per_state.clone(),
                best_goal: self.counts.best,
                free_point: (free.x, free.y),
                rng: random.unbind(),
                problem: self.statics.clone_ref(py),
            };
            let out = self
                .obj
                .call_method1(py, "sample", (context,))
                .map_err(|e| {
                    let kind = e
                        .get_type(py)
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_else(|_| "an exception".into());
                    format!("sample() raised {kind}: {}", e.value(py))
                })?;
            read_point(out.bind(py))
        });
        match result {
            Ok((x, y, reason)) => {
                let inside = x.is_finite()
                    && y.is_finite()
                    && (ws.min.x..=ws.max.x).contains(&x)
                    && (ws.min.y..=ws.max.y).contains(&y);
                if inside {
                    self.last = PyDecision { reason };
                    return Point::new(x, y);
                }
                self.failure = Some(format!(
                    "sample() returned ({x}, {y}), outside the workspace's bounds \
                     [{}, {}] x [{}, {}]",
                    ws.min.x, ws.max.x, ws.min.y, ws.max.y
                ));
            }
            Err(message) => self.failure = Some(message),
        }
        // Not used: the planner stops on the failure.
        root
    }
}

/// A Python strategy as `run_cli` takes it: name, object, colour.
type PyStrategyArg = (String, Py<PyAny>, (u8, u8, u8));

/// Runs `nngtl ARGS...` (the command line, without the program's name)
/// with the crate's strategies and `strategies` (name, object with
/// `sample`, colour) registered; the GIL is released while it runs.
/// Raises the CLI's message on failure.
#[pyfunction]
#[pyo3(signature = (args, strategies = Vec::new()))]
fn run_cli(py: Python<'_>, args: Vec<String>, strategies: Vec<PyStrategyArg>) -> PyResult<()> {
    for (name, obj, _) in &strategies {
        if !obj.bind(py).hasattr("sample")? {
            return Err(StrategyError::new_err(format!(
                "strategy '{name}': {} has no sample(context) method",
                obj.bind(py).repr()?
            )));
        }
    }
    let mut registry = Registry::builtin();
    let mut held = Vec::with_capacity(strategies.len());
    for (name, obj, (r, g, b)) in strategies {
        let slot = hold(obj);
        held.push(slot);
        // The name lives as long as the registry's factory: the program.
        let name: &'static str = Box::leak(name.into_boxed_str());
        match registry.register(PyStrategy {
            name,
            color: [r, g, b],
            slot,
        }) {
            Ok(r) => registry = r,
            Err(e) => {
                release(&held);
                return Err(StrategyError::new_err(e.to_string()));
            }
        }
    }
    let argv: Vec<OsString> = std::iter::once(OsString::from("nngtl"))
        .chain(args.into_iter().map(OsString::from))
        .collect();
    let outcome = py.allow_threads(move || nngtl::cli::try_run_with(registry, argv));
    release(&held);
    match outcome {
        Ok(code) if code == std::process::ExitCode::SUCCESS => Ok(()),
        Ok(_) => Err(PlanError::new_err(
            "the command reported a failure (see its output)",
        )),
        Err(message) => Err(classify(message)),
    }
}

/// The exception class of a command-line message.
fn classify(message: String) -> PyErr {
    if message.contains(" sampler failed: ")
        || message.contains("strateg")
        || message.contains("[sampler.")
        || message.contains("--set ")
    {
        StrategyError::new_err(message)
    } else if message.contains("model") && !message.contains("no plan") {
        ModelError::new_err(message)
    } else {
        PlanError::new_err(message)
    }
}

/// A recording's text log of one strategy's run: (iteration, line) in
/// time order (each iteration's headline: why its sample was drawn, what it
/// added).
#[pyfunction]
fn read_log(py: Python<'_>, path: PathBuf, strategy: &str) -> PyResult<Vec<(i64, String)>> {
    let r = py
        .allow_threads(|| nngtl::recording::reader::RecordingReader::open(&path))
        .map_err(|e| Error::new_err(e.to_string()))?;
    Ok(r.log_lines(strategy))
}

/// A recording's "this iteration" pages of one strategy's run: (iteration,
/// Markdown), the draw step by step.
#[pyfunction]
fn read_why(py: Python<'_>, path: PathBuf, strategy: &str) -> PyResult<Vec<(i64, String)>> {
    let r = py
        .allow_threads(|| nngtl::recording::reader::RecordingReader::open(&path))
        .map_err(|e| Error::new_err(e.to_string()))?;
    Ok(r.documents(strategy))
}

/// The native module.
#[pymodule]
fn _nngtl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("FormulaError", py.get_type::<FormulaError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("StrategyError", py.get_type::<StrategyError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<SampleContextPy>()?;
    m.add_function(wrap_pyfunction!(translate, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(read_why, m)?)?;
    Ok(())
}
