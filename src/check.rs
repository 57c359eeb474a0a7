//! `nngtl check`: an independent validation of a plan against its scenario.
//!
//! It shares nothing with the planner's transition logic: the geometry comes
//! from [`crate::workspace::trace`] (plain segment/edge arithmetic), and the
//! task is decided by evaluating the formula itself on the continuous label
//! trace of `prefix . suffix^omega` with [`crate::ltl::lasso`], boundary
//! crossings and touches included. No automaton is involved.
//!
//! May import: `ltl`, `workspace`, `plan` (the plan file format, not the planner) (the README's code map; `tests/structure.rs` checks it).

use thiserror::Error;

use crate::ltl::{self, Formula};
use crate::plan::PlanFile;
use crate::workspace::{Point, Workspace, trace};

/// Why a plan is invalid.
#[derive(Debug, Error, PartialEq)]
pub enum CheckError {
    /// The scenario's formula does not parse.
    #[error("the scenario's formula does not parse: {0}")]
    Formula(String),
    /// The plan has no prefix point.
    #[error("the plan's prefix is empty")]
    EmptyPrefix,
    /// The plan has no suffix point.
    #[error("the plan's suffix is empty")]
    EmptySuffix,
    /// The prefix does not start at the start point.
    #[error("prefix[0] = ({0:.6}, {1:.6}) is not the scenario's start")]
    WrongStart(f64, f64),
    /// The suffix does not start or end at the last prefix point.
    #[error("the suffix must start and end at the last prefix point ({0})")]
    SuffixNotClosed(&'static str),
    /// A waypoint is not in the free space.
    #[error("{part}[{index}] = ({x:.6}, {y:.6}) is not in the free space")]
    NotFree {
        /// `prefix` or `suffix`.
        part: &'static str,
        /// Waypoint index.
        index: usize,
        /// Its coordinates.
        x: f64,
        /// Its coordinates.
        y: f64,
    },
    /// A segment meets an obstacle.
    #[error("{part} segment {index} -> {next} passes through an obstacle")]
    Collision {
        /// `prefix` or `suffix`.
        part: &'static str,
        /// First waypoint.
        index: usize,
        /// Second waypoint.
        next: usize,
    },
    /// A cost field does not match the geometry.
    #[error("cost.{field} is {stated} but the plan gives {actual}")]
    Cost {
        /// Which field.
        field: &'static str,
        /// In the file.
        stated: f64,
        /// Recomputed.
        actual: f64,
    },
    /// `cost.lambda` is not a weight.
    #[error("cost.lambda is {0}, not a weight in [0, 1]")]
    BadLambda(f64),
    /// The trace violates the formula.
    #[error(
        "the robot's label trace does not satisfy the formula: prefix {prefix}, then ({cycle}) forever"
    )]
    Violated {
        /// The prefix trace, in words.
        prefix: String,
        /// The cycle trace, in words.
        cycle: String,
    },
}

/// The verdict on a valid plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The prefix trace, one letter per maximal interval of constant label.
    pub prefix_trace: Vec<String>,
    /// The cycle trace.
    pub cycle_trace: Vec<String>,
    /// The formula's propositions, bit `i` of a letter standing for `props[i]`.
    pub props: Vec<String>,
    /// The prefix trace as letters (what the judge read; tests judge it again
    /// with the formula's automaton).
    pub prefix_word: Vec<u64>,
    /// The cycle trace as letters.
    pub cycle_word: Vec<u64>,
}

const TOL: f64 = 1e-6;

fn polyline_len(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .sum()
}

/// The label trace of a polyline: the sequence of letters (bitsets over
/// `props`) met along it, consecutive repeats merged.
fn polyline_trace(ws: &Workspace, pts: &[Point], props: &[String]) -> Vec<u64> {
    let letter = |r: Option<usize>| -> u64 {
        r.and_then(|r| props.iter().position(|p| *p == ws.regions[r].label))
            .map_or(0, |i| 1u64 << i)
    };
    let mut word: Vec<u64> = Vec::new();
    let push = |l: u64, word: &mut Vec<u64>| {
        if word.last() != Some(&l) {
            word.push(l);
        }
    };
    if pts.len() == 1 {
        push(letter(trace::point_label(ws, &pts[0])), &mut word);
    }
    for w in pts.windows(2) {
        for r in trace::segment_labels(ws, &w[0], &w[1]) {
            push(letter(r), &mut word);
        }
    }
    word
}

