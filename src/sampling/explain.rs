//! Why a sample was drawn, in words, at two levels: a one-line headline in
//! plain language, and a Markdown breakdown of every step with its numbers and
//! what the step means in the paper's terms. The recorder writes both for
//! every iteration; it only adds what the planner did with the sample.

use std::fmt::Write as _;

use super::{BiasedDecision, Decision};
use crate::buchi::{Letter, StateId, UNREACHABLE};
use crate::problem::Problem;
use crate::util::Fixed;

/// The names an explanation uses: automaton states, the propositions that
/// letters stand for, and region labels.
#[derive(Clone, Copy, Debug)]
pub struct Names<'a> {
    /// Automaton state names, by state id.
    pub states: &'a [String],
    /// Proposition names: letter `l >= 1` reads proposition `l - 1`.
    pub props: &'a [String],
    /// Region labels, by region index in the workspace.
    pub regions: &'a [String],
}

impl<'a> Names<'a> {
    /// The names of a planning problem.
    pub fn of(problem: &'a Problem) -> Names<'a> {
        let b = problem.automaton.buchi();
        Names {
            states: &b.names,
            props: &b.props,
            regions: problem.region_labels(),
        }
    }

    /// A state's name (`?` when out of range).
    pub fn state(&self, q: StateId) -> &str {
        self.states.get(q).map_or("?", String::as_str)
    }

    /// A letter in words: the proposition it reads, or "no region".
    pub fn letter(&self, l: Letter) -> &str {
        match l {
            0 => "no region",
            l => self.props.get(l - 1).map_or("?", String::as_str),
        }
    }

    /// A region's label (`?` when out of range).
    pub fn region(&self, r: usize) -> &str {
        self.regions.get(r).map_or("?", String::as_str)
    }
}

fn steps(d: u32) -> String {
    match d {
        UNREACHABLE => "no path".to_string(),
        1 => "1 step".to_string(),
        d => format!("{d} steps"),
    }
}

impl Decision for BiasedDecision {
    fn headline(&self, names: &Names<'_>) -> String {
        let mut s = self.aim_headline(names);
        if let Some(why) = self.fallback {
            let _ = write!(s, "; uniform sample ({why})");
            return s;
        }
        if self.in_region {
            s.push_str("; sampled inside it (the p_region coin)");
            return s;
        }
        match (&self.target, self.toward_target) {
            (Some(t), true) if !t.path => s.push_str("; sampled straight toward it (no free path)"),
            (Some(t), true) if t.waypoint == t.point => {
                s.push_str("; sampled toward it (in line of sight)")
            }
            (Some(_), true) => s.push_str("; sampled toward a corner on the shortest way"),
            _ => s.push_str("; uniform sample (the y_rand coin)"),
        }
        s
    }

    fn details(&self, names: &Names<'_>, out: &mut String) {
        self.aim_details(names, out);
        self.draw_details(out);
    }

    fn sketch(&self, frame: &super::sketch::Frame<'_>, out: &mut dyn super::sketch::Sketch) {
        if let Some(xc) = self.sketch_aim(frame, out) {
            self.sketch_draw(xc, frame, out);
        }
    }
}

impl BiasedDecision {
    /// The headline's first part: what S-1 to S-4 aimed at.
    pub fn aim_headline(&self, names: &Names<'_>) -> String {
        let mut s = String::new();
        match self.target.as_ref() {
            Some(t) => match t.region {
                Some(r) => {
                    let label = names.region(r);
                    let _ = write!(
                        s,
                        "aim for {label}: the automaton needs {label} to progress"
                    );
                }
                None => s.push_str("head back to the suffix root to close the cycle"),
            },
            None => {
                let _ = write!(s, "aim at {}", names.state(self.accepting));
            }
        }
        s
    }

