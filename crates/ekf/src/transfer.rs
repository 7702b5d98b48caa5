//! The Belief Roadmap's one-step edge transfer (Prentice & Roy, IJRR 2009).
//!
//! Factor `Σ = B C⁻¹`. An EKF prediction `Σ⁻ = F Σ Fᵀ + R` is the linear map
//! `[B; C] ← [[F, R F⁻ᵀ], [0, F⁻ᵀ]] [B; C]` and an update in information form
//! `Σ⁻¹ ← Σ⁻¹ + Hᵀ Q⁻¹ H` is `[B; C] ← [[I, 0], [Hᵀ Q⁻¹ H, I]] [B; C]`. Under maximum
//! likelihood observations the nominal path fixes every F, R and H, so the straight part
//! of an edge is one 6×6 matrix, independent of the covariance it will be applied to
//! ([`EdgeTransfer::brm_matrix`]).
//!
//! Multiplying those 6×6 factors directly is numerically unusable with accurate sensors:
//! on a 7.6 m edge of 152 steps past a landmark (σr = 0.01 m, σφ = 0.005 rad) the product's
//! `B C⁻¹` came out with entries of 1e11 where the EKF gives 5e-2, whatever the scaling.
//! So the product is *composed* in the equivalent, well-conditioned parametrisation of the
//! same linear-fractional map, `Σ ↦ Φ (I + Σ J)⁻¹ Σ Φᵀ + W` with `W, J` symmetric PSD
//! (the associative filtering element of Särkkä & García-Fernández, IEEE TAC 2021); in
//! block terms `[[Φ + W Φ⁻ᵀ J, W Φ⁻ᵀ], [Φ⁻ᵀ J, Φ⁻ᵀ]]` is exactly the BRM matrix. Applying
//! it costs a handful of 3×3 products and one 3×3 solve, like the BRM's apply.
//!
//! The turn at the start of an edge is not in the transfer: its noise grows with δrot1²,
//! which depends on the arrival heading. A turn in place has `F = I`, so it is the additive
//! step `Σ ← Σ + V M Vᵀ`, applied before the transfer.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::{
    EkfError,
    drive::EdgeDrive,
    estimator::{Estimator, StepEkf},
    filter::{Belief, symmetrise},
    models::{Models, motion_jacobians, observation_jacobian, process_noise},
};

/// The precomputed transfer of one edge's straight part: the map
/// `Σ ↦ Φ (I + Σ J)⁻¹ Σ Φᵀ + W`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeTransfer {
    /// The composed state transition.
    pub phi: Matrix3<f64>,
    /// The covariance the edge adds whatever the start (its result from Σ₀ = 0).
    pub added: Matrix3<f64>,
    /// The information the edge's observations carry back to its start.
    pub information: Matrix3<f64>,
}

impl EdgeTransfer {
    /// The map of zero steps.
    pub fn identity() -> Self {
        Self {
            phi: Matrix3::identity(),
            added: Matrix3::zeros(),
            information: Matrix3::zeros(),
        }
    }

    /// This transfer followed by a prediction `Σ ↦ F Σ Fᵀ + R`.
    pub fn then_predict(&self, f: &Matrix3<f64>, r: &Matrix3<f64>) -> Self {
        Self {
            phi: f * self.phi,
            added: symmetrise(&(f * self.added * f.transpose() + r)),
            information: self.information,
        }
    }

    /// This transfer followed by an information-form update `Σ⁻¹ ↦ Σ⁻¹ + M`.
    pub fn then_update(&self, m: &Matrix3<f64>) -> Option<Self> {
        // (I + W M)⁻¹ appears in both Φ and W; (I + M W)⁻¹ = ((I + W M)⁻¹)ᵀ.
        let lu = (Matrix3::identity() + self.added * m).lu();
        let phi = lu.solve(&self.phi)?;
        let added = lu.solve(&self.added)?;
        let lu_t = (Matrix3::identity() + m * self.added).lu();
        let back = self.phi.transpose() * lu_t.solve(&(m * self.phi))?;
        Some(Self {
            phi,
            added: symmetrise(&added),
            information: symmetrise(&(back + self.information)),
        })
    }

    /// This transfer followed by `next` (the associative composition).
    pub fn then(&self, next: &EdgeTransfer) -> Option<Self> {
        let lu = (Matrix3::identity() + self.added * next.information).lu();
        let lu_t = (Matrix3::identity() + next.information * self.added).lu();
        let phi = next.phi * lu.solve(&self.phi)?;
        let added = next.phi * lu.solve(&self.added)? * next.phi.transpose() + next.added;
        let back = self.phi.transpose() * lu_t.solve(&(next.information * self.phi))?;
        Some(Self {
            phi,
            added: symmetrise(&added),
            information: symmetrise(&(back + self.information)),
        })
    }

