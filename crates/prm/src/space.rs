//! The geometric queries the roadmap needs, as a trait, and an obstacle field for tests.

use nalgebra::Point2;

/// A 2-D world as the roadmap sees it: where the robot disc fits, where it may drive,
/// which landmarks it observes, and the named regions to instantiate. `Sync` because the
/// roadmap asks its collision and visibility queries from several threads.
pub trait Space: Sync {
    /// The rectangle (min, max) that roadmap samples are drawn from.
    fn sample_bounds(&self) -> (Point2<f64>, Point2<f64>);
    /// Area (m²) of the free configuration space of the robot disc.
    fn free_area(&self) -> f64;
    /// Whether the robot disc centred at `p` is collision free.
    fn disc_free(&self, p: &Point2<f64>) -> bool;
    /// Whether the robot disc swept straight from `a` to `b` is collision free.
    fn path_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool;
    /// [`Space::path_free`] for ends already known to be collision free (roadmap nodes), so
    /// an implementation may skip testing them again; the answer must be the same.
    fn sweep_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        self.path_free(a, b)
    }
    /// Appends to `out` the landmarks the sensor observes from `p`.
    fn visible_landmarks(&self, p: &Point2<f64>, out: &mut Vec<Point2<f64>>);
    /// Number of named regions.
    fn region_count(&self) -> usize;
    /// Name of region `i`.
    fn region_name(&self, i: usize) -> &str;
    /// Bounding rectangle (min, max) of region `i`.
    fn region_bounds(&self, i: usize) -> (Point2<f64>, Point2<f64>);
    /// Whether `p` lies in region `i`.
    fn region_contains(&self, i: usize, p: &Point2<f64>) -> bool;
    /// Whether `p` may be a pose instantiation of region `i`: inside it, as far from its
    /// boundary as the space asks (a scenario's `planner.goal_margin`). By default, inside.
    fn instantiable(&self, i: usize, p: &Point2<f64>) -> bool {
        self.region_contains(i, p)
    }
    /// How far inside its regions an instantiation must lie (m), for messages; 0 by default.
    fn instantiation_margin(&self) -> f64 {
        0.0
    }
    /// Every wall segment the robot disc can collide with, the bounds' sides included (for
    /// the collision risk of [`crate::risk`]).
    fn wall_segments(&self) -> Vec<crate::risk::Segment>;
    /// The bare radius of the robot disc (m): what execution counts as a collision, without
    /// any planning clearance.
    fn robot_radius(&self) -> f64;
}

/// The four sides of the rectangle (min, max).
pub fn rectangle_sides(r: &Rectangle) -> [crate::risk::Segment; 4] {
    let (lo, hi) = r;
    let (a, b, c, d) = (*lo, Point2::new(hi.x, lo.y), *hi, Point2::new(lo.x, hi.y));
    [[a, b], [b, c], [c, d], [d, a]]
}

/// An axis-aligned rectangle (min, max).
pub type Rectangle = (Point2<f64>, Point2<f64>);

/// A rectangular field with rectangular obstacles, rectangular regions and landmarks seen
/// within range (obstacles do not hide them): enough geometry for tests and examples.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenField {
    /// The field.
    pub bounds: Rectangle,
    /// Obstacles the robot disc must not touch.
    pub obstacles: Vec<Rectangle>,
    /// Robot disc radius (m).
    pub radius: f64,
    /// Landmark positions.
    pub landmarks: Vec<Point2<f64>>,
    /// Sensor range (m).
    pub range: f64,
    /// Named regions.
    pub regions: Vec<(String, Rectangle)>,
}

fn rect_point_distance(r: &Rectangle, p: &Point2<f64>) -> f64 {
    let dx = (r.0.x - p.x).max(0.0).max(p.x - r.1.x);
    let dy = (r.0.y - p.y).max(0.0).max(p.y - r.1.y);
    dx.hypot(dy)
}

