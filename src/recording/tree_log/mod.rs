//! The tree log: how the growing tree is split into entities, which of them
//! an iteration re-logs, how their rows reach the file, the growing tree's
//! goals, and the finished trees (each logged once, when it finishes, in an
//! entity of its own, `<S>/world/finished/tree/<k>`, cleared if it
//! resumes).
//!
//! # Cells
//!
//! The growing tree's nodes are grouped by place: a quadtree over the
//! workspace ([`Cells`]) whose leaves hold at most
//! [`TreeLayout::cell_size`] nodes each; a leaf that outgrows it splits into
//! four. Each leaf that holds nodes is one entity (`<S>/world/tree/<level>_<x>_<y>`)
//! whose row holds all its nodes, as an edge to each node's parent plus the
//! node's data; a node belongs to the leaf of its own point. An iteration's
//! changes are all near its sample (the new nodes at `x_new`, the rewired
//! ones within the near radius), so an iteration re-logs one or two leaves
//! whatever the number of rewirings ([`cells_to_log`]); a split clears the
//! old leaf and logs its four quarters, in the same iteration. Rerun's
//! latest-at then shows, at any iteration, the tree as it was after it.
//!
//! # Windows
//!
//! A leaf's rows are not sent one by one: the recorder keeps, per leaf, the
//! nodes as last sent and the changes of each row since (a few records per
//! iteration, read from the tree at the iteration's end), and sends each
//! leaf's rows as one Rerun chunk at the end of a window ([`TreeLog::flush`]):
//! every [`window`] iterations (at least 1024, and 32 per live leaf, so that
//! a chunk's fixed cost, about 3 KB, is shared by many rows), at the end of
//! each tree, or on the wall clock for a live viewer. The rows of one leaf in
//! a chunk differ in a few nodes, which the file's compression finds, and the
//! number of chunks grows with the iterations, not with the tree: the bytes
//! per iteration stay flat as trees grow, and the recorder's memory is
//! O(tree) plus O(changes in the window).

use rerun::EntityPath;
use rerun::log::RowId;

use super::batch::{TreeRecord, label_names};
use super::columns::NONE;
use super::paths::Entities;
use super::scene::Layer;
use crate::tree::{Phase, Tree};

mod cells;
mod finished;
mod outbox;

pub(crate) use cells::{Cells, cells_to_log};
pub(crate) use finished::FinishedTrees;
use finished::{log_goal_points, push_goals};
pub(crate) use outbox::{Out, Outbox};

/// How the growing tree is split into entities (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeLayout {
    /// Most nodes in one cell entity before it splits into four (at least 1).
    pub cell_size: usize,
    /// Whether a rewiring re-logs the cells of the whole subtree below the
    /// rewired node, so that every node's recorded cost is exact at every
    /// iteration: O(new + rewired + their subtrees) data per iteration, which
    /// grows with the tree.
    ///
    /// Without it (the default), an iteration logs O(new + rewired) data: a
    /// rewired node's descendants in cells that did not change keep the cost
    /// they had when last logged (an upper bound of the true cost) until the end
    /// of their tree, when the finished trees' entity takes the tree with its
    /// exact costs. Ids, states, parents and edges are always exact.
    pub exact_costs: bool,
}

impl Default for TreeLayout {
    fn default() -> Self {
        TreeLayout {
            cell_size: 64,
            exact_costs: false,
        }
    }
}

impl TreeLayout {
    /// The layout as used: a cell of at least one node.
    pub(crate) fn normalized(self) -> TreeLayout {
        TreeLayout {
            cell_size: self.cell_size.max(1),
            exact_costs: self.exact_costs,
        }
    }
}

/// The most rows a cell entity's chunk holds: a busy cell's rows go out
/// when it has this many.
pub(crate) const MAX_ROWS: usize = 256;

/// The fewest iterations a cell entity's rows wait.
pub(crate) const MIN_WAIT: u64 = 1024;

/// Iterations a cell entity's rows wait per cell entity of the tree: a
/// chunk costs about 1 KB of file whatever its rows (and about 6 KB of
/// memory in Rerun's footer index until the file is finished), and the
/// quiet cells then send at most one chunk per 64 iterations between them.
pub(crate) const WAIT_PER_CELL: u64 = 64;

/// The iterations a cell entity's first pending row waits, at most, in a
/// tree of `cells` cell entities.
pub(crate) fn wait(cells: usize) -> u64 {
    MIN_WAIT.max(WAIT_PER_CELL * cells as u64)
}

/// What a cell entity's row records of a node that changes: (id, parent, cost).
type Rec = (u32, u32, f64);

