//! The broad phase: uniform grids of `f64` cells over polygon edges and
//! boxes, so that a segment or point query looks only at what lies near it.
//! The exact predicates of [`super::predicates`] stay the narrow phase, so
//! every decision is exactly the one a scan of everything would make.
//!
//! Why this is exact: a cell index is a **monotone** function of a
//! coordinate (`floor((x - x0) * scale)`, clamped), and both an edge and a
//! query segment are registered in a superset of the cells that contain one
//! of their points (by that same function). A point common to both then has
//! one cell, which both sets contain. Boxes are registered in every cell of
//! their index range, so a point inside a box finds it in its own cell.
//!
//! A segment's cells are found column by column along its major axis, the
//! other coordinate's range in each column widened by a margin far above the
//! rounding of the line's equation (slopes are at most 1 along the major
//! axis), so no cell a point of the segment lies in is missed.

use super::{Aabb, Point};

/// A uniform grid of `nx x ny` cells over a box.
#[derive(Clone, Debug)]
pub(crate) struct CellGrid {
    x0: f64,
    y0: f64,
    /// Cells per unit length.
    sx: f64,
    sy: f64,
    /// Cell sizes.
    cw: f64,
    ch: f64,
    pub(crate) nx: usize,
    pub(crate) ny: usize,
}

impl CellGrid {
    /// About `cells` cells (at least one) over the box `[min, max]`, square-ish.
    pub(crate) fn new(min: Point, max: Point, cells: usize) -> CellGrid {
        let w = (max.x - min.x).max(0.0);
        let h = (max.y - min.y).max(0.0);
        let cells = cells.clamp(1, 1 << 22) as f64;
        let (nx, ny) = if w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite() {
            let side = (w * h / cells).sqrt();
            (
                ((w / side).ceil() as usize).clamp(1, 1 << 12),
                ((h / side).ceil() as usize).clamp(1, 1 << 12),
            )
        } else if w > 0.0 && w.is_finite() {
            ((cells as usize).clamp(1, 1 << 12), 1)
        } else if h > 0.0 && h.is_finite() {
            (1, (cells as usize).clamp(1, 1 << 12))
        } else {
            (1, 1)
        };
        let cw = if w > 0.0 && w.is_finite() {
            w / nx as f64
        } else {
            1.0
        };
        let ch = if h > 0.0 && h.is_finite() {
            h / ny as f64
        } else {
            1.0
        };
        CellGrid {
            x0: if min.x.is_finite() { min.x } else { 0.0 },
            y0: if min.y.is_finite() { min.y } else { 0.0 },
            sx: 1.0 / cw,
            sy: 1.0 / ch,
            cw,
            ch,
            nx,
            ny,
        }
    }

    /// Number of cells.
    pub(crate) fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Column of `x` (monotone in `x`, clamped to the grid).
    #[inline]
    pub(crate) fn ix(&self, x: f64) -> usize {
        // `as` truncates, which is the floor for the non-negative values that
        // matter (negative ones clamp to 0), saturates, and maps NaN to 0:
        // still monotone on numbers.
        let f = (x - self.x0) * self.sx;
        ((f as usize).min(self.nx - 1)) * usize::from(f > 0.0)
    }

    /// Row of `y` (monotone in `y`, clamped to the grid).
    #[inline]
    pub(crate) fn iy(&self, y: f64) -> usize {
        let f = (y - self.y0) * self.sy;
        ((f as usize).min(self.ny - 1)) * usize::from(f > 0.0)
    }

    /// The cell of `p`.
    #[inline]
    pub(crate) fn cell(&self, p: &Point) -> usize {
        self.iy(p.y) * self.nx + self.ix(p.x)
    }

    /// The box of cell `(col, row)`, widened by a margin that covers the
    /// rounding of [`CellGrid::ix`] and [`CellGrid::iy`]: every point whose
    /// cell this is lies in it.
    pub(crate) fn cell_box(&self, col: usize, row: usize) -> Aabb {
        let mx = 1e-3 * self.cw + 1e-12 * (self.x0.abs() + (col as f64 + 1.0) * self.cw);
        let my = 1e-3 * self.ch + 1e-12 * (self.y0.abs() + (row as f64 + 1.0) * self.ch);
        Aabb {
            min: Point::new(
                self.x0 + col as f64 * self.cw - mx,
                self.y0 + row as f64 * self.ch - my,
            ),
            max: Point::new(
                self.x0 + (col + 1) as f64 * self.cw + mx,
                self.y0 + (row + 1) as f64 * self.ch + my,
            ),
        }
    }

    /// Calls `f` on every cell of the box's index range.
    pub(crate) fn box_cells(&self, bb: &Aabb, mut f: impl FnMut(usize)) {
        for row in self.iy(bb.min.y)..=self.iy(bb.max.y) {
            for col in self.ix(bb.min.x)..=self.ix(bb.max.x) {
                f(row * self.nx + col);
            }
        }
    }

