//! What is executed: the start belief and the navigation legs of a plan, as plain data.
//!
//! A plan file (plan.json) is read elsewhere and turned into a [`Mission`]; tests build
//! missions by hand.

use nalgebra::{Matrix3, Point2};
use tmpnav_ekf::Belief;

/// A node of a motion plan: a position the controller steers to, and optionally the
/// covariance the planner predicted there (for pictures and comparisons).
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedNode {
    /// The node's position (m).
    pub position: Point2<f64>,
    /// The planned posterior covariance at the node, if the plan carries it.
    pub covariance: Option<Matrix3<f64>>,
}

impl PlannedNode {
    /// A node without a planned covariance.
    pub fn at(x: f64, y: f64) -> Self {
        Self {
            position: Point2::new(x, y),
            covariance: None,
        }
    }
}

/// One navigation action of the task plan and its motion plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// The grounded action as the plan prints it, e.g. `(goto_region s c4)`.
    pub action: String,
    /// The region the action must reach (a region name of the scenario).
    pub goal_region: String,
    /// The motion plan's nodes in order. `nodes[0]` is where the motion plan starts (the
    /// previous leg's last node, or the start pose); every later node is a waypoint.
    pub nodes: Vec<PlannedNode>,
}

/// A plan to execute: the belief the robot starts with and its legs in execution order.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The start belief: the true start pose is drawn from it, and the filter starts
    /// from it.
    pub start: Belief,
    /// The navigation legs in execution order.
    pub legs: Vec<Leg>,
}

impl Mission {
    /// Every node position of every leg, in order, without repeating a leg's start node
    /// when it equals the previous leg's end: the planned path as one polyline.
    pub fn planned_path(&self) -> Vec<Point2<f64>> {
        let mut path: Vec<Point2<f64>> = Vec::new();
        for node in self.legs.iter().flat_map(|l| &l.nodes) {
            if path.last() != Some(&node.position) {
                path.push(node.position);
            }
        }
        path
    }

    /// The last node of the last leg: where the plan says the robot ends.
    pub fn planned_end(&self) -> Option<Point2<f64>> {
        self.legs
            .iter()
            .rev()
            .find_map(|l| l.nodes.last())
            .map(|n| n.position)
    }
}
