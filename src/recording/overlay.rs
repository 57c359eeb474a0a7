//! The iteration's overlay: its markers (`x_rand`, `x_nearest`, `x_new`, and
//! whatever the decision sketches), its lines (steering, new and rewired
//! edges, the decision's lines), their labels (placed off crowded places by
//! `labels`), the automaton states the draw chose (drawn larger in the
//! graph), and the plans.

use rerun::EntityPath;

use super::labels::Placer;
use super::palette;
use super::scene::{self, Layer, lift, xy};
use super::writer::Writer;
use crate::buchi::StateId;
use crate::plan::Plan;
use crate::sampling::sketch::{Role, Sketch};
use crate::workspace::Point;

/// Radius of a state node of the automaton graph, in UI points.
pub(crate) const STATE_RADIUS: f32 = 10.0;
/// Radius of the iteration's first marker (`x_rand`), in UI points.
const MARKER_RADIUS: f32 = 5.0;
/// The radius of the point a moved label sits on (too small to see).
const LABEL_ANCHOR_RADIUS: f32 = 0.1;
/// Width of the iteration's lines (steering, S-5, new edges), in UI points.
const STRIP_RADIUS: f32 = 1.2;
/// Width of rewired edges: thicker than the tree's (0.6) and the other lines.
pub(crate) const REWIRE_RADIUS: f32 = 2.2;

/// Reused buffers of the iteration's drawing (no allocation per iteration
/// once warmed up, besides what Rerun's serialization needs).
#[derive(Debug, Default)]
pub(crate) struct Overlay {
    points: Vec<[f32; 2]>,
    point_colors: Vec<[u8; 4]>,
    point_labels: Vec<String>,
    point_radii: Vec<f32>,
    strip_points: Vec<[f32; 2]>,
    strip_lens: Vec<usize>,
    strip_colors: Vec<[u8; 4]>,
    /// The lines' labels, one after the other, and where each ends (no
    /// string per label: an iteration may rewire dozens of edges).
    strip_text: String,
    strip_label_ends: Vec<usize>,
    strip_radii: Vec<f32>,
    /// Markers closer than this (workspace units) share one label.
    pub merge_distance: f32,
    /// Whether the lines entity holds lines (needs a row even when this
    /// iteration has none, to empty it).
    lines_live: bool,
    /// Automaton states the draw chose, for the graph: (state, radius, colour).
    pub highlight: Vec<(usize, f32, [u8; 4])>,
}

impl Overlay {
    /// Forgets the iteration's drawing (not whether the lines entity is live).
    pub fn clear(&mut self) {
        self.points.clear();
        self.point_colors.clear();
        self.point_labels.clear();
        self.point_radii.clear();
        self.strip_points.clear();
        self.strip_lens.clear();
        self.strip_colors.clear();
        self.strip_text.clear();
        self.strip_label_ends.clear();
        self.strip_radii.clear();
        self.highlight.clear();
    }

    /// A marker. One at (about) the place of an earlier marker joins its
    /// label (`x_nearest = q_closest`) instead of printing over it.
    pub fn point(&mut self, p: [f32; 2], color: [u8; 4], label: &str) {
        let d = self.merge_distance;
        let near = |q: &[f32; 2]| (q[0] - p[0]).abs() <= d && (q[1] - p[1]).abs() <= d;
        let radius = match self.points.iter().rposition(near) {
            Some(i) => {
                let first = self.points.iter().position(near).unwrap_or(i);
                let l = &mut self.point_labels[first];
                l.push_str(" = ");
                l.push_str(label);
                self.point_labels.push(String::new());
                // Smaller, on top: the marker below shows as a ring.
                (self.point_radii[i] - 1.5).max(1.5)
            }
            None => {
                self.point_labels.push(label.to_string());
                MARKER_RADIUS
            }
        };
        self.points.push(p);
        self.point_colors.push(color);
        self.point_radii.push(radius);
    }

    /// A line of the usual width.
    pub fn strip(&mut self, pts: &[[f32; 2]], color: [u8; 4], label: &str) {
        self.strip_text.push_str(label);
        self.push_strip(pts, color, STRIP_RADIUS);
    }

    /// A line `radius` wide, its label written from `label`.
    pub fn strip_w(
        &mut self,
        pts: &[[f32; 2]],
        color: [u8; 4],
        label: std::fmt::Arguments<'_>,
        radius: f32,
    ) {
        use std::fmt::Write as _;
        let _ = self.strip_text.write_fmt(label);
        self.push_strip(pts, color, radius);
    }

    /// A line whose label was just written at the end of `strip_text`.
    fn push_strip(&mut self, pts: &[[f32; 2]], color: [u8; 4], radius: f32) {
        self.strip_points.extend_from_slice(pts);
        self.strip_lens.push(pts.len());
        self.strip_colors.push(color);
        self.strip_label_ends.push(self.strip_text.len());
        self.strip_radii.push(radius);
    }

