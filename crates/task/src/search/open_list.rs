//! The open list: a heap ordered on the search's priority, a second heap of the nodes
//! reached by preferred operators, and, for the satisficing searches, a type-based
//! exploration queue; pops go round the queues in turn. With LAMA's alternation
//! ([`crate::heuristic::HeuristicKind::Lama`]) two more heaps order the nodes on the
//! landmark count, all of them and the preferred ones, and the round is h, preferred h,
//! landmark count, preferred landmark count (then the exploration queue, if any); a boost
//! is shared by the two preferred heaps, which then take turns.
//!
//! The exploration queue is Xie, Müller, Holte and Imai's type-based exploration (AAAI
//! 2014): nodes are bucketed by their type `(h, g)`, and a pop takes a uniformly random
//! entry of a uniformly random non-empty bucket. Greedy search stalls on plateaus and in
//! local minima of h_FF, where it expands the nodes of one low-h region in order; the
//! random pick among types reaches nodes of other depths and heuristic values that the
//! heap would only reach after the whole region. It draws from a seeded generator, so a
//! search is deterministic.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::FastMap;
pub(super) use crate::total_order::Key;

type Entry = Reverse<(Key, Key, u64, usize)>;

/// The open list of a search.
pub(super) struct OpenList {
    all: BinaryHeap<Entry>,
    preferred: BinaryHeap<Entry>,
    types: Option<TypeBuckets>,
    counter: u64,
    /// The queue the next pop takes from, in the round all → preferred → types.
    turn: u8,
    use_preferred: bool,
    /// Pops still owed to the preferred queue before alternation resumes.
    boost: u32,
    /// The landmark-count heaps (LAMA's alternation), when in use.
    landmarks: Option<LandmarkHeaps>,
}

/// The heaps on the landmark count: every node, and those reached by preferred operators.
struct LandmarkHeaps {
    all: BinaryHeap<Entry>,
    preferred: BinaryHeap<Entry>,
    /// During a boost, whether the landmark heap's turn among the preferred ones is next.
    boost_turn: bool,
}

/// The type-based exploration queue: entries bucketed by type, drawn at random.
struct TypeBuckets {
    index: FastMap<(u64, u64), usize>,
    buckets: Vec<Vec<usize>>,
    /// The buckets that hold an entry.
    non_empty: Vec<usize>,
    rng: ChaCha8Rng,
}

