//! Collision risk of driving roadmap edges with an uncertain position: a per-step bound,
//! summed over steps and edges (Boole's inequality), that the searches can constrain.
//!
//! **The model.** Along an edge the filter's covariance after each straight step (the
//! *prior* of that step, before its readings: the robot drives with it) describes where
//! the robot may be around the nominal step position `p`. For every wall segment `s` let
//! `q` be its point nearest to `p`, `d = ‖q − p‖` and `n = (q − p)/d`. The segment lies in
//! the half-plane `{x : nᵀ(x − p) ≥ d}` (the nearest point of a convex set defines a
//! supporting line), so a disc of radius `r` centred at `p + e` can touch `s` only if
//! `nᵀe > d − r`. With `e ~ N(0, Σ_xy)`, `nᵀe ~ N(0, nᵀ Σ_xy n)` and
//!
//! `P(disc touches s) ≤ Q((d − r) / σ_n)`, `σ_n² = nᵀ Σ_xy n`,
//!
//! Q the standard normal upper tail. Walls whose margin `d − r` exceeds [`NEAR`] are not
//! listed per step: with `c` the least such margin, touching any of them needs `‖e‖ > c`,
//! and for a 2-D Gaussian `P(‖e‖ > c) ≤ P(eᵀΣ⁻¹e > c²/λ_max) = exp(−c² / (2 λ_max))`, one
//! term per step for all of them. The step's bound is the sum over the listed walls plus that term; an edge's
//! is the sum over its steps; a walk's the sum over its edges. Each sum is an upper bound
//! of the probability that the disc touches a wall at one of the step positions (Boole).
//!
//! **Monotone in Σ.** The EKF prediction `Σ ↦ FΣFᵀ + R` and update `Σ ↦ (Σ⁻¹ + M)⁻¹` are
//! monotone in the Loewner order for fixed Jacobians (maximum-likelihood readings), and
//! `σ_n` and `λ_max` grow with Σ; so a label with a smaller covariance has a smaller risk
//! on every continuation, and the exact search's dominance (which also compares the risk
//! so far) stays sound.
//!
//! **What it does not cover.** Only the step positions are checked, not the motion
//! between them (steps are `planner.step_length` apart, 0.5 m by default, against walls
//! the disc is tested at every step); the turn in place at a node is not priced (the
//! position barely moves; its heading noise shows in the next steps' covariances); the
//! covariance is the filter's, i.e. the distribution of the true pose around the
//! *estimate*, which equals the distribution around the nominal path only for a
//! controller that keeps the estimate on the path (see `crates/sim`). The sum over steps
//! counts one wall grazed at several consecutive steps several times, so the bound is
//! loose by about the number of steps a wall stays close.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::{Matrix2, Matrix3, Point2, Vector2};
use tmpnav_ekf::{Belief, EdgeDrive, Models, TransferEstimator, filter::symmetrise};

use crate::{EdgeId, roadmap::Roadmap};

/// A wall segment (its two ends).
pub type Segment = [Point2<f64>; 2];

/// Walls whose margin (distance minus radius) at a step exceeds this (m) are covered by
/// one term per step instead of one each (see the module docs).
pub const NEAR: f64 = 1.5;

/// A wall seen from one step position: the unit direction to its nearest point and the
/// margin `d − r` (negative when the nominal disc already overlaps it).
#[derive(Debug, Clone, Copy, PartialEq)]
struct WallSide {
    normal: Vector2<f64>,
    margin: f64,
}

/// What the risk of one edge needs besides the start covariance.
#[derive(Debug)]
struct EdgeData {
    f: Matrix3<f64>,
    r: Matrix3<f64>,
    information: Vec<Matrix3<f64>>,
    walls: Vec<Vec<WallSide>>,
    /// Per step, the least margin of the walls not listed (∞ when every wall is listed).
    far: Vec<f64>,
}

/// The least level of the bound table ([`RiskModel::edge_risk_bound`]), m².
const BOUND_BASE: f64 = 1e-6;
/// Levels of the bound table, `2^(1/4)` apart: `BOUND_BASE` to `BOUND_BASE·2^(LEVELS/4)`
/// (1e-6 to about 17 m²; a finer table settles more budgets without the risk itself).
const BOUND_LEVELS: usize = 96;
/// The heading variance of the table's covariances per unit of position variance (rad²
/// per m²; the default start belief's ratio is 0.25).
const BOUND_HEADING: f64 = 0.25;
/// The relative slack of the bound for rounding and the tail's approximation error.
const BOUND_SLACK: f64 = 1e-6;

