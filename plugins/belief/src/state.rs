//! The attachment state: the robot's belief at a roadmap node, as bytes.
//!
//! Layout (little endian, 104 bytes): the node id as `u64`, the mean `(x, y, θ)` as three
//! `f64`, the covariance row by row as nine `f64`. The planner never looks inside; two
//! states are equal for duplicate detection exactly when their bytes are.

use nalgebra::{Matrix3, Vector3};
use tmpnav_ekf::Belief;

/// Bytes of an encoded state.
pub const STATE_LEN: usize = 8 + 12 * 8;

/// Bytes of the place (the node and the mean) at the start of an encoded state.
pub const PLACE_LEN: usize = 8 + 3 * 8;

/// The belief at a roadmap node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefState {
    /// The roadmap node the robot is at.
    pub node: usize,
    /// Mean and covariance there.
    pub belief: Belief,
}

impl BeliefState {
    /// The bytes the planner stores.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(STATE_LEN);
        out.extend_from_slice(&(self.node as u64).to_le_bytes());
        for v in self.belief.mean.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for r in 0..3 {
            for c in 0..3 {
                out.extend_from_slice(&self.belief.cov[(r, c)].to_le_bytes());
            }
        }
        out
    }

    /// Checks the node id of an encoded state of [`STATE_LEN`] bytes against the roadmap's
    /// size `nodes`, without decoding the rest.
    pub fn check_node(bytes: &[u8], nodes: usize) -> Result<usize, String> {
        let word: [u8; 8] = bytes
            .get(..8)
            .and_then(|w| w.try_into().ok())
            .ok_or_else(|| {
                format!(
                    "attachment state of {} bytes, expected {STATE_LEN}",
                    bytes.len()
                )
            })?;
        let node = u64::from_le_bytes(word);
        usize::try_from(node)
            .ok()
            .filter(|&n| n < nodes)
            .ok_or_else(|| format!("attachment state names node {node}, the roadmap has {nodes}"))
    }

    /// Reads bytes written by [`BeliefState::encode`]; `nodes` is the roadmap's size.
    pub fn decode(bytes: &[u8], nodes: usize) -> Result<BeliefState, String> {
        if bytes.len() != STATE_LEN {
            return Err(format!(
                "attachment state of {} bytes, expected {STATE_LEN} (not a state of this plugin)",
                bytes.len()
            ));
        }
        let word = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[8 * i..8 * i + 8]);
            b
        };
        let node = Self::check_node(bytes, nodes)?;
        let f = |i: usize| f64::from_le_bytes(word(i));
        let mean = Vector3::new(f(1), f(2), f(3));
        let cov = Matrix3::from_fn(|r, c| f(4 + 3 * r + c));
        if mean.iter().chain(cov.iter()).any(|v| !v.is_finite()) {
            return Err("attachment state holds a non-finite number".to_owned());
        }
        Ok(BeliefState {
            node,
            belief: Belief { mean, cov },
        })
    }
}

/// Bytes of an encoded in-progress state ([`InProgress`]).
pub const STEP_STATE_LEN: usize = STATE_LEN + 5 * 8;

/// The state of a navigation action in progress (`alternatives=steps`): the belief at the
/// node the walk has reached, and what the rest of the action needs of the walk so far.
///
/// Layout (little endian, [`STEP_STATE_LEN`] bytes): the [`BeliefState`] bytes, then the
/// arrival edge, the node the walk started at and the number of edges driven as `u64`, and
/// the cost and the collision risk so far as `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InProgress {
    /// Where the walk is, and the belief there.
    pub at: BeliefState,
    /// The edge it arrived over.
    pub arrival: usize,
    /// The node the walk started at (the terminal cost of configuration 3 reads it).
    pub leg_start: usize,
    /// Edges driven so far (at least 1).
    pub edges: u64,
    /// The motion cost so far (arrival costs, no terminal term yet).
    pub cost: f64,
    /// The summed collision risk of the edges driven (0 without a collision budget).
    pub risk: f64,
}

