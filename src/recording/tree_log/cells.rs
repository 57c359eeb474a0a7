//! The quadtree of the growing tree's cells (see the tree log's documentation).

/// A cell's quadtree level is at most this: points closer than 1/65536 of
/// the workspace share a leaf whatever its size.
const MAX_LEVEL: u8 = 16;

/// One cell of the quadtree.
#[derive(Debug)]
struct Cell {
    /// `[x0, y0, x1, y1]`.
    bounds: [f64; 4],
    level: u8,
    /// The first of its four children, once it split.
    children: Option<u32>,
    /// Its nodes (a leaf's), in increasing id order.
    members: Vec<u32>,
}

impl Cell {
    /// Which child quadrant `p` falls in.
    fn quadrant(&self, p: [f64; 2]) -> u32 {
        let [x0, y0, x1, y1] = self.bounds;
        let (mx, my) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        u32::from(p[0] >= mx) + 2 * u32::from(p[1] >= my)
    }
}

/// The quadtree of the growing tree's cells: every node is in the leaf of its
/// point; a leaf holds at most `capacity` nodes (unless it is at
/// [`MAX_LEVEL`]). Deterministic: the same insertions give the same cells.
#[derive(Debug)]
pub(crate) struct Cells {
    cells: Vec<Cell>,
    /// The leaf of each node, by id.
    cell_of: Vec<u32>,
    capacity: usize,
}

impl Cells {
    /// One empty cell over `bounds` (`[x0, y0, x1, y1]`).
    pub fn new(bounds: [f64; 4], capacity: usize) -> Cells {
        Cells {
            cells: vec![Cell {
                bounds,
                level: 0,
                children: None,
                members: Vec::new(),
            }],
            cell_of: Vec::new(),
            capacity: capacity.max(1),
        }
    }

    /// The leaf holding node `id`.
    pub fn cell_of(&self, id: u32) -> Option<u32> {
        self.cell_of.get(id as usize).copied()
    }

    /// The leaf that a point falls in.
    fn leaf_at(&self, p: [f64; 2]) -> u32 {
        let mut c = 0u32;
        while let Some(first) = self.cells[c as usize].children {
            c = first + self.cells[c as usize].quadrant(p);
        }
        c
    }

    /// The nodes of cell `c`, in increasing id order.
    pub fn members(&self, c: u32) -> &[u32] {
        &self.cells[c as usize].members
    }

    /// The nodes in cell `c` and every cell below it.
    pub fn nodes_below(&self, c: u32) -> usize {
        let mut n = 0;
        let mut todo = vec![c];
        while let Some(c) = todo.pop() {
            n += self.cells[c as usize].members.len();
            todo.extend(self.children_of(c));
        }
        n
    }

    /// The four quarters of cell `c` once it split (none for a leaf).
    pub fn children_of(&self, c: u32) -> std::ops::Range<u32> {
        match self.cells[c as usize].children {
            Some(first) => first..first + 4,
            None => 0..0,
        }
    }

    /// Whether cell `c` is a leaf (it holds nodes; it has not split).
    pub fn is_leaf(&self, c: u32) -> bool {
        self.cells[c as usize].children.is_none()
    }

    /// Adds node `id` (the next id, in increasing order) at `points[id]`;
    /// every cell that splits for it is pushed to `split` (its nodes moved
    /// to its children). `points` holds the points of every node so far.
    pub fn insert(&mut self, id: u32, points: &[[f64; 2]], split: &mut Vec<u32>) {
        let Some(&p) = points.get(id as usize) else {
            return;
        };
        let leaf = self.leaf_at(p);
        if self.cell_of.len() <= id as usize {
            self.cell_of.resize(id as usize + 1, 0);
        }
        self.cell_of[id as usize] = leaf;
        self.cells[leaf as usize].members.push(id);
        let mut todo = vec![leaf];
        while let Some(c) = todo.pop() {
            let cell = &self.cells[c as usize];
            if cell.members.len() <= self.capacity || cell.level >= MAX_LEVEL {
                continue;
            }
            let first = self.split(c, points);
            split.push(c);
            todo.extend(first..first + 4);
        }
    }

    /// Splits leaf `c` into four, moving its nodes; returns the first child.
    fn split(&mut self, c: u32, points: &[[f64; 2]]) -> u32 {
        let first = self.cells.len() as u32;
        let (bounds, level) = {
            let cell = &self.cells[c as usize];
            (cell.bounds, cell.level)
        };
        let [x0, y0, x1, y1] = bounds;
        let (mx, my) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        for q in 0..4u32 {
            let (qx, qy) = (q % 2, q / 2);
            self.cells.push(Cell {
                bounds: [
                    if qx == 0 { x0 } else { mx },
                    if qy == 0 { y0 } else { my },
                    if qx == 0 { mx } else { x1 },
                    if qy == 0 { my } else { y1 },
                ],
                level: level + 1,
                children: None,
                members: Vec::new(),
            });
        }
        let members = std::mem::take(&mut self.cells[c as usize].members);
        self.cells[c as usize].children = Some(first);
        for id in members {
            let p = points.get(id as usize).copied().unwrap_or([x0, y0]);
            let child = first + self.cells[c as usize].quadrant(p);
            self.cells[child as usize].members.push(id);
            self.cell_of[id as usize] = child;
        }
        first
    }
}

/// The cells to re-log for the nodes `changed` in an iteration (added or
/// changed; any order, repeats allowed), given the leaf of each node
/// (`cell_of`), into `out`: each once, in increasing order. Nodes without a
/// cell are left out. A pure function of its arguments (`out` is a reused
/// buffer).
pub(crate) fn cells_to_log(
    changed: &[u32],
    cell_of: impl Fn(u32) -> Option<u32>,
    out: &mut Vec<u32>,
) {
    out.clear();
    out.extend(changed.iter().filter_map(|&id| cell_of(id)));
    out.sort_unstable();
    out.dedup();
}