/// The walls, the robot radius and the filter models the risk of an edge is computed from,
/// with each edge's belief-independent part (step factors, nearby walls per step) prepared
/// on first use.
#[derive(Debug)]
pub struct RiskModel {
    radius: f64,
    segments: Vec<Segment>,
    estimator: TransferEstimator,
    edges: Vec<OnceLock<EdgeData>>,
    /// Per edge and level `j` (`BOUND_LEVELS` a row), [`bound_at`]'s bound from
    /// `BOUND_BASE·2^(j/4)·diag(1, 1, BOUND_HEADING)`: the bits of an `f64`, NaN until
    /// computed. One flat table, so that a lookup that finds its entry reads one cache
    /// line and not the edge's data; allocated at the first lookup (768 bytes an edge),
    /// so that only the exact search pays for it.
    bounds: OnceLock<Vec<AtomicU64>>,
    /// The factor on every position covariance the bounds read (`planner.risk_inflation`,
    /// at least 1; [`RiskModel::with_inflation`]).
    inflation: f64,
}

/// The standard normal upper tail `Q(z) = P(N(0, 1) > z)`, from the complementary error
/// function of Numerical Recipes (`erfcc`, fractional error below 1.2e-7), raised by that
/// error so that it never falls below the true value.
pub fn normal_tail(z: f64) -> f64 {
    if z.is_nan() {
        return 1.0;
    }
    let x = z / std::f64::consts::SQRT_2;
    let a = x.abs();
    let t = 1.0 / (1.0 + 0.5 * a);
    let poly = -a * a - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc_abs = t * poly.exp();
    let erfc = if x >= 0.0 { erfc_abs } else { 2.0 - erfc_abs };
    (0.5 * erfc * (1.0 + 2e-7)).min(1.0)
}

/// The point of segment `s` nearest to `p`.
fn nearest_on(s: &Segment, p: &Point2<f64>) -> Point2<f64> {
    let ab = s[1] - s[0];
    let len2 = ab.norm_squared();
    if len2 <= 0.0 {
        return s[0];
    }
    let t = ((p - s[0]).dot(&ab) / len2).clamp(0.0, 1.0);
    s[0] + ab * t
}

/// The update `Σ ↦ (Σ⁻¹ + M)⁻¹ = (I + Σ M)⁻¹ Σ` (defined for a singular Σ too); `Σ`
/// unchanged when `M` is zero or the inverse does not exist.
fn information_update(cov: &Matrix3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    if m.iter().all(|v| *v == 0.0) {
        return *cov;
    }
    (Matrix3::identity() + cov * m)
        .try_inverse()
        .map_or(*cov, |inv| symmetrise(&(inv * cov)))
}

/// The bound of one step: listed walls plus the far term for the others, the nearest of
/// which has margin `far` (see the module docs).
fn step_bound(walls: &[WallSide], far: f64, cov_xy: &Matrix2<f64>) -> f64 {
    let mut sum = 0.0;
    for w in walls {
        let var = (w.normal.transpose() * cov_xy * w.normal)[(0, 0)].max(0.0);
        sum += if var > 0.0 {
            // Q(z) < 1e-15 beyond z = 8: not worth the exponential. The floor applies on
            // both sides of the cut, so that the bound stays monotone in Σ (Q(8) ≈ 6e-16).
            if w.margin * w.margin > 64.0 * var {
                1e-15
            } else {
                normal_tail(w.margin / var.sqrt()).max(1e-15)
            }
        } else if w.margin <= 0.0 {
            1.0
        } else {
            0.0
        };
    }
    if far.is_finite() {
        // λ_max of a symmetric 2×2 matrix in closed form.
        let (a, b, c) = (cov_xy[(0, 0)], cov_xy[(0, 1)], cov_xy[(1, 1)]);
        let largest = (0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt()).max(0.0);
        if largest > 0.0 {
            // Below e^-36 ≈ 2.3e-16 the term is counted as 2.4e-16, and never less on
            // this side of the cut either (monotone in Σ).
            let exponent = (far * far) / (2.0 * largest);
            sum += if exponent > 36.0 {
                2.4e-16
            } else {
                (-exponent).exp().max(2.4e-16)
            };
        }
    }
    sum
}

