//! Plain 2-D geometry on `nalgebra` points: polygons and segment tests used by validation
//! and by region queries.

use nalgebra::{Point2, Vector2};

/// A position in metres.
pub type Point = Point2<f64>;

/// An axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
}

impl Rect {
    /// Width (x extent) in metres.
    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }

    /// Height (y extent) in metres.
    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }

    /// Area in m².
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }

    /// Whether `p` lies in the closed rectangle.
    pub fn contains(&self, p: &Point) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// The bounding box of a non-empty point set.
    pub fn around(points: &[Point]) -> Option<Rect> {
        let first = points.first()?;
        let mut rect = Rect {
            min: *first,
            max: *first,
        };
        for p in &points[1..] {
            rect.min.x = rect.min.x.min(p.x);
            rect.min.y = rect.min.y.min(p.y);
            rect.max.x = rect.max.x.max(p.x);
            rect.max.y = rect.max.y.max(p.y);
        }
        Some(rect)
    }
}

fn cross(o: &Point, a: &Point, b: &Point) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Signed area of a polygon (shoelace formula), positive when counter-clockwise.
pub fn signed_area(polygon: &[Point]) -> f64 {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        / 2.0
}

/// Whether `p` is inside the polygon or on its boundary (even-odd rule; boundary points count
/// as inside so that a region's corner is part of the region).
pub fn polygon_contains(polygon: &[Point], p: &Point) -> bool {
    let n = polygon.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        if point_segment_distance(p, &a, &b) == 0.0 {
            return true;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x_cross = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x_cross {
                inside = !inside;
            }
        }
    }
    inside
}

/// Euclidean distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: &Point, a: &Point, b: &Point) -> f64 {
    let ab: Vector2<f64> = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// Euclidean distance between the closed segments `a`–`b` and `c`–`d` (0 when they touch).
pub fn segment_segment_distance(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

fn on_segment(a: &Point, b: &Point, p: &Point) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments `a`–`b` and `c`–`d` share at least one point.
pub fn segments_intersect(a: &Point, b: &Point, c: &Point, d: &Point) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The first pair of non-adjacent edges `(i, j)` of the polygon that touch or cross, if any.
/// Edge `i` runs from vertex `i` to vertex `i + 1` (cyclically).
pub fn self_intersection(polygon: &[Point]) -> Option<(usize, usize)> {
    let n = polygon.len();
    for i in 0..n {
        for j in (i + 1)..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let (c, d) = (polygon[j], polygon[(j + 1) % n]);
            if adjacent {
                // Adjacent edges share a vertex; they are bad only if they fold back onto
                // each other (collinear and overlapping beyond the shared vertex).
                let (shared, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                if cross(&shared, &p, &q) == 0.0 && (p - shared).dot(&(q - shared)) > 0.0 {
                    return Some((i, j));
                }
                continue;
            }
            if segments_intersect(&a, &b, &c, &d) {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn square_area_and_containment() {
        let sq = [p(0.0, 0.0), p(2.0, 0.0), p(2.0, 2.0), p(0.0, 2.0)];
        assert_eq!(signed_area(&sq), 4.0);
        assert!(polygon_contains(&sq, &p(1.0, 1.0)));
        assert!(
            polygon_contains(&sq, &p(2.0, 1.0)),
            "boundary counts as inside"
        );
        assert!(!polygon_contains(&sq, &p(2.5, 1.0)));
        assert!(self_intersection(&sq).is_none());
    }

    #[test]
    fn bow_tie_is_self_intersecting() {
        let bow = [p(0.0, 0.0), p(2.0, 2.0), p(2.0, 0.0), p(0.0, 2.0)];
        assert_eq!(self_intersection(&bow), Some((0, 2)));
    }

    #[test]
    fn folded_back_edge_is_self_intersecting() {
        let fold = [p(0.0, 0.0), p(2.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)];
        assert!(self_intersection(&fold).is_some());
    }

    #[test]
    fn concave_polygon_containment() {
        // An L shape: the notch (1.5, 1.5) is outside.
        let l = [
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ];
        assert_eq!(signed_area(&l), 3.0);
        assert!(!polygon_contains(&l, &p(1.5, 1.5)));
        assert!(polygon_contains(&l, &p(0.5, 1.5)));
    }

    #[test]
    fn point_segment_distance_at_ends_and_middle() {
        let (a, b) = (p(0.0, 0.0), p(4.0, 0.0));
        assert_eq!(point_segment_distance(&p(2.0, 3.0), &a, &b), 3.0);
        assert_eq!(point_segment_distance(&p(7.0, 4.0), &a, &b), 5.0);
    }
}
