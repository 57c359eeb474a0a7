//! The networks' inputs, one code path for training data and inference.
//!
//! # The workspace tensor (`map`, `8 x 200 x 200`)
//! The workspace is rasterised at [`GRID`] x [`GRID`] cells by
//! [`crate::workspace::raster::rasterize`]: cell `(row, col)`,
//! **row 0 at the top** (largest y), **column 0 at the left** (smallest x),
//! row-major as an image; a cell's class is that of its centre. A point on a
//! cell boundary belongs to the cell below-right of it, except on the upper
//! and right bounds (see [`Raster::cell_of`](crate::workspace::Raster::cell_of)).
//! The tensor is channel-major, `map[c][row][col]`:
//! - channel 0: `1` in obstacle cells, `-1` in the start cell (the tree root's
//!   point), `0` elsewhere;
//! - channel `i` in `1..=7`: `1` in the cells of the regions labeled with the
//!   `i`-th proposition of the planning automaton ([`Buchi::props`], sorted by
//!   name for a translated formula: `l1 < l2 < ... < l7`), `0` elsewhere.
//!   Channels of propositions the formula does not use stay `0`, and so do
//!   regions whose label the formula does not use.
//!
//! # The automaton graph
//! The paper's heterogeneous graph, padded to [`MAX_NODES`] nodes:
//! - nodes `0..num_states`: automaton state `q` is node `q`, with features
//!   `[initial, feasible accepting, distance]` in columns 0..3: `distance` is
//!   the fewest transitions to a prefix-goal state
//!   ([`Problem::goal_states`]; `0` for such a state) divided by the largest
//!   finite such distance, `-1` when none is reachable;
//! - then one node per cube of each enabled transition's guard (a disjunction
//!   gives several nodes, so no guard is cut down to one conjunction), with
//!   the cube in columns 3..10: `1` where the proposition must hold, `-1`
//!   where it must not, `0` otherwise;
//! - then one pooling node;
//! - columns 10..13: the node type one-hot `[state, transition, pool]`; a
//!   padding row is all zeros.
//!
//! Edges (`adj[i][j] = 1`: node `i` receives from node `j`): state -> each of
//! its outgoing transition nodes, transition node -> its target state, every
//! node -> the pooling node, and a self-loop on every node.
//!
//! [`Buchi::props`]: crate::buchi::Buchi::props

use thiserror::Error;

use crate::buchi::UNREACHABLE;
use crate::problem::Problem;
use crate::workspace::raster::rasterize;
use crate::workspace::{Cell, Point};

/// Cells per side of the map tensor.
pub const GRID: usize = 200;
/// Propositions the networks take (the map has one channel more).
pub const MAX_PROPS: usize = 7;
/// Channels of the map tensor.
pub const MAP_CHANNELS: usize = MAX_PROPS + 1;
/// Automaton states the networks take.
pub const MAX_STATES: usize = 32;
/// Transition nodes (guard cubes) the networks take.
pub const MAX_TRANSITIONS: usize = 128;
/// Padded node count: states, transitions and the pooling node.
pub const MAX_NODES: usize = MAX_STATES + MAX_TRANSITIONS + 1;
/// Features per node.
pub const NODE_FEATURES: usize = 3 + MAX_PROPS + 3;

/// Why a problem cannot be encoded for the networks.
#[derive(Debug, Error, PartialEq)]
pub enum EncodeError {
    /// More propositions than map channels.
    #[error(
        "the task has {0} propositions; the networks take at most {MAX_PROPS} (one map channel each)"
    )]
    TooManyPropositions(usize),
    /// The automaton is larger than the padded graph.
    #[error(
        "the automaton has {states} states and {transitions} transition cubes; the networks take at most {MAX_STATES} states and {MAX_TRANSITIONS} cubes"
    )]
    TooLarge {
        /// States.
        states: usize,
        /// Guard cubes over enabled transitions.
        transitions: usize,
    },
}

