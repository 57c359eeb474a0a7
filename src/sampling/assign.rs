//! `--set TARGET.KEY=VALUE`: one setting of a strategy's table (`TARGET` a
//! strategy's name; its table is `[sampler.TABLE]`) or of the planner's
//! (`TARGET` = `planner`), applied to a scenario before its problem is
//! built, so that the problem never changes afterwards.

use serde::{Deserialize, Serialize};

use super::strategy::Registry;
use crate::problem::{PlannerConfig, Scenario};

/// One `TARGET.KEY=VALUE`, as typed (the value read as TOML; a bare word as
/// a string).
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// `planner`, or a strategy's name.
    pub target: String,
    /// The key in that table.
    pub key: String,
    /// The value.
    pub value: toml::Value,
    /// As typed.
    text: String,
}

impl std::str::FromStr for Assignment {
    type Err = String;
    fn from_str(s: &str) -> Result<Assignment, String> {
        let text = s.trim();
        let (path, raw) = text
            .split_once('=')
            .ok_or_else(|| format!("'{text}': expected TARGET.KEY=VALUE (e.g. nn.alpha=0.5)"))?;
        let (target, key) = path.trim().split_once('.').ok_or_else(|| {
            format!("'{text}': expected TARGET.KEY=VALUE, TARGET a strategy or `planner`")
        })?;
        let (target, key, raw) = (target.trim(), key.trim(), raw.trim());
        if target.is_empty() || key.is_empty() || raw.is_empty() {
            return Err(format!("'{text}': expected TARGET.KEY=VALUE"));
        }
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        Ok(Assignment {
            target: target.to_string(),
            key: key.to_string(),
            value,
            text: text.to_string(),
        })
    }
}

impl std::fmt::Display for Assignment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl Serialize for Assignment {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl<'de> Deserialize<'de> for Assignment {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Assignment, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

impl Assignment {
    /// Sets the value in `scenario` (its `[planner]` table, or the
    /// `[sampler.TABLE]` of the strategy named) and checks the table it
    /// changed; on failure, what is wrong, naming the assignment.
    pub fn apply(&self, scenario: &mut Scenario, registry: &Registry) -> Result<(), String> {
        let fail = |e: String| format!("--set {}: {e}", self.text);
        if self.target == "planner" {
            let mut table = match toml::Value::try_from(&scenario.planner) {
                Ok(toml::Value::Table(t)) => t,
                _ => return Err(fail("the planner's table cannot be written".into())),
            };
            table.insert(self.key.clone(), self.value.clone());
            let planner: PlannerConfig = toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| fail(e.message().to_string()))?;
            planner
                .validate()
                .map_err(|(key, e)| fail(format!("planner.{key}: {e}")))?;
            scenario.planner = planner;
            return Ok(());
        }
        let strategy = registry
            .get(&self.target)
            .map_err(|e| fail(e.to_string()))?;
        scenario
            .samplers
            .entry(strategy.table().to_string())
            .or_default()
            .insert(self.key.clone(), self.value.clone());
        strategy
            .settings(&scenario.samplers)
            .map(|_| ())
            .map_err(|e| fail(e.to_string()))
    }
}

/// The settings of the deprecated flags `--p-region P`, `--heat-power P`
/// and `--guide G`: for each flag given, the flag as typed and its `--set`
/// forms (the strategies' tables that read it).
pub fn deprecated_flags(
    p_region: Option<f64>,
    heat_power: Option<f64>,
    guide: Option<crate::workspace::GuideMode>,
) -> Vec<(String, Vec<Assignment>)> {
    let sets = |texts: Vec<String>| -> Vec<Assignment> {
        texts.iter().filter_map(|t| t.parse().ok()).collect()
    };
    let mut out = Vec::new();
    if let Some(p) = p_region {
        out.push((
            format!("--p-region {p}"),
            sets(vec![
                format!("biased.p_region={p}"),
                format!("nn.p_region={p}"),
            ]),
        ));
    }
    if let Some(p) = heat_power {
        out.push((
            format!("--heat-power {p}"),
            sets(vec![format!("nn.heat_power={p}")]),
        ));
    }
    if let Some(g) = guide {
        let g = g.name();
        out.push((
            format!("--guide {g}"),
            sets(vec![format!("biased.guide={g}"), format!("nn.guide={g}")]),
        ));
    }
    out
}

/// Applies every assignment to `scenario`, in order.
pub fn apply_all(
    assignments: &[Assignment],
    scenario: &mut Scenario,
    registry: &Registry,
) -> Result<(), String> {
    assignments
        .iter()
        .try_for_each(|a| a.apply(scenario, registry))
}

/// Checks that every `[sampler.TABLE]` of `scenario` is read by some
/// strategy of `registry` (a misspelt table would be silently ignored) and
/// that its keys and values are that strategy's.
pub fn check_tables(scenario: &Scenario, registry: &Registry) -> Result<(), String> {
    for table in scenario.samplers.keys() {
        if let Some(s) = registry.all().iter().find(|s| s.table() == table) {
            // Its keys and values, checked now, whichever strategies run.
            s.settings(&scenario.samplers)
                .map_err(|e| format!("{}: {e}", scenario.origin))?;
        } else {
            let mut known: Vec<&str> = registry.all().iter().map(|s| s.table()).collect();
            known.dedup();
            return Err(format!(
                "{}: [sampler.{table}]: no strategy reads this table (tables: {})",
                scenario.origin,
                known.join(", ")
            ));
        }
    }
    Ok(())
}
