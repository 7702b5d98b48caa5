//! Mutex pairs of facts by h² reachability (Haslum & Geffner, AIPS 2000): two facts are
//! *mutex* when no reachable state holds both. Used by the landmark graph to find
//! reasonable orderings ([`super::landmarks`]).
//!
//! **The exploration.** Every operator is two *snaps*: its start (preconditions: the facts
//! of its start condition; adds: every fact an effect at start may add, conditional ones
//! included; deletes: the facts an unconditional effect at start deletes and no effect at
//! start adds) and its end (preconditions: the facts of its over-all and end conditions;
//! adds and deletes likewise of its end effects). An operator with end effects also has
//! an auxiliary fact `running(o)`, true in its middle state only: its start adds it, its
//! end needs and deletes it. The set `R` of pairs starts with the pairs of facts true
//! initially (a fact pairs with itself, so `R` also says which facts are reached); a snap
//! is applicable when every pair of its preconditions is in `R`, and then adds to `R`
//! every pair of its adds and every pair `{a, q}` of an add `a` and a fact `q` it does not
//! delete whose pairs with all its preconditions are in `R`, where `q` is never an
//! auxiliary fact. This runs to a fixpoint.
//!
//! **Why the pairs left out are mutex.** Every state the real task reaches, the middle
//! states of durative actions included, holds only pairs of `R` (counting `running(o)` as
//! true exactly in the middle states of `o`). By induction over the happenings: the
//! initial state's pairs are in `R` (no operator is running). A start of `o` is applied
//! in a state `s` in which no operator runs (the search runs durative actions one after
//! the other), holding its start condition, so its preconditions pairwise (and each with
//! every fact of `s`) are in `R`; a fact true after it either was added (every fact it
//! adds is among its adds, and `running(o)` is) or was true in `s` and not deleted (every
//! fact it deletes for certain is among its deletes, or it is added again, which PDDL lets
//! win), and it is not auxiliary. So each pair of the new state is a pair of adds, or an
//! add with a surviving fact `q` of `s` (whose pairs with the preconditions, all in `s`,
//! are in `R`), or a pair of `s`: all in `R`. An end of `o` is applied in the middle
//! state, which holds its over-all and end conditions and `running(o)` and no other
//! auxiliary fact, and deletes `running(o)`: the same argument applies. Numeric
//! conditions, negative literals and disjunctions are dropped from the preconditions,
//! which only lets snaps apply more often: `R` stays a superset.

use crate::task::{Condition, Effect, FactId, Task};

/// The facts of a task that are pairwise mutex (see the module docs).
#[derive(Debug, Clone)]
pub struct Mutexes {
    num_facts: usize,
    words: usize,
    /// Row `p`: the facts `q` with `{p, q}` in `R` (bit `p` of row `p`: `p` reached).
    rows: Vec<u64>,
}

/// One snap of an operator, as the exploration sees it.
struct Snap {
    pre: Vec<FactId>,
    add: Vec<FactId>,
    del: Vec<FactId>,
}

fn sorted(mut v: Vec<FactId>) -> Vec<FactId> {
    v.sort_unstable();
    v.dedup();
    v
}

fn snap(conditions: &[&Condition], effects: &[Effect]) -> Option<Snap> {
    if conditions.iter().any(|c| c.is_false()) {
        return None;
    }
    let mut pre = Vec::new();
    for c in conditions {
        c.relaxed_facts(&mut pre);
    }
    let add = sorted(
        effects
            .iter()
            .flat_map(|e| e.adds.iter().copied())
            .collect(),
    );
    let del = sorted(
        effects
            .iter()
            .filter(|e| matches!(e.condition, Condition::True))
            .flat_map(|e| e.dels.iter().copied())
            .filter(|d| add.binary_search(d).is_err())
            .collect(),
    );
    Some(Snap {
        pre: sorted(pre),
        add,
        del,
    })
}

