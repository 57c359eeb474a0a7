//! Floor plans drawn as occupancy grids, the way SLAM maps of buildings
//! look: for benchmarks (`nngtl generate --floorplans`, then `nngtl bench
//! --maps`) and, later, training data for maps people have.
//!
//! A plan is a building `W x H` metres (each 10 to 100, drawn log-uniform;
//! cells of 5 cm up to 40 m, else 10 cm) inside a margin of unknown cells,
//! with outer walls, one horizontal corridor per 18 m of height (1.5 to 3 m
//! wide) and, with two or more, one up the building that joins them (the
//! rooms it cuts get a door on each side of it); between the corridors,
//! bands of rooms 3 to 9 m wide, walls 0.15 m thick, each room with a door
//! (0.9 to 1.4 m) onto a corridor and sometimes one into its neighbour. A room is an office (a few pieces of
//! furniture), a store (aisles of shelving), a hall (a grid of pillars) or
//! empty; single occupied cells are strewn over the free space (sensor
//! noise). Everything comes from the generator given, so a seed gives the
//! same plan.
//!
//! May import: nothing of the crate (it is part of `workspace`).

use rand::Rng;
use std::path::Path;

use super::occupancy::{MapError, MapMeta, OccupancyMap};

/// A free cell's grey value (as `map_server` saves maps).
pub const FREE: u8 = 254;
/// An occupied cell's grey value.
pub const OCCUPIED: u8 = 0;
/// An unknown cell's grey value.
pub const UNKNOWN: u8 = 205;

/// What a room holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoomKind {
    /// A few pieces of furniture.
    Office,
    /// Aisles of shelving.
    Store,
    /// A grid of pillars.
    Hall,
    /// Nothing.
    Empty,
}

/// A room: its inner rectangle `[x0, y0, x1, y1]` in metres from the map's
/// lower-left corner, and what it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    /// The free rectangle inside its walls.
    pub rect: [f64; 4],
    /// What it holds.
    pub kind: RoomKind,
}

/// A drawn floor plan.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorPlan {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Metres per cell.
    pub resolution: f64,
    /// Grey values ([`FREE`], [`OCCUPIED`], [`UNKNOWN`]), row-major, row 0
    /// at the top.
    pub pixels: Vec<u8>,
    /// The rooms.
    pub rooms: Vec<Room>,
    /// The corridors' free rectangles.
    pub corridors: Vec<[f64; 4]>,
}

/// The unknown margin around the building, in metres.
const MARGIN: f64 = 1.0;
/// Wall thickness, in metres.
const WALL: f64 = 0.15;

impl FloorPlan {
    /// Sets the cells whose centres lie in `[x0, x1] x [y0, y1]` (metres) to `v`.
    fn fill(&mut self, r: [f64; 4], v: u8) {
        let res = self.resolution;
        let c0 = ((r[0] / res) - 0.5).ceil().max(0.0) as usize;
        let c1 = ((r[2] / res) - 0.5).floor().min(self.width as f64 - 1.0);
        let r0 = ((r[1] / res) - 0.5).ceil().max(0.0) as usize;
        let r1 = ((r[3] / res) - 0.5).floor().min(self.height as f64 - 1.0);
        if c1 < 0.0 || r1 < 0.0 {
            return;
        }
        for y in r0..=r1 as usize {
            let row = self.height - 1 - y;
            for x in c0..=c1 as usize {
                self.pixels[row * self.width + x] = v;
            }
        }
    }

    /// The grey value of the cell holding `(x, y)` metres, if in the map.
    pub fn at(&self, x: f64, y: f64) -> Option<u8> {
        let (c, r) = ((x / self.resolution).floor(), (y / self.resolution).floor());
        if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
            return None;
        }
        let row = self.height - 1 - r as usize;
        Some(self.pixels[row * self.width + c as usize])
    }

    /// The map as a binary PGM (`P5`), as `map_server` writes it.
    pub fn to_pgm(&self) -> Vec<u8> {
        let mut out = format!("P5\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend_from_slice(&self.pixels);
        out
    }

    /// The map's YAML for `image` (origin at the lower-left corner, 0).
    pub fn yaml(&self, image: &str) -> String {
        format!(
            "image: {image}\nresolution: {}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            self.resolution
        )
    }

    /// The map as [`OccupancyMap::load`] reads it from [`FloorPlan::to_pgm`]
    /// and [`FloorPlan::yaml`] written as `name.pgm` and `name.yaml` (no
    /// file is written: `nngtl dataset --floorplans` imports it so).
    pub fn to_map(&self, name: &str) -> Result<OccupancyMap, MapError> {
        let yaml = format!("{name}.yaml");
        let meta = MapMeta::parse(&self.yaml(&format!("{name}.pgm")), Path::new(&yaml))?;
        let cells = self.pixels.iter().map(|&v| meta.classify(v)).collect();
        Ok(OccupancyMap::from_cells(
            meta,
            self.width,
            self.height,
            cells,
        ))
    }
}

