//! Heuristic values and preferred operators, cached by state.

use super::FastMap;
use super::Stats;
use crate::heuristic::Heuristic;
use crate::task::{OpId, State};

/// Heuristic values (and preferred operators) by state (facts and fluents; numeric flags
/// enter the relaxation), shared by nodes that differ only in their attachment state.
pub(super) struct HeuristicCache {
    pub(super) heuristic: Box<dyn Heuristic>,
    pub(super) cache: FastMap<State, (Option<f64>, Vec<OpId>)>,
    pub(super) use_preferred: bool,
}

impl HeuristicCache {
    pub(super) fn evaluate(&mut self, state: &State, stats: &mut Stats) -> Option<f64> {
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
