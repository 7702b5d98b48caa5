//! The odometry motion model (Thrun et al. §5.4) and the range-bearing observation model.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Point2, Vector2, Vector3};

use crate::{EkfError, angle::wrap_angle};

/// One odometry control `u = (δrot1, δtrans, δrot2)`: turn, drive straight, turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// First rotation (rad).
    pub rot1: f64,
    /// Translation (m).
    pub trans: f64,
    /// Second rotation (rad).
    pub rot2: f64,
}

impl Control {
    /// A turn in place by `angle`.
    pub fn turn(angle: f64) -> Self {
        Self {
            rot1: angle,
            trans: 0.0,
            rot2: 0.0,
        }
    }

    /// A straight drive of `distance`.
    pub fn straight(distance: f64) -> Self {
        Self {
            rot1: 0.0,
            trans: distance,
            rot2: 0.0,
        }
    }
}

/// The odometry noise parameters α1…α4 of Thrun et al. (Table 5.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionNoise {
    /// Rotation noise from rotation.
    pub alpha1: f64,
    /// Rotation noise from translation.
    pub alpha2: f64,
    /// Translation noise from translation.
    pub alpha3: f64,
    /// Translation noise from rotation.
    pub alpha4: f64,
}

impl MotionNoise {
    /// Checks that every α is finite and non-negative.
    pub fn validate(&self) -> Result<(), EkfError> {
        for (name, value) in [
            ("alpha1", self.alpha1),
            ("alpha2", self.alpha2),
            ("alpha3", self.alpha3),
            ("alpha4", self.alpha4),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(EkfError::InvalidParameter {
                    name,
                    reason: format!("must be finite and >= 0, got {value}"),
                });
            }
        }
        Ok(())
    }

    /// The control-space noise `M = diag(α1 δrot1² + α2 δtrans², α3 δtrans² + α4 (δrot1² +
    /// δrot2²), α1 δrot2² + α2 δtrans²)`.
    pub fn control_covariance(&self, u: &Control) -> Matrix3<f64> {
        let (r1, t, r2) = (u.rot1 * u.rot1, u.trans * u.trans, u.rot2 * u.rot2);
        Matrix3::from_diagonal(&Vector3::new(
            self.alpha1 * r1 + self.alpha2 * t,
            self.alpha3 * t + self.alpha4 * (r1 + r2),
            self.alpha1 * r2 + self.alpha2 * t,
        ))
    }
}

/// The range-bearing sensor's noise: `Q = diag(σ_r², σ_φ²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Standard deviation of a range reading (m).
    pub sigma_range: f64,
    /// Standard deviation of a bearing reading (rad).
    pub sigma_bearing: f64,
}

impl SensorNoise {
    /// Checks that both deviations are finite and strictly positive (Q must be invertible
    /// for the information-form update of the edge transfer).
    pub fn validate(&self) -> Result<(), EkfError> {
        for (name, value) in [
            ("sigma_range", self.sigma_range),
            ("sigma_bearing", self.sigma_bearing),
        ] {
            if !value.is_finite() || value <= 0.0 {
                return Err(EkfError::InvalidParameter {
                    name,
                    reason: format!("must be finite and > 0, got {value}"),
                });
            }
        }
        Ok(())
    }

    /// `Q = diag(σ_r², σ_φ²)`.
    pub fn covariance(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.sigma_range * self.sigma_range,
            0.0,
            0.0,
            self.sigma_bearing * self.sigma_bearing,
        )
    }
}

/// The robot's motion and sensor noise together: everything a filter needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Models {
    /// Odometry noise.
    pub motion: MotionNoise,
    /// Range-bearing sensor noise.
    pub sensor: SensorNoise,
}

impl Models {
    /// Validates both parts.
    pub fn validate(&self) -> Result<(), EkfError> {
        self.motion.validate()?;
        self.sensor.validate()
    }
}

/// The odometry motion `x' = f(x, u)`, heading wrapped.
pub fn motion(x: &Vector3<f64>, u: &Control) -> Vector3<f64> {
    let heading = x.z + u.rot1;
    Vector3::new(
        x.x + u.trans * heading.cos(),
        x.y + u.trans * heading.sin(),
        wrap_angle(x.z + u.rot1 + u.rot2),
    )
}

