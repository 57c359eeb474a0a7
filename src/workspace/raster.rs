//! Rasterisation of a workspace into `n x n` cells (the networks' input and
//! the PNG renderer's canvas).
//!
//! # Cell convention (image order)
//!
//! Cell `(row, col)`, both in `0..n`: **row 0 is the top** (largest y), rows
//! go down; **column 0 is the left** (smallest x). Cells are stored
//! row-major (`cells[row * n + col]`), as an image is. Cell `(row, col)`
//! covers `x` in `[min.x + col dx, min.x + (col + 1) dx]` and `y` in
//! `[max.y - (row + 1) dy, max.y - row dy]` with `dx = width / n`,
//! `dy = height / n`.
//!
//! A cell's class is that of its centre: [`Cell::Obstacle`] when the centre
//! is in an obstacle's interior, else [`Cell::Region`] when it is in a
//! (closed) region, else [`Cell::Free`]. For the generator's workspaces at
//! `n = 200` this reproduces its grid exactly.
//!
//! # Scanlines, exact near edges
//!
//! Each polygon is painted row by row: its edges are sorted into the rows
//! whose centre line they cross or touch, and along a row the centres
//! between two crossings of the line take their class from the number of
//! crossings to their right (the rule of [`Polygon::locate`]: half-open in
//! `y`). The cost is the polygon's edges times the rows each spans plus the
//! cells of its box, not cells times vertices, so a map-wide traced
//! polygon rasterises in one pass. A centre within a tolerance of a
//! crossing, or of an edge lying on or ending on its line (`1e-9` times the
//! largest coordinate: a million times the rounding of a crossing's `x`), is
//! decided by exact orientations over that row's edges, exactly as
//! [`Polygon::locate`] decides it. The raster is therefore identical to
//! classifying every centre with [`Workspace::is_free`] and
//! [`Workspace::region_at`].

use super::predicates::orient;
use super::{Point, Polygon, Workspace};
use std::cmp::Ordering;
use std::ops::Range;

/// The class of one cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cell {
    /// Free, unlabeled.
    Free,
    /// Inside an obstacle.
    Obstacle,
    /// Inside region `i` (index into `Workspace::regions`).
    Region(usize),
}

/// An `n x n` grid of cell classes over the workspace bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    /// Cells per side.
    pub n: usize,
    /// Lower-left corner of the bounds.
    pub min: Point,
    /// Upper-right corner of the bounds.
    pub max: Point,
    /// Row-major classes, row 0 at the top (see the module docs).
    pub cells: Vec<Cell>,
}

impl Raster {
    /// The class of cell `(row, col)`, `None` outside the grid.
    pub fn get(&self, row: usize, col: usize) -> Option<Cell> {
        if row < self.n && col < self.n {
            self.cells.get(row * self.n + col).copied()
        } else {
            None
        }
    }

    /// The centre of cell `(row, col)`.
    pub fn center(&self, row: usize, col: usize) -> Point {
        let dx = (self.max.x - self.min.x) / self.n as f64;
        let dy = (self.max.y - self.min.y) / self.n as f64;
        Point::new(
            self.min.x + (col as f64 + 0.5) * dx,
            self.max.y - (row as f64 + 0.5) * dy,
        )
    }

    /// The cell `(row, col)` containing `p` (points on the upper or right
    /// bounds go to the last cell), `None` outside the bounds.
    pub fn cell_of(&self, p: &Point) -> Option<(usize, usize)> {
        if self.n == 0
            || !(self.min.x <= p.x && p.x <= self.max.x && self.min.y <= p.y && p.y <= self.max.y)
        {
            return None;
        }
        let fx = (p.x - self.min.x) / (self.max.x - self.min.x) * self.n as f64;
        let fy = (self.max.y - p.y) / (self.max.y - self.min.y) * self.n as f64;
        let col = (fx.floor() as usize).min(self.n - 1);
        let row = (fy.floor() as usize).min(self.n - 1);
        Some((row, col))
    }

    /// Number of cells of each class: `(free, obstacle, region)`.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for cell in &self.cells {
            match cell {
                Cell::Free => c.0 += 1,
                Cell::Obstacle => c.1 += 1,
                Cell::Region(_) => c.2 += 1,
            }
        }
        c
    }
}

/// Centres nearer than `TOL` times the largest coordinate to a crossing
/// (or to an edge on their line) are decided exactly.
const TOL: f64 = 1e-9;

