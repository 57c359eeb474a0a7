//! Contour tracing of obstacle cells into simple rings without holes, in
//! integer coordinates of **eighths of a cell** (exact).
//!
//! Coordinates: cell `(i, j)` (column `i` from the left, row `j` from the
//! **bottom**) covers `[8i, 8i + 8] x [8j, 8j + 8]`.
//!
//! 1. **Corner contacts.** Where two obstacle cells touch only at a corner
//!    (the other two cells around it free), the corner would be a point of
//!    two open obstacles' boundaries, i.e. free: a passage of zero width. The
//!    two cells are joined by a square of a quarter cell, `[8i - 2, 8i] x
//!    [8j, 8j + 2]` or `[8i, 8i + 2] x [8j, 8j + 2]` (in the free cell above
//!    the corner), so the corner lies inside the obstacle and every ring is
//!    simple (no vertex visited twice).
//! 2. **Holes.** A free area enclosed by obstacle cells (a 4-connected set of
//!    free cells not touching the map's border) would make its component a
//!    polygon with a hole. When the tolerance allows a growth of one cell,
//!    a hole every cell of which touches an obstacle cell (a slit, a cell or
//!    two inside a shelf) is filled instead: every point of it lies within a
//!    cell of an obstacle cell. Every hole is crossed by a vertical **cut** line
//!    `x = 8c + 4` through the middle of one of its columns `c` (fewest cuts:
//!    interval stabbing over the holes' column ranges).
//! 3. **Slabs.** Between consecutive cuts, the obstacle is traced within the
//!    slab of columns `[c_k, c_{k+1}]`, trimmed to `x` in `[8 c_k + 3,
//!    8 c_{k+1} + 5]`: the slabs on either side of a cut overlap by a quarter
//!    cell (`[8c + 3, 8c + 5]`), so every point inside the obstacle, on a cut
//!    too, is inside some piece, and pieces never merely touch. No hole lies
//!    within a slab (each hole reaches past a cut by more than the overlap on
//!    both sides), so each piece's boundary is one counter-clockwise ring.
//!
//! A ring is followed edge by edge with the obstacle on its left; only
//! corners are kept.

use std::collections::VecDeque;

/// Obstacle cells, row `j` from the bottom.
#[derive(Clone, Debug)]
pub struct Grid {
    w: usize,
    h: usize,
    cells: Vec<bool>,
}

impl Grid {
    /// From rows listed top first (image order), `true` for an obstacle.
    pub fn from_rows(w: usize, h: usize, rows_top_first: &[bool]) -> Grid {
        let mut cells = vec![false; w * h];
        for r in 0..h {
            let j = h - 1 - r;
            cells[j * w..(j + 1) * w].copy_from_slice(&rows_top_first[r * w..(r + 1) * w]);
        }
        Grid { w, h, cells }
    }

    /// Whether cell `(i, j)` is an obstacle (`false` outside the grid).
    #[inline]
    pub fn at(&self, i: i64, j: i64) -> bool {
        i >= 0
            && j >= 0
            && (i as usize) < self.w
            && (j as usize) < self.h
            && self.cells[j as usize * self.w + i as usize]
    }

    /// Whether vertex `(i, j)` is a corner contact (two obstacle cells
    /// diagonal to each other, the other two free).
    #[inline]
    fn contact(&self, i: i64, j: i64) -> bool {
        let (nw, ne, sw, se) = (
            self.at(i - 1, j),
            self.at(i, j),
            self.at(i - 1, j - 1),
            self.at(i, j - 1),
        );
        (sw && ne && !nw && !se) || (nw && se && !ne && !sw)
    }
}

