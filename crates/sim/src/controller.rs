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
//! * **step** k of n (k = 0…n−1, r = n − k steps remaining): heading correction
//!   `δrot1 = clamp(wrap(atan2(b − p̂) − θ̂), ±max_steer)` (skipped below the same ε),
//!   then `δtrans = ‖b − p̂‖ / r`, `δrot2 = 0`. Spreading the estimated remaining distance
//!   over the remaining steps makes the estimate arrive at b on the last step; an estimate
//!   that has overshot b (correction beyond ±π/2) does not drive back but stops for the
//!   remaining steps of that edge, as a real waypoint follower declares a waypoint passed.
//!
//! Errors of the estimate therefore become errors of the true path: the true robot ends
//! each edge where the *estimate* thinks b is, offset by the estimation error.

use nalgebra::Point2;
use tmpnav_ekf::{Belief, Control, drive::TURN_EPSILON, wrap_angle};

/// Steering limits of the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointController {
    /// Largest heading correction applied within one straight step (rad).
    pub max_steer: f64,
}

impl Default for WaypointController {
    fn default() -> Self {
        Self {
            max_steer: std::f64::consts::FRAC_PI_4,
        }
    }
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

impl WaypointController {
    /// The turn in place that starts an edge towards `target`, or `None` when already
    /// aligned (or on the target).
    pub fn turn(&self, estimate: &Belief, target: &Point2<f64>) -> Option<Control> {
        let (error, _) = bearing_error(estimate, target)?;
        (error.abs() > TURN_EPSILON).then(|| Control::turn(error))
    }

    /// The control of one straight step towards `target` with `remaining` steps (≥ 1) of
    /// the edge left, this one included; `None` when there is nothing to drive.
    pub fn step(
        &self,
        estimate: &Belief,
        target: &Point2<f64>,
        remaining: usize,
    ) -> Option<Control> {
        let (error, distance) = bearing_error(estimate, target)?;
        if error.abs() > std::f64::consts::FRAC_PI_2 {
            return None; // passed the waypoint
        }
        let steer = if error.abs() > TURN_EPSILON {
            error.clamp(-self.max_steer, self.max_steer)
        } else {
            0.0
        };
        Some(Control {
            rot1: steer,
            trans: distance / remaining.max(1) as f64,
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
        let target = Point2::new(0.0, 3.0);
        let turn = c.turn(&at(0.0, 0.0, 0.0), &target).unwrap();
        assert!((turn.rot1 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(
            c.turn(&at(0.0, 0.0, std::f64::consts::FRAC_PI_2), &target)
                .is_none()
        );
        let step = c
            .step(&at(0.0, 0.0, std::f64::consts::FRAC_PI_2), &target, 3)
            .unwrap();
        assert_eq!(step, Control::straight(1.0));
    }

    #[test]
    fn corrects_heading_within_limits_and_stops_past_the_waypoint() {
        let c = WaypointController { max_steer: 0.1 };
        // Estimate 1 m to the right of the line to (4, 0), heading along x: steer left.
        let step = c
            .step(&at(0.0, -1.0, 0.0), &Point2::new(4.0, 0.0), 2)
            .unwrap();
        assert!((step.rot1 - 0.1).abs() < 1e-15);
        assert!((step.trans - 17f64.sqrt() / 2.0).abs() < 1e-12);
        assert!(
            c.step(&at(5.0, 0.0, 0.0), &Point2::new(4.0, 0.0), 1)
                .is_none()
        );
        assert!(
            c.step(&at(4.0, 0.0, 0.0), &Point2::new(4.0, 0.0), 1)
                .is_none()
        );
    }
}