/// The Jacobians `(F, V) = (∂f/∂x, ∂f/∂u)` at `(x, u)`.
pub fn motion_jacobians(x: &Vector3<f64>, u: &Control) -> (Matrix3<f64>, Matrix3<f64>) {
    let heading = x.z + u.rot1;
    let (s, c) = heading.sin_cos();
    let f = Matrix3::new(1.0, 0.0, -u.trans * s, 0.0, 1.0, u.trans * c, 0.0, 0.0, 1.0);
    let v = Matrix3::new(-u.trans * s, c, 0.0, u.trans * c, s, 0.0, 1.0, 0.0, 1.0);
    (f, v)
}

/// The process noise `R = V M Vᵀ` at `(x, u)`.
pub fn process_noise(x: &Vector3<f64>, u: &Control, noise: &MotionNoise) -> Matrix3<f64> {
    let (_, v) = motion_jacobians(x, u);
    v * noise.control_covariance(u) * v.transpose()
}

/// The expected observation `h(x, l) = (‖l − p‖, atan2(l_y − y, l_x − x) − θ)`, bearing
/// wrapped.
pub fn observe(x: &Vector3<f64>, landmark: &Point2<f64>) -> Vector2<f64> {
    let dx = landmark.x - x.x;
    let dy = landmark.y - x.y;
    Vector2::new(dx.hypot(dy), wrap_angle(dy.atan2(dx) - x.z))
}

/// The observation Jacobian `H = ∂h/∂x`, or `None` when the landmark coincides with the
/// robot's position (the bearing is undefined there).
pub fn observation_jacobian(x: &Vector3<f64>, landmark: &Point2<f64>) -> Option<Matrix2x3<f64>> {
    let dx = landmark.x - x.x;
    let dy = landmark.y - x.y;
    let q = dx * dx + dy * dy;
    if q <= 1e-18 {
        return None;
    }
    let r = q.sqrt();
    Some(Matrix2x3::new(-dx / r, -dy / r, 0.0, dy / q, -dx / q, -1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_jacobian(
        fun: impl Fn(&Vector3<f64>) -> Vector3<f64>,
        at: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let h = 1e-6;
        let mut jac = Matrix3::zeros();
        for j in 0..3 {
            let mut plus = *at;
            let mut minus = *at;
            plus[j] += h;
            minus[j] -= h;
            let mut diff = fun(&plus) - fun(&minus);
            diff.z = wrap_angle(diff.z);
            jac.set_column(j, &(diff / (2.0 * h)));
        }
        jac
    }

    #[test]
    fn motion_jacobians_match_finite_differences() {
        let x = Vector3::new(1.0, -2.0, 0.7);
        let u = Control {
            rot1: 0.3,
            trans: 1.7,
            rot2: -0.2,
        };
        let (f, v) = motion_jacobians(&x, &u);
        let f_num = numeric_jacobian(|x| motion(x, &u), &x);
        let v_num = numeric_jacobian(
            |p| {
                motion(
                    &x,
                    &Control {
                        rot1: p.x,
                        trans: p.y,
                        rot2: p.z,
                    },
                )
            },
            &Vector3::new(u.rot1, u.trans, u.rot2),
        );
        assert!((f - f_num).abs().max() < 1e-8);
        assert!((v - v_num).abs().max() < 1e-8);
    }

    #[test]
    fn observation_jacobian_matches_finite_differences() {
        let x = Vector3::new(1.0, -2.0, 0.7);
        let l = Point2::new(4.0, 1.5);
        let Some(h) = observation_jacobian(&x, &l) else {
            panic!("defined")
        };
        let step = 1e-6;
        for j in 0..3 {
            let mut plus = x;
            let mut minus = x;
            plus[j] += step;
            minus[j] -= step;
            let mut diff = observe(&plus, &l) - observe(&minus, &l);
            diff.y = wrap_angle(diff.y);
            let col = diff / (2.0 * step);
            assert!((h.column(j) - col).abs().max() < 1e-8, "column {j}");
        }
        assert!(observation_jacobian(&Vector3::new(4.0, 1.5, 0.0), &l).is_none());
    }

    #[test]
    fn control_covariance_follows_the_book() {
        let noise = MotionNoise {
            alpha1: 0.1,
            alpha2: 0.2,
            alpha3: 0.3,
            alpha4: 0.4,
        };
        let m = noise.control_covariance(&Control {
            rot1: 1.0,
            trans: 2.0,
            rot2: 3.0,
        });
        assert!((m[(0, 0)] - (0.1 + 0.2 * 4.0)).abs() < 1e-15);
        assert!((m[(1, 1)] - (0.3 * 4.0 + 0.4 * 10.0)).abs() < 1e-15);
        assert!((m[(2, 2)] - (0.1 * 9.0 + 0.2 * 4.0)).abs() < 1e-15);
        assert_eq!(m[(0, 1)], 0.0);
    }
}
