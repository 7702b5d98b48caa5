//! Actions planned stepwise (ABI 1.2, [`Attachment::evaluate_steps`]): the attachment
//! answers an action one step at a time (a navigation action: one roadmap edge), and every
//! step is a search node, so the task search itself runs the motion search, sharing its
//! open list, its duplicate detection and its dominance across every action and start.
//!
//! **In-progress nodes.** Applying a stepwise operator at node `s` applies its start
//! effects (the *mid state*) and asks the attachment for the steps from `s`'s attachment
//! state. A finished step ends the action like an alternative: its values feed the end
//! effects, and the successor is a child of `s` (g, time and plan length counted from
//! `s`). A step in progress becomes an *in-progress node*: the mid state, the step's
//! attachment state, `g = g(s) + w·v` (the weighted values so far), and
//! `h = r + h(t)`, `r` the step's remaining bound and `t` the state the action ends in
//! (its facts do not depend on the values). Its only successors are the next steps of the
//! same call from its attachment state. It is never a goal.
//!
//! **Why A* stays optimal.** Every plan of the stepwise task is the plan of the original
//! task in which each stepwise action took the walk its steps spell, at the same cost (a
//! finished step's values are the action's). An in-progress node's `g` is the cost of its
//! prefix without the cost terms the action's end adds, which are non-negative (the search
//! refuses negative costs, and a step may not lower the weighted values so far), and its
//! `h` is at most what the action still adds (`r`, admissible by the contract) plus what
//! follows the action (`h(t)`, admissible): so `g + h` never exceeds the cost of any
//! completion, A*'s invariant. Duplicates are detected on (mid state, operator,
//! [`Attachment::state_key`]), and dominance compares in-progress nodes only with those of
//! the same mid state and operator, through the attachment's
//! [`Attachment::dominance_key`] and [`Attachment::dominates`] (its promise: every
//! continuation of the action and of the plan from the dominated state is available from
//! the dominating one at no greater cost). That dominance is switched off on its own when
//! the attachment cannot tell, without switching off the one between completed nodes.

use super::SearchError;
use super::driver::Search;
use super::expansion::Applied;
use super::registry::{NODE_OVERHEAD, Node, Progress};
use crate::attachment::{AttachmentState, Call, Request, Step};
use crate::task::{OpId, State};