/// One row's view of a polygon: the `x` of the crossings of the centre line
/// (sorted), and the edges that cross or touch it.
#[derive(Default)]
struct Row {
    crossings: Vec<f64>,
    /// `[x0, x1]` of the edges lying on the line or ending on it.
    touches: Vec<(f64, f64)>,
    edges: Vec<usize>,
}

/// The grid being painted: its centres' coordinates and the tolerance.
struct Frame<'a> {
    raster: &'a Raster,
    /// `x` of each column's centres.
    xs: &'a [f64],
    /// `y` of each row's centres.
    ys: &'a [f64],
    tol: f64,
}

/// One polygon being painted: which centres it contains (its interior, or
/// the closed polygon when `closed`) and the class it gives them.
struct Brush<'a> {
    poly: &'a Polygon,
    closed: bool,
    class: Cell,
}

/// Paints the free cells whose centre `poly` contains (its interior, or
/// the closed polygon when `closed`) with `class`: by scanlines, or centre
/// by centre where the grid or the polygon is degenerate.
fn paint(poly: &Polygon, closed: bool, class: Cell, frame: &Frame<'_>, cells: &mut [Cell]) {
    let m = poly.vertices.len();
    if m == 0 || frame.raster.n == 0 {
        return;
    }
    let brush = Brush {
        poly,
        closed,
        class,
    };
    match frame.spacing() {
        Some((dx, dy)) if m >= 3 => brush.paint_rows(frame, dx, dy, cells),
        _ => brush.paint_each_centre(frame, cells),
    }
}

impl Frame<'_> {
    /// The cells' size `(dx, dy)`, `None` when the grid is degenerate (not
    /// both positive and finite).
    fn spacing(&self) -> Option<(f64, f64)> {
        let r = self.raster;
        let dx = (r.max.x - r.min.x) / r.n as f64;
        let dy = (r.max.y - r.min.y) / r.n as f64;
        (dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()).then_some((dx, dy))
    }

    /// The rows whose centre `y` lies in `[lo, hi]` (a superset, clamped).
    fn rows_within(&self, lo: f64, hi: f64, dy: f64) -> Range<usize> {
        let max_y = self.raster.max.y;
        centres_within(max_y - hi, max_y - lo, dy, self.raster.n)
    }

    /// The columns whose centre `x` lies in `[lo, hi]` (a superset, clamped).
    fn cols_within(&self, lo: f64, hi: f64, dx: f64) -> Range<usize> {
        let min_x = self.raster.min.x;
        centres_within(lo - min_x, hi - min_x, dx, self.raster.n)
    }
}

/// The indices `k` in `0..n` of the centres at `(k + 0.5) d` that may lie
/// in `[from, to]` (offsets from the grid's first edge), with a margin of
/// one on each side.
fn centres_within(from: f64, to: f64, d: f64, n: usize) -> Range<usize> {
    let first = (from / d - 0.5).floor() - 1.0;
    let last = (to / d - 0.5).ceil() + 1.0;
    let first = first.max(0.0) as usize;
    let last = last.min(n as f64 - 1.0);
    if last < 0.0 || first as f64 > last {
        0..0
    } else {
        first..last as usize + 1
    }
}

