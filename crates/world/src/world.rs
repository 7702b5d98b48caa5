//! The static world: bounds, wall segments and obstacle cells, and the geometric queries the
//! planners ask of it. parry (f64) does the distance and ray queries over a bounding-volume
//! hierarchy of the walls; its glam types stay inside this module.

use crate::defaults::limits::FREE_AREA_CELL;
use crate::geometry::{
    Point, Rect, point_segment_distance, polygon_contains, segment_segment_distance,
};
use crate::occupancy::OccupancyGrid;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{self, PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Polyline, Segment};

/// How close (m) a wall's distance from a swept segment may come to the disc radius before
/// [`World::sweep_clear`] leaves the decision to parry. Both distance computations are
/// accurate to about 1e-12 m on maps of kilometres, so a margin this wide keeps their answers
/// identical.
const SWEEP_AMBIGUITY: f64 = 1e-9;

/// Cells per side of the wall grid are chosen so that a cell is at least this wide (m):
/// roadmap edges are a few metres long, so a query visits a few dozen cells.
const WALL_GRID_MIN_CELL: f64 = 1.0;
/// Upper bound on the number of wall-grid cells (bounds a huge, sparse world's memory).
const WALL_GRID_MAX_CELLS: f64 = 65_536.0;

/// A wall segment `[a, b]` in metres.
pub type WallSegment = [Point; 2];

fn to_parry(p: &Point) -> Vector {
    Vector::new(p.x, p.y)
}

/// Bounds, walls and (for map-based scenarios) obstacle cells.
#[derive(Clone)]
pub struct World {
    bounds: Rect,
    walls: Vec<WallSegment>,
    occupancy: Option<OccupancyGrid>,
    /// Solid polygons (their edges are also in `walls`).
    obstacles: Vec<(Rect, Vec<Point>)>,
    /// `None` when there are no walls (parry's BVH wants at least one leaf).
    shape: Option<Polyline>,
    /// The walls bucketed by area, for the swept-disc test of roadmap edges.
    grid: WallGrid,
}

impl std::fmt::Debug for World {
    // The BVH is derived data and thousands of lines long; leave it out.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("bounds", &self.bounds)
            .field("walls", &self.walls.len())
            .field(
                "occupancy",
                &self.occupancy.as_ref().map(|g| (g.width, g.height)),
            )
            .finish()
    }
}

impl World {
    /// A world from its bounds, wall segments and optional obstacle grid. Zero-length
    /// segments are dropped (they cannot block anything a point test would not).
    pub fn new(bounds: Rect, walls: Vec<WallSegment>, occupancy: Option<OccupancyGrid>) -> Self {
        let walls: Vec<WallSegment> = walls.into_iter().filter(|[a, b]| a != b).collect();
        let shape = Self::build_shape(&walls);
        let grid = WallGrid::new(&bounds, &walls);
        World {
            bounds,
            walls,
            occupancy,
            obstacles: Vec::new(),
            shape,
            grid,
        }
    }

    /// Adds solid polygonal obstacles (pillars, blocks of rooms nobody enters): their edges
    /// become walls and their interiors are not free space.
    pub fn with_obstacles(mut self, obstacles: Vec<Vec<Point>>) -> Self {
        for polygon in obstacles {
            let n = polygon.len();
            for i in 0..n {
                let (a, b) = (polygon[i], polygon[(i + 1) % n]);
                if a != b {
                    self.walls.push([a, b]);
                }
            }
            if let Some(rect) = Rect::around(&polygon) {
                self.obstacles.push((rect, polygon));
            }
        }
        self.shape = Self::build_shape(&self.walls);
        self.grid = WallGrid::new(&self.bounds, &self.walls);
        self
    }

    /// The solid obstacle polygons.
    pub fn obstacles(&self) -> impl Iterator<Item = &[Point]> {
        self.obstacles.iter().map(|(_, polygon)| polygon.as_slice())
    }

