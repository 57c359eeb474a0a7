//! Precomputed shapes and the paper's transition rule (the planner's hot loop).
//!
//! [`Geometry::segment_ok`] decides whether the straight move `a -> b` is a
//! transition of the robot's transition system: the segment
//!
//! 1. stays in the bounds and does not meet any obstacle's **interior**
//!    (obstacles are open: touching a vertex, grazing a corner or sliding
//!    along an edge is allowed; entering the interior, e.g. through a corner,
//!    is not); and
//! 2. crosses the boundaries of the *relevant* regions (those whose label the
//!    formula uses) at most once: the relevant label along the segment (which
//!    relevant region, or none) changes at most once, so the labels of the two
//!    endpoints are exactly the robot's trace along it. Regions are closed:
//!    touching a region at one point or sliding along its edge enters it.
//!
//! Everything is exact ([`super::predicates`]): the decision uses only
//! orientation signs, never sampling along the segment nor intersection
//! parameters. Each polygon is scanned for its *contacts* with the segment
//! (vertices on the segment, proper edge crossings, endpoints on an edge) and
//! each contact is classified by the local state just before and just after it
//! along the segment (inside, on the boundary, outside), from orientations
//! with the incident edges. From those local states:
//! - the segment meets an open obstacle iff some contact has an inside state
//!   (or there is no contact and an endpoint is inside);
//! - with `a` in closed region `P` and `b` not, `segment ∩ P` is connected iff
//!   no contact is entered from outside;
//! - with both endpoints in `P`, the segment lies in `P` iff no contact is
//!   left towards outside.
//!
//! A polygon's AABB is tested first; no allocation happens per call.

use super::predicates::{Location, locate, on_collinear_segment, orient, same_direction};
use super::{Aabb, Point, Polygon, Workspace};
use std::cmp::Ordering;

/// Local state of the segment just before or just after a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    In,
    Bd,
    Out,
}

/// A polygon prepared for queries: counter-clockwise, no repeated
/// consecutive vertices, with its AABB and convexity.
#[derive(Clone, Debug)]
pub(crate) struct Shape {
    pub(crate) verts: Vec<Point>,
    pub(crate) aabb: Aabb,
    convex: bool,
}

/// What a scan of one polygon against one segment found.
#[derive(Clone, Copy, Debug, Default)]
struct Contacts {
    /// Some point of the segment lies on the polygon's boundary.
    any: bool,
    /// The segment is in the open interior just before or after a contact.
    interior: bool,
    /// Some contact other than at `a` is reached from outside.
    entered: bool,
    /// Some contact other than at `b` is left towards outside.
    exited: bool,
}

impl Contacts {
    #[inline]
    fn add(&mut self, before: Option<Side>, after: Option<Side>) {
        self.any = true;
        if before == Some(Side::In) || after == Some(Side::In) {
            self.interior = true;
        }
        if before == Some(Side::Out) {
            self.entered = true;
        }
        if after == Some(Side::Out) {
            self.exited = true;
        }
    }
}

impl Shape {
    /// Prepares a polygon: drops repeated consecutive vertices, orients it
    /// counter-clockwise (decided exactly at the lowest-leftmost vertex).
    pub(crate) fn new(poly: &Polygon) -> Shape {
        let mut verts: Vec<Point> = Vec::with_capacity(poly.vertices.len());
        for v in &poly.vertices {
            if verts.last() != Some(v) {
                verts.push(*v);
            }
        }
        while verts.len() > 1 && verts.first() == verts.last() {
            verts.pop();
        }
        let n = verts.len();
        if n >= 3 {
            let k = (0..n)
                .min_by(|&i, &j| {
                    let (p, q) = (&verts[i], &verts[j]);
                    p.y.total_cmp(&q.y).then(p.x.total_cmp(&q.x))
                })
                .unwrap_or(0);
            let o = orient(&verts[(k + n - 1) % n], &verts[k], &verts[(k + 1) % n]);
            if o == Ordering::Less {
                verts.reverse();
            }
        }
        let convex = n >= 3
            && (0..n).all(|i| {
                orient(&verts[(i + n - 1) % n], &verts[i], &verts[(i + 1) % n]) != Ordering::Less
            });
        let aabb = Aabb::of_points(&verts);
        Shape {
            verts,
            aabb,
            convex,
        }
    }

