//! How an edge is driven and what is observed on the way (DESIGN.md §4).
//!
//! An edge a→b of length L is one turn in place from the arrival heading to the edge's
//! heading (skipped when zero), then n = ⌈L / step_length⌉ equal straight steps. The
//! straight part, and therefore everything [`EdgeDrive`] stores, does not depend on how the
//! robot arrived at a; only the turn does, and estimators apply it on the fly.

use nalgebra::{Point2, Vector3};

use crate::{EkfError, angle::wrap_angle, models::Control};

/// Turns smaller than this (rad) are skipped: consecutive collinear edges give headings
/// that differ only by rounding, and a turn of 1e-16 rad would be a meaningless step.
pub const TURN_EPSILON: f64 = 1e-12;

/// When the filter incorporates observations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpdateAt {
    /// Only on reaching a roadmap node (the paper); never at the start of a motion plan,
    /// whose belief is already a posterior.
    #[default]
    Nodes,
    /// After every straight step of an edge (the turn in place observes nothing new).
    Steps,
}

/// How planning simulates the readings it has not yet received.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Observations {
    /// Maximum likelihood: each reading equals its prediction, so the mean follows the
    /// nominal path and the covariance is deterministic.
    #[default]
    MaximumLikelihood,
    /// The paper's choice: the predicted reading corrupted with sensor noise drawn from a
    /// ChaCha8 stream seeded by `seed` and keyed by the edge, so a propagation is a pure
    /// function of (belief, edge, seed), whatever order a search visits edges in.
    Sampled {
        /// The seed of the noise streams.
        seed: u64,
    },
}

/// Which landmarks the robot observes from a position (range, line of sight: the caller's
/// business). Data association is known, so a landmark is just its position.
pub trait LandmarkVisibility {
    /// Appends to `out` every landmark observed from `position`.
    fn visible_from(&self, position: &Point2<f64>, out: &mut Vec<Point2<f64>>);
}

/// Landmarks observed when within `range`, without any wall to hide them: the visibility
/// of an open field, for tests and for maps without walls.
#[derive(Debug, Clone, PartialEq)]
pub struct VisibleWithinRange {
    /// Landmark positions.
    pub landmarks: Vec<Point2<f64>>,
    /// Sensor range (m).
    pub range: f64,
}

impl LandmarkVisibility for VisibleWithinRange {
    fn visible_from(&self, position: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        out.extend(
            self.landmarks
                .iter()
                .filter(|l| (*l - position).norm() <= self.range),
        );
    }
}

/// One edge as the filters drive it: its geometry, its straight steps, and the landmarks
/// observed after each step.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeDrive {
    /// Start position (a roadmap node).
    pub from: Point2<f64>,
    /// End position (a roadmap node).
    pub to: Point2<f64>,
    /// The edge's heading, wrapped.
    pub heading: f64,
    /// Euclidean length (m).
    pub length: f64,
    /// Length of each straight step, `length / n`.
    pub step: f64,
    /// `observed[i]`: landmarks observed after straight step `i` (n entries; with
    /// [`UpdateAt::Nodes`] only the last can be non-empty).
    pub observed: Vec<Vec<Point2<f64>>>,
    /// Identifies the edge's noise stream under [`Observations::Sampled`].
    pub key: u64,
}

impl EdgeDrive {
    /// Describes the edge `from → to` driven with steps of at most `step_length`.
    pub fn new(
        from: Point2<f64>,
        to: Point2<f64>,
        step_length: f64,
        update_at: UpdateAt,
        visibility: &impl LandmarkVisibility,
        key: u64,
    ) -> Result<Self, EkfError> {
        if !step_length.is_finite() || step_length <= 0.0 {
            return Err(EkfError::InvalidParameter {
                name: "step_length",
                reason: format!("must be finite and > 0, got {step_length}"),
            });
        }
        let delta = to - from;
        let length = delta.norm();
        if length.is_nan() || length <= 0.0 {
            return Err(EkfError::ZeroLengthEdge {
                x: from.x,
                y: from.y,
            });
        }
        // ⌈L/s⌉ with a tolerance, so that L = 3 s gives 3 steps, not 4 from rounding.
        let ratio = length / step_length;
        let steps = ((ratio - 1e-9).ceil() as usize).max(1);
        let mut drive = Self {
            from,
            to,
            heading: wrap_angle(delta.y.atan2(delta.x)),
            length,
            step: length / steps as f64,
            observed: vec![Vec::new(); steps],
            key,
        };
        match update_at {
            UpdateAt::Nodes => visibility.visible_from(&to, &mut drive.observed[steps - 1]),
            UpdateAt::Steps => {
                for i in 0..steps {
                    let position = drive.step_position(i);
                    visibility.visible_from(&position, &mut drive.observed[i]);
                }
            }
        }
        Ok(drive)
    }