    fn build_shape(walls: &[WallSegment]) -> Option<Polyline> {
        (!walls.is_empty()).then(|| {
            let vertices = walls
                .iter()
                .flat_map(|[a, b]| [to_parry(a), to_parry(b)])
                .collect();
            let indices = (0..walls.len() as u32)
                .map(|i| [2 * i, 2 * i + 1])
                .collect();
            Polyline::new(vertices, Some(indices))
        })
    }

    /// The world rectangle; the robot disc must stay inside it.
    pub fn bounds(&self) -> Rect {
        self.bounds
    }

    /// Every wall segment (given polylines split into segments, plus traced map boundaries).
    pub fn walls(&self) -> &[WallSegment] {
        &self.walls
    }

    /// The obstacle grid of a map-based scenario.
    pub fn occupancy(&self) -> Option<&OccupancyGrid> {
        self.occupancy.as_ref()
    }

    /// Distance from `p` to the nearest wall (infinite when there are none).
    pub fn wall_distance(&self, p: &Point) -> f64 {
        match &self.shape {
            Some(shape) => shape.distance_to_local_point(to_parry(p), true),
            None => f64::INFINITY,
        }
    }

    /// Distance from the segment `a`–`b` to the nearest wall (infinite when there are none).
    pub fn segment_wall_distance(&self, a: &Point, b: &Point) -> f64 {
        let Some(shape) = &self.shape else {
            return f64::INFINITY;
        };
        if a == b {
            return self.wall_distance(a);
        }
        let segment = Segment::new(to_parry(a), to_parry(b));
        match query::distance(&Pose::IDENTITY, &segment, &Pose::IDENTITY, shape) {
            Ok(d) => d.distance,
            // parry supports segment-versus-polyline; should that ever change, fall back to
            // the exhaustive test rather than report a wrong answer.
            Err(_) => self
                .walls
                .iter()
                .map(|[c, d]| segment_segment_distance(a, b, c, d))
                .fold(f64::INFINITY, f64::min),
        }
    }

    fn inside_shrunk_bounds(&self, p: &Point, radius: f64) -> bool {
        p.x - radius >= self.bounds.min.x
            && p.x + radius <= self.bounds.max.x
            && p.y - radius >= self.bounds.min.y
            && p.y + radius <= self.bounds.max.y
    }

    /// Whether `p` lies in an obstacle cell or inside (or on) a solid obstacle polygon.
    pub fn in_obstacle(&self, p: &Point) -> bool {
        self.occupancy
            .as_ref()
            .is_some_and(|grid| grid.point_blocked(p))
            || self
                .obstacles
                .iter()
                .any(|(rect, polygon)| rect.contains(p) && polygon_contains(polygon, p))
    }

    /// Whether a disc of `radius` centred at `p` is inside the bounds and touches no wall and
    /// no obstacle cell. Touching (distance exactly `radius`) counts as a collision.
    pub fn disc_free(&self, p: &Point, radius: f64) -> bool {
        self.inside_shrunk_bounds(p, radius)
            && !self.in_obstacle(p)
            && self.wall_distance(p) > radius
    }

    /// Whether the disc swept from `a` to `b` stays inside the bounds and touches no wall.
    /// The bounds are convex, so checking both ends suffices for them; obstacle cells and
    /// polygons are bounded by walls, so a sweep that crosses no wall stays outside them.
    pub fn swept_disc_free(&self, a: &Point, b: &Point, radius: f64) -> bool {
        self.disc_free(a, radius) && self.disc_free(b, radius) && self.sweep_clear(a, b, radius)
    }