/// The building's free rectangle `[x0, x1] x [y0, y1]`, in metres from the
/// map's lower-left corner, and its drawn size `w x h`.
#[derive(Clone, Copy, Debug)]
struct Building {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    w: f64,
    h: f64,
}

/// A band of rooms between `y = b0` and `y = b1`, and whether a corridor
/// runs below it and above it.
#[derive(Clone, Copy, Debug)]
struct Band {
    b0: f64,
    b1: f64,
    below: bool,
    above: bool,
}

/// The `y` edges of the bands and corridors, bottom to top: `[y0, c0_0,
/// c1_0, c0_1, c1_1, ..., y1]`, band `b` being `(edges[2b], edges[2b + 1])`.
type Edges = Vec<f64>;

/// Draws a floor plan from `rng` (see the module docs): the building's
/// size, its outer walls, the corridors across, the bands of rooms between
/// them, the corridor up the building, then the sensor noise.
pub fn floor_plan<R: Rng + ?Sized>(rng: &mut R) -> FloorPlan {
    let side = |rng: &mut R| (rng.random_range(10f64.ln()..100f64.ln())).exp();
    let (w, h) = (side(rng), side(rng));
    let mut fp = FloorPlan::blank(w, h);
    let bld = Building {
        x0: MARGIN,
        y0: MARGIN,
        x1: MARGIN + w,
        y1: MARGIN + h,
        w,
        h,
    };
    fp.outer_walls(&bld);
    let n = ((h / 18.0).round() as usize).max(1);
    let edges = fp.corridors_across(rng, &bld, n);
    for b in 0..=n {
        let band = Band {
            b0: edges[2 * b],
            b1: edges[2 * b + 1],
            below: b > 0,
            above: b < n,
        };
        if band.b1 - band.b0 < 2.5 {
            // Too thin for rooms: leave it open to the corridor.
            continue;
        }
        fp.band_of_rooms(rng, &bld, &band);
    }
    if n > 1 {
        fp.corridor_up(rng, &bld, &edges, n);
    }
    fp.sensor_noise(rng, &bld);
    fp
}

impl FloorPlan {
    /// An unknown map of a `w x h` metre building and its margin: cells of
    /// 5 cm up to 40 m, else 10 cm.
    fn blank(w: f64, h: f64) -> FloorPlan {
        let resolution = if w.max(h) <= 40.0 { 0.05 } else { 0.1 };
        let (width, height) = (
            ((w + 2.0 * MARGIN) / resolution).ceil() as usize,
            ((h + 2.0 * MARGIN) / resolution).ceil() as usize,
        );
        FloorPlan {
            width,
            height,
            resolution,
            pixels: vec![UNKNOWN; width * height],
            rooms: Vec::new(),
            corridors: Vec::new(),
        }
    }

    /// The building: walls all round, free inside.
    fn outer_walls(&mut self, bld: &Building) {
        let (x0, y0, x1, y1) = (bld.x0, bld.y0, bld.x1, bld.y1);
        self.fill([x0 - WALL, y0 - WALL, x1 + WALL, y1 + WALL], OCCUPIED);
        self.fill([x0, y0, x1, y1], FREE);
    }