/// A row of a cell entity waiting for its window: its row id (taken when
/// it was logged, so that it sorts as logged among the rows of the same
/// iteration), its iteration, and the records that changed since the row
/// before (`full`: all of the entity's records, replacing the ones before).
#[derive(Debug)]
struct PendingRow {
    row: RowId,
    time: i64,
    full: bool,
    changes: Vec<Rec>,
}

/// What the log keeps of a cell entity (`<S>/world/tree/<k>`).
#[derive(Debug)]
struct EntityLog {
    /// The entity's nodes as of its last sent row (by id).
    base: Vec<Rec>,
    /// Rows not sent yet.
    pending: Vec<PendingRow>,
    path: EntityPath,
}

/// A node's data that never changes: where it is, its state and letter.
#[derive(Clone, Copy, Debug)]
struct Fixed {
    point: [f64; 2],
    state: u32,
    letter: u32,
}

/// Nodes per goal-marker entity of the growing tree.
const GOAL_BUCKET: usize = 64;

/// What the recorder keeps of the growing tree besides the tree itself
/// (which the planner lends with its events): every node's fixed data and
/// cell, which nodes changed since the tree was last logged, which recorded
/// costs lag, and the rows of the current window.
#[derive(Debug)]
pub(crate) struct TreeLog {
    /// Which tree.
    pub phase: Phase,
    layout: TreeLayout,
    fixed: Vec<Fixed>,
    points: Vec<[f64; 2]>,
    cells: Cells,
    /// The entity of each cell (by cell), while it is a leaf with nodes.
    entity_of: Vec<Option<u32>>,
    /// Whether a cell's next row holds all its nodes (a new entity, or an
    /// entity that a split handed to it).
    fresh: Vec<bool>,
    /// The tree's cell entities, by their index `k`.
    entities: Vec<EntityLog>,
    /// Nodes rewired since the last log: their subtrees' costs dropped.
    rewired: Vec<u32>,
    /// Goals whose bucket is logged (later ones are logged with the tree).
    goals_logged: usize,
    /// The goals' marker points and labels (made once per goal).
    goal_points: Vec<[f32; 2]>,
    goal_labels: Vec<String>,
    /// Nodes changed since the last log, each once (`dirty_flag`).
    dirty: Vec<u32>,
    dirty_flag: Vec<bool>,
    /// Cells split by the node added last.
    split: Vec<u32>,
    /// Entities with pending rows, by the iteration of their first one
    /// (oldest first; an entry whose entity sent its rows since is stale).
    waiting: std::collections::VecDeque<(i64, u32)>,
    /// `<S>/world/tree`.
    pub base: EntityPath,
    /// `<S>/world/goals`.
    pub goals_base: EntityPath,
    paths: Entities,
    /// The tree's goals so far: (node, cost).
    pub goals: Vec<(u32, f64)>,
    stack: Vec<u32>,
    scratch: Vec<u32>,
    /// A row's nodes as [`TreeLog::send`] writes them (kept for its room).
    recs: Vec<TreeRecord>,
}

impl TreeLog {
    /// The log of tree `phase`, in the growing tree's entities of `paths`
    /// (the same for every tree of a run, so that a view's entities do not
    /// grow with the number of trees), over the workspace `bounds`
    /// (`[x0, y0, x1, y1]`).
    pub fn new(paths: &Entities, phase: Phase, layout: TreeLayout, bounds: [f64; 4]) -> TreeLog {
        TreeLog {
            phase,
            layout,
            fixed: Vec::new(),
            points: Vec::new(),
            cells: Cells::new(bounds, layout.cell_size),
            entity_of: Vec::new(),
            fresh: Vec::new(),
            entities: Vec::new(),
            rewired: Vec::new(),
            goals_logged: 0,
            goal_points: Vec::new(),
            goal_labels: Vec::new(),
            dirty: Vec::new(),
            dirty_flag: Vec::new(),
            split: Vec::new(),
            waiting: std::collections::VecDeque::new(),
            base: EntityPath::from(paths.tree.as_str()),
            goals_base: EntityPath::from(paths.goals.as_str()),
            paths: paths.clone(),
            goals: Vec::new(),
            stack: Vec::new(),
            scratch: Vec::new(),
            recs: Vec::new(),
        }
    }

    /// Nodes the log knows of (ids `0..len`).
    pub fn len(&self) -> usize {
        self.fixed.len()
    }

    /// The iteration of the oldest row not sent yet.
    pub fn oldest_pending(&mut self) -> Option<i64> {
        while let Some(&(t, k)) = self.waiting.front() {
            let live = self.entities[k as usize]
                .pending
                .first()
                .is_some_and(|p| p.time == t);
            if live {
                return Some(t);
            }
            self.waiting.pop_front();
        }
        None
    }

