//! Cases derived by hand from the model equations of DESIGN.md §4.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Point2, Vector3};
use tmpnav_ekf::{
    Belief, Control, EdgeDrive, Estimator, Models, MotionNoise, Observations, SensorNoise, StepEkf,
    TransferEstimator, UpdateAt, VisibleWithinRange, models::observe, predict, update_joseph,
    update_stacked,
};

const NOISE: MotionNoise = MotionNoise {
    alpha1: 0.05,
    alpha2: 0.01,
    alpha3: 0.02,
    alpha4: 0.03,
};
const SENSOR: SensorNoise = SensorNoise {
    sigma_range: 0.1,
    sigma_bearing: 0.05,
};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Heading 0, step d, from Σ₀ = 0, no landmark. With F = [[1,0,0],[0,1,d],[0,0,1]] and
/// R = [[α3 d², 0, 0], [0, α2 d⁴, α2 d³], [0, α2 d³, 2 α2 d²]], after k steps:
/// σxx = k α3 d², σθθ = 2 k α2 d², σyθ = α2 d³ k², σyy = α2 d⁴ (2 Σj² + 2 Σj + k) over j < k.
#[test]
fn straight_drive_without_landmarks_grows_in_closed_form() {
    let d = 0.4;
    let (a2, a3) = (NOISE.alpha2, NOISE.alpha3);
    let mut b = Belief::new(Vector3::new(1.0, 2.0, 0.0), Matrix3::zeros());
    for k in 1..=25_u32 {
        b = predict(&b, &Control::straight(d), &NOISE);
        let kf = f64::from(k);
        let sum_j2 = (kf - 1.0) * kf * (2.0 * kf - 1.0) / 6.0;
        let sum_j = (kf - 1.0) * kf / 2.0;
        let expected = Matrix3::new(
            kf * a3 * d * d,
            0.0,
            0.0,
            0.0,
            a2 * d.powi(4) * (2.0 * sum_j2 + 2.0 * sum_j + kf),
            a2 * d.powi(3) * kf * kf,
            0.0,
            a2 * d.powi(3) * kf * kf,
            2.0 * kf * a2 * d * d,
        );
        assert!(
            (b.cov - expected).abs().max() < 1e-13,
            "step {k}: {} vs {expected}",
            b.cov
        );
    }
    assert!(close(b.mean.x, 1.0 + 25.0 * d, 1e-12));
    assert_eq!(b.mean.y, 2.0);
}

/// Same drive through an edge, by both estimators (10 m at step 0.4 = 25 steps).
#[test]
fn edge_drive_matches_closed_form_with_both_estimators() {
    let models = Models {
        motion: NOISE,
        sensor: SENSOR,
    };
    let field = VisibleWithinRange {
        landmarks: vec![],
        range: 5.0,
    };
    let drive = EdgeDrive::new(
        Point2::new(1.0, 2.0),
        Point2::new(11.0, 2.0),
        0.4,
        UpdateAt::Steps,
        &field,
        0,
    )
    .unwrap();
    assert_eq!(drive.steps(), 25);
    let start = Belief::new(Vector3::new(1.0, 2.0, 0.0), Matrix3::zeros());
    let ekf = StepEkf::new(models, Observations::MaximumLikelihood).unwrap();
    let transfer = TransferEstimator::new(models).unwrap();
    let by_ekf = ekf.propagate(&start, &drive, &());
    let by_transfer = transfer.propagate(&start, &drive, &transfer.prepare(&drive).unwrap());
    let d: f64 = 0.4;
    let k = 25.0_f64;
    let sigma_yy = NOISE.alpha2
        * d.powi(4)
        * (2.0 * (k - 1.0) * k * (2.0 * k - 1.0) / 6.0 + (k - 1.0) * k + k);
    for b in [by_ekf, by_transfer] {
        assert!(close(b.cov[(0, 0)], k * NOISE.alpha3 * d * d, 1e-12));
        assert!(close(b.cov[(1, 1)], sigma_yy, 1e-12));
        assert!(close(b.cov[(2, 2)], 2.0 * k * NOISE.alpha2 * d * d, 1e-12));
        assert!(close(
            b.cov[(1, 2)],
            NOISE.alpha2 * d.powi(3) * k * k,
            1e-12
        ));
        assert!(b.cov[(0, 1)].abs() < 1e-15);
    }
}