fn words(word: &[u64], props: &[String]) -> String {
    word.iter()
        .map(|&l| {
            if l == 0 {
                "{}".to_string()
            } else {
                let names: Vec<&str> = (0..props.len())
                    .filter(|i| l >> i & 1 == 1)
                    .map(|i| props[i].as_str())
                    .collect();
                format!("{{{}}}", names.join(","))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Validates `plan` against the workspace and formula of its scenario.
pub fn check_plan(ws: &Workspace, formula: &str, plan: &PlanFile) -> Result<Verdict, CheckError> {
    let f: Formula = ltl::parse(formula).map_err(|e| CheckError::Formula(e.to_string()))?;
    let props = f.props();
    if props.len() > 64 {
        return Err(CheckError::Formula("more than 64 propositions".into()));
    }
    let to_pt = |p: &[f64; 2]| Point::new(p[0], p[1]);
    let prefix: Vec<Point> = plan.prefix.iter().map(to_pt).collect();
    let suffix: Vec<Point> = plan.suffix.iter().map(to_pt).collect();
    let (Some(first), Some(last)) = (prefix.first(), prefix.last()) else {
        return Err(CheckError::EmptyPrefix);
    };
    let (Some(s0), Some(s1)) = (suffix.first(), suffix.last()) else {
        return Err(CheckError::EmptySuffix);
    };
    if (first - ws.start).norm() > TOL {
        return Err(CheckError::WrongStart(first.x, first.y));
    }
    if (s0 - last).norm() > TOL {
        return Err(CheckError::SuffixNotClosed("first suffix point"));
    }
    if (s1 - last).norm() > TOL {
        return Err(CheckError::SuffixNotClosed("last suffix point"));
    }
    for (part, pts) in [("prefix", &prefix), ("suffix", &suffix)] {
        for (i, p) in pts.iter().enumerate() {
            if !trace::point_free(ws, p) {
                return Err(CheckError::NotFree {
                    part,
                    index: i,
                    x: p.x,
                    y: p.y,
                });
            }
        }
        for i in 1..pts.len() {
            if trace::segment_hits_obstacle(ws, &pts[i - 1], &pts[i]) {
                return Err(CheckError::Collision {
                    part,
                    index: i - 1,
                    next: i,
                });
            }
        }
    }
    let pre_len = polyline_len(&plan.prefix);
    let suf_len = polyline_len(&plan.suffix);
    let lam = plan.cost.lambda;
    if !(0.0..=1.0).contains(&lam) {
        return Err(CheckError::BadLambda(lam));
    }
    for (field, stated, actual) in [
        ("prefix", plan.cost.prefix, pre_len),
        ("suffix", plan.cost.suffix, suf_len),
        (
            "total",
            plan.cost.total,
            lam * pre_len + (1.0 - lam) * suf_len,
        ),
    ] {
        let close = (stated - actual).abs() <= TOL * (1.0 + actual.abs());
        if !close {
            return Err(CheckError::Cost {
                field,
                stated,
                actual,
            });
        }
    }
    let pre_word = polyline_trace(ws, &prefix, &props);
    let mut cyc_word = polyline_trace(ws, &suffix, &props);
    // The cycle's last letter is the next repetition's first: drop the repeat.
    if cyc_word.len() > 1 && cyc_word.first() == cyc_word.last() {
        cyc_word.pop();
    }
    let ok = ltl::lasso::holds(&f, &props, &pre_word, &cyc_word)
        .map_err(|e| CheckError::Formula(e.to_string()))?;
    if !ok {
        return Err(CheckError::Violated {
            prefix: words(&pre_word, &props),
            cycle: words(&cyc_word, &props),
        });
    }
    Ok(Verdict {
        prefix_trace: words(&pre_word, &props)
            .split(' ')
            .map(str::to_string)
            .collect(),
        cycle_trace: words(&cyc_word, &props)
            .split(' ')
            .map(str::to_string)
            .collect(),
        props,
        prefix_word: pre_word,
        cycle_word: cyc_word,
    })
}
