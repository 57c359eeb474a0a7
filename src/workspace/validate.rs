//! The workspace rules of the scenario format, checked exactly.
//!
//! In order: coordinates are finite; the bounds are well-formed (`min < max`
//! on both axes); every polygon has at least 3 vertices, is simple (no
//! repeated vertex, no zero-length edge, non-adjacent edges disjoint,
//! adjacent edges sharing only their common vertex, not all vertices
//! collinear) and lies in the bounds; region labels are identifiers (not an
//! LTL keyword) and unique; regions are pairwise disjoint as closed sets
//! (touching counts as overlap); no region meets an obstacle's interior
//! (touching an obstacle's boundary is fine); the start is in the bounds and
//! not in an obstacle's interior (on a region, or an obstacle's boundary, is
//! fine). The first broken rule is reported as a [`Violation`] naming the rule
//! and the item.

use super::Geometry;
use super::broad::{Buckets, CellGrid};
use super::geometry::Shape;
use super::predicates::{Location, locate, orient, same_direction, segments_intersect};
use super::{Aabb, Point, Polygon, Workspace};

/// Polygons of at most this many vertices are checked pair by pair.
const SMALL: usize = 32;
use std::cmp::Ordering;
use std::fmt;

/// A rule of the scenario format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rule {
    /// Every coordinate is a finite number (TOML allows `nan` and `inf`).
    FiniteCoordinates,
    /// `bounds = [[xmin, ymin], [xmax, ymax]]` with `xmin < xmax`, `ymin < ymax`.
    BoundsWellFormed,
    /// A polygon has at least 3 vertices.
    EnoughVertices,
    /// A polygon is simple (not self-intersecting, non-zero area).
    SimplePolygon,
    /// A polygon lies inside the bounds.
    PolygonInBounds,
    /// A region label is an identifier (`[A-Za-z_][A-Za-z0-9_]*`, not an LTL keyword).
    LabelIsIdentifier,
    /// Region labels are unique.
    UniqueLabels,
    /// Regions are pairwise disjoint (closed sets: touching counts).
    RegionsDisjoint,
    /// Regions do not overlap an obstacle's interior.
    RegionsClearOfObstacles,
    /// The start lies inside the bounds.
    StartInBounds,
    /// The start lies in free space (not inside an obstacle).
    StartFree,
    /// The formula is not empty.
    FormulaPresent,
    /// Every formula proposition is backed by a region.
    PropositionsBacked,
    /// A `[planner]` parameter is in its range (probabilities in [0, 1], sizes > 0).
    PlannerParameter,
}

impl Rule {
    /// Short statement of the rule, as it appears in error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Rule::FiniteCoordinates => "coordinates are not finite numbers",
            Rule::BoundsWellFormed => "not well-formed, need min < max on both axes",
            Rule::EnoughVertices => "polygon has fewer than 3 vertices",
            Rule::SimplePolygon => "polygon is not simple",
            Rule::PolygonInBounds => "polygon is not inside the bounds",
            Rule::LabelIsIdentifier => "label is not an identifier",
            Rule::UniqueLabels => "label is not unique",
            Rule::RegionsDisjoint => "regions are not disjoint (touching counts as overlap)",
            Rule::RegionsClearOfObstacles => "region overlaps an obstacle's interior",
            Rule::StartInBounds => "outside the bounds",
            Rule::StartFree => "not in free space",
            Rule::FormulaPresent => "empty",
            Rule::PropositionsBacked => "formula proposition has no region",
            Rule::PlannerParameter => "planner parameter out of range",
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// One broken rule: which rule, which item (`"obstacle 2"`, `"region 0 (l1)"`,
/// `"bounds"`, `"start"`, ...) and the specifics.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// The rule broken.
    pub rule: Rule,
    /// The offending item, numbered from 0 in file order.
    pub item: String,
    /// The specifics (which edges cross, which vertex is outside, ...).
    pub detail: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.detail.is_empty() {
            write!(f, "{}: {}", self.item, self.rule)
        } else {
            write!(f, "{}: {} ({})", self.item, self.rule, self.detail)
        }
    }
}

impl std::error::Error for Violation {}

fn violation(rule: Rule, item: impl Into<String>, detail: impl Into<String>) -> Violation {
    Violation {
        rule,
        item: item.into(),
        detail: detail.into(),
    }
}

