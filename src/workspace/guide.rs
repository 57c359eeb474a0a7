//! Where the biased sampler heads (S-5): the next vertex of a shortest
//! path from a tree node toward a target, by one of two guides.
//!
//! - [`GuideMode::Graph`]: the exact visibility graph of the obstacles'
//!   corners ([`VisibilityGraph`]): exact shortest paths, but a set-up that
//!   grows with the square of the corners (pairs are tested), seconds at
//!   ten thousand corners and minutes beyond.
//! - [`GuideMode::Grid`]: a **grid guide** ([`GridGuide`]): the workspace
//!   rasterised at most [`GRID_MAX_CELLS`] cells ([`GRID_CELLS`] on its
//!   longer side; a cell is blocked when its closed square meets an
//!   obstacle's interior, so a line through unblocked cells is free; where
//!   that raster blocks more than 15% of the free area, again at twice the
//!   resolution, up to [`GRID_FINE_MAX_CELLS`]: [`GridGuide::fitted`]), and
//!   per target a 16-connected Dijkstra over the cells from the cells
//!   around the target that see it (a shortest-path tree of cell parents).
//!   A query pulls the string: along the parents from the point's cell,
//!   the farthest one the point sees through unblocked cells (galloping,
//!   then bisecting, along the chain), moved to the free convex obstacle
//!   corner within 1.5 cells of it that the point sees, if any; in a
//!   blocked cell or out of sight of its chain, the best neighbouring cell
//!   centre it sees. Set-up and memory grow with the cells, not the
//!   corners: `O(C log C)` per target. Its answers are near the graph's,
//!   not equal.
//!
//! [`GuideMode::Auto`], the default, takes the graph on maps of up to
//! 2,500 corners (every generated instance and floor plan, every shipped
//! scenario and map) and the grid above, where the graph's set-up would
//! pass about 100 ms, except where the grid's raster, even at twice the
//! resolution, closes much of the free space (dense clutter) on a map the
//! graph can still afford
//! ([`AutoLimits`]; `docs/real-maps.md`, "The automatic guide"). Measured against the graph, the grid's set-up is cheaper on
//! large maps and its iterations are about the same on open floor plans,
//! but on dense clutter (random occupied cells, passages one map cell
//! wide) its conservative raster closes the passages the planner can take,
//! and it fails where the graph does not (after seconds to minutes of the
//! graph's set-up): `guide = "graph"` asks for the graph whatever the map.
//!
//! Both answer `next_waypoint(from, to)`: `to` itself when it is in sight,
//! else the first vertex to head for; `None` when either point is not free
//! or `to` cannot be reached. Both keep their last answers by `(from, to)`.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use super::visibility::Waypoints;
use super::{Geometry, Point, VisibilityGraph, Workspace};

/// Which guide the biased steps use (`[sampler.biased] guide`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum GuideMode {
    /// The visibility graph up to 2,500 free convex corners, the grid guide
    /// on maps of more (the default; the graph's set-up grows with the
    /// square of the corners), the graph again where the grid's raster
    /// closes much of the free space ([`AutoLimits::DEFAULT`]).
    #[default]
    Auto,
    /// The exact visibility graph, whatever the map.
    Graph,
    /// The grid guide, whatever the map.
    Grid,
}

impl GuideMode {
    /// Whether this is the default, [`GuideMode::Auto`].
    pub fn is_default(&self) -> bool {
        *self == GuideMode::Auto
    }

    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            GuideMode::Auto => "auto",
            GuideMode::Graph => "graph",
            GuideMode::Grid => "grid",
        }
    }
}

/// How [`GuideMode::Auto`] chooses (see [`AutoLimits::DEFAULT`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoLimits {
    /// Up to this many free convex obstacle corners (the visibility
    /// graph's nodes), the graph.
    pub graph_corners: usize,
    /// Above them, the grid guide (at twice the resolution where its
    /// raster blocks more than this share of the free area,
    /// [`GridGuide::fitted`]), unless even then its raster blocks more
    /// than this share ([`GridGuide::lost_share`]: dense clutter, passages
    /// closed) ...
    pub lost_share: f64,
    /// ... and the map has at most this many corners: then the graph after
    /// all (seconds of set-up rather than a guide that misleads).
    pub fallback_corners: usize,
}

impl AutoLimits {
    /// The limits of [`GuideMode::Auto`], chosen on this project's own
    /// maps, never on public ones (one thread, the benchmark build;
    /// `docs/real-maps.md`, "The automatic guide"):
    /// - 2,500 corners: the graph's set-up took 36 ms at 1,608 corners (a
    ///   generated floor plan) and 4.7 s at 23,003 (generated clutter),
    ///   about `n^1.8` between, so about 80 ms at 2,500. Every generated
    ///   instance and floor plan and every shipped map has fewer (the nav2
    ///   depot, the most, 2,203).
    /// - 15%: the grid's raster blocks 5-8% of the free area of generated
    ///   floor plans and 30% of generated clutter (20% of its cells
    ///   occupied), where its headings were 39 degrees off the graph's at
    ///   the median and it lost plans the graph finds.
    /// - 25,000 corners: about 5 s of the graph's set-up.
    pub const DEFAULT: AutoLimits = AutoLimits {
        graph_corners: 2_500,
        lost_share: 0.15,
        fallback_corners: 25_000,
    };
}

/// Cells on the longer side of the grid guide's raster, at most.
pub const GRID_CELLS: usize = 512;

