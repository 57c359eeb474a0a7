//! A spatial index over the tree's points: a uniform grid that refines itself as
//! the tree grows, so that nearest and near queries touch a bounded number of
//! cells besides the answer itself. Each point carries a small payload `T`
//! (the tree keeps each node's cost, state and letter there), stored beside
//! the point in its cell, so that a near query reads everything a caller
//! needs in one pass over the cells, not node by node from elsewhere.

use crate::workspace::Point;

/// One point of a cell: its id, the point and its payload.
#[derive(Clone, Copy, Debug)]
pub struct Entry<T> {
    /// The point's id.
    pub id: u32,
    /// The point.
    pub p: Point,
    /// Its payload.
    pub value: T,
}

/// Grid buckets of points, at most [`GridIndex::LOAD`] points per cell on average.
#[derive(Clone, Debug)]
pub struct GridIndex<T: Copy = ()> {
    min: Point,
    size: [f64; 2],
    cells_per_side: usize,
    cell: [f64; 2],
    /// Each cell's points, in id order.
    buckets: Vec<Vec<Entry<T>>>,
    /// Each id's cell and position in it.
    slots: Vec<(u32, u32)>,
}

impl<T: Copy> GridIndex<T> {
    /// Average points per cell before the grid is refined.
    pub const LOAD: usize = 4;

    /// An empty index over the box `[min, max]`.
    pub fn new(min: Point, max: Point) -> GridIndex<T> {
        let size = [
            (max.x - min.x).max(f64::EPSILON),
            (max.y - min.y).max(f64::EPSILON),
        ];
        let mut g = GridIndex {
            min,
            size,
            cells_per_side: 0,
            cell: [0.0; 2],
            buckets: Vec::new(),
            slots: Vec::new(),
        };
        g.rebuild(4);
        g
    }

    fn rebuild(&mut self, cells_per_side: usize) {
        let old = std::mem::take(&mut self.buckets);
        self.cells_per_side = cells_per_side;
        self.cell = [
            self.size[0] / cells_per_side as f64,
            self.size[1] / cells_per_side as f64,
        ];
        self.buckets = vec![Vec::new(); cells_per_side * cells_per_side];
        // In id order (each point read where its slot says), so that every
        // new cell holds its points by id.
        for id in 0..self.slots.len() {
            let (c, k) = self.slots[id];
            let e = old[c as usize][k as usize];
            let c = Self::cell_of_in(self.min, self.cell, cells_per_side, &e.p);
            let cell = c.1 * cells_per_side + c.0;
            self.slots[id] = (cell as u32, self.buckets[cell].len() as u32);
            self.buckets[cell].push(e);
        }
    }

    fn cell_of_in(min: Point, cell: [f64; 2], n: usize, p: &Point) -> (usize, usize) {
        let cx = ((p.x - min.x) / cell[0]).floor();
        let cy = ((p.y - min.y) / cell[1]).floor();
        let clamp = |v: f64| (v.max(0.0) as usize).min(n - 1);
        (clamp(cx), clamp(cy))
    }

    fn cell_of(&self, p: &Point) -> (usize, usize) {
        Self::cell_of_in(self.min, self.cell, self.cells_per_side, p)
    }

    /// Adds a point with its payload; its id is the number of points added before it.
    pub fn insert_with(&mut self, p: Point, value: T) -> usize {
        let id = self.slots.len();
        let n = self.cells_per_side;
        let c = self.cell_of(&p);
        let cell = c.1 * n + c.0;
        self.slots
            .push((cell as u32, self.buckets[cell].len() as u32));
        self.buckets[cell].push(Entry {
            id: id as u32,
            p,
            value,
        });
        if self.slots.len() > Self::LOAD * n * n {
            self.rebuild(n * 2);
        }
        id
    }

    /// Point `id`'s payload, to change.
    pub fn value_mut(&mut self, id: usize) -> &mut T {
        let (cell, pos) = self.slots[id];
        &mut self.buckets[cell as usize][pos as usize].value
    }

