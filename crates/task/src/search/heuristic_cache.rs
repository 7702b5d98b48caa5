//! Heuristic values and preferred operators, cached by state.

use super::FastMap;
use super::Stats;
use crate::heuristic::Heuristic;
use crate::task::{OpId, State};

/// Heuristic values (and preferred operators) by state (facts and fluents; numeric flags
/// enter the relaxation), shared by nodes that differ only in their attachment state.
///
/// Without an attachment (`by_state` false) a state is one node's, so no state is
/// evaluated twice: nothing is cached, and the preferred operators of the last
/// evaluation go to the node ([`HeuristicCache::take_preferred`], `Node::preferred`)
/// instead of a copy of the state into a map.
pub(super) struct HeuristicCache {
    pub(super) heuristic: Box<dyn Heuristic>,
    pub(super) cache: FastMap<State, (Option<f64>, Vec<OpId>)>,
    pub(super) use_preferred: bool,
    pub(super) by_state: bool,
    /// Without `by_state`: the preferred operators of the last evaluation, until taken.
    pub(super) last_preferred: Vec<OpId>,
}

impl HeuristicCache {
    /// A cache for `heuristic`, by state when `by_state` (with an attachment).
    pub(super) fn new(heuristic: Box<dyn Heuristic>, use_preferred: bool, by_state: bool) -> Self {
        HeuristicCache {
            heuristic,
            cache: FastMap::default(),
            use_preferred,
            by_state,
            last_preferred: Vec::new(),
        }
    }

    /// Without `by_state`, the preferred operators of the last evaluation (empty after
    /// they were taken, and always with `by_state`).
    pub(super) fn take_preferred(&mut self) -> Vec<OpId> {
        std::mem::take(&mut self.last_preferred)
    }

    pub(super) fn evaluate(&mut self, state: &State, stats: &mut Stats) -> Option<f64> {
        if !self.by_state {
            stats.evaluated += 1;
            self.last_preferred.clear();
            return self.heuristic.evaluate(
                state,
                self.use_preferred.then_some(&mut self.last_preferred),
            );
        }
        if let Some((h, _)) = self.cache.get(state) {
            return *h;
        }
        stats.evaluated += 1;
        let mut preferred = Vec::new();
        let h = self.heuristic.evaluate(
            state,
            if self.use_preferred {
                Some(&mut preferred)
            } else {
                None
            },
        );
        self.cache.insert(state.clone(), (h, preferred));
        h
    }
}