impl Search<'_> {
    /// The steps of `op` from attachment state `att`, or `None` when the attachment does
    /// not plan `op` stepwise. Whether it does is learnt from the first answer and kept:
    /// an operator the attachment once declined is not asked again.
    pub(super) fn steps_of(
        &mut self,
        op_id: OpId,
        att: &AttachmentState,
    ) -> Result<Option<Vec<Step>>, SearchError> {
        let (Some(attachment), Some(calls)) = (self.attachment, &self.calls) else {
            return Ok(None);
        };
        if self.stepwise[op_id] == Some(false) {
            return Ok(None);
        }
        let task = self.task;
        let op = &task.operators[op_id];
        let (args, trigger_args) = task.call_arguments(op);
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state: att,
            is_heuristic: false,
        };
        let request = Request::everything(calls.weights[op_id].clone());
        let arity = calls.arity;
        let answer = attachment.evaluate_steps(&call, &request)?;
        let bad = |message: String| SearchError::BadStep {
            attachment: attachment.name().to_owned(),
            action: op.display_name(),
            message,
        };
        if answer.is_none() && self.stepwise[op_id] == Some(true) {
            return Err(bad(
                "stopped answering stepwise (an action planned stepwise must stay so)".to_owned(),
            ));
        }
        self.stepwise[op_id] = Some(answer.is_some());
        let Some(steps) = answer else {
            return Ok(None);
        };
        self.stats.step_calls += 1;
        for step in steps.iter().filter(|s| s.feasible) {
            if step.values.len() != arity {
                return Err(bad(format!(
                    "a step of {} values, expected {arity} (one per indirect fluent)",
                    step.values.len()
                )));
            }
            if step.values.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "a feasible step with non-finite values {:?}",
                    step.values
                )));
            }
            if !(step.remaining_bound.is_finite() && step.remaining_bound >= 0.0) {
                return Err(bad(format!(
                    "a remaining bound of {} (must be finite and >= 0)",
                    step.remaining_bound
                )));
            }
        }
        Ok(Some(steps))
    }

    /// Start the stepwise action `applied` from attachment state `att` with its first
    /// `steps`.
    pub(super) fn start_steps(
        &mut self,
        applied: &Applied<'_>,
        steps: &[Step],
    ) -> Result<(), SearchError> {
        let task = self.task;
        let op = &task.operators[applied.op];
        // The state the action ends in: its facts do not depend on the values, so any
        // values give its heuristic (zeros; an end effect that cannot take them leaves 0,
        // which is admissible).
        let zeros = vec![0.0; self.calls.as_ref().map_or(0, |c| c.arity)];
        let h_after = match task.apply_end(op, applied.mid.clone(), applied.duration, Some(&zeros))
        {
            Ok((end, _)) => match self.h_cache.evaluate(&end, &mut self.stats) {
                Some(h) => h,
                None => {
                    self.stats.dead_ends += 1;
                    return Ok(());
                }
            },
            Err(_) => 0.0,
        };
        let progress = Progress {
            op: applied.op,
            start: applied.from,
            g: applied.g,
            time: applied.time,
            length: applied.length,
            duration: applied.duration,
            start_cost: applied.start_cost,
            h_after,
            preferred: applied.preferred,
        };
        self.take_steps(progress, applied.from, applied.mid, 0.0, steps)
    }

    /// Expand the in-progress node `id`: the next steps of its action.
    pub(super) fn expand_progress(&mut self, id: usize) -> Result<(), SearchError> {
        let (progress, att, op, mid, g) = {
            let n = &self.registry.nodes[id];
            let Some(p) = n.progress else {
                return Ok(());
            };
            (p, n.att.clone(), n.op, n.state.clone(), n.g)
        };
        let Some(steps) = self.steps_of(op, &att)? else {
            return Ok(());
        };
        self.take_steps(progress, id, &mid, g - progress.g, &steps)
    }

    /// The successors by `steps`, answered from the attachment state of node `asked`
    /// (the action's start or an in-progress node) whose weighted values so far are
    /// `so_far`.
    fn take_steps(
        &mut self,
        progress: Progress,
        asked: usize,
        mid: &State,
        so_far: f64,
        steps: &[Step],
    ) -> Result<(), SearchError> {
        let op = progress.op;
        let start_state = self.registry.nodes[progress.start].state.clone();
        for (index, step) in steps.iter().enumerate() {
            if !step.feasible {
                self.stats.pruned_infeasible += 1;
                continue;
            }
            if step.finished {
                let applied = Applied {
                    from: progress.start,
                    op,
                    parent_state: &start_state,
                    mid,
                    duration: progress.duration,
                    start_cost: progress.start_cost,
                    g: progress.g,
                    time: progress.time,
                    length: progress.length,
                    preferred: progress.preferred,
                };
                self.add_successor(
                    &applied,
                    Some(index),
                    Some(step.values.clone()),
                    step.state.clone(),
                    Some(asked),
                )?;
            } else {
                self.add_in_progress(progress, op, asked, mid, so_far, index, step)?;
            }
        }
        Ok(())
    }

    /// The in-progress node of step `index` (of those asked at node `parent`).
    #[allow(clippy::too_many_arguments)]
    fn add_in_progress(
        &mut self,
        progress: Progress,
        op: OpId,
        parent: usize,
        mid: &State,
        so_far: f64,
        index: usize,
        step: &Step,
    ) -> Result<(), SearchError> {
        let (Some(attachment), Some(calls)) = (self.attachment, &self.calls) else {
            return Ok(());
        };
        let weights = &calls.weights[op];
        let weighted: f64 = weights.iter().zip(&step.values).map(|(w, v)| w * v).sum();
        if weighted < so_far - 1e-9 * so_far.abs().max(1.0) {
            return Err(SearchError::BadStep {
                attachment: attachment.name().to_owned(),
                action: self.task.operators[op].display_name(),
                message: format!(
                    "a step lowered the weighted cost so far from {so_far} to {weighted}"
                ),
            });
        }
        let remaining = if weights.is_empty() {
            0.0
        } else {
            step.remaining_bound
        };
        self.stats.generated += 1;
        let g = progress.g + weighted.max(0.0);
        let h = remaining + progress.h_after;
        let tag = op_tag(op);
        let mut key = attachment.state_key(&step.state)?;
        key.extend_from_slice(&tag);
        let existing = self.registry.find(mid, &key);
        let id = match existing {
            Some(i) => {
                let n = &mut self.registry.nodes[i];
                if g >= n.g - 1e-12 {
                    return Ok(());
                }
                n.g = g;
                n.h = h;
                n.parent = parent;
                n.att = step.state.clone();
                n.indirect = Some(step.values.clone());
                n.alternative = Some(index);
                n.progress = Some(progress);
                n.open = true;
                i
            }
            None => {
                let mut class = if self.use_step_dominance {
                    attachment.dominance_key(&step.state)?
                } else {
                    Vec::new()
                };
                class.extend_from_slice(&tag);
                if self.use_step_dominance && self.dominated(mid, &class, g, &step.state, true)? {
                    self.stats.pruned_dominated += 1;
                    return Ok(());
                }
                self.stats.in_progress_nodes += 1;
                self.memory += mid.heap_bytes() as u64
                    + NODE_OVERHEAD
                    + key.len() as u64
                    + step.state.len() as u64;
                self.registry.insert(Node {
                    state: mid.clone(),
                    att: step.state.clone(),
                    att_key: key,
                    parent,
                    op,
                    g,
                    h,
                    h_known: true,
                    time: progress.time,
                    length: progress.length,
                    duration: progress.duration,
                    indirect: Some(step.values.clone()),
                    alternative: Some(index),
                    dominance_key: class,
                    open: true,
                    progress: Some(progress),
                    via: None,
                })
            }
        };
        let priority = self.priority(g, h);
        self.open.push(priority, id, progress.preferred, (h, g));
        self.memory += 48;
        Ok(())
    }
}

/// Bytes appended to an in-progress node's keys, so that nodes of different operators
/// with the same mid state never merge or compare.
fn op_tag(op: OpId) -> [u8; 9] {
    let mut tag = [0u8; 9];
    tag[0] = 0xff;
    tag[1..].copy_from_slice(&(op as u64).to_le_bytes());
    tag
}
