//! The workspace: plain polygon data and pure queries on it, the broad phase
//! that keeps those queries local, the labeling, the transition rule, the
//! random generator, rasterisation, the visibility graph, and ROS occupancy
//! maps traced into polygons ([`occupancy`]).
//!
//! # Conventions
//!
//! - The workspace `W` is the closed axis-aligned box `[min, max]`.
//! - Obstacles are **open** sets (the paper's `O` is open): a polygon's
//!   boundary is free space, so a robot may touch an obstacle or slide along
//!   its edges. Each obstacle is its own open set: two obstacles that share an
//!   edge leave that edge free (this is what the union of open sets is).
//! - Labeled regions are **closed** sets: a point on a region's boundary has
//!   that region's label. Regions are pairwise disjoint (touching counts as
//!   overlap) and clear of obstacles' interiors.
//! - Every boundary decision (on an edge or not, collinear or not, touching
//!   or crossing) is exact for the given `f64` coordinates ([`predicates`]).
//! - Items (obstacles, regions, vertices, edges) are numbered from 0 in file
//!   order; edge `i` of a polygon joins vertex `i` to vertex `i + 1` (mod n).
//!
//! parry2d 0.31 is built on `glam`'s `f32` vectors, so it can neither hold the
//! `f64` coordinates of [`Point`] nor decide their boundary cases exactly; the
//! shapes here are therefore our own plain polygons with precomputed AABBs
//! ([`Aabb`]), queried with the exact predicates of [`predicates`], in parry's
//! spirit (plain data, pure query functions, no hidden state).
//!
//! May import: nothing of the crate (plain shapes and pure queries) (the README's code map; `tests/structure.rs` checks it).

use nalgebra::Point2;
use rand::Rng;

mod broad;
pub mod floorplan;
pub mod generate;
pub mod geometry;
pub mod guide;
pub mod occupancy;
pub mod predicates;
pub mod raster;
pub mod trace;
pub mod validate;
pub mod visibility;

pub use geometry::{Geometry, SegmentFault};
pub use guide::{Guide, GuideMode, LazyGuide};

/// The planner's name for [`Geometry`]: the paper's transition rule.
pub type TransitionRule = Geometry;
pub use predicates::Location;
pub use raster::{Cell, Raster};
pub use validate::{Rule, Violation};
pub use visibility::VisibilityGraph;

/// A point of the plane.
pub type Point = Point2<f64>;

/// A simple polygon, vertices in order (either orientation), not repeated at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// The vertices.
    pub vertices: Vec<Point>,
}

/// A labeled region of interest.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The atomic proposition that holds inside (e.g. `l1`).
    pub label: String,
    /// Its closed polygon.
    pub polygon: Polygon,
}

/// A 2D workspace: bounds, polygonal obstacles and labeled regions.
#[derive(Clone, Debug, PartialEq)]
pub struct Workspace {
    /// Lower-left corner of the bounds.
    pub min: Point,
    /// Upper-right corner of the bounds.
    pub max: Point,
    /// The robot's start.
    pub start: Point,
    /// Obstacles (open sets: their boundary is free).
    pub obstacles: Vec<Polygon>,
    /// Labeled regions (closed sets), pairwise disjoint.
    pub regions: Vec<Region>,
}

/// A closed axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
}

impl Aabb {
    /// The bounding box of a set of points (an inverted, empty box when none).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Aabb {
        let mut min = Point::new(f64::INFINITY, f64::INFINITY);
        let mut max = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in points {
            min.x = min.x.min(p.x);
            min.y = min.y.min(p.y);
            max.x = max.x.max(p.x);
            max.y = max.y.max(p.y);
        }
        Aabb { min, max }
    }

    /// The bounding box of the segment `[a, b]`.
    #[inline]
    pub fn of_segment(a: &Point, b: &Point) -> Aabb {
        Aabb {
            min: Point::new(a.x.min(b.x), a.y.min(b.y)),
            max: Point::new(a.x.max(b.x), a.y.max(b.y)),
        }
    }

    /// Whether the closed boxes share a point (touching counts).
    #[inline]
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
    }

    /// Whether the open interiors overlap (touching does not count).
    #[inline]
    pub fn overlaps_open(&self, other: &Aabb) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// Whether `p` lies in the closed box.
    #[inline]
    pub fn contains(&self, p: &Point) -> bool {
        self.min.x <= p.x && p.x <= self.max.x && self.min.y <= p.y && p.y <= self.max.y
    }
}

impl Polygon {
    /// A polygon from `[x, y]` pairs.
    pub fn from_coords(coords: &[[f64; 2]]) -> Polygon {
        Polygon {
            vertices: coords.iter().map(|c| Point::new(c[0], c[1])).collect(),
        }
    }

    /// An axis-aligned rectangle, counter-clockwise from the lower-left corner.
    pub fn rectangle(min: Point, max: Point) -> Polygon {
        Polygon {
            vertices: vec![min, Point::new(max.x, min.y), max, Point::new(min.x, max.y)],
        }
    }

    /// The bounding box of the vertices.
    pub fn aabb(&self) -> Aabb {
        Aabb::of_points(&self.vertices)
    }

    /// The distance from `p` to the polygon's boundary (its edges).
    pub fn boundary_distance(&self, p: &Point) -> f64 {
        (p - self.nearest_boundary_point(p)).norm()
    }

