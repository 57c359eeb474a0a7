//! Growth-only simplification of a counter-clockwise ring in integer
//! coordinates (exact).
//!
//! Walking the ring from its lowest-leftmost vertex, each step replaces the
//! longest run of vertices it can (at most [`MAX_RUN`]) by one chord between
//! two of the ring's own vertices, when:
//!
//! - every vertex removed lies **left of or on** the chord: the ring is
//!   counter-clockwise, so the chord only adds area, never removes any
//!   (the polygon grows, it never shrinks);
//! - every vertex removed lies within the tolerance of the chord's line: the
//!   added area is then within the tolerance of the removed run (each point
//!   of it lies between the chord and the run, on a perpendicular to the
//!   chord), so the polygon grows by at most the tolerance;
//! - the chord meets no other edge of the current ring, and its neighbours
//!   only at its ends (without overlapping them): the ring stays simple.
//!
//! Chords join original vertices only, so every removed run is a run of the
//! original ring and the bounds of both rules hold against the original.

use std::cmp::Ordering;
use std::collections::HashMap;

/// The longest run of vertices one chord replaces.
pub const MAX_RUN: usize = 48;

type P = (i64, i64);

#[inline]
fn cross(a: P, b: P, c: P) -> i128 {
    let (bx, by) = (i128::from(b.0 - a.0), i128::from(b.1 - a.1));
    let (cx, cy) = (i128::from(c.0 - a.0), i128::from(c.1 - a.1));
    bx * cy - by * cx
}

#[inline]
fn orient(a: P, b: P, c: P) -> Ordering {
    cross(a, b, c).cmp(&0)
}

/// `p` (collinear with `a`, `b`) on the closed segment `[a, b]`.
#[inline]
fn on_segment(a: P, b: P, p: P) -> bool {
    a.0.min(b.0) <= p.0 && p.0 <= a.0.max(b.0) && a.1.min(b.1) <= p.1 && p.1 <= a.1.max(b.1)
}

/// Whether closed segments `[a, b]` and `[c, d]` share a point.
fn segments_meet(a: P, b: P, c: P, d: P) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o1 != o2
        && o3 != o4
        && o1 != Ordering::Equal
        && o2 != Ordering::Equal
        && o3 != Ordering::Equal
        && o4 != Ordering::Equal
    {
        return true;
    }
    (o1 == Ordering::Equal && on_segment(a, b, c))
        || (o2 == Ordering::Equal && on_segment(a, b, d))
        || (o3 == Ordering::Equal && on_segment(c, d, a))
        || (o4 == Ordering::Equal && on_segment(c, d, b))
}

/// Whether `z` (collinear with `v`, `w`) lies on the ray from `v` through `w`, `z != v`.
#[inline]
fn same_direction(v: P, w: P, z: P) -> bool {
    let dot = i128::from(w.0 - v.0) * i128::from(z.0 - v.0)
        + i128::from(w.1 - v.1) * i128::from(z.1 - v.1);
    dot > 0
}

/// Edges of the current ring in a uniform grid of square cells.
struct EdgeGrid {
    cs: i64,
    nx: i64,
    ny: i64,
    cells: HashMap<(i64, i64), Vec<(u32, u32)>>,
}

impl EdgeGrid {
    fn new(pts: &[P]) -> EdgeGrid {
        let maxx = pts.iter().map(|p| p.0).max().unwrap_or(0).max(0);
        let maxy = pts.iter().map(|p| p.1).max().unwrap_or(0).max(0);
        let extent = maxx.max(maxy).max(1);
        let cs = (extent / 256).max(16);
        EdgeGrid {
            cs,
            nx: maxx / cs + 1,
            ny: maxy / cs + 1,
            cells: HashMap::new(),
        }
    }

    /// The cells the segment `[p, q]` may touch (a superset).
    fn cells_of(&self, p: P, q: P, mut f: impl FnMut((i64, i64))) {
        let cs = self.cs;
        let (x0, x1) = (p.0.min(q.0), p.0.max(q.0));
        let clampx = |c: i64| c.clamp(0, self.nx - 1);
        let clampy = |c: i64| c.clamp(0, self.ny - 1);
        for cx in clampx(x0.div_euclid(cs))..=clampx(x1.div_euclid(cs)) {
            let (ylo, yhi) = if p.0 == q.0 {
                (p.1.min(q.1), p.1.max(q.1))
            } else {
                let xa = (cx * cs).max(x0);
                let xb = ((cx + 1) * cs).min(x1);
                // y on the line at xa and xb, rounded outward.
                let y_at = |x: i64, up: bool| {
                    let num = i128::from(p.1) * i128::from(q.0 - p.0)
                        + i128::from(x - p.0) * i128::from(q.1 - p.1);
                    let den = i128::from(q.0 - p.0);
                    let (num, den) = if den < 0 { (-num, -den) } else { (num, den) };
                    let fl = num.div_euclid(den);
                    let v = if up && num.rem_euclid(den) != 0 {
                        fl + 1
                    } else {
                        fl
                    };
                    v as i64
                };
                let (ya, yb) = (y_at(xa, false), y_at(xb, false));
                let (ya2, yb2) = (y_at(xa, true), y_at(xb, true));
                (ya.min(yb), ya2.max(yb2))
            };
            for cy in clampy(ylo.div_euclid(cs))..=clampy(yhi.div_euclid(cs)) {
                f((cx, cy));
            }
        }
    }

