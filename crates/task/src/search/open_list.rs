//! The open list: a heap ordered on the search's priority, and a second heap of the
//! nodes reached by preferred operators, popped in alternation with the first.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

pub(super) use crate::total_order::Key;

type Entry = Reverse<(Key, Key, u64, usize)>;

/// The open list of a search.
pub(super) struct OpenList {
    all: BinaryHeap<Entry>,
    preferred: BinaryHeap<Entry>,
    counter: u64,
    pick_preferred: bool,
    use_preferred: bool,
    /// Pops still owed to the preferred queue before alternation resumes.
    boost: u32,
}

impl OpenList {
    /// An empty open list; with `use_preferred`, pops alternate with the preferred queue.
    pub(super) fn new(use_preferred: bool) -> Self {
        OpenList {
            all: BinaryHeap::new(),
            preferred: BinaryHeap::new(),
            counter: 0,
            pick_preferred: false,
            use_preferred,
            boost: 0,
        }
    }

    /// Push the initial node (id 0).
    pub(super) fn push_initial(&mut self, (p, s): (Key, Key)) {
        self.all.push(Reverse((p, s, 0, 0)));
    }

    /// Push node `id` at priority `(p, s)`, into the preferred queue too when it was
    /// reached by a preferred operator.
    pub(super) fn push(&mut self, (p, s): (Key, Key), id: usize, is_preferred: bool) {
        self.counter += 1;
        // Later entries first among equals: depth-first among ties.
        self.all
            .push(Reverse((Key(p.0), Key(s.0), u64::MAX - self.counter, id)));
        if is_preferred {
            self.preferred
                .push(Reverse((p, s, u64::MAX - self.counter, id)));
        }
    }

    /// Grant the preferred queue `pops` pops in a row (on progress, Fast Downward's
    /// boosting); they accumulate, and wait while that queue is empty.
    pub(super) fn boost(&mut self, pops: u32) {
        if self.use_preferred {
            self.boost = self.boost.saturating_add(pops);
        }
    }

    /// The next node to expand (possibly one already closed: the caller skips those).
    pub(super) fn pop(&mut self) -> Option<usize> {
        if self.boost > 0 && !self.preferred.is_empty() {
            self.boost -= 1;
            return self.preferred.pop().map(|Reverse((_, _, _, id))| id);
        }
        let from_preferred =
            self.use_preferred && self.pick_preferred && !self.preferred.is_empty();
        self.pick_preferred = !self.pick_preferred;
        let entry = if from_preferred {
            self.preferred.pop()
        } else {
            self.all.pop().or_else(|| self.preferred.pop())
        };
        entry.map(|Reverse((_, _, _, id))| id)
    }
}
