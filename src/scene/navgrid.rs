//! The navigation grid: 5 cm cells over the floor, free where a robot of radius 0.3 m fits,
//! reduced to the largest connected island, as habitat-lab's navmesh for the Fetch is.
//!
//! Moves are 8-connected (diagonal moves only where both side cells are free, so paths do not
//! cut corners), costing the distance between cell centres: the geodesic distance is symmetric
//! and never shorter than the straight line.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use nalgebra::{Isometry3, Point3};
use rand::RngExt;

use crate::robot::Footprint;

pub const CELL_SIZE: f64 = 0.05;
pub const ROBOT_RADIUS: f64 = 0.3;
/// In [`NavGrid::distances_keeping_clear`], how much more a step right at an edge costs.
const WALL_COST: f64 = 3.0;

/// A cell index (column, row): the cell covers [x0 + col·s, x0 + (col+1)·s) × the same in y.
pub type Cell = (usize, usize);

/// An obstacle's footprint: a rectangle with centre, heading and half extents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub half: [f64; 2],
}

impl Rect {
    /// Distance from (x, y) to the rectangle (0 inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.signed_distance(x, y).max(0.0)
    }

    /// Distance from (x, y) to the rectangle's edge, negative inside: how deep a point has gone
    /// in, where going deeper must count as coming closer.
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.x, y - self.y);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let (ox, oy) = (lx.abs() - self.half[0], ly.abs() - self.half[1]);
        if ox <= 0.0 && oy <= 0.0 { ox.max(oy) } else { ox.max(0.0).hypot(oy.max(0.0)) }
    }
}

#[derive(Debug, Clone)]
pub struct NavGrid {
    /// World coordinates of the grid's lower-left corner.
    pub origin: [f64; 2],
    pub cols: usize,
    pub rows: usize,
    /// Free for the robot, before keeping the largest island.
    clear: Vec<bool>,
    /// The largest connected island of clear cells: where the robot may stand.
    navigable: Vec<bool>,
}

/// Shortest-path distances (metres) over the navigable cells; `f64::INFINITY` where unreachable.
#[derive(Debug, Clone)]
pub struct DistanceField {
    cols: usize,
    pub metres: Vec<f64>,
}

impl DistanceField {
    pub fn at(&self, cell: Cell) -> f64 {
        self.metres[cell.1 * self.cols + cell.0]
    }
}

impl NavGrid {
    /// Cells over `min`..`max` (world x, y) are free where every obstacle is farther than the
    /// robot's radius from the cell centre.
    pub fn build(min: [f64; 2], max: [f64; 2], obstacles: &[Rect], robot_radius: f64) -> NavGrid {
        let cols = ((max[0] - min[0]) / CELL_SIZE).round() as usize;
        let rows = ((max[1] - min[1]) / CELL_SIZE).round() as usize;
        let mut clear = vec![false; cols * rows];
        for row in 0..rows {
            for col in 0..cols {
                let (x, y) = (
                    min[0] + (col as f64 + 0.5) * CELL_SIZE,
                    min[1] + (row as f64 + 0.5) * CELL_SIZE,
                );
                clear[row * cols + col] = obstacles.iter().all(|o| o.distance(x, y) > robot_radius);
            }
        }
        Self::from_clear_cells(min, cols, rows, clear)
    }

    /// A grid from a given map of clear cells (row-major, row 0 at the bottom).
    pub fn from_clear_cells(
        origin: [f64; 2],
        cols: usize,
        rows: usize,
        clear: Vec<bool>,
    ) -> NavGrid {
        assert_eq!(clear.len(), cols * rows, "one flag per cell");
        let mut grid = NavGrid {
            origin,
            cols,
            rows,
            navigable: vec![false; clear.len()],
            clear,
        };
        grid.keep_largest_island();
        grid
    }

    fn index(&self, cell: Cell) -> usize {
        cell.1 * self.cols + cell.0
    }

    /// The connected components of clear cells (8-connected as the moves are), each a list.
    pub fn islands(&self) -> Vec<Vec<Cell>> {
        let mut seen = vec![false; self.clear.len()];
        let mut islands = Vec::new();
        for start in 0..self.clear.len() {
            if !self.clear[start] || seen[start] {
                continue;
            }
            let mut island = Vec::new();
            let mut queue = VecDeque::from([start]);
            seen[start] = true;
            while let Some(i) = queue.pop_front() {
                let cell = (i % self.cols, i / self.cols);
                island.push(cell);
                for (next, _) in self.moves(cell, &self.clear) {
                    let j = self.index(next);
                    if !seen[j] {
                        seen[j] = true;
                        queue.push_back(j);
                    }
                }
            }
            islands.push(island);
        }
        islands
    }

