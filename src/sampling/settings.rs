//! Each strategy's own settings: the `[sampler.NAME]` table of a scenario
//! (`[sampler.biased]`, `[sampler.nn]`, ...), with its defaults, its ranges
//! and `deny_unknown_fields`. The planner's own keys stay in `[planner]`
//! ([`crate::problem::PlannerConfig`]). A strategy outside the crate brings
//! its own settings type; [`Settings`] is all it implements.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::workspace::GuideMode;

/// A strategy's settings type: read from its `[sampler.NAME]` table (every
/// key optional, so `#[serde(default)]`; unknown keys refused, so
/// `#[serde(deny_unknown_fields)]`), checked, and written back resolved
/// into recordings.
pub trait Settings:
    Serialize + DeserializeOwned + Default + Clone + std::fmt::Debug + Send + Sync + 'static
{
    /// Checks every value's range; on failure the key and what is wrong.
    fn validate(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }
}

/// The settings of a strategy that has none: its table must be empty.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoSettings {}

impl Settings for NoSettings {}

/// `[sampler.biased]`: the biased steps S-1 to S-6 (also the NN-guided
/// strategy's fallback, which reads them from `[sampler.nn]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BiasedSettings {
    /// Probability of picking `q_closest` among the tree nodes closest (in the
    /// automaton) to the chosen accepting state (S-2).
    pub p_closest: f64,
    /// Probability of sampling toward the target rather than uniformly (S-6).
    pub y_rand: f64,
    /// Standard deviation of S-6's distance, as a fraction of the
    /// workspace's length scale (the square root of its free area).
    pub distance_sd: f64,
    /// Standard deviation of S-6's heading, in radians.
    pub heading_sd: f64,
    /// Probability that a draw with a target region (S-4) samples inside
    /// that region's free part instead of S-6 (or C-2). 0, the paper's
    /// algorithm, by default; draws no random number when 0.
    pub p_region: f64,
    /// Where S-5 finds the next vertex toward a target: `auto` (the
    /// default: the exact visibility graph up to
    /// [`crate::workspace::guide::AutoLimits::DEFAULT`]'s corners, the grid
    /// guide on maps of more unless its raster closes the free space),
    /// `graph` or `grid`
    /// ([`crate::workspace::guide`]).
    pub guide: GuideMode,
}

impl Default for BiasedSettings {
    fn default() -> Self {
        BiasedSettings {
            p_closest: 0.9,
            y_rand: 0.8,
            distance_sd: 1.0 / 3.0,
            heading_sd: std::f64::consts::PI / 108.0,
            p_region: 0.0,
            guide: GuideMode::Auto,
        }
    }
}

/// The largest `heat_power` accepted: a power of a heatmap in (0, 1] past
/// this leaves only its hottest cell.
pub const MAX_HEAT_POWER: f64 = 16.0;

impl Settings for BiasedSettings {
    fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in [
            ("p_closest", self.p_closest),
            ("y_rand", self.y_rand),
            ("p_region", self.p_region),
        ] {
            unit(key, v)?;
        }
        if !(self.distance_sd.is_finite() && self.distance_sd > 0.0) {
            return Err((
                "distance_sd",
                format!("{} is not a finite number > 0", self.distance_sd),
            ));
        }
        if !(self.heading_sd.is_finite() && self.heading_sd >= 0.0) {
            return Err((
                "heading_sd",
                format!("{} is not a finite number >= 0", self.heading_sd),
            ));
        }
        Ok(())
    }
}

/// `[sampler.nn]`: the NN-guided strategy (C-1, C-2) and its ablation arms,
/// with the biased steps' keys for its fallback.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NnSettings {
    /// Probability of following the networks' predictions (C-1).
    pub alpha: f64,
    /// The power C-2 raises its heatmap to before drawing from it: above 1
    /// it sharpens the heatmap. 1, the paper's algorithm, by default.
    pub heat_power: f64,
    /// As [`BiasedSettings::p_closest`].
    pub p_closest: f64,
    /// As [`BiasedSettings::y_rand`].
    pub y_rand: f64,
    /// As [`BiasedSettings::distance_sd`].
    pub distance_sd: f64,
    /// As [`BiasedSettings::heading_sd`].
    pub heading_sd: f64,
    /// As [`BiasedSettings::p_region`] (a region draw instead of C-2).
    pub p_region: f64,
    /// As [`BiasedSettings::guide`].
    pub guide: GuideMode,
    /// The corner of C-2's rectangle opposite `x_closest`: the target point
    /// `x^L` (the paper's algorithm, the default) or S-5's waypoint toward
    /// it (the first corner of the shortest path that `x_closest` sees).
    pub rect: HeatRect,
    /// The probability that a draw toward the target keeps C-2 when `x^L`
    /// is out of sight of `x_closest` (S-5's waypoint is an obstacle
    /// corner); otherwise it samples toward the waypoint as S-6 does. 1,
    /// the paper's algorithm, by default: C-2 always, no waypoint looked
    /// up and no random number drawn. 0.5 is measured in
    /// `docs/real-maps.md` ("C-2 out of sight").
    pub out_of_sight: f64,
}

/// Where C-2's rectangle reaches from `x_closest` (`[sampler.nn] rect`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeatRect {
    /// The target point `x^L` (the paper's C-2).
    #[default]
    Target,
    /// S-5's waypoint toward `x^L`: on a map of rooms the rectangle then
    /// spans the route's next leg (through the next door), not the rooms
    /// between `x_closest` and the target.
    Waypoint,
}

impl Default for NnSettings {
    fn default() -> Self {
        let b = BiasedSettings::default();
        NnSettings {
            alpha: 0.8,
            heat_power: 1.0,
            p_closest: b.p_closest,
            y_rand: b.y_rand,
            distance_sd: b.distance_sd,
            heading_sd: b.heading_sd,
            p_region: b.p_region,
            guide: b.guide,
            rect: HeatRect::Target,
            out_of_sight: 1.0,
        }
    }
}

impl NnSettings {
    /// The biased steps' settings inside these.
    pub fn biased(&self) -> BiasedSettings {
        BiasedSettings {
            p_closest: self.p_closest,
            y_rand: self.y_rand,
            distance_sd: self.distance_sd,
            heading_sd: self.heading_sd,
            p_region: self.p_region,
            guide: self.guide,
        }
    }
}

impl Settings for NnSettings {
    fn validate(&self) -> Result<(), (&'static str, String)> {
        unit("alpha", self.alpha)?;
        unit("out_of_sight", self.out_of_sight)?;
        if !(self.heat_power.is_finite()
            && self.heat_power > 0.0
            && self.heat_power <= MAX_HEAT_POWER)
        {
            return Err((
                "heat_power",
                format!(
                    "{} is not a number in (0, {MAX_HEAT_POWER}]",
                    self.heat_power
                ),
            ));
        }
        self.biased().validate()
    }
}

/// A probability's check.
fn unit(key: &'static str, v: f64) -> Result<(), (&'static str, String)> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err((key, format!("{v} is not in [0, 1]")))
    }
}