    /// The breakdown of S-1 to S-5.
    pub fn aim_details(&self, names: &Names<'_>, out: &mut String) {
        let _ = writeln!(
            out,
            "- **S-1 · the goal.** The accepting state `{}` (drawn among the reachable ones).",
            names.state(self.accepting)
        );
        let _ = writeln!(
            out,
            "- **S-2 · where to grow from.** Node #{} (`{}`, at {}), {} from the goal; the \
             p_closest coin chose {} (D_min: the nodes closest to the goal, {} away).",
            self.closest,
            names.state(self.q_closest),
            names.letter(self.letter_closest),
            steps(self.d_closest),
            if self.from_d_min {
                "among D_min"
            } else {
                "among all nodes"
            },
            steps(self.d_min)
        );
        match self.succ {
            Some((s1, s2)) => {
                let _ = writeln!(
                    out,
                    "- **S-3 · the next transition.** On a shortest product path: next node in \
                     `{}`, its label leads to `{}`.",
                    names.state(s1),
                    names.state(s2)
                );
            }
            None => out.push_str(
                "- **S-3 · the next transition.** None: the chosen node cannot reach the goal.\n",
            ),
        }
        if let Some(t) = &self.target {
            match t.region {
                Some(r) => {
                    let _ = writeln!(
                        out,
                        "- **S-4 · the region to reach.** `{}`, read after {}; x^L = its centre \
                         ({}, {}).",
                        names.region(r),
                        steps(t.steps),
                        Fixed(t.point.x, 3),
                        Fixed(t.point.y, 3)
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "- **S-4 · the region to reach.** None: x^L = the suffix root ({}, \
                         {}), closing the cycle after {}.",
                        Fixed(t.point.x, 3),
                        Fixed(t.point.y, 3),
                        steps(t.steps)
                    );
                }
            }
            if t.path {
                let _ = writeln!(
                    out,
                    "- **S-5 · the way there.** The waypoint, next vertex of the {} \
                     shortest path from #{} to x^L: ({}, {}){}.",
                    if t.grid {
                        "grid guide's"
                    } else {
                        "visibility graph's"
                    },
                    self.closest,
                    Fixed(t.waypoint.x, 3),
                    Fixed(t.waypoint.y, 3),
                    if t.waypoint == t.point {
                        ", x^L itself (in sight)"
                    } else {
                        ", an obstacle's corner"
                    }
                );
            } else {
                let _ = writeln!(
                    out,
                    "- **S-5 · the way there.** No free path to x^L in the {}: the waypoint is \
                     x^L.",
                    if t.grid {
                        "grid guide"
                    } else {
                        "visibility graph"
                    }
                );
            }
        }
    }

    /// The breakdown of the draw: S-6, or why it fell back to uniform.
    pub fn draw_details(&self, out: &mut String) {
        if self.in_region {
            out.push_str(
                "- **Region draw.** The p_region coin: `x_rand` uniform over the target \
                 region's free part (instead of S-6).\n",
            );
            return;
        }
        match (self.fallback, self.toward_target, self.polar) {
            (Some(why), _, _) => {
                let _ = writeln!(
                    out,
                    "- **Fallback.** `x_rand` is uniform over the free space, because {why}."
                );
            }
            (None, true, Some((d, h))) => {
                let _ = writeln!(
                    out,
                    "- **S-6 · the draw.** The y_rand coin: toward the waypoint, from #{} at \
                     distance {} (|N(0, σ_d)|), heading {}° (N(waypoint's heading, σ_h)).",
                    self.closest,
                    Fixed(d, 3),
                    Fixed(h.to_degrees(), 1)
                );
            }
            _ => out.push_str(
                "- **S-6 · the draw.** The y_rand coin: uniform over the free space (exploring).\n",
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::biased::Target;
    use crate::workspace::Point;

    /// S-5's line names the guide that found the waypoint.
    #[test]
    fn the_way_there_names_its_guide() {
        let names = Names {
            states: &[],
            props: &[],
            regions: &[],
        };
        for (grid, path, says) in [
            (
                false,
                true,
                "next vertex of the visibility graph's shortest path",
            ),
            (true, true, "next vertex of the grid guide's shortest path"),
            (false, false, "No free path to x^L in the visibility graph:"),
            (true, false, "No free path to x^L in the grid guide:"),
        ] {
            let d = BiasedDecision {
                target: Some(Target {
                    letter: None,
                    region: None,
                    steps: 1,
                    point: Point::new(0.9, 0.9),
                    waypoint: Point::new(0.5, 0.5),
                    path,
                    grid,
                }),
                ..BiasedDecision::default()
            };
            let mut out = String::new();
            d.aim_details(&names, &mut out);
            assert!(out.contains(says), "grid {grid}, path {path}: {out}");
        }
    }
}
