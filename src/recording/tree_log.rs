//! The tree log: how the growing tree is split into entities (buckets of
//! consecutive ids, the open bucket in sub-buckets), which of them an
//! iteration re-logs ([`slots_to_log`], a pure function of the changed ids),
//! the growing tree's goals, and the finished trees (one entity for all of
//! them, which a tree joins when it finishes and leaves when it resumes).

use rerun::EntityPath;

use super::columns::{Columns, MNode, Part};
use super::palette;
use super::paths::{Entities, phase_name};
use super::recorder::RecorderStats;
use super::scene::{Layer, lift};
use super::writer::Writer;
use crate::tree::{Phase, Tree};

/// How the tree is split into entities (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeLayout {
    /// Nodes per bucket entity (consecutive ids). `1` is one entity per node.
    pub bucket_size: usize,
    /// Nodes per sub-bucket of the open (newest) bucket; a divisor of
    /// `bucket_size`, which is rounded down to a multiple of it.
    pub tail_size: usize,
    /// Whether a rewiring re-logs the buckets of the whole subtree below the
    /// rewired node, so that every node's recorded cost is exact at every
    /// iteration: O(new + rewired + their subtrees) data per iteration, which
    /// grows with the tree (about 3x the bytes at 10k iterations).
    ///
    /// Without it (the default), an iteration logs O(new + rewired) data: a
    /// rewired node's descendants in buckets that did not change keep the cost
    /// they had when last logged (an upper bound of the true cost) until the end
    /// of their tree, when the finished trees' entity takes the tree with its
    /// exact costs. Ids, states, parents and edges are always exact.
    pub exact_costs: bool,
}

impl Default for TreeLayout {
    fn default() -> Self {
        TreeLayout {
            bucket_size: 64,
            tail_size: 32,
            exact_costs: false,
        }
    }
}

impl TreeLayout {
    /// The layout as used: a bucket of at least one node, at most 64
    /// sub-buckets, and the bucket a multiple of the sub-bucket.
    pub(crate) fn normalized(self) -> TreeLayout {
        let bucket = self.bucket_size.max(1);
        let tail = self.tail_size.clamp(1, bucket).max(bucket.div_ceil(64));
        let bucket = (bucket / tail).max(1) * tail;
        TreeLayout {
            bucket_size: bucket,
            tail_size: tail,
            exact_costs: self.exact_costs,
        }
    }

    /// Sub-buckets of the open bucket.
    pub(crate) fn tails(self) -> usize {
        self.bucket_size / self.tail_size
    }
}

/// An entity of the growing tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Slot {
    /// Closed bucket `b`: ids `b * bucket_size ..`, all of them.
    Bucket(usize),
    /// Sub-bucket `j` of the open bucket.
    Tail(usize),
}

/// Which entities of the growing tree to (re)log at the end of an
/// iteration, into `out` in order, and how many buckets are closed after
/// it (returned): every bucket that closed since the `closed` buckets logged
/// so far (its nodes leave the sub-buckets), the closed bucket of every
/// changed node, and the sub-bucket of every changed node of the open
/// bucket; each once. `n` is the tree's size, `changed` the ids added or
/// changed in the iteration (each below `n`; any order, repeats allowed).
/// A pure function of its arguments (`out` is a reused buffer).
pub(crate) fn slots_to_log(
    changed: &[u32],
    layout: TreeLayout,
    closed: usize,
    n: usize,
    out: &mut Vec<Slot>,
) -> usize {
    let k = layout.bucket_size.max(1);
    let tail = layout.tail_size.max(1);
    let closed_now = n / k;
    out.clear();
    out.extend((closed..closed_now).map(Slot::Bucket));
    out.extend(changed.iter().map(|&id| {
        let i = id as usize;
        let b = i / k;
        if b < closed_now {
            Slot::Bucket(b)
        } else {
            Slot::Tail((i % k) / tail)
        }
    }));
    out.sort_unstable();
    out.dedup();
    closed_now
}

