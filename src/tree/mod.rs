//! A TL-RRT* tree over the product of the workspace and the automaton: its
//! nodes, which tree it is ([`Phase`]) and the spatial index of its points.
//!
//! May import: `buchi` (state and letter types) and `workspace` (points);
//! the planner grows trees, samplers and observers read them.

mod index;

pub use index::{Entry, GridIndex};

use crate::buchi::{Letter, StateId};
use crate::workspace::Point;

/// Which tree is growing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Phase {
    /// The prefix tree, rooted at the start.
    Prefix,
    /// The suffix tree of the `k`-th prefix goal tried (from 0).
    Suffix(usize),
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Phase::Prefix => write!(f, "prefix"),
            Phase::Suffix(k) => write!(f, "suffix_{k}"),
        }
    }
}

/// Index of a node in its tree; the root is 0.
pub type NodeId = usize;

/// A product state `(x, q)` in the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The robot's position.
    pub point: Point,
    /// The automaton state.
    pub state: StateId,
    /// The formula-relevant label of `point`, as an exclusive letter.
    pub letter: Letter,
    /// The parent, `None` for the root.
    pub parent: Option<NodeId>,
    /// Length of the tree path from the root.
    pub cost: f64,
}

/// What the spatial index keeps of a node beside its point, for near
/// queries: its cost (kept equal to the node's through rewiring), state,
/// letter and whether it has a parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearInfo {
    /// The node's cost.
    pub cost: f64,
    /// The node's automaton state.
    pub state: u32,
    /// The node's letter.
    pub letter: u32,
    /// Whether the node has a parent (every node but the root).
    pub has_parent: bool,
}

/// A near node: its id, its distance to the query point and [`NearInfo`].
pub type Near = (NodeId, f64, NearInfo);

/// A tree: nodes, children lists and a spatial index.
#[derive(Clone, Debug)]
pub struct Tree {
    nodes: Vec<Node>,
    children: Vec<Vec<NodeId>>,
    index: GridIndex<NearInfo>,
}

impl Tree {
    /// A tree holding only its root, over the workspace box `[min, max]`.
    pub fn new(root: Node, min: Point, max: Point) -> Tree {
        let mut t = Tree {
            nodes: Vec::new(),
            children: Vec::new(),
            index: GridIndex::new(min, max),
        };
        t.push(root);
        t
    }

    fn push(&mut self, node: Node) -> NodeId {
        let id = self.nodes.len();
        debug_assert!(node.state <= u32::MAX as usize && node.letter <= u32::MAX as usize);
        self.index.insert_with(
            node.point,
            NearInfo {
                cost: node.cost,
                state: node.state as u32,
                letter: node.letter as u32,
                has_parent: node.parent.is_some(),
            },
        );
        if let Some(p) = node.parent {
            self.children[p].push(id);
        }
        self.nodes.push(node);
        self.children.push(Vec::new());
        id
    }