    /// The point of the polygon's boundary nearest to `p` (the first vertex
    /// for a polygon without edges).
    pub fn nearest_boundary_point(&self, p: &Point) -> Point {
        let n = self.vertices.len();
        let mut best = (f64::INFINITY, self.vertices.first().copied().unwrap_or(*p));
        for i in 0..n {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            let ab = b - a;
            let len2 = ab.norm_squared();
            let t = if len2 > 0.0 {
                ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = a + ab * t;
            let d = (p - q).norm();
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }

    /// Signed area (positive when counter-clockwise), shoelace formula.
    pub fn signed_area(&self) -> f64 {
        let n = self.vertices.len();
        let mut s = 0.0;
        for i in 0..n {
            let a = &self.vertices[i];
            let b = &self.vertices[(i + 1) % n];
            s += a.x * b.y - b.x * a.y;
        }
        0.5 * s
    }

    /// The area centroid (the vertex mean for a zero-area polygon). The
    /// biased sampler aims at region centroids; [`VisibilityGraph::new`]
    /// precomputes shortest-path trees to exactly these points.
    pub fn centroid(&self) -> Point {
        let n = self.vertices.len();
        if n == 0 {
            return Point::origin();
        }
        // Relative to the first vertex for accuracy.
        let o = self.vertices[0];
        let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let p = self.vertices[i] - o;
            let q = self.vertices[(i + 1) % n] - o;
            let c = p.x * q.y - q.x * p.y;
            a2 += c;
            cx += (p.x + q.x) * c;
            cy += (p.y + q.y) * c;
        }
        if a2 == 0.0 {
            let mut m = nalgebra::Vector2::zeros();
            for v in &self.vertices {
                m += v.coords;
            }
            return Point::from(m / n as f64);
        }
        Point::new(o.x + cx / (3.0 * a2), o.y + cy / (3.0 * a2))
    }

    /// Where `p` lies with respect to this (closed) polygon, exactly.
    pub fn locate(&self, p: &Point) -> Location {
        predicates::locate(&self.vertices, p)
    }
}

impl Workspace {
    /// Index of the region containing `p` (boundary included), if any.
    pub fn region_at(&self, p: &Point) -> Option<usize> {
        self.regions
            .iter()
            .position(|r| r.polygon.locate(p) != Location::Outside)
    }

    /// Whether `p` is inside the bounds (boundary included) and outside
    /// every obstacle's interior (an obstacle's boundary is free). One pass
    /// over the vertices, no box computed ([`predicates::locate`] only
    /// orients the edges that can matter); for many queries on one
    /// workspace, [`Geometry::is_free`] answers the same through a broad phase.
    pub fn is_free(&self, p: &Point) -> bool {
        self.in_bounds(p)
            && self
                .obstacles
                .iter()
                .all(|o| o.locate(p) != Location::Inside)
    }

    /// Whether `p` lies in the closed bounds.
    pub fn in_bounds(&self, p: &Point) -> bool {
        Aabb {
            min: self.min,
            max: self.max,
        }
        .contains(p)
    }

    /// Extent of the bounds along x (1 for the unit square). The planner's
    /// step size and sampling distances are scaled by the problem's length
    /// scale (`Problem::length_scale`), not by this.
    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }

    /// Extent of the bounds along y.
    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }

    /// A point drawn uniformly from the free space, by rejection within the
    /// bounds. Gives up after a million rejections (free space of zero
    /// measure) and then returns the start, which validation guarantees free.
    pub fn sample_free<R: Rng + ?Sized>(&self, rng: &mut R) -> Point {
        self.sample_free_by(rng, |p| self.is_free(p))
    }

    /// [`Workspace::sample_free`] with `is_free` deciding which draws are
    /// free (see [`Workspace::try_sample_free_by`]).
    pub fn sample_free_by<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        is_free: impl Fn(&Point) -> bool,
    ) -> Point {
        self.try_sample_free_by(rng, 1_000_000, is_free)
            .unwrap_or(self.start)
    }

    /// Like [`Workspace::sample_free`], with at most `tries` draws.
    pub fn try_sample_free<R: Rng + ?Sized>(&self, rng: &mut R, tries: usize) -> Option<Point> {
        self.try_sample_free_by(rng, tries, |p| self.is_free(p))
    }

    /// Like [`Workspace::try_sample_free`], with `is_free` deciding which
    /// draws are free (e.g. a prepared [`Geometry`]'s indexed test, which
    /// answers as [`Workspace::is_free`] does): the same draws, in the same
    /// order.
    pub fn try_sample_free_by<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        tries: usize,
        is_free: impl Fn(&Point) -> bool,
    ) -> Option<Point> {
        let w = self.max - self.min;
        for _ in 0..tries {
            let p = Point::new(
                self.min.x + rng.random::<f64>() * w.x,
                self.min.y + rng.random::<f64>() * w.y,
            );
            if is_free(&p) {
                return Some(p);
            }
        }
        None
    }

    /// `relevant[i]` is whether region `i`'s label is among `props` (the
    /// formula's atomic propositions): the input of [`Geometry::new`].
    pub fn relevant(&self, props: &[String]) -> Vec<bool> {
        self.regions
            .iter()
            .map(|r| props.contains(&r.label))
            .collect()
    }

    /// Index of the region labeled `label`, if any.
    pub fn region_index(&self, label: &str) -> Option<usize> {
        self.regions.iter().position(|r| r.label == label)
    }

    /// Checks every workspace rule of the scenario format (see
    /// [`validate`]); the first broken rule is returned.
    pub fn validate(&self) -> Result<(), Violation> {
        validate::validate_workspace(self)
    }
}
