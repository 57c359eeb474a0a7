//! `nngtl import-map`: a ROS occupancy map plus a regions file make a
//! scenario.
//!
//! The regions file is a scenario without obstacles and bounds (TOML):
//!
//! ```toml
//! name = "office"                 # optional: the map file's stem
//! formula = "[]<> desk && []<> kitchen"
//!
//! [workspace]
//! start = [1.0, 2.5]              # map coordinates, metres
//!
//! [[workspace.regions]]
//! label = "desk"
//! polygon = [[3.0, 1.0], [3.5, 1.0], [3.5, 1.5], [3.0, 1.5]]
//!
//! [planner]                       # optional
//! ```
//!
//! The bounds are the map's extent and the obstacles its traced cells
//! ([`crate::workspace::occupancy::trace`]). Before tracing, the start and
//! every region must lie in the map and clear of obstacle cells (the message
//! names which, and where); after tracing, the assembled scenario must pass
//! every rule of the format (a region too close to a wall can overlap an
//! obstacle grown by the simplification: the message says so).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Deserialize;

use super::{PlannerConfig, Scenario, ScenarioError};
use crate::workspace::occupancy::{
    self, MapError, Occupancy, OccupancyMap, TraceError, TraceOptions, Traced,
};
use crate::workspace::validate::{self, Rule};
use crate::workspace::{Point, Polygon, Region, Workspace};

/// The result of an import.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The scenario, validated.
    pub scenario: Scenario,
    /// Its TOML, with a header comment saying where it came from: the text
    /// to write (reading it back gives the same scenario).
    pub text: String,
    /// That header comment.
    pub header: String,
    /// The map.
    pub map: OccupancyMap,
    /// What tracing found.
    pub traced: Traced,
    /// Seconds spent reading, tracing and checking.
    pub seconds: f64,
}

impl Imported {
    /// Names the map in the scenario (`[workspace] map`, as the scenario
    /// file will reach it: relative to the folder it is written to), so
    /// that recordings draw the occupancy grid under the workspace.
    pub fn refer_to_map(&mut self, map: impl Into<String>) {
        self.scenario.map = Some(map.into());
        self.text = format!("{}{}", self.header, self.scenario.to_toml());
        self.scenario.source = self.text.clone();
    }
}

