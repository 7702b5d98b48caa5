//! Every default of the scenario format, in one place.
//!
//! [`DEFAULTS`] is the table the README's scenario section reproduces; the constants are the
//! values the deserializer fills in. A test checks that the table and the constants agree.

/// Robot disc radius (m): a TurtleBot 2 is 0.354 m across.
pub const ROBOT_RADIUS: f64 = 0.2;
/// Odometry noise α1 (rotation noise from rotation, rad²/rad²).
pub const ALPHA1: f64 = 0.002;
/// Odometry noise α2 (rotation noise from translation, rad²/m²).
pub const ALPHA2: f64 = 0.0005;
/// Odometry noise α3 (translation noise from translation, m²/m²).
pub const ALPHA3: f64 = 0.01;
/// Odometry noise α4 (translation noise from rotation, m²/rad²).
pub const ALPHA4: f64 = 0.0005;
/// Sensor range (m).
pub const SENSOR_RANGE: f64 = 5.0;
/// Range noise standard deviation σ_r (m).
pub const SIGMA_RANGE: f64 = 0.1;
/// Bearing noise standard deviation σ_φ (rad), about 3°.
pub const SIGMA_BEARING: f64 = 0.05;
/// Whether walls hide landmarks.
pub const LINE_OF_SIGHT: bool = true;
/// Start covariance diagonal (m², m², rad²): 10 cm and about 3° standard deviation.
pub const START_COVARIANCE_DIAGONAL: [f64; 3] = [0.01, 0.01, 0.0025];
/// Roadmap density d: samples per m² of free space (the paper's recommended 1.5).
pub const DENSITY: f64 = 1.5;
/// Pose instantiations p per region.
pub const INSTANTIATIONS: usize = 5;
/// Neighbours k per roadmap node when neither `k` nor `radius` is given.
pub const NEIGHBOURS_K: usize = 10;
/// Length of one straight odometry step along an edge (m).
pub const STEP_LENGTH: f64 = 0.5;
/// Bound η on trace(Σ) at the goal node (the paper's 1 for 2 m doors).
pub const ETA: f64 = 1.0;
/// Seed of roadmap sampling and of sampled observations.
pub const SEED: u64 = 1;
/// Extra margin (m) that planning keeps from walls beyond the robot radius.
pub const CLEARANCE: f64 = 0.0;
/// Least distance (m) from a region's boundary to its pose instantiations: a goal pose on
/// the boundary is missed by half of the robot's arrivals whatever its filter does.
pub const GOAL_MARGIN: f64 = 0.5;
/// `planner.risk_inflation` when absent: the collision-risk model reads the filter's own
/// covariances.
pub const RISK_INFLATION: f64 = 1.0;
/// `planner.passage_width` when absent (m): 0, uniform samples only (the paper's roadmap).
pub const PASSAGE_WIDTH: f64 = 0.0;
/// Map `mode` of a ROS map_server YAML when absent.
pub const MAP_MODE: &str = "trinary";
/// Map `negate` when absent.
pub const MAP_NEGATE: bool = false;
/// Map `occupied_thresh` when absent (map_server's documented default).
pub const MAP_OCCUPIED_THRESH: f64 = 0.65;
/// Map `free_thresh` when absent (map_server's documented default).
pub const MAP_FREE_THRESH: f64 = 0.196;

/// Validation limits (not defaults, but fixed choices a user meets as errors).
pub mod limits {
    /// Largest accepted density (samples per m²): beyond this a roadmap of an office floor
    /// has hundreds of thousands of nodes, which is a typo rather than a request.
    pub const MAX_DENSITY: f64 = 50.0;
    /// Largest accepted `instantiations`.
    pub const MAX_INSTANTIATIONS: usize = 1000;
    /// Largest accepted `k`.
    pub const MAX_NEIGHBOURS: usize = 200;
    /// Largest accepted world side (m).
    pub const MAX_WORLD_SIDE: f64 = 10_000.0;
    /// Shortest accepted `step_length` (m): an edge is driven in ⌈L / step⌉ steps, so a
    /// step of 1e-300 m asked for more steps than memory holds (it used to panic with
    /// "capacity overflow").
    pub const MIN_STEP_LENGTH: f64 = 0.01;
    /// Largest accepted connection `radius` (m): with the density cap, a larger radius
    /// connects nearly every pair of a floor's nodes (billions of swept-disc checks).
    pub const MAX_RADIUS: f64 = 100.0;
    /// Largest accepted `planner.passage_width` (m): passages are doors and narrow
    /// corridors; a wider "passage" would put bridge-test nodes across whole rooms.
    pub const MAX_PASSAGE_WIDTH: f64 = 10.0;
    /// Largest `planner.risk_inflation`: beyond it every step near a wall is certain
    /// collision anyway.
    pub const MAX_RISK_INFLATION: f64 = 1000.0;
    /// Smallest clearance between a landmark and a wall (m): a landmark on a wall line would
    /// make line-of-sight tests depend on rounding.
    pub const LANDMARK_WALL_CLEARANCE: f64 = 0.01;
    /// Relative tolerance for the symmetry of the start covariance.
    pub const COVARIANCE_SYMMETRY_TOLERANCE: f64 = 1e-9;
    /// Cell size (m) of the grid that estimates the free area.
    pub const FREE_AREA_CELL: f64 = 0.05;
}

