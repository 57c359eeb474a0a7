//! `nngtl import-map`: maps drawn here (a room with a door, a ring wall,
//! diagonal corner contacts, a speck, an unknown border, `negate`, alpha),
//! each import checked against its cells (conservative, within the
//! tolerance, no seam), and every bad input refused with a message naming
//! the file and the line or key.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use nngtl::problem::Scenario;
use nngtl::problem::import::{ImportError, ImportOptions, import_map};
use nngtl::workspace::occupancy::{Occupancy, OccupancyMap, TraceOptions};
use nngtl::workspace::trace::segment_hits_obstacle;
use nngtl::workspace::{Geometry, Point, Workspace};

/// A fresh folder for one test.
fn dir(name: &str) -> common::Scratch {
    common::Scratch::new(&format!("import-{name}"), true)
}

/// Grey values of a map drawn as text: `#` occupied (0), `.` free (254),
/// `?` unknown (205), row 0 at the top.
fn pixels(rows: &[&str]) -> (u32, u32, Vec<u8>) {
    let h = rows.len() as u32;
    let w = rows[0].len() as u32;
    let px = rows
        .iter()
        .flat_map(|r| {
            assert_eq!(r.len() as u32, w);
            r.chars().map(|c| match c {
                '#' => 0u8,
                '.' => 254,
                '?' => 205,
                _ => panic!("bad map char {c}"),
            })
        })
        .collect();
    (w, h, px)
}

fn pgm(w: u32, h: u32, px: &[u8]) -> Vec<u8> {
    let mut out = format!("P5\n# drawn by a test\n{w} {h}\n255\n").into_bytes();
    out.extend_from_slice(px);
    out
}

const YAML: &str = "resolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// Writes `map.pgm` and `map.yaml` (resolution 0.1 m, origin 0) into `d`.
fn write_map(d: &Path, rows: &[&str]) -> PathBuf {
    let (w, h, px) = pixels(rows);
    std::fs::write(d.join("map.pgm"), pgm(w, h, &px)).unwrap();
    let yaml = d.join("map.yaml");
    std::fs::write(&yaml, format!("image: map.pgm\n{YAML}")).unwrap();
    yaml
}