/// At least the largest eigenvalue of the symmetric matrix `[a, b, c; b, d, e; c, e, f]`
/// (its upper triangle `[a, b, c, d, e, f]`): the closed form (the trigonometric solution
/// of the characteristic cubic) raised by 1e-9 of the matrix's scale, which is far above
/// its rounding error; NaN or ∞ when an entry is not finite.
fn largest_eigenvalue([a, b, c, d, e, f]: [f64; 6]) -> f64 {
    let q = (a + d + f) / 3.0;
    let off = b * b + c * c + e * e;
    let spread = (a - q) * (a - q) + (d - q) * (d - q) + (f - q) * (f - q) + 2.0 * off;
    let p = (spread / 6.0).sqrt();
    let scale = a.abs().max(d.abs()).max(f.abs()) + b.abs().max(c.abs()).max(e.abs());
    let largest = if p <= 0.0 {
        a.max(d).max(f)
    } else {
        // det((A − qI)/p) / 2, in [−1, 1] up to rounding.
        let (a1, d1, f1) = ((a - q) / p, (d - q) / p, (f - q) / p);
        let (b1, c1, e1) = (b / p, c / p, e / p);
        let det = a1 * (d1 * f1 - e1 * e1) - b1 * (b1 * f1 - e1 * c1) + c1 * (b1 * e1 - d1 * c1);
        let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
        q + 2.0 * p * phi.cos()
    };
    largest + 1e-9 * scale
}

/// The upper bound of the risk of `data`'s edge from any start covariance below `start`
/// (see [`RiskModel::edge_risk_bound`]).
fn bound_at(data: &EdgeData, start: &Matrix3<f64>, inflation: f64) -> f64 {
    let raise = 1.0 + 1e-9;
    let mut cov = *start;
    let mut total = 0.0;
    for ((walls, far), m) in data.walls.iter().zip(&data.far).zip(&data.information) {
        cov = symmetrise(&(data.f * cov * data.f.transpose() + data.r));
        let cov_xy = cov.fixed_view::<2, 2>(0, 0).into_owned() * inflation;
        for w in walls {
            let var = (w.normal.transpose() * cov_xy * w.normal)[(0, 0)].max(0.0) * raise;
            total += if w.margin <= 0.0 {
                1.0
            } else if var > 0.0 {
                (normal_tail(w.margin / var.sqrt()) * (1.0 + BOUND_SLACK)).max(1e-15)
            } else {
                1e-15
            };
        }
        if far.is_finite() {
            let (a, b, c) = (cov_xy[(0, 0)], cov_xy[(0, 1)], cov_xy[(1, 1)]);
            let largest =
                (0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt()).max(0.0) * raise;
            total += if largest > 0.0 {
                ((-(far * far) / (2.0 * largest)).exp() * raise).max(2.4e-16)
            } else {
                2.4e-16
            };
        }
        cov = information_update(&cov, m);
    }
    total * (1.0 + BOUND_SLACK)
}

impl RiskModel {
    /// The risk model of `roadmap`'s edges among `segments` for a disc of `radius` (the
    /// bare robot radius: what the simulator counts as a collision), with the filter's
    /// `models`.
    pub fn new(roadmap: &Roadmap, segments: Vec<Segment>, radius: f64, models: Models) -> Self {
        Self {
            radius,
            segments,
            estimator: TransferEstimator { models },
            edges: (0..roadmap.edges.len()).map(|_| OnceLock::new()).collect(),
            bounds: OnceLock::new(),
            inflation: 1.0,
        }
    }

    /// This model with every position covariance it reads scaled by `inflation`
    /// (`planner.risk_inflation`, checked to be in [1, 1000] by the world): each step's
    /// bound is then the one for the covariance `inflation · Σ_xy` at that step, monotone
    /// in Σ as before, and at least the bound at `Σ_xy`. A factor that is not finite or is
    /// below 1 leaves the model unchanged (the world refuses such values before).
    #[must_use]
    pub fn with_inflation(mut self, inflation: f64) -> Self {
        if inflation.is_finite() && inflation >= 1.0 {
            self.inflation = inflation;
            self.bounds = OnceLock::new();
        }
        self
    }