/// Cells of the grid guide's raster, at most (a square workspace gets
/// about 362 on a side).
pub const GRID_MAX_CELLS: usize = 1 << 17;

/// Where the raster at [`GRID_CELLS`] / [`GRID_MAX_CELLS`] blocks more
/// than [`AutoLimits::lost_share`] of the free area, the grid guide
/// rasterises again at twice the resolution on each side, up to this many
/// cells (four times [`GRID_MAX_CELLS`]): a finer raster closes less of
/// the passages between obstacles (`docs/real-maps.md`, "The finer
/// raster").
pub const GRID_FINE_MAX_CELLS: usize = 4 * GRID_MAX_CELLS;

/// Trees toward targets kept by the grid guide beside the precomputed ones.
const CACHE: usize = 16;

/// The guide of a workspace: see the module docs.
#[derive(Debug, Clone)]
pub enum Guide {
    /// The exact visibility graph.
    Graph(VisibilityGraph),
    /// The grid guide.
    Grid(GridGuide),
}

impl Guide {
    /// The guide `mode` asks for on `ws`, with the region centroids as its
    /// first targets.
    pub fn new(ws: &Workspace, mode: GuideMode) -> Guide {
        let targets: Vec<Point> = ws.regions.iter().map(|r| r.polygon.centroid()).collect();
        Guide::with_targets(ws, mode, &targets)
    }

    /// The guide `mode` asks for on `ws`, prepared for `targets` (the
    /// regions a task visits: their trees are made now, side by side, so
    /// that they count as set-up).
    pub fn with_targets(ws: &Workspace, mode: GuideMode, targets: &[Point]) -> Guide {
        let grid = || {
            let mut g = GridGuide::fitted(ws, AutoLimits::DEFAULT.lost_share);
            g.prepare(targets);
            Guide::Grid(g)
        };
        match mode {
            GuideMode::Grid => grid(),
            GuideMode::Graph => Guide::Graph(VisibilityGraph::with_targets(ws, targets)),
            GuideMode::Auto => Guide::auto(ws, targets, &AutoLimits::DEFAULT),
        }
    }

    /// [`GuideMode::Auto`]'s choice under `limits`: the graph on maps of
    /// few corners, else the grid guide, unless its raster closes too much
    /// of the free space on a map where the graph is still affordable.
    pub fn auto(ws: &Workspace, targets: &[Point], limits: &AutoLimits) -> Guide {
        let corners = match VisibilityGraph::within(ws, targets, limits.graph_corners) {
            Ok(g) => return Guide::Graph(g),
            Err(corners) => corners,
        };
        let mut grid = GridGuide::fitted(ws, limits.lost_share);
        if grid.lost_share() > limits.lost_share && corners <= limits.fallback_corners {
            return Guide::Graph(VisibilityGraph::with_targets(ws, targets));
        }
        grid.prepare(targets);
        Guide::Grid(grid)
    }

    /// Which guide this is: [`GuideMode::Graph`] or [`GuideMode::Grid`]
    /// (what [`GuideMode::Auto`] chose).
    pub fn mode(&self) -> GuideMode {
        match self {
            Guide::Graph(_) => GuideMode::Graph,
            Guide::Grid(_) => GuideMode::Grid,
        }
    }

    /// The first vertex toward `to` from `from` (see the module docs).
    pub fn next_waypoint(&self, from: &Point, to: &Point) -> Option<Point> {
        match self {
            Guide::Graph(g) => g.next_waypoint(from, to),
            Guide::Grid(g) => g.next_waypoint(from, to),
        }
    }

    /// Prepares the guide for a target it will be asked about often (a
    /// suffix tree's root).
    pub fn add_target(&mut self, target: &Point) {
        match self {
            Guide::Graph(g) => g.add_target(target),
            Guide::Grid(g) => g.add_target(target),
        }
    }
}

/// A guide made on its first question, or at once: the NN-guided sampler
/// draws from its heatmap without S-5's waypoint (unless it explains its
/// draws or `rect = "waypoint"`), so on most runs it never needs one and
/// does not pay for it. The answers are the same either way.
#[derive(Debug)]
pub struct LazyGuide {
    ws: Workspace,
    mode: GuideMode,
    /// Its targets so far (the trees it makes when built).
    targets: Vec<Point>,
    guide: std::sync::OnceLock<Guide>,
}

impl LazyGuide {
    /// The guide `mode` asks for on `ws`, built on the first
    /// [`LazyGuide::get`] (or now, by [`LazyGuide::build`]).
    pub fn new(ws: &Workspace, mode: GuideMode, targets: &[Point]) -> LazyGuide {
        LazyGuide {
            ws: ws.clone(),
            mode,
            targets: targets.to_vec(),
            guide: std::sync::OnceLock::new(),
        }
    }

    /// Builds the guide now (so that it counts as set-up), if it was not yet.
    pub fn build(self) -> LazyGuide {
        self.get();
        self
    }

    /// The guide, built now if it was not yet ([`Guide::with_targets`]).
    pub fn get(&self) -> &Guide {
        self.guide
            .get_or_init(|| Guide::with_targets(&self.ws, self.mode, &self.targets))
    }

    /// The guide if it has been built.
    pub fn built(&self) -> Option<&Guide> {
        self.guide.get()
    }

    /// [`Guide::add_target`], now or when the guide is built.
    pub fn add_target(&mut self, target: &Point) {
        match self.guide.get_mut() {
            Some(g) => g.add_target(target),
            None => self.targets.push(*target),
        }
    }
}

