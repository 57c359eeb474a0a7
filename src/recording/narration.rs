//! The narration: every iteration's headline (one line of `<S>/log`) and
//! its step-by-step document (`<S>/why`, Markdown: the decision's steps,
//! Steer, Extend, goals), and the log's lines for the run's events (a tree
//! starts, finishes, finds a goal; the plan improves; the run ends).
//! Public so that a debugging session (`nngtl debug`'s `why`) says of an
//! iteration what the recording's "this iteration" panel says.

use std::fmt::Write as _;

use rerun::EntityPath;

use super::paths::phase_name;
use super::writer::Writer;
use crate::plan::Plan;
use crate::planner::observer::{Extension, GoalFound, Sampled, TreeFinished, TreeStarted};
use crate::sampling::Names;
use crate::util::Fixed;
use crate::workspace::SegmentFault;

/// The iteration's text, built as its events come (reused buffers).
#[derive(Debug, Default)]
pub struct Narration {
    /// The iteration's headline (one log line).
    pub text: String,
    /// The iteration's steps in Markdown.
    doc: String,
    /// The page logged to `<S>/why`: the headline above the steps.
    pub page: String,
    /// Goals found in this iteration: (node, cost).
    goals: Vec<(u32, f64)>,
    /// Nodes added in this iteration: (node, state).
    new_nodes: Vec<(u32, u32)>,
}

/// The name of automaton state `q` (`?` for a state the names lack).
fn state<'a>(names: &Names<'a>, q: usize) -> &'a str {
    names.states.get(q).map_or("?", String::as_str)
}

impl Narration {
    /// The iteration's steps so far, in Markdown (one bullet per step; the
    /// page is the headline above them).
    pub fn steps(&self) -> &str {
        &self.doc
    }

    /// Forgets the iteration's text.
    pub fn clear(&mut self) {
        self.text.clear();
        self.doc.clear();
        self.goals.clear();
        self.new_nodes.clear();
    }

    /// The sample: the headline's start (`[phase #k] ` and the decision's
    /// headline), the decision's steps, and what the steering made of it.
    pub fn sampled(&mut self, ev: &Sampled<'_>, names: &Names<'_>) {
        let same = ev
            .x_new
            .is_some_and(|x| super::scene::xy(&x) == super::scene::xy(&ev.x_rand));
        let _ = write!(
            self.text,
            "[{} #{}] {}",
            phase_name(ev.phase),
            ev.tree_iteration,
            ev.decision.headline(names)
        );
        ev.decision.details(names, &mut self.doc);
        let (x, y) = (Fixed(ev.x_rand.x, 3), Fixed(ev.x_rand.y, 3));
        let _ = match (&ev.x_new, same) {
            (Some(_), true) => writeln!(
                self.doc,
                "- **Steer.** `x_rand` ({x}, {y}) is within a step of the nearest node \
                 #{}: `x_new` = `x_rand`.",
                ev.nearest
            ),
            (Some(p), false) => writeln!(
                self.doc,
                "- **Steer.** `x_rand` ({x}, {y}) is over a step from the nearest node \
                 #{}: `x_new` ({}, {}), one step toward it.",
                ev.nearest,
                Fixed(p.x, 3),
                Fixed(p.y, 3)
            ),
            (None, _) => writeln!(
                self.doc,
                "- **Steer.** `x_rand` ({x}, {y}); a step from the nearest node #{} \
                 toward it is inside an obstacle.",
                ev.nearest
            ),
        };
    }

    /// A node joined the tree in this iteration, in automaton state `state`.
    pub fn node_added(&mut self, id: u32, state: u32) {
        self.new_nodes.push((id, state));
    }

    /// A goal was found in this iteration.
    pub fn goal(&mut self, node: u32, cost: f64) {
        self.goals.push((node, cost));
    }

