//! The scenario file as written (serde types). Every struct refuses unknown fields; defaults
//! come from [`crate::defaults`]. [`crate::Scenario::from_spec`] validates a spec.

use crate::defaults as d;
use serde::{Deserialize, Serialize};

/// A scenario file (DESIGN.md §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Display name; defaults to the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// World rectangle; required unless `occupancy_map` is given (then the map's extent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<BoundsSpec>,
    /// Walls as polylines of `[x, y]` points.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<Vec<[f64; 2]>>,
    /// Solid obstacles as simple polygons of `[x, y]` points (their inside is not free).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Vec<[f64; 2]>>,
    /// A ROS map_server YAML file, relative to the scenario file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occupancy_map: Option<String>,
    /// Named regions (the PDDL objects).
    pub regions: Vec<RegionSpec>,
    /// Landmarks for the range-bearing sensor.
    #[serde(default)]
    pub landmarks: Vec<LandmarkSpec>,
    /// Robot disc and odometry noise.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Landmark sensor.
    #[serde(default)]
    pub sensor: SensorSpec,
    /// Start belief.
    pub start: StartSpec,
    /// Roadmap and search parameters.
    #[serde(default)]
    pub planner: PlannerSpec,
}

/// World rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsSpec {
    /// Lower-left corner `[x, y]`.
    pub min: [f64; 2],
    /// Upper-right corner `[x, y]`.
    pub max: [f64; 2],
}

/// What a region is for (mirrors the PDDL types).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RegionKind {
    /// Where the robot starts.
    Start,
    /// An office cubicle.
    Cubicle,
    /// The lift.
    Lift,
    /// An object location.
    Object,
    /// A delivery goal.
    Goal,
}

impl RegionKind {
    /// The word used in the scenario file.
    pub fn as_str(self) -> &'static str {
        match self {
            RegionKind::Start => "start",
            RegionKind::Cubicle => "cubicle",
            RegionKind::Lift => "lift",
            RegionKind::Object => "object",
            RegionKind::Goal => "goal",
        }
    }
}

/// A named region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Name as in the PDDL problem (e.g. `c4`).
    pub name: String,
    /// Kind of region.
    pub kind: RegionKind,
    /// Simple polygon, at least three `[x, y]` points, either orientation.
    pub polygon: Vec<[f64; 2]>,
}

/// A landmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkSpec {
    /// Identifier (known data association).
    pub id: u32,
    /// Position `[x, y]`.
    pub position: [f64; 2],
    /// Text for pictures; defaults to the id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// Robot disc and odometry noise (Thrun et al. §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Disc radius (m).
    #[serde(default = "robot_radius")]
    pub radius: f64,
    /// α1.
    #[serde(default = "alpha1")]
    pub alpha1: f64,
    /// α2.
    #[serde(default = "alpha2")]
    pub alpha2: f64,
    /// α3.
    #[serde(default = "alpha3")]
    pub alpha3: f64,
    /// α4.
    #[serde(default = "alpha4")]
    pub alpha4: f64,
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec {
            radius: d::ROBOT_RADIUS,
            alpha1: d::ALPHA1,
            alpha2: d::ALPHA2,
            alpha3: d::ALPHA3,
            alpha4: d::ALPHA4,
        }
    }
}

/// Range-bearing landmark sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Maximum range (m).
    #[serde(default = "sensor_range")]
    pub range: f64,
    /// σ_r (m).
    #[serde(default = "sigma_range")]
    pub sigma_range: f64,
    /// σ_φ (rad).
    #[serde(default = "sigma_bearing")]
    pub sigma_bearing: f64,
    /// Whether walls hide landmarks.
    #[serde(default = "line_of_sight")]
    pub line_of_sight: bool,
}

impl Default for SensorSpec {
    fn default() -> Self {
        SensorSpec {
            range: d::SENSOR_RANGE,
            sigma_range: d::SIGMA_RANGE,
            sigma_bearing: d::SIGMA_BEARING,
            line_of_sight: d::LINE_OF_SIGHT,
        }
    }
}

/// Start belief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Mean pose `[x, y, θ]` (m, m, rad).
    pub mean: [f64; 3],
    /// 3×3 covariance, row by row.
    #[serde(default = "start_covariance")]
    pub covariance: [[f64; 3]; 3],
}

