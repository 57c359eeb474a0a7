//! ROS occupancy maps (`map_server` / Nav2): reading a map, and tracing its
//! occupied cells into the obstacle polygons of a workspace.
//!
//! # The map
//!
//! A YAML file (the flat subset of [`yaml`]) names an image and how to read
//! it, as `map_server` and Nav2's `map_io` do:
//!
//! | key | meaning |
//! |---|---|
//! | `image` | the occupancy image, relative to the YAML file's folder (or absolute): binary PGM (`P5`, 8-bit) or PNG (8-bit grey, or grey + alpha; RGB or RGBA only when every pixel is grey, R = G = B) |
//! | `resolution` | metres per cell, finite and > 0 |
//! | `origin` | `[x, y, yaw]` of the lower-left corner of the lower-left cell; a non-zero yaw is refused |
//! | `negate` | `0`/`1` (or `false`/`true`): with 1, occupancy is `v / 255` instead of `(255 - v) / 255` |
//! | `occupied_thresh`, `free_thresh` | in `[0, 1]`, `free_thresh < occupied_thresh` |
//! | `mode` | optional: `trinary` (the default); `scale` is read as trinary; `raw` is refused |
//!
//! A cell of grey value `v` has occupancy `p = (255 - v) / 255` (`v / 255`
//! with `negate`); it is **occupied** when `p >= occupied_thresh`, **free**
//! when `p <= free_thresh`, else **unknown**; a cell whose alpha is below
//! 255 is unknown. Image row 0 is the top of the map. Other keys are
//! ignored (and listed in [`MapMeta::ignored`]).
//!
//! # Tracing
//!
//! [`trace`] turns the cells that are obstacles (occupied, and unknown by
//! default) into simple polygons in the map's coordinates (metres), clipped
//! to the image's extent, with these guarantees (see [`contour`] and
//! [`simplify`] for how):
//!
//! - *conservative*: every obstacle cell lies inside the union of the
//!   polygons; simplification only grows a polygon, by at most the tolerance
//!   (default one cell), and two cells that touch only at a corner are joined
//!   by a square of a quarter cell at that corner;
//! - *valid*: every polygon is simple (no repeated vertex), inside the bounds;
//! - *no seams*: obstacles are open sets, so two polygons that merely share
//!   an edge would leave it free. A component of cells with holes (the free
//!   space of a map enclosed by walls) is cut into pieces that **overlap** by
//!   a quarter cell along each cut, so every point inside the component is
//!   inside some piece; corner contacts are joined, so they leave no passage.
//!
//! May import: nothing of the crate (the README's code map; `tests/structure.rs` checks it).

pub mod contour;
pub mod simplify;
pub mod yaml;

use super::{Point, Polygon};
use std::path::{Path, PathBuf};

/// What a `mode` key asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapMode {
    /// Occupied, free or unknown by the thresholds (the default).
    Trinary,
    /// Nav2's `scale`, read here as trinary (the planner needs no cost values).
    Scale,
}

/// The keys of a map YAML file.
#[derive(Clone, Debug, PartialEq)]
pub struct MapMeta {
    /// The image, resolved against the YAML file's folder.
    pub image: PathBuf,
    /// Metres per cell.
    pub resolution: f64,
    /// The lower-left corner of the lower-left cell, in metres.
    pub origin: Point,
    /// Whether occupancy is `v / 255` rather than `(255 - v) / 255`.
    pub negate: bool,
    /// Occupied at or above this occupancy.
    pub occupied_thresh: f64,
    /// Free at or below this occupancy.
    pub free_thresh: f64,
    /// The `mode` key.
    pub mode: MapMode,
    /// Keys this reader does not use, with their lines.
    pub ignored: Vec<(String, usize)>,
}

/// The class of one map cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Occupancy {
    /// Free space.
    Free,
    /// An obstacle.
    Occupied,
    /// Neither (grey cells, or alpha below 255).
    Unknown,
}

/// A map read from its YAML file and image.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyMap {
    /// The YAML file's keys.
    pub meta: MapMeta,
    /// Cells per row (the image's width).
    pub width: usize,
    /// Rows (the image's height).
    pub height: usize,
    /// Row-major classes, row 0 at the top of the image (largest y).
    pub cells: Vec<Occupancy>,
}