    /// Whether every wall is farther than `radius` from the segment `a`–`b`: the part of
    /// [`World::swept_disc_free`] beyond its two end tests, for callers that know both ends
    /// are free (roadmap edges between collision-free nodes). Exactly
    /// `segment_wall_distance(a, b) > radius`, decided mostly without parry: only walls in
    /// the grid cells near the segment are measured, and only when some wall's distance is
    /// within 1e-9 m of `radius` does parry decide, so that rounding
    /// differences between the two distance computations cannot change an answer.
    pub fn sweep_clear(&self, a: &Point, b: &Point, radius: f64) -> bool {
        if a == b || !radius.is_finite() || radius <= SWEEP_AMBIGUITY {
            return self.segment_wall_distance(a, b) > radius;
        }
        match self.grid.sweep(&self.walls, a, b, radius) {
            Sweep::Clear => true,
            Sweep::Blocked => false,
            Sweep::Ambiguous => self.segment_wall_distance(a, b) > radius,
        }
    }

    /// Whether the straight line from `a` to `b` crosses or touches no wall.
    pub fn line_of_sight(&self, a: &Point, b: &Point) -> bool {
        let Some(shape) = &self.shape else {
            return true;
        };
        let ray = Ray::new(to_parry(a), to_parry(b) - to_parry(a));
        // Time of impact is in units of the a→b vector: a hit at t ≤ 1 is between them.
        shape.cast_local_ray(&ray, 1.0, true).is_none()
    }

    /// Area (m²) of the free configuration space of a disc of `radius`: the set of centres
    /// where [`World::disc_free`] holds. Estimated by classifying the centres of a grid of
    /// [`FREE_AREA_CELL`] cells, so the error is at most about (free-space perimeter ×
    /// cell / 2) and in practice far less; tests compare it with exact areas.
    pub fn free_area(&self, radius: f64) -> f64 {
        let cell = FREE_AREA_CELL;
        let columns = (self.bounds.width() / cell).ceil() as usize;
        let rows = (self.bounds.height() / cell).ceil() as usize;
        let centre = |c: usize, r: usize| {
            Point::new(
                self.bounds.min.x + (c as f64 + 0.5) * cell,
                self.bounds.min.y + (r as f64 + 0.5) * cell,
            )
        };
        let mut blocked = vec![false; columns * rows];
        // Rasterise each wall's disc-dilation over its own bounding box only: far cheaper than
        // a distance query per cell.
        for [a, b] in &self.walls {
            let to_col = |x: f64| ((x - self.bounds.min.x) / cell - 0.5).floor().max(0.0) as usize;
            let to_row = |y: f64| ((y - self.bounds.min.y) / cell - 0.5).floor().max(0.0) as usize;
            let c0 = to_col(a.x.min(b.x) - radius);
            let c1 = (to_col(a.x.max(b.x) + radius) + 1).min(columns.saturating_sub(1));
            let r0 = to_row(a.y.min(b.y) - radius);
            let r1 = (to_row(a.y.max(b.y) + radius) + 1).min(rows.saturating_sub(1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    if point_segment_distance(&centre(c, r), a, b) <= radius {
                        blocked[r * columns + c] = true;
                    }
                }
            }
        }
        let mut free_cells = 0usize;
        if radius.is_nan() || radius < 0.0 {
            // The row-wise polygon test below relies on cells on a polygon's boundary being
            // blocked already, which a negative or NaN radius does not give.
            for r in 0..rows {
                for c in 0..columns {
                    let p = centre(c, r);
                    if !blocked[r * columns + c]
                        && self.bounds.contains(&p)
                        && self.inside_shrunk_bounds(&p, radius)
                        && !self.in_obstacle(&p)
                    {
                        free_cells += 1;
                    }
                }
            }
            return free_cells as f64 * cell * cell;
        }
        // The remaining tests a row at a time. Along a row each test but the obstacle grid's
        // is a threshold on the cells' x, which grows with the column, so it holds on a
        // range of columns found by bisection with the very expressions the per-cell tests
        // use; the ranges give the same cells. Inside a polygon: `polygon_contains`'s
        // crossing parity, with its crossing points computed once per row by its formula.
        // Its other test, a point exactly on a polygon edge, cannot hold for a cell not
        // blocked above: edges are walls, and such a cell is within `radius` (≥ 0) of one.
        let x_of = |c: usize| centre(c, 0).x;
        let first = |holds: &dyn Fn(f64) -> bool| {
            let (mut lo, mut hi) = (0, columns);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if holds(x_of(mid)) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            lo
        };
        let (min, max) = (self.bounds.min, self.bounds.max);
        let start = first(&|x| x >= min.x).max(first(&|x| x - radius >= min.x));
        let end = first(&|x| x > max.x).min(first(&|x| x + radius > max.x));
        let mut thresholds: Vec<usize> = Vec::new();
        for r in 0..rows {
            let y = centre(0, r).y;
            if !(y >= min.y && y <= max.y && y - radius >= min.y && y + radius <= max.y) {
                continue;
            }
            let row = &mut blocked[r * columns..(r + 1) * columns];
            for (rect, polygon) in &self.obstacles {
                if !(rect.min.y <= y && y <= rect.max.y) {
                    continue;
                }
                let inside_rect = first(&|x| rect.min.x <= x)..first(&|x| x > rect.max.x);
                thresholds.clear();
                let n = polygon.len();
                for i in 0..n {
                    let (a, b) = (polygon[i], polygon[(i + 1) % n]);
                    if (a.y > y) != (b.y > y) {
                        let x_cross = a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x);
                        // Columns from here on have x ≥ the crossing: it no longer counts.
                        thresholds.push(first(&|x| x >= x_cross || x_cross.is_nan()));
                    }
                }
                thresholds.sort_unstable();
                // Between the j-th and (j+1)-th threshold, m - j crossings lie to the right.
                let m = thresholds.len();
                for j in 0..=m {
                    if (m - j) % 2 == 1 {
                        let lo = if j == 0 { 0 } else { thresholds[j - 1] };
                        let hi = thresholds.get(j).copied().unwrap_or(columns);
                        let lo = lo.max(inside_rect.start);
                        let hi = hi.min(inside_rect.end);
                        if lo < hi {
                            row[lo..hi].fill(true);
                        }
                    }
                }
            }
            if start >= end {
                continue;
            }
            free_cells += match &self.occupancy {
                None => row[start..end].iter().filter(|&&b| !b).count(),
                Some(grid) => (start..end)
                    .filter(|&c| !row[c] && !grid.point_blocked(&centre(c, r)))
                    .count(),
            };
        }
        free_cells as f64 * cell * cell
    }
}