/// When the EKF applies observations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdateAt {
    /// On reaching a roadmap node (the paper).
    #[default]
    Nodes,
    /// After every odometry step.
    Steps,
}

/// Which observations the planner assumes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Observations {
    /// Maximum-likelihood observations: the mean follows the nominal path.
    #[default]
    Ml,
    /// Nominal observations corrupted with noise (seeded), as in the paper.
    Sampled,
}

/// Roadmap and search parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// Samples per m² of free space.
    #[serde(default = "density")]
    pub density: f64,
    /// Pose instantiations per region.
    #[serde(default = "instantiations")]
    pub instantiations: usize,
    /// Neighbours per node (exclusive with `radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<usize>,
    /// Connection radius in metres (exclusive with `k`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Length of one odometry step (m).
    #[serde(default = "step_length")]
    pub step_length: f64,
    /// Bound on trace(Σ) at the goal.
    #[serde(default = "eta")]
    pub eta: f64,
    /// When observations are applied.
    #[serde(default)]
    pub update_at: UpdateAt,
    /// Which observations the planner assumes.
    #[serde(default)]
    pub observations: Observations,
    /// Seed of sampling and of sampled observations.
    #[serde(default = "seed")]
    pub seed: u64,
    /// Margin (m) beyond the robot radius that roadmap nodes and edges keep from walls.
    #[serde(default = "clearance")]
    pub clearance: f64,
    /// Least distance (m) from a region's boundary to its pose instantiations.
    #[serde(default = "goal_margin")]
    pub goal_margin: f64,
    /// Bound on the collision-risk sum of each motion plan; absent: the configuration's
    /// default (see `Planner::collision_probability`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision_probability: Option<f64>,
    /// Factor (≥ 1) on the covariances the collision-risk model reads.
    #[serde(default = "risk_inflation")]
    pub risk_inflation: f64,
    /// Gaps up to this wide (m) get passage nodes; 0: uniform samples only.
    #[serde(default = "passage_width")]
    pub passage_width: f64,
}

impl Default for PlannerSpec {
    fn default() -> Self {
        PlannerSpec {
            density: d::DENSITY,
            instantiations: d::INSTANTIATIONS,
            k: None,
            radius: None,
            step_length: d::STEP_LENGTH,
            eta: d::ETA,
            update_at: UpdateAt::default(),
            observations: Observations::default(),
            seed: d::SEED,
            clearance: d::CLEARANCE,
            goal_margin: d::GOAL_MARGIN,
            collision_probability: None,
            risk_inflation: d::RISK_INFLATION,
            passage_width: d::PASSAGE_WIDTH,
        }
    }
}

fn risk_inflation() -> f64 {
    d::RISK_INFLATION
}
fn passage_width() -> f64 {
    d::PASSAGE_WIDTH
}
fn robot_radius() -> f64 {
    d::ROBOT_RADIUS
}
fn alpha1() -> f64 {
    d::ALPHA1
}
fn alpha2() -> f64 {
    d::ALPHA2
}
fn alpha3() -> f64 {
    d::ALPHA3
}
fn alpha4() -> f64 {
    d::ALPHA4
}
fn sensor_range() -> f64 {
    d::SENSOR_RANGE
}
fn sigma_range() -> f64 {
    d::SIGMA_RANGE
}
fn sigma_bearing() -> f64 {
    d::SIGMA_BEARING
}
fn line_of_sight() -> bool {
    d::LINE_OF_SIGHT
}
/// The default start covariance as a matrix, row by row.
pub fn start_covariance() -> [[f64; 3]; 3] {
    let [a, b, c] = d::START_COVARIANCE_DIAGONAL;
    [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]
}
fn density() -> f64 {
    d::DENSITY
}
fn instantiations() -> usize {
    d::INSTANTIATIONS
}
fn step_length() -> f64 {
    d::STEP_LENGTH
}
fn eta() -> f64 {
    d::ETA
}
fn seed() -> u64 {
    d::SEED
}
fn clearance() -> f64 {
    d::CLEARANCE
}
fn goal_margin() -> f64 {
    d::GOAL_MARGIN
}
