//! A still picture of a run without a viewer (`--png FILE`, `nngtl render`):
//! the workspace, the trees coloured by automaton state, the plan. Plain
//! rasterisation (anti-aliased thick lines, discs, even-odd polygon fill) into
//! an [`image::RgbImage`]; no font, so region labels are told apart by colour
//! only.

use std::path::Path;

use image::{Rgb, RgbImage};
use thiserror::Error;

use super::palette::{self, state_color};
use super::reader::RecordedNode;
use crate::plan::Plan;
use crate::planner::observer::{CONTINUE, Flow};
use crate::planner::observer::{Observer, TreeFinished, TreeStarted};
use crate::tree::Phase;
use crate::workspace::{Point, Polygon, Workspace};

/// Why a picture could not be made or written.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] super::RecordingError),
    /// The recording's embedded scenario does not load.
    #[error("{path}: the embedded scenario does not load: {message}")]
    Scenario {
        /// The recording.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// The recording holds no such run, or its tree is malformed.
    #[error("{path}: {message}")]
    Run {
        /// The recording.
        path: std::path::PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// Encoding or writing failed.
    #[error("{path}: cannot write the picture: {message}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// One tree edge to draw: from the parent's point to the node's, in the node's automaton state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// The parent's point.
    pub from: [f64; 2],
    /// The node's point.
    pub to: [f64; 2],
    /// The node's automaton state (its colour).
    pub state: usize,
}

/// How to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Pixels along the longer side of the workspace.
    pub size: u32,
    /// Margin around the workspace, in pixels.
    pub margin: u32,
    /// Dark background (like the viewer) instead of white (papers).
    pub dark: bool,
    /// Tree edge width in pixels.
    pub edge_width: f32,
    /// Plan width in pixels.
    pub plan_width: f32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            size: 800,
            margin: 12,
            dark: false,
            edge_width: 1.0,
            plan_width: 3.0,
        }
    }
}

/// The edges of recorded nodes (as read back by [`super::reader::RecordingReader::tree_at`]).
pub fn edges_of(nodes: &[RecordedNode]) -> Vec<Edge> {
    nodes
        .iter()
        .filter(|n| n.parent.is_some())
        .map(|n| Edge {
            from: [n.edge[0][0] as f64, n.edge[0][1] as f64],
            to: [n.edge[1][0] as f64, n.edge[1][1] as f64],
            state: n.state as usize,
        })
        .collect()
}

/// A canvas mapping workspace coordinates (y up) to pixels.
struct Canvas {
    img: RgbImage,
    min: [f64; 2],
    scale: f64,
    margin: f64,
    height: f64,
}

impl Canvas {
    fn px(&self, p: [f64; 2]) -> [f32; 2] {
        [
            (self.margin + (p[0] - self.min[0]) * self.scale) as f32,
            (self.height - self.margin - (p[1] - self.min[1]) * self.scale) as f32,
        ]
    }

    fn blend(&mut self, x: i64, y: i64, c: [u8; 4], coverage: f32) {
        if x < 0 || y < 0 || x >= self.img.width() as i64 || y >= self.img.height() as i64 {
            return;
        }
        let a = (c[3] as f32 / 255.0) * coverage.clamp(0.0, 1.0);
        if a <= 0.0 {
            return;
        }
        let px = self.img.get_pixel_mut(x as u32, y as u32);
        for (dst, &src) in px.0.iter_mut().zip(&c[..3]) {
            *dst = (*dst as f32 * (1.0 - a) + src as f32 * a).round() as u8;
        }
    }