/// One row of the defaults table: field path, default value, meaning.
#[derive(Debug, Clone, Copy)]
pub struct DefaultRow {
    /// Field path in the scenario JSON.
    pub field: &'static str,
    /// The default, as it would be written in JSON.
    pub value: &'static str,
    /// What the field means.
    pub meaning: &'static str,
}

/// The defaults table (the README's scenario section shows the same rows).
pub const DEFAULTS: &[DefaultRow] = &[
    row("robot.radius", "0.2", "robot disc radius (m)"),
    row("robot.alpha1", "0.002", "rotation noise from rotation"),
    row("robot.alpha2", "0.0005", "rotation noise from translation"),
    row("robot.alpha3", "0.01", "translation noise from translation"),
    row("robot.alpha4", "0.0005", "translation noise from rotation"),
    row("sensor.range", "5.0", "range of the landmark sensor (m)"),
    row("sensor.sigma_range", "0.1", "range noise σ_r (m)"),
    row("sensor.sigma_bearing", "0.05", "bearing noise σ_φ (rad)"),
    row("sensor.line_of_sight", "true", "walls hide landmarks"),
    row(
        "start.covariance",
        "[[0.01,0,0],[0,0.01,0],[0,0,0.0025]]",
        "start covariance (m², rad²)",
    ),
    row(
        "planner.density",
        "1.5",
        "roadmap samples per m² of free space",
    ),
    row("planner.instantiations", "5", "pose samples per region"),
    row(
        "planner.k",
        "10",
        "neighbours per node (when `radius` is absent)",
    ),
    row(
        "planner.radius",
        "none",
        "connection radius (m), instead of `k`",
    ),
    row(
        "planner.step_length",
        "0.5",
        "odometry step along an edge (m)",
    ),
    row("planner.eta", "1.0", "bound on trace(Σ) at the goal"),
    row(
        "planner.update_at",
        "\"nodes\"",
        "EKF update at roadmap nodes or every step",
    ),
    row(
        "planner.observations",
        "\"ml\"",
        "maximum-likelihood or sampled observations",
    ),
    row(
        "planner.seed",
        "1",
        "seed of sampling and sampled observations",
    ),
    row(
        "planner.goal_margin",
        "0.5",
        "least distance from a region's boundary to its instantiations (m)",
    ),
    row(
        "planner.collision_probability",
        "none",
        "bound on each motion's collision-risk sum, in (0, 1]; none: off (under a bound the exact search with epsilon > 0 may find no plan where one exists)",
    ),
    row(
        "planner.risk_inflation",
        "1.0",
        "factor in [1, 1000] on the covariances the collision-risk model reads; 1: the filter's own",
    ),
    row(
        "planner.passage_width",
        "0.0",
        "gaps up to this wide (m) get passage nodes (door centres, corridor axes); 0: uniform samples only",
    ),
    row("landmarks[i].label", "the id", "text shown in pictures"),
    row(
        "bounds",
        "the map's extent",
        "only when `occupancy_map` is given",
    ),
    row("map yaml: mode", "trinary", "only trinary is supported"),
    row("map yaml: negate", "0", "1 inverts the image"),
    row(
        "map yaml: occupied_thresh",
        "0.65",
        "occupancy above which a cell is occupied",
    ),
    row(
        "map yaml: free_thresh",
        "0.196",
        "occupancy below which a cell is free",
    ),
];

const fn row(field: &'static str, value: &'static str, meaning: &'static str) -> DefaultRow {
    DefaultRow {
        field,
        value,
        meaning,
    }
}
