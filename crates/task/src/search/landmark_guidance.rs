//! LAMA's landmark guidance in the greedy searches ([`HeuristicKind::Lama`]): the
//! landmark-count heuristic's part of a search, beside h_FF's. It keeps the heuristic
//! (with its per-node table of accepted landmarks), progresses that table along every
//! successor generated, computes the count (when the successor is generated in GBFS, when
//! it is popped in lazy GBFS, which queues it on its parent's count until then), pushes
//! each node into the open list's landmark heaps, adds the landmark preferred operators to
//! h_FF's, and tells the driver of progress on the count (which boosts the preferred
//! queues, as progress on h_FF does). GBFS, which evaluates successors when it generates
//! them and had no boosting, boosts here on progress on either heuristic among them.
//!
//! Nodes entered otherwise than through [`Search::add_successor`] (deferred attachment
//! calls, the in-progress nodes of stepwise actions) wait in h_FF's queues only; the
//! landmark heaps see them once they are resolved or finished.

use super::driver::Search;
use super::open_list::Key;
use super::{SearchError, SearchKind};
use crate::heuristic::HeuristicKind;
use crate::heuristic::landmark_count::LandmarkCount;
use crate::task::{OpId, State, Task};

/// The landmark-count side of a LAMA search.
pub(super) struct LandmarkGuidance {
    count: LandmarkCount,
    /// The lowest count a popped node had (progress on it boosts).
    best: f64,
    /// GBFS: the lowest h_FF a generated node had (`None`: not yet seen).
    best_ff: Option<f64>,
}

impl LandmarkGuidance {
    /// The guidance for `heuristic` in `search`: `None` unless the heuristic is LAMA's;
    /// an error when the search is not a greedy one.
    pub(super) fn new(
        task: &Task,
        heuristic: HeuristicKind,
        search: SearchKind,
    ) -> Result<Option<LandmarkGuidance>, SearchError> {
        if heuristic != HeuristicKind::Lama {
            return Ok(None);
        }
        if !matches!(search, SearchKind::Greedy | SearchKind::LazyGreedy) {
            return Err(SearchError::GreedyOnlyHeuristic { heuristic: "lama" });
        }
        let mut count = LandmarkCount::new(task);
        count.start(0, &task.init);
        let best = count.evaluate(0, &task.init);
        Ok(Some(LandmarkGuidance {
            count,
            best,
            best_ff: None,
        }))
    }
}

impl Search<'_> {
    /// Successor `child` of node `parent` by `op` was pushed into h_FF's queues: progress
    /// its accepted landmarks and push it into the landmark heaps (at its own count in
    /// GBFS, at its parent's in lazy GBFS).
    pub(super) fn push_landmark_queues(
        &mut self,
        parent: usize,
        op: OpId,
        child: usize,
        preferred: bool,
        child_state: &State,
    ) {
        let Some(lm) = self.landmarks.as_mut() else {
            return;
        };
        let node = &self.registry.nodes[child];
        lm.count.transition(parent, op, child, child_state);
        let h = if self.lazy {
            lm.count.value(parent).unwrap_or(lm.best)
        } else {
            lm.count.evaluate(child, child_state)
        };
        let tie = if self.lazy { 0.0 } else { node.g };
        self.open
            .push_landmark((Key(h), Key(tie)), child, preferred);
        self.memory += 48;
        if !self.lazy {
            // GBFS evaluates successors when generated: progress on either heuristic
            // boosts the preferred queues, as it does in lazy GBFS when they are popped.
            let best_ff = lm.best_ff.get_or_insert(self.registry.nodes[0].h);
            let progress = node.h < *best_ff || h < lm.best;
            *best_ff = best_ff.min(node.h);
            lm.best = lm.best.min(h);
            if progress {
                self.open.boost(super::PREFERRED_BOOST);
            }
        }
    }

    /// Lazy GBFS popped node `id` and evaluated h_FF there: count its landmarks too.
    /// Whether the count is the lowest popped so far (progress, which boosts).
    pub(super) fn landmark_progress(&mut self, id: usize) -> bool {
        let Some(lm) = self.landmarks.as_mut() else {
            return false;
        };
        let h = lm.count.evaluate(id, self.registry.view(id));
        if h < lm.best {
            lm.best = h;
            true
        } else {
            false
        }
    }

    /// Add the landmark preferred operators of node `id` (among `self.applicable`) to
    /// `self.preferred_here`.
    pub(super) fn add_landmark_preferred(&mut self, id: usize, state: &State) {
        if let Some(lm) = &self.landmarks {
            let before = self.preferred_here.len();
            let mut extra = Vec::new();
            lm.count.preferred(id, state, &self.applicable, &mut extra);
            extra.retain(|o| !self.preferred_here[..before].contains(o));
            self.preferred_here.extend(extra);
        }
    }
}