    /// Exact location of a point.
    #[inline]
    pub(crate) fn locate(&self, p: &Point) -> Location {
        if !self.aabb.contains(p) {
            return Location::Outside;
        }
        if self.convex {
            let n = self.verts.len();
            let mut on_edge = false;
            for i in 0..n {
                match orient(&self.verts[i], &self.verts[(i + 1) % n], p) {
                    Ordering::Less => return Location::Outside,
                    Ordering::Equal => on_edge = true,
                    Ordering::Greater => {}
                }
            }
            // Inside every closed half-plane: on an edge's line means on the
            // boundary (the point is within the convex polygon).
            if on_edge {
                Location::Boundary
            } else {
                Location::Inside
            }
        } else {
            locate(&self.verts, p)
        }
    }

    /// Local state of the direction from vertex `i` towards `z` (`z` on the
    /// segment, different from the vertex).
    #[inline]
    fn vertex_side(&self, i: usize, z: &Point) -> Side {
        let n = self.verts.len();
        let u = &self.verts[(i + n - 1) % n];
        let v = &self.verts[i];
        let w = &self.verts[(i + 1) % n];
        let ow = orient(v, w, z);
        let ou = orient(v, u, z);
        if (ow == Ordering::Equal && same_direction(v, w, z))
            || (ou == Ordering::Equal && same_direction(v, u, z))
        {
            return Side::Bd;
        }
        match orient(u, v, w) {
            // Convex corner: inside iff strictly within the wedge.
            Ordering::Greater => {
                if ow == Ordering::Greater && ou == Ordering::Less {
                    Side::In
                } else {
                    Side::Out
                }
            }
            // Reflex corner: outside iff strictly within the exterior wedge.
            Ordering::Less => {
                if ow == Ordering::Less && ou == Ordering::Greater {
                    Side::Out
                } else {
                    Side::In
                }
            }
            // Straight vertex: the interior is left of the edge line.
            Ordering::Equal => {
                if ow == Ordering::Greater {
                    Side::In
                } else {
                    Side::Out
                }
            }
        }
    }

    /// Scans the contacts of the segment `[a, b]` (`a != b`) with the boundary.
    fn contacts(&self, a: &Point, b: &Point) -> Contacts {
        let n = self.verts.len();
        let mut c = Contacts::default();
        if n < 3 {
            return c;
        }
        let o_first = orient(a, b, &self.verts[0]);
        let mut o_prev = o_first;
        for i in 0..n {
            let p = &self.verts[i];
            let o_p = o_prev;
            let j = (i + 1) % n;
            let o_q = if j == 0 {
                o_first
            } else {
                orient(a, b, &self.verts[j])
            };
            o_prev = o_q;
            // Vertex i on the closed segment.
            if o_p == Ordering::Equal && on_collinear_segment(a, b, p) {
                let before = if p == a {
                    None
                } else {
                    Some(self.vertex_side(i, a))
                };
                let after = if p == b {
                    None
                } else {
                    Some(self.vertex_side(i, b))
                };
                c.add(before, after);
            }
            // Edge i's open interior strictly straddles the line ab.
            if (o_p == Ordering::Less && o_q == Ordering::Greater)
                || (o_p == Ordering::Greater && o_q == Ordering::Less)
            {
                let q = &self.verts[j];
                let oa = orient(p, q, a);
                let ob = orient(p, q, b);
                let side = |o: Ordering| {
                    if o == Ordering::Greater {
                        Side::In
                    } else {
                        Side::Out
                    }
                };
                if oa != Ordering::Equal && ob != Ordering::Equal {
                    if oa != ob {
                        c.add(Some(side(oa)), Some(side(ob)));
                    }
                } else if oa == Ordering::Equal {
                    c.add(None, Some(side(ob)));
                } else {
                    c.add(Some(side(oa)), None);
                }
            }
        }
        c
    }

    /// Whether the segment `[a, b]` meets the open interior.
    #[inline]
    pub(crate) fn segment_hits_interior(&self, a: &Point, b: &Point, seg: &Aabb) -> bool {
        if !self.aabb.overlaps_open(seg) {
            return false;
        }
        if a == b {
            return self.locate(a) == Location::Inside;
        }
        let c = self.contacts(a, b);
        c.interior || (!c.any && self.locate(a) == Location::Inside)
    }