/// A regions file: `formula`, `start`, then `(label, [x0, y0, x1, y1])` rectangles.
fn write_regions(
    d: &Path,
    formula: &str,
    start: (f64, f64),
    regions: &[(&str, [f64; 4])],
) -> PathBuf {
    let mut text = format!(
        "formula = \"{formula}\"\n\n[workspace]\nstart = [{}, {}]\n",
        start.0, start.1
    );
    for (label, [x0, y0, x1, y1]) in regions {
        text += &format!(
            "\n[[workspace.regions]]\nlabel = \"{label}\"\npolygon = [[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}]]\n"
        );
    }
    let p = d.join("regions.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn import(
    yaml: &Path,
    regions: &Path,
    tolerance: f64,
) -> Result<nngtl::problem::import::Imported, ImportError> {
    import_map(
        yaml,
        regions,
        &ImportOptions {
            trace: TraceOptions {
                tolerance,
                unknown_is_obstacle: true,
            },
        },
    )
}

fn obstacle_cell(map: &OccupancyMap, row: usize, col: usize) -> bool {
    matches!(
        map.get(row, col),
        Some(Occupancy::Occupied | Occupancy::Unknown)
    )
}

/// The map point at fractions `(fx, fy)` of cell `(row, col)`.
fn at(map: &OccupancyMap, row: usize, col: usize, fx: f64, fy: f64) -> Point {
    let r = map.meta.resolution;
    let cy = (map.height - 1 - row) as f64;
    Point::new(
        map.meta.origin.x + (col as f64 + fx) * r,
        map.meta.origin.y + (cy + fy) * r,
    )
}

/// The guarantees of the tracing, checked against the cells:
/// - conservative: points all over every obstacle cell, and on its edges
///   and corners wherever the cells around them are obstacles too, are in
///   some obstacle's interior; every segment between neighbouring obstacle
///   cells, across their shared edge and along it (where cut pieces meet),
///   is refused by the exact rule and by the checker's independent trace;
/// - within the tolerance: the centre of every free cell farther than the
///   tolerance (plus the quarter-cell corner joins) from obstacle cells is free.
fn check_against_cells(map: &OccupancyMap, ws: &Workspace, tolerance: f64) {
    let geo = Geometry::new(ws, Vec::new());
    let (h, w) = (map.height as i64, map.width as i64);
    let obs = |r: i64, c: i64| {
        r >= 0 && c >= 0 && r < h && c < w && obstacle_cell(map, r as usize, c as usize)
    };
    let fracs = [0.0, 0.01, 0.25, 0.5, 0.75, 0.99, 1.0];
    for row in 0..h {
        for col in 0..w {
            if !obs(row, col) {
                continue;
            }
            for fx in fracs {
                for fy in fracs {
                    // The cells around the point (the row index grows downwards).
                    let dcs: &[i64] = if fx == 0.0 {
                        &[-1, 0]
                    } else if fx == 1.0 {
                        &[0, 1]
                    } else {
                        &[0]
                    };
                    let drs: &[i64] = if fy == 0.0 {
                        &[0, 1]
                    } else if fy == 1.0 {
                        &[-1, 0]
                    } else {
                        &[0]
                    };
                    let interior = drs
                        .iter()
                        .all(|dr| dcs.iter().all(|dc| obs(row + dr, col + dc)));
                    let p = at(map, row as usize, col as usize, fx, fy);
                    if interior {
                        assert!(!geo.is_free(&p), "cell ({row}, {col}) point {p} is free");
                    }
                }
            }
            for (dr, dc) in [(0i64, 1i64), (1, 0)] {
                let (r2, c2) = (row + dr, col + dc);
                if !obs(r2, c2) {
                    continue;
                }
                let (ru, cu, r2u, c2u) = (row as usize, col as usize, r2 as usize, c2 as usize);
                let a = at(map, ru, cu, 0.5, 0.5);
                let b = at(map, r2u, c2u, 0.5, 0.5);
                assert!(
                    !geo.segment_free(&a, &b),
                    "across ({row},{col})-({r2},{c2})"
                );
                assert!(segment_hits_obstacle(ws, &a, &b));
                let (e0, e1) = if dc == 1 {
                    (at(map, ru, cu, 1.0, 0.0), at(map, ru, cu, 1.0, 1.0))
                } else {
                    (at(map, ru, cu, 0.0, 0.0), at(map, ru, cu, 1.0, 0.0))
                };
                assert!(
                    !geo.segment_free(&e0, &e1),
                    "along the edge ({row},{col})-({r2},{c2})"
                );
                assert!(segment_hits_obstacle(ws, &e0, &e1));
            }
        }
    }
    // Within the tolerance: free cells far from every obstacle cell stay free.
    let reach = (tolerance + 0.36).ceil() as i64;
    for row in 0..h {
        for col in 0..w {
            let far =
                (-reach..=reach).all(|dr| (-reach..=reach).all(|dc| !obs(row + dr, col + dc)));
            if far {
                let c = at(map, row as usize, col as usize, 0.5, 0.5);
                assert!(geo.is_free(&c), "free cell ({row}, {col}) covered");
            }
        }
    }
}

/// The imported scenario loads back (every rule of the format) as written.
fn reload(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "<imported>").expect("the imported scenario loads")
}

const ROOM: &[&str] = &[
    "????????????????",
    "?##############?",
    "?#......#.....#?",
    "?#......#.....#?",
    "?#...........##?",
    "?#......#.....#?",
    "?#......#.....#?",
    "?##############?",
    "????????????????",
];

#[test]
fn a_room_with_a_door() {
    let d = dir("room");
    let yaml = write_map(&d, ROOM);
    let regions = write_regions(
        &d,
        "<> a && <> b",
        (0.25, 0.35),
        &[("a", [1.0, 0.3, 1.2, 0.6])],
    );
    let im = import(&yaml, &regions, 1.0).unwrap();
    let sc = reload(&im.text);
    assert_eq!(sc.workspace.min, Point::new(0.0, 0.0));
    assert_eq!(sc.workspace.max, Point::new(1.6, 0.9));
    // One component (walls and unknown border) with one hole (the two
    // rooms, joined by the door), cut once.
    assert_eq!(
        (im.traced.components, im.traced.holes, im.traced.cuts),
        (1, 1, 1)
    );
    check_against_cells(&im.map, &sc.workspace, 1.0);
    // The door (row 4, column 8) is open: the two rooms see each other through it.
    let geo = Geometry::new(&sc.workspace, Vec::new());
    let (l, r) = (at(&im.map, 4, 6, 0.5, 0.5), at(&im.map, 4, 10, 0.5, 0.5));
    assert!(geo.segment_free(&l, &r));
    // ... and the wall beside it is not.
    let (l, r) = (at(&im.map, 3, 6, 0.5, 0.5), at(&im.map, 3, 10, 0.5, 0.5));
    assert!(!geo.segment_free(&l, &r));
}