    /// The walls within `NEAR` of the disc at `p`, as seen from `p`, and the least margin
    /// of the others.
    fn walls_near(&self, p: &Point2<f64>) -> (Vec<WallSide>, f64) {
        let mut far = f64::INFINITY;
        let near = self
            .segments
            .iter()
            .filter_map(|s| {
                let q = nearest_on(s, p);
                let delta = q - p;
                let d = delta.norm();
                let margin = d - self.radius;
                if margin > NEAR {
                    far = far.min(margin);
                    return None;
                }
                // A wall through the nominal position has no direction; any unit normal
                // gives a tail of at least one half, which is all a bound can say.
                let normal = if d > 0.0 {
                    delta / d
                } else {
                    Vector2::new(1.0, 0.0)
                };
                Some(WallSide { normal, margin })
            })
            .collect();
        (near, far)
    }

    fn data(&self, drive: &EdgeDrive, id: EdgeId) -> Option<&EdgeData> {
        let slot = self.edges.get(id)?;
        Some(slot.get_or_init(|| {
            let (f, r, information) = self.estimator.step_factors(drive);
            let (walls, far) = (0..drive.steps())
                .map(|i| self.walls_near(&drive.step_position(i)))
                .unzip();
            EdgeData {
                f,
                r,
                information,
                walls,
                far,
            }
        }))
    }

    /// The bound of the probability that the disc touches a wall at one of the step
    /// positions of edge `id`, leaving its start with `belief` (before the turn onto the
    /// edge, which is applied here as the estimators apply it). An edge id out of range
    /// is certain collision (1): the caller passed another roadmap's edge.
    pub fn edge_risk(&self, roadmap: &Roadmap, belief: &Belief, id: EdgeId) -> f64 {
        match self.turned(roadmap, belief, id) {
            Some(cov) => self.edge_risk_turned(roadmap, &cov, id),
            None => 1.0,
        }
    }

    /// The covariance [`Self::edge_risk`] starts edge `id`'s steps from: `belief`'s after
    /// the turn onto the edge (`None` for an edge id out of range).
    pub fn turned(&self, roadmap: &Roadmap, belief: &Belief, id: EdgeId) -> Option<Matrix3<f64>> {
        let drive = &roadmap.edges.get(id)?.drive;
        let mut cov = belief.cov;
        if let Some(turn) = drive.turn_from(belief.mean.z) {
            cov += tmpnav_ekf::models::process_noise(
                &belief.mean,
                &turn,
                &self.estimator.models.motion,
            );
        }
        Some(cov)
    }

    /// [`Self::edge_risk`] from the covariance after the turn ([`Self::turned`]): the same
    /// value, bit for bit.
    pub fn edge_risk_turned(&self, roadmap: &Roadmap, turned: &Matrix3<f64>, id: EdgeId) -> f64 {
        self.risk_at(roadmap, turned, id, self.inflation)
    }

    /// [`Self::edge_risk`] with every position covariance it reads scaled by `factor`
    /// beyond the model's own inflation (`factor · inflation · Σ_xy` at each step): the
    /// risk "with covariances inflated by `factor`", which the mission search's apexes
    /// carry (`search/mission/`). Monotone in Σ as the risk is, at least it for
    /// `factor ≥ 1`, and the same bits as [`Self::edge_risk`] for `factor = 1`.
    pub fn edge_risk_scaled(
        &self,
        roadmap: &Roadmap,
        belief: &Belief,
        id: EdgeId,
        factor: f64,
    ) -> f64 {
        match self.turned(roadmap, belief, id) {
            Some(cov) => self.risk_at(roadmap, &cov, id, self.inflation * factor),
            None => 1.0,
        }
    }

    /// The risk of edge `id` from the turned covariance `turned`, every step's position
    /// covariance read scaled by `inflation`.
    fn risk_at(&self, roadmap: &Roadmap, turned: &Matrix3<f64>, id: EdgeId, inflation: f64) -> f64 {
        let Some(edge) = roadmap.edges.get(id) else {
            return 1.0;
        };
        let Some(data) = self.data(&edge.drive, id) else {
            return 1.0;
        };
        let mut cov = *turned;
        let mut total = 0.0;
        for ((walls, far), m) in data.walls.iter().zip(&data.far).zip(&data.information) {
            cov = symmetrise(&(data.f * cov * data.f.transpose() + data.r));
            let cov_xy = cov.fixed_view::<2, 2>(0, 0).into_owned() * inflation;
            total += step_bound(walls, *far, &cov_xy);
            cov = information_update(&cov, m);
        }
        total
    }