    /// An anti-aliased segment of width `w` pixels.
    fn line(&mut self, a: [f64; 2], b: [f64; 2], w: f32, c: [u8; 4]) {
        let (p, q) = (self.px(a), self.px(b));
        let r = w / 2.0;
        let (x0, x1) = (p[0].min(q[0]) - r - 1.0, p[0].max(q[0]) + r + 1.0);
        let (y0, y1) = (p[1].min(q[1]) - r - 1.0, p[1].max(q[1]) + r + 1.0);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len2 = dx * dx + dy * dy;
        for y in (y0.floor() as i64)..=(y1.ceil() as i64) {
            for x in (x0.floor() as i64)..=(x1.ceil() as i64) {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                let t = if len2 > 0.0 {
                    (((cx - p[0]) * dx + (cy - p[1]) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (p[0] + t * dx - cx, p[1] + t * dy - cy);
                let d = (ex * ex + ey * ey).sqrt();
                self.blend(x, y, c, r + 0.5 - d);
            }
        }
    }

    fn polyline(&mut self, pts: &[Point], w: f32, c: [u8; 4]) {
        for s in pts.windows(2) {
            self.line([s[0].x, s[0].y], [s[1].x, s[1].y], w, c);
        }
    }

    /// A filled, anti-aliased disc of radius `r` pixels.
    fn disc(&mut self, p: [f64; 2], r: f32, c: [u8; 4]) {
        let q = self.px(p);
        for y in ((q[1] - r - 1.0).floor() as i64)..=((q[1] + r + 1.0).ceil() as i64) {
            for x in ((q[0] - r - 1.0).floor() as i64)..=((q[0] + r + 1.0).ceil() as i64) {
                let (dx, dy) = (x as f32 + 0.5 - q[0], y as f32 + 0.5 - q[1]);
                self.blend(x, y, c, r + 0.5 - (dx * dx + dy * dy).sqrt());
            }
        }
    }

    /// Fills a polygon (even-odd rule, pixel centres) and strokes its outline.
    fn polygon(&mut self, poly: &Polygon, fill: [u8; 4], outline: [u8; 4]) {
        let pts: Vec<[f32; 2]> = poly.vertices.iter().map(|v| self.px([v.x, v.y])).collect();
        if pts.len() >= 3 {
            let (ymin, ymax) = pts
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[1]), b.max(p[1]))
                });
            let mut xs: Vec<f32> = Vec::new();
            for y in (ymin.floor() as i64)..=(ymax.ceil() as i64) {
                let cy = y as f32 + 0.5;
                xs.clear();
                for i in 0..pts.len() {
                    let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                    if (a[1] <= cy) != (b[1] <= cy) {
                        xs.push(a[0] + (cy - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
                    }
                }
                xs.sort_by(f32::total_cmp);
                for pair in xs.chunks_exact(2) {
                    let (from, to) = (
                        (pair[0] - 0.5).ceil() as i64,
                        (pair[1] - 0.5).floor() as i64,
                    );
                    for x in from..=to {
                        self.blend(x, y, fill, 1.0);
                    }
                }
            }
        }
        let n = poly.vertices.len();
        for i in 0..n {
            let (a, b) = (poly.vertices[i], poly.vertices[(i + 1) % n]);
            self.line([a.x, a.y], [b.x, b.y], 1.5, outline);
        }
    }
}

fn with_alpha(c: [u8; 4], a: u8) -> [u8; 4] {
    [c[0], c[1], c[2], a]
}

/// Draws the workspace (bounds, obstacles, regions, start), the trees' edges
/// coloured by automaton state, and the plan (prefix navy, suffix crimson) into
/// a picture `opts.size` pixels along the workspace's longer side.
pub fn render(
    ws: &Workspace,
    trees: &[Vec<Edge>],
    plan: Option<&Plan>,
    opts: &RenderOptions,
) -> RgbImage {
    let w = (ws.max.x - ws.min.x).max(f64::EPSILON);
    let h = (ws.max.y - ws.min.y).max(f64::EPSILON);
    let inner = opts.size.max(8) as f64;
    let scale = inner / w.max(h);
    let margin = opts.margin as f64;
    let width = (w * scale + 2.0 * margin).ceil() as u32;
    let height = (h * scale + 2.0 * margin).ceil() as u32;
    let bg = if opts.dark {
        Rgb([24, 24, 28])
    } else {
        Rgb([255, 255, 255])
    };
    let mut c = Canvas {
        img: RgbImage::from_pixel(width, height, bg),
        min: [ws.min.x, ws.min.y],
        scale,
        margin,
        height: height as f64,
    };
    let ink = if opts.dark {
        [200, 200, 200, 255]
    } else {
        [40, 40, 40, 255]
    };
    for (i, r) in ws.regions.iter().enumerate() {
        let col = palette::region_color(i);
        c.polygon(&r.polygon, with_alpha(col, 90), col);
    }
    for o in &ws.obstacles {
        c.polygon(o, [110, 110, 120, 255], [70, 70, 80, 255]);
    }
    let bounds = Polygon {
        vertices: vec![
            ws.min,
            Point::new(ws.max.x, ws.min.y),
            ws.max,
            Point::new(ws.min.x, ws.max.y),
        ],
    };
    let n = bounds.vertices.len();
    for i in 0..n {
        let (a, b) = (bounds.vertices[i], bounds.vertices[(i + 1) % n]);
        c.line([a.x, a.y], [b.x, b.y], 1.5, ink);
    }
    for tree in trees {
        for e in tree {
            c.line(
                e.from,
                e.to,
                opts.edge_width,
                with_alpha(state_color(e.state), 200),
            );
        }
    }
    if let Some(plan) = plan {
        c.polyline(&plan.prefix, opts.plan_width, palette::PLAN_PREFIX);
        c.polyline(&plan.suffix, opts.plan_width, palette::PLAN_SUFFIX);
        if let Some(g) = plan.prefix.last() {
            c.disc([g.x, g.y], opts.plan_width * 1.5, palette::PLAN_SUFFIX);
        }
    }
    c.disc([ws.start.x, ws.start.y], 5.0, ink);
    c.disc(
        [ws.start.x, ws.start.y],
        3.0,
        if opts.dark {
            [24, 24, 28, 255]
        } else {
            [255, 255, 255, 255]
        },
    );
    c.img
}

/// Draws a recording (`nngtl render FILE.rrd`): the workspace of its embedded
/// scenario, the trees of `strategy` (default: its first run) as the recording
/// last shows them (at the last checkpoint for an interrupted run), and the
/// run's final plan if it has one.
pub fn render_recording(
    path: impl AsRef<Path>,
    strategy: Option<&str>,
    opts: &RenderOptions,
) -> Result<RgbImage, RenderError> {
    let path = path.as_ref();
    let md = super::read_metadata(path)?;
    let run = match strategy {
        Some(s) => md.run(s),
        None => md.runs.first(),
    }
    .ok_or_else(|| RenderError::Run {
        path: path.to_path_buf(),
        message: format!(
            "no run {}in this recording (it has: {})",
            strategy.map(|s| format!("'{s}' ")).unwrap_or_default(),
            md.runs
                .iter()
                .map(|r| r.strategy.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })?;
    let sc =
        crate::problem::Scenario::from_toml_str(&md.scenario_source, &path.display().to_string())
            .map_err(|e| RenderError::Scenario {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let reader = super::reader::RecordingReader::open(path)?;
    let at = if md.complete || run.outcome.is_some() {
        i64::MAX
    } else {
        run.checkpoint.map_or(i64::MAX, |c| c as i64)
    };
    let mut trees = Vec::new();
    for phase in reader.phases(&run.strategy) {
        let nodes = reader
            .tree_at(&run.strategy, &phase, at)
            .map_err(|message| RenderError::Run {
                path: path.to_path_buf(),
                message,
            })?;
        trees.push(edges_of(&nodes));
    }
    let plan = run.final_plan().map(super::RecordedPlan::to_plan);
    Ok(render(&sc.workspace, &trees, plan.as_ref(), opts))
}

/// Writes a picture as PNG, under a temporary name renamed on success.
pub fn save(img: &RgbImage, path: impl AsRef<Path>) -> Result<(), RenderError> {
    let path = path.as_ref();
    crate::util::save_png(img, path).map_err(|e| RenderError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// An observer that keeps the trees' final edges (copied from the tree the
/// planner lends when each one ends), for a picture without a recording.
#[derive(Clone, Debug, Default)]
pub struct TreeCollector {
    trees: Vec<(Phase, Vec<CollectedNode>)>,
}

#[derive(Clone, Copy, Debug)]
struct CollectedNode {
    point: [f64; 2],
    parent: Option<usize>,
    state: usize,
}

impl TreeCollector {
    /// A collector with no tree yet.
    pub fn new() -> TreeCollector {
        TreeCollector::default()
    }

    /// The edges of every tree grown, prefix first.
    pub fn edges(&self) -> Vec<Vec<Edge>> {
        self.trees
            .iter()
            .map(|(_, nodes)| {
                nodes
                    .iter()
                    .filter_map(|n| {
                        let p = nodes.get(n.parent?)?;
                        Some(Edge {
                            from: p.point,
                            to: n.point,
                            state: n.state,
                        })
                    })
                    .collect()
            })
            .collect()
    }

    /// The phases of the trees, in order.
    pub fn phases(&self) -> Vec<Phase> {
        self.trees.iter().map(|t| t.0).collect()
    }
}

impl Observer for TreeCollector {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        // A resumed tree replaces its earlier copy when it finishes again.
        if ev.resumed {
            self.trees.retain(|(p, _)| *p != ev.phase);
        }
        self.trees.push((ev.phase, Vec::new()));
        CONTINUE
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        // The tree as it ended, lent by the planner: no copy to keep up to date.
        let nodes = ev
            .tree
            .nodes()
            .iter()
            .map(|n| CollectedNode {
                point: [n.point.x, n.point.y],
                parent: n.parent,
                state: n.state,
            })
            .collect();
        match self.trees.iter_mut().rev().find(|(p, _)| *p == ev.phase) {
            Some(t) => t.1 = nodes,
            None => self.trees.push((ev.phase, nodes)),
        }
        CONTINUE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon {
            vertices: vec![
                Point::new(x0, y0),
                Point::new(x1, y0),
                Point::new(x1, y1),
                Point::new(x0, y1),
            ],
        }
    }

    #[test]
    fn draws_obstacles_edges_and_plan_where_they_are() {
        let ws = Workspace {
            min: Point::new(0.0, 0.0),
            max: Point::new(1.0, 1.0),
            start: Point::new(0.1, 0.1),
            obstacles: vec![square(0.4, 0.0, 0.6, 0.6)],
            regions: vec![],
        };
        let tree = vec![Edge {
            from: [0.1, 0.9],
            to: [0.9, 0.9],
            state: 0,
        }];
        let opts = RenderOptions {
            size: 100,
            margin: 0,
            ..RenderOptions::default()
        };
        let img = render(&ws, &[tree], None, &opts);
        assert_eq!(img.dimensions(), (100, 100));
        // Obstacle: x 0.5, y 0.3 -> pixel (50, 70) (y up).
        assert_eq!(img.get_pixel(50, 70).0, [110, 110, 120]);
        // Free space stays white.
        assert_eq!(img.get_pixel(80, 50).0, [255, 255, 255]);
        // The edge at y = 0.9 -> row 10 is tinted by state 0's colour.
        assert_ne!(img.get_pixel(50, 10).0, [255, 255, 255]);
    }
}