    /// Ends the iteration's headline and steps with what the planner made of
    /// the sample (the nodes added, or which check kept it from adding any)
    /// and its goals, and builds the page. `suffix`: the tree is a suffix tree.
    pub fn explain_outcome(&mut self, outcome: &Extension, suffix: bool, names: &Names<'_>) {
        // Written straight into the headline and the steps (no string per
        // iteration).
        let (text, doc) = (&mut self.text, &mut self.doc);
        let plural = |n: usize| if n == 1 { "" } else { "s" };
        text.push_str("; ");
        match *outcome {
            Extension::Added { nodes, rewired } => {
                // One node per automaton state reachable from a near node
                // with a valid segment, each from its cheapest parent.
                let _ = write!(text, "added {nodes} node{}", plural(nodes));
                doc.push_str("- **Extend.** Added");
                for &(id, q) in &self.new_nodes {
                    let _ = write!(doc, " #{id} (`{}`)", state(names, q as usize));
                }
                if rewired > 0 {
                    let _ = write!(text, ", rewired {rewired}");
                    let _ = write!(doc, "; rewired {rewired} (a cheaper path through them)");
                }
                doc.push('.');
            }
            Extension::NotFree => {
                text.push_str("nothing added: x_new is inside an obstacle");
                doc.push_str("- **Extend.** Nothing added: `x_new` is inside an obstacle.");
            }
            Extension::Duplicate => {
                text.push_str("nothing added: x_new is already a tree node");
                doc.push_str(
                    "- **Extend.** Nothing added: `x_new` is the nearest node's own point.",
                );
            }
            Extension::NoValidSegment { near, nearest } => {
                let region = |r: usize| names.regions.get(r).map_or("?", String::as_str);
                text.push_str("nothing added: ");
                let _ = write!(
                    doc,
                    "- **Extend.** Nothing added: no valid segment (no obstacle, one label \
                     change at most) from the {near} near node{}; ",
                    plural(near)
                );
                match nearest {
                    Some(SegmentFault::Obstacle(_)) => {
                        text.push_str("the step crosses an obstacle");
                        doc.push_str("the segment from the nearest node crosses an obstacle");
                    }
                    Some(SegmentFault::Label(r)) => {
                        let _ = write!(text, "the step would cross {} on the way", region(r));
                        let _ = write!(
                            doc,
                            "the segment from the nearest node would change the label twice \
                             (through or around {}), and the label may change at most once \
                             per step (the paper's transition rule)",
                            region(r)
                        );
                    }
                    Some(SegmentFault::OutOfBounds) => {
                        text.push_str("the step leaves the workspace");
                        doc.push_str("the segment from the nearest node leaves the workspace");
                    }
                    None => {
                        text.push_str("no near node has a valid segment");
                        doc.push_str("the nearest node's own segment is valid but gives no state");
                    }
                }
                doc.push('.');
            }
            Extension::NoTransition { valid } => {
                text.push_str("nothing added: the automaton allows no move there");
                let _ = write!(
                    doc,
                    "- **Extend.** Nothing added: {valid} near node{} could move to `x_new`, \
                     but the automaton has no transition from their states on their labels.",
                    plural(valid)
                );
            }
        }
        doc.push('\n');
        for &(g, c) in &self.goals {
            let _ = write!(self.text, "; goal #{g}");
            let _ = writeln!(
                self.doc,
                "- **Goal.** Node #{g} {} (cost {}).",
                if suffix {
                    "closes the cycle back to the suffix root"
                } else {
                    "is in an accepting state and can close a cycle there"
                },
                Fixed(c, 4)
            );
        }
        // The page: the headline, then the steps.
        self.page.clear();
        let _ = write!(self.page, "**{}**\n\n{}", self.text, self.doc);
    }

    /// Logs the iteration: its headline to `log` (a debug line) and its
    /// page to `why`.
    pub(crate) fn log(&self, w: &Writer, log: &EntityPath, why: &EntityPath) {
        log_text(w, log, rerun::TextLogLevel::DEBUG, &self.text);
        // As `rerun::TextDocument::from_markdown` logs it, as columns.
        w.row(why, |r| {
            r.texts(
                &rerun::TextDocument::descriptor_text(),
                [self.page.as_str()],
            );
            r.texts(
                &rerun::TextDocument::descriptor_media_type(),
                [rerun::MediaType::MARKDOWN],
            );
        });
    }
}

