//! Exact geometric predicates on `f64` points.
//!
//! [`orient`] and [`cross_sign`] return the exact sign of a 2x2 determinant of
//! coordinate differences, as if computed with real numbers from the given
//! floats: a fast floating-point evaluation with Shewchuk's error bound, and
//! an exact expansion-arithmetic fallback (error-free `two_diff`, `two_product`
//! with fused multiply-add, `grow_expansion`) when the fast result is too close
//! to zero to be trusted. Every boundary decision of the workspace (on a
//! polygon edge or not, touching or crossing, collinear or not) goes through
//! these, so collinearity and touching are decided exactly for the given
//! coordinates, never with a tolerance.

use super::Point;
use std::cmp::Ordering;

/// Shewchuk's `ccwerrboundA` = (3 + 16 eps) eps with eps = 2^-53.
const ERRBOUND_A: f64 = 3.330_669_073_875_472e-16;

/// Sign of the 2D cross product `(q - p) x (s - r)`, exactly.
///
/// Returns `Ordering::Greater` when `s - r` points to the left of `q - p`
/// (counter-clockwise), `Less` for the right and `Equal` when parallel.
#[inline]
pub fn cross_sign(p: &Point, q: &Point, r: &Point, s: &Point) -> Ordering {
    let t1 = (q.x - p.x) * (s.y - r.y);
    let t2 = (q.y - p.y) * (s.x - r.x);
    let det = t1 - t2;
    // No cancellation possible when the two products have opposite signs (or
    // one is zero): the rounded difference has the exact sign.
    if (t1 > 0.0 && t2 <= 0.0) || (t1 < 0.0 && t2 >= 0.0) || t1 == 0.0 || t2 == 0.0 {
        return sign(det);
    }
    let bound = ERRBOUND_A * (t1.abs() + t2.abs());
    if det > bound {
        Ordering::Greater
    } else if -det > bound {
        Ordering::Less
    } else {
        cross_sign_exact(p, q, r, s)
    }
}

/// Orientation of the triangle `(a, b, c)`, exactly: `Greater` when
/// counter-clockwise (c left of the directed line a -> b), `Less` when
/// clockwise, `Equal` when collinear.
#[inline]
pub fn orient(a: &Point, b: &Point, c: &Point) -> Ordering {
    cross_sign(a, b, a, c)
}

#[inline]
fn sign(x: f64) -> Ordering {
    if x > 0.0 {
        Ordering::Greater
    } else if x < 0.0 {
        Ordering::Less
    } else {
        Ordering::Equal
    }
}

#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    (x, (a - av) + (b - bv))
}

#[inline]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    (x, (a - av) + (bv - b))
}

#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Adds `b` to the nonoverlapping expansion `e[..len]` (increasing magnitude),
/// in place, dropping zero components; returns the new length.
fn grow_expansion(e: &mut [f64; 16], len: usize, b: f64) -> usize {
    let mut q = b;
    let mut out = 0;
    for i in 0..len {
        let (sum, err) = two_sum(q, e[i]);
        q = sum;
        if err != 0.0 {
            e[out] = err;
            out += 1;
        }
    }
    if q != 0.0 {
        e[out] = q;
        out += 1;
    }
    out
}

#[cold]
fn cross_sign_exact(p: &Point, q: &Point, r: &Point, s: &Point) -> Ordering {
    let (a1, a0) = two_diff(q.x, p.x);
    let (b1, b0) = two_diff(s.y, r.y);
    let (c1, c0) = two_diff(q.y, p.y);
    let (d1, d0) = two_diff(s.x, r.x);
    let mut e = [0.0f64; 16];
    let mut len = 0;
    for (x, y, neg) in [
        (a0, b0, false),
        (a0, b1, false),
        (a1, b0, false),
        (a1, b1, false),
        (c0, d0, true),
        (c0, d1, true),
        (c1, d0, true),
        (c1, d1, true),
    ] {
        let (hi, lo) = two_product(x, y);
        let (hi, lo) = if neg { (-hi, -lo) } else { (hi, lo) };
        len = grow_expansion(&mut e, len, lo);
        len = grow_expansion(&mut e, len, hi);
    }
    if len == 0 {
        Ordering::Equal
    } else {
        sign(e[len - 1])
    }
}

