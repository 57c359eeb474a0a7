//! `nngtl generate`: random scenarios as in the published experiments: the
//! workspace generator of [`crate::workspace::generate`], formulas from the
//! Spot randltl pool (propositions a..g named l1..l7), with the same filters
//! (a feasible accepting state, at least two transitions from the initial state).
//!
//! May import: `ltl`, `buchi`, `workspace`, `problem` (the README's code map; `tests/structure.rs` checks it).

use rand::{Rng, SeedableRng};
use thiserror::Error;

use crate::buchi::{self, PlanningAutomaton, TranslateOptions, UNREACHABLE};
use crate::ltl::{self, Formula};
use crate::problem::PlannerConfig;
use crate::problem::Scenario;
use crate::workspace::generate::random_workspace;

/// The formula pool shipped with nngtl (a copy of `shared/corpus/spot-randltl.txt`).
pub const SHIPPED_CORPUS: &str = include_str!("../data/spot-randltl.txt");

/// The seed of attempt `attempt` at instance `k` of a set seeded `seed`
/// (`nngtl dataset`, `nngtl bench`): splitmix64 three times, so that
/// neighbouring seeds and indices give unrelated streams.
pub fn instance_seed(seed: u64, k: usize, attempt: usize) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    mix(mix(mix(seed) ^ k as u64) ^ attempt as u64)
}

/// Why generation failed.
#[derive(Debug, Error)]
pub enum GenerateError {
    /// No formula of the pool passes the filters.
    #[error(
        "no formula of the pool passes the filters (parses, translates, feasible accepting state at least 2 transitions from the initial state)"
    )]
    EmptyPool,
}

/// Renames Spot's propositions `a`..`g` to `l1`..`l7` (others are kept).
fn rename(f: &Formula) -> Formula {
    use Formula::*;
    let b = |g: &Formula| Box::new(rename(g));
    match f {
        True => True,
        False => False,
        Atom(a) => match a.as_bytes() {
            [c @ b'a'..=b'g'] => Atom(format!("l{}", c - b'a' + 1)),
            _ => Atom(a.clone()),
        },
        Not(g) => Not(b(g)),
        And(g, h) => And(b(g), b(h)),
        Or(g, h) => Or(b(g), b(h)),
        Implies(g, h) => Implies(b(g), b(h)),
        Equiv(g, h) => Equiv(b(g), b(h)),
        Until(g, h) => Until(b(g), b(h)),
        Release(g, h) => Release(b(g), b(h)),
        WeakUntil(g, h) => WeakUntil(b(g), b(h)),
        StrongRelease(g, h) => StrongRelease(b(g), b(h)),
        Eventually(g) => Eventually(b(g)),
        Globally(g) => Globally(b(g)),
    }
}

/// A pool formula with its propositions `a`..`g` named `l1`..`l7`, printed in
/// Spot syntax; `None` when it does not parse.
pub fn rename_props(formula: &str) -> Option<String> {
    ltl::parse(formula).ok().map(|f| rename(&f).to_string())
}

/// Whether a pool formula is a usable task: it parses, translates, and its
/// planning automaton (all seven regions present) has a feasible accepting
/// state at least two transitions from the initial state.
pub fn usable(formula: &str) -> bool {
    let Ok(f) = ltl::parse(formula) else {
        return false;
    };
    let opts = TranslateOptions {
        exclusive: true,
        ..TranslateOptions::default()
    };
    let Ok(b) = buchi::translate(&f, &opts) else {
        return false;
    };
    let np = b.props.len();
    let Some(aut) = PlanningAutomaton::new(
        b,
        if np >= 63 {
            u64::MAX
        } else {
            (1u64 << (np + 1)) - 1
        },
    ) else {
        return false;
    };
    let q0 = aut.initial();
    // As the published filter: no accepting state reachable in fewer than 2 steps.
    aut.feasible_accepting()
        .iter()
        .all(|&q| q != q0 && aut.rho(q0, q) != UNREACHABLE && aut.rho(q0, q) >= 2)
        && !aut.feasible_accepting().is_empty()
}

/// `count` scenarios named `gen-<seed>-<k>`, deterministic in `seed`.
pub fn generate(
    pool: &str,
    count: usize,
    seed: u64,
) -> Result<Vec<(String, Scenario)>, GenerateError> {
    let formulas: Vec<&str> = pool
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut rejected = 0usize;
    while out.len() < count {
        if formulas.is_empty() || rejected > 100_000 {
            return Err(GenerateError::EmptyPool);
        }
        let picked = formulas[rng.random_range(0..formulas.len())];
        let Some(formula) = rename_props(picked).filter(|f| usable(f)) else {
            rejected += 1;
            continue;
        };
        let name = format!("gen-{seed}-{:04}", out.len());
        // The start's own label may already rule the task out (e.g. `l6 & ...`
        // started outside l6): draw the workspace again, a few times.
        for _ in 0..8 {
            let workspace = random_workspace(&mut rng);
            let sc = Scenario::new(
                name.clone(),
                formula.clone(),
                workspace,
                PlannerConfig::default(),
            );
            let Ok(problem) = crate::problem::problem_of(&sc, None) else {
                rejected += 1;
                break;
            };
            let q0 = problem.automaton.initial();
            if problem.can_reach_goal_after(q0, problem.letter_at(&sc.workspace.start)) {
                out.push((name, sc));
                break;
            }
            rejected += 1;
        }
    }
    Ok(out)
}
