//! A TL-RRT* tree over the product of the workspace and the automaton: its
//! nodes, which tree it is ([`Phase`]) and the spatial index of its points.
//!
//! May import: `buchi` (state and letter types) and `workspace` (points);
//! the planner grows trees, samplers and observers read them.

mod index;

pub use index::GridIndex;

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

/// A tree: nodes, children lists and a spatial index.
#[derive(Clone, Debug)]
pub struct Tree {
    nodes: Vec<Node>,
    children: Vec<Vec<NodeId>>,
    index: GridIndex,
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
        self.index.insert(node.point);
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

    /// Nodes within `radius` of `p`, with their distances, in the spatial
    /// index's order (not by id; see [`GridIndex::within`]).
    pub fn near(&self, p: &Point, radius: f64, out: &mut Vec<(NodeId, f64)>) {
        self.index.within(p, radius, out)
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
        visit(id, new_cost);
        let mut stack: Vec<NodeId> = self.children[id].clone();
        while let Some(c) = stack.pop() {
            self.nodes[c].cost -= delta;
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
