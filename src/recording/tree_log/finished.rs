//! The run's finished trees, and the goal markers of every tree.

use rerun::EntityPath;

use super::{Out, TreeLog};
use crate::recording::columns::{MNode, NodeRow};
use crate::recording::palette;
use crate::recording::paths::{Entities, phase_name};
use crate::recording::scene::{Layer, lift};
use crate::recording::writer::Writer;
use crate::tree::{Phase, Tree};

/// The run's finished trees, each in an entity of its own
/// (`<S>/world/finished/tree/<k>`, logged once, when the tree finishes), and
/// their goals together (`<S>/world/finished/goals`), faded and below the
/// growing tree. A view holds one entity per tree the run finished (at most
/// `max_suffix_trees + 1`), whatever its length.
#[derive(Debug)]
pub(crate) struct FinishedTrees {
    /// The tree of each entity `k`.
    trees: Vec<Phase>,
    /// Each finished tree's goal markers: (tree, point, label).
    goals: Vec<(Phase, [f32; 2], String)>,
    /// Whether the goals changed since they were last logged (they are
    /// logged once per iteration, when the time moves on or the run ends).
    pub pending: bool,
    paths: Entities,
    goals_path: EntityPath,
}

impl FinishedTrees {
    /// No finished tree yet, in the entities of `paths`.
    pub fn new(paths: &Entities) -> FinishedTrees {
        FinishedTrees {
            trees: Vec::new(),
            goals: Vec::new(),
            pending: false,
            paths: paths.clone(),
            goals_path: EntityPath::from(paths.finished_goals.as_str()),
        }
    }

    /// A finished tree leaves the growing tree's entities and joins the
    /// finished trees: clears the growing tree's entities (for the next
    /// tree) and logs the tree (`tree` as the planner lends it: exact
    /// costs) into its own entity, now; its goals join the finished goals,
    /// logged by [`FinishedTrees::log_goals`] when the time moves on. Send
    /// the tree log's rows first.
    pub fn collapse(&mut self, out: &mut Out<'_>, t: &TreeLog, tree: &Tree) {
        let w = out.w;
        for base in [&t.base, &t.goals_base] {
            w.log(base, &rerun::Clear::recursive());
        }
        let k = match self.trees.iter().position(|&p| p == t.phase) {
            Some(k) => k,
            None => {
                self.trees.push(t.phase);
                self.trees.len() - 1
            }
        };
        let path = EntityPath::from(self.paths.finished_tree_of(k));
        let name = phase_name(t.phase);
        let rows: Vec<NodeRow> = tree
            .nodes()
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let node = MNode::of(n);
                NodeRow {
                    id: i as u32,
                    from: tree
                        .nodes()
                        .get(node.parent as usize)
                        .map_or(node.point, |p| [p.point.x, p.point.y]),
                    node,
                    part: 0,
                }
            })
            .collect();
        // Static: the rows of the finished trees hold their data only.
        w.log_static(
            &path,
            &rerun::LineStrips3D::update_fields().with_colors([palette::FINISHED_TREE]),
        );
        if let Some(c) = out.cols {
            match c.nodes(
                Layer::Finished.z(),
                &rows,
                Some(&[name.as_str()]),
                out.props,
            ) {
                Ok(batches) => {
                    w.log_batches(&path, batches);
                    out.stats.node_records += rows.len() as u64;
                    out.stats.tree_rows += 1;
                }
                Err(e) => w.report(format!("{path}: {e}")),
            }
        }
        let point = |i: usize| tree.nodes().get(i).map(|n| [n.point.x, n.point.y]);
        let (mut pts, mut labels) = (Vec::new(), Vec::new());
        push_goals(&point, &t.goals, Some(&name), &mut pts, &mut labels);
        self.goals.retain(|g| g.0 != t.phase);
        self.goals
            .extend(pts.into_iter().zip(labels).map(|(p, l)| (t.phase, p, l)));
        self.pending = true;
    }

    /// A resumed tree grows again: it leaves the finished trees (its entity
    /// is cleared now, its goals leave when the time moves on), and its
    /// nodes go back to the growing tree's entities.
    pub fn uncollapse(&mut self, w: &Writer, phase: Phase) {
        if let Some(k) = self.trees.iter().position(|&p| p == phase) {
            let path = EntityPath::from(self.paths.finished_tree_of(k));
            w.log(&path, &rerun::Clear::flat());
        }
        self.goals.retain(|g| g.0 != phase);
        self.pending = true;
    }

    /// Logs the finished trees' goals (or clears them), at the current time.
    pub fn log_goals(&mut self, w: &Writer) {
        self.pending = false;
        if self.goals.is_empty() {
            w.log(&self.goals_path, &rerun::Clear::flat());
            return;
        }
        let pts: Vec<[f32; 2]> = self.goals.iter().map(|g| g.1).collect();
        let labels: Vec<String> = self.goals.iter().map(|g| g.2.clone()).collect();
        log_goal_points(w, &self.goals_path, &pts, &labels, Layer::Finished);
    }
}

/// Logs goal markers to `path`: gold points on `layer` labelled with their
/// node and cost (shown on hover), as `rerun::Points3D` would log them.
pub(super) fn log_goal_points(
    w: &Writer,
    path: &EntityPath,
    pts: &[[f32; 2]],
    labels: &[String],
    layer: Layer,
) {
    let z = layer.z();
    w.row(path, |r| {
        r.vec3s(
            &rerun::Points3D::descriptor_positions(),
            pts.iter().map(|&p| lift(p, z)),
        );
        r.colors(&rerun::Points3D::descriptor_colors(), [palette::GOAL]);
        r.f32s(
            &rerun::Points3D::descriptor_radii(),
            [rerun::Radius::new_ui_points(4.0).0.0],
        );
        r.texts(
            &rerun::Points3D::descriptor_labels(),
            labels.iter().map(String::as_str),
        );
        r.bool(&rerun::Points3D::descriptor_show_labels(), false);
    });
}

/// Appends the markers of `goals` (node, cost) of a tree whose node points
/// `point` gives: their points, and labels naming the node, its cost and,
/// among the finished trees, the tree's `phase`.
pub(super) fn push_goals(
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
            Some(p) => format!("{p} goal #{g} (cost {})", crate::util::Fixed(c, 4)),
            None => format!("goal #{g} (cost {})", crate::util::Fixed(c, 4)),
        });
    }
}