fn segment_rect_distance(r: &Rectangle, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    // The distance from a segment to a convex box is a convex function of the segment
    // parameter, so a ternary search finds its minimum.
    let f = |t: f64| rect_point_distance(r, &(a + (b - a) * t));
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..100 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if f(m1) <= f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0))
}

impl OpenField {
    fn inside_bounds(&self, p: &Point2<f64>) -> bool {
        p.x - self.radius >= self.bounds.0.x
            && p.x + self.radius <= self.bounds.1.x
            && p.y - self.radius >= self.bounds.0.y
            && p.y + self.radius <= self.bounds.1.y
    }
}

impl Space for OpenField {
    fn sample_bounds(&self) -> Rectangle {
        self.bounds
    }

    fn free_area(&self) -> f64 {
        // Exact for non-overlapping obstacles well inside the field: the field shrunk by the
        // radius, minus each obstacle grown by the radius (a rounded rectangle).
        let (w, h) = (
            self.bounds.1.x - self.bounds.0.x - 2.0 * self.radius,
            self.bounds.1.y - self.bounds.0.y - 2.0 * self.radius,
        );
        let blocked: f64 = self
            .obstacles
            .iter()
            .map(|(lo, hi)| {
                let (a, b) = (hi.x - lo.x, hi.y - lo.y);
                a * b
                    + 2.0 * self.radius * (a + b)
                    + std::f64::consts::PI * self.radius * self.radius
            })
            .sum();
        (w.max(0.0) * h.max(0.0) - blocked).max(0.0)
    }

    fn disc_free(&self, p: &Point2<f64>) -> bool {
        self.inside_bounds(p)
            && self
                .obstacles
                .iter()
                .all(|r| rect_point_distance(r, p) > self.radius)
    }

    fn path_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        self.disc_free(a)
            && self.disc_free(b)
            && self
                .obstacles
                .iter()
                .all(|r| segment_rect_distance(r, a, b) > self.radius)
    }

    fn visible_landmarks(&self, p: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        out.extend(
            self.landmarks
                .iter()
                .filter(|l| (*l - p).norm() <= self.range),
        );
    }

    fn region_count(&self) -> usize {
        self.regions.len()
    }

    fn region_name(&self, i: usize) -> &str {
        &self.regions[i].0
    }

    fn region_bounds(&self, i: usize) -> Rectangle {
        self.regions[i].1
    }

    fn region_contains(&self, i: usize, p: &Point2<f64>) -> bool {
        let (lo, hi) = self.regions[i].1;
        p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y
    }

    fn wall_segments(&self) -> Vec<crate::risk::Segment> {
        std::iter::once(&self.bounds)
            .chain(&self.obstacles)
            .flat_map(rectangle_sides)
            .collect()
    }

    fn robot_radius(&self) -> f64 {
        self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swept_disc_is_blocked_by_an_obstacle_between_free_ends() {
        let field = OpenField {
            bounds: (Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)),
            obstacles: vec![(Point2::new(4.0, 4.0), Point2::new(6.0, 6.0))],
            radius: 0.3,
            landmarks: vec![],
            range: 1.0,
            regions: vec![],
        };
        assert!(field.disc_free(&Point2::new(2.0, 5.0)));
        assert!(!field.disc_free(&Point2::new(3.8, 5.0)));
        assert!(!field.disc_free(&Point2::new(0.1, 5.0)));
        assert!(!field.path_free(&Point2::new(2.0, 5.0), &Point2::new(8.0, 5.0)));
        assert!(field.path_free(&Point2::new(2.0, 2.0), &Point2::new(8.0, 2.0)));
        // Passing 0.25 from a corner: blocked by the 0.3 disc.
        assert!(!field.path_free(&Point2::new(2.0, 6.25), &Point2::new(8.0, 6.25)));
        assert!(field.path_free(&Point2::new(2.0, 6.35), &Point2::new(8.0, 6.35)));
        let expected = 9.4 * 9.4 - (4.0 + 2.0 * 0.3 * 4.0 + std::f64::consts::PI * 0.09);
        assert!((field.free_area() - expected).abs() < 1e-12);
    }
}
