//! Long runs: the EKF keeps its covariance symmetric positive definite over many random
//! steps (10^4 in `cargo test`; 10^6 with `cargo test -p tmpnav-ekf --test long_run --
//! --ignored`), and the edge transfer (composed in the crate's well-conditioned (Φ, W, J)
//! form rather than as a product of 6×6 BRM factors) stays finite, PSD in its parts and
//! equal to the step-by-step EKF on very long edges.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix3, Point2, Vector2, Vector3};
use std::f64::consts::PI;
use tmpnav_ekf::{
    Belief, Control, EdgeDrive, Estimator, Models, MotionNoise, Observations, SensorNoise, StepEkf,
    TransferEstimator, UpdateAt, VisibleWithinRange, models::observe, predict, update_joseph,
    update_stacked,
};

/// Seeded SplitMix64, so a failure replays from its step number.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Log-uniform in [lo, hi]: noise parameters span orders of magnitude.
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (self.uniform(lo.ln(), hi.ln())).exp()
    }
    fn normal(&mut self) -> f64 {
        let u = self.uniform(f64::MIN_POSITIVE, 1.0);
        let v = self.uniform(0.0, 1.0);
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// Why `cov` is not a symmetric positive definite covariance, if it is not.
fn not_spd(cov: &Matrix3<f64>) -> Option<String> {
    if cov.iter().any(|v| !v.is_finite()) {
        return Some("non-finite entry".to_owned());
    }
    if cov != &cov.transpose() {
        return Some("not exactly symmetric".to_owned());
    }
    if cov.cholesky().is_none() {
        return Some("Cholesky failed".to_owned());
    }
    let eigen = cov.symmetric_eigen().eigenvalues;
    if eigen.min() <= 0.0 {
        return Some(format!("eigenvalue {:e}", eigen.min()));
    }
    None
}

/// Noise drawn anew every segment, from gentle to extreme (σr down to 1e-4 m, α up to 1).
fn random_models(rng: &mut Rng) -> Models {
    Models {
        motion: MotionNoise {
            alpha1: rng.log_uniform(1e-6, 1.0),
            alpha2: rng.log_uniform(1e-6, 1.0),
            alpha3: rng.log_uniform(1e-6, 1.0),
            alpha4: rng.log_uniform(1e-6, 1.0),
        },
        sensor: SensorNoise {
            sigma_range: rng.log_uniform(1e-4, 1.0),
            sigma_bearing: rng.log_uniform(1e-4, 0.5),
        },
    }
}

/// A random walk of `steps` odometry steps in a 40 m box with 12 landmarks; segments of
/// 200 steps alternate noise models and sensing (dark stretches let the covariance grow
/// by orders of magnitude, then accurate readings collapse it, the hard case for the
/// update). Readings are sampled (the mean moves) and applied one at a time or stacked.
/// Returns the largest and smallest trace seen.
fn random_walk(seed: u64, steps: usize) -> (f64, f64) {
    let mut rng = Rng(seed);
    let landmarks: Vec<Point2<f64>> = (0..12)
        .map(|_| Point2::new(rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)))
        .collect();
    let mut belief = Belief::new(Vector3::new(0.0, 0.0, 0.0), Matrix3::identity() * 0.01);
    let mut models = random_models(&mut rng);
    let (mut range, mut stacked) = (6.0, false);
    let (mut max_trace, mut min_trace) = (0.0f64, f64::INFINITY);
    for step in 0..steps {
        if step % 200 == 0 {
            models = random_models(&mut rng);
            range = if rng.uniform(0.0, 1.0) < 0.25 {
                0.0
            } else {
                rng.uniform(2.0, 15.0)
            };
            stacked = rng.uniform(0.0, 1.0) < 0.5;
        }
        // Head back into the box when leaving it, wander otherwise.
        let p = belief.position();
        let rot1 = if p.coords.norm() > 20.0 {
            tmpnav_ekf::wrap_angle((-p.y).atan2(-p.x) - belief.mean.z)
        } else {
            rng.uniform(-PI, PI) * rng.uniform(0.0, 1.0).powi(4)
        };
        let u = Control {
            rot1,
            trans: rng.uniform(0.0, 1.0),
            rot2: rng.uniform(-0.3, 0.3),
        };
        belief = predict(&belief, &u, &models.motion);
        if let Some(why) = not_spd(&belief.cov) {
            panic!(
                "seed {seed} step {step} after predict: {why}\n{}",
                belief.cov
            );
        }
        let readings: Vec<(Point2<f64>, Vector2<f64>)> = landmarks
            .iter()
            .filter(|l| (*l - belief.position()).norm() <= range)
            .map(|l| {
                let z = observe(&belief.mean, l)
                    + Vector2::new(
                        models.sensor.sigma_range * rng.normal(),
                        models.sensor.sigma_bearing * rng.normal(),
                    );
                (*l, z)
            })
            .collect();
        if stacked {
            belief = update_stacked(&belief, &readings, &models.sensor);
        } else {
            for (l, z) in &readings {
                belief = update_joseph(&belief, l, z, &models.sensor);
            }
        }
        if let Some(why) = not_spd(&belief.cov) {
            panic!(
                "seed {seed} step {step} after {} updates: {why}\n{}",
                readings.len(),
                belief.cov
            );
        }
        max_trace = max_trace.max(belief.trace());
        min_trace = min_trace.min(belief.trace());
    }
    (max_trace, min_trace)
}