/// Why a map cannot be read. Every message names the file, and the line or
/// the key where there is one.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The YAML file cannot be read.
    #[error("{}: cannot read the map file: {source}", .path.display())]
    Io {
        /// The YAML file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The YAML file is not in the flat subset.
    #[error("{}:{line}: {message}", .path.display())]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A required key is missing.
    #[error(
        "{}: missing key `{key}` (a map file needs image, resolution, origin, negate, occupied_thresh and free_thresh)",
        .path.display()
    )]
    MissingKey {
        /// The YAML file.
        path: PathBuf,
        /// The key.
        key: &'static str,
    },
    /// A key's value is of the wrong type or out of its range.
    #[error("{}:{line}: `{key}`: {message}", .path.display())]
    BadValue {
        /// The YAML file.
        path: PathBuf,
        /// 1-based line of the key.
        line: usize,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The image cannot be opened or decoded (missing, truncated, corrupt).
    #[error("{}: cannot read the map image (the `image` of {}): {message}", .image.display(), .yaml.display())]
    Image {
        /// The resolved image path.
        image: PathBuf,
        /// The YAML file naming it.
        yaml: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The image is not 8-bit grey (with or without alpha).
    #[error(
        "{}: the map image is {color}; an occupancy map must be 8-bit grey (PGM P5, PNG grey or grey + alpha, or RGB whose every pixel is grey)",
        .image.display()
    )]
    ColorType {
        /// The resolved image path.
        image: PathBuf,
        /// The colour type found.
        color: String,
    },
    /// The image has no cells.
    #[error("{}: the map image is empty ({width} x {height} cells)", .image.display())]
    Empty {
        /// The resolved image path.
        image: PathBuf,
        /// Its width.
        width: usize,
        /// Its height.
        height: usize,
    },
}

fn bad(path: &Path, line: usize, key: &str, message: impl Into<String>) -> MapError {
    MapError::BadValue {
        path: path.to_path_buf(),
        line,
        key: key.to_string(),
        message: message.into(),
    }
}

/// A YAML number: a plain (unquoted) decimal or exponent literal.
fn number(path: &Path, e: &yaml::Entry, s: &yaml::Scalar) -> Result<f64, MapError> {
    let is_literal = !s.text.is_empty()
        && s.text
            .chars()
            .all(|c| c.is_ascii_digit() || "+-.eE".contains(c))
        && s.text.chars().any(|c| c.is_ascii_digit());
    match (s.quoted, is_literal, s.text.parse::<f64>()) {
        (false, true, Ok(v)) => Ok(v),
        (true, _, _) => Err(bad(
            path,
            e.line,
            &e.key,
            format!("expected a number, found the string {:?}", s.text),
        )),
        _ => Err(bad(
            path,
            e.line,
            &e.key,
            format!("expected a number, found `{}`", s.text),
        )),
    }
}

fn scalar<'a>(path: &Path, e: &'a yaml::Entry) -> Result<&'a yaml::Scalar, MapError> {
    match &e.value {
        yaml::Value::Scalar(s) => Ok(s),
        yaml::Value::Seq(_) => Err(bad(
            path,
            e.line,
            &e.key,
            format!("expected a single value, found the sequence {}", e.value),
        )),
    }
}

/// The keys a map YAML file may give; others are listed in [`MapMeta::ignored`].
const KNOWN_KEYS: &[&str] = &[
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
];

/// A map YAML file's entries, read key by key: each method reads one key's
/// value, or says what is wrong with it (naming the file, line and key).
struct Keys<'a> {
    entries: &'a [yaml::Entry],
    path: &'a Path,
}