/// Whether `p`, known to be collinear with `a` and `b`, lies on the closed
/// segment `[a, b]` (exact: plain coordinate comparisons).
#[inline]
pub fn on_collinear_segment(a: &Point, b: &Point, p: &Point) -> bool {
    if a.x != b.x {
        (a.x <= p.x && p.x <= b.x) || (b.x <= p.x && p.x <= a.x)
    } else {
        (a.y <= p.y && p.y <= b.y) || (b.y <= p.y && p.y <= a.y)
    }
}

/// Whether `z`, known to be collinear with `v` and `w` (and different from
/// `v`), lies on the ray from `v` through `w` (exact).
#[inline]
pub fn same_direction(v: &Point, w: &Point, z: &Point) -> bool {
    if w.x != v.x {
        (w.x > v.x) == (z.x > v.x) && z.x != v.x
    } else {
        (w.y > v.y) == (z.y > v.y) && z.y != v.y
    }
}

/// Whether the closed segments `[a, b]` and `[c, d]` share a point (exact).
pub fn segments_intersect(a: &Point, b: &Point, c: &Point, d: &Point) -> bool {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if o1 != Ordering::Equal
        && o2 != Ordering::Equal
        && o3 != Ordering::Equal
        && o4 != Ordering::Equal
    {
        return o1 != o2 && o3 != o4;
    }
    if o1 == Ordering::Equal && on_collinear_segment(a, b, c) {
        return true;
    }
    if o2 == Ordering::Equal && on_collinear_segment(a, b, d) {
        return true;
    }
    if o3 == Ordering::Equal && on_collinear_segment(c, d, a) {
        return true;
    }
    if o4 == Ordering::Equal && on_collinear_segment(c, d, b) {
        return true;
    }
    false
}

/// Where a point lies with respect to a closed polygon.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// In the open interior.
    Inside,
    /// On an edge or a vertex.
    Boundary,
    /// In the open exterior.
    Outside,
}

/// Locates `p` with respect to the polygon with vertices `poly` (either
/// orientation, simple), exactly: an on-edge test, then the crossing number
/// of a rightward ray with exact orientation signs. Only edges whose box
/// contains `p`, or that cross `p`'s horizontal line not wholly to its left,
/// are oriented (the others can neither hold `p` nor cross the ray).
pub fn locate(poly: &[Point], p: &Point) -> Location {
    let n = poly.len();
    let mut inside = false;
    let mut boundary = false;
    for i in 0..n {
        let a = &poly[i];
        let b = &poly[(i + 1) % n];
        // Half-open rule on y: the edge counts when it straddles the ray's line.
        let straddles = (a.y > p.y) != (b.y > p.y);
        let in_box = a.x.min(b.x) <= p.x
            && p.x <= a.x.max(b.x)
            && a.y.min(b.y) <= p.y
            && p.y <= a.y.max(b.y);
        if !(in_box || (straddles && a.x.max(b.x) >= p.x)) {
            continue;
        }
        let o = orient(a, b, p);
        if o == Ordering::Equal && in_box {
            boundary = true;
            break;
        }
        if straddles {
            // The edge crosses the horizontal line through p; it is to the
            // right of p iff p is left of the upward-directed edge.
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
    if boundary {
        Location::Boundary
    } else if inside {
        Location::Inside
    } else {
        Location::Outside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_orientation_near_degenerate() {
        // Shewchuk's example: the naive determinant gets these signs wrong.
        let b = Point::new(12.0, 12.0);
        let c = Point::new(24.0, 24.0);
        let ulp = 0.5 * f64::EPSILON;
        for i in 0..64 {
            for j in 0..64 {
                let p = Point::new(0.5 + i as f64 * ulp, 0.5 + j as f64 * ulp);
                assert_eq!(orient(&p, &b, &c), j.cmp(&i), "i={i} j={j}");
                assert_eq!(orient(&b, &c, &p), j.cmp(&i), "i={i} j={j}");
            }
        }
    }

    #[test]
    fn locate_square() {
        let sq = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        assert_eq!(locate(&sq, &Point::new(0.5, 0.5)), Location::Inside);
        assert_eq!(locate(&sq, &Point::new(1.0, 0.5)), Location::Boundary);
        assert_eq!(locate(&sq, &Point::new(1.0, 1.0)), Location::Boundary);
        assert_eq!(locate(&sq, &Point::new(1.5, 0.5)), Location::Outside);
        assert_eq!(locate(&sq, &Point::new(-0.5, 1.0)), Location::Outside);
    }
}
