//! Estimation for tmpnav: the robot's motion and sensor models and the filters that
//! propagate a Gaussian belief along roadmap edges.
//!
//! Owns: the odometry motion model of Thrun, Burgard and Fox (*Probabilistic Robotics*
//! §5.4) and the range-bearing observation model, with their Jacobians ([`models`]); the
//! EKF prediction and Joseph-form update ([`filter`]); how an edge is driven (one turn in
//! place, then equal straight steps) and which landmarks are observed on the way
//! ([`drive`]); and the [`Estimator`] trait with two implementations, the step-by-step
//! [`StepEkf`] and the Belief Roadmap's one-step edge transfer [`TransferEstimator`]
//! (Prentice & Roy, IJRR 2009). It knows nothing of maps or roadmaps: callers describe an
//! edge by its end points and the landmarks visible along it.

pub mod angle;
pub mod drive;
pub mod estimator;
pub mod filter;
pub mod models;
pub mod transfer;

pub use angle::wrap_angle;
pub use drive::{EdgeDrive, LandmarkVisibility, Observations, UpdateAt, VisibleWithinRange};
pub use estimator::{Estimator, StepEkf};
pub use filter::{Belief, predict, symmetrise, update_joseph, update_stacked};
pub use models::{Control, Models, MotionNoise, SensorNoise};
pub use transfer::{EdgeTransfer, TransferEstimator};

/// Errors raised when a model or an edge cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EkfError {
    /// A noise parameter or step length is negative, zero where it must not be, or not finite.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name as in the scenario file.
        name: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// An edge whose two end points coincide has no heading to drive along.
    #[error("zero-length edge at ({x}, {y})")]
    ZeroLengthEdge {
        /// x of the coincident end points.
        x: f64,
        /// y of the coincident end points.
        y: f64,
    },
    /// A combination the requested estimator does not implement.
    #[error("not supported: {0}")]
    NotSupported(String),
}
