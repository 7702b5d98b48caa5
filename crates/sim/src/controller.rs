//! The waypoint-following controller: it steers on the *estimated* pose, so what the
//! filter believes decides where the true robot goes.
//!
//! The plan drives each edge a→b of its motion plans as DESIGN.md §4 says: one turn in
//! place to the edge's heading, then n = ⌈L / step_length⌉ equal straight steps. The
//! controller keeps that structure and the step count n of the *nominal* edge (so updates
//! at nodes happen where the plan expects them and a noise-free run reproduces the plan's
//! controls exactly), but recomputes every control from the current estimate `(x̂, ŷ, θ̂)`
//! towards the waypoint b:
//!
//! * **turn** at the start of the edge: `δrot1 = wrap(atan2(b − p̂) − θ̂)`, skipped when
//!   below [`TURN_EPSILON`](tmpnav_ekf::drive::TURN_EPSILON);
//! * **step** k of n (k = 0…n−1, r = n − k steps remaining), tracking the edge *line*:
//!   with the estimate at along-track distance s and cross-track offset c from the line
//!   a→b, the step aims at the point `w` of the line `(L − s) / r` further on (where this
//!   step should end; on the last step, b itself): heading correction
//!   `δrot1 = clamp(wrap(atan2(w − p̂) − θ̂), ±max_steer)` (skipped below the same ε),
//!   then `δtrans = ‖w − p̂‖`, `δrot2 = 0`. Every step thus removes the estimated
//!   cross-track error (up to the steering limit), so the robot stays on the line the
//!   planner checked (through the door's centre, not across the jamb towards b), and the
//!   estimate arrives at b on the last step. An estimate at or past b along the line
//!   stops for the remaining steps of that edge, as a real waypoint follower declares a
//!   waypoint passed. The turn that starts an edge faces the first step's aim point.
//!
//! Errors of the estimate therefore become errors of the true path: the true robot
//! follows the line where the *estimate* thinks it is, offset by the estimation error.
//! Intermediate nodes need no separate re-acquisition: the next edge's first step already
//! aims back at its line, which starts at the node.
//!
//! **Re-acquiring a waypoint.** The readings at b move the estimate (by the innovation),
//! so after the update the robot usually finds itself some way from b. Driving the next
//! edge straight from there would execute a different edge than the planner checked for
//! collisions (it cuts the corner the plan went around, typically at a door jamb), and at
//! the goal node it would leave the robot where the *prior* put it, not where the
//! planned *posterior* says. So when the updated estimate is more than
//! [`WaypointController::arrival_tolerance`] from b, the controller first drives back to b
//! (a turn, then ⌈d / step_length⌉ straight steps of the same law). Then the estimate sits
//! on the planned node at every node, and the true pose deviates from the plan by the
//! estimation error alone, which is what the planner's covariance at the node describes.
//! A noise-free run never triggers it, so it still reproduces the plan exactly.

use nalgebra::Point2;
use tmpnav_ekf::{Belief, Control, drive::TURN_EPSILON, wrap_angle};

/// Steering limits of the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointController {
    /// Largest heading correction applied within one straight step (rad).
    pub max_steer: f64,
    /// Distance (m) between the updated estimate and a node beyond which the controller
    /// drives back to the node before going on (see the module documentation);
    /// `f64::INFINITY` never re-acquires.
    pub arrival_tolerance: f64,
}

/// The default [`WaypointController::arrival_tolerance`] (m): well below the robot's
/// radius and the scenarios' sensor noise, well above rounding.
pub const DEFAULT_ARRIVAL_TOLERANCE: f64 = 0.05;

impl Default for WaypointController {
    fn default() -> Self {
        Self {
            max_steer: std::f64::consts::FRAC_PI_4,
            arrival_tolerance: DEFAULT_ARRIVAL_TOLERANCE,
        }
    }
}

/// The point the next step along the edge `from → target` aims at, with `remaining`
/// steps left (see [`WaypointController::step`]); `None` when the estimate is at or past
/// the target along the edge, or the edge has no length.
fn line_aim(
    estimate: &Belief,
    from: &Point2<f64>,
    target: &Point2<f64>,
    remaining: usize,
) -> Option<Point2<f64>> {
    let edge = target - from;
    let length = edge.norm();
    if !length.is_finite() || length <= f64::EPSILON {
        return None;
    }
    let along = edge / length;
    let s = (estimate.position() - from).dot(&along);
    let left = length - s;
    if left <= 1e-9 {
        return None;
    }
    if remaining <= 1 {
        return Some(*target);
    }
    Some(from + along * (s + left / remaining as f64))
}

