//! The estimator interface the roadmap searches are generic over, and the step-by-step EKF.

use nalgebra::{Matrix3, Point2, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    EkfError,
    drive::{EdgeDrive, Observations},
    filter::{Belief, predict, update_stacked},
    models::{Models, observe, process_noise},
};

/// Propagates a belief along a roadmap edge.
///
/// `prepare` runs at most once per edge (the roadmap prepares edges lazily, when a search
/// first propagates along them) and may precompute anything that does not depend on the
/// incoming belief (the Belief Roadmap's transfer matrix); `propagate` runs once per
/// (belief, edge) during a search. An edge whose `prepare` failed is propagated with
/// `propagate_unprepared`, which must give the same belief the slow way.
pub trait Estimator {
    /// What is precomputed per edge.
    type Edge: Send + Sync;

    /// Precomputes the belief-independent part of driving `drive`.
    fn prepare(&self, drive: &EdgeDrive) -> Result<Self::Edge, EkfError>;

    /// The belief on arrival at `drive.to` when leaving `drive.from` with `belief`.
    fn propagate(&self, belief: &Belief, drive: &EdgeDrive, edge: &Self::Edge) -> Belief;

    /// [`Estimator::propagate`] without the prepared data, for an edge `prepare` refused.
    fn propagate_unprepared(&self, belief: &Belief, drive: &EdgeDrive) -> Belief;

    /// A short name for reports (`ekf`, `transfer`).
    fn name(&self) -> &'static str;

    /// The covariance the turn onto `drive` adds when the robot arrives with `heading`,
    /// if propagation along `drive` is exactly "add that, then a map of the covariance
    /// that does not depend on the arrival heading" (true of a turn in place under
    /// maximum-likelihood readings: its Jacobian is the identity and the mean heading
    /// becomes the edge's). `None` when the estimator cannot promise that; searches then
    /// keep beliefs that arrived with different headings apart.
    fn turn_noise(&self, _heading: f64, _drive: &EdgeDrive) -> Option<Matrix3<f64>> {
        None
    }
}

/// The noise of the turn in place from `heading` onto `drive` (zero when there is none).
pub(crate) fn additive_turn_noise(
    models: &Models,
    heading: f64,
    drive: &EdgeDrive,
) -> Matrix3<f64> {
    drive
        .turn_from(heading)
        .map_or_else(Matrix3::zeros, |turn| {
            let at = Vector3::new(drive.from.x, drive.from.y, heading);
            process_noise(&at, &turn, &models.motion)
        })
}

/// The step-by-step EKF: one prediction per control, one stacked update per step that sees
/// landmarks. Supports both observation modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepEkf {
    /// Motion and sensor noise.
    pub models: Models,
    /// Maximum-likelihood or sampled readings.
    pub observations: Observations,
}

impl StepEkf {
    /// A step-by-step EKF, after validating the models.
    pub fn new(models: Models, observations: Observations) -> Result<Self, EkfError> {
        models.validate()?;
        Ok(Self {
            models,
            observations,
        })
    }
}

/// A standard normal deviate by Box–Muller (two uniforms in (0, 1]); kept here so the
/// filter needs no distribution crate.
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Estimator for StepEkf {
    type Edge = ();

    fn prepare(&self, _drive: &EdgeDrive) -> Result<(), EkfError> {
        Ok(())
    }

    fn propagate(&self, belief: &Belief, drive: &EdgeDrive, _edge: &()) -> Belief {
        let mut rng = match self.observations {
            Observations::MaximumLikelihood => None,
            Observations::Sampled { seed } => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(drive.key);
                Some(rng)
            }
        };
        let mut b = *belief;
        if let Some(turn) = drive.turn_from(b.mean.z) {
            b = predict(&b, &turn, &self.models.motion);
        }
        let straight = drive.straight_control();
        let mut readings: Vec<(Point2<f64>, Vector2<f64>)> = Vec::new();
        for landmarks in &drive.observed {
            b = predict(&b, &straight, &self.models.motion);
            if landmarks.is_empty() {
                continue;
            }
            readings.clear();
            for l in landmarks {
                let mut z = observe(&b.mean, l);
                if let Some(rng) = rng.as_mut() {
                    z.x += self.models.sensor.sigma_range * standard_normal(rng);
                    z.y += self.models.sensor.sigma_bearing * standard_normal(rng);
                }
                readings.push((*l, z));
            }
            b = update_stacked(&b, &readings, &self.models.sensor);
        }
        b
    }

    fn propagate_unprepared(&self, belief: &Belief, drive: &EdgeDrive) -> Belief {
        self.propagate(belief, drive, &())
    }

    fn name(&self) -> &'static str {
        "ekf"
    }

    fn turn_noise(&self, heading: f64, drive: &EdgeDrive) -> Option<Matrix3<f64>> {
        // With sampled readings the mean after the edge depends on the covariance through
        // the gain, so arrivals are not interchangeable after the turn.
        (self.observations == Observations::MaximumLikelihood)
            .then(|| additive_turn_noise(&self.models, heading, drive))
    }
}