/// What the wall grid could decide about a swept segment.
enum Sweep {
    /// Every wall is farther than the radius by more than [`SWEEP_AMBIGUITY`].
    Clear,
    /// Some wall is nearer than the radius by more than [`SWEEP_AMBIGUITY`].
    Blocked,
    /// Neither: parry decides.
    Ambiguous,
}

/// The walls bucketed into a uniform grid over the world bounds: cell `(c, r)` lists every
/// wall whose bounding box overlaps it (walls outside the bounds are clamped to the border
/// cells, so every wall is listed somewhere).
#[derive(Clone)]
struct WallGrid {
    origin: Point,
    cell: f64,
    columns: usize,
    rows: usize,
    /// `cell_starts[i]..cell_starts[i + 1]` indexes `entries` for cell `i = r * columns + c`.
    cell_starts: Vec<u32>,
    entries: Vec<u32>,
    /// Per wall: its first (lowest) column and row, so a query tests each wall once.
    first_cell: Vec<(usize, usize)>,
}

impl WallGrid {
    fn new(bounds: &Rect, walls: &[WallSegment]) -> Self {
        let (width, height) = (bounds.width().max(0.0), bounds.height().max(0.0));
        let cell = WALL_GRID_MIN_CELL
            .max((width * height / WALL_GRID_MAX_CELLS).sqrt())
            .max(f64::MIN_POSITIVE);
        let columns = ((width / cell).ceil() as usize).max(1);
        let rows = ((height / cell).ceil() as usize).max(1);
        let mut grid = WallGrid {
            origin: bounds.min,
            cell,
            columns,
            rows,
            cell_starts: Vec::new(),
            entries: Vec::new(),
            first_cell: Vec::with_capacity(walls.len()),
        };
        let ranges: Vec<_> = walls
            .iter()
            .map(|[a, b]| grid.cell_range(a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)))
            .collect();
        let mut counts = vec![0u32; columns * rows];
        for &(c0, r0, c1, r1) in &ranges {
            grid.first_cell.push((c0, r0));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    counts[r * columns + c] += 1;
                }
            }
        }
        grid.cell_starts = Vec::with_capacity(counts.len() + 1);
        let mut total = 0u32;
        grid.cell_starts.push(0);
        for n in &counts {
            total += n;
            grid.cell_starts.push(total);
        }
        let mut fill: Vec<u32> = grid.cell_starts[..counts.len()].to_vec();
        grid.entries = vec![0; total as usize];
        for (wall, &(c0, r0, c1, r1)) in ranges.iter().enumerate() {
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let slot = &mut fill[r * columns + c];
                    grid.entries[*slot as usize] = wall as u32;
                    *slot += 1;
                }
            }
        }
        grid
    }

    /// The cells (first column, first row, last column, last row) a box overlaps, clamped
    /// to the grid.
    fn cell_range(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> (usize, usize, usize, usize) {
        let column = |x: f64| {
            (((x - self.origin.x) / self.cell).floor().max(0.0) as usize).min(self.columns - 1)
        };
        let row = |y: f64| {
            (((y - self.origin.y) / self.cell).floor().max(0.0) as usize).min(self.rows - 1)
        };
        (column(x0), row(y0), column(x1), row(y1))
    }

    fn sweep(&self, walls: &[WallSegment], a: &Point, b: &Point, radius: f64) -> Sweep {
        // Any wall within `radius + SWEEP_AMBIGUITY` of the segment overlaps this box, and
        // so shares a cell with it.
        let reach = radius + 2.0 * SWEEP_AMBIGUITY;
        let (x0, y0) = (a.x.min(b.x) - reach, a.y.min(b.y) - reach);
        let (x1, y1) = (a.x.max(b.x) + reach, a.y.max(b.y) + reach);
        let (c0, r0, c1, r1) = self.cell_range(x0, y0, x1, y1);
        // A wall with both ends farther than `reach` on one side of the segment's line is
        // farther than that from the segment (the box test misses these beside a diagonal).
        let along = b - a;
        let length = along.norm();
        let side = |p: &Point| (along.x * (p.y - a.y) - along.y * (p.x - a.x)) / length;
        let mut ambiguous = false;
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = r * self.columns + c;
                let list =
                    &self.entries[self.cell_starts[i] as usize..self.cell_starts[i + 1] as usize];
                for &wall in list {
                    let (wc, wr) = self.first_cell[wall as usize];
                    // The first cell the wall and the query box share: visit it there only.
                    if (wc.max(c0), wr.max(r0)) != (c, r) {
                        continue;
                    }
                    let [p, q] = &walls[wall as usize];
                    if p.x.max(q.x) < x0
                        || p.x.min(q.x) > x1
                        || p.y.max(q.y) < y0
                        || p.y.min(q.y) > y1
                    {
                        continue;
                    }
                    let (sp, sq) = (side(p), side(q));
                    if (sp > reach && sq > reach) || (sp < -reach && sq < -reach) {
                        continue;
                    }
                    let d = segment_segment_distance(a, b, p, q);
                    if d <= radius - SWEEP_AMBIGUITY {
                        return Sweep::Blocked;
                    }
                    if d <= radius + SWEEP_AMBIGUITY {
                        ambiguous = true;
                    }
                }
            }
        }
        if ambiguous {
            Sweep::Ambiguous
        } else {
            Sweep::Clear
        }
    }
}