/// Names used in messages: `obstacle 2`, `region 1 (l2)`.
pub(crate) fn obstacle_name(i: usize) -> String {
    format!("obstacle {i}")
}

pub(crate) fn region_name(ws: &Workspace, i: usize) -> String {
    match ws.regions.get(i) {
        Some(r) => format!("region {i} ({})", r.label),
        None => format!("region {i}"),
    }
}

fn fmt_point(p: &Point) -> String {
    format!("({}, {})", p.x, p.y)
}

/// Words the LTL parser reserves: a region cannot be named after them.
pub const RESERVED_WORDS: &[&str] = &["true", "false", "X", "F", "G", "U", "R", "W", "M", "V"];

/// Whether `s` can name an atomic proposition: `[A-Za-z_][A-Za-z0-9_]*`,
/// and not one of [`RESERVED_WORDS`].
pub fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    let first_ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_');
    first_ok && chars.all(|c| c.is_ascii_alphanumeric() || c == '_') && !RESERVED_WORDS.contains(&s)
}

/// Checks that `poly` is a simple polygon with at least 3 vertices; the
/// error detail names the vertices or edges at fault.
pub fn check_simple(poly: &Polygon) -> Result<(), (Rule, String)> {
    let v = &poly.vertices;
    let n = v.len();
    if n < 3 {
        return Err((Rule::EnoughVertices, format!("it has {n}")));
    }
    if let Some(i) = v.iter().position(|p| !p.x.is_finite() || !p.y.is_finite()) {
        return Err((
            Rule::FiniteCoordinates,
            format!("vertex {i} is {}", fmt_point(&v[i])),
        ));
    }
    for i in 0..n {
        let j = (i + 1) % n;
        if v[i] == v[j] {
            return Err((
                Rule::SimplePolygon,
                format!("vertex {j} repeats vertex {i}: edge {i} has zero length"),
            ));
        }
    }
    if (2..n).all(|k| orient(&v[0], &v[1], &v[k]) == Ordering::Equal) {
        return Err((
            Rule::SimplePolygon,
            "zero area: all vertices are collinear".to_string(),
        ));
    }
    let fault = |i: usize, j: usize| -> Option<String> {
        let (a, b) = (&v[i], &v[(i + 1) % n]);
        let (c, d) = (&v[j], &v[(j + 1) % n]);
        let adjacent_next = j == i + 1;
        let adjacent_prev = i == 0 && j == n - 1;
        if adjacent_next || adjacent_prev {
            // Shared vertex s; the edges overlap beyond it iff collinear
            // and pointing the same way from s.
            let (s, x, y) = if adjacent_next { (b, a, d) } else { (a, b, c) };
            (orient(s, x, y) == Ordering::Equal && same_direction(s, x, y))
                .then(|| format!("edges {i} and {j} overlap"))
        } else {
            segments_intersect(a, b, c, d).then(|| format!("edges {i} and {j} intersect"))
        }
    };
    if n <= SMALL {
        for i in 0..n {
            for j in (i + 1)..n {
                if let Some(detail) = fault(i, j) {
                    return Err((Rule::SimplePolygon, detail));
                }
            }
        }
        return Ok(());
    }
    // Many edges: only pairs listed in a common cell of a grid can meet (a
    // common point has one cell, which both list). The first pair in the
    // order of the scan above is reported, as the scan would.
    let grid = CellGrid::new(poly.aabb().min, poly.aabb().max, n);
    let mut pairs = Vec::with_capacity(3 * n);
    for i in 0..n {
        grid.segment_cells(&v[i], &v[(i + 1) % n], |c| {
            pairs.push((c as u32, i as u32));
            true
        });
    }
    let cells = Buckets::new(grid.len(), pairs);
    let mut first: Option<(usize, usize, String)> = None;
    for c in 0..grid.len() {
        let es = cells.get(c);
        for (x, &i) in es.iter().enumerate() {
            for &j in &es[x + 1..] {
                let (i, j) = (i.min(j) as usize, i.max(j) as usize);
                if i == j || first.as_ref().is_some_and(|f| (f.0, f.1) <= (i, j)) {
                    continue;
                }
                if let Some(detail) = fault(i, j) {
                    first = Some((i, j, detail));
                }
            }
        }
    }
    match first {
        Some((_, _, detail)) => Err((Rule::SimplePolygon, detail)),
        None => Ok(()),
    }
}

