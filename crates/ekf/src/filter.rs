//! The EKF: a Gaussian belief, prediction, and the Joseph-form update.

use nalgebra::{DMatrix, DVector, Matrix3, Point2, Vector2, Vector3};

use crate::{
    angle::wrap_angle,
    models::{
        Control, MotionNoise, SensorNoise, motion, motion_jacobians, observation_jacobian, observe,
    },
};

/// A Gaussian belief over the pose `(x, y, θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belief {
    /// The mean pose; θ in (-π, π].
    pub mean: Vector3<f64>,
    /// The 3×3 covariance, symmetric positive (semi)definite.
    pub cov: Matrix3<f64>,
}

impl Belief {
    /// A belief from a mean and a covariance, heading wrapped, covariance symmetrised.
    pub fn new(mean: Vector3<f64>, cov: Matrix3<f64>) -> Self {
        Self {
            mean: Vector3::new(mean.x, mean.y, wrap_angle(mean.z)),
            cov: symmetrise(&cov),
        }
    }

    /// `trace(Σ)`, the uncertainty measure of the paper's costs.
    pub fn trace(&self) -> f64 {
        self.cov.trace()
    }

    /// The mean position.
    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.mean.x, self.mean.y)
    }
}

/// `(A + Aᵀ) / 2`: removes the asymmetry that rounding leaves after each product.
pub fn symmetrise(a: &Matrix3<f64>) -> Matrix3<f64> {
    (a + a.transpose()) * 0.5
}

/// EKF prediction: `μ⁻ = f(μ, u)`, `Σ⁻ = F Σ Fᵀ + V M Vᵀ`.
pub fn predict(belief: &Belief, u: &Control, noise: &MotionNoise) -> Belief {
    let (f, v) = motion_jacobians(&belief.mean, u);
    let r = v * noise.control_covariance(u) * v.transpose();
    Belief {
        mean: motion(&belief.mean, u),
        cov: symmetrise(&(f * belief.cov * f.transpose() + r)),
    }
}

/// EKF update with one range-bearing reading `z` of `landmark`, Joseph form:
/// `Σ = (I − KH) Σ⁻ (I − KH)ᵀ + K Q Kᵀ`. A landmark at the robot's own position
/// (bearing undefined) leaves the belief unchanged.
pub fn update_joseph(
    belief: &Belief,
    landmark: &Point2<f64>,
    z: &Vector2<f64>,
    sensor: &SensorNoise,
) -> Belief {
    let Some(h) = observation_jacobian(&belief.mean, landmark) else {
        return *belief;
    };
    let q = sensor.covariance();
    let s = h * belief.cov * h.transpose() + q;
    let Some(s_inv) = s.try_inverse() else {
        return *belief;
    };
    let k = belief.cov * h.transpose() * s_inv;
    let mut innovation = z - observe(&belief.mean, landmark);
    innovation.y = wrap_angle(innovation.y);
    let i_kh = Matrix3::identity() - k * h;
    let cov = i_kh * belief.cov * i_kh.transpose() + k * q * k.transpose();
    Belief::new(belief.mean + k * innovation, cov)
}

/// EKF update with several readings at once (stacked `H`, block-diagonal `Q`), Joseph form.
/// With readings that do not move the mean (maximum-likelihood planning) this equals
/// applying [`update_joseph`] once per landmark, in any order.
pub fn update_stacked(
    belief: &Belief,
    readings: &[(Point2<f64>, Vector2<f64>)],
    sensor: &SensorNoise,
) -> Belief {
    let usable: Vec<_> = readings
        .iter()
        .filter_map(|(l, z)| observation_jacobian(&belief.mean, l).map(|h| (l, z, h)))
        .collect();
    if usable.is_empty() {
        return *belief;
    }
    let m = usable.len() * 2;
    let mut h = DMatrix::<f64>::zeros(m, 3);
    let mut q = DMatrix::<f64>::zeros(m, m);
    let mut innovation = DVector::<f64>::zeros(m);
    let q_one = sensor.covariance();
    for (i, (l, z, hi)) in usable.iter().enumerate() {
        h.view_mut((2 * i, 0), (2, 3)).copy_from(hi);
        q.view_mut((2 * i, 2 * i), (2, 2)).copy_from(&q_one);
        let mut nu = *z - observe(&belief.mean, l);
        nu.y = wrap_angle(nu.y);
        innovation[2 * i] = nu.x;
        innovation[2 * i + 1] = nu.y;
    }
    let sigma = DMatrix::from_column_slice(3, 3, belief.cov.as_slice());
    let s = &h * &sigma * h.transpose() + &q;
    let Some(s_inv) = s.try_inverse() else {
        return *belief;
    };
    let k = &sigma * h.transpose() * s_inv;
    let i_kh = DMatrix::<f64>::identity(3, 3) - &k * &h;
    let cov = &i_kh * &sigma * i_kh.transpose() + &k * &q * k.transpose();
    let dx = &k * innovation;
    Belief::new(
        belief.mean + Vector3::new(dx[0], dx[1], dx[2]),
        Matrix3::from_column_slice(cov.as_slice()),
    )
}