    /// The id of the point nearest to `q` (ties: the smallest id), if any.
    pub fn nearest(&self, q: &Point) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        self.ring_search(
            q,
            &mut best,
            |b| b.map(|(d2, _)| d2),
            |b, e| {
                let d2 = (e.p - q).norm_squared();
                let id = e.id as usize;
                if b.is_none_or(|(bd, bid)| d2 < bd || (d2 == bd && id < bid)) {
                    *b = Some((d2, id));
                }
            },
        );
        best.map(|(_, id)| id)
    }

    /// The squared distance from `q` to its `k`-th nearest point (`k >= 1`;
    /// the farthest point when there are fewer), `None` when the index is
    /// empty. `best` is scratch space (its contents are replaced). The ring
    /// search of [`GridIndex::nearest`], keeping the `k` smallest squared
    /// distances: it reads the cells within that distance and one ring
    /// more, whatever the number of points elsewhere.
    pub fn kth_distance_sq(&self, q: &Point, k: usize, best: &mut Vec<f64>) -> Option<f64> {
        best.clear();
        let k = k.max(1);
        self.ring_search(
            q,
            best,
            |b| (b.len() == k).then(|| b[k - 1]),
            |b, e| {
                let d2 = (e.p - q).norm_squared();
                if b.len() < k || d2 < b[k - 1] {
                    // Sorted insertion: `k` is small (tens).
                    let at = b.partition_point(|&x| x <= d2);
                    if b.len() == k {
                        b.pop();
                    }
                    b.insert(at, d2);
                }
            },
        );
        best.last().copied()
    }

    /// The cells around `q`'s, ring by ring, each cell once: `visit(state,
    /// entry)` for each of their points, until `enough(state)` is a squared
    /// distance that no point outside the rings read so far can beat.
    #[inline]
    fn ring_search<S>(
        &self,
        q: &Point,
        state: &mut S,
        enough: impl Fn(&S) -> Option<f64>,
        mut visit: impl FnMut(&mut S, &Entry<T>),
    ) {
        if self.slots.is_empty() {
            return;
        }
        let n = self.cells_per_side as isize;
        let (cx, cy) = self.cell_of(q);
        let (cx, cy) = (cx as isize, cy as isize);
        let min_cell = self.cell[0].min(self.cell[1]);
        for ring in 0..n {
            // Every point outside the rings read so far is at least this far away.
            if let Some(d2) = enough(state) {
                let reach = (ring as f64 - 1.0).max(0.0) * min_cell;
                if reach * reach > d2 {
                    break;
                }
            }
            let (x0, x1, y0, y1) = (cx - ring, cx + ring, cy - ring, cy + ring);
            for y in y0.max(0)..=y1.min(n - 1) {
                // A row inside the ring has only its two ends in it (and
                // neither where it falls off the grid).
                let on_edge_row = y == y0 || y == y1;
                let mut x = if on_edge_row { x0.max(0) } else { x0 };
                while x <= x1.min(n - 1) {
                    let next = if on_edge_row || x == x1 { x + 1 } else { x1 };
                    if x >= 0 {
                        for e in &self.buckets[(y * n + x) as usize] {
                            visit(state, e);
                        }
                    }
                    x = next;
                }
            }
        }
    }

    /// Every point within `radius` of `q` (inclusive) with its distance and
    /// payload, into `out`, in the index's order (cell by cell, by id within
    /// a cell): a caller that needs id order sorts what it keeps.
    pub fn within_with(&self, q: &Point, radius: f64, out: &mut Vec<(usize, f64, T)>) {
        self.within_sq_with(q, radius * radius, out)
    }

    /// [`GridIndex::within_with`] for the squared radius `r2`: every point
    /// whose squared distance to `q` is at most `r2`.
    pub fn within_sq_with(&self, q: &Point, r2: f64, out: &mut Vec<(usize, f64, T)>) {
        out.clear();
        self.visit_within(q, r2, |e, d| out.push((e.id as usize, d, e.value)));
    }

    /// The cells that may hold points within `radius` of `q`: those of the
    /// rows `y0..=y1` and columns `x0..=x1`, as `[x0, x1, y0, y1]`, and the
    /// number of cells per row ([`GridIndex::bucket`] takes `y * n + x`).
    /// Reading them row by row, each cell by id, is the index's order.
    ///
    /// The box is widened by a margin far above rounding, so that every
    /// point whose computed squared distance is at most `radius^2` lies in
    /// it whatever the grid: a near set does not depend on where the cell
    /// boundaries fall (the grid is refined as the tree grows).
    #[inline]
    pub fn cell_range(&self, q: &Point, radius: f64) -> ([usize; 4], usize) {
        let r = radius + 1e-9 * (1.0 + radius + q.x.abs() + q.y.abs());
        let lo = self.cell_of(&Point::new(q.x - r, q.y - r));
        let hi = self.cell_of(&Point::new(q.x + r, q.y + r));
        ([lo.0, hi.0, lo.1, hi.1], self.cells_per_side)
    }

    /// The points of one cell, by id.
    #[inline]
    pub fn bucket(&self, cell: usize) -> &[Entry<T>] {
        &self.buckets[cell]
    }

    /// Calls `f(entry, distance)` for every point whose squared distance to
    /// `q` is at most `r2`, in the index's order.
    #[inline]
    fn visit_within(&self, q: &Point, r2: f64, mut f: impl FnMut(&Entry<T>, f64)) {
        let ([x0, x1, y0, y1], n) = self.cell_range(q, r2.sqrt());
        for y in y0..=y1 {
            for x in x0..=x1 {
                for e in &self.buckets[y * n + x] {
                    let d2 = (e.p - q).norm_squared();
                    if d2 <= r2 {
                        f(e, d2.sqrt());
                    }
                }
            }
        }
    }
}

