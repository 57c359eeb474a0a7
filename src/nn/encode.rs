//! The networks' inputs, one code path for training data and inference.
//!
//! # The workspace tensor (`map`, `8 x 200 x 200`)
//! The workspace is rasterised at [`GRID`] x [`GRID`] cells over its
//! [`frame`] (its bounds, the shorter side padded to the longer one's length
//! on both ends, so that a non-square map keeps its proportions and the pad
//! reads as obstacle) by [`crate::workspace::raster::rasterize_in`]: cell `(row, col)`,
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
use crate::workspace::raster::{Raster, rasterize_in};
use crate::workspace::{Cell, Point, Workspace};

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

/// The square the networks see `ws` in, `(min, max)`: the bounds along the
/// longer side; along the shorter one, the bounds padded by half the
/// difference on each end. A square workspace's frame is its bounds, bit for
/// bit (sides equal to 1e-9 relative count as square). Stretching a non-square map into the square instead would distort
/// its corridors and rooms (a 60 x 15 m floor would have cells four times
/// as tall as wide), which the networks, trained on squares, never saw.
pub fn frame(ws: &Workspace) -> (Point, Point) {
    let (w, h) = (ws.max.x - ws.min.x, ws.max.y - ws.min.y);
    // Sides equal but for rounding (2.3 - 0.3 against 2.1 - 0.1) are equal:
    // such a workspace is square, and its frame its bounds.
    let pad = |long: f64, short: f64| {
        if short < long * (1.0 - 1e-9) {
            (long - short) / 2.0
        } else {
            0.0
        }
    };
    let (px, py) = (pad(h, w), pad(w, h));
    (
        Point::new(ws.min.x - px, ws.min.y - py),
        Point::new(ws.max.x + px, ws.max.y + py),
    )
}

/// The workspace's raster at [`GRID`] x [`GRID`] cells over its [`frame`]:
/// the networks' view of the map.
pub fn raster(ws: &Workspace) -> Raster {
    let (min, max) = frame(ws);
    rasterize_in(ws, GRID, min, max)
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
    encode_map_from(problem, &raster(&problem.workspace), start)
}

/// [`encode_map`] from the workspace's [`raster`] (made once per problem:
/// every tree root of a run shares it).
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
    let raster = raster(&problem.workspace);
    let mut on = vec![false; GRID * GRID];
    let (min, max) = (raster.min, raster.max);
    let (w, h) = (max.x - min.x, max.y - min.y);
    // Continuous grid coordinates: u along columns, v along rows (down).
    let uv = |p: &Point| {
        (
            (p.x - min.x) / w * GRID as f64,
            (max.y - p.y) / h * GRID as f64,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{Scenario, problem_of};

    fn problem(bounds: [[f64; 2]; 2], start: [f64; 2]) -> Problem {
        let text = format!(
            "formula = \"<> l1\"\n[workspace]\nbounds = [[{}, {}], [{}, {}]]\nstart = [{}, {}]\n[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[1.0, 1.0], [1.5, 1.0], [1.5, 1.5], [1.0, 1.5]]\n",
            bounds[0][0], bounds[0][1], bounds[1][0], bounds[1][1], start[0], start[1]
        );
        let sc = Scenario::from_toml_str(&text, "t.toml").expect("scenario");
        problem_of(&sc, None).expect("problem")
    }

    #[test]
    fn a_square_workspace_is_its_own_frame_bit_for_bit() {
        let p = problem([[0.1, 0.3], [2.1, 2.3]], [0.5, 0.5]);
        let (min, max) = frame(&p.workspace);
        assert_eq!((min, max), (p.workspace.min, p.workspace.max));
        let r = raster(&p.workspace);
        assert_eq!(
            r,
            crate::workspace::raster::rasterize(&p.workspace, GRID),
            "the same raster as over the bounds"
        );
    }

    #[test]
    fn a_long_workspace_is_padded_not_stretched() {
        // 8 m x 2 m: the frame is 8 x 8, the bounds in its middle rows.
        let p = problem([[0.0, 0.0], [8.0, 2.0]], [0.25, 0.25]);
        let (min, max) = frame(&p.workspace);
        assert_eq!((min.x, max.x), (0.0, 8.0));
        assert_eq!((min.y, max.y), (-3.0, 5.0));
        let r = raster(&p.workspace);
        // Cells are square (0.04 m), and rows outside y in [0, 2] are
        // obstacle: rows 0..75 and 125..200.
        for row in 0..GRID {
            let blocked = (0..GRID).all(|c| r.cells[row * GRID + c] == Cell::Obstacle);
            assert_eq!(blocked, !(75..125).contains(&row), "row {row}");
        }
        // The region (0.5 m square at (1, 1)) covers 12.5 x 12.5 cells: square.
        let cells: Vec<(usize, usize)> = (0..GRID * GRID)
            .filter(|&k| r.cells[k] == Cell::Region(0))
            .map(|k| (k / GRID, k % GRID))
            .collect();
        let rows = cells
            .iter()
            .map(|c| c.0)
            .collect::<std::collections::BTreeSet<_>>();
        let cols = cells
            .iter()
            .map(|c| c.1)
            .collect::<std::collections::BTreeSet<_>>();
        // (Stretched, it would span 4 times as many rows as columns.)
        assert!(
            rows.len().abs_diff(cols.len()) <= 1,
            "{} rows, {} columns",
            rows.len(),
            cols.len()
        );
        let map = encode_map(&p, &p.workspace.start).expect("map");
        let (row, col) = r.cell_of(&p.workspace.start).expect("start cell");
        assert_eq!((row, col), (118, 6));
        assert_eq!(map[row * GRID + col], -1);
        // The path label follows the frame: a path along y = 0.25 marks row 118.
        let mask = path_mask(&p, &[Point::new(0.25, 0.25), Point::new(7.0, 0.25)]);
        assert_eq!(mask[118 * GRID + 100], 1);
        assert!((0..75).all(|row| (0..GRID).all(|c| mask[row * GRID + c] == 0)));
    }
}