/// The automaton as the networks see it (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct GraphEncoding {
    /// `MAX_NODES x NODE_FEATURES`, row-major.
    pub node_feat: Vec<f32>,
    /// `MAX_NODES x MAX_NODES`, row-major: `adj[i * MAX_NODES + j]` = 1 when `i` receives from `j`.
    pub adj: Vec<u8>,
    /// `MAX_NODES`: 1 on real nodes.
    pub node_mask: Vec<u8>,
    /// Automaton states (nodes `0..num_states`).
    pub num_states: usize,
    /// Real nodes.
    pub num_nodes: usize,
}

/// Checks that `problem` fits the networks' inputs.
pub fn check_fits(problem: &Problem) -> Result<(), EncodeError> {
    let np = problem.automaton.buchi().props.len();
    if np > MAX_PROPS {
        return Err(EncodeError::TooManyPropositions(np));
    }
    let states = problem.automaton.num_states();
    let transitions = transition_cubes(problem);
    if states > MAX_STATES || transitions > MAX_TRANSITIONS {
        return Err(EncodeError::TooLarge {
            states,
            transitions,
        });
    }
    Ok(())
}

fn transition_cubes(problem: &Problem) -> usize {
    let aut = &problem.automaton;
    (0..aut.num_states())
        .map(|q| {
            aut.edges_from(q)
                .map(|(_, _, g)| g.cubes.len())
                .sum::<usize>()
        })
        .sum()
}

/// The map tensor of `problem` with the start cell at `start` (the prefix
/// tree's start, or a suffix tree's root), `MAP_CHANNELS x GRID x GRID`
/// channel-major, values in {-1, 0, 1}.
pub fn encode_map(problem: &Problem, start: &Point) -> Result<Vec<i8>, EncodeError> {
    encode_map_from(problem, &rasterize(&problem.workspace, GRID), start)
}

/// [`encode_map`] from the workspace's raster at [`GRID`] cells (made once
/// per problem: every tree root of a run shares it).
pub fn encode_map_from(
    problem: &Problem,
    raster: &crate::workspace::raster::Raster,
    start: &Point,
) -> Result<Vec<i8>, EncodeError> {
    check_fits(problem)?;
    let plane = GRID * GRID;
    let mut map = vec![0i8; MAP_CHANNELS * plane];
    for (k, cell) in raster.cells.iter().enumerate() {
        match *cell {
            Cell::Obstacle => map[k] = 1,
            Cell::Region(r) => {
                let l = problem.region_letter(r);
                if l != 0 {
                    map[l * plane + k] = 1;
                }
            }
            Cell::Free => {}
        }
    }
    if let Some((row, col)) = raster.cell_of(start) {
        map[row * GRID + col] = -1;
    }
    Ok(map)
}