/// A point of the open interior of a simple polygon: the centroid of an ear
/// at the lowest-leftmost (strictly convex) vertex, or the midpoint of the
/// diagonal from that vertex to the vertex inside its ear triangle farthest
/// from the ear's base. Exact up to the rounding of that one mean.
pub(crate) fn interior_point(shape: &Shape) -> Point {
    let v = &shape.verts;
    let n = v.len();
    let k = (0..n)
        .min_by(|&i, &j| v[i].y.total_cmp(&v[j].y).then(v[i].x.total_cmp(&v[j].x)))
        .unwrap_or(0);
    let (u, c, w) = (v[(k + n - 1) % n], v[k], v[(k + 1) % n]);
    let tri = [u, c, w];
    let mut best: Option<(f64, Point)> = None;
    for (i, p) in v.iter().enumerate() {
        if i == k || i == (k + 1) % n || i == (k + n - 1) % n {
            continue;
        }
        if locate(&tri, p) != Location::Outside {
            // Distance from line uw, up to a constant factor.
            let d = ((w - u).perp(&(p - u))).abs();
            if best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, *p));
            }
        }
    }
    match best {
        None => Point::from((u.coords + c.coords + w.coords) / 3.0),
        Some((_, p)) => Point::from((c.coords + p.coords) / 2.0),
    }
}

/// Whether the closed polygons share a point.
fn closed_polygons_meet(a: &Shape, b: &Shape) -> bool {
    if !a.aabb.intersects(&b.aabb) {
        return false;
    }
    let (na, nb) = (a.verts.len(), b.verts.len());
    for i in 0..na {
        for j in 0..nb {
            if segments_intersect(
                &a.verts[i],
                &a.verts[(i + 1) % na],
                &b.verts[j],
                &b.verts[(j + 1) % nb],
            ) {
                return true;
            }
        }
    }
    // No boundary contact: one inside the other, or apart.
    a.locate(&b.verts[0]) != Location::Outside || b.locate(&a.verts[0]) != Location::Outside
}

/// Whether closed `region` meets the open interior of `obstacle`: some
/// region edge enters the obstacle's interior, or (no edge does, so the
/// obstacle's connected interior lies wholly inside or wholly outside the
/// region) an interior point of the obstacle lies in the region.
fn region_meets_obstacle_interior(region: &Shape, obstacle: &Shape) -> bool {
    if !region.aabb.overlaps_open(&obstacle.aabb) {
        return false;
    }
    let n = region.verts.len();
    for i in 0..n {
        let (a, b) = (&region.verts[i], &region.verts[(i + 1) % n]);
        if obstacle.segment_hits_interior(a, b, &Aabb::of_segment(a, b)) {
            return true;
        }
    }
    region.locate(&interior_point(obstacle)) != Location::Outside
}

/// Whether the closed polygon `closed` meets the open interior of the
/// polygon `open` (both simple): the test of "a region is clear of an
/// obstacle", for any two polygons.
pub fn closed_meets_open(closed: &Polygon, open: &Polygon) -> bool {
    region_meets_obstacle_interior(&Shape::new(closed), &Shape::new(open))
}

/// Checks the workspace rules (see the module documentation), in order:
/// the bounds and start coordinates, each polygon, the labels, the regions
/// against each other and against the obstacles, then the start.
pub fn validate_workspace(ws: &Workspace) -> Result<(), Violation> {
    check_bounds(ws)?;
    let bounds = Aabb {
        min: ws.min,
        max: ws.max,
    };
    check_polygons(ws, &bounds)?;
    check_labels(ws)?;
    // The obstacles' broad phase: each region meets only the obstacles near
    // its box (in index order, as a scan of every pair would find them).
    let geometry = Geometry::new(ws, Vec::new());
    let regions: Vec<Shape> = ws.regions.iter().map(|r| Shape::new(&r.polygon)).collect();
    check_regions_disjoint(ws, &regions)?;
    check_regions_clear(ws, &geometry, &regions)?;
    check_start(ws, &bounds, &geometry)
}

/// The bounds and the start have finite coordinates, and the bounds are
/// well-formed (`min < max` on both axes).
fn check_bounds(ws: &Workspace) -> Result<(), Violation> {
    for (name, p) in [
        ("bounds", &ws.min),
        ("bounds", &ws.max),
        ("start", &ws.start),
    ] {
        if !p.x.is_finite() || !p.y.is_finite() {
            return Err(violation(
                Rule::FiniteCoordinates,
                name,
                format!("{} is not finite", fmt_point(p)),
            ));
        }
    }
    if !(ws.min.x < ws.max.x && ws.min.y < ws.max.y) {
        return Err(violation(
            Rule::BoundsWellFormed,
            "bounds",
            format!("min {} and max {}", fmt_point(&ws.min), fmt_point(&ws.max)),
        ));
    }
    Ok(())
}

