//! Strategies by name: an open registry. A strategy is a factory
//! ([`StrategyFactory`]: its name, colour, settings type and how it builds
//! its sampler); [`Strategy`] is a cheap handle to one; a [`Registry`] is
//! the list the command line, `compare`, `bench`, `reproduce`, `render`
//! and the palette take. The crate's strategies (uniform, biased, nn and
//! the NN-guided ablation arms) are rows of [`Registry::builtin`]; a
//! program outside the crate adds its own with [`Registry::register`]
//! (see `examples/goal_biased.rs`) and gets every harness with them.

use std::collections::BTreeMap;
use std::marker::PhantomData;

use thiserror::Error;

use super::settings::{BiasedSettings, NnSettings, NoSettings, Settings};
use super::{BiasedSampler, Sampler, UniformSampler};
use crate::nn::{ModelError, ModelSource, Models};
use crate::problem::Problem;

/// Why a strategy cannot be had.
#[derive(Debug, Error)]
pub enum StrategyError {
    /// A name that no registered strategy has.
    #[error("unknown strategy '{name}' (this nngtl's registry has: {})", known.join(", "))]
    Unknown {
        /// The name given.
        name: String,
        /// The registered names.
        known: Vec<String>,
    },
    /// Two strategies of one registry with one name.
    #[error("a strategy named '{0}' is registered already")]
    Duplicate(String),
    /// The strategy runs networks and none were loaded.
    #[error("{0}: no models loaded")]
    NoModels(Strategy),
    /// The models do not load, or do not fit the problem.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The strategy's settings table is wrong: an unknown key, a wrong
    /// type, a value out of range.
    #[error("[sampler.{table}] {message}")]
    Settings {
        /// The table (`[sampler.TABLE]`).
        table: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A strategy cannot be made for the problem (an ablation arm's stand-in).
    #[error("{strategy}: {message}")]
    Build {
        /// The strategy.
        strategy: Strategy,
        /// Why.
        message: String,
    },
}

/// What a strategy may use besides the problem and its settings.
#[derive(Clone, Copy, Debug, Default)]
pub struct Resources<'a> {
    /// The networks, when the run loaded them ([`Strategy::needs_models`]).
    pub models: Option<&'a Models>,
}

/// A strategy's settings, resolved: every key of its table at its value,
/// defaults filled in (what recordings store and `reproduce` reuses).
pub type SettingsTable = toml::Table;

/// Everything that makes a strategy: its identity and how it builds its
/// sampler. Implement it directly, or describe a strategy with
/// [`StrategyDef`] and a [`Settings`] type.
pub trait StrategyFactory: Send + Sync + 'static {
    /// The name on the command line and in recordings (unique in a registry).
    fn name(&self) -> &'static str;
    /// One line of what it does (`--help`, the README).
    fn doc(&self) -> &'static str;
    /// Its colour wherever strategies are told apart (plots, compare's views).
    fn color(&self) -> [u8; 3];
    /// Whether it runs the networks of a models directory.
    fn needs_models(&self) -> bool {
        false
    }
    /// Whether `compare` and `bench` run it by default (the paper's three).
    fn is_main(&self) -> bool {
        false
    }
    /// The scenario table of its settings: `[sampler.TABLE]` (its name, or
    /// the table of the strategy it ablates).
    fn table(&self) -> &'static str {
        self.name()
    }
    /// Reads its settings table (`None`: absent), defaults filled in and
    /// ranges checked; the resolved table.
    fn resolve(&self, table: Option<&toml::Table>) -> Result<SettingsTable, String>;
    /// Its sampler for `problem` with resolved `settings`.
    fn build(
        &self,
        problem: &Problem,
        settings: &SettingsTable,
        resources: Resources<'_>,
    ) -> Result<Box<dyn Sampler>, StrategyError>;
}