    fn keep_largest_island(&mut self) {
        if let Some(largest) = self.islands().into_iter().max_by_key(Vec::len) {
            for cell in largest {
                let i = self.index(cell);
                self.navigable[i] = true;
            }
        }
    }

    /// The moves out of `cell` over cells marked in `open`, with their lengths in metres.
    fn moves<'a>(&'a self, cell: Cell, open: &'a [bool]) -> impl Iterator<Item = (Cell, f64)> + 'a {
        let (c, r) = (cell.0 as isize, cell.1 as isize);
        let is_open = move |c: isize, r: isize| {
            c >= 0
                && r >= 0
                && (c as usize) < self.cols
                && (r as usize) < self.rows
                && open[r as usize * self.cols + c as usize]
        };
        const STEPS: [(isize, isize); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        STEPS.iter().filter_map(move |&(dc, dr)| {
            let diagonal = dc != 0 && dr != 0;
            let ok = is_open(c + dc, r + dr)
                && (!diagonal || (is_open(c + dc, r) && is_open(c, r + dr)));
            ok.then(|| {
                let length = if diagonal {
                    CELL_SIZE * std::f64::consts::SQRT_2
                } else {
                    CELL_SIZE
                };
                (((c + dc) as usize, (r + dr) as usize), length)
            })
        })
    }

    pub fn is_navigable(&self, cell: Cell) -> bool {
        cell.0 < self.cols && cell.1 < self.rows && self.navigable[self.index(cell)]
    }

    /// Clear but cut off from the largest island.
    pub fn is_stranded(&self, cell: Cell) -> bool {
        let i = self.index(cell);
        self.clear[i] && !self.navigable[i]
    }

    /// The cell containing world point (x, y), if it is on the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<Cell> {
        let c = ((x - self.origin[0]) / CELL_SIZE).floor();
        let r = ((y - self.origin[1]) / CELL_SIZE).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows)
            .then_some((c as usize, r as usize))
    }

    /// World coordinates of a cell's centre.
    pub fn center(&self, cell: Cell) -> [f64; 2] {
        [
            self.origin[0] + (cell.0 as f64 + 0.5) * CELL_SIZE,
            self.origin[1] + (cell.1 as f64 + 0.5) * CELL_SIZE,
        ]
    }

    pub fn navigable_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (0..self.navigable.len())
            .filter(|&i| self.navigable[i])
            .map(|i| (i % self.cols, i / self.cols))
    }

    pub fn navigable_count(&self) -> usize {
        self.navigable.iter().filter(|&&n| n).count()
    }

    /// The navigable cell whose centre is nearest world point (x, y).
    pub fn nearest_navigable(&self, x: f64, y: f64) -> Option<Cell> {
        let distance = |c: &Cell| {
            let [cx, cy] = self.center(*c);
            (cx - x).hypot(cy - y)
        };
        self.navigable_cells().min_by(|a, b| distance(a).total_cmp(&distance(b)))
    }

    /// A navigable cell drawn uniformly.
    pub fn sample(&self, rng: &mut impl rand::Rng) -> Option<Cell> {
        let count = self.navigable_count();
        (count > 0).then(|| {
            self.navigable_cells()
                .nth(rng.random_range(0..count))
                .expect("count cells exist")
        })
    }

    /// Navigable cells whose centres lie within `radius` of world point (x, y).
    pub fn cells_within(&self, x: f64, y: f64, radius: f64) -> Vec<Cell> {
        // Only the cells in the circle's bounding square can qualify.
        let span = |v: f64, origin: f64, n: usize| {
            let lo = ((v - radius - origin) / CELL_SIZE).floor().max(0.0) as usize;
            let hi = (((v + radius - origin) / CELL_SIZE).ceil().max(0.0) as usize).min(n);
            lo..hi
        };
        let (cols, rows) = (span(x, self.origin[0], self.cols), span(y, self.origin[1], self.rows));
        let mut cells = Vec::new();
        for row in rows {
            for col in cols.clone() {
                let [cx, cy] = self.center((col, row));
                if self.navigable[row * self.cols + col] && (cx - x).hypot(cy - y) <= radius {
                    cells.push((col, row));
                }
            }
        }
        cells
    }

    /// Navigable cells whose centres lie in the box `min`..`max` (x, y) of `frame` (the box is
    /// taken at the frame's height, so only x and y matter).
    pub fn cells_in_box(&self, frame: &Isometry3<f64>, min: [f64; 2], max: [f64; 2]) -> Vec<Cell> {
        self.navigable_cells()
            .filter(|&c| {
                let [cx, cy] = self.center(c);
                let local =
                    frame.inverse_transform_point(&Point3::new(cx, cy, frame.translation.z));
                (min[0]..=max[0]).contains(&local.x) && (min[1]..=max[1]).contains(&local.y)
            })
            .collect()
    }

    /// Geodesic distance from the nearest of `sources` to every cell: one multi-source
    /// Dijkstra pass, so a region's distance field costs the same as a point's.
    pub fn distances_from(&self, sources: &[Cell]) -> DistanceField {
        self.dijkstra(sources, &self.navigable, |_| 1.0)
    }

    /// How much room the base has: the distance (m, along 8-connected steps) from each cell to
    /// the nearest cell it may not stand on; 0 on those.
    pub fn clearance(&self) -> DistanceField {
        let blocked: Vec<Cell> = (0..self.navigable.len())
            .filter(|&i| !self.navigable[i])
            .map(|i| (i % self.cols, i / self.cols))
            .collect();
        self.dijkstra(&blocked, &vec![true; self.navigable.len()], |_| 1.0)
    }

    /// A field for a controller to follow rather than a distance to report: like
    /// [`Self::distances_from`], but a step into a cell with less than `margin` (m) of
    /// [`Self::clearance`] costs up to `1 + WALL_COST` times its length, so that the way
    /// downhill keeps off walls and furniture where there is room. A base that hugs an
    /// obstacle's edge has its moves refused as soon as its heading drifts over the edge.
    pub fn distances_keeping_clear(&self, sources: &[Cell], margin: f64) -> DistanceField {
        let clearance = self.clearance();
        self.dijkstra(sources, &self.navigable, |cell| {
            1.0 + WALL_COST * ((margin - clearance.at(cell)) / margin).clamp(0.0, 1.0)
        })
    }

    /// Multi-source Dijkstra over the cells marked in `open`, a step into a cell costing its
    /// length times `cost(cell)` (≥ 1, so that the field never falls below the geodesic).
    fn dijkstra(&self, sources: &[Cell], open: &[bool], cost: impl Fn(Cell) -> f64) -> DistanceField {
        let mut metres = vec![f64::INFINITY; open.len()];
        // Distances are non-negative, so their bit patterns order as the numbers do.
        let mut heap = BinaryHeap::new();
        for &s in sources.iter().filter(|&&s| s.0 < self.cols && s.1 < self.rows && open[self.index(s)]) {
            metres[self.index(s)] = 0.0;
            heap.push(Reverse((0.0f64.to_bits(), s)));
        }
        while let Some(Reverse((bits, cell))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > metres[self.index(cell)] {
                continue;
            }
            for (next, length) in self.moves(cell, open) {
                let j = self.index(next);
                let through = d + length * cost(next);
                if through < metres[j] {
                    metres[j] = through;
                    heap.push(Reverse((through.to_bits(), next)));
                }
            }
        }
        DistanceField {
            cols: self.cols,
            metres,
        }
    }

    /// Geodesic distance between two world points (their cells), infinite if either is off the
    /// island or they are not connected.
    pub fn geodesic(&self, from: [f64; 2], to: [f64; 2]) -> f64 {
        match (self.cell_at(from[0], from[1]), self.cell_at(to[0], to[1])) {
            (Some(a), Some(b)) if self.is_navigable(a) && self.is_navigable(b) => {
                self.distances_from(&[a]).at(b)
            }
            _ => f64::INFINITY,
        }
    }
}