fn bearing_error(estimate: &Belief, target: &Point2<f64>) -> Option<(f64, f64)> {
    let delta = target - estimate.position();
    let distance = delta.norm();
    if !distance.is_finite() || distance <= f64::EPSILON {
        return None;
    }
    Some((
        wrap_angle(delta.y.atan2(delta.x) - estimate.mean.z),
        distance,
    ))
}

/// How the controller drives back to a node after the node's update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reacquire {
    /// Number of straight steps (each at most the step length).
    pub steps: usize,
    /// Whether the node lies behind the robot (more than 90° off its heading), so the
    /// robot backs up to it instead of turning round, driving there and turning back.
    pub reverse: bool,
}

/// The heading error the robot corrects when it drives forwards, or backwards (then the
/// rear must face the target).
fn facing(error: f64, reverse: bool) -> f64 {
    if reverse {
        wrap_angle(error - std::f64::consts::PI)
    } else {
        error
    }
}

impl WaypointController {
    /// The turn in place that starts the edge `from → target` of `steps` steps: towards
    /// the point its first step aims at ([`WaypointController::track`]), or `None` when
    /// already aligned (or on the target).
    pub fn turn(
        &self,
        estimate: &Belief,
        from: &Point2<f64>,
        target: &Point2<f64>,
        steps: usize,
    ) -> Option<Control> {
        let aim = line_aim(estimate, from, target, steps.max(1))?;
        self.turn_facing(estimate, &aim, false)
    }

    /// The control of one straight step along the edge `from → target` with `remaining`
    /// steps (≥ 1) of it left, this one included; `None` when there is nothing to drive
    /// (the estimate is at or past the target along the edge).
    ///
    /// The step tracks the edge *line*, not the target point: with the estimate at
    /// along-track distance `s` and cross-track offset `c` from the line, it aims at the
    /// point of the line `(L − s) / remaining` further on, i.e. where this step should end,
    /// so each step removes the estimated cross-track error (up to the steering limit)
    /// instead of cutting towards the target, and the robot passes a door where the
    /// planner checked the edge. The last step aims at the target itself. With the
    /// estimate on the line this is the plan's own control.
    pub fn step(
        &self,
        estimate: &Belief,
        from: &Point2<f64>,
        target: &Point2<f64>,
        remaining: usize,
    ) -> Option<Control> {
        let aim = line_aim(estimate, from, target, remaining.max(1))?;
        self.step_facing(estimate, &aim, 1, false)
    }

    /// Whether and how to drive back to the node `target` after its update: `None` when
    /// the estimate is within [`WaypointController::arrival_tolerance`] of it (or the
    /// distance is not finite); otherwise ⌈d / step_length⌉ steps, backwards when the node
    /// is behind.
    pub fn reacquire(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        step_length: f64,
    ) -> Option<Reacquire> {
        let (error, distance) = bearing_error(estimate, target)?;
        if distance <= self.arrival_tolerance {
            return None;
        }
        let steps = (distance / step_length).ceil();
        (steps.is_finite() && steps >= 1.0).then(|| Reacquire {
            steps: steps as usize,
            reverse: error.abs() > std::f64::consts::FRAC_PI_2,
        })
    }

    /// The turn in place before driving back to `target` (its rear towards it when
    /// `reverse`), or `None` when already aligned.
    pub fn reacquire_turn(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        reverse: bool,
    ) -> Option<Control> {
        self.turn_facing(estimate, target, reverse)
    }

    /// One step of the drive back to `target` (backwards when `reverse`: a negative
    /// translation) with `remaining` steps left.
    pub fn reacquire_step(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        remaining: usize,
        reverse: bool,
    ) -> Option<Control> {
        self.step_facing(estimate, target, remaining, reverse)
    }

    fn turn_facing(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        reverse: bool,
    ) -> Option<Control> {
        let (error, _) = bearing_error(estimate, target)?;
        let error = facing(error, reverse);
        (error.abs() > TURN_EPSILON).then(|| Control::turn(error))
    }

