//! Deferred attachment calls (lazy evaluation of an action's outcomes): a successor by an
//! operator that calls the attachment enters the open list on a lower bound of what any
//! of its alternatives can cost, and the attachment is called only when that entry is
//! popped, when its alternatives become successors at their true costs.
//!
//! **Why A* stays optimal.** An operator is deferred only when its successor's state does
//! not depend on the attachment's values (no numeric effect reads an indirect fluent and no
//! condition does) and its cost is a non-negative combination of them (the weights of
//! [`crate::costs::indirect_weights`] exist), and when the attachment's
//! [`crate::attachment::Attachment::lower_bound`] gives a finite bound of every value that
//! weighs. Every alternative then has the same state, so the same h, and a step cost no
//! less than the one computed with those bounds; the entry's `g + h` is at most every
//! alternative's. It stands on the open list
//! for them until they are generated, so `min over open (g + h)` still never exceeds the
//! optimum and A* pops a goal only when no entry promises less.

use super::SearchError;
use super::driver::Search;
use crate::attachment::Attachment;
use crate::task::{Condition, OpId, Task};

/// The open-list id of pending entry `i` is `i | PENDING`; node ids stay below it.
pub(super) const PENDING: usize = 1 << (usize::BITS - 1);

/// An operator application whose attachment call waits until it is popped.
pub(super) struct Pending {
    /// The node it applies to, and that node's g, time and length when it was expanded.
    pub(super) parent: usize,
    pub(super) op: OpId,
    pub(super) parent_g: f64,
    pub(super) parent_time: f64,
    pub(super) parent_length: u32,
    /// The bound on every alternative's g, and their common h.
    pub(super) g: f64,
    pub(super) h: f64,
    /// Still on the open list (not yet resolved or dropped).
    pub(super) open: bool,
}

/// Whether the attachment's values for `op` enter only its cost: the operator calls the
/// attachment, its cost is a non-negative linear combination of the values (the weights
/// of [`crate::costs::indirect_weights`] exist), no numeric effect updates a kept fluent
/// from them, and no over-all, end or effect condition reads them. Then every outcome of
/// the operator from one state ends in the same state and costs what its weighted values
/// say: what deferring a call (this module) and planning the operator stepwise
/// (`stepwise.rs`) both rely on.
pub(super) fn values_only_cost(task: &Task, op: &crate::task::Operator) -> bool {
    let reads_indirect = |c: &Condition| {
        let mut read = Vec::new();
        condition_fluents(c, &mut read);
        read.iter().any(|f| task.indirect.contains(f))
    };
    // The state must not depend on the values: no kept fluent is updated from them
    // (whatever the metric: `indirect_weights` does not look under a plan-length one).
    let updates_from_indirect = op.eff_start.iter().chain(&op.eff_end).any(|e| {
        e.numeric.iter().any(|n| {
            let mut read = Vec::new();
            n.expr.fluents_read(&mut read);
            read.iter().any(|f| task.indirect.contains(f))
        })
    });
    op.calls_attachment
        && !crate::costs::indirect_weights(task, op).is_empty()
        && !updates_from_indirect
        && !reads_indirect(&op.over_all)
        && !reads_indirect(&op.pre_end)
        && !op
            .eff_start
            .iter()
            .chain(&op.eff_end)
            .any(|e| reads_indirect(&e.condition))
}

/// Per operator: the indirect values to bound its successors with (the attachment's lower
/// bounds, 0 where it gives none), when its calls may be deferred (see the module docs).
pub(super) fn deferrable_operators(
    task: &Task,
    attachment: &dyn Attachment,
) -> Result<Vec<Option<Vec<f64>>>, SearchError> {
    let mut out = Vec::with_capacity(task.operators.len());
    for op in &task.operators {
        let eligible = values_only_cost(task, op);
        let weights = crate::costs::indirect_weights(task, op);
        if !eligible {
            out.push(None);
            continue;
        }
        let bounds = crate::costs::indirect_lower_bounds(task, op, attachment)?;
        // A value that weighs in the cost needs a finite bound (kept as it is, negative or
        // not); one that does not weigh can be anything.
        let values: Option<Vec<f64>> = (0..task.indirect.len())
            .map(|i| {
                let bound = bounds
                    .as_ref()
                    .and_then(|b| b.get(i).copied())
                    .filter(|v| v.is_finite());
                match (bound, weights.get(i).copied().unwrap_or(0.0) > 0.0) {
                    (Some(v), _) => Some(v),
                    (None, false) => Some(0.0),
                    (None, true) => None,
                }
            })
            .collect();
        out.push(values);
    }
    Ok(out)
}