    /// An upper bound of [`Self::edge_risk_turned`] from `turned`, from a table per edge:
    /// the cheaper of two when `fits` accepts it, else the lesser of both; `None` when
    /// `turned` is beyond the table (or not finite) or the edge id out of range.
    ///
    /// *Why it bounds.* Let `D = diag(1, 1, BOUND_HEADING)`, `C` the symmetric part of
    /// `turned` and `c` the least level `BOUND_BASE·2^(j/4)` at or above either of two
    /// bounds of the least `γ` with `C ⪯ γD`: `max(r_x, r_y, r_θ / BOUND_HEADING)` with
    /// `r_i = Σ_j |C_ij|` (`diag(r) − C` is diagonally dominant with a non-negative
    /// diagonal, so positive semidefinite), and the largest eigenvalue of `D^(-1/2) C
    /// D^(-1/2)` in closed form, raised by 1e-9 of the matrix's scale for rounding. Then
    /// `B = cD ⪰ C`. The steps' prior covariances are monotone in the start covariance
    /// (module docs), so each step's `σ_n²` and `λ_max` from `C` are at most those from
    /// `B`; the table entry takes them from `B`, raised by a relative 1e-9 for rounding,
    /// and per wall with a positive margin the tail at the smaller `z`, raised by a
    /// relative 1e-6 (the tail is within a relative 4e-7 of the exact `Q`, which
    /// decreases in `z`), and never below the 1e-15 `step_bound` counts for `z > 8`; a
    /// wall the nominal disc overlaps counts 1 (`step_bound`'s at most), the far term
    /// likewise from the larger `λ_max` and never below its 2.4e-16. The sum is raised by
    /// 1e-6 again.
    pub fn edge_risk_bound(
        &self,
        roadmap: &Roadmap,
        turned: &Matrix3<f64>,
        id: EdgeId,
        fits: impl Fn(f64) -> bool,
    ) -> Option<f64> {
        if id >= roadmap.edges.len() {
            return None;
        }
        let sym = |i: usize, j: usize| 0.5 * (turned[(i, j)] + turned[(j, i)]);
        let row = |i: usize| (0..3).map(|j| sym(i, j).abs()).sum::<f64>();
        let dominant = row(0).max(row(1)).max(row(2) / BOUND_HEADING);
        // The cheap bound first; the eigenvalue (an arccosine and a cosine) only when
        // that one's entry does not fit.
        let first = self.bound_for(roadmap, id, dominant);
        if first.is_some_and(&fits) {
            return first;
        }
        let h = BOUND_HEADING.sqrt();
        let eigen = largest_eigenvalue([
            sym(0, 0),
            sym(0, 1),
            sym(0, 2) / h,
            sym(1, 1),
            sym(1, 2) / h,
            sym(2, 2) / BOUND_HEADING,
        ]);
        if eigen.is_finite() && eigen < dominant {
            let second = self.bound_for(roadmap, id, eigen);
            if let (Some(a), Some(b)) = (first, second) {
                return Some(a.min(b));
            }
            return first.or(second);
        }
        first
    }

    /// The table entry of edge `id` at the least level at or above `gamma` (computed on
    /// first use), if `gamma` is finite and within the table.
    fn bound_for(&self, roadmap: &Roadmap, id: EdgeId, gamma: f64) -> Option<f64> {
        let need = gamma * (1.0 + 1e-12);
        if !need.is_finite() {
            return None;
        }
        let level = if need <= BOUND_BASE {
            0
        } else {
            // The least j with BOUND_BASE·2^(j/4) ≥ need; one up for the logarithm's
            // rounding.
            (4.0 * (need / BOUND_BASE).log2()).ceil() as usize + 1
        };
        if level >= BOUND_LEVELS {
            return None;
        }
        let table = self.bounds.get_or_init(|| {
            (0..self.edges.len() * BOUND_LEVELS)
                .map(|_| AtomicU64::new(f64::NAN.to_bits()))
                .collect()
        });
        let slot = table.get(id * BOUND_LEVELS + level)?;
        let cached = f64::from_bits(slot.load(Ordering::Relaxed));
        if !cached.is_nan() {
            return Some(cached);
        }
        let data = self.data(&roadmap.edges.get(id)?.drive, id)?;
        let c = BOUND_BASE * 2f64.powf(level as f64 / 4.0);
        let value = bound_at(
            data,
            &Matrix3::from_diagonal(&nalgebra::Vector3::new(c, c, c * BOUND_HEADING)),
            self.inflation,
        );
        debug_assert!(c >= need);
        slot.store(value.to_bits(), Ordering::Relaxed);
        Some(value)
    }