impl<'a> Keys<'a> {
    /// The entry of `key`, if the file gives it.
    fn get(&self, key: &'static str) -> Option<&'a yaml::Entry> {
        self.entries.iter().find(|e| e.key == key)
    }

    /// The entry of `key`, which the file must give.
    fn need(&self, key: &'static str) -> Result<&'a yaml::Entry, MapError> {
        self.get(key).ok_or(MapError::MissingKey {
            path: self.path.to_path_buf(),
            key,
        })
    }

    /// `image`: a non-empty path, relative to the YAML file's folder (or absolute).
    fn image(&self) -> Result<PathBuf, MapError> {
        let path = self.path;
        let e = self.need("image")?;
        let s = scalar(path, e)?;
        if s.text.is_empty() {
            return Err(bad(path, e.line, "image", "the image path is empty"));
        }
        let p = Path::new(&s.text);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            path.parent().unwrap_or(Path::new("")).join(p)
        })
    }

    /// `resolution`: metres per cell, finite and > 0.
    fn resolution(&self) -> Result<f64, MapError> {
        let path = self.path;
        let e = self.need("resolution")?;
        let resolution = number(path, e, scalar(path, e)?)?;
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(bad(
                path,
                e.line,
                "resolution",
                format!("must be a finite number > 0 (metres per cell), found {resolution}"),
            ));
        }
        Ok(resolution)
    }

    /// `origin`: `[x, y, yaw]`, finite, with a zero yaw.
    fn origin(&self) -> Result<Point, MapError> {
        let path = self.path;
        let e = self.need("origin")?;
        match &e.value {
            yaml::Value::Seq(items) if items.len() == 3 => {
                let mut v = [0.0; 3];
                for (k, s) in items.iter().enumerate() {
                    v[k] = number(path, e, s)?;
                    if !v[k].is_finite() {
                        return Err(bad(path, e.line, "origin", "must be finite numbers"));
                    }
                }
                if v[2] != 0.0 {
                    return Err(bad(
                        path,
                        e.line,
                        "origin",
                        format!(
                            "a rotated map (yaw {}) is not supported: rotate the image, or set the yaw to 0",
                            v[2]
                        ),
                    ));
                }
                Ok(Point::new(v[0], v[1]))
            }
            other => Err(bad(
                path,
                e.line,
                "origin",
                format!("expected three numbers [x, y, yaw], found {other}"),
            )),
        }
    }

    /// `negate`: `0` / `1` (or `false` / `true`), unquoted.
    fn negate(&self) -> Result<bool, MapError> {
        let path = self.path;
        let e = self.need("negate")?;
        let s = scalar(path, e)?;
        match (s.quoted, s.text.as_str()) {
            (false, "0" | "false" | "False" | "FALSE") => Ok(false),
            (false, "1" | "true" | "True" | "TRUE") => Ok(true),
            _ => Err(bad(
                path,
                e.line,
                "negate",
                format!("expected 0 or 1 (or false / true), found {}", e.value),
            )),
        }
    }

    /// A threshold `key` in `[0, 1]`, with its line.
    fn thresh(&self, key: &'static str) -> Result<(f64, usize), MapError> {
        let path = self.path;
        let e = self.need(key)?;
        let v = number(path, e, scalar(path, e)?)?;
        if !(0.0..=1.0).contains(&v) {
            return Err(bad(
                path,
                e.line,
                key,
                format!("must lie in [0, 1], found {v}"),
            ));
        }
        Ok((v, e.line))
    }

    /// `(occupied_thresh, free_thresh)`, the free one below the occupied one.
    fn thresholds(&self) -> Result<(f64, f64), MapError> {
        let (occupied_thresh, _) = self.thresh("occupied_thresh")?;
        let (free_thresh, free_line) = self.thresh("free_thresh")?;
        if free_thresh >= occupied_thresh {
            return Err(bad(
                self.path,
                free_line,
                "free_thresh",
                format!("must be below occupied_thresh ({occupied_thresh}), found {free_thresh}"),
            ));
        }
        Ok((occupied_thresh, free_thresh))
    }

    /// `mode`, optional: `trinary` (the default) or `scale`; `raw` is refused.
    fn mode(&self) -> Result<MapMode, MapError> {
        let path = self.path;
        let Some(e) = self.get("mode") else {
            return Ok(MapMode::Trinary);
        };
        match scalar(path, e)?.text.as_str() {
            "trinary" => Ok(MapMode::Trinary),
            "scale" => Ok(MapMode::Scale),
            "raw" => Err(bad(
                path,
                e.line,
                "mode",
                "`raw` (cell values as costs) is not supported: use trinary",
            )),
            other => Err(bad(
                path,
                e.line,
                "mode",
                format!("unknown mode `{other}` (trinary, scale or raw)"),
            )),
        }
    }

    /// The keys not in [`KNOWN_KEYS`], with their lines, in file order.
    fn ignored(&self) -> Vec<(String, usize)> {
        self.entries
            .iter()
            .filter(|e| !KNOWN_KEYS.contains(&e.key.as_str()))
            .map(|e| (e.key.clone(), e.line))
            .collect()
    }
}

