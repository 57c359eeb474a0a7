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

/// Most propositions a floor-plan task's formula has.
pub const FLOOR_PLAN_PROPS: usize = 4;

/// One generated floor plan with a task on it: the map to write (PGM and
/// YAML, [`crate::workspace::floorplan`]) and a regions file for `nngtl
/// import-map` (formula, start in a corridor, one square region per
/// proposition in a room).
#[derive(Clone, Debug)]
pub struct FloorPlanTask {
    /// `floor-<seed>-<kkkk>` (`k` in four digits).
    pub name: String,
    /// The map.
    pub plan: crate::workspace::floorplan::FloorPlan,
    /// The regions file's text.
    pub regions: String,
}

/// Floor plan `k` of a set seeded `seed`, attempt `attempt` (a new plan and
/// task per attempt): a formula of the pool with at most
/// [`FLOOR_PLAN_PROPS`] propositions that [`usable`] accepts, the start on
/// a corridor's centre line, each region a square of 0.6 to 1 m in a room
/// (distinct rooms while there are enough), on free cells with 0.3 m to
/// spare, that the start reaches through free cells. `None` when no formula of the pool fits or the regions find no
/// room.
pub fn floor_plan_task(pool: &str, seed: u64, k: usize, attempt: usize) -> Option<FloorPlanTask> {
    use crate::workspace::floorplan::{FREE, floor_plan};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(instance_seed(seed, k, attempt));
    let plan = floor_plan(&mut rng);
    let formulas: Vec<&str> = pool
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let mut formula = None;
    for _ in 0..1000 {
        let &f = formulas.get(rng.random_range(0..formulas.len().max(1)))?;
        let Some(f) = rename_props(f) else { continue };
        let props = ltl::parse(&f).map(|p| p.props()).unwrap_or_default();
        if !props.is_empty() && props.len() <= FLOOR_PLAN_PROPS && usable(&f) {
            formula = Some((f, props));
            break;
        }
    }
    let (formula, props) = formula?;
    let mut props: Vec<String> = props.into_iter().collect();
    props.sort();
    let clear = |x0: f64, y0: f64, x1: f64, y1: f64| {
        let r = plan.resolution;
        let mut y = y0;
        while y <= y1 {
            let mut x = x0;
            while x <= x1 {
                if plan.at(x, y) != Some(FREE) {
                    return false;
                }
                x += r / 2.0;
            }
            y += r / 2.0;
        }
        true
    };
    let c = plan.corridors[rng.random_range(0..plan.corridors.len())];
    let cy = (c[1] + c[3]) / 2.0;
    let mut start = None;
    for _ in 0..200 {
        let x = rng.random_range(c[0] + 0.5..c[2] - 0.5);
        if clear(x - 0.2, cy - 0.2, x + 0.2, cy + 0.2) {
            start = Some((x, cy));
            break;
        }
    }
    let (sx, sy) = start?;
    // The free cells the start reaches (4-connected): regions go there only.
    let (w, h, res) = (plan.width, plan.height, plan.resolution);
    let cell = |x: f64, y: f64| -> Option<usize> {
        let (c, r) = ((x / res).floor(), (y / res).floor());
        (c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h)
            .then(|| (h - 1 - r as usize) * w + c as usize)
    };
    let labels = crate::workspace::occupancy::components4(w, h, |k| plan.pixels[k] == FREE);
    let home = cell(sx, sy).map(|k| labels[k]);
    let reachable = |x: f64, y: f64| {
        cell(x, y).is_some_and(|k| Some(labels[k]) == home && labels[k] != u32::MAX)
    };
    let mut rooms: Vec<usize> = (0..plan.rooms.len())
        .filter(|&i| {
            let r = plan.rooms[i].rect;
            r[2] - r[0] >= 2.0 && r[3] - r[1] >= 2.0
        })
        .collect();
    if rooms.is_empty() {
        return None;
    }
    for i in (1..rooms.len()).rev() {
        rooms.swap(i, rng.random_range(0..=i));
    }
    let mut text = format!(
        "# Drawn by `nngtl generate --floorplans` (seed {seed}, plan {k}, attempt {attempt}).\nformula = {formula:?}\n\n[workspace]\nstart = [{sx}, {sy}]\n"
    );
    for (n, p) in props.iter().enumerate() {
        let room = plan.rooms[rooms[n % rooms.len()]].rect;
        let side = rng.random_range(0.6..1.0f64);
        let mut placed = None;
        for _ in 0..100 {
            let (lo, hi) = (room[0] + 0.5, room[2] - 0.5 - side);
            let (blo, bhi) = (room[1] + 0.5, room[3] - 0.5 - side);
            if hi <= lo || bhi <= blo {
                break;
            }
            let (x, y) = (rng.random_range(lo..hi), rng.random_range(blo..bhi));
            if clear(x - 0.3, y - 0.3, x + side + 0.3, y + side + 0.3) && reachable(x, y) {
                placed = Some((x, y));
                break;
            }
        }
        let (x, y) = placed?;
        text.push_str(&format!(
            "\n[[workspace.regions]]\nlabel = {p:?}\npolygon = [[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]\n",
            x + side,
            x + side,
            y + side,
            y + side
        ));
    }
    Some(FloorPlanTask {
        name: format!("floor-{seed}-{k:04}"),
        plan,
        regions: text,
    })
}