/// The function that builds a [`StrategyDef`]'s sampler.
pub type BuildFn<S> = fn(&Problem, &S, Resources<'_>) -> Result<Box<dyn Sampler>, StrategyError>;

/// A strategy described as data: its identity, its [`Settings`] type `S`
/// and the function that builds its sampler (a `const`, so that a handle to
/// it is a `const` too).
pub struct StrategyDef<S> {
    /// [`StrategyFactory::name`].
    pub name: &'static str,
    /// [`StrategyFactory::doc`].
    pub doc: &'static str,
    /// [`StrategyFactory::color`].
    pub color: [u8; 3],
    /// [`StrategyFactory::needs_models`].
    pub needs_models: bool,
    /// [`StrategyFactory::is_main`].
    pub main: bool,
    /// [`StrategyFactory::table`]; `None`: the name.
    pub table: Option<&'static str>,
    /// Builds the sampler.
    pub build: BuildFn<S>,
    /// The settings type.
    pub settings: PhantomData<fn() -> S>,
}

impl<S: Settings> StrategyDef<S> {
    /// A strategy of default colour grey, no models, not a main one.
    pub const fn new(name: &'static str, doc: &'static str, build: BuildFn<S>) -> StrategyDef<S> {
        StrategyDef {
            name,
            doc,
            color: [120, 120, 120],
            needs_models: false,
            main: false,
            table: None,
            build,
            settings: PhantomData,
        }
    }

    /// With this colour.
    pub const fn color(mut self, color: [u8; 3]) -> StrategyDef<S> {
        self.color = color;
        self
    }

    fn typed(&self, table: &SettingsTable) -> Result<S, String> {
        toml::Value::Table(table.clone())
            .try_into::<S>()
            .map_err(|e| e.message().to_string())
    }
}

impl<S: Settings> StrategyFactory for StrategyDef<S> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn doc(&self) -> &'static str {
        self.doc
    }
    fn color(&self) -> [u8; 3] {
        self.color
    }
    fn needs_models(&self) -> bool {
        self.needs_models
    }
    fn is_main(&self) -> bool {
        self.main
    }
    fn table(&self) -> &'static str {
        self.table.unwrap_or(self.name)
    }
    fn resolve(&self, table: Option<&toml::Table>) -> Result<SettingsTable, String> {
        let s = self.typed(table.unwrap_or(&SettingsTable::new()))?;
        s.validate().map_err(|(key, e)| format!("{key}: {e}"))?;
        match toml::Value::try_from(&s) {
            Ok(toml::Value::Table(t)) => Ok(t),
            Ok(_) => Err("the settings are not a table".to_string()),
            Err(e) => Err(e.to_string()),
        }
    }
    fn build(
        &self,
        problem: &Problem,
        settings: &SettingsTable,
        resources: Resources<'_>,
    ) -> Result<Box<dyn Sampler>, StrategyError> {
        let s = self
            .typed(settings)
            .map_err(|message| StrategyError::Settings {
                table: self.table().to_string(),
                message,
            })?;
        (self.build)(problem, &s, resources)
    }
}

