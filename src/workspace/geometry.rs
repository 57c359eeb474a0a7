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
//! A broad phase (`super::broad`) picks what to test: a grid over the
//! workspace lists the obstacle edges near each cell and the obstacles whose
//! box covers it, so a segment query tests only the edges along the segment
//! (stopping at the first that enters an interior) and a point query only
//! the obstacles around the point; a polygon of many vertices has its own
//! grid of edges for point location and contacts. Those tests are the exact
//! ones above, so every answer is the one a scan of every edge gives. No
//! allocation happens per call.

use super::broad::{Buckets, CellGrid};
use super::predicates::{Location, locate, on_collinear_segment, orient, same_direction};
use super::{Aabb, Point, Polygon, Workspace};
use std::cmp::Ordering;

/// Polygons with more vertices than this get their own grid of edges
/// ([`ShapeIndex`]) for point location and segment contacts.
const INDEXED: usize = 48;

/// Up to this many obstacle edges in all, queries scan every obstacle (each
/// box first): as fast as a grid there, and the same answers.
const SCAN_EDGES: usize = 256;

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
    pub(crate) convex: bool,
    /// The edge grid of a polygon of more than [`INDEXED`] vertices.
    index: Option<Box<ShapeIndex>>,
}

/// A grid over one polygon's box listing the edges that may touch each
/// cell, each with the previous column (in the same row) it is listed in
/// (`u32::MAX` for none), so that a rightward ray counts it once.
#[derive(Clone, Debug)]
struct ShapeIndex {
    grid: CellGrid,
    edges: Buckets<(u32, u32)>,
}