impl Brush<'_> {
    /// Whether a centre located at `loc` takes the brush's class.
    fn contains(&self, loc: super::Location) -> bool {
        match loc {
            super::Location::Inside => true,
            super::Location::Boundary => self.closed,
            super::Location::Outside => false,
        }
    }

    /// Degenerate grid or polygon: every free centre in the polygon's box
    /// (widened by the tolerance), located exactly.
    fn paint_each_centre(&self, frame: &Frame<'_>, cells: &mut [Cell]) {
        let (n, tol) = (frame.raster.n, frame.tol);
        let bb = self.poly.aabb();
        for (row, &y) in frame.ys.iter().enumerate() {
            for (col, &x) in frame.xs.iter().enumerate() {
                let k = row * n + col;
                let c = Point::new(x, y);
                if cells[k] == Cell::Free
                    && bb.min.x - tol <= c.x
                    && c.x <= bb.max.x + tol
                    && bb.min.y - tol <= c.y
                    && c.y <= bb.max.y + tol
                    && self.contains(self.poly.locate(&c))
                {
                    cells[k] = self.class;
                }
            }
        }
    }

    /// By scanlines: the polygon's edges sorted into rows, then each row
    /// that an edge reaches painted across the columns of the polygon's box.
    fn paint_rows(&self, frame: &Frame<'_>, dx: f64, dy: f64, cells: &mut [Cell]) {
        let bb = self.poly.aabb();
        let cols = frame.cols_within(bb.min.x - frame.tol, bb.max.x + frame.tol, dx);
        let by_row = self.edges_by_row(frame, dy);
        let mut row_data = Row::default();
        for group in by_row.chunk_by(|a, b| a.0 == b.0) {
            let row = group[0].0;
            row_data.read(
                &self.poly.vertices,
                group.iter().map(|&(_, i)| i),
                frame.ys[row],
            );
            row_data.paint(self, frame, row, cols.clone(), cells);
        }
    }

    /// Each edge `i` (from vertex `i` to the next) in the rows whose centre
    /// line it crosses or touches, as `(row, i)` sorted.
    fn edges_by_row(&self, frame: &Frame<'_>, dy: f64) -> Vec<(usize, usize)> {
        let v = &self.poly.vertices;
        let m = v.len();
        let mut by_row: Vec<(usize, usize)> = Vec::with_capacity(2 * m);
        for i in 0..m {
            let (a, b) = (&v[i], &v[(i + 1) % m]);
            let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
            for row in frame.rows_within(lo, hi, dy) {
                let y = frame.ys[row];
                if (a.y > y) != (b.y > y) || (lo <= y && y <= hi) {
                    by_row.push((row, i));
                }
            }
        }
        by_row.sort_unstable();
        by_row
    }
}

impl Row {
    /// Reads the row whose centre line is at `y` from the polygon `v`'s
    /// `edges` that cross or touch it: the crossings' `x` (sorted), and the
    /// spans of the edges on the line or ending on it.
    fn read(&mut self, v: &[Point], edges: impl Iterator<Item = usize>, y: f64) {
        let m = v.len();
        self.crossings.clear();
        self.touches.clear();
        self.edges.clear();
        for i in edges {
            let (a, b) = (&v[i], &v[(i + 1) % m]);
            self.edges.push(i);
            if (a.y > y) != (b.y > y) {
                self.crossings
                    .push(a.x + (y - a.y) * ((b.x - a.x) / (b.y - a.y)));
            } else if a.y == y && b.y == y {
                self.touches.push((a.x.min(b.x), a.x.max(b.x)));
            } else {
                let x = if a.y == y { a.x } else { b.x };
                self.touches.push((x, x));
            }
        }
        self.crossings.sort_by(f64::total_cmp);
    }

    /// Paints the free centres of row `row`, columns `cols`, that the brush
    /// contains, counting the crossings left of each centre on the way.
    fn paint(
        &self,
        brush: &Brush<'_>,
        frame: &Frame<'_>,
        row: usize,
        cols: Range<usize>,
        cells: &mut [Cell],
    ) {
        let (n, y) = (frame.raster.n, frame.ys[row]);
        let total = self.crossings.len();
        let mut left = 0; // crossings at or left of the centre
        for col in cols {
            let cell = row * n + col;
            let x = frame.xs[col];
            while left < total && self.crossings[left] <= x {
                left += 1;
            }
            if cells[cell] != Cell::Free {
                continue;
            }
            let loc = self.locate(&brush.poly.vertices, &Point::new(x, y), left, frame.tol);
            if brush.contains(loc) {
                cells[cell] = brush.class;
            }
        }
    }

    /// Where the centre `p` of this row lies, `left` crossings being at or
    /// left of it: by the parity of the crossings to its right, or exactly
    /// ([`exact`]) within `tol` of a crossing or of an edge on the line.
    fn locate(&self, v: &[Point], p: &Point, left: usize, tol: f64) -> super::Location {
        let (x, total) = (p.x, self.crossings.len());
        let near = (left > 0 && x - self.crossings[left - 1] <= tol)
            || (left < total && self.crossings[left] - x <= tol)
            || self
                .touches
                .iter()
                .any(|&(x0, x1)| x0 - tol <= x && x <= x1 + tol);
        if near {
            exact(v, &self.edges, p)
        } else if (total - left) % 2 == 1 {
            super::Location::Inside
        } else {
            super::Location::Outside
        }
    }
}