    fn insert(&mut self, pts: &[P], k: u32, e: u32) {
        let mut keys = Vec::new();
        self.cells_of(pts[k as usize], pts[e as usize], |c| keys.push(c));
        for c in keys {
            self.cells.entry(c).or_default().push((k, e));
        }
    }
}

/// The simplified ring (see the module docs); `tol` in the ring's units.
pub fn simplify_ring(ring: &[P], tol: f64) -> Vec<P> {
    let n = ring.len();
    if n <= 4 || tol <= 0.0 {
        return ring.to_vec();
    }
    let s0 = (0..n).min_by_key(|&k| ring[k]).unwrap_or(0);
    let pts: Vec<P> = (0..n).map(|t| ring[(s0 + t) % n]).collect();
    let mut kept = vec![true; n];
    let mut next: Vec<usize> = (0..n).map(|k| (k + 1) % n).collect();
    let mut prev: Vec<usize> = (0..n).map(|k| (k + n - 1) % n).collect();
    let mut grid = EdgeGrid::new(&pts);
    for k in 0..n {
        grid.insert(&pts, k as u32, ((k + 1) % n) as u32);
    }
    let tol2 = tol * tol;
    let mut remaining = n;
    let mut t = 0usize;
    while t < n {
        let a = pts[t];
        // Longest run whose vertices all lie left of (or on) the chord, within tolerance.
        let mut last = t + 1;
        let hi = (t + MAX_RUN).min(if t == 0 { n - 1 } else { n });
        for t2 in t + 2..=hi {
            let b = pts[t2 % n];
            let len2 = {
                let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
                dx * dx + dy * dy
            };
            let ok = (t + 1..t2).all(|m| {
                let c = cross(a, b, pts[m]);
                c >= 0 && (c as f64) * (c as f64) <= tol2 * len2
            });
            if !ok {
                break;
            }
            last = t2;
        }
        let mut chosen = t + 1;
        for t2 in (t + 2..=last).rev() {
            // The ring keeps at least 3 vertices.
            if remaining - (t2 - t - 1) < 3 {
                continue;
            }
            if chord_is_clear(&pts, &kept, &next, &prev, &grid, t, t2 % n, t2 - t) {
                chosen = t2;
                break;
            }
        }
        if chosen > t + 1 {
            let j = chosen % n;
            kept[t + 1..chosen].iter_mut().for_each(|k| *k = false);
            remaining -= chosen - t - 1;
            next[t] = j;
            prev[j] = t;
            grid.insert(&pts, t as u32, j as u32);
        }
        t = chosen;
    }
    let mut out = Vec::with_capacity(remaining);
    let mut k = 0;
    loop {
        out.push(pts[k]);
        k = next[k];
        if k == 0 {
            break;
        }
    }
    out
}

/// Whether the chord from vertex `i` to vertex `j` (replacing the `run`
/// edges from `i`) keeps the ring simple.
#[allow(clippy::too_many_arguments)]
fn chord_is_clear(
    pts: &[P],
    kept: &[bool],
    next: &[usize],
    prev: &[usize],
    grid: &EdgeGrid,
    i: usize,
    j: usize,
    run: usize,
) -> bool {
    let n = pts.len();
    let (a, b) = (pts[i], pts[j]);
    let before = prev[i];
    let after = next[j];
    if before == j {
        return false;
    }
    // The neighbours: sharing an end, they must not fold back onto the chord.
    let p = pts[before];
    if orient(a, p, b) == Ordering::Equal && same_direction(a, p, b) {
        return false;
    }
    let q = pts[after];
    if orient(b, q, a) == Ordering::Equal && same_direction(b, q, a) {
        return false;
    }
    let in_run = |k: usize| (k + n - i) % n < run;
    let mut clear = true;
    grid.cells_of(a, b, |c| {
        if !clear {
            return;
        }
        if let Some(edges) = grid.cells.get(&c) {
            for &(k, e) in edges {
                let (k, e) = (k as usize, e as usize);
                if !kept[k] || next[k] != e || in_run(k) || k == before || k == j {
                    continue;
                }
                if segments_meet(a, b, pts[k], pts[e]) {
                    clear = false;
                    return;
                }
            }
        }
    });
    clear
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dent_is_filled_a_bump_is_kept() {
        // A square with a one-unit dent on top, and a one-unit bump on the right.
        let ring = vec![
            (0, 0),
            (40, 0),
            (40, 16),
            (48, 16),
            (48, 24),
            (40, 24),
            (40, 40),
            (24, 40),
            (24, 32),
            (16, 32),
            (16, 40),
            (0, 40),
        ];
        let s = simplify_ring(&ring, 8.0);
        assert!(!s.contains(&(24, 32)) && !s.contains(&(16, 32)), "{s:?}");
        assert!(s.contains(&(48, 16)) && s.contains(&(48, 24)), "{s:?}");
    }

    #[test]
    fn a_staircase_becomes_a_diagonal_outside_it() {
        // The region under a staircase of 8 steps (counter-clockwise).
        let mut ring = vec![(0, 0), (64, 0)];
        for k in 0..8 {
            ring.push((64 - 8 * k, 8 * k + 8));
            ring.push((64 - 8 * k - 8, 8 * k + 8));
        }
        let s = simplify_ring(&ring, 8.0);
        assert!(s.len() < ring.len(), "{s:?}");
        // Every original vertex is inside or on the simplified ring.
        for &v in &ring {
            let inside = (0..s.len()).all(|k| cross(s[k], s[(k + 1) % s.len()], v) >= 0);
            assert!(inside, "{v:?} outside {s:?}");
        }
    }
}
