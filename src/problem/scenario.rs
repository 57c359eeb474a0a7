//! Scenario files (TOML), as `shared/contracts.md` specifies:
//!
//! ```toml
//! name = "case-study"                      # optional: the file stem
//! formula = "[]<> l1 && (!l1 U l2) && <> l3"
//!
//! [workspace]
//! bounds = [[0.0, 0.0], [1.0, 1.0]]        # [[xmin, ymin], [xmax, ymax]]
//! start = [0.1, 0.1]
//!
//! [[workspace.obstacles]]
//! polygon = [[0.4, 0.0], [0.6, 0.0], [0.6, 0.6], [0.4, 0.6]]
//!
//! [[workspace.regions]]
//! label = "l1"
//! polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]
//!
//! [planner]                                 # optional, see PlannerConfig
//! ```
//!
//! Unknown keys are refused. Loading checks every rule of [`crate::workspace::validate`]
//! and reports the first broken one with the file, the item and (when the
//! item came from the file) its line: `scenarios/x.toml: obstacle 2 (line
//! 12): polygon is not simple (edges 1 and 3 intersect)`. TOML syntax and
//! schema errors carry the file, line and column.

use crate::problem::PlannerConfig;
use crate::problem::config::MOVED_KEYS;
use crate::workspace::validate::{Rule, Violation, validate_workspace};
use crate::workspace::{Point, Polygon, Region, Workspace};
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use std::path::Path;

/// A planning problem: a formula over region labels, a workspace and the
/// planner's parameters, with the text it was read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The scenario's name (the file stem when the file has no `name`).
    pub name: String,
    /// The LTL formula, as written.
    pub formula: String,
    /// The workspace.
    pub workspace: Workspace,
    /// The `[planner]` table (defaults for missing keys).
    pub planner: PlannerConfig,
    /// The strategies' own tables, `[sampler.NAME]`, as written (each
    /// strategy reads, checks and fills in its own:
    /// [`crate::sampling::Strategy::settings`]).
    pub samplers: BTreeMap<String, toml::Table>,
    /// Notes for the user that do not stop the load (a deprecated key moved).
    pub notes: Vec<String>,
    /// `[workspace] map`: the ROS map YAML the obstacles were traced from
    /// (`nngtl import-map` writes it), as written: relative to the
    /// scenario file's folder, or absolute. Only drawn (the recording shows
    /// the occupancy grid under the workspace); planning reads the polygons.
    pub map: Option<String>,
    /// The file text verbatim (the recorder embeds it).
    pub source: String,
    /// Where it came from: the path, or `"<string>"`.
    pub origin: String,
}

/// Why a scenario could not be loaded or does not fit a formula.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{origin}: cannot read the scenario file: {source}")]
    Io {
        /// The path.
        origin: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax error, or a key missing, unknown or of the wrong type.
    #[error("{}", display_toml(.origin, .line_column, .message))]
    Toml {
        /// The path or `"<string>"`.
        origin: String,
        /// 1-based line and column, when toml reports a span.
        line_column: Option<(usize, usize)>,
        /// toml's message.
        message: String,
    },
    /// A rule of the scenario format is broken.
    #[error("{}", display_invalid(.origin, .line, .violation))]
    Invalid {
        /// The path or `"<string>"`.
        origin: String,
        /// 1-based line of the offending item in the file, when known.
        line: Option<usize>,
        /// Which rule, which item.
        violation: Violation,
    },
    /// Formula propositions with no region to back them.
    #[error(
        "{origin}: {} {}: {} (region labels: {}; set `allow_unbacked = true` under [planner] to treat them as always false)",
        if .propositions.len() == 1 { "proposition" } else { "propositions" },
        quote_list(.propositions),
        Rule::PropositionsBacked,
        if .labels.is_empty() { "none".to_string() } else { .labels.join(", ") }
    )]
    UnbackedPropositions {
        /// The path or `"<string>"`.
        origin: String,
        /// The propositions without a region.
        propositions: Vec<String>,
        /// The labels the scenario has.
        labels: Vec<String>,
    },
}

fn display_toml(origin: &str, lc: &Option<(usize, usize)>, message: &str) -> String {
    let message = message.trim_end();
    match lc {
        Some((l, c)) => format!("{origin}:{l}:{c}: invalid scenario TOML: {message}"),
        None => format!("{origin}: invalid scenario TOML: {message}"),
    }
}

fn display_invalid(origin: &str, line: &Option<usize>, v: &Violation) -> String {
    let item = match line {
        Some(l) => format!("{} (line {l})", v.item),
        None => v.item.clone(),
    };
    if v.detail.is_empty() {
        format!("{origin}: {item}: {}", v.rule)
    } else {
        format!("{origin}: {item}: {} ({})", v.rule, v.detail)
    }
}