    /// Node `id` joined the tree (ids come in increasing order, from 0).
    pub fn add(&mut self, id: usize, node: &crate::tree::Node) {
        if id != self.fixed.len() {
            return;
        }
        let point = [node.point.x, node.point.y];
        self.fixed.push(Fixed {
            point,
            state: node.state as u32,
            letter: node.letter as u32,
        });
        self.points.push(point);
        self.dirty_flag.push(false);
        let mut split = std::mem::take(&mut self.split);
        split.clear();
        self.cells.insert(id as u32, &self.points, &mut split);
        self.mark(id as u32);
        // The nodes of a split cell move to its quarters: the fullest
        // quarter takes over the cell's entity, the others get entities of
        // their own as they are logged; each logs all its nodes.
        for &c in &split {
            let quarters = self.cells.children_of(c);
            self.grow_cells(quarters.end as usize);
            // By the nodes below each quarter: a quarter that split too
            // hands the entity on (splits come parent first).
            let heir = quarters
                .clone()
                .max_by_key(|&q| (self.cells.nodes_below(q), std::cmp::Reverse(q)));
            if let Some(heir) = heir {
                self.entity_of[heir as usize] = self.entity_of[c as usize].take();
            }
            for q in quarters {
                self.fresh[q as usize] = true;
                for i in 0..self.cells.members(q).len() {
                    let m = self.cells.members(q)[i];
                    self.mark(m);
                }
            }
        }
        self.split = split;
    }

    /// Marks node `id` as changed.
    pub fn mark(&mut self, id: u32) {
        let i = id as usize;
        if i < self.dirty_flag.len() && !self.dirty_flag[i] {
            self.dirty_flag[i] = true;
            self.dirty.push(id);
        }
    }

    /// Marks node `id` as rewired: it changed, and so did its subtree's costs.
    pub fn mark_rewired(&mut self, id: u32) {
        self.mark(id);
        self.rewired.push(id);
    }

    /// After the rewires: every node below a rewired one has a lower cost
    /// now. With exact costs they are all marked now; else each keeps its
    /// recorded cost until its cell is logged again (the rewired node itself
    /// is marked either way).
    fn mark_rewired_subtrees(&mut self, tree: &Tree) {
        if !self.layout.exact_costs {
            self.rewired.clear();
            return;
        }
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        for &id in &self.rewired {
            stack.extend(tree.children(id as usize).iter().map(|&c| c as u32));
        }
        self.rewired.clear();
        while let Some(c) = stack.pop() {
            self.mark(c);
            stack.extend(tree.children(c as usize).iter().map(|&d| d as u32));
        }
        self.stack = stack;
    }

    /// Makes room for cells `0..n` in the per-cell vectors.
    fn grow_cells(&mut self, n: usize) {
        if self.entity_of.len() < n {
            self.entity_of.resize(n, None);
            self.fresh.resize(n, true);
        }
    }

