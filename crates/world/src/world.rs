//! The static world: bounds, wall segments and obstacle cells, and the geometric queries the
//! planners ask of it. parry (f64) does the distance and ray queries over a bounding-volume
//! hierarchy of the walls; its glam types stay inside this module.

use crate::defaults::limits::FREE_AREA_CELL;
use crate::geometry::{Point, Rect, point_segment_distance, polygon_contains};
use crate::occupancy::OccupancyGrid;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{self, PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Polyline, Segment};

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
        World {
            bounds,
            walls,
            occupancy,
            obstacles: Vec::new(),
            shape,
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
                .map(|[c, d]| crate::geometry::segment_segment_distance(a, b, c, d))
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
        self.disc_free(a, radius)
            && self.disc_free(b, radius)
            && self.segment_wall_distance(a, b) > radius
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
        free_cells as f64 * cell * cell
    }
}
