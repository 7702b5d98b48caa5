//! The probabilistic roadmap of tmpnav and its belief-space searches.
//!
//! Owns: sampling roadmap nodes with a density per m² of free space, pose instantiations
//! inside regions and passage nodes at door centres and corridor axes ([`sampling`]),
//! connecting them by k nearest or radius with collision-checked edges that cross doors
//! near their centres, describing each directed edge as the filters drive it, and
//! preparing the per-edge estimator data ([`Prepared`], e.g. the Belief Roadmap transfer);
//! the searches from a start belief to every instantiation of every region at once
//! ([`search`]): the paper's breadth-first search, an exact label-correcting search over
//! non-dominated (cost, Σ) labels, and Dijkstra for path length; the motion costs of the
//! paper's configurations ([`cost`]); and a bound of the collision risk of driving an edge
//! with an uncertain position ([`risk`]), which the searches can constrain.
//!
//! The geometry comes through the [`Space`] trait, implemented for
//! [`tmpnav_world::Scenario`] ([`scenario`]) and for a simple [`OpenField`] used by tests.
//! Searches are generic over an [`tmpnav_ekf::Estimator`] and a [`cost::MotionCost`].

mod connect;
pub mod cost;
mod parallel;
mod prepared;
pub mod risk;
pub mod roadmap;
pub mod sampling;
pub mod scenario;
pub mod search;
pub mod space;

pub use cost::{MotionCost, PathLength, Uncertainty, UncertaintyAndDistance};
pub use prepared::{EdgeRisk, Prepared};
pub use risk::RiskModel;
pub use roadmap::{BuildTimings, Connection, Edge, Node, NodeKind, Roadmap, RoadmapConfig};
pub use sampling::{Passage, PassageKind};
pub use search::{
    BfsTree, CostFloors, DEFAULT_EPSILON, ExactOptions, FrontCeiling, MissionOptions, MissionQuery,
    MissionResult, ParetoResult, Query, RegionAnswer, RegionOutcome, SearchResult, SearchStats,
    bfs, bfs_on_tree, exact, exact_with, loewner_le, mission, pareto_with, shortest_length,
};
pub use space::{OpenField, Space};

/// Index of a roadmap node.
pub type NodeId = usize;
/// Index of a directed roadmap edge.
pub type EdgeId = usize;

/// Errors of roadmap construction and search set-up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrmError {
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Field name as in the scenario's `planner` section.
        name: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// Rejection sampling did not find enough collision-free positions.
    #[error("sampling: {0}")]
    Sampling(String),
    /// Some regions have no instantiation connected to the start.
    #[error("regions not reachable from the start on the roadmap: {}", regions.join(", "))]
    Unreachable {
        /// Names of the unreachable regions.
        regions: Vec<String>,
    },
    /// A node index out of range or a start belief far from its node.
    #[error("invalid query: {0}")]
    InvalidQuery(String),
    /// An estimator refused an edge.
    #[error(transparent)]
    Estimator(#[from] tmpnav_ekf::EkfError),
}
