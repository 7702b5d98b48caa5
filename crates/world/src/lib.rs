//! The scenario model of tmpnav: world bounds, walls (polylines or a traced ROS occupancy
//! map), named regions, landmarks, the robot and sensor noise models, the start belief and
//! the planner parameters; plus the geometric queries planners ask of a map (is the robot
//! disc free, may it sweep along a segment, which landmarks are visible, how much free space
//! there is). Positions are `nalgebra` `f64` points; parry's glam types stay inside.
//!
//! Every default of the file format is in [`defaults`]; every error names its field path.

pub mod defaults;
mod error;
pub mod geometry;
pub mod occupancy;
mod scenario;
pub mod spec;
mod world;

pub use error::ScenarioError;
pub use geometry::{Point, Rect};
pub use occupancy::OccupancyGrid;
pub use scenario::{
    Connection, Landmark, Planner, Region, Robot, Scenario, Sensor, Start, parse_spec, wrap_angle,
};
pub use spec::{Observations, RegionKind, ScenarioSpec, UpdateAt};
pub use world::{WallSegment, World};
