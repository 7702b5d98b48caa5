//! Small statistics: Gaussian sampling, NEES, chi-square quantiles, percentiles.

use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use tmpnav_ekf::wrap_angle;

/// A standard normal deviate by Box–Muller (one per call, so the number of draws per
/// quantity is fixed and a run's stream never depends on rejection loops).
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]: ln never sees 0
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A draw from N(mean, cov), heading wrapped. Uses the symmetric eigendecomposition
/// rather than Cholesky so that a singular (e.g. zero) covariance is accepted: negative
/// eigenvalues from rounding are clamped to zero.
pub fn sample_pose(mean: &Vector3<f64>, cov: &Matrix3<f64>, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let eigen = cov.symmetric_eigen();
    let n = Vector3::new(
        standard_normal(rng),
        standard_normal(rng),
        standard_normal(rng),
    );
    let scaled = Vector3::from_fn(|i, _| eigen.eigenvalues[i].max(0.0).sqrt() * n[i]);
    let x = mean + eigen.eigenvectors * scaled;
    Vector3::new(x.x, x.y, wrap_angle(x.z))
}

/// The normalised estimation error squared `εᵀ Σ⁻¹ ε` with the heading error wrapped, or
/// `None` when Σ is not invertible (a filter that claims certainty has no NEES).
pub fn nees(truth: &Vector3<f64>, mean: &Vector3<f64>, cov: &Matrix3<f64>) -> Option<f64> {
    let mut e = truth - mean;
    e.z = wrap_angle(e.z);
    let chol = cov.cholesky()?;
    let v = chol.solve(&e);
    let value = e.dot(&v);
    value.is_finite().then_some(value)
}

/// The standard normal quantile Φ⁻¹(p) for p in (0, 1) (Acklam's rational approximation,
/// relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let low = 0.02425;
    if p < low {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -normal_quantile(1.0 - p)
    }
}

/// The chi-square quantile with `dof` degrees of freedom by the Wilson–Hilferty cube
/// approximation; within 0.1% of the exact value from about 10 degrees of freedom, which
/// is the regime of Monte Carlo NEES tests (3 × number of runs).
pub fn chi_square_quantile(p: f64, dof: f64) -> f64 {
    let z = normal_quantile(p);
    let k = 2.0 / (9.0 * dof);
    dof * (1.0 - k + z * k.sqrt()).powi(3)
}

/// The two-sided 95% acceptance interval of the mean of `samples` independent NEES values
/// of a consistent 3-state filter: `[χ²₀.₀₂₅(3N) / N, χ²₀.₉₇₅(3N) / N]`
/// (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking*, §5.4).
pub fn nees_interval_95(samples: usize) -> (f64, f64) {
    let n = samples.max(1) as f64;
    (
        chi_square_quantile(0.025, 3.0 * n) / n,
        chi_square_quantile(0.975, 3.0 * n) / n,
    )
}

/// Arithmetic mean, `NaN` for no values.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// The nearest-rank percentile (`q` in (0, 1]): the smallest value with at least a
/// fraction `q` of the values at or below it; `NaN` for no values.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn normal_quantiles_match_tables() {
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((normal_quantile(0.5)).abs() < 1e-12);
        assert!((normal_quantile(0.001) + 3.090_232_306).abs() < 1e-7);
    }

    #[test]
    fn chi_square_quantiles_match_tables() {
        // Tables: χ²₀.₀₂₅(100) = 74.222, χ²₀.₉₇₅(100) = 129.561, χ²₀.₉₇₅(30) = 46.979.
        assert!((chi_square_quantile(0.025, 100.0) - 74.222).abs() < 0.02);
        assert!((chi_square_quantile(0.975, 100.0) - 129.561).abs() < 0.02);
        assert!((chi_square_quantile(0.975, 30.0) - 46.979).abs() < 0.03);
        let (lo, hi) = nees_interval_95(500);
        assert!(lo < 3.0 && hi > 3.0 && hi - lo < 0.5, "{lo} {hi}");
    }

    #[test]
    fn nearest_rank_percentile() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.95), 19.0);
        assert_eq!(percentile(&v, 1.0), 20.0);
        assert_eq!(percentile(&[4.0], 0.95), 4.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn nees_of_a_diagonal_covariance() {
        let cov = Matrix3::from_diagonal(&Vector3::new(4.0, 1.0, 0.25));
        let v = nees(&Vector3::new(2.0, 1.0, 0.5), &Vector3::zeros(), &cov);
        assert!((v.unwrap_or(f64::NAN) - 3.0).abs() < 1e-12);
        // The heading error is taken the short way round.
        let w = nees(
            &Vector3::new(0.0, 0.0, 3.0),
            &Vector3::new(0.0, 0.0, -3.0),
            &cov,
        );
        let short = std::f64::consts::TAU - 6.0;
        assert!((w.unwrap_or(f64::NAN) - short * short / 0.25).abs() < 1e-9);
        assert!(nees(&Vector3::zeros(), &Vector3::zeros(), &Matrix3::zeros()).is_none());
    }

    #[test]
    fn pose_samples_have_the_requested_moments() {
        let cov = Matrix3::new(0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.01);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let samples: Vec<Vector3<f64>> = (0..n)
            .map(|_| sample_pose(&Vector3::zeros(), &cov, &mut rng))
            .collect();
        let m: Vector3<f64> = samples.iter().sum::<Vector3<f64>>() / n as f64;
        let c: Matrix3<f64> = samples
            .iter()
            .map(|s| (s - m) * (s - m).transpose())
            .sum::<Matrix3<f64>>()
            / n as f64;
        assert!(m.abs().max() < 0.01, "{m}");
        assert!((c - cov).abs().max() < 0.005, "{c}");
        let zero = sample_pose(&Vector3::new(1.0, 2.0, 0.5), &Matrix3::zeros(), &mut rng);
        assert_eq!(zero, Vector3::new(1.0, 2.0, 0.5));
    }
}
