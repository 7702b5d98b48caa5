//! Where roadmap nodes go: uniform samples at a density per m² of free space, pose
//! instantiations inside regions, and passage nodes where the free space is narrow.
//!
//! Passage nodes follow the bridge test of Hsu et al. (2003), OMPL's
//! `BridgeTestValidStateSampler`: a configuration in collision, a second one a Gaussian
//! step away (σ = `passage_width` / 2), and the midpoint kept when both ends collide and
//! the midpoint is free. Here the first end is drawn uniformly along the walls (a point on
//! a wall collides for any disc), which spends no draws on free space or solid interiors:
//! [`BRIDGE_TESTS_PER_M`] tests per metre of wall find every office door dozens of times.
//! A midpoint is then *centred* in its gap: it moves to the midpoint of its nearest
//! wall point and the nearest wall point on the opposite side, until it stays put, which
//! puts it on the medial axis between the two walls, with the largest clearance across the
//! gap. A centred point whose gap (wall to wall) is at most `passage_width` and whose
//! nearest walls are the gap's two ends is a [`Passage`]: a *door* when the clearance grows
//! on both sides of it along the passage (a bottleneck, e.g. a door in a wall), otherwise a
//! point of a *corridor* axis. Centres closer than half their gap to an earlier one are
//! merged, so a door gets one node at its centre and a corridor nodes along its axis; each
//! door also gets a node on its axis on each side, half a gap width out, where free. The
//! roadmap's connection then drops every edge that crosses a door's gap away from its
//! centre or at a slant ([`Passage::bars`]), so walks pass doors through their centres.
//!
//! Everything is seeded and sequential except the centring, which is a pure function of
//! each midpoint computed over threads and joined in draw order, so the nodes are the same
//! for every thread count.