    /// Logs the changes since the last log at the current time, `iteration`:
    /// queues a row for every leaf holding a changed node (its records read
    /// from `tree`, as it is now; a new entity's row, or the row of a leaf
    /// that took over a split cell's entity, holds all its nodes), and logs
    /// the goal buckets that got a goal.
    pub fn log(&mut self, out: &mut Out<'_>, tree: &Tree, iteration: u64) {
        let w = out.w;
        self.mark_rewired_subtrees(tree);
        let mut cells = std::mem::take(&mut self.scratch);
        cells_to_log(&self.dirty, |id| self.cells.cell_of(id), &mut cells);
        let rec = |id: u32| -> Rec {
            let n = tree.nodes().get(id as usize);
            (
                id,
                n.and_then(|n| n.parent).map_or(NONE, |p| p as u32),
                n.map_or(0.0, |n| n.cost),
            )
        };
        for &c in &cells {
            if !self.cells.is_leaf(c) {
                continue;
            }
            self.grow_cells(c as usize + 1);
            let full = self.fresh[c as usize];
            self.fresh[c as usize] = false;
            let changes: Vec<Rec> = self
                .cells
                .members(c)
                .iter()
                .filter(|&&id| full || self.dirty_flag[id as usize])
                .map(|&id| rec(id))
                .collect();
            let k = match self.entity_of[c as usize] {
                Some(k) => k,
                None => {
                    let k = self.entities.len() as u32;
                    self.entities.push(EntityLog {
                        base: Vec::new(),
                        pending: Vec::new(),
                        path: EntityPath::from(self.paths.tree_cell(k as usize)),
                    });
                    self.entity_of[c as usize] = Some(k);
                    k
                }
            };
            let e = &mut self.entities[k as usize];
            if e.pending.is_empty() {
                self.waiting.push_back((iteration as i64, k));
            }
            e.pending.push(PendingRow {
                row: RowId::new(),
                time: iteration as i64,
                full,
                changes,
            });
            if e.pending.len() >= MAX_ROWS {
                self.send(out, k);
            }
        }
        // The rows that waited long enough.
        let wait = wait(self.entities.len()) as i64;
        while let Some(t) = self.oldest_pending() {
            if iteration as i64 - t < wait {
                break;
            }
            if let Some((_, k)) = self.waiting.pop_front() {
                self.send(out, k);
            }
        }
        self.scratch = cells;
        for &id in &self.dirty {
            self.dirty_flag[id as usize] = false;
        }
        self.dirty.clear();
        // Goals in buckets too: a goal re-logs its bucket, not every goal so far.
        if self.goals_logged < self.goals.len() {
            // Each goal's marker made once (its label formatted once).
            let point = |i: usize| self.fixed.get(i).map(|n| n.point);
            let new = &self.goals[self.goals_logged..];
            push_goals(
                &point,
                new,
                None,
                &mut self.goal_points,
                &mut self.goal_labels,
            );
            for b in self.goals_logged / GOAL_BUCKET..self.goals.len().div_ceil(GOAL_BUCKET) {
                // (a goal whose node is unknown has no marker: none here)
                let end = ((b + 1) * GOAL_BUCKET).min(self.goal_points.len());
                let range = (b * GOAL_BUCKET).min(end)..end;
                let path = EntityPath::from(self.paths.goal_bucket(b));
                log_goal_points(
                    w,
                    &path,
                    &self.goal_points[range.clone()],
                    &self.goal_labels[range],
                    Layer::Goals,
                );
            }
            self.goals_logged = self.goals.len();
        }
    }

    /// Sends every row not sent yet (the end of a tree, of a run, or a
    /// live viewer's tick).
    pub fn flush(&mut self, out: &mut Out<'_>) {
        while let Some((_, k)) = self.waiting.pop_front() {
            self.send(out, k);
        }
    }

    /// Sends entity `k`'s pending rows as one chunk (its nodes as of each
    /// row, rebuilt from the records).
    fn send(&mut self, out: &mut Out<'_>, k: u32) {
        let Some(e) = self.entities.get_mut(k as usize) else {
            return;
        };
        if e.pending.is_empty() {
            return;
        }
        let w = out.w;
        let path = e.path.clone();
        let pending = std::mem::take(&mut e.pending);
        let mut base = std::mem::take(&mut e.base);
        // The rows as columns, one pass over each row's nodes, into the
        // entity's batch in the outbox (which may hold an earlier tree's
        // rows of the same entity).
        let batch = out.outbox.batch(k as usize, &path);
        let names = label_names(out.props);
        let z = Layer::Tree.z();
        let mut recs = std::mem::take(&mut self.recs);
        for p in pending {
            if p.full {
                base.clear();
            }
            for rec in p.changes {
                match base.binary_search_by_key(&rec.0, |r| r.0) {
                    Ok(i) => base[i] = rec,
                    Err(i) => base.insert(i, rec),
                }
            }
            let Some(cols) = out.cols else { continue };
            // One plain loop over the row's nodes, then one per column.
            recs.clear();
            recs.reserve(base.len());
            for &(id, parent, cost) in &base {
                let f = self.fixed.get(id as usize);
                let point = f.map_or([0.0; 2], |f| f.point);
                let from = match self.fixed.get(parent as usize) {
                    Some(pf) if parent != NONE => pf.point,
                    _ => point,
                };
                recs.push(TreeRecord {
                    id,
                    parent,
                    cost,
                    from: [from[0] as f32, from[1] as f32],
                    to: [point[0] as f32, point[1] as f32],
                    state: f.map_or(0, |f| f.state.min(u16::MAX as u32) as u16),
                    letter: f.map_or(0, |f| f.letter.min(255) as u8),
                });
            }
            batch.row_with_id(p.row, p.time, |r| {
                r.tree_nodes(
                    [&cols.d_strips, &cols.d_strip_classes, &cols.d_node],
                    &names,
                    &recs,
                    z,
                );
            });
            out.stats.node_records += base.len() as u64;
            out.stats.tree_rows += 1;
        }
        self.recs = recs;
        self.entities[k as usize].base = base;
        out.outbox.sent(w, k as usize);
    }
}
