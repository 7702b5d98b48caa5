//! Motion costs of a plan on the roadmap, passed to the searches (DESIGN.md §4).
//!
//! A plan's cost is the sum of [`MotionCost::arrival`] over the nodes after its start node
//! (the goal included) plus [`MotionCost::terminal`] at its goal. The exact search needs
//! both terms non-negative and non-decreasing in Σ (Loewner order); `trace` is.

use nalgebra::Point2;
use tmpnav_ekf::Belief;

/// A motion cost, additive over the nodes of a plan.
/// `Sync`: the exact search's history floors price edges on several threads.
pub trait MotionCost: Sync {
    /// Cost of arriving at a node over an edge of `length` (m) with posterior `belief`.
    fn arrival(&self, length: f64, belief: &Belief) -> f64;
    /// Cost added when the plan ends at `goal`, having started at `start`.
    fn terminal(&self, start: &Point2<f64>, goal: &Point2<f64>, belief: &Belief) -> f64;
    /// A lower bound of [`MotionCost::terminal`] over every belief (the exact search
    /// prunes with it); zero is always valid.
    fn terminal_lower_bound(&self, _start: &Point2<f64>, _goal: &Point2<f64>) -> f64 {
        0.0
    }
    /// The part of [`MotionCost::terminal`] that depends on the belief alone, as a lower
    /// bound: for every start, goal and belief,
    /// `terminal(start, goal, b) ≥ terminal_lower_bound(start, goal) + terminal_belief_floor(b)`.
    /// The searches' costs to go are built from it once per roadmap, independently of
    /// the start; zero is always valid.
    fn terminal_belief_floor(&self, _belief: &Belief) -> f64 {
        0.0
    }
    /// Whether [`MotionCost::terminal`] depends on where the plan started (the mission
    /// search compares labels of different leg starts only when it does not).
    fn terminal_depends_on_start(&self) -> bool {
        true
    }
    /// Whether the cost depends on the covariance at all (if not, Dijkstra on the
    /// arrival costs alone is exact).
    fn depends_on_covariance(&self) -> bool;
    /// A short name for reports.
    fn name(&self) -> &'static str;
}

/// Path length (m): the paper's configuration 1.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PathLength;

impl MotionCost for PathLength {
    fn terminal_depends_on_start(&self) -> bool {
        false
    }
    fn arrival(&self, length: f64, _belief: &Belief) -> f64 {
        length
    }
    fn terminal(&self, _start: &Point2<f64>, _goal: &Point2<f64>, _belief: &Belief) -> f64 {
        0.0
    }
    fn depends_on_covariance(&self) -> bool {
        false
    }
    fn name(&self) -> &'static str {
        "length"
    }
}

/// Euclidean distance from start to goal + `c_Σ` + `c_Σg`: the paper's configuration 3.
/// `c_Σ` sums trace(Σ) over the plan's nodes after the start, `c_Σg` is trace(Σ) at the goal.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UncertaintyAndDistance;

impl MotionCost for UncertaintyAndDistance {
    fn arrival(&self, _length: f64, belief: &Belief) -> f64 {
        belief.trace()
    }
    fn terminal(&self, start: &Point2<f64>, goal: &Point2<f64>, belief: &Belief) -> f64 {
        (goal - start).norm() + belief.trace()
    }
    fn terminal_lower_bound(&self, start: &Point2<f64>, goal: &Point2<f64>) -> f64 {
        (goal - start).norm()
    }
    fn terminal_belief_floor(&self, belief: &Belief) -> f64 {
        belief.trace()
    }
    fn depends_on_covariance(&self) -> bool {
        true
    }
    fn name(&self) -> &'static str {
        "distance+c_sigma+c_sigma_g"
    }
}

/// `c_Σ` + `c_Σg`: the paper's configuration 4.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Uncertainty;

impl MotionCost for Uncertainty {
    fn terminal_depends_on_start(&self) -> bool {
        false
    }
    fn arrival(&self, _length: f64, belief: &Belief) -> f64 {
        belief.trace()
    }
    fn terminal(&self, _start: &Point2<f64>, _goal: &Point2<f64>, belief: &Belief) -> f64 {
        belief.trace()
    }
    fn terminal_belief_floor(&self, belief: &Belief) -> f64 {
        belief.trace()
    }
    fn depends_on_covariance(&self) -> bool {
        true
    }
    fn name(&self) -> &'static str {
        "c_sigma+c_sigma_g"
    }
}