/// "No parent": a cell the target cannot be reached from.
const NONE: u32 = u32::MAX;

/// The any-angle shortest-path tree toward one target.
#[derive(Debug)]
struct Field {
    target: Point,
    /// Path length from each cell's centre to the target (infinite when cut off).
    g: Vec<f32>,
    /// Each cell's parent: a cell, [`Field::at_target`] for the target itself, or [`NONE`].
    parent: Vec<u32>,
    /// The parent index standing for the target (the number of cells).
    at_target: u32,
}

/// The grid guide of a workspace (see the module docs).
#[derive(Debug)]
pub struct GridGuide {
    geometry: Geometry,
    min: Point,
    /// The cells' side.
    h: f64,
    nx: usize,
    ny: usize,
    /// Row-major from the bottom: whether a cell's closed square meets an
    /// obstacle's interior, or its centre is out of bounds.
    blocked: Vec<bool>,
    /// The obstacles' free convex corners by cell (`corner_start[k]..
    /// corner_start[k + 1]` of `corners`): a pulled waypoint beside one
    /// snaps to it, where the exact shortest path turns.
    corner_start: Vec<u32>,
    corners: Vec<Point>,
    /// See [`GridGuide::lost_share`].
    lost: f64,
    /// Trees toward targets: those of `kept`, and a cache of the others
    /// (at most [`CACHE`]; the oldest goes first).
    fields: Mutex<Vec<Arc<Field>>>,
    /// The targets whose trees are kept for the guide's lifetime.
    kept: Mutex<Vec<Point>>,
    waypoints: Mutex<Waypoints>,
}

impl Clone for GridGuide {
    fn clone(&self) -> Self {
        GridGuide {
            geometry: self.geometry.clone(),
            min: self.min,
            h: self.h,
            nx: self.nx,
            ny: self.ny,
            blocked: self.blocked.clone(),
            corner_start: self.corner_start.clone(),
            corners: self.corners.clone(),
            lost: self.lost,
            fields: Mutex::new(lock(&self.fields).clone()),
            kept: Mutex::new(lock(&self.kept).clone()),
            waypoints: Mutex::new(lock(&self.waypoints).clone()),
        }
    }
}