impl MapMeta {
    /// Reads the keys of a map YAML file's text; `path` names it in
    /// messages and resolves `image`.
    pub fn parse(text: &str, path: &Path) -> Result<MapMeta, MapError> {
        let entries = yaml::parse(text).map_err(|e| MapError::Yaml {
            path: path.to_path_buf(),
            line: e.line,
            message: e.message,
        })?;
        let keys = Keys {
            entries: &entries,
            path,
        };
        let image = keys.image()?;
        let resolution = keys.resolution()?;
        let origin = keys.origin()?;
        let negate = keys.negate()?;
        let (occupied_thresh, free_thresh) = keys.thresholds()?;
        let mode = keys.mode()?;
        Ok(MapMeta {
            image,
            resolution,
            origin,
            negate,
            occupied_thresh,
            free_thresh,
            mode,
            ignored: keys.ignored(),
        })
    }

    /// The class of a cell of grey value `v` (see the module docs).
    pub fn classify(&self, v: u8) -> Occupancy {
        let p = if self.negate {
            f64::from(v) / 255.0
        } else {
            f64::from(255 - v) / 255.0
        };
        if p >= self.occupied_thresh {
            Occupancy::Occupied
        } else if p <= self.free_thresh {
            Occupancy::Free
        } else {
            Occupancy::Unknown
        }
    }
}