    /// Whether the segment `[a, b]` meets the closed polygon.
    #[inline]
    fn segment_meets(&self, a: &Point, b: &Point, seg: &Aabb) -> bool {
        if !self.aabb.intersects(seg) {
            return false;
        }
        if self.locate(a) != Location::Outside || self.locate(b) != Location::Outside {
            return true;
        }
        if a == b {
            return false;
        }
        self.contacts(a, b).any
    }
}

/// The workspace prepared for the planner: prepared obstacle and region
/// shapes, which regions are relevant to the formula, and the transition rule.
///
/// Built once per (scenario, formula); every query is allocation-free.
#[derive(Clone, Debug)]
pub struct Geometry {
    min: Point,
    max: Point,
    obstacles: Vec<Shape>,
    regions: Vec<Shape>,
    relevant: Vec<bool>,
    /// Indices of the relevant regions.
    relevant_idx: Vec<usize>,
}

impl Geometry {
    /// Prepares `ws`; `relevant[i]` tells whether region `i`'s label is used
    /// by the formula (see [`Workspace::relevant`]). Missing entries count as
    /// not relevant.
    pub fn new(ws: &Workspace, relevant: Vec<bool>) -> Geometry {
        let mut relevant = relevant;
        relevant.resize(ws.regions.len(), false);
        let relevant_idx = (0..ws.regions.len()).filter(|&i| relevant[i]).collect();
        Geometry {
            min: ws.min,
            max: ws.max,
            obstacles: ws.obstacles.iter().map(Shape::new).collect(),
            regions: ws.regions.iter().map(|r| Shape::new(&r.polygon)).collect(),
            relevant,
            relevant_idx,
        }
    }

    /// `relevant[i]`: whether region `i` matters to the transition rule.
    pub fn relevant(&self) -> &[bool] {
        &self.relevant
    }

    /// Whether `p` lies in the closed bounds.
    #[inline]
    pub fn in_bounds(&self, p: &Point) -> bool {
        self.min.x <= p.x && p.x <= self.max.x && self.min.y <= p.y && p.y <= self.max.y
    }

    /// Whether `p` is in the bounds and in no obstacle's interior.
    #[inline]
    pub fn is_free(&self, p: &Point) -> bool {
        self.in_bounds(p)
            && self
                .obstacles
                .iter()
                .all(|o| o.locate(p) != Location::Inside)
    }

    /// Index of the region containing `p` (boundary included), if any.
    #[inline]
    pub fn region_at(&self, p: &Point) -> Option<usize> {
        self.regions
            .iter()
            .position(|r| r.locate(p) != Location::Outside)
    }

    /// Index of the *relevant* region containing `p`, if any: the label the
    /// planner's automaton sees (irrelevant regions read as unlabeled).
    #[inline]
    pub fn relevant_region_at(&self, p: &Point) -> Option<usize> {
        self.relevant_idx
            .iter()
            .copied()
            .find(|&i| self.regions[i].locate(p) != Location::Outside)
    }

    /// Whether the segment `[a, b]` avoids every obstacle's interior and the
    /// endpoints lie in the bounds (the bounds are convex, so then the whole
    /// segment does).
    #[inline]
    pub fn segment_free(&self, a: &Point, b: &Point) -> bool {
        if !self.in_bounds(a) || !self.in_bounds(b) {
            return false;
        }
        let seg = Aabb::of_segment(a, b);
        !self
            .obstacles
            .iter()
            .any(|o| o.segment_hits_interior(a, b, &seg))
    }