/// Nodes per goal-marker entity of the growing tree.
const GOAL_BUCKET: usize = 64;

/// What the recorder keeps of the growing tree besides the tree itself
/// (which the planner lends with its events): which nodes changed during
/// the current iteration, which recorded costs lag, and where the nodes are
/// logged.
#[derive(Debug)]
pub(crate) struct TreeLog {
    /// Which tree.
    pub phase: Phase,
    /// Nodes the recorder knows of (ids `0..len`).
    pub len: usize,
    /// Nodes rewired in this iteration: their subtrees' costs dropped.
    rewired: Vec<u32>,
    /// Goals whose bucket is logged (later ones are logged with the tree, at
    /// the iteration's end).
    goals_logged: usize,
    /// Nodes changed in this iteration, each once (`dirty_flag`).
    dirty: Vec<u32>,
    dirty_flag: Vec<bool>,
    /// Buckets logged as closed so far.
    closed: usize,
    /// Whether the open bucket's sub-buckets hold data (need a clear when it closes).
    tails_live: bool,
    /// `<S>/world/tree`.
    pub base: EntityPath,
    bucket_paths: Vec<EntityPath>,
    tail_paths: Vec<EntityPath>,
    open_path: EntityPath,
    /// `<S>/world/goals`.
    pub goals_base: EntityPath,
    paths: Entities,
    /// The tree's goals so far: (node, cost).
    pub goals: Vec<(u32, f64)>,
    stack: Vec<u32>,
    slots: Vec<Slot>,
}

impl TreeLog {
    /// The log of tree `phase`, in the growing tree's entities of `paths`
    /// (the same for every tree of a run, so that a view's entities do not
    /// grow with the number of trees).
    pub fn new(paths: &Entities, phase: Phase, layout: TreeLayout) -> TreeLog {
        TreeLog {
            phase,
            len: 0,
            rewired: Vec::new(),
            goals_logged: 0,
            dirty: Vec::new(),
            dirty_flag: Vec::new(),
            closed: 0,
            tails_live: false,
            base: EntityPath::from(paths.tree.as_str()),
            bucket_paths: Vec::new(),
            tail_paths: (0..layout.tails())
                .map(|j| EntityPath::from(paths.tree_tail(j)))
                .collect(),
            open_path: EntityPath::from(paths.tree_open.as_str()),
            goals_base: EntityPath::from(paths.goals.as_str()),
            paths: paths.clone(),
            goals: Vec::new(),
            stack: Vec::new(),
            slots: Vec::new(),
        }
    }

    /// Marks node `id` as changed in this iteration.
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

    /// Makes room for nodes `0..len`.
    pub fn grow(&mut self, len: usize) {
        if len > self.len {
            self.len = len;
            self.dirty_flag.resize(len, false);
        }
    }