/// [`Polygon::locate`] of `p` over the edges `edges` of the polygon `v`:
/// every edge that can hold `p` or cross its rightward ray (those crossing
/// or touching `p`'s horizontal line).
fn exact(v: &[Point], edges: &[usize], p: &Point) -> super::Location {
    let m = v.len();
    let mut inside = false;
    for &i in edges {
        let (a, b) = (&v[i], &v[(i + 1) % m]);
        let o = orient(a, b, p);
        let in_box = a.x.min(b.x) <= p.x
            && p.x <= a.x.max(b.x)
            && a.y.min(b.y) <= p.y
            && p.y <= a.y.max(b.y);
        if o == Ordering::Equal && in_box {
            return super::Location::Boundary;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let right = if b.y > a.y {
                o == Ordering::Greater
            } else {
                o == Ordering::Less
            };
            if right {
                inside = !inside;
            }
        }
    }
    if inside {
        super::Location::Inside
    } else {
        super::Location::Outside
    }
}

/// Rasterises `ws` at `n x n` cells over its bounds (see the module docs for
/// the convention and the method).
pub fn rasterize(ws: &Workspace, n: usize) -> Raster {
    rasterize_in(ws, n, ws.min, ws.max)
}

/// Rasterises `ws` at `n x n` cells over the rectangle `min`..`max` (the
/// networks' square frame, [`crate::nn::encode::frame`]): cells whose
/// centre lies outside the workspace's bounds are [`Cell::Obstacle`].
pub fn rasterize_in(ws: &Workspace, n: usize, min: Point, max: Point) -> Raster {
    let mut raster = Raster {
        n,
        min,
        max,
        cells: Vec::new(),
    };
    // Cell centres, exactly as `Raster::center` computes them.
    let xs: Vec<f64> = (0..n).map(|col| raster.center(0, col).x).collect();
    let ys: Vec<f64> = (0..n).map(|row| raster.center(row, 0).y).collect();
    let mut scale = ws
        .min
        .x
        .abs()
        .max(ws.min.y.abs())
        .max(ws.max.x.abs())
        .max(ws.max.y.abs())
        .max(min.x.abs().max(min.y.abs()))
        .max(max.x.abs().max(max.y.abs()));
    for p in ws
        .obstacles
        .iter()
        .chain(ws.regions.iter().map(|r| &r.polygon))
        .flat_map(|p| &p.vertices)
    {
        scale = scale.max(p.x.abs()).max(p.y.abs());
    }
    let tol = TOL * scale.max(f64::MIN_POSITIVE);
    // Centres outside the bounds (in a frame larger than the bounds, or with
    // degenerate bounds) are not free.
    let mut cells: Vec<Cell> = (0..n * n)
        .map(|k| {
            if ws.in_bounds(&Point::new(xs[k % n], ys[k / n])) {
                Cell::Free
            } else {
                Cell::Obstacle
            }
        })
        .collect();
    let frame = Frame {
        raster: &raster,
        xs: &xs,
        ys: &ys,
        tol,
    };
    // Obstacles first, then regions in order: the first class wins.
    for o in &ws.obstacles {
        paint(o, false, Cell::Obstacle, &frame, &mut cells);
    }
    for (i, r) in ws.regions.iter().enumerate() {
        paint(&r.polygon, true, Cell::Region(i), &frame, &mut cells);
    }
    raster.cells = cells;
    raster
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::generate::random_workspace;
    use crate::workspace::{Geometry, Region};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::time::Instant;

    /// The classification by the exact predicates, centre by centre: the
    /// rasteriser before parry2d, verbatim.
    fn exact_raster(ws: &Workspace, n: usize) -> Raster {
        let mut r = Raster {
            n,
            min: ws.min,
            max: ws.max,
            cells: Vec::with_capacity(n * n),
        };
        let geo = Geometry::new(ws, Vec::new());
        for row in 0..n {
            for col in 0..n {
                let c = r.center(row, col);
                r.cells.push(if !geo.is_free(&c) {
                    Cell::Obstacle
                } else if let Some(i) = geo.region_at(&c) {
                    Cell::Region(i)
                } else {
                    Cell::Free
                });
            }
        }
        r
    }

    /// Distance from `p` to the segment `[a, b]`, in `f64`.
    fn seg_dist(a: &Point, b: &Point, p: &Point) -> f64 {
        let (ab, ap) = (b - a, p - a);
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            (ap.dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (ap - ab * t).norm()
    }

    /// Whether `p` is within `eps` of an edge of any obstacle or region.
    fn near_edge(ws: &Workspace, p: &Point, eps: f64) -> bool {
        let polys = ws
            .obstacles
            .iter()
            .chain(ws.regions.iter().map(|r| &r.polygon));
        polys.into_iter().any(|poly| {
            let v = &poly.vertices;
            (0..v.len()).any(|i| seg_dist(&v[i], &v[(i + 1) % v.len()], p) < eps)
        })
    }

    /// A random star-shaped (simple, generally non-convex) polygon.
    fn star(rng: &mut ChaCha8Rng) -> Polygon {
        let c = Point::new(rng.random_range(0.2..0.8), rng.random_range(0.2..0.8));
        let r = rng.random_range(0.05..0.2);
        let m = rng.random_range(3..12);
        let mut angles: Vec<f64> = (0..m)
            .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        Polygon {
            vertices: angles
                .iter()
                .map(|&a| {
                    let ri = r * rng.random_range(0.3..1.0);
                    Point::new(c.x + ri * a.cos(), c.y + ri * a.sin())
                })
                .collect(),
        }
    }

    /// A generated workspace plus a star obstacle and a star region (which
    /// may overlap anything: the raster's priorities still apply).
    fn workspace(seed: u64) -> Workspace {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ws = random_workspace(&mut rng);
        ws.obstacles.push(star(&mut rng));
        let polygon = star(&mut rng);
        ws.regions.push(Region {
            label: "s".into(),
            polygon,
        });
        ws
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

        /// The scanline raster agrees with the exact predicates at every
        /// cell centre not within 1e-5 of a polygon edge.
        #[test]
        fn scanline_raster_matches_exact_predicates(seed in any::<u64>(), n in 1usize..=200) {
            let ws = workspace(seed);
            let r = rasterize(&ws, n);
            prop_assert_eq!(r.cells.len(), n * n);
            for row in 0..n {
                for col in 0..n {
                    let c = r.center(row, col);
                    if near_edge(&ws, &c, 1e-5) {
                        continue;
                    }
                    let want = if !ws.is_free(&c) {
                        Cell::Obstacle
                    } else if let Some(i) = ws.region_at(&c) {
                        Cell::Region(i)
                    } else {
                        Cell::Free
                    };
                    prop_assert_eq!(r.get(row, col), Some(want), "cell ({}, {})", row, col);
                }
            }
        }
    }

    /// Even centres exactly on edges (at `n = 100` the generator's grid lines
    /// `k / 200` pass through centres) agree, thanks to the exact fallback.
    #[test]
    fn centres_on_edges_are_exact() {
        for seed in 0..20 {
            let ws = workspace(seed);
            for n in [50, 100, 199, 200] {
                let r = rasterize(&ws, n);
                let on_edge = (0..n * n)
                    .filter(|k| near_edge(&ws, &r.center(k / n, k % n), 1e-12))
                    .count();
                if n == 100 {
                    assert!(on_edge > 0, "seed {seed}: no centre on an edge");
                }
                assert_eq!(r, exact_raster(&ws, n), "seed {seed}, n {n}");
            }
        }
    }

    /// Odd inputs: empty grid, degenerate bounds, degenerate polygons.
    #[test]
    fn degenerate_inputs() {
        let mut ws = workspace(7);
        assert_eq!(rasterize(&ws, 0).cells, Vec::new());
        ws.obstacles.push(Polygon { vertices: vec![] });
        ws.obstacles
            .push(Polygon::from_coords(&[[0.3, 0.3], [0.6, 0.6]]));
        let first = ws.regions[0].polygon.vertices[0];
        ws.regions[0].polygon.vertices.push(first);
        assert_eq!(rasterize(&ws, 37), exact_raster(&ws, 37));
        ws.max.x = ws.min.x;
        assert_eq!(rasterize(&ws, 9), exact_raster(&ws, 9));
    }

    /// `rasterize(ws, 200)` against the exact per-centre classification
    /// (`cargo test --lib raster_timing -- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn raster_timing() {
        let wss: Vec<Workspace> = (0..20)
            .map(|s| random_workspace(&mut ChaCha8Rng::seed_from_u64(s)))
            .collect();
        let t = Instant::now();
        let a: Vec<Raster> = wss.iter().map(|ws| exact_raster(ws, 200)).collect();
        let exact = t.elapsed() / 20;
        let t = Instant::now();
        let b: Vec<Raster> = wss.iter().map(|ws| rasterize(ws, 200)).collect();
        let scan = t.elapsed() / 20;
        assert_eq!(a, b);
        println!("rasterize(ws, 200): exact per centre {exact:?}, scanlines {scan:?}");
    }
}