#[test]
fn a_ring_wall_has_no_seam() {
    let d = dir("ring");
    let rows = [
        "..........",
        ".########.",
        ".#......#.",
        ".#......#.",
        ".#......#.",
        ".########.",
        "..........",
    ];
    let yaml = write_map(&d, &rows);
    let regions = write_regions(
        &d,
        "<> inside",
        (0.05, 0.05),
        &[("inside", [0.4, 0.3, 0.5, 0.4])],
    );
    // No simplification: the pieces are exact cell unions plus the overlap.
    for tol in [0.0, 1.0] {
        let im = import(&yaml, &regions, tol).unwrap();
        assert_eq!(
            (im.traced.components, im.traced.holes, im.traced.cuts),
            (1, 1, 1)
        );
        let sc = reload(&im.text);
        assert!(sc.workspace.obstacles.len() >= 2, "the ring is cut");
        check_against_cells(&im.map, &sc.workspace, tol);
        // The inside is free but enclosed: no segment leaves it.
        let geo = Geometry::new(&sc.workspace, Vec::new());
        let c = at(&im.map, 3, 4, 0.5, 0.5);
        assert!(geo.is_free(&c));
        for (row, col) in [(0, 0), (0, 4), (3, 0), (6, 9), (3, 9)] {
            assert!(!geo.segment_free(&c, &at(&im.map, row, col, 0.5, 0.5)));
        }
        if tol == 0.0 {
            // Exact: the pieces cover the ring's 22 cells, and overlap by a
            // quarter cell along the cut through its two cells in column 7.
            let area: f64 = sc
                .workspace
                .obstacles
                .iter()
                .map(|o| o.signed_area().abs())
                .sum();
            assert!((area - 22.5 * 0.01).abs() < 1e-9, "{area}");
        }
    }
}

#[test]
fn diagonal_corner_contacts_leave_no_passage() {
    let d = dir("diagonal");
    let rows = ["......", ".#....", "..#...", "...#..", "..#...", "......"];
    let yaml = write_map(&d, &rows);
    let regions = write_regions(&d, "<> a", (0.05, 0.05), &[("a", [0.5, 0.5, 0.58, 0.58])]);
    for tol in [0.0, 1.0] {
        let im = import(&yaml, &regions, tol).unwrap();
        assert_eq!(im.traced.corner_contacts, 3);
        assert_eq!(im.traced.components, 1);
        let sc = reload(&im.text);
        check_against_cells(&im.map, &sc.workspace, tol);
        let geo = Geometry::new(&sc.workspace, Vec::new());
        // Across each contact corner, between the two free cells beside it:
        // the lower-right corners of (1, 1) and (2, 2), the lower-left of (3, 3).
        for (r, c) in [(1usize, 1usize), (2, 2), (3, 3)] {
            let (free_a, free_b) = if (r, c) == (3, 3) {
                (at(&im.map, 3, 2, 0.5, 0.5), at(&im.map, 4, 3, 0.5, 0.5))
            } else {
                (
                    at(&im.map, r, c + 1, 0.5, 0.5),
                    at(&im.map, r + 1, c, 0.5, 0.5),
                )
            };
            if tol == 0.0 {
                // Joined by a quarter cell only: the centres stay free.
                assert!(geo.is_free(&free_a) && geo.is_free(&free_b));
            }
            assert!(
                !geo.segment_free(&free_a, &free_b),
                "a passage at ({r}, {c})"
            );
            assert!(segment_hits_obstacle(&sc.workspace, &free_a, &free_b));
        }
    }
}

#[test]
fn a_speck_is_kept_as_its_square() {
    let d = dir("speck");
    let rows = [".....", ".....", "..#..", ".....", "....."];
    let yaml = write_map(&d, &rows);
    let regions = write_regions(&d, "<> a", (0.05, 0.05), &[("a", [0.4, 0.4, 0.5, 0.5])]);
    let im = import(&yaml, &regions, 1.0).unwrap();
    assert_eq!((im.traced.specks, im.traced.polygons.len()), (1, 1));
    let sc = reload(&im.text);
    let o = &sc.workspace.obstacles[0];
    assert_eq!(o.vertices.len(), 4);
    assert!((o.signed_area().abs() - 0.01).abs() < 1e-12);
    check_against_cells(&im.map, &sc.workspace, 1.0);
}

#[test]
fn unknown_border_is_an_obstacle_by_default_and_free_on_request() {
    let d = dir("unknown");
    let rows = [
        "????????", "?......?", "?......?", "?..#...?", "?......?", "?......?", "????????",
    ];
    let yaml = write_map(&d, &rows);
    let regions = write_regions(&d, "<> a", (0.15, 0.15), &[("a", [0.22, 0.45, 0.35, 0.52])]);
    let im = import(&yaml, &regions, 1.0).unwrap();
    let sc = reload(&im.text);
    check_against_cells(&im.map, &sc.workspace, 1.0);
    let geo = Geometry::new(&sc.workspace, Vec::new());
    assert!(!geo.is_free(&at(&im.map, 0, 3, 0.5, 0.5)));
    let free = import_map(
        &yaml,
        &regions,
        &ImportOptions {
            trace: TraceOptions {
                tolerance: 1.0,
                unknown_is_obstacle: false,
            },
        },
    )
    .unwrap();
    let sc = reload(&free.text);
    assert_eq!(sc.workspace.obstacles.len(), 1, "only the speck");
    let geo = Geometry::new(&sc.workspace, Vec::new());
    assert!(geo.is_free(&at(&free.map, 0, 3, 0.5, 0.5)));
}