    /// `n` corridors across (1.5 to 3 m wide, at most 0.4 of a band),
    /// evenly spread, one in each of `n` equal bands of the height; returns
    /// the [`Edges`] of the bands of rooms between them.
    fn corridors_across<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        bld: &Building,
        n: usize,
    ) -> Edges {
        let band = bld.h / n as f64;
        let mut edges = vec![bld.y0];
        for k in 0..n {
            let cw = rng.random_range(1.5..3.0f64).min(band * 0.4);
            let cy = bld.y0 + band * (k as f64 + rng.random_range(0.35..0.65));
            let (c0, c1) = (cy - cw / 2.0, cy + cw / 2.0);
            self.corridors.push([bld.x0, c0, bld.x1, c1]);
            edges.push(c0);
            edges.push(c1);
        }
        edges.push(bld.y1);
        edges
    }

    /// A band of rooms: its walls onto the corridors, then rooms 3 to 9 m
    /// wide from left to right (the last one taking a remainder under 3 m).
    fn band_of_rooms<R: Rng + ?Sized>(&mut self, rng: &mut R, bld: &Building, band: &Band) {
        let (x0, x1) = (bld.x0, bld.x1);
        if band.below {
            self.fill([x0, band.b0, x1, band.b0 + WALL], OCCUPIED);
        }
        if band.above {
            self.fill([x0, band.b1 - WALL, x1, band.b1], OCCUPIED);
        }
        let mut x = x0;
        while x < x1 - 1e-9 {
            let mut rw = rng.random_range(3.0..9.0f64);
            if x1 - (x + rw) < 3.0 {
                rw = x1 - x;
            }
            let (rx0, rx1) = (x, (x + rw).min(x1));
            self.room(rng, band, [rx0, rx1], x1);
            x = rx1;
        }
    }

    /// The room of `band` between `x = rx0` and `rx1` (the building ending
    /// at `x1`): its wall on the right unless it is the last, a door onto a
    /// corridor (below or above; one of them), sometimes a door into the
    /// next room, and its furnishing.
    fn room<R: Rng + ?Sized>(&mut self, rng: &mut R, band: &Band, [rx0, rx1]: [f64; 2], x1: f64) {
        let Band {
            b0,
            b1,
            below,
            above,
        } = *band;
        if rx1 < x1 {
            self.fill([rx1 - WALL / 2.0, b0, rx1 + WALL / 2.0, b1], OCCUPIED);
        }
        let door = rng.random_range(0.9..1.4f64).min(rx1 - rx0 - 0.6);
        let dx = rng.random_range(rx0 + 0.3..(rx1 - 0.3 - door).max(rx0 + 0.31));
        let side_up = match (below, above) {
            (true, true) => rng.random_bool(0.5),
            (false, true) => true,
            _ => false,
        };
        if side_up {
            self.fill([dx, b1 - WALL - 0.01, dx + door, b1 + 0.01], FREE);
        } else {
            self.fill([dx, b0 - 0.01, dx + door, b0 + WALL + 0.01], FREE);
        }
        if rx1 < x1 && rng.random_bool(0.3) && b1 - b0 > 3.0 {
            let dy = rng.random_range(b0 + 0.5..b1 - 1.7);
            self.fill([rx1 - WALL, dy, rx1 + WALL, dy + 1.0], FREE);
        }
        let inner = [
            rx0 + WALL,
            b0 + if below { WALL } else { 0.0 },
            rx1 - WALL,
            b1 - if above { WALL } else { 0.0 },
        ];
        let kind = furnish(self, inner, rng);
        self.rooms.push(Room { rect: inner, kind });
    }

    /// A corridor up the building (1.5 to 2.5 m wide) that joins the `n`
    /// corridors across: walled along each band of rooms it cuts, with a
    /// door on each side, so every room is reachable.
    fn corridor_up<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        bld: &Building,
        edges: &Edges,
        n: usize,
    ) {
        let (x0, y0, x1, y1) = (bld.x0, bld.y0, bld.x1, bld.y1);
        let vw = rng.random_range(1.5..2.5f64);
        let vx = rng.random_range(x0 + 1.0..(x1 - 1.0 - vw).max(x0 + 1.01));
        self.fill([vx, y0, vx + vw, y1], FREE);
        for b in 0..=n {
            let (b0, b1) = (edges[2 * b], edges[2 * b + 1]);
            if b1 - b0 < 2.5 {
                continue;
            }
            for wx in [vx - WALL, vx + vw] {
                self.fill([wx, b0, wx + WALL, b1], OCCUPIED);
                let dy = rng.random_range(b0 + 0.3..(b1 - 1.6).max(b0 + 0.31));
                self.fill([wx - 0.01, dy, wx + WALL + 0.01, dy + 1.2], FREE);
            }
        }
        self.corridors.push([vx, y0, vx + vw, y1]);
    }

    /// Sensor noise: single occupied cells over the free space, 0.02 draws
    /// per square metre of the building.
    fn sensor_noise<R: Rng + ?Sized>(&mut self, rng: &mut R, bld: &Building) {
        let specks = (bld.w * bld.h * 0.02) as usize;
        for _ in 0..specks {
            let (x, y) = (
                rng.random_range(bld.x0..bld.x1),
                rng.random_range(bld.y0..bld.y1),
            );
            if self.at(x, y) == Some(FREE) {
                let r = self.resolution;
                let (cx, cy) = ((x / r).floor() * r, (y / r).floor() * r);
                self.fill([cx, cy, cx + r * 0.99, cy + r * 0.99], OCCUPIED);
            }
        }
    }
}