    /// Why the move `a -> b` breaks the transition rule of [`segment_ok`](Self::segment_ok),
    /// or `None` when it does not: for explaining a rejected extension, off the
    /// hot path (it repeats the checks of `segment_ok`).
    pub fn segment_fault(&self, a: &Point, b: &Point) -> Option<SegmentFault> {
        if self.segment_ok(a, b) {
            return None;
        }
        if !self.in_bounds(a) || !self.in_bounds(b) {
            return Some(SegmentFault::OutOfBounds);
        }
        let seg = Aabb::of_segment(a, b);
        if let Some(i) = self
            .obstacles
            .iter()
            .position(|o| o.segment_hits_interior(a, b, &seg))
        {
            return Some(SegmentFault::Obstacle(i));
        }
        let la = self.relevant_region_at(a);
        let lb = self.relevant_region_at(b);
        let region = self
            .relevant_idx
            .iter()
            .copied()
            .find(|&i| la != Some(i) && lb != Some(i) && self.regions[i].segment_meets(a, b, &seg))
            .or(la)
            .or(lb)
            .unwrap_or(0);
        Some(SegmentFault::Label(region))
    }

    /// The paper's transition rule for the move `a -> b`: collision-free
    /// (obstacle boundaries may be touched) and at most one change of the
    /// relevant label along the segment, so the robot's trace along it is
    /// exactly `L(a) L(b)` (see the module documentation).
    pub fn segment_ok(&self, a: &Point, b: &Point) -> bool {
        if !self.segment_free(a, b) {
            return false;
        }
        let la = self.relevant_region_at(a);
        let lb = self.relevant_region_at(b);
        if la.is_some() && lb.is_some() && la != lb {
            // Disjoint closed regions: the label would pass through "none".
            return false;
        }
        if a == b {
            return true;
        }
        let seg = Aabb::of_segment(a, b);
        for &i in &self.relevant_idx {
            let r = &self.regions[i];
            let in_a = la == Some(i);
            let in_b = lb == Some(i);
            if !in_a && !in_b {
                if r.segment_meets(a, b, &seg) {
                    return false;
                }
            } else if !r.convex {
                let c = r.contacts(a, b);
                let ok = if in_a && !in_b {
                    // segment ∩ R = [0, t1]: never re-entered from outside.
                    !c.entered
                } else {
                    // Both in R: never leaves. Only b in R: [t0, 1], never left.
                    !c.exited
                };
                if !ok {
                    return false;
                }
            }
            // Convex region with an endpoint inside: its intersection with
            // the segment is connected (and is the whole segment when both
            // endpoints are inside).
        }
        true
    }
}

/// Why a segment breaks the transition rule ([`Geometry::segment_fault`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentFault {
    /// An endpoint lies outside the workspace's bounds.
    OutOfBounds,
    /// The segment crosses the interior of this obstacle (index into the workspace's obstacles).
    Obstacle(usize),
    /// The label would change more than once along the segment: it passes
    /// through this region (index into the workspace's regions), or leaves and
    /// re-enters it, so the robot's trace would not be `L(a) L(b)`.
    Label(usize),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sq(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon::rectangle(Point::new(x0, y0), Point::new(x1, y1))
    }

    #[test]
    fn orientation_normalised() {
        let mut p = sq(0.0, 0.0, 1.0, 1.0);
        p.vertices.reverse();
        let s = Shape::new(&p);
        assert!(s.convex);
        assert_eq!(s.locate(&Point::new(0.5, 0.5)), Location::Inside);
    }

    #[test]
    fn obstacle_corner_cases() {
        let s = Shape::new(&sq(0.25, 0.25, 0.75, 0.75));
        let hit = |a: (f64, f64), b: (f64, f64)| {
            let (a, b) = (Point::new(a.0, a.1), Point::new(b.0, b.1));
            s.segment_hits_interior(&a, &b, &Aabb::of_segment(&a, &b))
        };
        // Along an edge, beyond both ends.
        assert!(!hit((0.0, 0.25), (1.0, 0.25)));
        // Grazing a corner diagonally from outside.
        assert!(!hit((0.0, 0.5), (0.5, 1.0)));
        // Through a corner into the interior.
        assert!(hit((0.0, 0.0), (0.5, 0.5)));
        // Diagonal through two corners.
        assert!(hit((0.25, 0.25), (0.75, 0.75)));
        // Ending on the boundary from outside.
        assert!(!hit((0.0, 0.5), (0.25, 0.5)));
        // Crossing.
        assert!(hit((0.0, 0.5), (1.0, 0.5)));
        // Entirely inside.
        assert!(hit((0.4, 0.4), (0.5, 0.5)));
    }
}