impl Mutexes {
    /// The mutex pairs of `task`'s facts.
    pub fn new(task: &Task) -> Mutexes {
        let n = task.facts.len();
        let mut m = Mutexes {
            num_facts: n,
            words: 0,
            rows: Vec::new(),
        };
        let init: Vec<FactId> = task.init.facts().collect();
        let mut snaps: Vec<Snap> = Vec::new();
        let mut running = n;
        for op in &task.operators {
            let (Some(mut start), Some(mut end)) = (
                snap(&[&op.pre_start], &op.eff_start),
                snap(&[&op.over_all, &op.pre_end], &op.eff_end),
            ) else {
                continue;
            };
            if !end.add.is_empty() || !end.del.is_empty() {
                start.add.push(running);
                end.pre.push(running);
                end.del.push(running);
                running += 1;
                snaps.push(end);
            }
            snaps.push(start);
        }
        snaps.retain(|s| !s.add.is_empty());
        let all = running;
        let words = all.div_ceil(64).max(1);
        m.words = words;
        m.rows = vec![0; all * words];
        for &p in &init {
            for &q in &init {
                m.set(p, q);
            }
        }
        let mut common = vec![0u64; words];
        let mut changed = true;
        while changed {
            changed = false;
            for s in &snaps {
                if !s.pre.iter().all(|&p| s.pre.iter().all(|&q| m.pair(p, q))) {
                    continue;
                }
                // Facts co-reachable with every precondition (any reached fact if none).
                match s.pre.split_first() {
                    Some((&p, rest)) => {
                        common.copy_from_slice(m.row(p));
                        for &q in rest {
                            common.iter_mut().zip(m.row(q)).for_each(|(c, r)| *c &= r);
                        }
                    }
                    None => {
                        common.iter_mut().for_each(|c| *c = 0);
                        for p in 0..n {
                            if m.pair(p, p) {
                                common[p / 64] |= 1 << (p % 64);
                            }
                        }
                    }
                }
                for &d in &s.del {
                    common[d / 64] &= !(1 << (d % 64));
                }
                // No auxiliary fact survives a snap.
                for q in n..all {
                    common[q / 64] &= !(1 << (q % 64));
                }
                for &a in &s.add {
                    common[a / 64] |= 1 << (a % 64);
                }
                for &a in &s.add {
                    changed |= m.union_row(a, &common);
                }
            }
        }
        m
    }

    fn row(&self, p: FactId) -> &[u64] {
        &self.rows[p * self.words..(p + 1) * self.words]
    }

    fn pair(&self, p: FactId, q: FactId) -> bool {
        self.rows[p * self.words + q / 64] >> (q % 64) & 1 == 1
    }

    fn set(&mut self, p: FactId, q: FactId) {
        self.rows[p * self.words + q / 64] |= 1 << (q % 64);
        self.rows[q * self.words + p / 64] |= 1 << (p % 64);
    }

    /// Add the pairs `{a, q}` for every `q` in `bits`, keeping the rows symmetric; whether
    /// any was new.
    fn union_row(&mut self, a: FactId, bits: &[u64]) -> bool {
        let mut changed = false;
        for (w, &b) in bits.iter().enumerate() {
            let slot = &mut self.rows[a * self.words + w];
            let mut new = b & !*slot;
            if new == 0 {
                continue;
            }
            *slot |= new;
            changed = true;
            while new != 0 {
                let q = w * 64 + new.trailing_zeros() as usize;
                new &= new - 1;
                self.rows[q * self.words + a / 64] |= 1 << (a % 64);
            }
        }
        changed
    }

    /// Whether no reachable state holds both `p` and `q` (a fact never reached is mutex
    /// with every fact, itself included).
    pub fn are_mutex(&self, p: FactId, q: FactId) -> bool {
        p < self.num_facts && q < self.num_facts && !self.pair(p, q)
    }

    /// Whether some reachable state may hold `p` (its pair with itself is in `R`).
    pub fn reached(&self, p: FactId) -> bool {
        !self.are_mutex(p, p)
    }
}