    /// Number of straight steps n.
    pub fn steps(&self) -> usize {
        self.observed.len()
    }

    /// The nominal position after straight step `i` (0-based); the last is exactly `to`.
    pub fn step_position(&self, i: usize) -> Point2<f64> {
        let n = self.steps();
        if i + 1 >= n {
            return self.to;
        }
        let t = (i + 1) as f64 / n as f64;
        self.from + (self.to - self.from) * t
    }

    /// The nominal pose at the end of the edge.
    pub fn end_pose(&self) -> Vector3<f64> {
        Vector3::new(self.to.x, self.to.y, self.heading)
    }

    /// The turn in place that starts the edge when the robot arrives with `heading`, or
    /// `None` when it is already aligned.
    pub fn turn_from(&self, heading: f64) -> Option<Control> {
        let angle = wrap_angle(self.heading - heading);
        (angle.abs() > TURN_EPSILON).then(|| Control::turn(angle))
    }

    /// The straight control of every step.
    pub fn straight_control(&self) -> Control {
        Control::straight(self.step)
    }

    /// Every distinct landmark observed anywhere along the edge.
    pub fn landmarks_seen(&self) -> Vec<Point2<f64>> {
        let mut seen: Vec<Point2<f64>> = Vec::new();
        for l in self.observed.iter().flatten() {
            if !seen.contains(l) {
                seen.push(*l);
            }
        }
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_equal_and_cover_the_edge() {
        let field = VisibleWithinRange {
            landmarks: vec![Point2::new(3.0, 1.0)],
            range: 1.5,
        };
        let drive = EdgeDrive::new(
            Point2::new(0.0, 0.0),
            Point2::new(3.0, 0.0),
            1.0,
            UpdateAt::Steps,
            &field,
            0,
        )
        .unwrap();
        assert_eq!(drive.steps(), 3);
        assert!((drive.step - 1.0).abs() < 1e-15);
        assert_eq!(drive.step_position(2), Point2::new(3.0, 0.0));
        // Seen from x = 2 (distance √2) and x = 3 (distance 1), not from x = 1.
        assert_eq!(
            drive.observed.iter().map(Vec::len).collect::<Vec<_>>(),
            vec![0, 1, 1]
        );
        let nodes = EdgeDrive::new(
            Point2::new(0.0, 0.0),
            Point2::new(3.2, 0.0),
            1.0,
            UpdateAt::Nodes,
            &field,
            0,
        )
        .unwrap();
        assert_eq!(nodes.steps(), 4);
        assert_eq!(
            nodes.observed.iter().map(Vec::len).collect::<Vec<_>>(),
            vec![0, 0, 0, 1]
        );
    }

    #[test]
    fn turns_are_skipped_when_aligned() {
        let field = VisibleWithinRange {
            landmarks: vec![],
            range: 1.0,
        };
        let drive = EdgeDrive::new(
            Point2::new(0.0, 0.0),
            Point2::new(0.0, -2.0),
            0.5,
            UpdateAt::Nodes,
            &field,
            0,
        )
        .unwrap();
        assert!(drive.turn_from(-std::f64::consts::FRAC_PI_2).is_none());
        let turn = drive.turn_from(std::f64::consts::PI).unwrap();
        assert!((turn.rot1 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(matches!(
            EdgeDrive::new(
                Point2::new(1.0, 1.0),
                Point2::new(1.0, 1.0),
                0.5,
                UpdateAt::Nodes,
                &field,
                0
            ),
            Err(EkfError::ZeroLengthEdge { .. })
        ));
    }
}