impl OccupancyMap {
    /// Reads a map: its YAML file, then the image it names.
    pub fn load(yaml_path: &Path) -> Result<OccupancyMap, MapError> {
        let text = std::fs::read_to_string(yaml_path).map_err(|source| MapError::Io {
            path: yaml_path.to_path_buf(),
            source,
        })?;
        let meta = MapMeta::parse(&text, yaml_path)?;
        let image_err = |message: String| MapError::Image {
            image: meta.image.clone(),
            yaml: yaml_path.to_path_buf(),
            message,
        };
        let img = image::ImageReader::open(&meta.image)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| image_err(e.to_string()))?
            .decode()
            .map_err(|e| image_err(e.to_string()))?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        if width == 0 || height == 0 {
            return Err(MapError::Empty {
                image: meta.image.clone(),
                width,
                height,
            });
        }
        let cells: Vec<Occupancy> = match &img {
            image::DynamicImage::ImageLuma8(g) => {
                g.as_raw().iter().map(|&v| meta.classify(v)).collect()
            }
            image::DynamicImage::ImageLumaA8(g) => g
                .as_raw()
                .chunks_exact(2)
                .map(|px| {
                    if px[1] < 255 {
                        Occupancy::Unknown
                    } else {
                        meta.classify(px[0])
                    }
                })
                .collect(),
            // A colour image whose every pixel is grey (R = G = B, as some
            // maps are saved) reads as grey; a colour one is refused.
            image::DynamicImage::ImageRgb8(g)
                if g.as_raw()
                    .chunks_exact(3)
                    .all(|p| p[0] == p[1] && p[1] == p[2]) =>
            {
                g.as_raw()
                    .chunks_exact(3)
                    .map(|p| meta.classify(p[0]))
                    .collect()
            }
            image::DynamicImage::ImageRgba8(g)
                if g.as_raw()
                    .chunks_exact(4)
                    .all(|p| p[0] == p[1] && p[1] == p[2]) =>
            {
                g.as_raw()
                    .chunks_exact(4)
                    .map(|p| {
                        if p[3] < 255 {
                            Occupancy::Unknown
                        } else {
                            meta.classify(p[0])
                        }
                    })
                    .collect()
            }
            other => {
                return Err(MapError::ColorType {
                    image: meta.image.clone(),
                    color: format!("{:?}", other.color()),
                });
            }
        };
        Ok(OccupancyMap {
            meta,
            width,
            height,
            cells,
        })
    }

    /// A map from classes (row-major, row 0 at the top) and its keys.
    pub fn from_cells(
        meta: MapMeta,
        width: usize,
        height: usize,
        cells: Vec<Occupancy>,
    ) -> OccupancyMap {
        OccupancyMap {
            meta,
            width,
            height,
            cells,
        }
    }

    /// The class of cell `(row, col)` (row 0 at the top), `None` outside.
    pub fn get(&self, row: usize, col: usize) -> Option<Occupancy> {
        (row < self.height && col < self.width).then(|| self.cells[row * self.width + col])
    }

    /// The point at `(x8, y8)` eighths of a cell from the map's lower-left
    /// corner, in metres: every traced vertex and the bounds come from
    /// this one (monotone) formula.
    pub fn point_at_eighths(&self, x8: i64, y8: i64) -> Point {
        let r = self.meta.resolution;
        Point::new(
            self.meta.origin.x + (x8 as f64 / 8.0) * r,
            self.meta.origin.y + (y8 as f64 / 8.0) * r,
        )
    }

    /// The map's extent: lower-left and upper-right corners, in metres.
    pub fn bounds(&self) -> (Point, Point) {
        (
            self.point_at_eighths(0, 0),
            self.point_at_eighths(8 * self.width as i64, 8 * self.height as i64),
        )
    }

    /// The cells `(row, col)` whose closed squares contain `p` (one to four;
    /// none outside the map).
    pub fn cells_at(&self, p: &Point) -> Vec<(usize, usize)> {
        let (min, max) = self.bounds();
        if !(min.x <= p.x && p.x <= max.x && min.y <= p.y && p.y <= max.y) {
            return Vec::new();
        }
        let r = self.meta.resolution;
        let fx = (p.x - self.meta.origin.x) / r;
        let fy = (p.y - self.meta.origin.y) / r;
        let span = |f: f64, n: usize| -> Vec<usize> {
            // Candidates around the rounded cell; exact containment decides.
            let c = f.floor() as i64;
            (c - 1..=c + 1)
                .filter(|&k| k >= 0 && (k as usize) < n)
                .map(|k| k as usize)
                .collect()
        };
        let mut out = Vec::new();
        for cx in span(fx, self.width) {
            let (x0, x1) = (
                self.point_at_eighths(8 * cx as i64, 0).x,
                self.point_at_eighths(8 * (cx as i64 + 1), 0).x,
            );
            if !(x0 <= p.x && p.x <= x1) {
                continue;
            }
            for cy in span(fy, self.height) {
                let (y0, y1) = (
                    self.point_at_eighths(0, 8 * cy as i64).y,
                    self.point_at_eighths(0, 8 * (cy as i64 + 1)).y,
                );
                if y0 <= p.y && p.y <= y1 {
                    out.push((self.height - 1 - cy, cx));
                }
            }
        }
        out
    }

    /// A cell `(row, col)` the segment `[a, b]` meets the open square of,
    /// among the occupied cells (and the unknown ones when
    /// `unknown_is_obstacle`), the columns from the left and in each the
    /// rows from the bottom; `None` when it meets none
    /// (running along a cell's edge or through its corner does not meet
    /// it). Cells are tested exactly as squares of the map's own corners.
    pub fn segment_meets_obstacle_cell(
        &self,
        a: &Point,
        b: &Point,
        unknown_is_obstacle: bool,
    ) -> Option<(usize, usize)> {
        let r = self.meta.resolution;
        let o = self.meta.origin;
        let (fx0, fx1) = ((a.x - o.x) / r, (b.x - o.x) / r);
        let (fy0, fy1) = ((a.y - o.y) / r, (b.y - o.y) / r);
        let blocked = |c: Occupancy| match c {
            Occupancy::Occupied => true,
            Occupancy::Unknown => unknown_is_obstacle,
            Occupancy::Free => false,
        };
        // Candidate columns, then rows over each column's part of the
        // segment, one cell of margin for rounding; exact clipping decides.
        let c_lo = (fx0.min(fx1).floor() as i64 - 1).max(0);
        let c_hi = (fx0.max(fx1).floor() as i64 + 1).min(self.width as i64 - 1);
        let mut c = c_lo;
        while c <= c_hi {
            let (s0, s1) = (
                (c as f64).max(fx0.min(fx1)),
                (c as f64 + 1.0).min(fx0.max(fx1)),
            );
            let y_at = |x: f64| {
                if fx1 == fx0 {
                    fy0
                } else {
                    fy0 + (fy1 - fy0) * (x - fx0) / (fx1 - fx0)
                }
            };
            let (ya, yb) = if fx1 == fx0 {
                (fy0.min(fy1), fy0.max(fy1))
            } else {
                let (u, v) = (y_at(s0), y_at(s1));
                (u.min(v), u.max(v))
            };
            let r_lo = (ya.floor() as i64 - 1).max(0);
            let r_hi = (yb.floor() as i64 + 1).min(self.height as i64 - 1);
            let mut cy = r_lo;
            while cy <= r_hi {
                let row = self.height - 1 - cy as usize;
                let col = c as usize;
                if blocked(self.cells[row * self.width + col])
                    && self.meets_open_square(a, b, row, col)
                {
                    return Some((row, col));
                }
                cy += 1;
            }
            c += 1;
        }
        None
    }

    /// Whether `[a, b]` meets the open square of cell `(row, col)`: its part
    /// inside the closed square has a length and a midpoint off the edges.
    fn meets_open_square(&self, a: &Point, b: &Point, row: usize, col: usize) -> bool {
        let cy = (self.height - 1 - row) as i64;
        let lo = self.point_at_eighths(8 * col as i64, 8 * cy);
        let hi = self.point_at_eighths(8 * (col as i64 + 1), 8 * (cy + 1));
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.x - lo.x),
            (dx, hi.x - a.x),
            (-dy, a.y - lo.y),
            (dy, hi.y - a.y),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if t1 <= t0 {
            return false;
        }
        let tm = 0.5 * (t0 + t1);
        let (mx, my) = (a.x + dx * tm, a.y + dy * tm);
        lo.x < mx && mx < hi.x && lo.y < my && my < hi.y
    }

    /// The closed square of cell `(row, col)`, in metres.
    pub fn cell_square(&self, row: usize, col: usize) -> Polygon {
        let cy = (self.height - 1 - row) as i64;
        let cx = col as i64;
        Polygon::rectangle(
            self.point_at_eighths(8 * cx, 8 * cy),
            self.point_at_eighths(8 * (cx + 1), 8 * (cy + 1)),
        )
    }

    /// Number of cells of each class: `(free, occupied, unknown)`.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for cell in &self.cells {
            match cell {
                Occupancy::Free => c.0 += 1,
                Occupancy::Occupied => c.1 += 1,
                Occupancy::Unknown => c.2 += 1,
            }
        }
        c
    }
}
/// The 4-connected components of the cells where `passable(k)` holds, in
/// a `width x height` row-major grid: each cell's component, numbered from
/// 0 in the order of their first cell; [`NO_COMPONENT`] elsewhere.
pub fn components4(width: usize, height: usize, passable: impl Fn(usize) -> bool) -> Vec<u32> {
    let mut label = vec![NO_COMPONENT; width * height];
    let mut queue = std::collections::VecDeque::new();
    let mut next = 0u32;
    for start in 0..width * height {
        if label[start] != NO_COMPONENT || !passable(start) {
            continue;
        }
        label[start] = next;
        queue.push_back(start);
        while let Some(k) = queue.pop_front() {
            let (r, c) = (k / width, k % width);
            let mut visit = |n: usize| {
                if label[n] == NO_COMPONENT && passable(n) {
                    label[n] = next;
                    queue.push_back(n);
                }
            };
            if r > 0 {
                visit(k - width);
            }
            if r + 1 < height {
                visit(k + width);
            }
            if c > 0 {
                visit(k - 1);
            }
            if c + 1 < width {
                visit(k + 1);
            }
        }
        next += 1;
    }
    label
}