/// Robot at the origin facing +x, landmark at (r, 0): H = [[-1, 0, 0], [0, -1/r, -1]].
/// The range row informs x alone: σxx' = s σr² / (s + σr²), no x–(y, θ) correlation appears.
/// The bearing row informs only the combination y/r + θ; with a huge σφ nothing lateral
/// changes.
#[test]
fn landmark_dead_ahead_shrinks_range_direction() {
    let r = 4.0;
    let (s, s_theta) = (0.09, 0.04);
    let prior = Belief::new(
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(s, s, s_theta)),
    );
    let landmark = Point2::new(r, 0.0);
    let z = observe(&prior.mean, &landmark);
    assert!(close(z.x, r, 1e-15) && z.y == 0.0);
    let post = update_joseph(&prior, &landmark, &z, &SENSOR);
    let sr2 = SENSOR.sigma_range.powi(2);
    assert!(close(post.cov[(0, 0)], s * sr2 / (s + sr2), 1e-12));
    assert!(post.cov[(0, 1)].abs() < 1e-15 && post.cov[(0, 2)].abs() < 1e-15);
    // Scalar bearing update with h = (-1/r, -1) on the (y, θ) block.
    let h = nalgebra::Vector2::new(-1.0 / r, -1.0);
    let p = nalgebra::Matrix2::new(s, 0.0, 0.0, s_theta);
    let innovation_var = (h.transpose() * p * h)[0] + SENSOR.sigma_bearing.powi(2);
    let expected = p - p * h * h.transpose() * p / innovation_var;
    assert!((post.cov.fixed_view::<2, 2>(1, 1) - expected).abs().max() < 1e-14);
    assert_eq!(
        post.mean, prior.mean,
        "a maximum-likelihood reading does not move the mean"
    );

    let blind_bearing = SensorNoise {
        sigma_range: 0.1,
        sigma_bearing: 1e6,
    };
    let post = update_joseph(&prior, &landmark, &z, &blind_bearing);
    assert!(post.cov[(0, 0)] < 0.2 * s);
    assert!(close(post.cov[(1, 1)], s, 1e-9) && close(post.cov[(2, 2)], s_theta, 1e-9));
}

/// A full turn in place: the mean heading comes back (wrapped), and since F = I for
/// δtrans = 0 the covariance grows by exactly R = α1 (2π)² e₃e₃ᵀ + α4 (2π)² d dᵀ, with d
/// the heading direction (cos θ, sin θ, 0).
#[test]
fn full_turn_adds_rotation_noise() {
    let theta = 0.6;
    let prior = Belief::new(Vector3::new(3.0, -1.0, theta), Matrix3::identity() * 0.01);
    let post = predict(&prior, &Control::turn(TAU), &NOISE);
    assert!((post.mean - prior.mean).abs().max() < 1e-12);
    let d = Vector3::new(theta.cos(), theta.sin(), 0.0);
    let e3 = Vector3::z();
    let expected = prior.cov
        + e3 * e3.transpose() * (NOISE.alpha1 * TAU * TAU)
        + d * d.transpose() * (NOISE.alpha4 * TAU * TAU);
    assert!((post.cov - expected).abs().max() < 1e-13);

    // An edge that reverses direction starts with a half turn of exactly π.
    let field = VisibleWithinRange {
        landmarks: vec![],
        range: 1.0,
    };
    let drive = EdgeDrive::new(
        Point2::new(3.0, -1.0),
        Point2::new(1.0, -1.0),
        1.0,
        UpdateAt::Nodes,
        &field,
        0,
    )
    .unwrap();
    let arriving = Belief::new(Vector3::new(3.0, -1.0, 0.0), Matrix3::zeros());
    let turn = drive.turn_from(arriving.mean.z).unwrap();
    assert!(close(turn.rot1, PI, 1e-15));
}