impl Footprint for NavGrid {
    /// The robot fits at (x, y) when the cell under its centre is navigable: the grid's cells are
    /// already shrunk by the robot's radius.
    fn is_free(&self, x: f64, y: f64) -> bool {
        self.cell_at(x, y).is_some_and(|c| self.is_navigable(c))
    }
}

#[cfg(test)]
mod tests {
    use super::Rect;

    #[test]
    fn a_rectangles_signed_distance_is_the_depth_inside_and_the_distance_outside() {
        // 1 m × 0.4 m, turned a quarter: it spans x in [-0.2, 0.2], y in [-0.5, 0.5].
        let rect = Rect { x: 0.0, y: 0.0, yaw: std::f64::consts::FRAC_PI_2, half: [0.5, 0.2] };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(rect.signed_distance(0.0, 0.0), -0.2), "the middle lies 0.2 from the long sides");
        assert!(close(rect.signed_distance(0.15, 0.0), -0.05));
        assert!(close(rect.signed_distance(0.0, 0.45), -0.05));
        assert!(close(rect.signed_distance(0.5, 0.0), 0.3));
        assert!(close(rect.signed_distance(0.5, 0.9), 0.5), "beyond a corner: 0.3 and 0.4 off");
        assert!(close(rect.distance(0.15, 0.0), 0.0) && close(rect.distance(0.5, 0.9), 0.5));
    }
}