/// Fills a room's inner rectangle with what its kind holds; returns the kind.
fn furnish<R: Rng + ?Sized>(fp: &mut FloorPlan, r: [f64; 4], rng: &mut R) -> RoomKind {
    let (w, h) = (r[2] - r[0], r[3] - r[1]);
    let roll: f64 = rng.random();
    let kind = if roll < 0.2 && w > 6.0 && h > 6.0 {
        RoomKind::Store
    } else if roll < 0.35 && w > 5.0 && h > 5.0 {
        RoomKind::Hall
    } else if roll < 0.85 {
        RoomKind::Office
    } else {
        RoomKind::Empty
    };
    match kind {
        RoomKind::Store => {
            // Shelves along x, aisles between; 1.5 m clear at both ends.
            let depth = rng.random_range(0.8..1.2f64);
            let aisle = rng.random_range(1.8..3.0f64);
            let mut y = r[1] + aisle;
            while y + depth < r[3] - aisle {
                fp.fill([r[0] + 1.5, y, r[2] - 1.5, y + depth], OCCUPIED);
                y += depth + aisle;
            }
        }
        RoomKind::Hall => {
            let step = rng.random_range(3.0..5.0f64);
            let size = rng.random_range(0.3..0.5f64);
            let mut x = r[0] + step / 2.0;
            while x < r[2] - 1.0 {
                let mut y = r[1] + step / 2.0;
                while y < r[3] - 1.0 {
                    fp.fill([x, y, x + size, y + size], OCCUPIED);
                    y += step;
                }
                x += step;
            }
        }
        RoomKind::Office => {
            for _ in 0..rng.random_range(0..4usize) {
                let (fw, fh) = (rng.random_range(0.5..2.0f64), rng.random_range(0.4..1.2f64));
                if w - 1.6 <= fw || h - 1.6 <= fh {
                    continue;
                }
                let fx = rng.random_range(r[0] + 0.8..r[2] - 0.8 - fw);
                let fy = rng.random_range(r[1] + 0.8..r[3] - 0.8 - fh);
                fp.fill([fx, fy, fx + fw, fy + fh], OCCUPIED);
            }
        }
        RoomKind::Empty => {}
    }
    kind
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_seed_gives_one_plan_with_rooms_corridors_and_walls() {
        let draw = |s| floor_plan(&mut rand_chacha::ChaCha8Rng::seed_from_u64(s));
        let a = draw(3);
        assert_eq!(a, draw(3));
        assert_ne!(a.pixels, draw(4).pixels);
        for s in 0..20 {
            let fp = draw(s);
            let w = fp.width as f64 * fp.resolution - 2.0 * MARGIN;
            assert!((10.0..=100.5).contains(&w), "{w}");
            assert!(!fp.corridors.is_empty() && fp.rooms.len() >= 2, "seed {s}");
            // Unknown outside, walls at the building's edge, free corridors.
            assert_eq!(fp.pixels[0], UNKNOWN);
            assert_eq!(fp.at(MARGIN - WALL / 2.0, MARGIN + 1.0), Some(OCCUPIED));
            let c = fp.corridors[0];
            let cy = (c[1] + c[3]) / 2.0;
            let along = (0..100).map(|k| c[0] + (c[2] - c[0]) * (k as f64 + 0.5) / 100.0);
            let free = along.filter(|&x| fp.at(x, cy) == Some(FREE)).count();
            assert!(free >= 90, "seed {s}: the corridor is open ({free} of 100)");
            let counts = |v| fp.pixels.iter().filter(|&&p| p == v).count();
            assert!(counts(FREE) > counts(OCCUPIED), "seed {s}");
        }
    }
}