impl TypeBuckets {
    fn new(seed: u64) -> Self {
        TypeBuckets {
            index: FastMap::default(),
            buckets: Vec::new(),
            non_empty: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    fn push(&mut self, (h, g): (f64, f64), id: usize) {
        let next = self.buckets.len();
        let b = *self.index.entry((h.to_bits(), g.to_bits())).or_insert(next);
        if b == next {
            self.buckets.push(Vec::new());
        }
        if self.buckets[b].is_empty() {
            self.non_empty.push(b);
        }
        self.buckets[b].push(id);
    }

    fn pop(&mut self) -> Option<usize> {
        if self.non_empty.is_empty() {
            return None;
        }
        let at = self.rng.random_range(0..self.non_empty.len());
        let b = self.non_empty[at];
        let bucket = &mut self.buckets[b];
        let id = bucket.swap_remove(self.rng.random_range(0..bucket.len()));
        if bucket.is_empty() {
            self.non_empty.swap_remove(at);
        }
        Some(id)
    }

    fn is_empty(&self) -> bool {
        self.non_empty.is_empty()
    }
}

impl OpenList {
    /// An empty open list; with `use_preferred`, pops alternate with the preferred queue,
    /// and with `exploration` (a seed) with a type-based exploration queue too.
    pub(super) fn new(use_preferred: bool, exploration: Option<u64>) -> Self {
        OpenList {
            all: BinaryHeap::new(),
            preferred: BinaryHeap::new(),
            types: exploration.map(TypeBuckets::new),
            counter: 0,
            turn: 0,
            use_preferred,
            boost: 0,
            landmarks: None,
        }
    }

    /// With `on`, add the landmark-count heaps (LAMA's alternation, see the module docs).
    pub(super) fn with_landmark_queues(mut self, on: bool) -> Self {
        self.landmarks = on.then(|| LandmarkHeaps {
            all: BinaryHeap::new(),
            preferred: BinaryHeap::new(),
            boost_turn: false,
        });
        self
    }

    /// Push node `id` into the landmark-count heaps at priority `(p, s)` (the preferred
    /// one too when it was reached by a preferred operator); nothing without them.
    pub(super) fn push_landmark(&mut self, (p, s): (Key, Key), id: usize, is_preferred: bool) {
        let Some(lm) = &mut self.landmarks else {
            return;
        };
        self.counter += 1;
        let entry = Reverse((p, s, u64::MAX - self.counter, id));
        if is_preferred {
            lm.preferred.push(entry);
        }
        lm.all.push(entry);
    }

    /// Push the initial node (id 0).
    pub(super) fn push_initial(&mut self, (p, s): (Key, Key)) {
        self.all.push(Reverse((p, s, 0, 0)));
    }

    /// Push node `id` at priority `(p, s)`, into the preferred queue too when it was
    /// reached by a preferred operator, and into the exploration queue under its type
    /// `(h, g)`.
    pub(super) fn push(
        &mut self,
        (p, s): (Key, Key),
        id: usize,
        is_preferred: bool,
        node_type: (f64, f64),
    ) {
        self.counter += 1;
        // Later entries first among equals: depth-first among ties.
        self.all
            .push(Reverse((Key(p.0), Key(s.0), u64::MAX - self.counter, id)));
        if is_preferred {
            self.preferred
                .push(Reverse((p, s, u64::MAX - self.counter, id)));
        }
        if let Some(types) = &mut self.types {
            types.push(node_type, id);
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
        let take = |heap: &mut BinaryHeap<Entry>| heap.pop().map(|Reverse((_, _, _, id))| id);
        if self.boost > 0 {
            let h_preferred = !self.preferred.is_empty();
            let lm_preferred = self
                .landmarks
                .as_ref()
                .is_some_and(|l| !l.preferred.is_empty());
            if h_preferred || lm_preferred {
                self.boost -= 1;
                if let Some(lm) = self.landmarks.as_mut() {
                    let lm_turn = (lm.boost_turn && lm_preferred) || !h_preferred;
                    lm.boost_turn = !lm.boost_turn;
                    if lm_turn {
                        return take(&mut lm.preferred);
                    }
                }
                return take(&mut self.preferred);
            }
        }
        let turn = self.turn;
        let lm_rounds = if self.landmarks.is_some() { 2 } else { 0 };
        let rounds = 2 + lm_rounds + u8::from(self.types.is_some());
        self.turn = (self.turn + 1) % rounds;
        if turn == 1 && self.use_preferred && !self.preferred.is_empty() {
            return take(&mut self.preferred);
        }
        if let Some(lm) = self.landmarks.as_mut() {
            if turn == 2 && !lm.all.is_empty() {
                return take(&mut lm.all);
            }
            if turn == 3 && !lm.preferred.is_empty() {
                return take(&mut lm.preferred);
            }
        }
        if turn == 2 + lm_rounds
            && let Some(types) = self.types.as_mut().filter(|t| !t.is_empty())
        {
            return types.pop();
        }
        let entry = self.all.pop().or_else(|| self.preferred.pop());
        if let Some(Reverse((_, _, _, id))) = entry {
            return Some(id);
        }
        if let Some(lm) = self.landmarks.as_mut()
            && let Some(id) = take(&mut lm.all).or_else(|| take(&mut lm.preferred))
        {
            return Some(id);
        }
        self.types.as_mut().and_then(TypeBuckets::pop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every id pushed comes out of the exploration queue exactly once, whatever the mix
    /// of types, and the same seed draws the same order.
    #[test]
    fn type_buckets_pop_every_entry_once_in_a_seeded_order() {
        let draw = |seed: u64| {
            let mut types = TypeBuckets::new(seed);
            let mut popped = Vec::new();
            for id in 0..500usize {
                types.push(((id % 7) as f64, (id % 3) as f64 * 0.5), id);
                if id % 4 == 3 {
                    popped.extend(types.pop());
                }
            }
            while let Some(id) = types.pop() {
                popped.push(id);
            }
            assert!(types.is_empty());
            popped
        };
        let order = draw(1);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..500).collect::<Vec<_>>());
        assert_eq!(order, draw(1));
        assert_ne!(order, draw(2));
    }

    /// Without exploration the queues alternate as before: all, preferred, all, ...
    #[test]
    fn without_exploration_pops_alternate_between_two_queues() {
        let mut open = OpenList::new(true, None);
        for id in 1..=4usize {
            open.push((Key(id as f64), Key(0.0)), id, id > 2, (0.0, 0.0));
        }
        // all: 1 2 3 4 by priority; preferred: 3 4.
        let pops: Vec<usize> = std::iter::from_fn(|| open.pop()).take(4).collect();
        assert_eq!(pops, vec![1, 3, 2, 4]);
    }

    /// With exploration every third pop is a random draw from the types.
    #[test]
    fn with_exploration_every_third_pop_draws_a_type() {
        let mut open = OpenList::new(true, Some(0));
        for id in 1..=9usize {
            open.push((Key(id as f64), Key(0.0)), id, false, (id as f64, 0.0));
        }
        let pops: Vec<usize> = std::iter::from_fn(|| open.pop()).take(3).collect();
        // all gives 1, preferred is empty so all gives 2, then the draw (any id).
        assert_eq!(&pops[..2], &[1, 2]);
        assert!((1..=9).contains(&pops[2]));
    }

    /// With the landmark heaps the round is h, preferred h, landmark count, preferred
    /// landmark count, and a boost takes turns between the two preferred heaps.
    #[test]
    fn landmark_queues_join_the_round_and_share_the_boost() {
        let mut open = OpenList::new(true, None).with_landmark_queues(true);
        // On h, 1 is best and 3, 4 are preferred; on the count, 4 is best and 1, 2 are.
        for id in 1..=4usize {
            open.push((Key(id as f64), Key(0.0)), id, id > 2, (0.0, 0.0));
            open.push_landmark((Key(-(id as f64)), Key(0.0)), id, id <= 2);
        }
        let pops: Vec<usize> = std::iter::from_fn(|| open.pop()).take(4).collect();
        assert_eq!(pops, vec![1, 3, 4, 2]);
        open.boost(10);
        // Preferred h (4), preferred count (1), then both are empty and the round resumes.
        let pops: Vec<usize> = std::iter::from_fn(|| open.pop()).take(3).collect();
        assert_eq!(pops, vec![4, 1, 2]);
    }
}
