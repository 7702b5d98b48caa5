//! Expanding one node: its applicable operators, one successor per feasible attachment
//! alternative, duplicate detection and reopening, dominance pruning, and the push onto the
//! open list.

use super::SearchError;
use super::driver::Search;
use super::registry::{NODE_OVERHEAD, Node};
use crate::attachment::AttachmentState;
use crate::task::{EPSILON, OpId};

impl Search<'_> {
    /// Generate the successors of node `id` (already closed and counted as expanded).
    pub(super) fn expand(&mut self, id: usize) -> Result<(), SearchError> {
        let task = self.task;
        let (parent_state, parent_att, parent_key, g, time, length) = {
            let n = &self.registry.nodes[id];
            (
                n.state.clone(),
                n.att.clone(),
                n.att_key.clone(),
                n.g,
                n.time,
                n.length,
            )
        };
        self.successors
            .applicable(task, &parent_state, &mut self.applicable);
        self.preferred_here.clear();
        if let (true, Some((_, pref))) = (self.use_preferred, self.h_cache.cache.get(&parent_state))
        {
            self.preferred_here.extend_from_slice(pref);
        }
        if let (Some(calls), true) = (&self.calls, self.parallel) {
            // Exactly the operators the loop below calls the attachment for (their start
            // half applies), so the calls and their counts do not depend on the threads.
            let needing: Vec<OpId> = self
                .applicable
                .iter()
                .copied()
                .filter(|&o| {
                    let op = &task.operators[o];
                    op.calls_attachment
                        && task.apply_start(op, &parent_state).is_ok()
                        && !(self.lazy_calls
                            && self.deferrable.get(o).is_some_and(|d| d.is_some())
                            && !calls.is_cached(o, &parent_key))
                })
                .collect();
            calls.prefetch(
                task,
                &needing,
                &parent_att,
                &parent_key,
                self.options.threads,
                &mut self.stats,
            )?;
        }
        let applicable = std::mem::take(&mut self.applicable);
        let result = self.generate(
            id,
            &applicable,
            &parent_state,
            &parent_att,
            &parent_key,
            g,
            time,
            length,
            self.lazy_calls,
        );
        self.applicable = applicable;
        result
    }

    /// The successors of node `id` by the operators `applicable`; with `defer`, the
    /// operators whose attachment calls may wait are queued on their bounds instead
    /// ([`super::deferred_calls`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn generate(
        &mut self,
        id: usize,
        applicable: &[OpId],
        parent_state: &crate::task::State,
        parent_att: &AttachmentState,
        parent_key: &[u8],
        g: f64,
        time: f64,
        length: u32,
        defer: bool,
    ) -> Result<(), SearchError> {
        let task = self.task;
        let attachment = self.attachment;
        for &op_id in applicable {
            let op = &task.operators[op_id];
            let (mid, duration, start_cost) = match task.apply_start(op, parent_state) {
                Ok(x) => x,
                Err(_) => continue,
            };
            if defer
                && op.calls_attachment
                && self.defer(
                    id,
                    op_id,
                    parent_state,
                    parent_key,
                    (&mid, duration, start_cost),
                    (g, time, length),
                    self.use_preferred && self.preferred_here.contains(&op_id),
                )?
            {
                continue;
            }
            // One successor per feasible alternative (one without an attachment call).
            let outcomes: Vec<(Option<usize>, Option<Vec<f64>>, AttachmentState)> =
                match (&self.calls, op.calls_attachment) {
                    (Some(calls), true) => {
                        let all =
                            calls.call(task, op_id, parent_att, parent_key, &mut self.stats)?;
                        let feasible: Vec<_> = all
                            .iter()
                            .enumerate()
                            .filter(|(_, a)| a.feasible)
                            .map(|(i, a)| (Some(i), Some(a.values.clone()), a.state.clone()))
                            .collect();
                        self.stats.pruned_infeasible += (all.len() - feasible.len()) as u64;
                        if all.is_empty() {
                            self.stats.pruned_infeasible += 1;
                        }
                        feasible
                    }
                    _ => vec![(None, None, parent_att.clone())],
                };
            for (alternative, answer_values, child_att) in outcomes {
                let (child_state, end_cost) =
                    match task.apply_end(op, mid.clone(), duration, answer_values.as_deref()) {
                        Ok(x) => x,
                        Err(_) => continue,
                    };
                self.stats.generated += 1;
                let transition = crate::task::Transition {
                    state: child_state,
                    duration,
                    cost_terms: start_cost + end_cost,
                };
                let Some(step) = task.step_cost(parent_state, time, length as usize, &transition)
                else {
                    continue;
                };
                if step < -1e-9 {
                    return Err(SearchError::NegativeCost {
                        action: op.display_name(),
                        amount: -step,
                    });
                }
                let child_g = g + step.max(0.0);
                let child_key = match (attachment, op.calls_attachment) {
                    (Some(a), true) => a.state_key(&child_att)?,
                    _ => parent_key.to_vec(),
                };
                // The dominance class, asked only for new attachment states and only while
                // dominance pruning is on.
                let child_class = match (attachment, op.calls_attachment && self.use_dominance) {
                    (Some(a), true) => a.dominance_key(&child_att)?,
                    _ if self.use_dominance => self.registry.nodes[id].dominance_key.clone(),
                    _ => Vec::new(),
                };
                let child_state = transition.state;
                let existing = self.registry.find(&child_state, &child_key);
                let child_time = time + duration + EPSILON;
                let is_preferred = self.use_preferred && self.preferred_here.contains(&op_id);
                let child_id = match existing {
                    Some(i) => {
                        let n = &mut self.registry.nodes[i];
                        if child_g >= n.g - 1e-12 || n.h.is_infinite() {
                            continue;
                        }
                        n.g = child_g;
                        n.parent = id;
                        n.op = op_id;
                        n.time = child_time;
                        n.length = length + 1;
                        n.duration = duration;
                        n.indirect = answer_values;
                        n.alternative = alternative;
                        n.att = child_att;
                        n.open = true;
                        i
                    }
                    None => {
                        if let (true, Some(a)) = (self.use_dominance, attachment) {
                            let mut dominated = false;
                            for m in
                                self.registry
                                    .no_costlier_than(&child_state, &child_class, child_g)
                            {
                                if self.registry.nodes[m].g <= child_g {
                                    match a.dominates(&self.registry.nodes[m].att, &child_att)? {
                                        Some(true) => {
                                            dominated = true;
                                            break;
                                        }
                                        Some(false) => {}
                                        None => {
                                            self.use_dominance = false;
                                            break;
                                        }
                                    }
                                }
                            }
                            if dominated {
                                self.stats.pruned_dominated += 1;
                                continue;
                            }
                        }
                        // A lazy search evaluates the child when it is popped; until then
                        // it stands at its parent's h.
                        let h = if self.lazy {
                            Some(self.registry.nodes[id].h)
                        } else {
                            self.h_cache.evaluate(&child_state, &mut self.stats)
                        };
                        self.memory += child_state.heap_bytes() as u64
                            + NODE_OVERHEAD
                            + child_key.len() as u64
                            + child_att.len() as u64;
                        let new_id = self.registry.insert(Node {
                            state: child_state,
                            att: child_att,
                            att_key: child_key,
                            parent: id,
                            op: op_id,
                            g: child_g,
                            h: h.unwrap_or(f64::INFINITY),
                            h_known: !self.lazy,
                            time: child_time,
                            length: length + 1,
                            duration,
                            indirect: answer_values,
                            alternative,
                            dominance_key: child_class,
                            open: h.is_some(),
                        });
                        if h.is_none() {
                            self.stats.dead_ends += 1;
                            continue;
                        }
                        new_id
                    }
                };
                let nodes = &self.registry.nodes;
                let n = &nodes[child_id];
                // The incumbent itself reaches here only when it was reopened more cheaply.
                if task.is_goal(&n.state)
                    && self
                        .incumbent
                        .is_none_or(|b| b == child_id || nodes[b].g > n.g)
                {
                    self.incumbent = Some(child_id);
                    self.report(child_id)?;
                }
                let n = &self.registry.nodes[child_id];
                let priority = self.priority(n.g, n.h);
                self.open.push(priority, child_id, is_preferred, (n.h, n.g));
                self.memory += 48;
            }
        }
        Ok(())
    }
}
