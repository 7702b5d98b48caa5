//! Expanding one node: its applicable operators, one successor per feasible attachment
//! alternative, duplicate detection and reopening, dominance pruning, and the push onto the
//! open list.

use super::SearchError;
use super::driver::Search;
use super::registry::{Direction, GroupRef, NODE_OVERHEAD, Node};
use crate::attachment::{AttachmentState, DominanceBounds};
use crate::task::{EPSILON, OpId};

impl Search<'_> {
    /// Generate the successors of node `id` (already closed and counted as expanded).
    pub(super) fn expand(&mut self, id: usize) -> Result<(), SearchError> {
        let task = self.task;
        let parent_state = self.registry.state(id);
        let (parent_att, parent_key, g, time, length) = {
            let n = &self.registry.nodes[id];
            (n.att.clone(), n.att_key.clone(), n.g, n.time, n.length)
        };
        self.successors
            .applicable(task, &parent_state, &mut self.applicable);
        self.preferred_here.clear();
        if self.use_preferred {
            if !self.h_cache.by_state {
                let node = &self.registry.nodes[id];
                self.preferred_here.extend_from_slice(&node.preferred);
            } else if let Some((_, pref)) = self.h_cache.cache.get(&parent_state) {
                self.preferred_here.extend_from_slice(pref);
            }
        }
        self.add_landmark_preferred(id, &parent_state);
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
                        && self.stepwise[o] == Some(false)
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
        // The mid states of the operators applied here, kept for the stepwise ones, which
        // start together once every operator is seen (`stepwise.rs`).
        let mids: Vec<Option<(crate::task::State, f64, f64)>> = applicable
            .iter()
            .map(|&o| task.apply_start(&task.operators[o], parent_state).ok())
            .collect();
        let mut started = Vec::new();
        for (&op_id, applied_start) in applicable.iter().zip(&mids) {
            let op = &task.operators[op_id];
            let Some((mid, duration, start_cost)) = applied_start else {
                continue;
            };
            let (duration, start_cost) = (*duration, *start_cost);
            let preferred = self.use_preferred && self.preferred_here.contains(&op_id);
            let applied = Applied {
                from: id,
                op: op_id,
                parent_state,
                mid,
                duration,
                start_cost,
                g,
                time,
                length,
                preferred,
            };
            // A stepwise operator starts here, with its family, and is never deferred: its
            // first steps are what a deferred entry would wait for.
            if op.calls_attachment
                && let Some(steps) = self.steps_of(op_id, parent_att)?
            {
                started.push((applied, steps));
                continue;
            }
            if defer
                && op.calls_attachment
                && self.defer(
                    id,
                    op_id,
                    parent_state,
                    parent_key,
                    (mid, duration, start_cost),
                    (g, time, length),
                    preferred,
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
                self.add_successor(&applied, alternative, answer_values, child_att, None)?;
            }
        }
        if !started.is_empty() {
            self.start_families(started)?;
        }
        Ok(())
    }

    /// The successor of `applied` with the indirect values `answer_values` (an attachment's
    /// alternative or step `alternative`, `None` without a call) and attachment state
    /// `child_att`: duplicate detection and reopening, dominance pruning, the heuristic,
    /// the goal test and the push. `walk`: the steps of a stepwise action it ends.
    pub(super) fn add_successor(
        &mut self,
        applied: &Applied<'_>,
        alternative: Option<usize>,
        answer_values: Option<Vec<f64>>,
        child_att: AttachmentState,
        walk: Option<std::sync::Arc<[super::StepTaken]>>,
    ) -> Result<(), SearchError> {
        let task = self.task;
        let attachment = self.attachment;
        let op_id = applied.op;
        let op = &task.operators[op_id];
        let (g, time, length, duration) =
            (applied.g, applied.time, applied.length, applied.duration);
        let id = applied.from;
        let (child_state, end_cost) =
            match task.apply_end_from(op, applied.mid, duration, answer_values.as_deref()) {
                Ok(x) => x,
                Err(_) => return Ok(()),
            };
        self.stats.generated += 1;
        let transition = crate::task::Transition {
            state: child_state,
            duration,
            cost_terms: applied.start_cost + end_cost,
        };
        let Some(step) = task.step_cost(applied.parent_state, time, length as usize, &transition)
        else {
            return Ok(());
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
            _ => self.registry.nodes[id].att_key.clone(),
        };
        // The dominance class, asked only for new attachment states and only while
        // dominance pruning is on.
        let child_class = match (attachment, op.calls_attachment && self.use_dominance) {
            (Some(a), true) => a.dominance_key(&child_att)?,
            _ if self.use_dominance => self.registry.nodes[id].dominance_key.clone(),
            _ => Vec::new(),
        };
        let child_state = transition.state;
        let hash = self.registry.hash(&child_state, &child_key);
        let existing = self
            .registry
            .find_hashed(hash, &child_state, &child_key, false);
        let child_time = time + duration + EPSILON;
        let child_id = match existing {
            Some(i) => {
                let n = &mut self.registry.nodes[i];
                if child_g >= n.g - 1e-12 || n.h.is_infinite() {
                    return Ok(());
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
                n.walk = walk;
                n.open = true;
                // Its dominance class keeps the bounds of the state it now has.
                let bounds = self.bounds_of(&self.registry.nodes[i].att, false)?;
                self.registry.rewrite_bounds(i, bounds.as_ref());
                i
            }
            None => {
                let child_bounds = self.bounds_of(&child_att, false)?;
                if self.use_dominance
                    && self.dominated(
                        &child_state,
                        &child_class,
                        child_g,
                        &child_att,
                        child_bounds.as_ref(),
                        false,
                    )?
                {
                    self.stats.pruned_dominated += 1;
                    return Ok(());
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
                let new_id = self.registry.insert_hashed(
                    Node {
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
                        progress: None,
                        walk,
                        generation: 0,
                        parent_generation: self.registry.nodes[id].generation,
                        preferred: self.h_cache.take_preferred(),
                    },
                    &child_state,
                    child_bounds.as_ref(),
                    hash,
                );
                if h.is_none() {
                    self.stats.dead_ends += 1;
                    return Ok(());
                }
                new_id
            }
        };
        let nodes = &self.registry.nodes;
        let n = &nodes[child_id];
        // The incumbent itself reaches here only when it was reopened more cheaply.
        if task.is_goal(&child_state)
            && self
                .incumbent
                .is_none_or(|b| b == child_id || nodes[b].g > n.g)
        {
            self.incumbent = Some(child_id);
            self.report(child_id)?;
        }
        let n = &self.registry.nodes[child_id];
        let priority = self.priority(n.g, n.h);
        self.open
            .push(priority, child_id, applied.preferred, (n.h, n.g));
        self.memory += 48;
        self.push_landmark_queues(id, op_id, child_id, applied.preferred, &child_state);
        Ok(())
    }

    /// The [`DominanceBounds`] of attachment state `att` for the dominance of in-progress
    /// nodes (`in_progress`) or of the others, when that dominance is on and
    /// [`super::Options::dominance_bounds`] lets the search ask for them.
    pub(super) fn bounds_of(
        &self,
        att: &[u8],
        in_progress: bool,
    ) -> Result<Option<DominanceBounds>, SearchError> {
        let on = if in_progress {
            self.use_step_dominance
        } else {
            self.use_dominance
        };
        match self.attachment {
            Some(a) if on && self.options.dominance_bounds => Ok(a.dominance_bounds(att)?),
            _ => Ok(None),
        }
    }

    /// Whether a stored node of `state` and dominance class `class`, no costlier than
    /// `g` (in progress: no costlier than `(1 + step_slack)·g`), has an attachment state
    /// that dominates `att` (`in_progress`: among the nodes of a stepwise action, whose
    /// dominance is switched off on its own). The first "cannot tell" switches that
    /// dominance off. A stored node that `bounds` (those of `att`) rule out is not asked:
    /// by [`DominanceBounds`]' promise it would answer no.
    pub(super) fn dominated(
        &mut self,
        state: &crate::task::State,
        class: &[u8],
        g: f64,
        att: &[u8],
        bounds: Option<&DominanceBounds>,
        in_progress: bool,
    ) -> Result<bool, SearchError> {
        if self.attachment.is_none() {
            return Ok(false);
        }
        let group = self.registry.group_ref(state, class);
        self.dominated_in(group, g, att, bounds, in_progress)
    }

    /// [`Search::dominated`] in the dominance group `group`, the [`Registry::group_ref`]
    /// of the state and class (found once for the scans of one new node).
    ///
    /// [`Registry::group_ref`]: super::registry::Registry::group_ref
    pub(super) fn dominated_in(
        &mut self,
        group: Option<GroupRef>,
        g: f64,
        att: &[u8],
        bounds: Option<&DominanceBounds>,
        in_progress: bool,
    ) -> Result<bool, SearchError> {
        let Some(a) = self.attachment else {
            return Ok(false);
        };
        let Some(group) = group else {
            // No stored node of this state and class: none to compare with.
            return Ok(false);
        };
        // In-progress nodes compare within the slack (see `Options::step_slack`).
        let limit = if in_progress {
            g * (1.0 + self.options.step_slack)
        } else {
            g
        };
        let mut candidates = self.registry.candidates(
            Some(group),
            limit,
            in_progress,
            bounds,
            Direction::MemberDominatesNew,
        );
        let mut verdict = Ok(None);
        // Every member yielded was stored at a cost of at most `limit`, and a node's g only
        // ever falls (it is rewritten by strictly cheaper paths only), so each is within
        // the limit: its state is read from the group, without touching its node.
        while let Some(m) = candidates.next() {
            debug_assert!(self.registry.nodes[m].g <= limit);
            let Some(other) = candidates.last_att() else {
                break;
            };
            debug_assert!(*other == self.registry.nodes[m].att);
            self.stats.dominates_calls += 1;
            match a.dominates(other, att) {
                Ok(Some(false)) => {}
                Ok(Some(true)) => {
                    verdict = Ok(Some((m, candidates.last_at)));
                    break;
                }
                Ok(None) => {
                    verdict = Err(None);
                    break;
                }
                Err(e) => {
                    verdict = Err(Some(e));
                    break;
                }
            }
        }
        self.stats.ruled_out_by_bounds += candidates.ruled_out;
        match verdict {
            Ok(Some((m, at))) => {
                self.registry.note_pruner(group, m, at);
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(Some(e)) => Err(e.into()),
            Err(None) => {
                if in_progress {
                    self.use_step_dominance = false;
                } else {
                    self.use_dominance = false;
                }
                Ok(false)
            }
        }
    }
}

/// An operator applied at a node, its start half done: what every successor of the
/// application shares.
pub(super) struct Applied<'s> {
    /// The node it is applied at.
    pub(super) from: usize,
    pub(super) op: OpId,
    pub(super) parent_state: &'s crate::task::State,
    /// The state after the start effects.
    pub(super) mid: &'s crate::task::State,
    pub(super) duration: f64,
    pub(super) start_cost: f64,
    /// The g, time and plan length of `from`.
    pub(super) g: f64,
    pub(super) time: f64,
    pub(super) length: u32,
    /// Whether the operator is preferred at `from`.
    pub(super) preferred: bool,
}