/// Every obstacle, then every region, is simple ([`check_simple`]) and lies
/// in `bounds`.
fn check_polygons(ws: &Workspace, bounds: &Aabb) -> Result<(), Violation> {
    let polys = ws
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| (obstacle_name(i), o))
        .chain(
            ws.regions
                .iter()
                .enumerate()
                .map(|(i, r)| (region_name(ws, i), &r.polygon)),
        );
    for (name, poly) in polys {
        check_simple(poly).map_err(|(rule, detail)| violation(rule, name.clone(), detail))?;
        if let Some(k) = poly.vertices.iter().position(|p| !bounds.contains(p)) {
            return Err(violation(
                Rule::PolygonInBounds,
                name,
                format!(
                    "vertex {k} {} lies outside the bounds [{}, {}]",
                    fmt_point(&poly.vertices[k]),
                    fmt_point(&ws.min),
                    fmt_point(&ws.max)
                ),
            ));
        }
    }
    Ok(())
}

/// Each region's label is an identifier ([`is_identifier`]) that no earlier
/// region has.
fn check_labels(ws: &Workspace) -> Result<(), Violation> {
    for (i, r) in ws.regions.iter().enumerate() {
        if !is_identifier(&r.label) {
            return Err(violation(
                Rule::LabelIsIdentifier,
                format!("region {i}"),
                format!(
                    "{:?} must match [A-Za-z_][A-Za-z0-9_]* and not be one of {}",
                    r.label,
                    RESERVED_WORDS.join(" ")
                ),
            ));
        }
        if let Some(j) = ws.regions[..i].iter().position(|s| s.label == r.label) {
            return Err(violation(
                Rule::UniqueLabels,
                region_name(ws, i),
                format!("region {j} has the same label"),
            ));
        }
    }
    Ok(())
}

/// No two closed `regions` (the workspace's, as shapes) share a point: the
/// first pair `(i, j)`, `i < j`, that does is reported.
fn check_regions_disjoint(ws: &Workspace, regions: &[Shape]) -> Result<(), Violation> {
    for i in 0..regions.len() {
        for j in (i + 1)..regions.len() {
            if closed_polygons_meet(&regions[i], &regions[j]) {
                return Err(violation(
                    Rule::RegionsDisjoint,
                    format!("{} and {}", region_name(ws, i), region_name(ws, j)),
                    "they overlap or touch",
                ));
            }
        }
    }
    Ok(())
}

/// No region meets an obstacle's interior, testing only the obstacles near
/// each region's box.
fn check_regions_clear(
    ws: &Workspace,
    geometry: &Geometry,
    regions: &[Shape],
) -> Result<(), Violation> {
    let obstacles = geometry.obstacle_shapes();
    for (i, r) in regions.iter().enumerate() {
        for j in geometry.obstacles_near(&r.aabb) {
            if region_meets_obstacle_interior(r, &obstacles[j]) {
                return Err(violation(
                    Rule::RegionsClearOfObstacles,
                    region_name(ws, i),
                    format!("it overlaps the interior of obstacle {j}"),
                ));
            }
        }
    }
    Ok(())
}

/// The start lies in `bounds` and in no obstacle's interior.
fn check_start(ws: &Workspace, bounds: &Aabb, geometry: &Geometry) -> Result<(), Violation> {
    if !bounds.contains(&ws.start) {
        return Err(violation(
            Rule::StartInBounds,
            "start",
            format!(
                "{} is outside [{}, {}]",
                fmt_point(&ws.start),
                fmt_point(&ws.min),
                fmt_point(&ws.max)
            ),
        ));
    }
    let at_start = Aabb {
        min: ws.start,
        max: ws.start,
    };
    let obstacles = geometry.obstacle_shapes();
    if let Some(j) = geometry
        .obstacles_near(&at_start)
        .into_iter()
        .find(|&j| obstacles[j].locate(&ws.start) == Location::Inside)
    {
        return Err(violation(
            Rule::StartFree,
            "start",
            format!("{} is inside obstacle {j}", fmt_point(&ws.start)),
        ));
    }
    Ok(())
}