/// A handle to a registered strategy: copied freely, compared and ordered
/// by name, printed as its name.
#[derive(Clone, Copy)]
pub struct Strategy(&'static dyn StrategyFactory);

impl Strategy {
    /// A handle to a factory that lives as long as the program (a `static`,
    /// a `const`, or a leaked box: [`Registry::register`]).
    pub const fn of(factory: &'static dyn StrategyFactory) -> Strategy {
        Strategy(factory)
    }

    /// Uniform over the free space.
    pub const UNIFORM: Strategy = Strategy(&UNIFORM);
    /// Biased toward the automaton's accepting states (S-1 to S-6).
    pub const BIASED: Strategy = Strategy(&BIASED);
    /// NN-guided: the biased steps with StateNet and PathNet (C-1, C-2).
    pub const NN: Strategy = Strategy(&NN_ARMS[0]);
    /// Ablation: a flat heatmap in C-2 (no PathNet).
    pub const NN_FLAT: Strategy = Strategy(&NN_ARMS[1]);
    /// Ablation: a hand prior on the task's regions in C-2 (no PathNet).
    pub const NN_REGIONS: Strategy = Strategy(&NN_ARMS[2]);
    /// Ablation: the hand prior's blobs weighted by PathNet's heat in each region.
    pub const NN_WEIGHTED: Strategy = Strategy(&NN_ARMS[3]);
    /// Ablation: the optimal path's cells in C-2 (PathNet's label, an upper bound).
    pub const NN_ORACLE: Strategy = Strategy(&NN_ARMS[4]);
    /// Ablation: without StateNet (alpha = 0).
    pub const NN_NOSTATE: Strategy = Strategy(&NN_ARMS[5]);
    /// Ablation: the suffix trees reuse the prefix tree's predictions.
    pub const NN_REUSE: Strategy = Strategy(&NN_ARMS[6]);

    /// The crate's strategies, in the table's order.
    pub const BUILTIN: &'static [Strategy] = &[
        Strategy::UNIFORM,
        Strategy::BIASED,
        Strategy::NN,
        Strategy::NN_FLAT,
        Strategy::NN_REGIONS,
        Strategy::NN_WEIGHTED,
        Strategy::NN_ORACLE,
        Strategy::NN_NOSTATE,
        Strategy::NN_REUSE,
    ];

    /// The name on the command line and in recordings.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// One line of what it does.
    pub fn doc(self) -> &'static str {
        self.0.doc()
    }

    /// The strategy's colour wherever strategies are told apart.
    pub fn color(self) -> [u8; 3] {
        self.0.color()
    }

    /// Whether the strategy runs the networks of a models directory.
    pub fn needs_models(self) -> bool {
        self.0.needs_models()
    }

    /// Whether `compare` and `bench` run it by default.
    pub fn is_main(self) -> bool {
        self.0.is_main()
    }

    /// Its settings table: `[sampler.TABLE]`.
    pub fn table(self) -> &'static str {
        self.0.table()
    }

    /// Its resolved settings, read from `tables` (a problem's or a
    /// scenario's `[sampler.*]` tables).
    pub fn settings(
        self,
        tables: &BTreeMap<String, toml::Table>,
    ) -> Result<SettingsTable, StrategyError> {
        self.0
            .resolve(tables.get(self.table()))
            .map_err(|message| StrategyError::Settings {
                table: self.table().to_string(),
                message,
            })
    }

    /// The sampler of this strategy for `problem`, with its settings from
    /// the problem's `[sampler.*]` tables; a strategy with networks needs
    /// `models` (see [`crate::nn::ModelSource`]).
    pub fn sampler(
        self,
        problem: &Problem,
        models: Option<&Models>,
    ) -> Result<Box<dyn Sampler>, StrategyError> {
        let settings = self.settings(&problem.samplers)?;
        self.sampler_with(problem, &settings, models)
    }

    /// The sampler with these resolved settings (as a recording stores them).
    pub fn sampler_with(
        self,
        problem: &Problem,
        settings: &SettingsTable,
        models: Option<&Models>,
    ) -> Result<Box<dyn Sampler>, StrategyError> {
        // A resolved table is resolved again: a recorded one is checked.
        let settings =
            self.0
                .resolve(Some(settings))
                .map_err(|message| StrategyError::Settings {
                    table: self.table().to_string(),
                    message,
                })?;
        if self.needs_models() && models.is_none() {
            return Err(StrategyError::NoModels(self));
        }
        self.0.build(problem, &settings, Resources { models })
    }
}

impl PartialEq for Strategy {
    fn eq(&self, other: &Strategy) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Strategy {}

impl std::hash::Hash for Strategy {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.name().hash(h);
    }
}