    /// Adds a node under its parent (which must exist).
    pub fn add(&mut self, node: Node) -> NodeId {
        debug_assert!(node.parent.is_some_and(|p| p < self.nodes.len()));
        self.push(node)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the tree is empty (never: it has a root).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// A node.
    #[inline]
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id]
    }

    /// All nodes, by id.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The node nearest to `p` in the workspace (any automaton state).
    pub fn nearest(&self, p: &Point) -> NodeId {
        self.index.nearest(p).unwrap_or(0)
    }

    /// The squared distance from `p` to its `k`-th nearest node
    /// ([`GridIndex::kth_distance_sq`]; `scratch` is working space).
    pub fn kth_distance_sq(&self, p: &Point, k: usize, scratch: &mut Vec<f64>) -> f64 {
        self.index.kth_distance_sq(p, k, scratch).unwrap_or(0.0)
    }

    /// Nodes within `radius` of `p`, with their distances and what the
    /// index keeps of them, in the spatial index's order (not by id; see
    /// [`GridIndex::within_with`]).
    pub fn near(&self, p: &Point, radius: f64, out: &mut Vec<Near>) {
        self.index.within_with(p, radius, out)
    }

    /// [`Tree::near`] for the squared radius `r2`.
    pub fn near_sq(&self, p: &Point, r2: f64, out: &mut Vec<Near>) {
        self.index.within_sq_with(p, r2, out)
    }

    /// The cells of the spatial index that may hold nodes within `radius`
    /// of `p` ([`GridIndex::cell_range`]), to read with [`Tree::bucket`]:
    /// the near query without a copy, for a caller's own loop.
    #[inline]
    pub fn near_range(&self, p: &Point, radius: f64) -> ([usize; 4], usize) {
        self.index.cell_range(p, radius)
    }

    /// The nodes of one cell of the spatial index, by id, with what the
    /// index keeps of them.
    #[inline]
    pub fn bucket(&self, cell: usize) -> &[Entry<NearInfo>] {
        self.index.bucket(cell)
    }

    /// What a near query returns of node `id`.
    pub fn near_info(&self, id: NodeId) -> NearInfo {
        let n = &self.nodes[id];
        NearInfo {
            cost: n.cost,
            state: n.state as u32,
            letter: n.letter as u32,
            has_parent: n.parent.is_some(),
        }
    }

    /// Moves `id` under `new_parent` with cost `new_cost`, lowering the cost of its
    /// whole subtree by the same amount.
    pub fn rewire(&mut self, id: NodeId, new_parent: NodeId, new_cost: f64) {
        self.rewire_visit(id, new_parent, new_cost, |_, _| {});
    }

    /// [`Tree::rewire`], calling `visit(node, new cost)` for `id` and every
    /// node of its subtree (whose costs all drop).
    pub fn rewire_visit(
        &mut self,
        id: NodeId,
        new_parent: NodeId,
        new_cost: f64,
        mut visit: impl FnMut(NodeId, f64),
    ) {
        if let Some(old) = self.nodes[id].parent {
            let siblings = &mut self.children[old];
            if let Some(pos) = siblings.iter().position(|&c| c == id) {
                siblings.swap_remove(pos);
            }
        }
        self.children[new_parent].push(id);
        self.nodes[id].parent = Some(new_parent);
        let delta = self.nodes[id].cost - new_cost;
        self.nodes[id].cost = new_cost;
        let info = self.index.value_mut(id);
        info.cost = new_cost;
        info.has_parent = true;
        visit(id, new_cost);
        let mut stack: Vec<NodeId> = self.children[id].clone();
        while let Some(c) = stack.pop() {
            self.nodes[c].cost -= delta;
            self.index.value_mut(c).cost = self.nodes[c].cost;
            visit(c, self.nodes[c].cost);
            stack.extend_from_slice(&self.children[c]);
        }
    }

    /// The children of `id`.
    pub fn children(&self, id: NodeId) -> &[NodeId] {
        &self.children[id]
    }

    /// The path from the root to `id`, root first.
    pub fn path_to(&self, id: NodeId) -> Vec<NodeId> {
        let mut path = vec![id];
        let mut cur = id;
        while let Some(p) = self.nodes[cur].parent {
            path.push(p);
            cur = p;
        }
        path.reverse();
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The index's copy of each node (cost, state, letter, parent flag)
    /// stays equal to the node through insertions (and the grid's rebuilds)
    /// and rewirings of whole subtrees, and a near query finds exactly the
    /// nodes within the radius.
    #[test]
    fn near_info_follows_the_nodes_through_rewiring() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let root = Node {
            point: Point::new(0.5, 0.5),
            state: 0,
            letter: 0,
            parent: None,
            cost: 0.0,
        };
        let mut tree = Tree::new(root, Point::new(0.0, 0.0), Point::new(1.0, 1.0));
        let mut out = Vec::new();
        for i in 0..3000 {
            let parent = rng.random_range(0..tree.len());
            let point = Point::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let cost = tree.node(parent).cost + (point - tree.node(parent).point).norm();
            tree.add(Node {
                point,
                state: i % 5,
                letter: i % 3,
                parent: Some(parent),
                cost,
            });
            // Now and then move a node under a node that is not below it.
            if i % 7 == 0 {
                let id = rng.random_range(1..tree.len());
                let to = rng.random_range(0..tree.len());
                let below = |mut n: NodeId| loop {
                    if n == id {
                        break true;
                    }
                    match tree.node(n).parent {
                        Some(p) => n = p,
                        None => break false,
                    }
                };
                if !below(to) {
                    let c = tree.node(to).cost
                        + 0.5 * (tree.node(id).point - tree.node(to).point).norm();
                    if c < tree.node(id).cost {
                        tree.rewire(id, to, c);
                    }
                }
            }
        }
        let q = Point::new(0.4, 0.6);
        tree.near(&q, 0.2, &mut out);
        let mut found: Vec<NodeId> = out.iter().map(|n| n.0).collect();
        found.sort_unstable();
        let brute: Vec<NodeId> = (0..tree.len())
            .filter(|&i| (tree.node(i).point - q).norm() <= 0.2)
            .collect();
        assert_eq!(found, brute);
        for &(id, d, info) in &out {
            assert_eq!(info, tree.near_info(id), "node {id}");
            assert_eq!(d, (tree.node(id).point - q).norm_squared().sqrt());
        }
        // Every node, through queries around each.
        for id in (0..tree.len()).step_by(37) {
            let p = tree.node(id).point;
            tree.near(&p, 0.0, &mut out);
            let hit = out.iter().find(|n| n.0 == id).expect("the node itself");
            assert_eq!(hit.2, tree.near_info(id), "node {id}");
        }
    }
}