    /// Calls `f` on every cell that may contain a point of the closed
    /// segment `[a, b]` (a superset, see the module docs), in order from
    /// `a`'s end, until `f` returns `false`; returns whether it ran to the end.
    pub(crate) fn segment_cells(
        &self,
        a: &Point,
        b: &Point,
        mut f: impl FnMut(usize) -> bool,
    ) -> bool {
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        if dx.abs() >= dy.abs() {
            // Along x: for each column, the range of y over it.
            let (c0, c1) = (self.ix(a.x), self.ix(b.x));
            let (lo_x, hi_x) = (a.x.min(b.x), a.x.max(b.x));
            let (lo_y, hi_y) = (a.y.min(b.y), a.y.max(b.y));
            let slope = if dx != 0.0 { dy / dx } else { 0.0 };
            let my = 1e-3 * self.ch + 1e-12 * (a.y.abs() + b.y.abs() + dy.abs() + self.y0.abs());
            let count = c0.abs_diff(c1) + 1;
            for k in 0..count {
                let col = if c1 >= c0 { c0 + k } else { c0 - k };
                let cb = self.cell_box(col, 0);
                // The outer columns also hold everything beyond the grid.
                let xl = if col == 0 { lo_x } else { cb.min.x.max(lo_x) };
                let xr = if col == self.nx - 1 {
                    hi_x
                } else {
                    cb.max.x.min(hi_x)
                };
                let (ya, yb) = if dx != 0.0 {
                    (a.y + (xl - a.x) * slope, a.y + (xr - a.x) * slope)
                } else {
                    (lo_y, hi_y)
                };
                let ylo = (ya.min(yb) - my).max(lo_y);
                let yhi = (ya.max(yb) + my).min(hi_y);
                let (r0, r1) = (self.iy(ylo.min(yhi)), self.iy(yhi.max(ylo)));
                // From a's side: rows in the direction of the segment.
                let up = dy >= 0.0;
                for m in 0..=(r1 - r0) {
                    let row = if up { r0 + m } else { r1 - m };
                    if !f(row * self.nx + col) {
                        return false;
                    }
                }
            }
        } else {
            let (r0, r1) = (self.iy(a.y), self.iy(b.y));
            let (lo_x, hi_x) = (a.x.min(b.x), a.x.max(b.x));
            let (lo_y, hi_y) = (a.y.min(b.y), a.y.max(b.y));
            let slope = dx / dy;
            let mx = 1e-3 * self.cw + 1e-12 * (a.x.abs() + b.x.abs() + dx.abs() + self.x0.abs());
            let count = r0.abs_diff(r1) + 1;
            for k in 0..count {
                let row = if r1 >= r0 { r0 + k } else { r0 - k };
                let cb = self.cell_box(0, row);
                let yl = if row == 0 { lo_y } else { cb.min.y.max(lo_y) };
                let yr = if row == self.ny - 1 {
                    hi_y
                } else {
                    cb.max.y.min(hi_y)
                };
                let (xa, xb) = (a.x + (yl - a.y) * slope, a.x + (yr - a.y) * slope);
                let xlo = (xa.min(xb) - mx).max(lo_x);
                let xhi = (xa.max(xb) + mx).min(hi_x);
                let (c0, c1) = (self.ix(xlo.min(xhi)), self.ix(xhi.max(xlo)));
                let right = dx >= 0.0;
                for m in 0..=(c1 - c0) {
                    let col = if right { c0 + m } else { c1 - m };
                    if !f(row * self.nx + col) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Items listed per cell (compressed rows).
#[derive(Clone, Debug)]
pub(crate) struct Buckets<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy> Buckets<T> {
    /// From `(cell, item)` pairs: each cell's items keep the pairs' order.
    pub(crate) fn new(cells: usize, mut pairs: Vec<(u32, T)>) -> Buckets<T> {
        pairs.sort_by_key(|p| p.0);
        let mut start = vec![0u32; cells + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for k in 0..cells {
            start[k + 1] += start[k];
        }
        Buckets {
            start,
            items: pairs.into_iter().map(|p| p.1).collect(),
        }
    }

    /// The items of cell `c`.
    #[inline]
    pub(crate) fn get(&self, c: usize) -> &[T] {
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn segment_cells_contain_every_point_of_the_segment() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let g = CellGrid::new(Point::new(-1.0, 0.0), Point::new(2.0, 1.0), 500);
        for _ in 0..2000 {
            let mut pt = || Point::new(rng.random_range(-1.2..2.2), rng.random_range(-0.2..1.2));
            let (a, b) = (pt(), pt());
            // Axis-parallel and exactly diagonal segments too.
            let b = match rng.random_range(0..4) {
                0 => Point::new(b.x, a.y),
                1 => Point::new(a.x, b.y),
                2 => Point::new(a.x + (b.x - a.x), a.y + (b.x - a.x)),
                _ => b,
            };
            let mut cells = Vec::new();
            g.segment_cells(&a, &b, |c| {
                cells.push(c);
                true
            });
            for k in 0..=200 {
                let t = k as f64 / 200.0;
                let p = a + (b - a) * t;
                assert!(cells.contains(&g.cell(&p)), "{a} {b} t={t}");
            }
            assert!(cells.contains(&g.cell(&a)) && cells.contains(&g.cell(&b)));
        }
    }
}
