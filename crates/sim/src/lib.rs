//! Monte Carlo execution of a tmpnav plan: what a plan is worth before a robot drives it.
//!
//! Owns: a simulated robot whose true pose is driven by the planned controls corrupted by
//! the odometry noise of DESIGN.md §4, a simulated range-bearing sensor, the EKF of
//! `tmpnav-ekf` estimating the pose from both, and a waypoint-following
//! [`controller`] that steers on the estimate (so uncertainty has consequences); the
//! outcome of each run (goal regions reached, collisions, cubicle entries through the
//! door, final error, NEES at each node) and their aggregate over many runs, executed in
//! parallel and deterministic for a master seed whatever the thread count; and the
//! success a plan is predicted to have before it runs ([`predict`]: the LQG-MP a priori
//! distribution of the true state under the controller and the filter).
//!
//! It executes plans as plain data ([`Mission`]: the start belief and, per navigation
//! action, the goal region and the nodes of its motion plan); [`plan_file`] reads one out
//! of the `plan.json` that `tmpnav plan` writes. It uses `tmpnav-world` for geometry and `tmpnav-ekf` for the models
//! and the filter; it writes no second filter.

pub mod controller;
pub mod mission;
pub mod plan_file;
pub mod predict;
pub mod report;
pub mod run;
pub mod stats;

pub use controller::{DEFAULT_ARRIVAL_TOLERANCE, Reacquire, WaypointController};
pub use mission::{Leg, Mission, PlannedNode};
pub use plan_file::{PlanFile, PlanFileError, parse_plan_json, read_plan_file};
pub use predict::{Prediction, predict};
pub use report::{
    ComparisonRow, MonteCarlo, RegionRate, Report, Summary, compare_plans, comparison_line,
};
pub use run::{
    CollisionEvent, LegRecord, NodeRecord, RunRecord, SimOptions, Simulator, TrueNoise,
    scenario_models,
};

/// Why a mission cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The mission has no navigation leg.
    #[error("the plan has no navigation action to execute")]
    NoLegs,
    /// A leg has no node at all.
    #[error("leg {leg}: its motion plan has no node")]
    EmptyLeg {
        /// Index of the leg.
        leg: usize,
    },
    /// A node position is not finite.
    #[error("leg {leg}, node {node}: position is not finite")]
    NonFiniteNode {
        /// Index of the leg.
        leg: usize,
        /// Index of the node in the leg.
        node: usize,
    },
    /// A leg's goal region is not in the scenario.
    #[error("leg {leg}: goal region `{region}` is not in the scenario")]
    UnknownRegion {
        /// Index of the leg.
        leg: usize,
        /// The name the plan gives.
        region: String,
    },
    /// Zero runs were asked for.
    #[error("the number of runs must be at least 1")]
    NoRuns,
    /// The worker pool could not be created.
    #[error("cannot start worker threads: {0}")]
    Threads(String),
    /// A model parameter or the step length is invalid.
    #[error(transparent)]
    Model(#[from] tmpnav_ekf::EkfError),
}