/// Where the fields of an encoded [`InProgress`] lie, for the keys and the quick tests
/// that read them off the bytes without decoding.
pub mod layout {
    use super::STATE_LEN;
    /// The node id.
    pub const NODE: std::ops::Range<usize> = 0..8;
    /// The node the walk started at.
    pub const LEG_START: std::ops::Range<usize> = STATE_LEN + 8..STATE_LEN + 16;
    /// The risk so far.
    pub const RISK: std::ops::Range<usize> = STATE_LEN + 32..STATE_LEN + 40;
    /// The diagonal of the covariance (row-major after the node and the mean).
    pub const DIAGONAL: [std::ops::Range<usize>; 3] = [32..40, 64..72, 96..104];

    /// The `f64` at `range` of an encoded state of the right length.
    pub fn number(bytes: &[u8], range: std::ops::Range<usize>) -> f64 {
        let mut word = [0u8; 8];
        word.copy_from_slice(&bytes[range]);
        f64::from_le_bytes(word)
    }

    /// trace(Σ) of an encoded state of the right length.
    pub fn trace(bytes: &[u8]) -> f64 {
        DIAGONAL.iter().map(|r| number(bytes, r.clone())).sum()
    }
}

impl InProgress {
    /// The bytes the planner stores.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = self.at.encode();
        out.reserve(STEP_STATE_LEN - STATE_LEN);
        out.extend_from_slice(&(self.arrival as u64).to_le_bytes());
        out.extend_from_slice(&(self.leg_start as u64).to_le_bytes());
        out.extend_from_slice(&self.edges.to_le_bytes());
        out.extend_from_slice(&self.cost.to_le_bytes());
        out.extend_from_slice(&self.risk.to_le_bytes());
        out
    }

    /// Reads bytes written by [`InProgress::encode`] on a roadmap of `nodes` nodes and
    /// `edges` edges.
    pub fn decode(bytes: &[u8], nodes: usize, edges: usize) -> Result<InProgress, String> {
        if bytes.len() != STEP_STATE_LEN {
            return Err(format!(
                "in-progress attachment state of {} bytes, expected {STEP_STATE_LEN}",
                bytes.len()
            ));
        }
        let at = BeliefState::decode(&bytes[..STATE_LEN], nodes)?;
        let word = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[STATE_LEN + 8 * i..STATE_LEN + 8 * i + 8]);
            b
        };
        let index = |i: usize, limit: usize, what: &str| {
            let v = u64::from_le_bytes(word(i));
            usize::try_from(v)
                .ok()
                .filter(|&v| v < limit)
                .ok_or_else(|| {
                    format!(
                        "in-progress attachment state names {what} {v}, the roadmap has {limit}"
                    )
                })
        };
        let arrival = index(0, edges, "edge")?;
        let leg_start = index(1, nodes, "node")?;
        let driven = u64::from_le_bytes(word(2));
        let cost = f64::from_le_bytes(word(3));
        let risk = f64::from_le_bytes(word(4));
        if !(cost.is_finite() && risk.is_finite()) || driven == 0 {
            return Err(
                "in-progress attachment state with a non-finite cost or risk, or no edge driven"
                    .to_owned(),
            );
        }
        Ok(InProgress {
            at,
            arrival,
            leg_start,
            edges: driven,
            cost,
            risk,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let state = BeliefState {
            node: 42,
            belief: Belief {
                mean: Vector3::new(1.5, -2.25, 0.3),
                cov: Matrix3::new(0.1, 0.01, 0.0, 0.01, 0.2, 0.003, 0.0, 0.003, 0.05),
            },
        };
        let bytes = state.encode();
        assert_eq!(bytes.len(), STATE_LEN);
        assert_eq!(BeliefState::decode(&bytes, 43).unwrap(), state);
        assert!(BeliefState::decode(&bytes, 42).is_err());
        assert!(BeliefState::decode(&bytes[1..], 43).is_err());
        let walk = InProgress {
            at: state,
            arrival: 7,
            leg_start: 3,
            edges: 2,
            cost: 1.25,
            risk: 0.01,
        };
        let bytes = walk.encode();
        assert_eq!(bytes.len(), STEP_STATE_LEN);
        assert_eq!(InProgress::decode(&bytes, 43, 8).unwrap(), walk);
        assert_eq!(layout::number(&bytes, layout::RISK), walk.risk);
        assert_eq!(layout::trace(&bytes), state.belief.trace());
        assert_eq!(bytes[layout::LEG_START], 3u64.to_le_bytes());
        assert!(InProgress::decode(&bytes, 43, 7).is_err());
        assert!(InProgress::decode(&bytes[..STATE_LEN], 43, 8).is_err());
    }
}