    /// The per-step bounds and nominal positions of edge `id` from `belief` (for tests and
    /// reports): `(position, prior covariance of x and y, bound)` per straight step.
    pub fn edge_steps(
        &self,
        roadmap: &Roadmap,
        belief: &Belief,
        id: EdgeId,
    ) -> Vec<(Point2<f64>, Matrix2<f64>, f64)> {
        let Some(edge) = roadmap.edges.get(id) else {
            return Vec::new();
        };
        let drive = &edge.drive;
        let Some(data) = self.data(drive, id) else {
            return Vec::new();
        };
        let mut cov = belief.cov;
        if let Some(turn) = drive.turn_from(belief.mean.z) {
            cov += tmpnav_ekf::models::process_noise(
                &belief.mean,
                &turn,
                &self.estimator.models.motion,
            );
        }
        let mut out = Vec::with_capacity(data.walls.len());
        for (i, ((walls, far), m)) in data
            .walls
            .iter()
            .zip(&data.far)
            .zip(&data.information)
            .enumerate()
        {
            cov = symmetrise(&(data.f * cov * data.f.transpose() + data.r));
            let cov_xy = cov.fixed_view::<2, 2>(0, 0).into_owned();
            out.push((
                drive.step_position(i),
                cov_xy,
                step_bound(walls, *far, &(cov_xy * self.inflation)),
            ));
            cov = information_update(&cov, m);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_tail_matches_known_values_and_never_undershoots() {
        // Q(0) = 0.5, Q(1) = 0.158655254, Q(2) = 0.022750132, Q(3) = 0.001349898,
        // Q(-1) = 0.841344746 (tables).
        for (z, q) in [
            (0.0, 0.5),
            (1.0, 0.158_655_254),
            (2.0, 0.022_750_132),
            (3.0, 0.001_349_898),
            (-1.0, 0.841_344_746),
        ] {
            let got = normal_tail(z);
            assert!(got >= q * (1.0 - 1e-9), "Q({z}) = {got} < {q}");
            assert!(
                (got - q).abs() <= 1e-6 * q.max(1e-3),
                "Q({z}) = {got}, expected {q}"
            );
        }
    }

    /// The closed form is never below nalgebra's eigenvalues and close to them, on random
    /// symmetric matrices (definite, indefinite, near-degenerate, diagonal).
    #[test]
    fn largest_eigenvalue_is_at_least_and_near_the_largest() {
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for i in 0..20_000i32 {
            let a = Matrix3::from_fn(|_, _| next());
            let m = match i % 4 {
                0 => a * a.transpose(),
                1 => a + a.transpose(),
                2 => Matrix3::identity() * 0.3 + (a + a.transpose()) * 1e-9,
                _ => Matrix3::from_diagonal(&a.diagonal()),
            } * 10f64.powi(i % 7 - 4);
            let want = m.symmetric_eigenvalues().max();
            let got = largest_eigenvalue([
                m[(0, 0)],
                m[(0, 1)],
                m[(0, 2)],
                m[(1, 1)],
                m[(1, 2)],
                m[(2, 2)],
            ]);
            let scale = m.amax();
            assert!(got >= want, "{m}: {got} < {want}");
            assert!(got - want <= 1e-8 * scale, "{m}: {got} far above {want}");
        }
    }

    #[test]
    fn step_bound_grows_with_the_covariance() {
        let walls = [WallSide {
            normal: Vector2::new(0.0, 1.0),
            margin: 0.3,
        }];
        let small = Matrix2::new(0.01, 0.0, 0.0, 0.01);
        let large = Matrix2::new(0.01, 0.0, 0.0, 0.04);
        assert!(step_bound(&walls, 2.0, &small) < step_bound(&walls, 2.0, &large));
        // σ_n = 0.1 m, margin 0.3 m: Q(3) plus a negligible far term.
        assert!((step_bound(&walls, 2.0, &small) - 0.001_349_898).abs() < 1e-6);
        // The far term: exp(−c²/(2λ)) with λ = 0.04, c = 0.5: exp(−3.125).
        assert!((step_bound(&[], 0.5, &large) - (-3.125f64).exp()).abs() < 1e-12);
    }
}
