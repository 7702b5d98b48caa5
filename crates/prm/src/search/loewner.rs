//! The Loewner-order test every covariance comparison of the searches uses.

use nalgebra::Matrix3;

/// Whether `d` (symmetric) is positive semidefinite up to `allowance`.
pub(super) fn psd_within(d: &Matrix3<f64>, allowance: f64) -> bool {
    // Cheap necessary conditions first: most non-dominated pairs fail on a diagonal entry.
    if d[(0, 0)] < -allowance || d[(1, 1)] < -allowance || d[(2, 2)] < -allowance {
        return false;
    }
    // D + aI positive definite ⇔ every eigenvalue of D above −a ⇔ (Sylvester) its leading
    // principal minors are positive; in closed form, since this runs once per pair of
    // labels an exact search compares.
    let a = allowance.max(f64::MIN_POSITIVE);
    let s = d + Matrix3::identity() * a;
    let m1 = s[(0, 0)];
    let m2 = m1 * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
    m1 > 0.0 && m2 > 0.0 && s.determinant() > 0.0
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