/// The traced rings and what was found on the way.
#[derive(Clone, Debug, Default)]
pub struct Rings {
    /// Counter-clockwise rings, in eighths of a cell.
    pub pieces: Vec<Vec<(i64, i64)>>,
    /// Components of obstacle cells (8-connected).
    pub components: usize,
    /// Enclosed free areas (not filled).
    pub holes: usize,
    /// Enclosed free areas filled because every cell of them touches an
    /// obstacle cell (see [`trace_rings`]).
    pub filled_holes: usize,
    /// Components of one cell.
    pub specks: usize,
    /// Cut lines.
    pub cuts: usize,
    /// Corner contacts joined.
    pub corner_contacts: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dir {
    Up,
    Right,
    Down,
    Left,
}

/// The 4-connected free areas that do not touch the border, as column
/// ranges; with `fill_thin`, those whose every cell has an obstacle cell
/// beside it (so every point of them lies within one cell of an obstacle
/// cell) become obstacle cells instead, and are counted apart.
fn holes(g: &mut Grid, fill_thin: bool) -> (Vec<(usize, usize)>, usize) {
    let (w, h) = (g.w, g.h);
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    let mut filled = 0;
    let mut queue = VecDeque::new();
    let mut cells = Vec::new();
    for start in 0..w * h {
        if g.cells[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        queue.push_back(start);
        cells.clear();
        let (mut lo, mut hi, mut border, mut thin) = (usize::MAX, 0, false, true);
        while let Some(k) = queue.pop_front() {
            cells.push(k);
            let (i, j) = (k % w, k / w);
            lo = lo.min(i);
            hi = hi.max(i);
            border |= i == 0 || j == 0 || i == w - 1 || j == h - 1;
            let blocked = |n: usize| g.cells[n];
            thin &= (i > 0 && blocked(k - 1))
                || (i + 1 < w && blocked(k + 1))
                || (j > 0 && blocked(k - w))
                || (j + 1 < h && blocked(k + w));
            let mut visit = |n: usize| {
                if !g.cells[n] && !seen[n] {
                    seen[n] = true;
                    queue.push_back(n);
                }
            };
            if i > 0 {
                visit(k - 1);
            }
            if i + 1 < w {
                visit(k + 1);
            }
            if j > 0 {
                visit(k - w);
            }
            if j + 1 < h {
                visit(k + w);
            }
        }
        if border {
            continue;
        }
        if fill_thin && thin {
            for &k in &cells {
                g.cells[k] = true;
            }
            filled += 1;
        } else {
            out.push((lo, hi));
        }
    }
    (out, filled)
}

/// Components of obstacle cells (8-connected) and how many are one cell.
fn components(g: &Grid) -> (usize, usize) {
    let (w, h) = (g.w as i64, g.h as i64);
    let mut seen = vec![false; g.w * g.h];
    let (mut count, mut specks) = (0, 0);
    let mut stack = Vec::new();
    for start in 0..g.w * g.h {
        if !g.cells[start] || seen[start] {
            continue;
        }
        count += 1;
        seen[start] = true;
        stack.push(start);
        let mut size = 0usize;
        while let Some(k) = stack.pop() {
            size += 1;
            let (i, j) = ((k % g.w) as i64, (k / g.w) as i64);
            for (di, dj) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (ni, nj) = (i + di, j + dj);
                if ni >= 0 && nj >= 0 && ni < w && nj < h {
                    let n = (nj * w + ni) as usize;
                    if g.cells[n] && !seen[n] {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
        }
        if size == 1 {
            specks += 1;
        }
    }
    (count, specks)
}

/// Fewest columns such that every `[lo, hi]` range contains one.
fn stab(mut ranges: Vec<(usize, usize)>) -> Vec<usize> {
    ranges.sort_by_key(|&(lo, hi)| (hi, lo));
    let mut cuts: Vec<usize> = Vec::new();
    for (lo, hi) in ranges {
        if cuts.last().is_none_or(|&c| c < lo) {
            cuts.push(hi);
        }
    }
    cuts
}

/// One slab: cell columns `a..=b`, trimmed to `x` in `[x_lo, x_hi]` (eighths).
struct Slab {
    a: i64,
    b: i64,
    x_lo: i64,
    x_hi: i64,
}

impl Slab {
    #[inline]
    fn x(&self, i: i64) -> i64 {
        if i == self.a {
            self.x_lo
        } else if i == self.b + 1 {
            self.x_hi
        } else {
            8 * i
        }
    }
}

/// Traces every obstacle piece of `g` (see the module docs).
pub fn trace_rings(g: &Grid, fill_thin_holes: bool) -> Result<Rings, String> {
    let mut g = g.clone();
    let (holes, filled_holes) = holes(&mut g, fill_thin_holes);
    let g = &g;
    let (components, specks) = components(g);
    let mut corner_contacts = 0;
    for j in 1..g.h as i64 {
        for i in 1..g.w as i64 {
            corner_contacts += usize::from(g.contact(i, j));
        }
    }
    let cuts = stab(holes.clone());
    let mut slabs = Vec::with_capacity(cuts.len() + 1);
    let mut a = 0i64;
    let mut x_lo = 0i64;
    for &c in &cuts {
        let c = c as i64;
        slabs.push(Slab {
            a,
            b: c,
            x_lo,
            x_hi: 8 * c + 5,
        });
        a = c;
        x_lo = 8 * c + 3;
    }
    slabs.push(Slab {
        a,
        b: g.w as i64 - 1,
        x_lo,
        x_hi: 8 * g.w as i64,
    });
    let mut pieces = Vec::new();
    for s in &slabs {
        trace_slab(g, s, &mut pieces)?;
    }
    Ok(Rings {
        pieces,
        components,
        holes: holes.len(),
        filled_holes,
        specks,
        cuts: cuts.len(),
        corner_contacts,
    })
}

/// Traces the rings of one slab into `out`.
fn trace_slab(g: &Grid, s: &Slab, out: &mut Vec<Vec<(i64, i64)>>) -> Result<(), String> {
    let h = g.h as i64;
    let cols = (s.b - s.a + 2) as usize; // vertex columns a..=b+1
    let at = |i: i64, j: i64| i >= s.a && i <= s.b && g.at(i, j);
    // Visited boundary segments: horizontal from (i, j) to (i + 1, j), and
    // vertical from (i, j) to (i, j + 1); indexed by (i - a, j).
    let idx = |i: i64, j: i64| (j as usize) * cols + (i - s.a) as usize;
    let mut hseen = vec![false; cols * (g.h + 1)];
    let mut vseen = vec![false; cols * (g.h + 1)];
    for j in 0..=h {
        for i in s.a..=s.b {
            let (below, above) = (at(i, j - 1), at(i, j));
            if below == above || hseen[idx(i, j)] {
                continue;
            }
            let start = if above {
                (i, j, Dir::Right)
            } else {
                (i + 1, j, Dir::Left)
            };
            let ring = follow(s, &at, start, &idx, &mut hseen, &mut vseen)?;
            let area2: i128 = (0..ring.len())
                .map(|k| {
                    let (p, q) = (ring[k], ring[(k + 1) % ring.len()]);
                    i128::from(p.0) * i128::from(q.1) - i128::from(q.0) * i128::from(p.1)
                })
                .sum();
            if ring.len() < 4 || area2 <= 0 {
                return Err(format!(
                    "a ring of {} vertices with twice the area {area2} in the slab of columns {}..={} (a hole the cuts missed)",
                    ring.len(),
                    s.a,
                    s.b
                ));
            }
            out.push(ring);
        }
    }
    Ok(())
}

/// Follows one ring from the directed unit edge `start` (start vertex and
/// direction), the obstacle on its left, marking its edges.
fn follow(
    s: &Slab,
    at: &impl Fn(i64, i64) -> bool,
    start: (i64, i64, Dir),
    idx: &impl Fn(i64, i64) -> usize,
    hseen: &mut [bool],
    vseen: &mut [bool],
) -> Result<Vec<(i64, i64)>, String> {
    let mut ring = Vec::new();
    let (mut x, mut y, mut d) = start;
    loop {
        let (ex, ey) = match d {
            Dir::Right => {
                hseen[idx(x, y)] = true;
                (x + 1, y)
            }
            Dir::Left => {
                hseen[idx(x - 1, y)] = true;
                (x - 1, y)
            }
            Dir::Up => {
                vseen[idx(x, y)] = true;
                (x, y + 1)
            }
            Dir::Down => {
                vseen[idx(x, y - 1)] = true;
                (x, y - 1)
            }
        };
        let (nw, ne, sw, se) = (
            at(ex - 1, ey),
            at(ex, ey),
            at(ex - 1, ey - 1),
            at(ex, ey - 1),
        );
        let (cx, cy) = (8 * ex, 8 * ey);
        let nd = if sw && ne && !nw && !se {
            // Corner contact: join the cells, a quarter-cell square above-left.
            match d {
                Dir::Down => {
                    ring.extend([(cx, cy + 2), (cx - 2, cy + 2), (cx - 2, cy)]);
                    Dir::Left
                }
                Dir::Up => {
                    ring.push((s.x(ex), cy));
                    Dir::Right
                }
                _ => return Err(format!("bad arrival at corner contact ({ex}, {ey})")),
            }
        } else if nw && se && !ne && !sw {
            // Corner contact: a quarter-cell square above-right.
            match d {
                Dir::Left => {
                    ring.extend([(cx + 2, cy), (cx + 2, cy + 2), (cx, cy + 2)]);
                    Dir::Up
                }
                Dir::Right => {
                    ring.push((s.x(ex), cy));
                    Dir::Down
                }
                _ => return Err(format!("bad arrival at corner contact ({ex}, {ey})")),
            }
        } else {
            let nd = if nw && !ne {
                Dir::Up
            } else if ne && !se {
                Dir::Right
            } else if se && !sw {
                Dir::Down
            } else if sw && !nw {
                Dir::Left
            } else {
                return Err(format!("no boundary edge leaves vertex ({ex}, {ey})"));
            };
            if nd != d {
                ring.push((s.x(ex), cy));
            }
            nd
        };
        (x, y, d) = (ex, ey, nd);
        if (x, y, d) == start {
            break;
        }
    }
    Ok(ring)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace_rings_test(g: &Grid) -> Result<Rings, String> {
        trace_rings(g, false)
    }

    fn grid(rows: &[&str]) -> Grid {
        let h = rows.len();
        let w = rows[0].len();
        let cells: Vec<bool> = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '#'))
            .collect();
        Grid::from_rows(w, h, &cells)
    }

    #[test]
    fn a_square_is_one_ring() {
        let r = trace_rings_test(&grid(&["....", ".##.", ".##.", "...."])).unwrap();
        assert_eq!(r.pieces, vec![vec![(24, 8), (24, 24), (8, 24), (8, 8)]]);
        assert_eq!((r.components, r.holes, r.specks, r.cuts), (1, 0, 0, 0));
    }

    #[test]
    fn a_ring_wall_is_cut_into_overlapping_pieces() {
        let r = trace_rings_test(&grid(&["#####", "#...#", "#...#", "#####"])).unwrap();
        assert_eq!((r.components, r.holes, r.cuts), (1, 1, 1));
        // The hole spans columns 1..=3: cut through column 3 (x = 28); two
        // C-shaped pieces overlapping on x in [27, 29].
        assert_eq!(r.pieces.len(), 2);
        let xs: Vec<(i64, i64)> = r
            .pieces
            .iter()
            .map(|p| {
                let lo = p.iter().map(|v| v.0).min().unwrap();
                let hi = p.iter().map(|v| v.0).max().unwrap();
                (lo, hi)
            })
            .collect();
        assert!(xs.contains(&(0, 29)), "{xs:?}");
        assert!(xs.contains(&(27, 40)), "{xs:?}");
    }

    #[test]
    fn corner_contacts_are_joined() {
        let r = trace_rings_test(&grid(&["#.", ".#"])).unwrap();
        assert_eq!(r.corner_contacts, 1);
        assert_eq!(r.pieces.len(), 1);
        let ring = &r.pieces[0];
        let mut sorted = ring.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), ring.len(), "a vertex repeats: {ring:?}");
        assert!(ring.contains(&(10, 8)) && ring.contains(&(10, 10)) && ring.contains(&(8, 10)));
    }
}