/// A lock whose poisoning is ignored: the guarded data are finished values.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl GridGuide {
    /// Rasterises `ws` at [`GRID_CELLS`] on the longer side and at most
    /// [`GRID_MAX_CELLS`] cells; the trees toward the region centroids are
    /// made on their first use.
    pub fn new(ws: &Workspace) -> GridGuide {
        GridGuide::with_cells(ws, GRID_CELLS, GRID_MAX_CELLS)
    }

    /// [`GridGuide::new`], and where that raster blocks more than
    /// `lost_share` of the free area ([`GridGuide::lost_share`]), the
    /// raster at twice its resolution on each side (at most
    /// [`GRID_FINE_MAX_CELLS`] cells) if that blocks less.
    pub fn fitted(ws: &Workspace, lost_share: f64) -> GridGuide {
        let coarse = GridGuide::new(ws);
        if coarse.lost <= lost_share {
            return coarse;
        }
        let fine = GridGuide::with_cells(ws, 2 * GRID_CELLS, GRID_FINE_MAX_CELLS);
        if fine.lost < coarse.lost {
            fine
        } else {
            coarse
        }
    }

    /// Rasterises `ws` at `long_side` cells on its longer side and at most
    /// `max_cells` cells (whichever gives the larger cells).
    pub fn with_cells(ws: &Workspace, long_side: usize, max_cells: usize) -> GridGuide {
        let (w, hh) = (ws.max.x - ws.min.x, ws.max.y - ws.min.y);
        let h = (w.max(hh) / long_side.max(1) as f64)
            .max((w * hh / max_cells.max(1) as f64).sqrt())
            .max(f64::MIN_POSITIVE);
        let nx = ((w / h).ceil() as usize).max(1);
        let ny = ((hh / h).ceil() as usize).max(1);
        let mut g = GridGuide {
            geometry: Geometry::new(ws, Vec::new()),
            min: ws.min,
            h,
            nx,
            ny,
            blocked: vec![false; nx * ny],
            corner_start: Vec::new(),
            corners: Vec::new(),
            lost: 0.0,
            fields: Mutex::new(Vec::new()),
            kept: Mutex::new(ws.regions.iter().map(|r| r.polygon.centroid()).collect()),
            waypoints: Mutex::new(Waypoints::default()),
        };
        let mut outside = 0usize;
        for k in 0..nx * ny {
            let c = g.centre(k);
            if !g.geometry.in_bounds(&c) {
                g.blocked[k] = true;
                outside += 1;
            }
        }
        for o in &ws.obstacles {
            g.block_polygon(&o.vertices);
        }
        // The free area the raster blocks: blocked cells in the bounds less
        // the obstacles' area (traced and generated obstacles do not overlap;
        // where they do, the share only comes out smaller).
        let obstacles: f64 = ws.obstacles.iter().map(|o| o.signed_area().abs()).sum();
        let free = w * hh - obstacles;
        let blocked = (g.blocked.iter().filter(|b| **b).count() - outside) as f64 * h * h;
        g.lost = if free > 0.0 {
            ((blocked - obstacles) / free).clamp(0.0, 1.0)
        } else {
            1.0
        };
        // Free strictly convex corners, bucketed by cell.
        let mut found: Vec<(u32, Point)> = Vec::new();
        for sh in g.geometry.obstacle_shapes() {
            let v = &sh.verts;
            let n = v.len();
            if n < 3 {
                continue;
            }
            for i in 0..n {
                let (u, p, w) = (&v[(i + n - 1) % n], &v[i], &v[(i + 1) % n]);
                if super::predicates::orient(u, p, w) == Ordering::Greater && g.geometry.is_free(p)
                {
                    found.push((g.cell(p) as u32, *p));
                }
            }
        }
        found.sort_by_key(|c| c.0);
        let mut start = vec![0u32; nx * ny + 1];
        for (k, _) in &found {
            start[*k as usize + 1] += 1;
        }
        for k in 0..nx * ny {
            start[k + 1] += start[k];
        }
        g.corner_start = start;
        g.corners = found.into_iter().map(|c| c.1).collect();
        g
    }

    /// The share of the free area that the raster blocks: its blocked
    /// cells' area less the obstacles', over the free area (0 to 1). Where
    /// it is large (dense clutter) the raster has closed passages the
    /// planner can take.
    pub fn lost_share(&self) -> f64 {
        self.lost
    }

    /// The side of the raster's square cells.
    pub fn cell_side(&self) -> f64 {
        self.h
    }

    /// `p` (a pulled waypoint) moved to the free convex corner within a
    /// cell and a half of it that `from` sees and that lies nearest to `p`,
    /// if any: the corner the exact shortest path turns at.
    fn snap(&self, from: &Point, p: Point) -> Point {
        let mut best: Option<(f64, Point)> = None;
        for k in self.around(self.cell(&p), 1) {
            let range = self.corner_start[k] as usize..self.corner_start[k + 1] as usize;
            for v in &self.corners[range] {
                let d = (v - p).norm();
                if d <= 1.5 * self.h
                    && v != from
                    && best.is_none_or(|(b, _)| d < b)
                    && self.geometry.segment_free(from, v)
                {
                    best = Some((d, *v));
                }
            }
        }
        best.map_or(p, |(_, v)| v)
    }

    /// The centre of cell `k`.
    fn centre(&self, k: usize) -> Point {
        let (col, row) = (k % self.nx, k / self.nx);
        Point::new(
            self.min.x + (col as f64 + 0.5) * self.h,
            self.min.y + (row as f64 + 0.5) * self.h,
        )
    }

    /// The cells within `r` cells of cell `c` (a square window, clipped to
    /// the grid), row by row.
    fn around(&self, c: usize, r: i64) -> impl Iterator<Item = usize> + '_ {
        let (col, row) = ((c % self.nx) as i64, (c / self.nx) as i64);
        (row - r..=row + r)
            .flat_map(move |y| (col - r..=col + r).map(move |x| (x, y)))
            .filter(|&(x, y)| x >= 0 && y >= 0 && x < self.nx as i64 && y < self.ny as i64)
            .map(|(x, y)| y as usize * self.nx + x as usize)
    }

    /// The cell holding `p`, clamped to the grid.
    fn cell(&self, p: &Point) -> usize {
        let col = ((p.x - self.min.x) / self.h)
            .floor()
            .clamp(0.0, (self.nx - 1) as f64) as usize;
        let row = ((p.y - self.min.y) / self.h)
            .floor()
            .clamp(0.0, (self.ny - 1) as f64) as usize;
        row * self.nx + col
    }

    /// Marks the cells a polygon's interior meets: those whose centre is
    /// inside it (scanlines through the centres), and those its boundary
    /// passes through or touches.
    fn block_polygon(&mut self, v: &[Point]) {
        let n = v.len();
        if n < 3 {
            return;
        }
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.y), b.max(p.y))
            });
        let row_of = |y: f64| ((y - self.min.y) / self.h - 0.5).ceil().max(0.0) as usize;
        let last = ((hi - self.min.y) / self.h - 0.5).floor();
        let mut xs: Vec<f64> = Vec::new();
        if last >= 0.0 {
            for row in row_of(lo)..=(last as usize).min(self.ny - 1) {
                let y = self.min.y + (row as f64 + 0.5) * self.h;
                xs.clear();
                for i in 0..n {
                    let (p, q) = (&v[i], &v[(i + 1) % n]);
                    if (p.y <= y) != (q.y <= y) {
                        xs.push(p.x + (y - p.y) / (q.y - p.y) * (q.x - p.x));
                    }
                }
                xs.sort_by(f64::total_cmp);
                for pair in xs.chunks_exact(2) {
                    let c0 = ((pair[0] - self.min.x) / self.h - 0.5).ceil().max(0.0);
                    let c1 = ((pair[1] - self.min.x) / self.h - 0.5).floor();
                    if c1 < c0 {
                        continue;
                    }
                    let c1 = (c1 as usize).min(self.nx - 1);
                    for col in c0 as usize..=c1 {
                        self.blocked[row * self.nx + col] = true;
                    }
                }
            }
        }
        for i in 0..n {
            let (p, q) = (v[i], v[(i + 1) % n]);
            let blocked = &mut self.blocked;
            self_cells(self.min, self.h, self.nx, self.ny, &p, &q, &mut |k| {
                blocked[k] = true;
                true
            });
        }
    }

    /// Whether the segment between two points meets only unblocked cells
    /// (then it is free).
    fn clear(&self, a: &Point, b: &Point) -> bool {
        self_cells(self.min, self.h, self.nx, self.ny, a, b, &mut |k| {
            !self.blocked[k]
        })
    }

    /// The tree toward `to`: kept, cached, or made now (and kept or cached).
    fn field_for(&self, to: &Point) -> Arc<Field> {
        let same = |p: &Point| p.x.to_bits() == to.x.to_bits() && p.y.to_bits() == to.y.to_bits();
        if let Some(f) = lock(&self.fields).iter().find(|f| same(&f.target)) {
            return Arc::clone(f);
        }
        let f = Arc::new(self.field(to));
        let keep = lock(&self.kept).iter().any(same);
        let mut fields = lock(&self.fields);
        if !keep {
            let kept = lock(&self.kept);
            let cached: Vec<usize> = (0..fields.len())
                .filter(|&i| !kept.iter().any(|p| p == &fields[i].target))
                .collect();
            if cached.len() >= CACHE {
                fields.remove(cached[0]);
            }
        }
        fields.push(Arc::clone(&f));
        f
    }

    /// Makes and keeps the trees toward `targets`, in parallel.
    pub fn prepare(&mut self, targets: &[Point]) {
        use rayon::prelude::*;
        let made: Vec<Field> = targets.par_iter().map(|t| self.field(t)).collect();
        let mut kept = lock(&self.kept);
        let mut fields = lock(&self.fields);
        for f in made {
            if !kept.contains(&f.target) {
                kept.push(f.target);
            }
            fields.push(Arc::new(f));
        }
    }

    /// Keeps the tree toward `target` for the guide's lifetime (made on first use).
    pub fn add_target(&mut self, target: &Point) {
        let mut kept = lock(&self.kept);
        if !kept.contains(target) {
            kept.push(*target);
        }
    }

    /// Dijkstra from `target` over the unblocked cells (16-connected, see
    /// [`GridGuide::neighbours`]), started from
    /// the cells around the target that see it.
    fn field(&self, target: &Point) -> Field {
        let n = self.nx * self.ny;
        let at_target = n as u32;
        let mut g = vec![f32::INFINITY; n];
        let mut parent = vec![NONE; n];
        // A heap entry: the distance's bits above the cell's index. The
        // distances are finite and non-negative, so their bits order as
        // they do, and entries order as (distance, cell) pairs would.
        let entry = |d: f32, k: usize| (u64::from(d.to_bits()) << 32) | k as u64;
        let mut heap: BinaryHeap<Reverse<u64>> = BinaryHeap::new();
        if self.geometry.is_free(target) {
            let t = self.cell(target);
            for k in self.around(t, 2) {
                let p = self.centre(k);
                if !self.blocked[k] && self.geometry.segment_free(&p, target) {
                    let d = (p - target).norm() as f32;
                    if d < g[k] {
                        g[k] = d;
                        parent[k] = at_target;
                        heap.push(Reverse(entry(d, k)));
                    }
                }
            }
        }
        while let Some(Reverse(e)) = heap.pop() {
            let (d, s) = (f32::from_bits((e >> 32) as u32), (e & 0xffff_ffff) as usize);
            if d > g[s] {
                continue;
            }
            self.neighbours(s, |k, step| {
                let c = d + step;
                if c < g[k] {
                    g[k] = c;
                    parent[k] = s as u32;
                    heap.push(Reverse(entry(c, k)));
                }
            });
        }
        Field {
            target: *target,
            g,
            parent,
            at_target,
        }
    }

    /// Calls `f(k, step)` for the unblocked 16-neighbours `k` of cell `s`
    /// (a diagonal one only when both cells beside the step are unblocked,
    /// a knight's move only when the two cells its segment crosses are).
    fn neighbours(&self, s: usize, mut f: impl FnMut(usize, f32)) {
        let (col, row) = ((s % self.nx) as i64, (s / self.nx) as i64);
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let free = |c: i64, r: i64| {
            c >= 0 && r >= 0 && c < nx && r < ny && !self.blocked[(r * nx + c) as usize]
        };
        let h = self.h as f32;
        for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            if free(col + dc, row + dr) {
                f(((row + dr) * nx + col + dc) as usize, h);
            }
        }
        for (dc, dr) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
            if free(col + dc, row + dr) && free(col + dc, row) && free(col, row + dr) {
                f(
                    ((row + dr) * nx + col + dc) as usize,
                    h * std::f32::consts::SQRT_2,
                );
            }
        }
        // Knight's moves (16-connected): paths at more headings than the
        // eight, 2.7% over the straight line at worst instead of 8%.
        let knight = h * 5f32.sqrt();
        for (dc, dr) in [
            (1i64, 2i64),
            (2, 1),
            (2, -1),
            (1, -2),
            (-1, -2),
            (-2, -1),
            (-2, 1),
            (-1, 2),
        ] {
            // The two cells the step's segment crosses besides its ends.
            let (ac, ar) = if dc.abs() == 2 {
                (dc / 2, 0)
            } else {
                (0, dr / 2)
            };
            let (bc, br) = if dc.abs() == 2 {
                (dc / 2, dr)
            } else {
                (dc, dr / 2)
            };
            if free(col + dc, row + dr) && free(col + ac, row + ar) && free(col + bc, row + br) {
                f(((row + dr) * nx + col + dc) as usize, knight);
            }
        }
    }

    /// The first vertex toward `to` from `from` (see the module docs).
    pub fn next_waypoint(&self, from: &Point, to: &Point) -> Option<Point> {
        let key = Waypoints::key(from, to);
        if let Some(answer) = lock(&self.waypoints).get(&key) {
            return answer;
        }
        let answer = self.next_waypoint_uncached(from, to);
        lock(&self.waypoints).put(key, answer);
        answer
    }

    fn next_waypoint_uncached(&self, from: &Point, to: &Point) -> Option<Point> {
        if !self.geometry.is_free(from) || !self.geometry.is_free(to) {
            return None;
        }
        if from == to || self.geometry.blocker(from, to).is_none() {
            return Some(*to);
        }
        let f = self.field_for(to);
        let c = self.cell(from);
        if !self.blocked[c]
            && f.parent[c] != NONE
            && let Some(p) = self.pull(&f, from, c, to)
        {
            return Some(p);
        }
        // The point sits where its cell's parent is out of its sight (or in
        // a blocked cell beside an obstacle): the best cell around it that
        // it sees, by the path length through it.
        let mut best: Option<(f64, Point)> = None;
        for k in self.around(c, 1) {
            if self.blocked[k] || !f.g[k].is_finite() {
                continue;
            }
            let p = self.centre(k);
            let cost = (p - from).norm() + f64::from(f.g[k]);
            if best.is_none_or(|(b, _)| cost < b) && self.geometry.segment_free(from, &p) {
                best = Some((cost, p));
            }
        }
        best.map(|(_, p)| p)
    }
}