#[test]
fn negate_and_alpha() {
    let d = dir("negate");
    let (w, h, px) = pixels(ROOM);
    // negate: occupancy v / 255, so the picture's values are inverted.
    let inverted: Vec<u8> = px.iter().map(|v| 255 - v).collect();
    std::fs::write(d.join("neg.pgm"), pgm(w, h, &inverted)).unwrap();
    let neg = d.join("neg.yaml");
    std::fs::write(
        &neg,
        format!("image: neg.pgm\n{}", YAML.replace("negate: 0", "negate: 1")),
    )
    .unwrap();
    let plain = write_map(&d, ROOM);
    let regions = write_regions(&d, "<> a", (0.25, 0.35), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    let a = import(&plain, &regions, 1.0).unwrap();
    let b = import(&neg, &regions, 1.0).unwrap();
    assert_eq!(a.scenario.workspace, b.scenario.workspace);
    // Alpha: the unknown border drawn as free grey with alpha 0 reads the same.
    let mut img = image::GrayAlphaImage::new(w, h);
    for (k, v) in px.iter().enumerate() {
        let (x, y) = (k as u32 % w, k as u32 / w);
        let (grey, alpha) = if *v == 205 { (254, 0) } else { (*v, 255) };
        img.put_pixel(x, y, image::LumaA([grey, alpha]));
    }
    img.save(d.join("alpha.png")).unwrap();
    let alpha = d.join("alpha.yaml");
    std::fs::write(&alpha, format!("image: alpha.png\n{YAML}")).unwrap();
    let c = import(&alpha, &regions, 1.0).unwrap();
    assert_eq!(a.scenario.workspace, c.scenario.workspace);
    assert_eq!(c.map.counts(), a.map.counts());
}

#[test]
fn a_dent_filled_by_the_simplification_is_reported_for_a_region_in_it() {
    let d = dir("dent");
    let rows = ["........", "........", "#####.##", "########", "########"];
    let yaml = write_map(&d, &rows);
    // The region sits in the one-cell dent, clear of its cells.
    let regions = write_regions(&d, "<> a", (0.05, 0.45), &[("a", [0.52, 0.22, 0.58, 0.28])]);
    let exact = import(&yaml, &regions, 0.0).unwrap();
    reload(&exact.text);
    let e = import(&yaml, &regions, 1.0).unwrap_err().to_string();
    assert!(
        e.contains("region 0 (a)") && e.contains("--tolerance"),
        "{e}"
    );
}

// ------------------------------------------------------------ bad input

fn nngtl(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nngtl"))
        .args(args)
        .output()
        .expect("nngtl runs");
    let code = out.status.code().unwrap_or(-1);
    (code, String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Runs `import-map` on `yaml` and asserts a clean refusal whose message
/// contains every one of `needles`.
fn refused(d: &Path, yaml: &Path, regions: &Path, needles: &[&str]) {
    let out = d.join("out.toml");
    let (code, err) = nngtl(&[
        "import-map",
        yaml.to_str().unwrap(),
        "--regions",
        regions.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "exit code {code}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in: {err}");
    }
    assert!(!out.exists(), "no scenario is written");
}

#[test]
fn bad_yaml_is_refused_naming_the_file_and_line_or_key() {
    let d = dir("badyaml");
    write_map(&d, ROOM);
    let regions = write_regions(&d, "<> a", (0.25, 0.35), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    let base = format!("image: map.pgm\n{YAML}");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "parse",
            format!("{base}  nested: 1\n"),
            vec![":7:", "indented"],
        ),
        (
            "missing",
            base.replace("resolution: 0.1\n", ""),
            vec!["missing key `resolution`"],
        ),
        (
            "type",
            base.replace("resolution: 0.1", "resolution: \"abc\""),
            vec![":2:", "`resolution`", "\"abc\""],
        ),
        (
            "zero",
            base.replace("resolution: 0.1", "resolution: 0"),
            vec![":2:", "`resolution`", "> 0"],
        ),
        (
            "inf",
            base.replace("resolution: 0.1", "resolution: 1e999"),
            vec!["`resolution`", "finite"],
        ),
        (
            "origin",
            base.replace("[0.0, 0.0, 0.0]", "[0.0, 0.0]"),
            vec![":3:", "`origin`", "three numbers"],
        ),
        (
            "yaw",
            base.replace("[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.5]"),
            vec!["`origin`", "yaw"],
        ),
        (
            "occ",
            base.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"),
            vec!["`occupied_thresh`", "[0, 1]"],
        ),
        (
            "order",
            base.replace("free_thresh: 0.196", "free_thresh: 0.7"),
            vec!["`free_thresh`", "below occupied_thresh"],
        ),
        (
            "negate",
            base.replace("negate: 0", "negate: 2"),
            vec![":4:", "`negate`", "0 or 1"],
        ),
        ("raw", format!("{base}mode: raw\n"), vec!["`mode`", "raw"]),
        (
            "mode",
            format!("{base}mode: fancy\n"),
            vec!["`mode`", "fancy"],
        ),
    ];
    for (name, text, needles) in cases {
        let yaml = d.join(format!("{name}.yaml"));
        std::fs::write(&yaml, text).unwrap();
        let mut needles = needles;
        let shown = yaml.display().to_string();
        needles.push(&shown);
        refused(&d, &yaml, &regions, &needles);
    }
}

#[test]
fn bad_images_are_refused_naming_the_image() {
    let d = dir("badimage");
    let regions = write_regions(&d, "<> a", (0.25, 0.35), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    let yaml_for = |name: &str, image: &str| {
        let p = d.join(format!("{name}.yaml"));
        std::fs::write(&p, format!("image: {image}\n{YAML}")).unwrap();
        p
    };
    // Missing.
    let y = yaml_for("missing", "nowhere.pgm");
    let img = d.join("nowhere.pgm").display().to_string();
    refused(&d, &y, &regions, &[&img, "cannot read the map image"]);
    // Truncated PGM.
    let (w, h, px) = pixels(ROOM);
    let mut bytes = pgm(w, h, &px);
    bytes.truncate(bytes.len() - 20);
    std::fs::write(d.join("short.pgm"), bytes).unwrap();
    let y = yaml_for("short", "short.pgm");
    refused(
        &d,
        &y,
        &regions,
        &["short.pgm", "cannot read the map image"],
    );
    // Corrupt PNG.
    std::fs::write(d.join("bad.png"), b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
    let y = yaml_for("bad", "bad.png");
    refused(&d, &y, &regions, &["bad.png", "cannot read the map image"]);
    // Colour.
    image::RgbImage::from_pixel(4, 4, image::Rgb([10, 200, 30]))
        .save(d.join("rgb.png"))
        .unwrap();
    let y = yaml_for("rgb", "rgb.png");
    refused(&d, &y, &regions, &["rgb.png", "Rgb8", "8-bit grey"]);
}

#[test]
fn a_map_without_free_cells_and_misplaced_regions_are_refused() {
    let d = dir("placement");
    let yaml = write_map(&d, ROOM);
    // No free cell.
    let full = d.join("full");
    std::fs::create_dir_all(&full).unwrap();
    let full_yaml = write_map(&full, &["###", "#?#"]);
    let r = write_regions(&d, "<> a", (0.05, 0.05), &[]);
    refused(&d, &full_yaml, &r, &["full", "no free cell"]);
    // Start outside the map, on an occupied cell, on an unknown cell.
    let r = write_regions(&d, "<> a", (2.0, 0.35), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    refused(&d, &yaml, &r, &["regions.toml", "start", "outside the map"]);
    let r = write_regions(&d, "<> a", (0.15, 0.45), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    refused(
        &d,
        &yaml,
        &r,
        &["start", "occupied cell", "row 4, column 1"],
    );
    let r = write_regions(&d, "<> a", (0.05, 0.45), &[("a", [1.0, 0.3, 1.2, 0.6])]);
    refused(&d, &yaml, &r, &["start", "unknown cell"]);
    // A region outside the map, and one covering a wall cell.
    let r = write_regions(&d, "<> a", (0.25, 0.35), &[("a", [1.5, 0.3, 1.7, 0.6])]);
    refused(
        &d,
        &yaml,
        &r,
        &["region 0 (a) (line", "vertex 1", "outside the map"],
    );
    let r = write_regions(&d, "<> a", (0.25, 0.35), &[("a", [0.7, 0.3, 1.0, 0.35])]);
    refused(
        &d,
        &yaml,
        &r,
        &["region 0 (a) (line", "covers an occupied cell", "column 8"],
    );
    // A regions file with bounds (they come from the map).
    std::fs::write(
        d.join("bounds.toml"),
        "formula = \"<> a\"\n[workspace]\nbounds = [[0, 0], [1, 1]]\nstart = [0.25, 0.35]\n",
    )
    .unwrap();
    refused(
        &d,
        &yaml,
        &d.join("bounds.toml"),
        &["bounds.toml:3", "bounds"],
    );
}

#[test]
fn the_cli_writes_a_scenario_that_plans_and_checks() {
    let d = dir("cli");
    let yaml = write_map(&d, ROOM);
    let regions = write_regions(
        &d,
        "<> a && <> b",
        (0.25, 0.35),
        &[("a", [1.0, 0.3, 1.2, 0.6]), ("b", [0.3, 0.25, 0.5, 0.35])],
    );
    let out = d.join("room.toml");
    let (code, err) = nngtl(&[
        "import-map",
        yaml.to_str().unwrap(),
        "--regions",
        regions.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "a temporary file is left");
    let plan = d.join("plan.json");
    let (code, err) = nngtl(&[
        "plan",
        out.to_str().unwrap(),
        "--strategy",
        "biased",
        "--seed",
        "1",
        "--plan-out",
        plan.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = nngtl(&["check", out.to_str().unwrap(), plan.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // The scenario names its map, relative to its own folder, and a
    // recording draws the grid under the workspace (obstacle outlines, no
    // hatching); without the map image it falls back to hatching, with a note.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("map = \"map.yaml\""), "{text}");
    let rrd = d.join("room.rrd");
    let (code, err) = nngtl(&[
        "plan",
        out.to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let r = nngtl::recording::reader::RecordingReader::open(&rrd).unwrap();
    let entities = r.entity_paths();
    assert!(
        entities.iter().any(|e| e == "world/workspace/map"),
        "{entities:?}"
    );
    std::fs::remove_file(d.join("map.pgm")).unwrap();
    let (code, err) = nngtl(&[
        "plan",
        out.to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("map") && err.contains("hatches the obstacles"),
        "{err}"
    );
    let r = nngtl::recording::reader::RecordingReader::open(&rrd).unwrap();
    assert!(!r.entity_paths().iter().any(|e| e == "world/workspace/map"));
}

/// A colour image whose every pixel is grey (R = G = B) reads as the grey
/// image it is; a colour one is refused (above).
#[test]
fn an_rgb_map_with_grey_pixels_reads_as_grey() {
    let d = dir("rgbgrey");
    let (w, h, px) = pixels(ROOM);
    let grey = image::GrayImage::from_raw(w, h, px.clone()).unwrap();
    grey.save(d.join("grey.png")).unwrap();
    let rgb = image::RgbImage::from_fn(w, h, |x, y| {
        let v = px[(y * w + x) as usize];
        image::Rgb([v, v, v])
    });
    rgb.save(d.join("rgb.png")).unwrap();
    let load = |image: &str| {
        let p = d.join(format!("{image}.yaml"));
        std::fs::write(&p, format!("image: {image}.png\n{YAML}")).unwrap();
        OccupancyMap::load(&p).unwrap()
    };
    let (a, b) = (load("grey"), load("rgb"));
    assert_eq!(a.cells, b.cells);
    assert!(a.counts().0 > 0 && a.counts().1 > 0);
}

// ------------------------------------------------------------ the shipped office map

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The map's obstacle cells (occupied and unknown) as a workspace of squares.
fn cell_squares(map: &OccupancyMap) -> Workspace {
    let (min, max) = map.bounds();
    let mut obstacles = Vec::new();
    for row in 0..map.height {
        for col in 0..map.width {
            if obstacle_cell(map, row, col) {
                obstacles.push(map.cell_square(row, col));
            }
        }
    }
    Workspace {
        min,
        max,
        start: min,
        obstacles,
        regions: Vec::new(),
    }
}

/// Every segment of `plan` meets no obstacle cell's open square (exactly,
/// cell by cell) and runs through no point inside their union (sampled: a
/// point all of whose cells are obstacle cells).
fn clear_of_cells(map: &OccupancyMap, plan: &serde_json::Value) {
    let squares = cell_squares(map);
    let geo = Geometry::new(&squares, Vec::new());
    let pts = |key: &str| -> Vec<Point> {
        plan[key]
            .as_array()
            .expect("points")
            .iter()
            .map(|p| Point::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let (prefix, suffix) = (pts("prefix"), pts("suffix"));
    let mut segments = 0;
    for path in [&prefix, &suffix] {
        for w in path.windows(2) {
            segments += 1;
            assert!(
                geo.segment_free(&w[0], &w[1]),
                "{} -> {} meets an obstacle cell",
                w[0],
                w[1]
            );
            for k in 0..=2000 {
                let p = w[0] + (w[1] - w[0]) * (k as f64 / 2000.0);
                let cells = map.cells_at(&p);
                let inside =
                    !cells.is_empty() && cells.iter().all(|&(r, c)| obstacle_cell(map, r, c));
                assert!(
                    !inside,
                    "{p} on {} -> {} lies inside the obstacle cells",
                    w[0], w[1]
                );
            }
        }
    }
    assert!(segments > 2);
}

#[test]
fn the_shipped_office_map_imports_to_the_shipped_scenario_and_its_plan_is_clear() {
    // Integration tests run in the crate root.
    assert!(root().join("maps/office.yaml").exists());
    let mut im = import(
        Path::new("maps/office.yaml"),
        Path::new("maps/office_regions.toml"),
        1.0,
    )
    .expect("the shipped map imports");
    // As `import-map ... --out scenarios/office.toml` names the map.
    im.refer_to_map("../maps/office.yaml");
    let shipped = std::fs::read_to_string("scenarios/office.toml").expect("shipped scenario");
    assert_eq!(
        im.text, shipped,
        "scenarios/office.toml is not what the importer writes now"
    );
    let sc = reload(&shipped);
    check_against_cells(&im.map, &sc.workspace, 1.0);
    // The shipped plan passes `check`, and crosses no obstacle cell.
    let (code, err) = nngtl(&["check", "scenarios/office.toml", "maps/office_plan.json"]);
    assert_eq!(code, 0, "{err}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("maps/office_plan.json").unwrap()).unwrap();
    clear_of_cells(&im.map, &plan);
    // So does a fresh plan of each strategy.
    let d = dir("office");
    for strategy in ["uniform", "biased"] {
        let out = d.join(format!("{strategy}.json"));
        let (code, err) = nngtl(&[
            "plan",
            "scenarios/office.toml",
            "--strategy",
            strategy,
            "--seed",
            "2",
            "--plan-out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
        let plan: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        clear_of_cells(&im.map, &plan);
    }
}

// ------------------------------------------------------------ public maps (not shipped)

/// A start and three regions in the largest free area of `map`, far from
/// its walls and from each other (farthest-point picks among well-cleared
/// cells), written as a regions file.
fn regions_for(map: &OccupancyMap, d: &Path) -> PathBuf {
    // The benchmark's own clearance (`bench --maps` places its tasks so).
    let clear = nngtl::bench::maps::clearance(map);
    let w = map.width;
    let res = map.meta.resolution;
    let good: Vec<usize> = (0..clear.len())
        .filter(|&k| clear[k].is_some_and(|c| f64::from(c) * res >= 0.6))
        .collect();
    assert!(good.len() > 4, "no well-cleared free cells");
    let centre = |k: usize| at(map, k / w, k % w, 0.5, 0.5);
    let mut picks = vec![good[good.len() / 2]];
    while picks.len() < 4 {
        let next = *good
            .iter()
            .max_by(|&&a, &&b| {
                let da = picks
                    .iter()
                    .map(|&p| (centre(a) - centre(p)).norm())
                    .fold(f64::INFINITY, f64::min);
                let db = picks
                    .iter()
                    .map(|&p| (centre(b) - centre(p)).norm())
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            })
            .unwrap();
        picks.push(next);
    }
    let half = 0.2;
    let start = centre(picks[0]);
    let mut regions = Vec::new();
    for (i, &k) in picks[1..].iter().enumerate() {
        let c = centre(k);
        regions.push((
            format!("r{i}"),
            [c.x - half, c.y - half, c.x + half, c.y + half],
        ));
    }
    let refs: Vec<(&str, [f64; 4])> = regions.iter().map(|(l, r)| (l.as_str(), *r)).collect();
    write_regions(d, "<> r0 && []<> r1 && []<> r2", (start.x, start.y), &refs)
}

/// ROS maps drawn by others: every `*.yaml` of the folder named by
/// `NNGTL_PUBLIC_MAPS` (e.g. a checkout's `nav2_bringup/maps`: depot,
/// tb3_sandbox, warehouse) imports, plans with biased sampling and passes
/// `check`, each within seconds. Skipped, with a message, without the folder.
#[test]
fn public_maps_import_plan_and_check() {
    let Some(dir_path) = std::env::var_os("NNGTL_PUBLIC_MAPS") else {
        eprintln!(
            "skipped: set NNGTL_PUBLIC_MAPS to a folder of map_server maps (e.g. navigation2's nav2_bringup/maps)"
        );
        return;
    };
    let folder = PathBuf::from(dir_path);
    let mut yamls: Vec<PathBuf> = std::fs::read_dir(&folder)
        .expect("NNGTL_PUBLIC_MAPS is a folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    yamls.sort();
    assert!(!yamls.is_empty(), "no *.yaml in {}", folder.display());
    for yaml in yamls {
        let name = yaml.file_stem().unwrap().to_string_lossy().into_owned();
        let map = OccupancyMap::load(&yaml).unwrap_or_else(|e| panic!("{e}"));
        let d = dir(&format!("public-{name}"));
        let regions = regions_for(&map, &d);
        let out = d.join("scenario.toml");
        let t = std::time::Instant::now();
        let (code, err) = nngtl(&[
            "import-map",
            yaml.to_str().unwrap(),
            "--regions",
            regions.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        let import_s = t.elapsed().as_secs_f64();
        let plan = d.join("plan.json");
        let t = std::time::Instant::now();
        let (code, err) = nngtl(&[
            "plan",
            out.to_str().unwrap(),
            "--strategy",
            "biased",
            "--seed",
            "1",
            "--plan-out",
            plan.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        let plan_s = t.elapsed().as_secs_f64();
        let (code, err) = nngtl(&["check", out.to_str().unwrap(), plan.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        let plan_json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
        clear_of_cells(&map, &plan_json);
        eprintln!(
            "{name}: {} x {} cells, import {import_s:.2} s, plan {plan_s:.2} s",
            map.width, map.height
        );
        assert!(import_s < 30.0 && plan_s < 60.0, "{name}: too slow");
    }
}

#[test]
fn a_thin_hole_is_filled_within_the_tolerance_and_kept_without() {
    let d = dir("thin");
    let rows = [
        "..........",
        ".########.",
        ".#.######.",
        ".########.",
        "..........",
    ];
    let yaml = write_map(&d, &rows);
    let regions = write_regions(&d, "<> a", (0.05, 0.05), &[("a", [0.92, 0.02, 0.98, 0.08])]);
    let filled = import(&yaml, &regions, 1.0).unwrap();
    assert_eq!(
        (
            filled.traced.holes,
            filled.traced.filled_holes,
            filled.traced.cuts
        ),
        (0, 1, 0)
    );
    check_against_cells(&filled.map, &reload(&filled.text).workspace, 1.0);
    let kept = import(&yaml, &regions, 0.0).unwrap();
    assert_eq!(
        (
            kept.traced.holes,
            kept.traced.filled_holes,
            kept.traced.cuts
        ),
        (1, 0, 1)
    );
    let sc = reload(&kept.text);
    check_against_cells(&kept.map, &sc.workspace, 0.0);
    // The one-cell hole stays free, enclosed.
    let geo = Geometry::new(&sc.workspace, Vec::new());
    let c = at(&kept.map, 2, 2, 0.5, 0.5);
    assert!(geo.is_free(&c));
    assert!(!geo.segment_free(&c, &at(&kept.map, 0, 2, 0.5, 0.5)));
}

/// `OccupancyMap::segment_meets_obstacle_cell` (what `bench --maps` checks
/// plans with) agrees with the exact geometry of the obstacle cells'
/// squares on random segments, on segments along cell edges and through
/// cell corners (which meet no open square), and finds the cell it names.
#[test]
fn the_cell_check_agrees_with_the_cells_as_squares() {
    use rand::{Rng, SeedableRng};
    let d = dir("cellcheck");
    let map = OccupancyMap::load(&write_map(&d, ROOM)).unwrap();
    let ws = cell_squares(&map);
    let geo = Geometry::new(&ws, Vec::new());
    let (min, max) = map.bounds();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let res = map.meta.resolution;
    let (mut hits, mut misses) = (0, 0);
    for k in 0..20_000 {
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| {
            if k % 3 == 0 {
                // On the grid's lines and corners.
                Point::new(
                    min.x + res * rng.random_range(0..=map.width) as f64,
                    min.y + res * rng.random_range(0..=map.height) as f64,
                )
            } else {
                Point::new(
                    rng.random_range(min.x..max.x),
                    rng.random_range(min.y..max.y),
                )
            }
        };
        let (a, b) = (pick(&mut rng), pick(&mut rng));
        let exact = !geo.segment_free(&a, &b);
        let found = map.segment_meets_obstacle_cell(&a, &b, true);
        if k % 3 == 0 {
            // Between grid points the two may part on slivers of rounding
            // (a segment through a corner, 1e-16 inside a square): a hit
            // found must be a hit, though.
            assert!(found.is_none() || exact, "{a} -> {b}: {found:?}");
        } else {
            assert_eq!(found.is_some(), exact, "{a} -> {b}: {found:?}");
        }
        if let Some((r, c)) = found {
            hits += 1;
            let one = Workspace {
                obstacles: vec![map.cell_square(r, c)],
                ..ws.clone()
            };
            assert!(!Geometry::new(&one, Vec::new()).segment_free(&a, &b));
        } else {
            misses += 1;
        }
    }
    assert!(hits > 1000 && misses > 1000, "{hits} {misses}");
    // Along the edges of the outer wall's cells (row 1 is wall, row 2 has
    // free cells): on an edge, no open square is met.
    let y = min.y + res * (map.height - 2) as f64;
    let along = (
        Point::new(min.x + 2.0 * res, y),
        Point::new(min.x + 7.0 * res, y),
    );
    assert_eq!(
        map.segment_meets_obstacle_cell(&along.0, &along.1, true),
        None
    );
    let into = (
        Point::new(min.x + 2.5 * res, y - 0.5 * res),
        Point::new(min.x + 2.5 * res, y + 0.5 * res),
    );
    assert_eq!(
        map.segment_meets_obstacle_cell(&into.0, &into.1, true),
        Some((1, 2))
    );
}