    /// The lines' labels, in order.
    fn strip_labels(&self) -> impl Iterator<Item = &str> + '_ {
        let mut start = 0;
        self.strip_label_ends.iter().map(move |&end| {
            let label = self.strip_text.get(start..end).unwrap_or("");
            start = end;
            label
        })
    }

    /// Moves the labels of the markers that would print over another label
    /// (or a marker, or one of the workspace's `static_labels`) to a free
    /// place nearby: the label then sits on a tiny point of its own, in the
    /// marker's colour (see `labels`). `label_px` is workspace units per pixel.
    pub fn place_labels(&mut self, label_px: f32, static_labels: &[([f32; 2], String)]) {
        let discs: Vec<([f32; 2], f32)> = self
            .points
            .iter()
            .copied()
            .zip(self.point_radii.iter().copied())
            .collect();
        let mut placer = Placer::new(label_px, static_labels, &discs);
        for i in 0..self.points.len() {
            if self.point_labels[i].is_empty() {
                continue;
            }
            let (p, r) = (self.points[i], self.point_radii[i]);
            let at = placer.place(p, r, &self.point_labels[i]);
            if at != p {
                let label = std::mem::take(&mut self.point_labels[i]);
                self.points.push(at);
                self.point_colors.push(self.point_colors[i]);
                self.point_radii.push(LABEL_ANCHOR_RADIUS);
                self.point_labels.push(label);
            }
        }
    }

    /// Logs the markers to `points` and, when there are lines or the entity
    /// holds lines from before, the lines to `lines`.
    pub fn log(&mut self, w: &Writer, points: &EntityPath, lines: &EntityPath) {
        // As columns (`Writer::row`): the components `rerun::Points3D` and
        // `rerun::LineStrips3D` would log, without their per-row arrays.
        w.row(points, |r| {
            r.vec3s(
                &rerun::Points3D::descriptor_positions(),
                self.points
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| lift(p, Layer::Markers.nth(k))),
            );
            r.colors(
                &rerun::Points3D::descriptor_colors(),
                self.point_colors.iter().copied(),
            );
            r.texts(
                &rerun::Points3D::descriptor_labels(),
                self.point_labels.iter().map(String::as_str),
            );
            r.bool(&rerun::Points3D::descriptor_show_labels(), true);
            r.f32s(
                &rerun::Points3D::descriptor_radii(),
                splat_or_each(&self.point_radii),
            );
        });
        if !self.strip_lens.is_empty() || self.lines_live {
            let mut at = 0;
            let pts = self.strip_lens.iter().enumerate().flat_map(|(k, &len)| {
                let z = Layer::IterationLines.nth(k);
                let strip = &self.strip_points[at..at + len];
                at += len;
                strip.iter().map(move |&p| lift(p, z))
            });
            w.row(lines, |r| {
                r.strips(
                    &rerun::LineStrips3D::descriptor_strips(),
                    pts,
                    self.strip_lens.iter().copied(),
                );
                r.colors(
                    &rerun::LineStrips3D::descriptor_colors(),
                    self.strip_colors.iter().copied(),
                );
                r.texts(
                    &rerun::LineStrips3D::descriptor_labels(),
                    self.strip_labels(),
                );
                r.f32s(
                    &rerun::LineStrips3D::descriptor_radii(),
                    splat_or_each(&self.strip_radii),
                );
                r.bool(&rerun::LineStrips3D::descriptor_show_labels(), false);
            });
        }
        self.lines_live = !self.strip_lens.is_empty();
    }

    /// Clears the markers and lines entities and forgets the drawing: a
    /// finished tree or run shows without stale markers.
    pub fn log_clear(&mut self, w: &Writer, points: &EntityPath, lines: &EntityPath) {
        for path in [points, lines] {
            w.log(path, &rerun::Clear::flat());
        }
        self.clear();
        self.lines_live = false;
    }
}

/// The overlay as a decision's [`Sketch`]: a role's look comes from the palette.
pub(crate) struct OverlaySketch<'a>(pub &'a mut Overlay);

impl Sketch for OverlaySketch<'_> {
    fn point(&mut self, p: Point, role: Role, label: &str) {
        self.0.point(xy(&p), palette::role_color(role), label);
    }

    fn line(&mut self, points: &[Point], role: Role, label: &str) {
        let pts: Vec<[f32; 2]> = points.iter().map(xy).collect();
        self.0.strip(&pts, palette::role_color(role), label);
    }

    fn state(&mut self, q: StateId, role: Role) {
        // The goal largest, then q_closest's state, then the next states.
        let scale = match role {
            Role::Accepting => 2.0,
            Role::Closest => 1.6,
            _ => 1.4,
        };
        self.0
            .highlight
            .push((q, STATE_RADIUS * scale, palette::role_color(role)));
    }
}