impl GridGuide {
    /// String pulling from `from` (in unblocked cell `c`) along the cells'
    /// parents toward `to`: the farthest parent on the way that `from` sees
    /// through unblocked cells (exponential then binary search along the
    /// chain, taking sight along it to end once lost), or `to` when it sees
    /// the chain's end; `None` when it sees not even the first.
    fn pull(&self, f: &Field, from: &Point, c: usize, to: &Point) -> Option<Point> {
        CHAIN.with(|chain| {
            let mut chain = chain.borrow_mut();
            chain.clear();
            let mut k = f.parent[c];
            // The chain is a shortest-path tree's: it ends at the target.
            while k != f.at_target && k != NONE && chain.len() <= f.parent.len() {
                chain.push(k);
                k = f.parent[k as usize];
            }
            let sees = |i: usize| {
                if i == chain.len() {
                    // The caller answered `to` already when it is in sight.
                    false
                } else {
                    self.clear(from, &self.centre(chain[i] as usize))
                }
            };
            let last = chain.len(); // index `last` stands for the target
            if !sees(0) {
                return None;
            }
            // Largest i in [0, last] seen: gallop, then bisect.
            let (mut lo, mut step) = (0usize, 1usize);
            let mut hi = loop {
                let i = (lo + step).min(last);
                if i == lo {
                    break None;
                }
                if sees(i) {
                    lo = i;
                    step *= 2;
                } else {
                    break Some(i);
                }
            };
            while let Some(h) = hi {
                if h - lo <= 1 {
                    break;
                }
                let mid = lo + (h - lo) / 2;
                if sees(mid) {
                    lo = mid;
                } else {
                    hi = Some(mid);
                }
            }
            Some(if lo == last {
                *to
            } else {
                self.snap(from, self.centre(chain[lo] as usize))
            })
        })
    }
}