/// One stacked update over several landmarks equals sequential single updates, in any
/// order, when readings do not move the mean.
#[test]
fn stacked_update_equals_sequential() {
    let prior = Belief::new(
        Vector3::new(0.5, -0.3, 0.4),
        Matrix3::new(0.2, 0.03, -0.01, 0.03, 0.15, 0.02, -0.01, 0.02, 0.05),
    );
    let landmarks = [
        Point2::new(3.0, 1.0),
        Point2::new(-2.0, 2.5),
        Point2::new(0.4, -4.0),
    ];
    let readings: Vec<_> = landmarks
        .iter()
        .map(|l| (*l, observe(&prior.mean, l)))
        .collect();
    let stacked = update_stacked(&prior, &readings, &SENSOR);
    for order in [[0, 1, 2], [2, 0, 1], [1, 2, 0]] {
        let mut b = prior;
        for i in order {
            b = update_joseph(&b, &landmarks[i], &observe(&b.mean, &landmarks[i]), &SENSOR);
        }
        let scale = stacked.cov.abs().max();
        assert!(
            (b.cov - stacked.cov).abs().max() <= 1e-12 * scale,
            "{order:?}"
        );
        assert!((b.mean - stacked.mean).abs().max() < 1e-15);
    }
    assert!(stacked.trace() < prior.trace());
}

/// Sampled observations move the mean, deterministically for a given seed and edge key.
#[test]
fn sampled_observations_are_seeded() {
    let models = Models {
        motion: NOISE,
        sensor: SENSOR,
    };
    let field = VisibleWithinRange {
        landmarks: vec![Point2::new(2.0, 1.0)],
        range: 5.0,
    };
    let drive = EdgeDrive::new(
        Point2::new(0.0, 0.0),
        Point2::new(3.0, 0.0),
        0.5,
        UpdateAt::Steps,
        &field,
        7,
    )
    .unwrap();
    let start = Belief::new(Vector3::zeros(), Matrix3::identity() * 0.01);
    let sampled = StepEkf::new(models, Observations::Sampled { seed: 42 }).unwrap();
    let a = sampled.propagate(&start, &drive, &());
    let b = sampled.propagate(&start, &drive, &());
    assert_eq!(a, b);
    let ml = StepEkf::new(models, Observations::MaximumLikelihood)
        .unwrap()
        .propagate(&start, &drive, &());
    assert!((a.mean - ml.mean).norm() > 1e-6);
    let other = StepEkf::new(models, Observations::Sampled { seed: 43 })
        .unwrap()
        .propagate(&start, &drive, &());
    assert_ne!(a.mean, other.mean);
}

#[test]
fn invalid_models_are_refused() {
    let bad = Models {
        motion: MotionNoise {
            alpha1: -1.0,
            ..NOISE
        },
        sensor: SENSOR,
    };
    assert!(StepEkf::new(bad, Observations::MaximumLikelihood).is_err());
    let bad = Models {
        motion: NOISE,
        sensor: SensorNoise {
            sigma_range: 0.0,
            sigma_bearing: 0.1,
        },
    };
    assert!(
        TransferEstimator::new(bad)
            .unwrap_err()
            .to_string()
            .contains("sigma_range")
    );
}