fn quote_list(props: &[String]) -> String {
    props
        .iter()
        .map(|p| format!("`{p}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl ScenarioError {
    /// The rule broken, for validation errors.
    pub fn rule(&self) -> Option<Rule> {
        match self {
            ScenarioError::Invalid { violation, .. } => Some(violation.rule),
            ScenarioError::UnbackedPropositions { .. } => Some(Rule::PropositionsBacked),
            _ => None,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    formula: String,
    workspace: RawWorkspace,
    #[serde(default)]
    planner: PlannerConfig,
    #[serde(default)]
    sampler: BTreeMap<String, toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorkspace {
    bounds: [[f64; 2]; 2],
    start: [f64; 2],
    #[serde(default)]
    map: Option<String>,
    #[serde(default)]
    obstacles: Vec<toml::Spanned<RawObstacle>>,
    #[serde(default)]
    regions: Vec<toml::Spanned<RawRegion>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    polygon: Vec<[f64; 2]>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    label: String,
    polygon: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct OutScenario<'a> {
    name: &'a str,
    formula: &'a str,
    workspace: OutWorkspace,
    planner: &'a PlannerConfig,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    sampler: &'a BTreeMap<String, toml::Table>,
}

#[derive(Serialize)]
struct OutWorkspace {
    bounds: [[f64; 2]; 2],
    start: [f64; 2],
    #[serde(skip_serializing_if = "Option::is_none")]
    map: Option<String>,
    obstacles: Vec<RawObstacle>,
    regions: Vec<RawRegion>,
}

fn coords(p: &Polygon) -> Vec<[f64; 2]> {
    p.vertices.iter().map(|v| [v.x, v.y]).collect()
}

/// 1-based line and column of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before, |k| &before[k + 1..])
        .chars()
        .count()
        + 1;
    (line, col)
}

/// The item a violation names, as (obstacle index) or (region index): its
/// byte offset in the file, to find its line.
fn item_line(v: &Violation, obstacle_lines: &[usize], region_lines: &[usize]) -> Option<usize> {
    let mut words = v.item.split_whitespace();
    let kind = words.next()?;
    let index: usize = words.next()?.parse().ok()?;
    match kind {
        "obstacle" => obstacle_lines.get(index).copied(),
        "region" => region_lines.get(index).copied(),
        _ => None,
    }
}

impl Scenario {
    /// Moves the `[planner]` keys that now belong to the strategies' tables
    /// ([`MOVED_KEYS`]) into those tables (a key a table sets already is
    /// kept there), with a deprecation note each.
    pub fn move_deprecated_keys(&mut self) {
        let moved = self.planner.take_moved();
        for (key, value) in moved {
            let Some((_, tables)) = MOVED_KEYS.iter().find(|(k, _)| *k == key) else {
                // Not a moved key: left for the check to name.
                self.planner.moved.insert(key, value);
                continue;
            };
            for t in tables.iter() {
                self.samplers
                    .entry(t.to_string())
                    .or_default()
                    .entry(key.clone())
                    .or_insert_with(|| value.clone());
            }
            let to: Vec<String> = tables
                .iter()
                .map(|t| format!("[sampler.{t}] {key}"))
                .collect();
            self.notes.push(format!(
                "{}: [planner] {key} is deprecated: it is now {} (read from there)",
                self.origin,
                to.join(" and ")
            ));
        }
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            origin: origin.clone(),
            source,
        })?;
        Scenario::from_toml_str(&text, &origin)
    }

    /// Parses and validates scenario text; `origin` names it in messages (a
    /// path, or `"<string>"`) and gives the default name (its file stem).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| ScenarioError::Toml {
            origin: origin.to_string(),
            line_column: e.span().map(|s| line_column(text, s.start)),
            message: e.message().to_string(),
        })?;
        let pt = |c: [f64; 2]| Point::new(c[0], c[1]);
        // Byte offsets of the items; their lines are counted only for a message.
        let obstacle_lines: Vec<usize> = raw
            .workspace
            .obstacles
            .iter()
            .map(|o| o.span().start)
            .collect();
        let region_lines: Vec<usize> = raw
            .workspace
            .regions
            .iter()
            .map(|r| r.span().start)
            .collect();
        let map = raw.workspace.map.clone();
        let workspace = Workspace {
            min: pt(raw.workspace.bounds[0]),
            max: pt(raw.workspace.bounds[1]),
            start: pt(raw.workspace.start),
            obstacles: raw
                .workspace
                .obstacles
                .into_iter()
                .map(|o| Polygon::from_coords(&o.into_inner().polygon))
                .collect(),
            regions: raw
                .workspace
                .regions
                .into_iter()
                .map(|r| {
                    let r = r.into_inner();
                    Region {
                        label: r.label,
                        polygon: Polygon::from_coords(&r.polygon),
                    }
                })
                .collect(),
        };
        let name = raw.name.unwrap_or_else(|| default_name(origin));
        let mut scenario = Scenario {
            name,
            formula: raw.formula,
            workspace,
            planner: raw.planner,
            samplers: raw.sampler,
            notes: Vec::new(),
            map,
            source: text.to_string(),
            origin: origin.to_string(),
        };
        scenario.move_deprecated_keys();
        scenario.check_rules().map_err(|violation| {
            let line = item_line(&violation, &obstacle_lines, &region_lines)
                .map(|offset| line_column(text, offset).0);
            ScenarioError::Invalid {
                origin: origin.to_string(),
                line,
                violation,
            }
        })?;
        Ok(scenario)
    }

    /// A scenario from parts (e.g. a generated workspace), not validated
    /// (call [`Scenario::validate`]); its `source` is [`Scenario::to_toml`]
    /// and its origin `"<string>"`.
    pub fn new(
        name: impl Into<String>,
        formula: impl Into<String>,
        workspace: Workspace,
        planner: PlannerConfig,
    ) -> Scenario {
        let mut s = Scenario {
            name: name.into(),
            formula: formula.into(),
            workspace,
            planner,
            samplers: BTreeMap::new(),
            notes: Vec::new(),
            map: None,
            source: String::new(),
            origin: "<string>".to_string(),
        };
        s.source = s.to_toml();
        s
    }

    /// The map YAML of `[workspace] map`, resolved against the scenario
    /// file's folder (a scenario read from a string resolves against the
    /// current folder).
    pub fn map_path(&self) -> Option<std::path::PathBuf> {
        let m = self.map.as_deref()?;
        let p = Path::new(m);
        if p.is_absolute() {
            return Some(p.to_path_buf());
        }
        let dir = Path::new(&self.origin)
            .parent()
            .filter(|_| self.origin != "<string>" && Path::new(&self.origin).is_file());
        Some(match dir {
            Some(d) => d.join(p),
            None => p.to_path_buf(),
        })
    }

    fn check_rules(&self) -> Result<(), Violation> {
        if self.formula.trim().is_empty() {
            return Err(Violation {
                rule: Rule::FormulaPresent,
                item: "formula".to_string(),
                detail: String::new(),
            });
        }
        validate_workspace(&self.workspace)?;
        self.planner.validate().map_err(|(key, detail)| Violation {
            rule: Rule::PlannerParameter,
            item: format!("planner.{key}"),
            detail,
        })
    }

    /// Checks every rule of the format again (e.g. after editing fields).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.check_rules()
            .map_err(|violation| ScenarioError::Invalid {
                origin: self.origin.clone(),
                line: None,
                violation,
            })
    }

    /// The scenario as TOML in the format above; reading it back gives the
    /// same name, formula, workspace and planner parameters (floats are
    /// written in shortest round-trip form).
    pub fn to_toml(&self) -> String {
        let ws = &self.workspace;
        let out = OutScenario {
            name: &self.name,
            formula: &self.formula,
            workspace: OutWorkspace {
                bounds: [[ws.min.x, ws.min.y], [ws.max.x, ws.max.y]],
                start: [ws.start.x, ws.start.y],
                map: self.map.clone(),
                obstacles: ws
                    .obstacles
                    .iter()
                    .map(|o| RawObstacle { polygon: coords(o) })
                    .collect(),
                regions: ws
                    .regions
                    .iter()
                    .map(|r| RawRegion {
                        label: r.label.clone(),
                        polygon: coords(&r.polygon),
                    })
                    .collect(),
            },
            planner: &self.planner,
            sampler: &self.samplers,
        };
        // Serialising plain strings, floats and arrays cannot fail.
        toml::to_string(&out).unwrap_or_default()
    }

    /// Checks that every proposition of the formula (`props`) labels a
    /// region; the error names the propositions without one. Region labels
    /// the formula does not use are fine.
    pub fn check_propositions(&self, props: &[String]) -> Result<(), ScenarioError> {
        self.check_propositions_with(props, false)
    }

    /// Like [`Scenario::check_propositions`]; with `allow_unbacked`, a
    /// proposition without a region is accepted (it is then always false:
    /// see [`Scenario::unbacked_propositions`] to warn about them).
    pub fn check_propositions_with(
        &self,
        props: &[String],
        allow_unbacked: bool,
    ) -> Result<(), ScenarioError> {
        let missing = self.unbacked_propositions(props);
        if missing.is_empty() || allow_unbacked {
            return Ok(());
        }
        Err(ScenarioError::UnbackedPropositions {
            origin: self.origin.clone(),
            propositions: missing,
            labels: self
                .workspace
                .regions
                .iter()
                .map(|r| r.label.clone())
                .collect(),
        })
    }

    /// The propositions of `props` that label no region, in order, without
    /// repeats.
    pub fn unbacked_propositions(&self, props: &[String]) -> Vec<String> {
        let mut missing: Vec<String> = Vec::new();
        for p in props {
            if self.workspace.region_index(p).is_none() && !missing.contains(p) {
                missing.push(p.clone());
            }
        }
        missing
    }
}

fn default_name(origin: &str) -> String {
    if origin == "<string>" {
        return "unnamed".to_string();
    }
    Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "unnamed".to_string())
}