/// The automaton graph of `problem` (see the module docs).
pub fn encode_automaton(problem: &Problem) -> Result<GraphEncoding, EncodeError> {
    check_fits(problem)?;
    let aut = &problem.automaton;
    let n = aut.num_states();
    let goals = problem.goal_states();
    let dist: Vec<Option<u32>> = (0..n)
        .map(|q| {
            if goals.contains(&q) {
                Some(0)
            } else {
                goals
                    .iter()
                    .map(|&f| aut.rho(q, f))
                    .filter(|&d| d != UNREACHABLE)
                    .min()
            }
        })
        .collect();
    let max_d = dist.iter().flatten().copied().max().unwrap_or(0).max(1) as f32;
    let f = NODE_FEATURES;
    let mut node_feat = vec![0f32; MAX_NODES * f];
    let mut adj = vec![0u8; MAX_NODES * MAX_NODES];
    let mut node_mask = vec![0u8; MAX_NODES];
    for q in 0..n {
        let row = &mut node_feat[q * f..(q + 1) * f];
        row[0] = f32::from(u8::from(q == aut.initial()));
        row[1] = f32::from(u8::from(goals.contains(&q)));
        row[2] = dist[q].map_or(-1.0, |d| d as f32 / max_d);
        row[10] = 1.0;
    }
    let mut next = n;
    for q in 0..n {
        for (to, _, guard) in aut.edges_from(q) {
            for cube in &guard.cubes {
                let t = next;
                next += 1;
                let row = &mut node_feat[t * f..(t + 1) * f];
                for p in 0..MAX_PROPS {
                    if cube.pos >> p & 1 == 1 {
                        row[3 + p] = 1.0;
                    } else if cube.neg >> p & 1 == 1 {
                        row[3 + p] = -1.0;
                    }
                }
                row[11] = 1.0;
                adj[t * MAX_NODES + q] = 1; // state -> transition
                adj[to * MAX_NODES + t] = 1; // transition -> target state
            }
        }
    }
    let pool = next;
    node_feat[pool * f + 12] = 1.0;
    let num_nodes = pool + 1;
    for v in 0..num_nodes {
        node_mask[v] = 1;
        adj[v * MAX_NODES + v] = 1;
        adj[pool * MAX_NODES + v] = 1;
    }
    Ok(GraphEncoding {
        node_feat,
        adj,
        node_mask,
        num_states: n,
        num_nodes,
    })
}

/// The cells a polyline passes through (every cell the segments touch,
/// corners included), then grown by the four neighbours of each, without
/// obstacle cells: the PathNet label, `GRID x GRID` row-major, 0/1.
pub fn path_mask(problem: &Problem, path: &[Point]) -> Vec<u8> {
    let raster = rasterize(&problem.workspace, GRID);
    let mut on = vec![false; GRID * GRID];
    let ws = &problem.workspace;
    let (w, h) = (ws.max.x - ws.min.x, ws.max.y - ws.min.y);
    // Continuous grid coordinates: u along columns, v along rows (down).
    let uv = |p: &Point| {
        (
            (p.x - ws.min.x) / w * GRID as f64,
            (ws.max.y - p.y) / h * GRID as f64,
        )
    };
    let mut mark = |u: f64, v: f64| {
        let c = (u.floor().max(0.0) as usize).min(GRID - 1);
        let r = (v.floor().max(0.0) as usize).min(GRID - 1);
        on[r * GRID + c] = true;
    };
    for (i, p) in path.iter().enumerate() {
        let (u0, v0) = uv(p);
        mark(u0, v0);
        let Some(q) = path.get(i + 1) else { break };
        let (u1, v1) = uv(q);
        // Every crossing of a vertical or horizontal grid line splits the
        // segment; the midpoint of each piece lies in a cell it passes through.
        let mut ts = vec![0.0, 1.0];
        for (a, b) in [(u0, u1), (v0, v1)] {
            if (b - a).abs() > 0.0 {
                let (lo, hi) = (a.min(b), a.max(b));
                let mut g = lo.floor() + 1.0;
                while g < hi {
                    ts.push((g - a) / (b - a));
                    g += 1.0;
                }
            }
        }
        ts.sort_by(f64::total_cmp);
        for pair in ts.windows(2) {
            let t = 0.5 * (pair[0] + pair[1]);
            mark(u0 + (u1 - u0) * t, v0 + (v1 - v0) * t);
        }
        mark(u1, v1);
    }
    let mut mask = vec![0u8; GRID * GRID];
    for r in 0..GRID {
        for c in 0..GRID {
            if !on[r * GRID + c] {
                continue;
            }
            let mut set = |rr: usize, cc: usize| {
                if raster.cells[rr * GRID + cc] != Cell::Obstacle {
                    mask[rr * GRID + cc] = 1;
                }
            };
            set(r, c);
            if r > 0 {
                set(r - 1, c);
            }
            if r + 1 < GRID {
                set(r + 1, c);
            }
            if c > 0 {
                set(r, c - 1);
            }
            if c + 1 < GRID {
                set(r, c + 1);
            }
        }
    }
    mask
}