impl GridIndex<()> {
    /// Adds a point; its id is the number of points added before it.
    pub fn insert(&mut self, p: Point) -> usize {
        self.insert_with(p, ())
    }

    /// Every point within `radius` of `q` (inclusive) with its distance, into
    /// `out`, in the index's order (see [`GridIndex::within_with`]).
    pub fn within(&self, q: &Point, radius: f64, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.visit_within(q, radius * radius, |e, d| out.push((e.id as usize, d)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn nearest_kth_and_within_match_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut g: GridIndex = GridIndex::new(Point::new(0.0, 0.0), Point::new(2.0, 1.0));
        let mut pts = Vec::new();
        let mut out = Vec::new();
        let mut scratch = Vec::new();
        assert_eq!(
            g.kth_distance_sq(&Point::new(0.0, 0.0), 3, &mut scratch),
            None
        );
        for i in 0..3000 {
            // Clustered points stress the ring search.
            let p = if i % 3 == 0 {
                Point::new(rng.random_range(0.0..0.1), rng.random_range(0.9..1.0))
            } else {
                Point::new(rng.random_range(0.0..2.0), rng.random_range(0.0..1.0))
            };
            assert_eq!(g.insert(p), pts.len());
            pts.push(p);
            let q = Point::new(rng.random_range(-0.5..2.5), rng.random_range(-0.5..1.5));
            let brute = (0..pts.len())
                .min_by(|&a, &b| {
                    let (da, db) = ((pts[a] - q).norm_squared(), (pts[b] - q).norm_squared());
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .unwrap();
            assert_eq!(
                g.nearest(&q),
                Some(brute),
                "query {q} after {} points",
                pts.len()
            );
            if i % 10 == 0 {
                let k = rng.random_range(1..40);
                let mut all: Vec<f64> = pts.iter().map(|p| (p - q).norm_squared()).collect();
                all.sort_by(f64::total_cmp);
                let want = all[(k - 1).min(all.len() - 1)];
                assert_eq!(
                    g.kth_distance_sq(&q, k, &mut scratch),
                    Some(want),
                    "k = {k}"
                );
            }
            if i % 50 == 0 {
                let r = rng.random_range(0.0..0.4);
                g.within(&q, r, &mut out);
                let mut ids: Vec<usize> = out.iter().map(|x| x.0).collect();
                ids.sort_unstable();
                let want: Vec<usize> = (0..pts.len())
                    .filter(|&k| (pts[k] - q).norm() <= r)
                    .collect();
                assert_eq!(ids, want);
            }
        }
    }
}