#[test]
fn covariance_stays_spd_over_ten_thousand_random_steps() {
    for seed in 0..2 {
        let (max, min) = random_walk(seed, 5_000);
        // The run must really stress the filter: dark stretches and accurate sensors
        // spread the trace over many orders of magnitude.
        assert!(
            max / min > 1e3,
            "seed {seed}: trace only in [{min:e}, {max:e}]"
        );
    }
}

#[test]
#[ignore = "10^6 steps (5 s here, 30 s on a slow machine): run by hand"]
fn covariance_stays_spd_over_a_million_random_steps() {
    let (max, min) = random_walk(7, 1_000_000);
    eprintln!("trace in [{min:e}, {max:e}]");
}

/// Landmarks every `spacing` m on both sides of the x axis, 1 m off.
fn landmark_row(length: f64, spacing: f64) -> Vec<Point2<f64>> {
    let n = (length / spacing) as usize;
    (0..=n)
        .flat_map(|i| {
            let x = i as f64 * spacing;
            [Point2::new(x, 1.0), Point2::new(x, -1.0)]
        })
        .collect()
}

fn long_edge_case(length: f64, landmarks: Vec<Point2<f64>>, sigma_range: f64) {
    let models = Models {
        motion: MotionNoise {
            alpha1: 0.002,
            alpha2: 0.0005,
            alpha3: 0.01,
            alpha4: 0.0005,
        },
        sensor: SensorNoise {
            sigma_range,
            sigma_bearing: sigma_range / 2.0,
        },
    };
    let field = VisibleWithinRange {
        landmarks,
        range: 6.0,
    };
    let (from, to) = (Point2::new(0.0, 0.0), Point2::new(length, 0.0));
    let drive = EdgeDrive::new(from, to, 0.5, UpdateAt::Steps, &field, 0).unwrap();
    let transfer = TransferEstimator::new(models).unwrap();
    let edge = transfer.prepare(&drive).unwrap();
    for m in [edge.phi, edge.added, edge.information] {
        assert!(m.iter().all(|v| v.is_finite()), "{length} m: {m}");
    }
    // W and J are covariances/informations: symmetric PSD by construction.
    for (name, m) in [("added", edge.added), ("information", edge.information)] {
        let eigen = m.symmetric_eigen().eigenvalues;
        assert!(
            eigen.min() >= -1e-9 * eigen.max().abs().max(1e-300),
            "{length} m: {name} has eigenvalue {:e}",
            eigen.min()
        );
    }
    let ekf = StepEkf::new(models, Observations::MaximumLikelihood).unwrap();
    for start_cov in [
        Matrix3::identity() * 1e-6,
        Matrix3::identity() * 0.01,
        Matrix3::from_diagonal(&Vector3::new(4.0, 0.25, 0.5)),
    ] {
        let start = Belief::new(Vector3::new(0.0, 0.0, 0.7), start_cov);
        let slow = ekf.propagate(&start, &drive, &());
        let fast = transfer.propagate(&start, &drive, &edge);
        let scale = slow.cov.abs().max();
        let err = (slow.cov - fast.cov).abs().max();
        assert!(
            err <= 1e-9 * scale,
            "{length} m, {} steps: err {err:e} at scale {scale:e}\n{}\n{}",
            drive.steps(),
            slow.cov,
            fast.cov
        );
        assert!(not_spd(&fast.cov).is_none(), "{}", fast.cov);
    }
}

#[test]
fn the_transfer_of_a_very_long_edge_past_many_landmarks_matches_the_ekf() {
    // 2 km = 4000 steps of 0.5 m, a reading after every step from up to 24 landmarks,
    // with a 1 cm range sensor: the composed transfer agrees with the step-by-step EKF.
    long_edge_case(2000.0, landmark_row(2000.0, 2.5), 0.01);
}

#[test]
fn the_transfer_of_a_very_long_dark_edge_matches_the_ekf() {
    // 10 km without a landmark: Φ's shear grows with the length, the added noise with
    // its cube; both stay finite and the result agrees with the EKF.
    long_edge_case(10_000.0, Vec::new(), 0.1);
}

#[test]
fn the_transfer_survives_landmarks_only_at_the_end_of_a_long_dark_edge() {
    // The hard mix: 1 km of growth, then accurate readings collapse the covariance.
    let landmarks = vec![Point2::new(999.0, 1.0), Point2::new(1000.0, -1.5)];
    long_edge_case(1000.0, landmarks, 0.001);
}