fn condition_fluents(c: &Condition, out: &mut Vec<usize>) {
    match c {
        Condition::Compare(_, a, b) => {
            a.fluents_read(out);
            b.fluents_read(out);
        }
        Condition::And(parts) | Condition::Or(parts) => {
            parts.iter().for_each(|p| condition_fluents(p, out))
        }
        Condition::True | Condition::False | Condition::Fact(_) | Condition::NotFact(_) => {}
    }
}

impl Search<'_> {
    /// Queue `op` from node `id` on its bound instead of calling the attachment, if it may
    /// be deferred and its answer is not cached. `Ok(true)` when it was queued (or is a
    /// dead end for every alternative), `Ok(false)` when it must be evaluated now.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn defer(
        &mut self,
        id: usize,
        op_id: OpId,
        parent_state: &crate::task::State,
        parent_key: &[u8],
        (mid, duration, start_cost): (&crate::task::State, f64, f64),
        (g, time, length): (f64, f64, u32),
        is_preferred: bool,
    ) -> Result<bool, SearchError> {
        let task = self.task;
        let (Some(values), Some(calls)) = (
            self.deferrable.get(op_id).and_then(|v| v.as_ref()),
            &self.calls,
        ) else {
            return Ok(false);
        };
        if calls.is_cached(op_id, parent_key) {
            return Ok(false);
        }
        let op = &task.operators[op_id];
        let Ok((state, end_cost)) = task.apply_end(op, mid.clone(), duration, Some(values)) else {
            // Let the call decide, with its real values, rather than judge on the bounds.
            return Ok(false);
        };
        let transition = crate::task::Transition {
            state,
            duration,
            cost_terms: start_cost + end_cost,
        };
        let Some(step) = task.step_cost(parent_state, time, length as usize, &transition) else {
            return Ok(false);
        };
        let Some(h) = self.h_cache.evaluate(&transition.state, &mut self.stats) else {
            self.stats.dead_ends += 1;
            return Ok(true);
        };
        let bound_g = g + step.max(0.0);
        let index = self.pending.len();
        self.pending.push(Pending {
            parent: id,
            op: op_id,
            parent_g: g,
            parent_time: time,
            parent_length: length,
            g: bound_g,
            h,
            open: true,
        });
        self.stats.deferred_calls += 1;
        let priority = self.priority(bound_g, h);
        self.open
            .push(priority, index | PENDING, is_preferred, (h, bound_g));
        self.memory += 96;
        Ok(true)
    }

    /// Pending entry `index` was popped: call the attachment and generate every
    /// alternative as a successor.
    pub(super) fn resolve(&mut self, index: usize) -> Result<(), SearchError> {
        let p = &mut self.pending[index];
        p.open = false;
        let (parent, op, g, time, length) =
            (p.parent, p.op, p.parent_g, p.parent_time, p.parent_length);
        let n = &self.registry.nodes[parent];
        if n.g < g - 1e-12 {
            // The parent was reached more cheaply since, and reopened: its new expansion
            // queues this operator again at the lower cost.
            return Ok(());
        }
        let (att, key) = (n.att.clone(), n.att_key.clone());
        let state = self.registry.state(parent);
        self.stats.resolved_calls += 1;
        self.preferred_here.clear();
        if let (true, Some((_, pref))) = (self.use_preferred, self.h_cache.cache.get(&state)) {
            self.preferred_here.extend_from_slice(pref);
        }
        self.generate(parent, &[op], &state, &att, &key, g, time, length, false)
    }
}
