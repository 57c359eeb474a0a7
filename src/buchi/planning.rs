//! What the samplers need of the automaton, computed once per task: successor
//! tables per exclusive letter, the distance `rho` between every pair of states
//! and the feasible accepting states (step S-1 of the paper).

use super::automaton::{Buchi, Guard, StateId};

/// A letter under exclusive labels: `0` is "no proposition", `i + 1` is
/// "exactly proposition `i`".
pub type Letter = usize;

/// Distance of a state pair with no connecting path.
pub const UNREACHABLE: u32 = u32::MAX;

/// The automaton as the planner sees it: the robot is in at most one region, so
/// the letters are "no proposition" and "exactly one proposition".
#[derive(Clone, Debug)]
pub struct PlanningAutomaton {
    buchi: Buchi,
    /// `letters[q][k]`: bit `l` set when the `k`-th edge of `q` is enabled by letter `l`.
    letters: Vec<Vec<u64>>,
    /// `succ[q][l]`: the states reached from `q` reading letter `l`, sorted.
    succ: Vec<Vec<Vec<StateId>>>,
    /// `rho[p][q]`: fewest transitions from `p` to `q` (at least one).
    rho: Vec<Vec<u32>>,
    feasible_accepting: Vec<StateId>,
    /// `cycle_letters[q]`: bit `l` set when reading letter `l` in `q` leads to a
    /// state from which `q` can be reached again (or to `q` itself).
    cycle_letters: Vec<u64>,
    available: u64,
}

impl PlanningAutomaton {
    /// Most propositions a planning automaton may carry (letters fit in a `u64`).
    pub const MAX_PROPS: usize = 63;

    /// Analyses `buchi` for planning. `available` is the set of letters the
    /// workspace can produce (bit `l` = letter `l`); transitions that only other
    /// letters enable are ignored by the planner.
    ///
    /// Returns `None` when the automaton has more than [`Self::MAX_PROPS`] propositions.
    pub fn new(buchi: Buchi, available: u64) -> Option<PlanningAutomaton> {
        let np = buchi.props.len();
        if np > Self::MAX_PROPS {
            return None;
        }
        let nl = np + 1;
        let all_letters = if nl == 64 { u64::MAX } else { (1u64 << nl) - 1 };
        let available = available & all_letters;
        let n = buchi.num_states();
        let letters: Vec<Vec<u64>> = buchi
            .edges
            .iter()
            .map(|es| {
                es.iter()
                    .map(|e| exclusive_letters(&e.guard, np) & available)
                    .collect()
            })
            .collect();
        let mut succ = vec![vec![Vec::new(); nl]; n];
        for (q, es) in buchi.edges.iter().enumerate() {
            for (k, e) in es.iter().enumerate() {
                for (l, targets) in succ[q].iter_mut().enumerate() {
                    if letters[q][k] >> l & 1 == 1 {
                        targets.push(e.to);
                    }
                }
            }
            for targets in &mut succ[q] {
                targets.sort_unstable();
                targets.dedup();
            }
        }
        // Breadth-first search from every state over enabled transitions.
        let mut rho = vec![vec![UNREACHABLE; n]; n];
        let mut queue = std::collections::VecDeque::new();
        for (p, row) in rho.iter_mut().enumerate() {
            queue.clear();
            for (k, e) in buchi.edges[p].iter().enumerate() {
                if letters[p][k] != 0 && row[e.to] == UNREACHABLE {
                    row[e.to] = 1;
                    queue.push_back(e.to);
                }
            }
            while let Some(q) = queue.pop_front() {
                let d = row[q];
                for (k, e) in buchi.edges[q].iter().enumerate() {
                    if letters[q][k] != 0 && row[e.to] == UNREACHABLE {
                        row[e.to] = d + 1;
                        queue.push_back(e.to);
                    }
                }
            }
        }
        let q0 = buchi.initial;
        let feasible_accepting = (0..n)
            .filter(|&q| {
                buchi.accepting[q]
                    && (q == q0 || rho[q0][q] != UNREACHABLE)
                    && rho[q][q] != UNREACHABLE
            })
            .collect();
        let cycle_letters = (0..n)
            .map(|q| {
                (0..nl)
                    .filter(|&l| {
                        succ[q][l]
                            .iter()
                            .any(|&t| t == q || rho[t][q] != UNREACHABLE)
                    })
                    .fold(0u64, |m, l| m | 1 << l)
            })
            .collect();
        Some(PlanningAutomaton {
            buchi,
            letters,
            succ,
            rho,
            feasible_accepting,
            cycle_letters,
            available,
        })
    }