/// The automaton graph's state nodes as last logged: their sizes and colours
/// (the base colours, the states' own or the guidance's weights, under the
/// chosen states' highlights).
#[derive(Debug, Default)]
pub(crate) struct GraphStyle {
    radii: Vec<f32>,
    colors: Vec<[u8; 4]>,
    /// The colours under the highlights.
    pub base: Vec<[u8; 4]>,
}

impl GraphStyle {
    /// Logs the graph's node colours and sizes to `automaton` where they
    /// changed: the base colours, with the `highlight`ed states (the draw's
    /// choices) in their marker colours and larger. `reset` goes back to the
    /// states' own colours (a new tree). `n` is the number of states.
    pub fn log(
        &mut self,
        w: &Writer,
        automaton: &EntityPath,
        n: usize,
        highlight: &[(usize, f32, [u8; 4])],
        reset: bool,
    ) {
        if reset || self.base.len() != n {
            self.base = scene::graph_state_colors(n);
        }
        let mut changed = reset || self.radii.len() != n || self.colors.len() != n;
        self.radii.resize(n, 0.0);
        self.colors.resize(n, [0; 4]);
        let mut radii_changed = changed;
        for q in 0..n {
            let (r, c) =
                highlight
                    .iter()
                    .filter(|h| h.0 == q)
                    .fold((STATE_RADIUS, self.base[q]), |a, h| {
                        if h.1 > a.0 { (h.1, h.2) } else { a }
                    });
            if self.radii[q] != r {
                self.radii[q] = r;
                radii_changed = true;
            }
            if self.colors[q] != c {
                self.colors[q] = c;
                changed = true;
            }
        }
        if changed {
            w.log(
                automaton,
                &rerun::GraphNodes::update_fields().with_colors(self.colors.iter().copied()),
            );
        }
        if radii_changed {
            w.log(
                automaton,
                &rerun::GraphNodes::update_fields()
                    .with_radii(self.radii.iter().map(|&r| rerun::Radius::new_ui_points(r))),
            );
        }
    }
}

/// Radii in UI points: one value for all when they are equal (fewer bytes).
fn splat_or_each(radii: &[f32]) -> impl Iterator<Item = f32> + '_ {
    let one = match radii {
        [first, rest @ ..] if rest.iter().all(|r| r == first) => 1,
        _ => radii.len(),
    };
    radii[..one]
        .iter()
        .map(|&r| rerun::Radius::new_ui_points(r).0.0)
}

/// The plan's prefix and suffix on `layer`.
fn plan_strips(plan: &Plan, layer: Layer) -> [Vec<[f32; 3]>; 2] {
    let z = layer.z();
    [&plan.prefix, &plan.suffix].map(|path| path.iter().map(|p| lift(xy(p), z)).collect())
}

/// Logs the best plan so far to `best`, labelled with its lengths.
pub(crate) fn log_best_plan(w: &Writer, best: &EntityPath, plan: &Plan) {
    w.log(
        best,
        &rerun::LineStrips3D::new(plan_strips(plan, Layer::Plan))
            .with_colors([palette::PLAN_PREFIX, palette::PLAN_SUFFIX])
            .with_radii([rerun::Radius::new_ui_points(2.5)])
            .with_labels([
                format!("best prefix (length {:.4})", plan.prefix_cost),
                format!("best suffix (length {:.4})", plan.suffix_cost),
            ]),
    );
}

/// The final plan replaces the best one: `best` cleared, the plan drawn
/// once, thick, on top, in `fin`.
pub(crate) fn log_final_plan(w: &Writer, best: &EntityPath, fin: &EntityPath, plan: &Plan) {
    w.log(best, &rerun::Clear::flat());
    w.log(
        fin,
        &rerun::LineStrips3D::new(plan_strips(plan, Layer::FinalPlan))
            .with_colors([palette::PLAN_PREFIX, palette::PLAN_SUFFIX])
            .with_radii([rerun::Radius::new_ui_points(4.0)])
            .with_labels([
                format!("final prefix (length {:.4})", plan.prefix_cost),
                format!("final suffix (length {:.4})", plan.suffix_cost),
            ])
            .with_show_labels(true),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_at_one_place_share_a_label() {
        let mut o = Overlay {
            merge_distance: 0.01,
            ..Overlay::default()
        };
        o.point([0.5, 0.5], [0; 4], "x_nearest");
        o.point([0.505, 0.5], [0; 4], "q_closest");
        o.point([0.9, 0.9], [0; 4], "x_rand");
        assert_eq!(o.point_labels, ["x_nearest = q_closest", "", "x_rand"]);
        assert!(
            o.point_radii[1] < o.point_radii[0],
            "the later one a ring inside"
        );
    }

    #[test]
    fn equal_radii_are_one_value() {
        assert_eq!(splat_or_each(&[1.0, 1.0, 1.0]).count(), 1);
        assert_eq!(splat_or_each(&[1.0, 2.0]).count(), 2);
        assert_eq!(splat_or_each(&[]).count(), 0);
    }
}