thread_local! {
    /// The parents walked by [`GridGuide::pull`], reused between queries.
    static CHAIN: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Visits every cell whose closed square the segment `[a, b]` meets (the
/// grid of `nx x ny` cells of side `h` from `min`; a margin of 1e-9 cells
/// takes in the cells it passes within rounding of); stops, returning
/// false, when `f` does.
fn self_cells(
    min: Point,
    h: f64,
    nx: usize,
    ny: usize,
    a: &Point,
    b: &Point,
    f: &mut dyn FnMut(usize) -> bool,
) -> bool {
    const EPS: f64 = 1e-9;
    let (x0, x1) = ((a.x - min.x) / h, (b.x - min.x) / h);
    let (y0, y1) = ((a.y - min.y) / h, (b.y - min.y) / h);
    // The cells `i` whose closed interval [i, i + 1] meets [lo, hi].
    let span = |lo: f64, hi: f64, n: usize| {
        let first = (lo - EPS).floor().max(0.0);
        let last = (hi + EPS).floor().min(n as f64 - 1.0);
        (first as i64, last as i64)
    };
    let (cx0, cx1) = (x0.min(x1), x0.max(x1));
    let (c_first, c_last) = span(cx0, cx1, nx);
    for c in c_first..=c_last {
        // The part of the segment over column c, and its rows.
        let (s0, s1) = (cx0.max(c as f64), cx1.min(c as f64 + 1.0));
        let (ya, yb) = if x1 == x0 {
            (y0.min(y1), y0.max(y1))
        } else {
            let y_at = |x: f64| y0 + (y1 - y0) * (x - x0) / (x1 - x0);
            let (u, v) = (y_at(s0.max(cx0)), y_at(s1.min(cx1)));
            (u.min(v), u.max(v))
        };
        let (r_first, r_last) = span(ya, yb, ny);
        for r in r_first..=r_last {
            if !f(r as usize * nx + c as usize) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::Polygon;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon::from_coords(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    }

    fn ws(obstacles: Vec<Polygon>) -> Workspace {
        Workspace {
            min: Point::new(0.0, 0.0),
            max: Point::new(1.0, 1.0),
            start: Point::new(0.05, 0.05),
            obstacles,
            regions: Vec::new(),
        }
    }

    /// `auto` takes the graph up to [`AutoLimits::DEFAULT`]'s corners and
    /// the grid above; `graph` and `grid` take theirs whatever the map; each
    /// answers as the guide it chose does.
    #[test]
    fn auto_takes_the_graph_on_small_maps_and_the_grid_on_large_ones() {
        // `k` x `k` small squares: 4 k^2 free convex corners.
        let squares = |k: usize| {
            let h = 1.0 / k as f64;
            let mut out = Vec::new();
            for i in 0..k {
                for j in 0..k {
                    let (x, y) = (i as f64 * h, j as f64 * h);
                    out.push(square(x + 0.3 * h, y + 0.3 * h, x + 0.6 * h, y + 0.6 * h));
                }
            }
            ws(out)
        };
        let targets = [Point::new(0.95, 0.95)];
        let small = squares(20); // 1,600 corners
        let large = squares(26); // 2,704 corners
        let limit = AutoLimits::DEFAULT.graph_corners;
        assert!((4 * 20 * 20..4 * 26 * 26).contains(&limit));
        let mode = |w: &Workspace, m: GuideMode| Guide::with_targets(w, m, &targets).mode();
        assert_eq!(mode(&small, GuideMode::Auto), GuideMode::Graph);
        assert_eq!(mode(&large, GuideMode::Auto), GuideMode::Grid);
        assert_eq!(mode(&large, GuideMode::Graph), GuideMode::Graph);
        assert_eq!(mode(&small, GuideMode::Grid), GuideMode::Grid);
        let (from, to) = (Point::new(0.01, 0.02), targets[0]);
        for (w, chosen) in [(&small, GuideMode::Graph), (&large, GuideMode::Grid)] {
            let auto = Guide::with_targets(w, GuideMode::Auto, &targets);
            let same = Guide::with_targets(w, chosen, &targets);
            let wp = auto.next_waypoint(&from, &to);
            assert!(wp.is_some(), "{chosen:?}: a waypoint");
            assert_eq!(wp, same.next_waypoint(&from, &to));
        }
        assert_eq!(GuideMode::default(), GuideMode::Auto);
        assert!(GuideMode::Auto.is_default() && !GuideMode::Graph.is_default());
    }

    /// Under its limits, `auto` falls back from the grid to the graph where
    /// the raster closes more than the limit's share of the free space and
    /// the graph is affordable, and only then.
    #[test]
    fn auto_falls_back_to_the_graph_where_the_raster_closes_the_free_space() {
        let w = ws(vec![square(0.3, 0.2, 0.5, 0.7), square(0.6, 0.5, 0.8, 0.9)]);
        let targets = [Point::new(0.9, 0.1)];
        let lost = GridGuide::new(&w).lost_share();
        assert!(lost > 0.0 && lost < 0.05, "two boxes: {lost}");
        let limits = |lost_share: f64, fallback_corners: usize| AutoLimits {
            graph_corners: 4, // the boxes have 8 corners: never the graph at first
            lost_share,
            fallback_corners,
        };
        let mode = |l: AutoLimits| Guide::auto(&w, &targets, &l).mode();
        assert_eq!(mode(limits(0.5, 100)), GuideMode::Grid, "little lost");
        // Even the finer raster loses more than a tenth of the coarse
        // one's share (about half of it: cells of half the side).
        assert_eq!(
            mode(limits(lost / 10.0, 100)),
            GuideMode::Graph,
            "too much lost"
        );
        assert_eq!(
            mode(limits(lost / 10.0, 7)),
            GuideMode::Grid,
            "graph too big"
        );
        let a = AutoLimits::DEFAULT;
        assert!(a.graph_corners < a.fallback_corners && a.lost_share < 1.0);
    }

    /// The raster of dense clutter blocks far more of the free area than
    /// that of a few walls (the share `auto` reads).
    #[test]
    fn the_raster_of_clutter_blocks_more_of_the_free_space() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // One small square (about a raster cell) at random in each cell of
        // a 90 x 90 lattice: none overlap.
        let (k, s) = (90, 0.003);
        let h = 1.0 / k as f64;
        let mut clutter = Vec::new();
        for i in 0..k {
            for j in 0..k {
                let x = i as f64 * h + rng.random::<f64>() * (h - s);
                let y = j as f64 * h + rng.random::<f64>() * (h - s);
                clutter.push(square(x, y, x + s, y + s));
            }
        }
        let walls = vec![square(0.2, 0.0, 0.25, 0.8), square(0.6, 0.2, 0.65, 1.0)];
        let (clutter, walls) = (ws(clutter), ws(walls));
        let (c, r) = (
            GridGuide::new(&clutter).lost_share(),
            GridGuide::new(&walls).lost_share(),
        );
        assert!(c > 0.15 && r < 0.05, "clutter {c}, walls {r}");
        // Past the limit the guide rasterises again at half the cell side,
        // which closes less; below it, the raster stays.
        let limit = AutoLimits::DEFAULT.lost_share;
        let (coarse, fine) = (GridGuide::new(&clutter), GridGuide::fitted(&clutter, limit));
        assert_eq!(fine.cell_side(), coarse.cell_side() / 2.0);
        assert!(
            fine.lost_share() < c / 1.5,
            "fine {}, coarse {c}",
            fine.lost_share()
        );
        // (Each side rounds up to whole cells.)
        assert!(fine.nx * fine.ny <= GRID_FINE_MAX_CELLS + fine.nx + fine.ny);
        let kept = GridGuide::fitted(&walls, limit);
        assert_eq!(kept.cell_side(), GridGuide::new(&walls).cell_side());
        assert_eq!(kept.lost_share(), r);
    }

    /// A lazy guide is not built until asked, then answers as one built at
    /// once, targets added before it was built included.
    #[test]
    fn a_lazy_guide_is_built_on_its_first_question_and_answers_the_same() {
        let w = ws(vec![square(0.3, 0.2, 0.5, 0.7), square(0.6, 0.5, 0.8, 0.9)]);
        let first = [Point::new(0.9, 0.1)];
        let root = Point::new(0.55, 0.95);
        for mode in [GuideMode::Graph, GuideMode::Grid] {
            let mut lazy = LazyGuide::new(&w, mode, &first);
            lazy.add_target(&root);
            assert!(lazy.built().is_none(), "{mode:?}: built before a question");
            let mut now = Guide::with_targets(&w, mode, &first);
            now.add_target(&root);
            for from in [Point::new(0.1, 0.5), Point::new(0.95, 0.5)] {
                for to in [first[0], root] {
                    assert_eq!(
                        lazy.get().next_waypoint(&from, &to),
                        now.next_waypoint(&from, &to)
                    );
                }
            }
            assert!(lazy.built().is_some());
            let built = LazyGuide::new(&w, mode, &first).build();
            assert!(built.built().is_some(), "{mode:?}: `build` builds");
        }
    }

    /// A line through unblocked cells is free: random segments the grid
    /// calls clear never meet an obstacle (the raster is conservative).
    #[test]
    fn clear_segments_are_free() {
        use rand::{Rng, SeedableRng};
        let w = ws(vec![
            square(0.3, 0.2, 0.5, 0.7),
            Polygon::from_coords(&[[0.6, 0.1], [0.9, 0.3], [0.7, 0.5]]),
        ]);
        let g = GridGuide::new(&w);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut clear = 0;
        for _ in 0..20_000 {
            let a = Point::new(rng.random(), rng.random());
            let b = Point::new(rng.random(), rng.random());
            if g.clear(&a, &b) {
                clear += 1;
                assert!(g.geometry.segment_free(&a, &b), "{a:?} {b:?}");
            }
        }
        assert!(clear > 2_000, "{clear}");
        // Axis-aligned and cell-boundary segments too.
        let h = g.h;
        for k in 0..200 {
            let y = k as f64 * h;
            let (a, b) = (Point::new(0.0, y), Point::new(1.0, y));
            if g.clear(&a, &b) {
                assert!(g.geometry.segment_free(&a, &b), "y {y}");
            }
            let (a, b) = (Point::new(y, 0.0), Point::new(y, 1.0));
            if g.clear(&a, &b) {
                assert!(g.geometry.segment_free(&a, &b), "x {y}");
            }
        }
    }

    /// Around a wall, the grid's waypoint is near the exact one (the
    /// wall's corner), on the same side, and in sight.
    #[test]
    fn the_waypoint_around_a_wall_is_beside_its_corner() {
        // A wall with a gap below it (obstacles that merely touch the
        // bounds leave a passage of zero width along them, which the
        // exact graph takes and the grid does not).
        let w = ws(vec![square(0.45, 0.1, 0.55, 0.95)]);
        let grid = GridGuide::new(&w);
        let graph = VisibilityGraph::new(&w);
        let (from, to) = (Point::new(0.2, 0.3), Point::new(0.8, 0.3));
        let exact = graph.next_waypoint(&from, &to).expect("graph path");
        let near = grid.next_waypoint(&from, &to).expect("grid path");
        assert!((exact - Point::new(0.45, 0.1)).norm() < 1e-9, "{exact:?}");
        assert!(
            (near - exact).norm() < 3.0 * grid.h,
            "{near:?} vs {exact:?}"
        );
        assert!(near.y <= 0.1, "{near:?}");
        assert!(grid.geometry.segment_free(&from, &near));
        // In sight: the target itself; walled off: none.
        assert_eq!(
            grid.next_waypoint(&from, &Point::new(0.2, 0.9)),
            Some(Point::new(0.2, 0.9))
        );
        let boxed = ws(vec![square(0.6, 0.0, 0.65, 1.0)]);
        let g = GridGuide::new(&boxed);
        assert_eq!(g.next_waypoint(&from, &Point::new(0.8, 0.5)), None);
    }

    /// Following waypoints from a point reaches the target along a path
    /// not much longer than the exact shortest path.
    #[test]
    fn following_the_grid_guide_is_nearly_shortest() {
        let w = ws(vec![
            square(0.2, 0.05, 0.25, 0.7),
            square(0.45, 0.3, 0.5, 0.95),
            square(0.7, 0.05, 0.75, 0.7),
        ]);
        let grid = GridGuide::new(&w);
        let graph = VisibilityGraph::new(&w);
        let (from, to) = (Point::new(0.1, 0.1), Point::new(0.9, 0.1));
        let exact = VisibilityGraph::path_length(&graph.shortest_path(&from, &to).expect("path"));
        let mut path = vec![from];
        let mut at = from;
        for _ in 0..100 {
            let next = grid.next_waypoint(&at, &to).expect("waypoint");
            assert!(grid.geometry.segment_free(&at, &next));
            path.push(next);
            if next == to {
                break;
            }
            at = next;
        }
        assert_eq!(path.last(), Some(&to));
        let len = VisibilityGraph::path_length(&path);
        assert!(len <= exact * 1.05, "{len} against {exact}");
    }
}