/// The transfer in its Belief Roadmap form: on a well-conditioned edge the product of the
/// per-step 6×6 factors `[[F, R F⁻ᵀ], [0, F⁻ᵀ]]` and `[[I, 0], [M, I]]` is the same map as
/// [`tmpnav_ekf::EdgeTransfer::brm_matrix`], and `B C⁻¹` matches the filter.
#[test]
fn brm_matrix_equals_product_of_step_factors() {
    use nalgebra::{Matrix6, SMatrix};
    let models = Models {
        motion: NOISE,
        sensor: SensorNoise {
            sigma_range: 0.3,
            sigma_bearing: 0.1,
        },
    };
    let field = VisibleWithinRange {
        landmarks: vec![Point2::new(1.5, 1.2)],
        range: 3.0,
    };
    let drive = EdgeDrive::new(
        Point2::new(0.0, 0.0),
        Point2::new(2.0, 0.5),
        0.5,
        UpdateAt::Steps,
        &field,
        0,
    )
    .unwrap();
    let transfer = TransferEstimator::new(models).unwrap();
    let (f, r, information) = transfer.step_factors(&drive);
    let f_inv_t = f.try_inverse().unwrap().transpose();
    let mut product = Matrix6::identity();
    for m in &information {
        let mut p = Matrix6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&f);
        p.fixed_view_mut::<3, 3>(0, 3).copy_from(&(r * f_inv_t));
        p.fixed_view_mut::<3, 3>(3, 3).copy_from(&f_inv_t);
        let mut u = Matrix6::identity();
        u.fixed_view_mut::<3, 3>(3, 0).copy_from(m);
        product = u * p * product;
    }
    let brm = transfer.transfer(&drive).unwrap().brm_matrix().unwrap();
    // The map is defined up to a scalar factor of T; here none was applied.
    assert!((product - brm).abs().max() <= 1e-12 * product.abs().max());
    let sigma0 = Matrix3::new(0.05, 0.01, 0.0, 0.01, 0.04, 0.002, 0.0, 0.002, 0.01);
    let mut stacked: SMatrix<f64, 6, 3> = SMatrix::zeros();
    stacked.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma0);
    stacked
        .fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&Matrix3::identity());
    let bc = product * stacked;
    let b = bc.fixed_view::<3, 3>(0, 0).into_owned();
    let c = bc.fixed_view::<3, 3>(3, 0).into_owned();
    let by_brm = b * c.try_inverse().unwrap();
    let start = Belief::new(Vector3::new(0.0, 0.0, drive.heading), sigma0);
    let by_ekf = StepEkf::new(models, Observations::MaximumLikelihood)
        .unwrap()
        .propagate(&start, &drive, &());
    assert!((by_brm - by_ekf.cov).abs().max() <= 1e-10 * by_ekf.cov.abs().max());
}

/// Composing the transfers of two edges end to end equals the transfer of both drives
/// (same heading, so no turn between them).
#[test]
fn transfers_compose() {
    let models = Models {
        motion: NOISE,
        sensor: SENSOR,
    };
    let field = VisibleWithinRange {
        landmarks: vec![Point2::new(2.0, 1.0)],
        range: 2.5,
    };
    let transfer = TransferEstimator::new(models).unwrap();
    let d1 = EdgeDrive::new(
        Point2::new(0.0, 0.0),
        Point2::new(2.0, 0.0),
        0.5,
        UpdateAt::Steps,
        &field,
        0,
    )
    .unwrap();
    let d2 = EdgeDrive::new(
        Point2::new(2.0, 0.0),
        Point2::new(5.0, 0.0),
        0.5,
        UpdateAt::Steps,
        &field,
        1,
    )
    .unwrap();
    let both = transfer
        .transfer(&d1)
        .unwrap()
        .then(&transfer.transfer(&d2).unwrap())
        .unwrap();
    let sigma0 = Matrix3::identity() * 0.02;
    let ekf = StepEkf::new(models, Observations::MaximumLikelihood).unwrap();
    let start = Belief::new(Vector3::zeros(), sigma0);
    let expected = ekf.propagate(&ekf.propagate(&start, &d1, &()), &d2, &());
    let got = both.apply(&sigma0).unwrap();
    assert!((got - expected.cov).abs().max() <= 1e-10 * expected.cov.abs().max());
}
