//! A decision draws itself: the markers, lines and automaton states a draw
//! chose, pushed into a [`Sketch`] (the recorder is one), and the numbers it
//! drew as data. The strategy knows what its choices mean and where they
//! are; the sketch knows how to show a [`Role`] (colour, size, layer). So a
//! recorder shows any strategy without knowing it by name, as the planner
//! runs any sampler.

use super::BiasedDecision;
use crate::buchi::StateId;
use crate::tree::NodeId;
use crate::workspace::Point;

/// What a mark stands for; the sketch picks its look from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// S-1: the accepting state aimed at (a state of the automaton).
    Accepting,
    /// S-2: `x_closest` and its state `q_closest`.
    Closest,
    /// S-3: the successor states (automaton states).
    Successor,
    /// S-4, S-5: the target `x^L`, the waypoint, and the line toward it.
    Target,
    /// S-6, C-2: the area the sample was drawn from.
    Area,
}

/// Where a drawing goes. Labels are short (`x^L`); a line's label says what
/// it is in the paper's terms.
pub trait Sketch {
    /// A marker at `p`.
    fn point(&mut self, p: Point, role: Role, label: &str);
    /// A polyline through `points`.
    fn line(&mut self, points: &[Point], role: Role, label: &str);
    /// An automaton state the draw chose.
    fn state(&mut self, q: StateId, role: Role);
}

/// What a decision needs to place its drawing besides itself.
pub struct Frame<'a> {
    /// The point of a node of the growing tree, `None` for an unknown id.
    pub point_of: &'a dyn Fn(NodeId) -> Option<Point>,
    /// The workspace's bounds: drawn areas stop there.
    pub bounds: (Point, Point),
}

/// One number a draw made, as data beside the text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Datum {
    /// A coin's outcome.
    Flag(bool),
    /// A value (`NaN` when the step did not run).
    Number(f64),
}

impl BiasedDecision {
    /// S-1 to S-3's states in the automaton; `x_closest`, `x^L` and the
    /// waypoint in the workspace. Returns `x_closest` when there is a
    /// target to draw the way to.
    pub fn sketch_aim(&self, frame: &Frame<'_>, out: &mut dyn Sketch) -> Option<Point> {
        let xc = (frame.point_of)(self.closest);
        if let Some(p) = xc {
            out.point(p, Role::Closest, "q_closest");
        }
        out.state(self.accepting, Role::Accepting);
        out.state(self.q_closest, Role::Closest);
        if let Some((s1, s2)) = self.succ {
            out.state(s1, Role::Successor);
            out.state(s2, Role::Successor);
        }
        let target = self.target.as_ref()?;
        out.point(target.point, Role::Target, "x^L");
        out.point(target.waypoint, Role::Target, "waypoint");
        xc
    }

    /// The area the sample was drawn from: S-5's line from `xc` with S-6's
    /// 2-sigma wedge.
    pub fn sketch_draw(&self, xc: Point, frame: &Frame<'_>, out: &mut dyn Sketch) {
        let Some(target) = &self.target else { return };
        let w = target.waypoint;
        out.line(
            &[xc, w],
            Role::Target,
            "S-5: toward the next vertex of the shortest path",
        );
        if self.toward_target {
            out.line(
                &wedge(xc, w, self.spread, frame),
                Role::Area,
                "S-6: sampling region (heading ± 2σ, distance ≤ 2σ, within the workspace)",
            );
        }
    }
}

