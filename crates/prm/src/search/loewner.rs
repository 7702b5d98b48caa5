//! The Loewner-order test every covariance comparison of the searches uses.

use nalgebra::Matrix3;

/// A symmetric 3×3 matrix by its upper triangle `[xx, xy, xθ, yy, yθ, θθ]`: the exact
/// search compares covariances pairwise millions of times per query, and six entries are
/// all a symmetric comparison needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sym3(pub(super) [f64; 6]);

impl Sym3 {
    /// The upper triangle of `m` (a covariance, symmetric up to rounding).
    #[inline]
    pub(super) fn upper(m: &Matrix3<f64>) -> Self {
        Self([
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 2)],
        ])
    }

    /// `scale·self − other`.
    #[inline]
    pub(super) fn scaled_minus(&self, scale: f64, other: &Self) -> Self {
        Self(std::array::from_fn(|i| scale * self.0[i] - other.0[i]))
    }

    /// `self + scale·b − a`.
    #[inline]
    pub(super) fn plus_scaled_minus(&self, scale: f64, b: &Self, a: &Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] + scale * b.0[i] - a.0[i]))
    }

    /// The largest entry in magnitude.
    #[inline]
    pub(super) fn amax(&self) -> f64 {
        self.0.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Whether this matrix is positive semidefinite up to `allowance` (`self + allowance·I`
    /// positive definite).
    #[inline]
    pub(super) fn psd_within(&self, allowance: f64) -> bool {
        let [xx, xy, xt, yy, yt, tt] = self.0;
        // Cheap necessary conditions first: most non-dominated pairs fail on a diagonal
        // entry.
        if xx < -allowance || yy < -allowance || tt < -allowance {
            return false;
        }
        // D + aI positive definite ⇔ every eigenvalue of D above −a ⇔ (Sylvester) its
        // leading principal minors are positive; in closed form.
        let a = allowance.max(f64::MIN_POSITIVE);
        let (s00, s11, s22) = (xx + a, yy + a, tt + a);
        let m2 = s00 * s11 - xy * xy;
        let det =
            s00 * (s11 * s22 - yt * yt) - xy * (xy * s22 - yt * xt) + xt * (xy * yt - s11 * xt);
        s00 > 0.0 && m2 > 0.0 && det > 0.0
    }
}

/// Whether `d` (symmetric) is positive semidefinite up to `allowance`.
pub(super) fn psd_within(d: &Matrix3<f64>, allowance: f64) -> bool {
    Sym3::upper(d).psd_within(allowance)
}

/// Whether `a ⪯ b + tolerance·I` in the Loewner order (`b − a` positive semidefinite up
/// to the tolerance), for symmetric covariances. A relative floor of 1e-12 absorbs the
/// rounding noise of covariances reached by different walks, which would otherwise keep
/// two equal covariances from comparing.
pub fn loewner_le(a: &Matrix3<f64>, b: &Matrix3<f64>, tolerance: f64) -> bool {
    let d = b - a;
    let d = (d + d.transpose()) * 0.5;
    let floor = 1e-12 * a.amax().max(b.amax());
    psd_within(&d, tolerance + floor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The closed-form Loewner test decides as the eigenvalues do, away from the boundary.
    #[test]
    fn loewner_test_agrees_with_eigenvalues() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let random_cov = |rng: &mut ChaCha8Rng| {
            let a = Matrix3::from_fn(|_, _| rng.random::<f64>() - 0.5);
            a * a.transpose() * 0.1
        };
        let mut decided = [0usize; 2];
        for _ in 0..20_000 {
            let a = random_cov(&mut rng);
            // Often b = a + a small random symmetric matrix, so both verdicts occur.
            let e = random_cov(&mut rng) * 0.05;
            let b = if rng.random::<bool>() {
                a + e
            } else {
                a + e - random_cov(&mut rng) * 0.05
            };
            let least = (b - a).symmetric_eigenvalues().min();
            if least.abs() < 1e-9 {
                continue;
            }
            let expected = least >= 0.0;
            assert_eq!(loewner_le(&a, &b, 0.0), expected, "a = {a}, b = {b}");
            decided[usize::from(expected)] += 1;
        }
        assert!(decided[0] > 1000 && decided[1] > 1000, "{decided:?}");
    }
}