    fn step_facing(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        remaining: usize,
        reverse: bool,
    ) -> Option<Control> {
        let (error, distance) = bearing_error(estimate, target)?;
        let error = facing(error, reverse);
        if error.abs() > std::f64::consts::FRAC_PI_2 {
            return None; // passed the waypoint
        }
        let steer = if error.abs() > TURN_EPSILON {
            error.clamp(-self.max_steer, self.max_steer)
        } else {
            0.0
        };
        let trans = distance / remaining.max(1) as f64;
        Some(Control {
            rot1: steer,
            trans: if reverse { -trans } else { trans },
            rot2: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    fn at(x: f64, y: f64, theta: f64) -> Belief {
        Belief::new(Vector3::new(x, y, theta), Matrix3::zeros())
    }

    #[test]
    fn turns_then_spreads_the_distance_over_the_steps() {
        let c = WaypointController::default();
        let from = Point2::new(0.0, 0.0);
        let target = Point2::new(0.0, 3.0);
        let turn = c.turn(&at(0.0, 0.0, 0.0), &from, &target, 3).unwrap();
        assert!((turn.rot1 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(
            c.turn(
                &at(0.0, 0.0, std::f64::consts::FRAC_PI_2),
                &from,
                &target,
                3
            )
            .is_none()
        );
        let step = c
            .step(
                &at(0.0, 0.0, std::f64::consts::FRAC_PI_2),
                &from,
                &target,
                3,
            )
            .unwrap();
        assert!((step.trans - 1.0).abs() < 1e-15 && step.rot1.abs() < 1e-15);
    }

    #[test]
    fn corrects_heading_within_limits_and_stops_past_the_waypoint() {
        let c = WaypointController {
            max_steer: 0.1,
            ..WaypointController::default()
        };
        let from = Point2::new(0.0, 0.0);
        let target = Point2::new(4.0, 0.0);
        // Estimate 1 m to the right of the line (0, 0) → (4, 0), heading along x, two
        // steps left: the step aims at (2, 0), atan2(1, 2) = 0.46 rad, limited to 0.1.
        let step = c.step(&at(0.0, -1.0, 0.0), &from, &target, 2).unwrap();
        assert!((step.rot1 - 0.1).abs() < 1e-15);
        assert!((step.trans - 5f64.sqrt()).abs() < 1e-12);
        assert!(c.step(&at(5.0, 0.0, 0.0), &from, &target, 1).is_none());
        assert!(c.step(&at(4.0, 0.0, 0.0), &from, &target, 1).is_none());
        // Past the target along the line but off it: stopped too.
        assert!(c.step(&at(4.2, 0.3, 0.0), &from, &target, 1).is_none());
    }

    /// The line tracker corrects a cross-track error within a step or two, where aiming at
    /// the far waypoint (the old law) corrects it only over the whole edge.
    #[test]
    fn tracks_the_edge_line_not_the_waypoint() {
        let c = WaypointController::default();
        let (from, target) = (Point2::new(0.0, 0.0), Point2::new(10.0, 0.0));
        // 0.5 m right of the line at x = 2, eight steps left: aim at (3, 0).
        let step = c.step(&at(2.0, -0.5, 0.0), &from, &target, 8).unwrap();
        assert!((step.rot1 - 0.5f64.atan2(1.0)).abs() < 1e-12, "{step:?}");
        let moved = tmpnav_ekf::models::motion(&at(2.0, -0.5, 0.0).mean, &step);
        assert!(
            (moved.x - 3.0).abs() < 1e-12 && moved.y.abs() < 1e-12,
            "{moved}"
        );
        // Aiming at the waypoint would have turned by only atan2(0.5, 8).
        assert!(step.rot1 > 5.0 * 0.5f64.atan2(8.0));
    }

    #[test]
    fn reacquires_a_node_only_beyond_the_tolerance_and_backs_up_to_one_behind() {
        let c = WaypointController::default();
        let node = Point2::new(2.0, 1.0);
        assert_eq!(c.reacquire(&at(2.0, 1.04, 0.0), &node, 0.5), None);
        // 1.2 m away, ahead and to the left of the heading: three steps forwards.
        let ahead = at(2.0, -0.2, 0.0);
        assert_eq!(
            c.reacquire(&ahead, &node, 0.5),
            Some(Reacquire {
                steps: 3,
                reverse: false
            })
        );
        // The node 0.3 m straight behind: one step backwards, no turn.
        let behind = at(2.3, 1.0, 0.0);
        assert_eq!(
            c.reacquire(&behind, &node, 0.5),
            Some(Reacquire {
                steps: 1,
                reverse: true
            })
        );
        assert_eq!(c.reacquire_turn(&behind, &node, true), None);
        let back = c.reacquire_step(&behind, &node, 1, true).unwrap();
        assert!(back.rot1.abs() < 1e-12 && (back.trans + 0.3).abs() < 1e-12);
        let moved = tmpnav_ekf::models::motion(&behind.mean, &back);
        assert!((moved.x - 2.0).abs() < 1e-12 && (moved.y - 1.0).abs() < 1e-12);
        // Behind and to the side: the rear is turned towards the node (here by +45°).
        let turn = c.reacquire_turn(&at(3.0, 2.0, 0.0), &node, true).unwrap();
        assert!((turn.rot1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let never = WaypointController {
            arrival_tolerance: f64::INFINITY,
            ..WaypointController::default()
        };
        assert_eq!(never.reacquire(&at(9.0, 9.0, 0.0), &node, 0.5), None);
    }
}