/// `to` as reached from the folder `from`: relative when both resolve
/// (`..` where needed, `/` as separator), else `to` made absolute if it can
/// be, else as given.
pub fn relative_to(from: &Path, to: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).ok();
    let (Some(f), Some(t)) = (abs(from), abs(to)) else {
        return to.display().to_string();
    };
    let fc: Vec<_> = f.components().collect();
    let tc: Vec<_> = t.components().collect();
    let common = fc.iter().zip(&tc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return t.display().to_string();
    }
    let mut parts: Vec<String> = vec!["..".to_string(); fc.len() - common];
    parts.extend(
        tc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// Why an import failed: each names its file and the line, key or item.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The map (YAML or image) cannot be read.
    #[error(transparent)]
    Map(#[from] MapError),
    /// The map cannot be traced (e.g. it has no free cell).
    #[error("{}: {source}", .map.display())]
    Trace {
        /// The map's YAML file.
        map: PathBuf,
        /// Why.
        source: TraceError,
    },
    /// The regions file cannot be read.
    #[error("{}: cannot read the regions file: {source}", .path.display())]
    RegionsIo {
        /// The regions file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The regions file is not valid TOML, or has a key missing, unknown or of the wrong type.
    #[error("{}{}: invalid regions TOML: {message}", .path.display(), match .line_column { Some((l, c)) => format!(":{l}:{c}"), None => String::new() })]
    RegionsToml {
        /// The regions file.
        path: PathBuf,
        /// 1-based line and column, when known.
        line_column: Option<(usize, usize)>,
        /// toml's message.
        message: String,
    },
    /// The start or a region does not fit the map.
    #[error("{}: {item}: {message}", .path.display())]
    Placement {
        /// The regions file.
        path: PathBuf,
        /// `start`, or `region 1 (kitchen) (line 12)`.
        item: String,
        /// What is wrong, and where.
        message: String,
    },
    /// The assembled scenario breaks a rule of the format.
    #[error("{source}{hint}")]
    Invalid {
        /// The broken rule.
        source: ScenarioError,
        /// What to do about it.
        hint: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegions {
    name: Option<String>,
    formula: String,
    workspace: RawWorkspace,
    #[serde(default)]
    planner: PlannerConfig,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorkspace {
    start: [f64; 2],
    #[serde(default)]
    regions: Vec<toml::Spanned<RawRegion>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    label: String,
    polygon: Vec<[f64; 2]>,
}

/// How to import.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImportOptions {
    /// Tracing: tolerance and the reading of unknown cells.
    pub trace: TraceOptions,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

fn fmt_point(p: &Point) -> String {
    format!("({}, {})", p.x, p.y)
}

/// Imports `map_yaml` with the regions of `regions_path` (see the module docs).
pub fn import_map(
    map_yaml: &Path,
    regions_path: &Path,
    opts: &ImportOptions,
) -> Result<Imported, ImportError> {
    let t0 = Instant::now();
    let text = std::fs::read_to_string(regions_path).map_err(|source| ImportError::RegionsIo {
        path: regions_path.to_path_buf(),
        source,
    })?;
    let map = OccupancyMap::load(map_yaml)?;
    let mut imported = import_from(map, map_yaml, &text, regions_path, opts)?;
    imported.seconds = t0.elapsed().as_secs_f64();
    Ok(imported)
}

/// [`import_map`] of a map already in memory and a regions file's `text`;
/// `map_yaml` and `regions_path` name them in messages and in the header
/// (a generated floor plan is imported so, without files:
/// `nngtl dataset --floorplans`).
pub fn import_from(
    map: OccupancyMap,
    map_yaml: &Path,
    text: &str,
    regions_path: &Path,
    opts: &ImportOptions,
) -> Result<Imported, ImportError> {
    let t0 = Instant::now();
    let raw: RawRegions = toml::from_str(text).map_err(|e| ImportError::RegionsToml {
        path: regions_path.to_path_buf(),
        line_column: e.span().map(|s| {
            let line = line_of(text, s.start);
            let col = text[..s.start.min(text.len())]
                .rsplit('\n')
                .next()
                .map_or(0, |l| l.chars().count())
                + 1;
            (line, col)
        }),
        message: e.message().trim_end().to_string(),
    })?;
    let blocked = |c: Occupancy| match c {
        Occupancy::Occupied => true,
        Occupancy::Unknown => opts.trace.unknown_is_obstacle,
        Occupancy::Free => false,
    };
    if map.cells.iter().all(|&c| blocked(c)) {
        let (_, occupied, unknown) = map.counts();
        return Err(ImportError::Trace {
            map: map_yaml.to_path_buf(),
            source: TraceError::NoFreeCell {
                occupied,
                unknown,
                unknown_is_obstacle: opts.trace.unknown_is_obstacle,
            },
        });
    }
    let (min, max) = map.bounds();
    let bounds_text = format!(
        "[{}, {}] of {}",
        fmt_point(&min),
        fmt_point(&max),
        map_yaml.display()
    );
    let inside = |p: &Point| min.x <= p.x && p.x <= max.x && min.y <= p.y && p.y <= max.y;
    let placement = |item: String, message: String| ImportError::Placement {
        path: regions_path.to_path_buf(),
        item,
        message,
    };
    let cell_words = |c: Occupancy| match c {
        Occupancy::Unknown => {
            "an unknown cell (read as an obstacle; `--unknown free` reads it as free)"
        }
        _ => "an occupied cell",
    };
    let start = Point::new(raw.workspace.start[0], raw.workspace.start[1]);
    if !(start.x.is_finite() && start.y.is_finite() && inside(&start)) {
        return Err(placement(
            "start".into(),
            format!("{} lies outside the map {bounds_text}", fmt_point(&start)),
        ));
    }
    if let Some(&(row, col)) = map
        .cells_at(&start)
        .iter()
        .find(|&&(r, c)| map.get(r, c).is_some_and(blocked))
    {
        let cell = map.get(row, col).unwrap_or(Occupancy::Occupied);
        let sq = map.cell_square(row, col);
        return Err(placement(
            "start".into(),
            format!(
                "{} lies on (or at the edge of) {} of {}: row {row}, column {col} (image row 0 at the top), the cell from {} to {}",
                fmt_point(&start),
                cell_words(cell),
                map.meta.image.display(),
                fmt_point(&sq.vertices[0]),
                fmt_point(&sq.vertices[2]),
            ),
        ));
    }
    let mut regions = Vec::with_capacity(raw.workspace.regions.len());
    for (i, r) in raw.workspace.regions.into_iter().enumerate() {
        let line = line_of(text, r.span().start);
        let r = r.into_inner();
        let item = format!("region {i} ({}) (line {line})", r.label);
        let poly = Polygon::from_coords(&r.polygon);
        validate::check_simple(&poly)
            .map_err(|(rule, detail)| placement(item.clone(), format!("{rule} ({detail})")))?;
        if let Some(k) = poly.vertices.iter().position(|p| !inside(p)) {
            return Err(placement(
                item,
                format!(
                    "vertex {k} {} lies outside the map {bounds_text}",
                    fmt_point(&poly.vertices[k])
                ),
            ));
        }
        if let Some((row, col, cell)) = covered_cell(&map, &poly, &blocked) {
            let sq = map.cell_square(row, col);
            return Err(placement(
                item,
                format!(
                    "it covers {} of {}: row {row}, column {col} (image row 0 at the top), the cell from {} to {}",
                    cell_words(cell),
                    map.meta.image.display(),
                    fmt_point(&sq.vertices[0]),
                    fmt_point(&sq.vertices[2]),
                ),
            ));
        }
        regions.push(Region {
            label: r.label,
            polygon: poly,
        });
    }
    let traced = occupancy::trace(&map, &opts.trace).map_err(|source| ImportError::Trace {
        map: map_yaml.to_path_buf(),
        source,
    })?;
    let name = raw.name.unwrap_or_else(|| {
        map_yaml
            .file_stem()
            .map_or_else(|| "map".to_string(), |s| s.to_string_lossy().into_owned())
    });
    let workspace = Workspace {
        min,
        max,
        start,
        obstacles: traced.polygons.clone(),
        regions,
    };
    let mut scenario = Scenario::new(name, raw.formula, workspace, raw.planner);
    scenario.origin = format!("{} with {}", map_yaml.display(), regions_path.display());
    scenario.validate().map_err(|source| {
        let hint = match source.rule() {
            Some(Rule::RegionsClearOfObstacles | Rule::StartFree) => format!(
                "; the region or start is clear of the map's obstacle cells, but the traced obstacle grew by up to {} cell(s) when simplified (and by a quarter cell where cells touch at a corner): move it further from the walls, or lower --tolerance",
                opts.trace.tolerance
            ),
            _ => String::new(),
        };
        ImportError::Invalid { source, hint }
    })?;
    let header = format!(
        "# Imported by `nngtl import-map` from {} ({} x {} cells of {} m) and {}:\n# {} obstacles traced with a tolerance of {} cell(s), unknown cells {}.\n",
        map_yaml.display(),
        map.width,
        map.height,
        map.meta.resolution,
        regions_path.display(),
        traced.polygons.len(),
        opts.trace.tolerance,
        if opts.trace.unknown_is_obstacle {
            "as obstacles"
        } else {
            "as free"
        },
    );
    let text = format!("{header}{}", scenario.to_toml());
    scenario.source = text.clone();
    Ok(Imported {
        scenario,
        text,
        header,
        map,
        traced,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The first obstacle cell (row-major from the top) whose open square the
/// closed polygon `poly` meets, with its class.
fn covered_cell(
    map: &OccupancyMap,
    poly: &Polygon,
    blocked: &impl Fn(Occupancy) -> bool,
) -> Option<(usize, usize, Occupancy)> {
    let bb = poly.aabb();
    let r = map.meta.resolution;
    let o = map.meta.origin;
    let span = |lo: f64, hi: f64, n: usize| -> (usize, usize) {
        let a = ((lo / r).floor() as i64 - 1).clamp(0, n as i64 - 1) as usize;
        let b = ((hi / r).floor() as i64 + 1).clamp(0, n as i64 - 1) as usize;
        (a, b)
    };
    let (c0, c1) = span(bb.min.x - o.x, bb.max.x - o.x, map.width);
    let (y0, y1) = span(bb.min.y - o.y, bb.max.y - o.y, map.height);
    for cy in (y0..=y1).rev() {
        let row = map.height - 1 - cy;
        for col in c0..=c1 {
            let cell = map.get(row, col)?;
            if blocked(cell) && validate::closed_meets_open(poly, &map.cell_square(row, col)) {
                return Some((row, col, cell));
            }
        }
    }
    None
}