    /// Applies the transfer to a start covariance: `Φ (I + Σ₀ J)⁻¹ Σ₀ Φᵀ + W`.
    pub fn apply(&self, cov: &Matrix3<f64>) -> Option<Matrix3<f64>> {
        // I + Σ₀J has eigenvalues ≥ 1 (it is similar to I + Σ₀^½ J Σ₀^½), so the closed
        // form 3×3 inverse is as accurate here as a pivoted LU, at a fraction of its cost:
        // this runs once per label an exact search creates.
        let posterior = (Matrix3::identity() + cov * self.information).try_inverse()? * cov;
        Some(symmetrise(
            &(self.phi * posterior * self.phi.transpose() + self.added),
        ))
    }

    /// The Belief Roadmap's 6×6 matrix of the same map: `[B; C] = T [Σ₀; I]` gives the
    /// result as `B C⁻¹`. For inspection and cross-checks; [`EdgeTransfer::apply`] is the
    /// numerically sound way to use it.
    pub fn brm_matrix(&self) -> Option<Matrix6<f64>> {
        let phi_inv_t = self.phi.try_inverse()?.transpose();
        let mut t = Matrix6::zeros();
        t.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(self.phi + self.added * phi_inv_t * self.information));
        t.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(self.added * phi_inv_t));
        t.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(phi_inv_t * self.information));
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&phi_inv_t);
        Some(t)
    }
}

/// Propagation by edge transfers: maximum-likelihood observations only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferEstimator {
    /// Motion and sensor noise.
    pub models: Models,
}

impl TransferEstimator {
    /// A transfer estimator, after validating the models.
    pub fn new(models: Models) -> Result<Self, EkfError> {
        models.validate()?;
        Ok(Self { models })
    }

    /// The per-step factors of `drive`'s straight part, in order: the prediction `(F, R)`
    /// (the same for every step, since heading and length are) and, per step, the
    /// information `Σ Hᵀ Q⁻¹ H` of the landmarks observed after it (zero when none).
    pub fn step_factors(
        &self,
        drive: &EdgeDrive,
    ) -> (Matrix3<f64>, Matrix3<f64>, Vec<Matrix3<f64>>) {
        let control = drive.straight_control();
        let q = self.models.sensor.covariance();
        let q_inv = nalgebra::Matrix2::new(1.0 / q[(0, 0)], 0.0, 0.0, 1.0 / q[(1, 1)]);
        let start = Vector3::new(drive.from.x, drive.from.y, drive.heading);
        let (f, _) = motion_jacobians(&start, &control);
        let r = process_noise(&start, &control, &self.models.motion);
        let information = drive
            .observed
            .iter()
            .enumerate()
            .map(|(i, landmarks)| {
                let p = drive.step_position(i);
                let pose = Vector3::new(p.x, p.y, drive.heading);
                landmarks
                    .iter()
                    .filter_map(|l| observation_jacobian(&pose, l))
                    .map(|h| h.transpose() * q_inv * h)
                    .sum()
            })
            .collect();
        (f, r, information)
    }

    /// Builds the transfer of `drive`'s straight part.
    pub fn transfer(&self, drive: &EdgeDrive) -> Result<EdgeTransfer, EkfError> {
        let (f, r, information) = self.step_factors(drive);
        let mut total = EdgeTransfer::identity();
        for m in &information {
            total = total.then_predict(&f, &r);
            if m.iter().any(|v| *v != 0.0) {
                total = total.then_update(m).ok_or_else(|| {
                    EkfError::NotSupported(format!(
                        "edge ({}, {}) → ({}, {}): singular transfer update",
                        drive.from.x, drive.from.y, drive.to.x, drive.to.y
                    ))
                })?;
            }
        }
        Ok(total)
    }
}

impl Estimator for TransferEstimator {
    type Edge = EdgeTransfer;

    fn prepare(&self, drive: &EdgeDrive) -> Result<EdgeTransfer, EkfError> {
        self.transfer(drive)
    }

    fn propagate(&self, belief: &Belief, drive: &EdgeDrive, edge: &EdgeTransfer) -> Belief {
        let mut cov = belief.cov;
        if let Some(turn) = drive.turn_from(belief.mean.z) {
            cov += process_noise(&belief.mean, &turn, &self.models.motion);
        }
        match edge.apply(&cov) {
            Some(cov) => Belief::new(drive.end_pose(), cov),
            // (I + Σ₀ J) is singular only for an indefinite Σ₀; the step-by-step filter
            // then gives the answer the slow way rather than a wrong one.
            None => self.propagate_unprepared(belief, drive),
        }
    }

    /// The step-by-step EKF under maximum-likelihood readings: the same map the transfer
    /// composes, one step at a time.
    fn propagate_unprepared(&self, belief: &Belief, drive: &EdgeDrive) -> Belief {
        StepEkf {
            models: self.models,
            observations: crate::Observations::MaximumLikelihood,
        }
        .propagate(belief, drive, &())
    }

    fn name(&self) -> &'static str {
        "transfer"
    }

    fn turn_noise(&self, heading: f64, drive: &EdgeDrive) -> Option<Matrix3<f64>> {
        Some(crate::estimator::additive_turn_noise(
            &self.models,
            heading,
            drive,
        ))
    }
}