impl ShapeIndex {
    fn new(verts: &[Point], aabb: &Aabb) -> ShapeIndex {
        let n = verts.len();
        let grid = CellGrid::new(aabb.min, aabb.max, n);
        let nx = grid.nx;
        let mut cells: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * n);
        for i in 0..n {
            grid.segment_cells(&verts[i], &verts[(i + 1) % n], |c| {
                cells.push(((c / nx) as u32, (c % nx) as u32, i as u32));
                true
            });
        }
        cells.sort_by_key(|&(row, col, e)| (e, row, col));
        cells.dedup();
        let mut pairs = Vec::with_capacity(cells.len());
        for k in 0..cells.len() {
            let (row, col, e) = cells[k];
            let prev = match k.checked_sub(1).map(|j| cells[j]) {
                Some((r, c, f)) if f == e && r == row => c,
                _ => u32::MAX,
            };
            pairs.push((row * nx as u32 + col, (e, prev)));
        }
        ShapeIndex {
            edges: Buckets::new(grid.len(), pairs),
            grid,
        }
    }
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
        let index = (verts.len() > INDEXED).then(|| Box::new(ShapeIndex::new(&verts, &aabb)));
        Shape {
            verts,
            aabb,
            convex,
            index,
        }
    }

    /// Exact location of `p` through the edge grid: the edges of `p`'s cell
    /// for the boundary, then the crossing number of a rightward ray over
    /// the cells of `p`'s row from `p`'s column, each edge counted at the
    /// first of them it is listed in (the rule of [`locate`]).
    fn locate_indexed(&self, ix: &ShapeIndex, p: &Point) -> Location {
        let n = self.verts.len();
        let (col0, row) = (ix.grid.ix(p.x), ix.grid.iy(p.y));
        let nx = ix.grid.nx;
        for &(e, _) in ix.edges.get(row * nx + col0) {
            let (a, b) = (&self.verts[e as usize], &self.verts[(e as usize + 1) % n]);
            if Aabb::of_segment(a, b).contains(p) && orient(a, b, p) == Ordering::Equal {
                return Location::Boundary;
            }
        }
        let mut inside = false;
        for col in col0..nx {
            for &(e, prev) in ix.edges.get(row * nx + col) {
                if col != col0 && prev != u32::MAX && (prev as usize) >= col0 {
                    continue;
                }
                let (a, b) = (&self.verts[e as usize], &self.verts[(e as usize + 1) % n]);
                if (a.y > p.y) != (b.y > p.y) && a.x.max(b.x) >= p.x {
                    let o = orient(a, b, p);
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
        }
        if inside {
            Location::Inside
        } else {
            Location::Outside
        }
    }

    /// Exact location of a point.
    #[inline]
    pub(crate) fn locate(&self, p: &Point) -> Location {
        if !self.aabb.contains(p) {
            return Location::Outside;
        }
        if let Some(ix) = &self.index {
            return self.locate_indexed(ix, p);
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

    /// The contacts of edge `i` (from vertex `i` to `i + 1`) with the
    /// segment `[a, b]` (`a != b`): vertex `i` on the segment, or the edge's
    /// open interior crossing it; `o_p`, `o_q` are the orientations of the
    /// edge's ends with respect to `ab`.
    #[inline]
    fn edge_contact(
        &self,
        i: usize,
        a: &Point,
        b: &Point,
        o_p: Ordering,
        o_q: Ordering,
        c: &mut Contacts,
    ) {
        let j = (i + 1) % self.verts.len();
        let p = &self.verts[i];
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

    /// [`Shape::edge_contact`] of edge `i`, with the orientations computed,
    /// skipped when the edge's box misses the segment's (no common point).
    #[inline]
    fn edge_contact_of(&self, i: usize, a: &Point, b: &Point, seg: &Aabb, c: &mut Contacts) {
        let (p, q) = (&self.verts[i], &self.verts[(i + 1) % self.verts.len()]);
        if !Aabb::of_segment(p, q).intersects(seg) {
            return;
        }
        self.edge_contact(i, a, b, orient(a, b, p), orient(a, b, q), c);
    }

    /// Whether edge `i` has a contact with `[a, b]` (`a != b`) with the
    /// segment in the open interior just before or after it.
    #[inline]
    pub(crate) fn edge_enters(&self, i: usize, a: &Point, b: &Point, seg: &Aabb) -> bool {
        let mut c = Contacts::default();
        self.edge_contact_of(i, a, b, seg, &mut c);
        c.interior
    }

    /// Scans the contacts of the segment `[a, b]` (`a != b`) with the boundary.
    fn contacts(&self, a: &Point, b: &Point) -> Contacts {
        let n = self.verts.len();
        let mut c = Contacts::default();
        if n < 3 {
            return c;
        }
        if let Some(ix) = &self.index {
            // Only the edges listed in the cells the segment may touch can
            // have a contact; an edge met twice only repeats its flags.
            let seg = Aabb::of_segment(a, b);
            ix.grid.segment_cells(a, b, |cell| {
                for &(e, _) in ix.edges.get(cell) {
                    self.edge_contact_of(e as usize, a, b, &seg, &mut c);
                }
                true
            });
            return c;
        }
        let o_first = orient(a, b, &self.verts[0]);
        let mut o_prev = o_first;
        for i in 0..n {
            let o_p = o_prev;
            let j = (i + 1) % n;
            let o_q = if j == 0 {
                o_first
            } else {
                orient(a, b, &self.verts[j])
            };
            o_prev = o_q;
            self.edge_contact(i, a, b, o_p, o_q, &mut c);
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
    /// The broad phase over the obstacles (`None`: few enough to scan).
    index: Option<ObstacleIndex>,
}

/// A grid over the workspace listing, per cell, the obstacle edges that may
/// touch it (`(obstacle, edge)`) and the obstacles whose box covers it.
#[derive(Clone, Debug)]
struct ObstacleIndex {
    grid: CellGrid,
    edges: Buckets<(u32, u32)>,
    shapes: Buckets<u32>,
}

impl ObstacleIndex {
    fn new(ws: &Workspace, obstacles: &[Shape]) -> ObstacleIndex {
        let mut bb = Aabb {
            min: ws.min,
            max: ws.max,
        };
        for o in obstacles {
            if o.aabb.min.x <= o.aabb.max.x {
                bb.min.x = bb.min.x.min(o.aabb.min.x);
                bb.min.y = bb.min.y.min(o.aabb.min.y);
                bb.max.x = bb.max.x.max(o.aabb.max.x);
                bb.max.y = bb.max.y.max(o.aabb.max.y);
            }
        }
        let edges: usize = obstacles.iter().map(|o| o.verts.len()).sum();
        let grid = CellGrid::new(bb.min, bb.max, edges / 8);
        let mut edge_pairs = Vec::with_capacity(3 * edges);
        let mut shape_pairs = Vec::new();
        for (s, o) in obstacles.iter().enumerate() {
            let n = o.verts.len();
            if n < 3 {
                continue;
            }
            for i in 0..n {
                grid.segment_cells(&o.verts[i], &o.verts[(i + 1) % n], |c| {
                    edge_pairs.push((c as u32, (s as u32, i as u32)));
                    true
                });
            }
            grid.box_cells(&o.aabb, |c| shape_pairs.push((c as u32, s as u32)));
        }
        ObstacleIndex {
            edges: Buckets::new(grid.len(), edge_pairs),
            shapes: Buckets::new(grid.len(), shape_pairs),
            grid,
        }
    }
}

impl Geometry {
    /// Prepares `ws`; `relevant[i]` tells whether region `i`'s label is used
    /// by the formula (see [`Workspace::relevant`]). Missing entries count as
    /// not relevant.
    pub fn new(ws: &Workspace, relevant: Vec<bool>) -> Geometry {
        let mut relevant = relevant;
        relevant.resize(ws.regions.len(), false);
        let relevant_idx = (0..ws.regions.len()).filter(|&i| relevant[i]).collect();
        let obstacles: Vec<Shape> = ws.obstacles.iter().map(Shape::new).collect();
        let edges: usize = obstacles.iter().map(|o| o.verts.len()).sum();
        let index = (edges > SCAN_EDGES).then(|| ObstacleIndex::new(ws, &obstacles));
        Geometry {
            min: ws.min,
            max: ws.max,
            obstacles,
            regions: ws.regions.iter().map(|r| Shape::new(&r.polygon)).collect(),
            relevant,
            relevant_idx,
            index,
        }
    }

    /// The prepared obstacles.
    pub(crate) fn obstacle_shapes(&self) -> &[Shape] {
        &self.obstacles
    }

    /// Indices of the obstacles whose box may contain a point of the box
    /// `bb` (ascending, without repeats): a superset of those it meets.
    pub(crate) fn obstacles_near(&self, bb: &Aabb) -> Vec<usize> {
        let Some(index) = &self.index else {
            return (0..self.obstacles.len())
                .filter(|&s| self.obstacles[s].aabb.intersects(bb))
                .collect();
        };
        let mut out = Vec::new();
        index.grid.box_cells(bb, |c| {
            out.extend(index.shapes.get(c).iter().map(|&s| s as usize));
        });
        out.sort_unstable();
        out.dedup();
        out.retain(|&s| self.obstacles[s].aabb.intersects(bb));
        out
    }

    /// Whether `p` lies in some obstacle's open interior.
    #[inline]
    fn in_obstacle(&self, p: &Point) -> bool {
        let Some(index) = &self.index else {
            return self
                .obstacles
                .iter()
                .any(|o| o.locate(p) == Location::Inside);
        };
        let c = index.grid.cell(p);
        index
            .shapes
            .get(c)
            .iter()
            .any(|&s| self.obstacles[s as usize].locate(p) == Location::Inside)
    }

    /// Whether no obstacle edge has a contact with `[a, b]` (`a != b`) with
    /// the segment in an obstacle's interior on either side: with `a` outside
    /// every interior, exactly whether the segment avoids them all.
    #[inline]
    pub(crate) fn segment_clear(&self, a: &Point, b: &Point) -> bool {
        let seg = Aabb::of_segment(a, b);
        let Some(index) = &self.index else {
            return !self
                .obstacles
                .iter()
                .any(|o| o.segment_hits_interior(a, b, &seg));
        };
        index.grid.segment_cells(a, b, |cell| {
            for &(s, e) in index.edges.get(cell) {
                let o = &self.obstacles[s as usize];
                if o.aabb.overlaps_open(&seg) && o.edge_enters(e as usize, a, b, &seg) {
                    return false;
                }
            }
            true
        })
    }

    /// An obstacle whose interior the segment `[a, b]` (`a != b`) enters,
    /// `None` when there is none: with `a` outside every interior, `None`
    /// exactly when [`Geometry::segment_clear`] holds. The one found first
    /// along the broad phase's cells from `a` (not necessarily the nearest).
    pub(crate) fn blocker(&self, a: &Point, b: &Point) -> Option<usize> {
        let seg = Aabb::of_segment(a, b);
        let Some(index) = &self.index else {
            return self
                .obstacles
                .iter()
                .position(|o| o.segment_hits_interior(a, b, &seg));
        };
        let mut found = None;
        index.grid.segment_cells(a, b, |cell| {
            for &(s, e) in index.edges.get(cell) {
                let o = &self.obstacles[s as usize];
                if o.aabb.overlaps_open(&seg) && o.edge_enters(e as usize, a, b, &seg) {
                    found = Some(s as usize);
                    return false;
                }
            }
            true
        });
        found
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
        self.in_bounds(p) && !self.in_obstacle(p)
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
        // An obstacle meets the segment iff `a` is in its interior or one of
        // its edges has a contact with an interior side (see the module docs):
        // the broad phase finds every edge that has a contact at all.
        if !self.in_bounds(a) || !self.in_bounds(b) {
            return false;
        }
        if self.index.is_none() {
            // Few obstacles: each one's box, then its contacts.
            let seg = Aabb::of_segment(a, b);
            return !self
                .obstacles
                .iter()
                .any(|o| o.segment_hits_interior(a, b, &seg));
        }
        !self.in_obstacle(a) && (a == b || self.segment_clear(a, b))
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

    /// The scan of every obstacle the broad phase replaces (the code before it).
    fn scan_free(g: &Geometry, a: &Point, b: &Point) -> bool {
        let seg = Aabb::of_segment(a, b);
        g.in_bounds(a)
            && g.in_bounds(b)
            && !g
                .obstacles
                .iter()
                .any(|o| o.segment_hits_interior(a, b, &seg))
    }

    /// Many rectangles on a 1/64 lattice (corners, shared edges and
    /// collinear runs everywhere), a round polygon of many vertices and a
    /// long comb: the broad phase gives exactly the scan's answers for
    /// segments and points on and off the lattice.
    #[test]
    fn broad_phase_answers_as_the_scan_does() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let q = |k: i32| f64::from(k) / 64.0;
        for round in 0..6 {
            let mut obstacles = Vec::new();
            for _ in 0..120 {
                let (x, y) = (rng.random_range(0..60), rng.random_range(0..60));
                let (w, h) = (rng.random_range(1..5), rng.random_range(1..5));
                obstacles.push(sq(q(x), q(y), q(x + w), q(y + h)));
            }
            // A round obstacle of 300 vertices (its own edge grid) and a comb.
            obstacles.push(Polygon {
                vertices: (0..300)
                    .map(|k| {
                        let t = std::f64::consts::TAU * f64::from(k) / 300.0;
                        Point::new(0.5 + 0.2 * t.cos(), 0.5 + 0.2 * t.sin())
                    })
                    .collect(),
            });
            let mut comb = vec![Point::new(q(2), q(2)), Point::new(q(62), q(2))];
            for k in (0..30).rev() {
                comb.push(Point::new(q(2 * k + 2), q(6)));
                comb.push(Point::new(q(2 * k + 1), q(6)));
                comb.push(Point::new(q(2 * k + 1), q(3)));
                comb.push(Point::new(q(2 * k), q(3)));
            }
            comb.pop();
            comb.pop();
            comb.push(Point::new(q(2), q(6)));
            obstacles.push(Polygon { vertices: comb });
            let ws = Workspace {
                min: Point::new(0.0, 0.0),
                max: Point::new(1.0, 1.0),
                start: Point::new(0.0, 0.0),
                obstacles,
                regions: Vec::new(),
            };
            let g = Geometry::new(&ws, Vec::new());
            assert!(g.index.is_some(), "round {round}: indexed");
            for _ in 0..4000 {
                let mut pt = || {
                    if rng.random_bool(0.7) {
                        Point::new(q(rng.random_range(0..=64)), q(rng.random_range(0..=64)))
                    } else {
                        Point::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0))
                    }
                };
                let (a, b) = (pt(), pt());
                let b = match rng.random_range(0..4) {
                    0 => Point::new(b.x, a.y),
                    1 => Point::new(a.x, b.y),
                    _ => b,
                };
                assert_eq!(g.segment_free(&a, &b), scan_free(&g, &a, &b), "{a} -> {b}");
                let free = g.in_bounds(&a)
                    && g.obstacles
                        .iter()
                        .all(|o| locate(&o.verts, &a) != Location::Inside);
                assert_eq!(g.is_free(&a), free, "{a}");
                assert_eq!(ws.is_free(&a), free, "{a}");
            }
        }
    }
}