impl PartialOrd for Strategy {
    fn partial_cmp(&self, other: &Strategy) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Strategy {
    /// The crate's strategies in their table's order, then others by name.
    fn cmp(&self, other: &Strategy) -> std::cmp::Ordering {
        let rank = |s: &Strategy| {
            Strategy::BUILTIN
                .iter()
                .position(|b| b.name() == s.name())
                .unwrap_or(usize::MAX)
        };
        (rank(self), self.name()).cmp(&(rank(other), other.name()))
    }
}

impl std::fmt::Debug for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Strategy({})", self.name())
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl AsRef<str> for Strategy {
    fn as_ref(&self) -> &str {
        self.name()
    }
}

impl serde::Serialize for Strategy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Strategy {
    /// A name of the program's registry ([`Registry::current`]).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Strategy, D::Error> {
        let name = String::deserialize(d)?;
        Strategy::parse(&name).map_err(serde::de::Error::custom)
    }
}

/// The strategies a program knows: the crate's ([`Registry::builtin`]) and
/// any it registers. Names are unique.
#[derive(Clone, Debug)]
pub struct Registry {
    strategies: Vec<Strategy>,
}

impl Default for Registry {
    fn default() -> Registry {
        Registry::builtin()
    }
}

impl Registry {
    /// The crate's strategies: uniform, biased, nn and the ablation arms.
    pub fn builtin() -> Registry {
        Registry {
            strategies: Strategy::BUILTIN.to_vec(),
        }
    }

    /// Adds a strategy (its factory lives as long as the program: a
    /// registry is made once per process); refused when its name is taken.
    pub fn register(self, factory: impl StrategyFactory) -> Result<Registry, StrategyError> {
        self.with(Strategy::of(Box::leak(Box::new(factory))))
    }

    /// Adds a strategy already made into a handle (a `static` factory).
    pub fn with(mut self, strategy: Strategy) -> Result<Registry, StrategyError> {
        if self.strategies.iter().any(|s| s.name() == strategy.name()) {
            return Err(StrategyError::Duplicate(strategy.name().to_string()));
        }
        self.strategies.push(strategy);
        Ok(self)
    }

    /// Every strategy, the crate's first, then in registration order.
    pub fn all(&self) -> &[Strategy] {
        &self.strategies
    }

    /// Every strategy's name.
    pub fn names(&self) -> Vec<&'static str> {
        self.strategies.iter().map(|s| s.name()).collect()
    }

    /// What `compare` and `bench` run by default: the paper's three, and
    /// any registered strategy that says it is a main one.
    pub fn main(&self) -> Vec<Strategy> {
        self.strategies
            .iter()
            .copied()
            .filter(|s| s.is_main())
            .collect()
    }

    /// The strategies that need no model files.
    pub fn model_free(&self) -> impl Iterator<Item = Strategy> + '_ {
        self.strategies
            .iter()
            .copied()
            .filter(|s| !s.needs_models())
    }

    /// The strategy of a name (as in `--strategies` lists and recordings).
    pub fn get(&self, name: &str) -> Result<Strategy, StrategyError> {
        let name = name.trim();
        self.strategies
            .iter()
            .copied()
            .find(|s| s.name() == name)
            .ok_or_else(|| StrategyError::Unknown {
                name: name.to_string(),
                known: self.names().iter().map(|s| s.to_string()).collect(),
            })
    }

    /// The strategy's colour by name (an unknown name gets a neutral grey).
    pub fn color_of(&self, name: &str) -> [u8; 3] {
        self.get(name).map_or([120, 120, 120], Strategy::color)
    }
}

/// The program's registry ([`Registry::install`]); `None`: the crate's.
static INSTALLED: std::sync::RwLock<Option<Registry>> = std::sync::RwLock::new(None);

impl Registry {
    /// Makes this the program's registry: what reads a strategy's name
    /// without a registry at hand (files read back, such as a benchmark's
    /// shards, and the palette) finds it here. `nngtl::cli::main_with`
    /// installs its registry.
    pub fn install(self) {
        let mut slot = INSTALLED.write().unwrap_or_else(|e| e.into_inner());
        *slot = Some(self);
    }

    /// The program's registry: the installed one, else the crate's.
    pub fn current() -> Registry {
        let slot = INSTALLED.read().unwrap_or_else(|e| e.into_inner());
        slot.clone().unwrap_or_else(Registry::builtin)
    }
}