    /// After the iteration's rewires: every node below a rewired one has a
    /// lower cost now. With exact costs they are all marked now; else each
    /// keeps its recorded cost until its bucket is logged again (the rewired
    /// node itself is marked either way).
    pub fn mark_rewired_subtrees(&mut self, tree: &Tree, exact: bool) {
        if !exact {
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

    /// Logs the changed part of the tree ([`slots_to_log`]): every bucket
    /// holding a changed node, the buckets that just closed, the clear of the
    /// open sub-buckets when their bucket closed; and the goal buckets that
    /// got a goal. Forgets the changes.
    pub fn flush(
        &mut self,
        w: &Writer,
        cols: Option<&Columns>,
        props: &[String],
        layout: TreeLayout,
        tree: &Tree,
        stats: &mut RecorderStats,
    ) {
        let k = layout.bucket_size;
        let tail = layout.tail_size;
        let n = self.len.min(tree.len());
        let get = |i: usize| tree.nodes().get(i).map(MNode::of);
        let mut slots = std::mem::take(&mut self.slots);
        let closed_now = slots_to_log(&self.dirty, layout, self.closed, n, &mut slots);
        for &id in &self.dirty {
            self.dirty_flag[id as usize] = false;
        }
        self.dirty.clear();
        while self.bucket_paths.len() < closed_now {
            let b = self.bucket_paths.len();
            self.bucket_paths
                .push(EntityPath::from(self.paths.tree_bucket(b)));
        }
        for &slot in &slots {
            let Slot::Bucket(b) = slot else { continue };
            let (lo, hi) = (b * k, ((b + 1) * k).min(n));
            let parts: [Part<'_>; 1] = [(&get, lo, hi, None)];
            log_nodes(
                w,
                cols,
                &self.bucket_paths[b],
                Layer::Tree.z(),
                &parts,
                props,
                stats,
            );
        }
        if closed_now > self.closed {
            self.closed = closed_now;
            if self.tails_live && k > 1 {
                w.log(&self.open_path, &rerun::Clear::recursive());
                self.tails_live = false;
            }
        }
        for &slot in &slots {
            let Slot::Tail(j) = slot else { continue };
            let lo = closed_now * k + j * tail;
            let hi = (lo + tail).min(n);
            if lo >= hi {
                continue;
            }
            let parts: [Part<'_>; 1] = [(&get, lo, hi, None)];
            log_nodes(
                w,
                cols,
                &self.tail_paths[j],
                Layer::Tree.z(),
                &parts,
                props,
                stats,
            );
            self.tails_live = true;
        }
        self.slots = slots;
        // Goals in buckets too: a goal re-logs its bucket, not every goal so far.
        if self.goals_logged < self.goals.len() {
            let point = |i: usize| tree.nodes().get(i).map(|n| [n.point.x, n.point.y]);
            for b in self.goals_logged / GOAL_BUCKET..self.goals.len().div_ceil(GOAL_BUCKET) {
                let goals =
                    &self.goals[b * GOAL_BUCKET..((b + 1) * GOAL_BUCKET).min(self.goals.len())];
                let (mut pts, mut labels) = (Vec::new(), Vec::new());
                push_goals(&point, goals, None, &mut pts, &mut labels);
                let path = EntityPath::from(self.paths.goal_bucket(b));
                w.log(&path, &goal_points(pts, labels, Layer::Goals));
            }
            self.goals_logged = self.goals.len();
        }
    }
}

/// A finished tree as the recorder keeps it (for the finished-trees entity).
#[derive(Debug)]
struct FinishedTree {
    phase: Phase,
    nodes: Vec<MNode>,
    goals: Vec<(u32, f64)>,
}

/// The run's finished trees, drawn together in one entity
/// (`<S>/world/finished/tree`, their goals `.../finished/goals`), faded and
/// below the growing tree: a view holds few entities whatever the number of
/// trees.
#[derive(Debug)]
pub(crate) struct FinishedTrees {
    trees: Vec<FinishedTree>,
    /// Whether `trees` changed since it was last logged (it is logged once
    /// per iteration, when the time moves on or the run ends).
    pub pending: bool,
    /// Whether the finished trees' colour is logged.
    styled: bool,
    finished: EntityPath,
    tree: EntityPath,
    goals: EntityPath,
}

impl FinishedTrees {
    /// No finished tree yet, in the entities of `paths`.
    pub fn new(paths: &Entities) -> FinishedTrees {
        FinishedTrees {
            trees: Vec::new(),
            pending: false,
            styled: false,
            finished: EntityPath::from(paths.finished.as_str()),
            tree: EntityPath::from(paths.finished_tree.as_str()),
            goals: EntityPath::from(paths.finished_goals.as_str()),
        }
    }

    /// A finished tree leaves the growing tree's entities and joins the
    /// finished trees: clears the growing tree's entities (for the next
    /// tree) now, and queues the tree (a copy of `tree`, with exact costs);
    /// the finished trees' entity is logged by [`FinishedTrees::log`] once,
    /// when the time moves on.
    pub fn collapse(&mut self, w: &Writer, t: &TreeLog, tree: &Tree) {
        for base in [&t.base, &t.goals_base] {
            w.log(base, &rerun::Clear::recursive());
        }
        self.trees.push(FinishedTree {
            phase: t.phase,
            nodes: tree.nodes().iter().map(MNode::of).collect(),
            goals: t.goals.clone(),
        });
        self.pending = true;
    }

    /// A resumed tree grows again: it leaves the finished trees (logged when
    /// the time moves on), and its nodes go back to the growing tree's entities.
    pub fn uncollapse(&mut self, phase: Phase) {
        self.trees.retain(|f| f.phase != phase);
        self.pending = true;
    }

    /// Logs every finished tree into the finished entities (or clears them),
    /// at the current time.
    pub fn log(
        &mut self,
        w: &Writer,
        cols: Option<&Columns>,
        props: &[String],
        stats: &mut RecorderStats,
    ) {
        self.pending = false;
        if self.trees.is_empty() {
            w.log(&self.finished, &rerun::Clear::recursive());
            return;
        }
        let names: Vec<String> = self.trees.iter().map(|f| phase_name(f.phase)).collect();
        let getters: Vec<_> = self
            .trees
            .iter()
            .map(|f| move |i: usize| f.nodes.get(i).copied())
            .collect();
        let parts: Vec<Part<'_>> = self
            .trees
            .iter()
            .zip(&getters)
            .zip(&names)
            .map(|((f, get), name)| {
                let get: &dyn Fn(usize) -> Option<MNode> = get;
                (get, 0, f.nodes.len(), Some(name.as_str()))
            })
            .collect();
        if !self.styled {
            // Static: the rows of the finished trees hold their data only.
            self.styled = true;
            w.log_static(
                &self.tree,
                &rerun::LineStrips3D::update_fields().with_colors([palette::FINISHED_TREE]),
            );
        }
        log_nodes(
            w,
            cols,
            &self.tree,
            Layer::Finished.z(),
            &parts,
            props,
            stats,
        );
        let (mut pts, mut labels) = (Vec::new(), Vec::new());
        for (f, name) in self.trees.iter().zip(&names) {
            let point = |i: usize| f.nodes.get(i).map(|n| n.point);
            push_goals(&point, &f.goals, Some(name), &mut pts, &mut labels);
        }
        w.log(&self.goals, &goal_points(pts, labels, Layer::Finished));
    }
}

/// Logs the nodes of `parts` to `path` in one row (see [`Columns::nodes`]).
fn log_nodes(
    w: &Writer,
    cols: Option<&Columns>,
    path: &EntityPath,
    z: f32,
    parts: &[Part<'_>],
    props: &[String],
    stats: &mut RecorderStats,
) {
    let Some(c) = cols else { return };
    match c.nodes(z, parts, props) {
        Ok(batches) => {
            w.log_batches(path, batches);
            stats.node_records += parts.iter().map(|p| (p.2 - p.1) as u64).sum::<u64>();
            stats.tree_rows += 1;
        }
        Err(e) => w.report(format!("{path}: {e}")),
    }
}

/// Goal markers: gold points labelled with their node and cost (shown on hover).
fn goal_points(pts: Vec<[f32; 2]>, labels: Vec<String>, layer: Layer) -> rerun::Points3D {
    let z = layer.z();
    rerun::Points3D::new(pts.into_iter().map(|p| lift(p, z)))
        .with_colors([palette::GOAL])
        .with_radii([rerun::Radius::new_ui_points(4.0)])
        .with_labels(labels)
        .with_show_labels(false)
}

/// Appends the markers of `goals` (node, cost) of a tree whose node points
/// `point` gives: their points, and labels naming the node, its cost and,
/// among the finished trees, the tree's `phase`.
fn push_goals(
    point: &dyn Fn(usize) -> Option<[f64; 2]>,
    goals: &[(u32, f64)],
    phase: Option<&str>,
    pts: &mut Vec<[f32; 2]>,
    labels: &mut Vec<String>,
) {
    for &(g, c) in goals {
        let Some(p) = point(g as usize) else {
            continue;
        };
        pts.push([p[0] as f32, p[1] as f32]);
        labels.push(match phase {
            Some(p) => format!("{p} goal #{g} (cost {c:.4})"),
            None => format!("goal #{g} (cost {c:.4})"),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`slots_to_log`] into a new vector.
    fn slots(changed: &[u32], layout: TreeLayout, closed: usize, n: usize) -> (Vec<Slot>, usize) {
        let mut out = vec![Slot::Tail(99)];
        let closed = slots_to_log(changed, layout, closed, n, &mut out);
        (out, closed)
    }

    fn layout(bucket_size: usize, tail_size: usize) -> TreeLayout {
        TreeLayout {
            bucket_size,
            tail_size,
            exact_costs: false,
        }
        .normalized()
    }

    #[test]
    fn layout_is_normalized() {
        let l = TreeLayout {
            bucket_size: 100,
            tail_size: 8,
            exact_costs: true,
        }
        .normalized();
        assert_eq!(l.bucket_size % l.tail_size, 0);
        assert_eq!(l.bucket_size, 96);
        let one = layout(1, 8);
        assert_eq!((one.bucket_size, one.tail_size), (1, 1));
        let big = layout(4096, 1);
        assert!(big.bucket_size / big.tail_size <= 64);
    }

    #[test]
    fn a_new_node_logs_its_sub_bucket_only() {
        let l = layout(8, 2);
        // Nodes 0..11: bucket 0 closed and logged; #10 is in the open
        // bucket's second sub-bucket (ids 10, 11).
        assert_eq!(slots(&[10], l, 1, 11), (vec![Slot::Tail(1)], 1));
        assert_eq!(slots(&[8], l, 1, 9), (vec![Slot::Tail(0)], 1));
    }

    #[test]
    fn a_closing_bucket_is_logged_whole_once() {
        let l = layout(8, 2);
        // #15 completes bucket 1: logged as a bucket, no sub-bucket.
        assert_eq!(slots(&[15], l, 1, 16), (vec![Slot::Bucket(1)], 2));
        // Several buckets closing at once (a resumed tree) are all logged.
        let (got, closed) = slots(&[], l, 0, 20);
        assert_eq!(got, vec![Slot::Bucket(0), Slot::Bucket(1)]);
        assert_eq!(closed, 2);
    }

    #[test]
    fn rewired_nodes_log_their_buckets_each_once() {
        let l = layout(8, 2);
        // A new node #20 and rewires of #3, #5 (bucket 0), #9 (bucket 1)
        // and #17 (open bucket, sub-bucket 0), repeats and any order.
        let (got, closed) = slots(&[20, 5, 3, 9, 17, 5, 20], l, 2, 21);
        assert_eq!(
            got,
            vec![
                Slot::Bucket(0),
                Slot::Bucket(1),
                Slot::Tail(0),
                Slot::Tail(2)
            ]
        );
        assert_eq!(closed, 2);
        // Nothing changed, nothing closed: nothing to log.
        assert_eq!(slots(&[], l, 2, 21), (vec![], 2));
    }

    #[test]
    fn one_entity_per_node() {
        let l = layout(1, 1);
        // Every node is a closed bucket of its own as soon as it exists.
        let (got, closed) = slots(&[4, 2], l, 5, 5);
        assert_eq!(got, vec![Slot::Bucket(2), Slot::Bucket(4)]);
        assert_eq!(closed, 5);
        assert_eq!(slots(&[5], l, 5, 6), (vec![Slot::Bucket(5)], 6));
    }
}