    /// The underlying automaton.
    pub fn buchi(&self) -> &Buchi {
        &self.buchi
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.buchi.num_states()
    }

    /// Number of letters (one per proposition, and the empty letter).
    pub fn num_letters(&self) -> usize {
        self.buchi.props.len() + 1
    }

    /// The initial state.
    pub fn initial(&self) -> StateId {
        self.buchi.initial
    }

    /// Whether `q` is accepting.
    pub fn is_accepting(&self, q: StateId) -> bool {
        self.buchi.accepting[q]
    }

    /// Accepting states reachable from the initial state that lie on a cycle (S-1).
    pub fn feasible_accepting(&self) -> &[StateId] {
        &self.feasible_accepting
    }

    /// Whether a cycle back to `q` can start at a point labelled `letter` while
    /// in `q`: some successor on `letter` is `q` or can reach it. A prefix goal
    /// `(x, q)` is useful only when this holds for the label of `x`.
    #[inline]
    pub fn can_cycle(&self, q: StateId, letter: Letter) -> bool {
        self.cycle_letters[q] >> letter & 1 == 1
    }

    /// Whether a feasible accepting state can still be reached from `q` after
    /// reading `letter` (e.g. at the start: is the task satisfiable from here?).
    pub fn can_accept_after(&self, q: StateId, letter: Letter) -> bool {
        self.succ[q][letter].iter().any(|&t| {
            self.feasible_accepting
                .iter()
                .any(|&f| f == t || self.rho[t][f] != UNREACHABLE)
        })
    }

    /// The letters the workspace can produce.
    pub fn available_letters(&self) -> u64 {
        self.available
    }

    /// States reached from `q` when the robot's current label is `letter`.
    #[inline]
    pub fn successors(&self, q: StateId, letter: Letter) -> &[StateId] {
        &self.succ[q][letter]
    }

    /// Whether `q` moves to `to` on `letter`.
    #[inline]
    pub fn has_transition(&self, q: StateId, letter: Letter, to: StateId) -> bool {
        self.succ[q][letter].binary_search(&to).is_ok()
    }

    /// Fewest transitions from `p` to `q`, at least one; [`UNREACHABLE`] when none.
    #[inline]
    pub fn rho(&self, p: StateId, q: StateId) -> u32 {
        self.rho[p][q]
    }

    /// The successor states of `q` with the letters that enable each edge, as
    /// `(target, letter mask, guard)`; edges no available letter enables are skipped.
    pub fn edges_from(&self, q: StateId) -> impl Iterator<Item = (StateId, u64, &Guard)> + '_ {
        self.buchi.edges[q]
            .iter()
            .zip(&self.letters[q])
            .filter(|(_, m)| **m != 0)
            .map(|(e, m)| (e.to, *m, &e.guard))
    }
}

/// The exclusive letters a guard admits: bit 0 for the empty letter, bit `i + 1`
/// for the letter holding only proposition `i`.
pub fn exclusive_letters(guard: &Guard, num_props: usize) -> u64 {
    let mut mask = 0u64;
    if guard.eval(0) {
        mask |= 1;
    }
    for i in 0..num_props {
        if guard.eval(1u64 << i) {
            mask |= 1u64 << (i + 1);
        }
    }
    mask
}