impl Strategy {
    /// The strategy of a name in the program's registry ([`Registry::current`]).
    pub fn parse(name: &str) -> Result<Strategy, StrategyError> {
        Registry::current().get(name)
    }

    /// The crate's strategies that need no model files.
    pub fn model_free() -> impl Iterator<Item = Strategy> {
        Strategy::BUILTIN
            .iter()
            .copied()
            .filter(|s| !s.needs_models())
    }
}

/// Loads the models of `source` when any of `strategies` needs them.
pub fn models_for(
    strategies: &[Strategy],
    source: &ModelSource,
) -> Result<Option<Models>, ModelError> {
    if strategies.iter().any(|s| s.needs_models()) {
        Ok(Some(source.load()?))
    } else {
        Ok(None)
    }
}

// The crate's rows.

const UNIFORM: StrategyDef<NoSettings> = StrategyDef {
    color: [112, 112, 112],
    main: true,
    ..StrategyDef::new("uniform", "uniform over the free space", |_p, _s, _r| {
        Ok(Box::new(UniformSampler))
    })
};

const BIASED: StrategyDef<BiasedSettings> = StrategyDef {
    color: [31, 119, 180],
    main: true,
    ..StrategyDef::new(
        "biased",
        "biased toward the automaton's accepting states (S-1 to S-6)",
        |p, s, _r| Ok(Box::new(BiasedSampler::with_settings(p, s))),
    )
};

/// One row per NN-guided arm: the arm decides its name, doc and colour.
const NN_ARMS: [StrategyDef<NnSettings>; 7] = {
    use super::arm::Arm;
    const fn row(arm: Arm, color: [u8; 3]) -> StrategyDef<NnSettings> {
        StrategyDef {
            color,
            needs_models: true,
            main: matches!(arm, Arm::Full),
            table: Some("nn"),
            ..StrategyDef::new(arm.name(), arm.doc(), build_nn(arm))
        }
    }
    [
        row(Arm::Full, [148, 52, 160]),
        row(Arm::Flat, [227, 119, 194]),
        row(Arm::Regions, [44, 160, 44]),
        row(Arm::Weighted, [152, 223, 138]),
        row(Arm::Oracle, [188, 189, 34]),
        row(Arm::NoState, [23, 190, 207]),
        row(Arm::Reuse, [140, 86, 75]),
    ]
};

/// The builder of an NN-guided arm's sampler.
const fn build_nn(arm: super::arm::Arm) -> BuildFn<NnSettings> {
    use super::arm::Arm;
    macro_rules! each {
        ($($a:ident),+) => {
            match arm {
                $(Arm::$a => |p, s, r| nn_sampler(p, s, r, Arm::$a),)+
            }
        };
    }
    each!(Full, Flat, Regions, Weighted, Oracle, NoState, Reuse)
}

/// The sampler of the NN-guided strategy or one of its ablation arms.
#[cfg(feature = "nn")]
fn nn_sampler(
    problem: &Problem,
    settings: &NnSettings,
    resources: Resources<'_>,
    arm: super::arm::Arm,
) -> Result<Box<dyn Sampler>, StrategyError> {
    let strategy = Strategy::BUILTIN
        .iter()
        .copied()
        .find(|s| s.name() == arm.name())
        .unwrap_or(Strategy::NN);
    let models = resources.models.ok_or(StrategyError::NoModels(strategy))?;
    match super::NnSampler::arm(problem, models.clone(), arm, settings) {
        Ok(s) => Ok(Box::new(s)),
        Err(super::ArmError::Model(e)) => Err(StrategyError::Model(e)),
        Err(super::ArmError::Stand(message)) => Err(StrategyError::Build { strategy, message }),
    }
}

#[cfg(not(feature = "nn"))]
fn nn_sampler(
    _problem: &Problem,
    _settings: &NnSettings,
    _resources: Resources<'_>,
    _arm: super::arm::Arm,
) -> Result<Box<dyn Sampler>, StrategyError> {
    Err(StrategyError::Model(ModelError::FeatureOff))
}