use nalgebra::{Point2, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rstar::{RTree, primitives::Line};

use crate::{PrmError, parallel::parallel_map, space::Space};

/// Rejection-sampling draws allowed per requested sample before giving up.
const DRAWS_PER_SAMPLE: usize = 200;
/// Draws allowed per region instantiation (regions are small; a region the disc cannot
/// fit in should fail fast with a clear message, not loop).
const DRAWS_PER_INSTANTIATION: usize = 20_000;
/// Bridge tests per metre of wall (office: 408 000 tests, 0.2 s; each door is found by
/// about 17 of them at 2.5 m, so missing one is very unlikely for any seed).
pub const BRIDGE_TESTS_PER_M: f64 = 1000.0;
/// Side (m) of the cells in which bridge midpoints count as repeats (only the first of a
/// cell is centred: the others would settle on (nearly) the same point).
const MIDPOINT_CELL: f64 = 0.1;
/// Most centring moves before a midpoint is given up as not settling.
const CENTRING_ROUNDS: usize = 3;
/// A centring move shorter than this (m) has settled.
const SETTLED: f64 = 1e-9;
/// How much nearer than half the gap another wall may be before the centre is refused
/// (relative): the centre must be the gap's midpoint with nothing nearer.
const CLEARANCE_SLACK: f64 = 1e-6;
/// A centre is a door when the clearance half a gap out along the passage, on both sides,
/// exceeds its own by this factor (a bottleneck); otherwise it is on a corridor axis.
const DOOR_WIDENING: f64 = 1.05;
/// An edge may cross a door's gap at most this share of the gap's width from its centre.
pub const DOOR_TOLERANCE: f64 = 0.05;
/// An edge that crosses (or ends on) a door's gap must run within this angle (rad, 30°)
/// of the door's axis, so that the robot passes a door straight rather than at a slant
/// that brings a jamb within its position error.
pub const DOOR_ANGLE: f64 = std::f64::consts::FRAC_PI_6;

/// Draws a point uniformly in the rectangle `lo`–`hi`.
pub(crate) fn draw(rng: &mut ChaCha8Rng, lo: &Point2<f64>, hi: &Point2<f64>) -> Point2<f64> {
    Point2::new(
        lo.x + rng.random::<f64>() * (hi.x - lo.x),
        lo.y + rng.random::<f64>() * (hi.y - lo.y),
    )
}

/// `wanted` collision-free positions drawn uniformly from the space's sample bounds by
/// rejection; an error when the free area seems inconsistent with the collision test.
pub(crate) fn uniform<S: Space + ?Sized>(
    space: &S,
    rng: &mut ChaCha8Rng,
    wanted: usize,
    free_area: f64,
) -> Result<Vec<Point2<f64>>, PrmError> {
    let (lo, hi) = space.sample_bounds();
    let mut out = Vec::with_capacity(wanted);
    let mut draws = 0usize;
    while out.len() < wanted {
        if draws >= DRAWS_PER_SAMPLE * wanted {
            return Err(PrmError::Sampling(format!(
                "placed only {} of {wanted} samples in {draws} draws: the free area \
                 ({free_area:.2} m²) seems inconsistent with the collision test",
                out.len()
            )));
        }
        draws += 1;
        let p = draw(rng, &lo, &hi);
        if space.disc_free(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

/// `count` pose instantiations of every region, in region order: collision-free positions
/// the space calls instantiable (far enough inside the region).
pub(crate) fn instantiations<S: Space + ?Sized>(
    space: &S,
    rng: &mut ChaCha8Rng,
    count: usize,
) -> Result<Vec<(usize, Point2<f64>)>, PrmError> {
    let mut out = Vec::with_capacity(count * space.region_count());
    for region in 0..space.region_count() {
        let (rlo, rhi) = space.region_bounds(region);
        for i in 0..count {
            let found = (0..DRAWS_PER_INSTANTIATION).find_map(|_| {
                let p = draw(rng, &rlo, &rhi);
                (space.instantiable(region, &p) && space.disc_free(&p)).then_some(p)
            });
            let Some(p) = found else {
                return Err(PrmError::Sampling(format!(
                    "region `{}`: no collision-free position at least {} m inside it for \
                     instantiation {} in {} draws (is the region smaller than the robot \
                     disc and twice planner.goal_margin, or inside a wall?)",
                    space.region_name(region),
                    space.instantiation_margin(),
                    i + 1,
                    DRAWS_PER_INSTANTIATION
                )));
            };
            out.push((region, p));
        }
    }
    Ok(out)
}

/// What a passage node stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassageKind {
    /// A bottleneck: the clearance grows on both sides along the passage (a door).
    Door,
    /// A point of a narrow corridor's axis.
    Corridor,
}

/// A narrow place of the free space found by the bridge test and centred in its gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passage {
    /// The gap's midpoint, where the passage node is.
    pub centre: Point2<f64>,
    /// The two wall points the gap spans (the nearest walls on either side of the centre).
    pub ends: [Point2<f64>; 2],
    /// Door or corridor.
    pub kind: PassageKind,
}

impl Passage {
    /// Wall-to-wall width of the gap (m).
    pub fn width(&self) -> f64 {
        (self.ends[1] - self.ends[0]).norm()
    }

    /// The unit direction along the passage (across the gap's line).
    pub fn axis(&self) -> Vector2<f64> {
        let d = (self.ends[1] - self.ends[0]) / self.width();
        Vector2::new(-d.y, d.x)
    }

    /// Whether the straight edge `a`–`b` crosses (or touches) this passage's gap farther
    /// than [`DOOR_TOLERANCE`] × width from its centre, or more than [`DOOR_ANGLE`] off
    /// its axis (only doors constrain edges).
    pub fn bars(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        if self.kind != PassageKind::Door {
            return false;
        }
        let [p, q] = self.ends;
        let Some(t) = crossing(a, b, &p, &q) else {
            return false;
        };
        let x = p + (q - p) * t;
        let along = (b - a).normalize().dot(&self.axis()).abs();
        (x - self.centre).norm() > DOOR_TOLERANCE * self.width() || along < DOOR_ANGLE.cos()
    }
}

/// Where segment `a`–`b` crosses segment `p`–`q`, as the parameter along `p`–`q`, when
/// they cross (touching counts; parallel segments never do).
fn crossing(a: &Point2<f64>, b: &Point2<f64>, p: &Point2<f64>, q: &Point2<f64>) -> Option<f64> {
    let (r, s) = (b - a, q - p);
    let denom = r.x * s.y - r.y * s.x;
    if denom == 0.0 {
        return None;
    }
    let w = p - a;
    let t_ab = (w.x * s.y - w.y * s.x) / denom;
    let t_pq = (w.x * r.y - w.y * r.x) / denom;
    ((0.0..=1.0).contains(&t_ab) && (0.0..=1.0).contains(&t_pq)).then_some(t_pq)
}

/// The walls as an R-tree of segments, for nearest-wall-point queries.
struct Walls {
    tree: RTree<Line<[f64; 2]>>,
}

fn nearest_on(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> Point2<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return *a;
    }
    a + ab * ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

impl Walls {
    fn new<S: Space + ?Sized>(space: &S) -> Self {
        let lines = space
            .wall_segments()
            .into_iter()
            .filter(|[a, b]| a != b)
            .map(|[a, b]| Line::new([a.x, a.y], [b.x, b.y]))
            .collect();
        Walls {
            tree: RTree::bulk_load(lines),
        }
    }

    /// The nearest wall point to `p` on the side of the line through `p` opposite to
    /// `away` (points q with (q − p)·away < 0, strictly), or any side without `away`.
    fn nearest(&self, p: &Point2<f64>, away: Option<Vector2<f64>>) -> Option<Point2<f64>> {
        let mut best: Option<(f64, Point2<f64>)> = None;
        for (line, d2) in self.tree.nearest_neighbor_iter_with_distance_2([p.x, p.y]) {
            if best.is_some_and(|(b, _)| d2 > b) {
                break;
            }
            let (mut a, mut b) = (
                Point2::new(line.from[0], line.from[1]),
                Point2::new(line.to[0], line.to[1]),
            );
            if let Some(n) = away {
                // Clip the segment to the open half-plane (q − p)·n < 0.
                let (sa, sb) = ((a - p).dot(&n), (b - p).dot(&n));
                if sa >= 0.0 && sb >= 0.0 {
                    continue;
                }
                if sa >= 0.0 || sb >= 0.0 {
                    // Move the end on the wrong side just inside the half-plane.
                    let t = sa / (sa - sb);
                    let cut = a + (b - a) * t;
                    let inward = if sa >= 0.0 { b - cut } else { a - cut };
                    let cut = cut + inward * 1e-12;
                    if sa >= 0.0 {
                        a = cut;
                    } else {
                        b = cut;
                    }
                }
            }
            let q = nearest_on(p, &a, &b);
            let dq = (q - p).norm_squared();
            if best.is_none_or(|(b, _)| dq < b) {
                best = Some((dq, q));
            }
        }
        best.map(|(_, q)| q)
    }

    /// Distance from `p` to the nearest wall (infinite without walls).
    fn clearance(&self, p: &Point2<f64>) -> f64 {
        self.nearest(p, None)
            .map_or(f64::INFINITY, |q| (q - p).norm())
    }

    /// The gap through `start`: moves to the midpoint of the nearest wall point and the
    /// nearest one on the opposite side until it settles; `None` when it does not, or when
    /// there is no wall on one side.
    fn centre(&self, start: Point2<f64>) -> Option<(Point2<f64>, [Point2<f64>; 2])> {
        let mut p = start;
        for _ in 0..CENTRING_ROUNDS {
            let n1 = self.nearest(&p, None)?;
            let towards = n1 - p;
            if towards.norm() == 0.0 {
                return None;
            }
            let n2 = self.nearest(&p, Some(towards))?;
            let c = Point2::from((n1.coords + n2.coords) / 2.0);
            let moved = (c - p).norm();
            p = c;
            if moved < SETTLED {
                return Some((c, [n1, n2]));
            }
        }
        None
    }
}

/// The passages of `space` no wider (wall to wall) than `width`, from bridge tests with
/// Gaussian steps of σ = `width` / 2 seeded by `seed`; centring runs on `threads` threads
/// (the answer does not depend on it). Empty when `width` is 0.
pub fn passages<S: Space + ?Sized>(
    space: &S,
    width: f64,
    seed: u64,
    threads: usize,
) -> Vec<Passage> {
    if !(width.is_finite() && width > 0.0) {
        return Vec::new();
    }
    let segments: Vec<_> = space
        .wall_segments()
        .into_iter()
        .filter(|[a, b]| a != b)
        .collect();
    // Cumulative lengths, to draw a wall point uniformly along all walls.
    let mut cumulative = Vec::with_capacity(segments.len());
    let mut total = 0.0;
    for [a, b] in &segments {
        total += (b - a).norm();
        cumulative.push(total);
    }
    if !(total.is_finite() && total > 0.0) {
        return Vec::new();
    }
    let tests = (BRIDGE_TESTS_PER_M * total).ceil() as usize;
    // A stream of its own, so the uniform samples and instantiations (stream 0) are the
    // same with and without passages.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    let sigma = width / 2.0;
    let mut midpoints = Vec::new();
    // Midpoints in one cell of this side (m) centre alike: keep the first.
    let mut cells = std::collections::HashSet::new();
    for _ in 0..tests {
        // The first end on a wall: in collision for any disc.
        let at = rng.random::<f64>() * total;
        let i = cumulative
            .partition_point(|&c| c < at)
            .min(segments.len() - 1);
        let [p, q] = segments[i];
        let a = p + (q - p) * rng.random::<f64>();
        // Box–Muller: a Gaussian step of σ per axis from two uniforms.
        let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
        let r = sigma * (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        let b = a + Vector2::new(r * angle.cos(), r * angle.sin());
        if space.disc_free(&b) {
            continue;
        }
        let m = Point2::from((a.coords + b.coords) / 2.0);
        let cell = (
            (m.x / MIDPOINT_CELL).floor() as i64,
            (m.y / MIDPOINT_CELL).floor() as i64,
        );
        if !cells.contains(&cell) && space.disc_free(&m) {
            cells.insert(cell);
            midpoints.push(m);
        }
    }
    let walls = Walls::new(space);
    let centred = parallel_map(&midpoints, threads, |&m| {
        let (c, ends) = walls.centre(m)?;
        let gap = (ends[1] - ends[0]).norm();
        if gap > width || walls.clearance(&c) < gap / 2.0 * (1.0 - CLEARANCE_SLACK) {
            return None;
        }
        if !space.disc_free(&c) {
            return None;
        }
        let passage = Passage {
            centre: c,
            ends,
            kind: PassageKind::Corridor,
        };
        let axis = passage.axis() * (gap / 2.0);
        let widening = DOOR_WIDENING * gap / 2.0;
        let door =
            walls.clearance(&(c + axis)) > widening && walls.clearance(&(c - axis)) > widening;
        Some(Passage {
            kind: if door {
                PassageKind::Door
            } else {
                PassageKind::Corridor
            },
            ..passage
        })
    });
    let mut out: Vec<Passage> = Vec::new();
    for p in centred.into_iter().flatten() {
        let merge = p.width() / 2.0;
        if out.iter().all(|q| (q.centre - p.centre).norm() >= merge) {
            out.push(p);
        }
    }
    out
}

/// The nodes of `passages`: each centre, and for each door the points half a gap width
/// out along its axis on both sides where the disc is free and reachable straight from
/// the centre.
pub(crate) fn passage_nodes<S: Space + ?Sized>(
    space: &S,
    passages: &[Passage],
) -> Vec<Point2<f64>> {
    let mut out = Vec::new();
    for p in passages {
        out.push(p.centre);
        if p.kind == PassageKind::Door {
            let axis = p.axis() * (p.width() / 2.0);
            for side in [p.centre + axis, p.centre - axis] {
                if space.disc_free(&side) && space.path_free(&p.centre, &side) {
                    out.push(side);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_finds_the_parameter_and_ignores_misses() {
        let (p, q) = (Point2::new(0.0, 0.0), Point2::new(2.0, 0.0));
        let t = crossing(&Point2::new(0.5, -1.0), &Point2::new(0.5, 1.0), &p, &q);
        assert_eq!(t, Some(0.25));
        assert_eq!(
            crossing(&Point2::new(0.5, 0.1), &Point2::new(0.5, 1.0), &p, &q),
            None
        );
        assert_eq!(
            crossing(&Point2::new(3.0, -1.0), &Point2::new(3.0, 1.0), &p, &q),
            None
        );
        assert_eq!(
            crossing(&Point2::new(0.0, 1.0), &Point2::new(2.0, 1.0), &p, &q),
            None
        );
    }
}