/// S-6's 2-sigma region from `xc` toward `w`: headings `heading0 ± 2 sd_h`,
/// distances up to `2 sd_d`, cut at the workspace's bounds (samples outside
/// are not in the free space); a closed polyline of 19 points.
fn wedge(
    xc: Point,
    w: Point,
    (distance_sd, heading_sd): (f64, f64),
    frame: &Frame<'_>,
) -> [Point; 19] {
    let heading0 = (w.y - xc.y).atan2(w.x - xc.x);
    let spread = 2.0 * heading_sd;
    let reach = 2.0 * distance_sd;
    let (lo, hi) = frame.bounds;
    let mut pts = [xc; 19];
    for (i, p) in pts[1..18].iter_mut().enumerate() {
        let a = heading0 - spread + 2.0 * spread * i as f64 / 16.0;
        let d = [a.cos(), a.sin()];
        let r = (0..2).fold(reach, |r, k| {
            let limit = if d[k] > 1e-12 {
                (hi[k] - xc[k]) / d[k]
            } else if d[k] < -1e-12 {
                (lo[k] - xc[k]) / d[k]
            } else {
                f64::INFINITY
            };
            r.min(limit.max(0.0))
        });
        *p = Point::new(xc.x + r * d[0], xc.y + r * d[1]);
    }
    pts
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sampling::{Decision, Target, UniformDecision};

    /// A sketch that keeps what it is given.
    #[derive(Default)]
    pub(crate) struct Probe {
        pub points: Vec<(Point, Role, String)>,
        pub lines: Vec<(Vec<Point>, Role, String)>,
        pub states: Vec<(StateId, Role)>,
    }

    impl Sketch for Probe {
        fn point(&mut self, p: Point, role: Role, label: &str) {
            self.points.push((p, role, label.to_string()));
        }
        fn line(&mut self, points: &[Point], role: Role, label: &str) {
            self.lines.push((points.to_vec(), role, label.to_string()));
        }
        fn state(&mut self, q: StateId, role: Role) {
            self.states.push((q, role));
        }
    }

    /// Two tree nodes: the root and `x_closest` (node 1).
    pub(crate) const NODES: [Point; 2] = [Point::new(0.1, 0.1), Point::new(0.5, 0.5)];

    /// The unit square.
    pub(crate) fn unit_frame<'a>(point_of: &'a dyn Fn(NodeId) -> Option<Point>) -> Frame<'a> {
        Frame {
            point_of,
            bounds: (Point::new(0.0, 0.0), Point::new(1.0, 1.0)),
        }
    }

    pub(crate) fn decision() -> BiasedDecision {
        BiasedDecision {
            accepting: 3,
            d_min: 2,
            from_d_min: true,
            closest: 1,
            q_closest: 0,
            letter_closest: 0,
            d_closest: 2,
            succ: Some((1, 2)),
            target: Some(Target {
                letter: Some(1),
                region: Some(0),
                steps: 1,
                point: Point::new(0.9, 0.9),
                waypoint: Point::new(0.5, 0.9),
                path: true,
                grid: false,
            }),
            toward_target: true,
            polar: Some((0.05, 0.3)),
            spread: (1.0 / 3.0, std::f64::consts::PI / 108.0),
            in_region: false,
            fallback: None,
        }
    }

    #[test]
    fn a_biased_draw_sketches_its_steps_and_the_wedge_stays_in_bounds() {
        let nodes = NODES;
        let point_of = |id: NodeId| NODES.get(id).copied();
        let frame = unit_frame(&point_of);
        let mut probe = Probe::default();
        // S-6's heading sd 0.5 and distance sd 0.4.
        let d = BiasedDecision {
            spread: (0.4, 0.5),
            ..decision()
        };
        d.sketch(&frame, &mut probe);
        let labels: Vec<&str> = probe.points.iter().map(|p| p.2.as_str()).collect();
        assert_eq!(labels, ["q_closest", "x^L", "waypoint"]);
        assert_eq!(probe.points[0].0, nodes[1], "q_closest at x_closest");
        assert_eq!(
            probe.states,
            [
                (3, Role::Accepting),
                (0, Role::Closest),
                (1, Role::Successor),
                (2, Role::Successor)
            ]
        );
        assert_eq!(probe.lines.len(), 2);
        assert_eq!(probe.lines[0].0, [nodes[1], Point::new(0.5, 0.9)]);
        let wedge = &probe.lines[1];
        assert_eq!((wedge.1, wedge.0.len()), (Role::Area, 19));
        assert_eq!(
            (wedge.0[0], wedge.0[18]),
            (nodes[1], nodes[1]),
            "closed at x_closest"
        );
        // 2 sd = 0.8 reaches past the top edge (0.4 away): cut there.
        for p in &wedge.0 {
            assert!(
                (0.0..=1.0 + 1e-9).contains(&p.y) && (0.0..=1.0).contains(&p.x),
                "{p}"
            );
        }
        assert!(wedge.0.iter().any(|p| (p.y - 1.0).abs() < 1e-9));
        // Without the S-6 coin: no wedge; a uniform draw: nothing at all.
        let mut d = decision();
        d.toward_target = false;
        let mut probe = Probe::default();
        d.sketch(&frame, &mut probe);
        assert_eq!(probe.lines.len(), 1);
        let mut probe = Probe::default();
        UniformDecision.sketch(&frame, &mut probe);
        assert!(probe.points.is_empty() && probe.lines.is_empty() && probe.states.is_empty());
        assert!(UniformDecision.data().is_none());
        assert!(decision().data().is_none());
    }
}