/// The label of cells in no component ([`components4`]).
pub const NO_COMPONENT: u32 = u32::MAX;

/// How [`trace`] reads and simplifies a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// Simplification tolerance in cells: a polygon grows by at most this
    /// much (0: no simplification).
    pub tolerance: f64,
    /// Whether unknown cells are obstacles (the default) or free.
    pub unknown_is_obstacle: bool,
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions {
            tolerance: 1.0,
            unknown_is_obstacle: true,
        }
    }
}

/// The polygons of a traced map, and what tracing found.
#[derive(Clone, Debug, PartialEq)]
pub struct Traced {
    /// The obstacles, in metres.
    pub polygons: Vec<Polygon>,
    /// Connected components of obstacle cells (cells touching at a corner
    /// are one component).
    pub components: usize,
    /// Holes of those components (enclosed free areas), not filled.
    pub holes: usize,
    /// Holes filled: every cell of them touches an obstacle cell, and the
    /// tolerance is at least one cell.
    pub filled_holes: usize,
    /// Components of a single cell.
    pub specks: usize,
    /// Cuts made through the holes (vertical lines; see [`contour`]).
    pub cuts: usize,
    /// Cell corners where two obstacle cells touch only diagonally (joined).
    pub corner_contacts: usize,
    /// Vertices before simplification.
    pub vertices_traced: usize,
    /// Vertices after.
    pub vertices: usize,
}