/// Logs one line of text to `log` at `level` (as `rerun::TextLog` with a
/// level logs it, as columns).
pub(crate) fn log_text(w: &Writer, log: &EntityPath, level: &str, text: &str) {
    w.row(log, |r| {
        r.texts(&rerun::TextLog::descriptor_text(), [text]);
        r.texts(&rerun::TextLog::descriptor_level(), [level]);
    });
}

/// The log's line for a tree that starts (or resumes).
pub fn tree_started(ev: &TreeStarted<'_>, names: &Names<'_>) -> String {
    let root = ev.root;
    let mut line = format!(
        "{} tree {} at ({:.3}, {:.3}) in state {}",
        phase_name(ev.phase),
        if ev.resumed {
            "resumed (every suffix failed for the goals so far; it grows for another goal), rooted"
        } else {
            "started"
        },
        root.point.x,
        root.point.y,
        state(names, root.state)
    );
    if let Some(q) = ev.cycle_state {
        let _ = write!(line, "; the cycle must return to {}", state(names, q));
    }
    line
}

/// The log's line for a goal.
pub fn goal_found(ev: &GoalFound) -> String {
    format!(
        "{}goal in the {} tree: node #{} (cost {:.4})",
        if ev.first { "first " } else { "" },
        phase_name(ev.phase),
        ev.node,
        ev.cost
    )
}

/// The log's line for a tree that stops growing.
pub fn tree_finished(ev: &TreeFinished<'_>) -> String {
    format!(
        "{} tree finished: {} iterations, {} nodes, {} goal(s)",
        phase_name(ev.phase),
        ev.iterations,
        ev.nodes,
        ev.goals
    )
}

/// The log's line for a better plan.
pub fn plan_improved(plan: &Plan) -> String {
    format!(
        "plan improved: total cost {:.4} (prefix {:.4}, suffix {:.4}, lambda {})",
        plan.total, plan.prefix_cost, plan.suffix_cost, plan.lambda
    )
}

/// The log's line for the end of the run with a plan.
pub fn finished(plan: &Plan) -> String {
    format!("finished: plan of total cost {:.4}", plan.total)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names<'a>(states: &'a [String], regions: &'a [String]) -> Names<'a> {
        Names {
            states,
            props: regions,
            regions,
        }
    }

    #[test]
    fn an_iteration_that_adds_nothing_says_which_check_failed() {
        let (states, regions) = (vec!["q0".to_string()], vec!["l1".to_string()]);
        let mut n = Narration::default();
        n.text.push_str("[prefix #1] uniform sample");
        let outcome = Extension::NoValidSegment {
            near: 1,
            nearest: Some(SegmentFault::Label(0)),
        };
        n.explain_outcome(&outcome, false, &names(&states, &regions));
        assert_eq!(
            n.text,
            "[prefix #1] uniform sample; nothing added: the step would cross l1 on the way"
        );
        assert!(
            n.page
                .starts_with("**[prefix #1] uniform sample; nothing added")
        );
        assert!(n.page.contains("from the 1 near node;"), "{}", n.page);
    }

    #[test]
    fn added_nodes_and_goals_are_listed() {
        let (states, regions) = (vec!["q0".to_string(), "acc".to_string()], vec![]);
        let mut n = Narration::default();
        n.node_added(7, 1);
        n.goal(7, 1.25);
        let outcome = Extension::Added {
            nodes: 1,
            rewired: 2,
        };
        n.explain_outcome(&outcome, true, &names(&states, &regions));
        assert_eq!(n.text, "; added 1 node, rewired 2; goal #7");
        assert!(n.page.contains("- **Extend.** Added #7 (`acc`); rewired 2"));
        assert!(
            n.page
                .contains("closes the cycle back to the suffix root (cost 1.2500)")
        );
    }
}