/// Why tracing failed.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The map has no free cell (with unknown cells read as requested).
    #[error("the map has no free cell ({occupied} occupied, {unknown} unknown{})", if *.unknown_is_obstacle { ", read as obstacles" } else { "" })]
    NoFreeCell {
        /// Occupied cells.
        occupied: usize,
        /// Unknown cells.
        unknown: usize,
        /// Whether unknown cells were obstacles.
        unknown_is_obstacle: bool,
    },
    /// The tolerance is negative or not finite.
    #[error("the tolerance must be a finite number of cells >= 0, found {0}")]
    BadTolerance(f64),
    /// A traced ring broke an invariant of the tracer (a bug, reported
    /// rather than written out).
    #[error("internal tracing error: {0}")]
    Internal(String),
}

/// Traces the obstacle cells of `map` into polygons (see the module docs).
pub fn trace(map: &OccupancyMap, opts: &TraceOptions) -> Result<Traced, TraceError> {
    if !(opts.tolerance.is_finite() && opts.tolerance >= 0.0) {
        return Err(TraceError::BadTolerance(opts.tolerance));
    }
    let blocked: Vec<bool> = map
        .cells
        .iter()
        .map(|c| match c {
            Occupancy::Occupied => true,
            Occupancy::Unknown => opts.unknown_is_obstacle,
            Occupancy::Free => false,
        })
        .collect();
    if blocked.iter().all(|&b| b) {
        let (_, occupied, unknown) = map.counts();
        return Err(TraceError::NoFreeCell {
            occupied,
            unknown,
            unknown_is_obstacle: opts.unknown_is_obstacle,
        });
    }
    let grid = contour::Grid::from_rows(map.width, map.height, &blocked);
    let rings = contour::trace_rings(&grid, opts.tolerance >= 1.0).map_err(TraceError::Internal)?;
    let tol8 = opts.tolerance * 8.0;
    let mut polygons = Vec::with_capacity(rings.pieces.len());
    let mut vertices_traced = 0;
    let mut vertices = 0;
    for ring in &rings.pieces {
        vertices_traced += ring.len();
        let simple = if tol8 > 0.0 {
            simplify::simplify_ring(ring, tol8)
        } else {
            ring.clone()
        };
        vertices += simple.len();
        polygons.push(Polygon {
            vertices: simple
                .iter()
                .map(|&(x, y)| map.point_at_eighths(x, y))
                .collect(),
        });
    }
    Ok(Traced {
        polygons,
        components: rings.components,
        holes: rings.holes,
        filled_holes: rings.filled_holes,
        specks: rings.specks,
        cuts: rings.cuts,
        corner_contacts: rings.corner_contacts,
        vertices_traced,
        vertices,
    })
}
