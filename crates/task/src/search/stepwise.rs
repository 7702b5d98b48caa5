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
//! attachment state, `g = g(s) + c₀ + w·v` (`c₀` the action's step cost with zero
//! values, `w·v` the weighted values so far), and `h = r + h(t)`, `r` the step's
//! remaining bound and `t` the state the action ends in (its facts do not depend on the
//! values). Its only successors are the next steps of the same walk from its attachment
//! state. It is never a goal. Only operators whose values enter their cost alone are
//! stepwise (`deferred_calls::values_only_cost`).
//!
//! **Walks shared by the targets of one start.** The stepwise operators of one action
//! applied at one node whose mid states agree (they differ in their trigger, which names
//! the call and is not in the state: `goto_region` from one region towards every region) form a *family*: one walk serves them all. The
//! members are asked for their steps from the walk's state in one
//! [`Attachment::evaluate_step_family`] call ([`super::Options::family_steps`]; ABI 1.4):
//! an attachment that answers it shares the steps in progress among the members by
//! construction (one list, one remaining bound per member for each), and one that does
//! not answers each member's [`Attachment::evaluate_steps`], whose steps in progress must
//! agree (checked). Each member's finished steps end the action as that member, and a
//! walk's `h` is the least over the members of their remaining bound plus `h` after them.
//! The first steps from the action's start are asked per operator (when the operator is
//! applied, before its family is known).
//!
//! **Walks shared across starts.** Operators of one action that raise a trigger and whose
//! end is the same (the same duration, end and over-all conditions, and end effects: in
//! the office domain, `goto_region` towards one region from any region; the trigger names
//! the call and is not in the state, [`crate::task::Task::triggers`]) share their
//! in-progress nodes: a node is keyed by the mid state, the end classes of its family ([`end_classes`]),
//! the duration and the start cost terms. So a walk towards c6 that started at s and one that started at c4
//! after a detour from s merge when they reach the same belief, and the costlier is
//! dropped: a detour through a region never costs less than driving through it. The
//! attachment's contract allows it: an in-progress state's steps may depend on the call's
//! target, not on where the action started (what a walk needs of its start travels in its
//! state). Finishing applies the operator of the cheapest path found to the node, from
//! that path's start.
//!
//! **Why A* stays optimal.** Every plan of the stepwise task is the plan of the original
//! task in which each stepwise action took the walk its steps spell, at the same cost (a
//! finished step's values are the action's). An in-progress node's `g` is the cost of its
//! prefix without the cost terms the action's end adds, which are non-negative (the search
//! refuses negative costs, and a step may not lower the weighted values so far), and its
//! `h` is at most what the action still adds (`r`, admissible by the contract) plus what
//! follows the action (`h(t)`, admissible): so `g + h` never exceeds the cost of any
//! completion, A*'s invariant. Duplicates are detected on (shared mid state, tag,
//! [`Attachment::state_key`]), the tag naming the action, duration, start cost and the
//! members' end classes; dominance compares in-progress nodes only with those of the same
//! shared mid state and tag, through the attachment's
//! [`Attachment::dominance_key`] and [`Attachment::dominates`] (its promise: every
//! continuation of the action and of the plan from the dominated state is available from
//! the dominating one at no greater cost). That dominance is switched off on its own when
//! the attachment cannot tell, without switching off the one between completed nodes.

use super::driver::Search;
use super::expansion::Applied;
use super::registry::{Direction, Member, NODE_OVERHEAD, Node, Progress};
use super::{SearchError, StepTaken};
use crate::attachment::{AttachmentState, Call, FamilySteps, Request, Step, StepFamily};
use crate::task::{OpId, State, Task};
use std::sync::Arc;

/// The operators of one family started at a node: the state and key tag their walks are
/// stored under, each member with its first steps, and the first member's application.
type Family<'s> = (State, Vec<u8>, Vec<(Member, Vec<Step>)>, Applied<'s>);

/// The steps a family's members answered from one state.
pub(super) enum Answered {
    /// Each member's own steps (one list per member, in member order), whose steps in
    /// progress must agree.
    PerMember(Vec<Vec<Step>>),
    /// One shared answer (ABI 1.4), its calls in member order.
    Shared(StepFamily),
}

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
        // Steps stand for the action's cost alone: an operator whose values enter its
        // state or conditions, or a cost that is not linear in them, takes alternatives.
        if !super::deferred_calls::values_only_cost(task, op) {
            self.stepwise[op_id] = Some(false);
            return Ok(None);
        }
        let (args, trigger_args) = task.call_arguments(op);
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state: att,
            is_heuristic: false,
        };
        let request = Request::everything(calls.weights[op_id].clone());
        let answer = attachment.evaluate_steps(&call, &request)?;
        self.checked_steps(op_id, answer)
    }

    /// An answer of [`Attachment::evaluate_steps`] for `op_id`, checked (value arity,
    /// finite feasible values, remaining bounds), and whether `op_id` is stepwise learnt
    /// from it.
    fn checked_steps(
        &mut self,
        op_id: OpId,
        answer: Option<Vec<Step>>,
    ) -> Result<Option<Vec<Step>>, SearchError> {
        let arity = self.calls.as_ref().map_or(0, |c| c.arity);
        if answer.is_none() && self.stepwise[op_id] == Some(true) {
            return Err(self.bad_step(
                op_id,
                "stopped answering stepwise (an action planned stepwise must stay so)".to_owned(),
            ));
        }
        self.stepwise[op_id] = Some(answer.is_some());
        let Some(steps) = answer else {
            return Ok(None);
        };
        self.stats.step_calls += 1;
        self.stats
            .count_steps(steps.iter().filter(|s| s.feasible).count());
        for step in steps.iter().filter(|s| s.feasible) {
            check_step(step, arity)
                .and_then(|()| check_bound(step.remaining_bound))
                .map_err(|m| self.bad_step(op_id, m))?;
        }
        Ok(Some(steps))
    }

    /// The steps of every member of a family from attachment state `att`, in one
    /// [`Attachment::evaluate_step_family`] call, checked as [`Search::steps_of`] checks
    /// one member's (each shared walk once, its bound under every member); `None` when a
    /// member is not stepwise.
    fn family_steps_of(
        &mut self,
        members: &[Member],
        att: &AttachmentState,
    ) -> Result<Option<Answered>, SearchError> {
        let (Some(attachment), Some(calls)) = (self.attachment, &self.calls) else {
            return Ok(None);
        };
        let task = self.task;
        let arguments: Vec<(Vec<&str>, Vec<&str>)> = members
            .iter()
            .map(|m| task.call_arguments(&task.operators[m.op]))
            .collect();
        let family: Vec<Call<'_>> = members
            .iter()
            .zip(&arguments)
            .map(|(m, (args, trigger_args))| Call {
                action: &task.operators[m.op].name,
                args,
                trigger_args,
                state: att,
                is_heuristic: false,
            })
            .collect();
        let requests: Vec<Request> = members
            .iter()
            .map(|m| Request::everything(calls.weights[m.op].clone()))
            .collect();
        let arity = calls.arity;
        match attachment.evaluate_step_family(&family, &requests)? {
            FamilySteps::PerCall(answers) => {
                if answers.len() != members.len() {
                    return Err(self.bad_step(
                        members[0].op,
                        format!(
                            "{} answers to a family of {} calls (one per call)",
                            answers.len(),
                            members.len()
                        ),
                    ));
                }
                let mut lists = Vec::with_capacity(members.len());
                for (m, answer) in members.iter().zip(answers) {
                    let Some(steps) = self.checked_steps(m.op, answer)? else {
                        return Ok(None);
                    };
                    lists.push(steps);
                }
                Ok(Some(Answered::PerMember(lists)))
            }
            FamilySteps::Shared(shared) => {
                let first = members[0].op;
                shared
                    .check(members.len())
                    .map_err(|m| self.bad_step(first, format!("a step family with {m}")))?;
                for (w, walk) in shared.walks.iter().enumerate() {
                    if !walk.feasible {
                        continue;
                    }
                    check_step(walk, arity).map_err(|m| self.bad_step(first, m))?;
                    for (c, member) in members.iter().enumerate() {
                        check_bound(shared.bound(c, w)).map_err(|m| self.bad_step(member.op, m))?;
                    }
                }
                for (c, member) in members.iter().enumerate() {
                    for step in shared.finished_of(c).iter().filter(|s| s.feasible) {
                        check_step(step, arity).map_err(|m| self.bad_step(member.op, m))?;
                        check_bound(step.remaining_bound)
                            .map_err(|m| self.bad_step(member.op, m))?;
                    }
                }
                let walks = shared.walks.iter().filter(|w| w.feasible).count();
                for c in 0..members.len() {
                    let finished = shared.finished_of(c).iter().filter(|s| s.feasible);
                    self.stats.count_steps(walks + finished.count());
                }
                self.stats.step_calls += members.len() as u64;
                self.stats.family_answers += members.len() as u64;
                self.stats.family_calls += 1;
                Ok(Some(Answered::Shared(shared)))
            }
        }
    }

    /// Start the stepwise operators applied at one node: `started` holds each one's
    /// application and first steps. Operators of one action whose mid states agree (the
    /// same start, towards different targets: their triggers differ and are not in the
    /// state) form one
    /// *family* whose walks are shared (see the module docs); any other is a family of its
    /// own.
    pub(super) fn start_families(
        &mut self,
        started: Vec<(Applied<'_>, Vec<Step>)>,
    ) -> Result<(), SearchError> {
        let task = self.task;
        let arity = self.calls.as_ref().map_or(0, |c| c.arity);
        let zeros = vec![0.0; arity];
        // (shared state, tag) → members with their first steps.
        let mut families: Vec<Family<'_>> = Vec::new();
        for (applied, steps) in started {
            let op = &task.operators[applied.op];
            // The state the action ends in with zero values: its facts do not depend on the
            // values, so it gives the heuristic after the action, and its step cost is what
            // the in-progress g adds the weighted values so far to (the cost is linear in
            // them), so that walks of different starts compare on their true costs. An end
            // effect that cannot take zeros leaves h 0 and no base, which is admissible.
            let (h_after, base) =
                match task.apply_end(op, applied.mid.clone(), applied.duration, Some(&zeros)) {
                    Ok((end, end_cost)) => {
                        let base = task
                            .step_cost(
                                applied.parent_state,
                                applied.time,
                                applied.length as usize,
                                &crate::task::Transition {
                                    state: end.clone(),
                                    duration: applied.duration,
                                    cost_terms: applied.start_cost + end_cost,
                                },
                            )
                            .unwrap_or(0.0)
                            .max(0.0);
                        match self.h_cache.evaluate(&end, &mut self.stats) {
                            Some(h) => (h, base),
                            None => {
                                self.stats.dead_ends += 1;
                                continue;
                            }
                        }
                    }
                    Err(_) => (0.0, 0.0),
                };
            let member = Member {
                op: applied.op,
                h_after,
                base,
            };
            let (shared, tag) = self.shared_mid(&applied);
            match families
                .iter_mut()
                .find(|(s, t, _, _)| *t == tag && *s == shared)
            {
                Some((_, _, members, first)) => {
                    first.preferred |= applied.preferred;
                    members.push((member, steps));
                }
                None => families.push((shared, tag, vec![(member, steps)], applied)),
            }
        }
        for (shared, mut tag, members, first) in families {
            // The family's tag names its members' end classes, so that families of other
            // starts with the same ends share walks with it.
            let mut ends: Vec<u32> = members.iter().map(|(m, _)| self.end_class[m.op]).collect();
            ends.sort_unstable();
            ends.dedup();
            for e in &ends {
                tag.extend_from_slice(&e.to_le_bytes());
            }
            let (members, lists): (Vec<Member>, Vec<Vec<Step>>) = members.into_iter().unzip();
            let base = members.iter().map(|m| m.base).fold(f64::INFINITY, f64::min);
            let progress = Progress {
                base: if base.is_finite() { base } else { 0.0 },
                members: Arc::from(members),
                start: first.from,
                g: first.g,
                time: first.time,
                length: first.length,
                duration: first.duration,
                start_cost: first.start_cost,
                preferred: first.preferred,
                tag_len: tag.len(),
            };
            let answered = Answered::PerMember(lists);
            self.take_steps(&progress, first.from, &shared, &tag, 0.0, &answered)?;
        }
        Ok(())
    }

    /// The state and key tag under which the in-progress nodes of `applied` are stored:
    /// its mid state and its action, duration and start cost terms when it raises a
    /// trigger (see the module docs; [`Search::start_families`] appends the family's end
    /// classes), else its mid state and a tag of the operator alone.
    fn shared_mid(&self, applied: &Applied<'_>) -> (State, Vec<u8>) {
        let op = &self.task.operators[applied.op];
        let mut tag = vec![0xff];
        if op.attachment_trigger.is_some() {
            tag.extend_from_slice(op.name.as_bytes());
            tag.push(0);
            tag.extend_from_slice(&applied.duration.to_bits().to_le_bytes());
            tag.extend_from_slice(&applied.start_cost.to_bits().to_le_bytes());
        } else {
            tag.push(0xfe);
            tag.extend_from_slice(&(applied.op as u64).to_le_bytes());
        }
        (applied.mid.clone(), tag)
    }

    /// Whether in-progress node `id` was reached over a node a cheaper path has since
    /// rewritten (`add_in_progress`): its progress then names the old path's start and
    /// members while its parents lead along the new one, so finishing it would record a
    /// walk from another start than its operator's. It is not expanded: the rewritten
    /// node, reopened at its lower g, reaches it again (more cheaply) and rewrites it.
    fn is_stale(&self, id: usize) -> bool {
        let nodes = &self.registry.nodes;
        let mut at = id;
        while nodes[at].progress.is_some() {
            let parent = nodes[at].parent;
            if nodes[at].parent_generation != nodes[parent].generation {
                return true;
            }
            at = parent;
        }
        false
    }

    /// Expand the in-progress node `id`: the next steps of its family's members (none
    /// when it is stale, [`Search::is_stale`]).
    pub(super) fn expand_progress(&mut self, id: usize) -> Result<(), SearchError> {
        if self.is_stale(id) {
            self.stats.stale_steps += 1;
            return Ok(());
        }
        let (progress, att, shared, g, tag) = {
            let n = &self.registry.nodes[id];
            let Some(p) = &n.progress else {
                return Ok(());
            };
            let tag = n.att_key[n.att_key.len() - p.tag_len..].to_vec();
            (p.clone(), n.att.clone(), self.registry.state(id), n.g, tag)
        };
        let answered = if self.options.family_steps {
            let Some(answered) = self.family_steps_of(&progress.members, &att)? else {
                return Ok(());
            };
            answered
        } else {
            let mut lists = Vec::with_capacity(progress.members.len());
            for m in progress.members.iter() {
                let Some(steps) = self.steps_of(m.op, &att)? else {
                    return Ok(());
                };
                lists.push(steps);
            }
            Answered::PerMember(lists)
        };
        self.take_steps(
            &progress,
            id,
            &shared,
            &tag,
            g - progress.g - progress.base,
            &answered,
        )
    }

    /// The successors by the steps `answered` (one list per member of the family, or one
    /// shared answer), answered from the attachment state of node `asked` (the action's
    /// start or an in-progress node) whose weighted values so far are `so_far`: each
    /// member's finished steps end the action as that member, and the steps in progress,
    /// which every member must answer alike (checked when answered per member; one list
    /// when shared), continue the family.
    fn take_steps(
        &mut self,
        progress: &Progress,
        asked: usize,
        shared: &State,
        tag: &[u8],
        so_far: f64,
        answered: &Answered,
    ) -> Result<(), SearchError> {
        let task = self.task;
        let start_state = self.registry.state(progress.start);
        for (i, member) in progress.members.iter().enumerate() {
            let op = &task.operators[member.op];
            let (own, shared_finished): (&[Step], &[Step]) = match answered {
                Answered::PerMember(lists) => (lists.get(i).map_or(&[][..], |l| &l[..]), &[]),
                Answered::Shared(family) => (&[], family.finished_of(i)),
            };
            let mut finished = own
                .iter()
                .filter(|s| s.finished)
                .chain(shared_finished)
                .peekable();
            if finished.peek().is_none() {
                continue;
            }
            // The operator's own mid state, which its end effects apply to.
            let Ok((mid, _, _)) = task.apply_start(op, &start_state) else {
                continue;
            };
            let applied = Applied {
                from: progress.start,
                op: member.op,
                parent_state: &start_state,
                mid: &mid,
                duration: progress.duration,
                start_cost: progress.start_cost,
                g: progress.g,
                time: progress.time,
                length: progress.length,
                preferred: progress.preferred,
            };
            for (position, step) in finished.enumerate() {
                if !step.feasible {
                    self.stats.pruned_infeasible += 1;
                    continue;
                }
                self.weighted_not_below(member.op, &step.values, so_far)?;
                let walk = self.walk_to(asked, position);
                self.add_successor(
                    &applied,
                    Some(position),
                    Some(step.values.clone()),
                    step.state.clone(),
                    Some(walk),
                )?;
            }
        }
        // The walks on: alike for every member (checked when answered per member), each
        // member's remaining bound its own.
        let lists = match answered {
            Answered::PerMember(lists) => lists,
            Answered::Shared(family) => {
                let mut bounds: Vec<f64> = vec![f64::INFINITY; family.walks.len()];
                for (i, member) in progress.members.iter().enumerate() {
                    for (w, b) in bounds.iter_mut().enumerate() {
                        *b = b.min(family.bound(i, w) + member.h_after);
                    }
                }
                let walks: Vec<&Step> = family.walks.iter().collect();
                return self.walks_on(progress, asked, shared, tag, so_far, walks, bounds);
            }
        };
        let Some(first) = lists.first() else {
            return Ok(());
        };
        let walks: Vec<&Step> = first.iter().filter(|s| !s.finished).collect();
        let mut bounds: Vec<f64> = vec![f64::INFINITY; walks.len()];
        for (member, list) in progress.members.iter().zip(lists) {
            let mine: Vec<&Step> = list.iter().filter(|s| !s.finished).collect();
            let alike = mine.len() == walks.len()
                && mine.iter().zip(&walks).all(|(a, b)| {
                    a.feasible == b.feasible && a.values == b.values && a.state == b.state
                });
            if !alike {
                return Err(self.bad_step(
                    member.op,
                    format!(
                        "steps in progress that differ from those of {} from the same state (an action's walk on may depend on its target only through its remaining bound)",
                        task.operators[progress.members[0].op].display_name()
                    ),
                ));
            }
            for (b, step) in bounds.iter_mut().zip(&mine) {
                *b = b.min(step.remaining_bound + member.h_after);
            }
        }
        self.walks_on(progress, asked, shared, tag, so_far, walks, bounds)
    }

    /// The in-progress successors by the steps in progress `walks`, each with its `h`
    /// (the least over the members of its remaining bound plus `h` after them).
    #[allow(clippy::too_many_arguments)]
    fn walks_on(
        &mut self,
        progress: &Progress,
        asked: usize,
        shared: &State,
        tag: &[u8],
        so_far: f64,
        walks: Vec<&Step>,
        bounds: Vec<f64>,
    ) -> Result<(), SearchError> {
        for (position, (step, h)) in walks.into_iter().zip(bounds).enumerate() {
            if !step.feasible {
                self.stats.pruned_infeasible += 1;
                continue;
            }
            if !h.is_finite() {
                continue; // no member can finish from there
            }
            self.add_in_progress(progress, asked, shared, tag, so_far, position, step, h)?;
        }
        Ok(())
    }

    /// A step's answer that breaks the contract, as an error naming `op`.
    fn bad_step(&self, op: OpId, message: String) -> SearchError {
        SearchError::BadStep {
            attachment: self.attachment.map_or("", |a| a.name()).to_owned(),
            action: self.task.operators[op].display_name(),
            message,
        }
    }

    /// The weighted cost of a step's `values` for `op`, refused when it is below the
    /// walk's cost so far `so_far` (a step never lowers it, in progress or finished).
    fn weighted_not_below(
        &self,
        op: OpId,
        values: &[f64],
        so_far: f64,
    ) -> Result<f64, SearchError> {
        let weights = self.calls.as_ref().map_or(&[][..], |c| &c.weights[op][..]);
        let weighted: f64 = weights.iter().zip(values).map(|(w, v)| w * v).sum();
        if weighted < so_far - 1e-9 * so_far.abs().max(1.0) {
            return Err(self.bad_step(
                op,
                format!(
                    "a step whose weighted values ({weighted}) are below the cost so far ({so_far})"
                ),
            ));
        }
        Ok(weighted)
    }

    /// The steps of a walk that finishes with the finished step at position `last` of
    /// those asked at node `asked`: back through the in-progress nodes to the action's
    /// start, as they stand now.
    fn walk_to(&self, asked: usize, last: usize) -> Arc<[StepTaken]> {
        let nodes = &self.registry.nodes;
        let mut walk = Vec::new();
        let mut index = last;
        let mut at = asked;
        loop {
            walk.push(StepTaken {
                state: nodes[at].att.clone(),
                index,
            });
            if nodes[at].progress.is_none() {
                break;
            }
            index = nodes[at].alternative.unwrap_or(0);
            at = nodes[at].parent;
        }
        walk.reverse();
        Arc::from(walk)
    }

    /// The in-progress node of step `index` (of those asked at node `parent`).
    #[allow(clippy::too_many_arguments)]
    fn add_in_progress(
        &mut self,
        progress: &Progress,
        parent: usize,
        mid: &State,
        tag: &[u8],
        so_far: f64,
        index: usize,
        step: &Step,
        h: f64,
    ) -> Result<(), SearchError> {
        let Some(attachment) = self.attachment else {
            return Ok(());
        };
        let op = progress.members[0].op;
        let weighted = self.weighted_not_below(op, &step.values, so_far)?;
        self.stats.generated += 1;
        let g = progress.g + progress.base + weighted.max(0.0);
        let mut key = attachment.state_key(&step.state)?;
        key.extend_from_slice(tag);
        // Hashed once for the duplicate lookup, the dominance group and the insert.
        let hashed = self.registry.hash(mid, &key);
        let existing = self.registry.find_hashed(hashed, mid, &key, true);
        let parent_generation = self.registry.nodes[parent].generation;
        let id = match existing {
            Some(i) => {
                let n = &mut self.registry.nodes[i];
                if g >= n.g - 1e-12 {
                    return Ok(());
                }
                n.g = g;
                n.h = h;
                n.op = op;
                n.parent = parent;
                // What was reached from the old path is stale now (`is_stale`).
                n.generation = n.generation.wrapping_add(1);
                n.parent_generation = parent_generation;
                n.att = step.state.clone();
                n.indirect = Some(step.values.clone());
                n.alternative = Some(index);
                n.progress = Some(progress.clone());
                n.open = true;
                // Its dominance class keeps the bounds of the state it now has.
                let bounds = self.bounds_of(&step.state, true)?;
                self.registry.rewrite_bounds(i, bounds.as_ref());
                i
            }
            None => {
                let mut class = if self.use_step_dominance {
                    attachment.dominance_key(&step.state)?
                } else {
                    Vec::new()
                };
                class.extend_from_slice(tag);
                let bounds = self.bounds_of(&step.state, true)?;
                // Found once for both scans (nothing is stored between them).
                let group = if self.use_step_dominance {
                    self.registry.group_ref_probed(mid, hashed.probe(), &class)
                } else {
                    None
                };
                if self.use_step_dominance
                    && self.dominated_in(group, g, &step.state, bounds.as_ref(), true)?
                {
                    self.stats.pruned_dominated += 1;
                    return Ok(());
                }
                self.stats.in_progress_nodes += 1;
                // With exact comparisons (no slack) the new walk supersedes the costlier
                // stored ones it dominates, as the exact search's kept sets do: they are
                // closed and no longer compared with, which keeps the classes small (with
                // a slack, dominance is not transitive within the bound, so nothing is).
                if self.use_step_dominance
                    && self.options.step_slack == 0.0
                    && let Some(group) = group
                {
                    let mut gone = Vec::new();
                    let mut candidates = self.registry.candidates(
                        Some(group),
                        g,
                        true,
                        bounds.as_ref(),
                        Direction::NewDominatesMember,
                    );
                    let mut failure = None;
                    for m in candidates.by_ref() {
                        let other = &self.registry.nodes[m];
                        if other.g < g {
                            continue;
                        }
                        self.stats.dominates_calls += 1;
                        match attachment.dominates(&step.state, &other.att) {
                            Ok(Some(true)) => gone.push(m),
                            Ok(Some(false)) => {}
                            Ok(None) => {
                                self.use_step_dominance = false;
                                break;
                            }
                            Err(e) => {
                                failure = Some(e);
                                break;
                            }
                        }
                    }
                    self.stats.ruled_out_by_bounds += candidates.ruled_out;
                    if let Some(e) = failure {
                        return Err(e.into());
                    }
                    if !gone.is_empty() {
                        for &m in &gone {
                            self.registry.nodes[m].open = false;
                        }
                        self.stats.superseded += gone.len() as u64;
                        self.registry.forget(group, &gone);
                    }
                }
                self.memory += mid.heap_bytes() as u64
                    + NODE_OVERHEAD
                    + key.len() as u64
                    + step.state.len() as u64;
                self.registry.insert_hashed(
                    Node {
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
                        progress: Some(progress.clone()),
                        walk: None,
                        generation: 0,
                        parent_generation,
                        preferred: Vec::new(),
                    },
                    mid,
                    bounds.as_ref(),
                    hashed,
                )
            }
        };
        let priority = self.priority(g, h);
        self.open.push(priority, id, progress.preferred, (h, g));
        self.memory += 48;
        Ok(())
    }
}

/// A step's values checked: one per indirect fluent (`arity`), finite when feasible.
fn check_step(step: &Step, arity: usize) -> Result<(), String> {
    if step.values.len() != arity {
        return Err(format!(
            "a step of {} values, expected {arity} (one per indirect fluent)",
            step.values.len()
        ));
    }
    if step.feasible && step.values.iter().any(|v| !v.is_finite()) {
        return Err(format!(
            "a feasible step with non-finite values {:?}",
            step.values
        ));
    }
    Ok(())
}

/// A remaining bound checked: non-negative or infinite, never NaN.
fn check_bound(bound: f64) -> Result<(), String> {
    if bound.is_nan() || bound < 0.0 {
        return Err(format!(
            "a remaining bound of {bound} (must be >= 0, or infinite where the action cannot end)"
        ));
    }
    Ok(())
}

/// Per operator, its end class: operators of one action that raise a trigger and have
/// the same duration, end and over-all conditions and end effects share a class (see the
/// module docs); any other operator has one of its own.
pub(super) fn end_classes(task: &Task) -> Vec<u32> {
    // What an operator's end is; `None` for an operator that raises no trigger (it shares
    // nothing).
    type End<'t> = (
        &'t [crate::task::Effect],
        &'t crate::task::Condition,
        &'t crate::task::Condition,
        &'t Option<crate::task::Expr>,
    );
    fn end_of(op: &crate::task::Operator) -> Option<End<'_>> {
        op.attachment_trigger?;
        Some((&op.eff_end, &op.over_all, &op.pre_end, &op.duration))
    }
    let ends: Vec<_> = task.operators.iter().map(end_of).collect();
    let mut classes: Vec<u32> = Vec::with_capacity(task.operators.len());
    // The first operator of each class, by action name.
    let mut representatives: std::collections::HashMap<&str, Vec<usize>> = Default::default();
    for (id, op) in task.operators.iter().enumerate() {
        let shared = ends[id].as_ref().and_then(|end| {
            representatives
                .get(op.name.as_str())?
                .iter()
                .find(|&&r| ends[r].as_ref() == Some(end))
                .map(|&r| classes[r])
        });
        let class = match shared {
            Some(class) => class,
            None => {
                if ends[id].is_some() {
                    representatives
                        .entry(op.name.as_str())
                        .or_default()
                        .push(id);
                }
                u32::try_from(id).unwrap_or(u32::MAX)
            }
        };
        classes.push(class);
    }
    classes
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// On the office domain the navigation operators towards one region share their end
    /// class whatever region they start from (a detour through a region then merges with
    /// driving through it), and towards different regions they do not. The grounder keeps
    /// no update of the trigger, so the ends carry no reset to set aside; the classes once
    /// required one and every operator was a class of its own, which left the walks of
    /// every start apart (office c2, d = 0.5, ε = 0.5: 208,877 nodes expanded, 38,133
    /// with the classes shared). Triggers now leave the state (`Task::triggers`).
    #[test]
    fn navigation_towards_one_region_shares_its_end_from_every_start() {
        let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let d = std::fs::read_to_string(root.join("domains/office.pddl")).unwrap();
        let p = std::fs::read_to_string(root.join("domains/office/c2.pddl")).unwrap();
        let domain = tmpnav_pddl::parse_domain(&d, "office.pddl").unwrap();
        let problem = tmpnav_pddl::parse_problem(&p, "c2.pddl").unwrap();
        let indirect = ["external".to_owned(), "bound".to_owned()];
        let task =
            crate::ground::ground_with_roles(&domain, &problem, Some((&indirect, "triggered")))
                .unwrap();
        let classes = end_classes(&task);
        let navigation: Vec<(usize, String, String)> = task
            .operators
            .iter()
            .enumerate()
            .filter(|(_, op)| op.name == "goto_region")
            .map(|(id, op)| {
                let name = op.display_name();
                let args: Vec<&str> = name.trim_matches(['(', ')']).split(' ').collect();
                (id, args[2].to_owned(), args[3].to_owned())
            })
            .collect();
        assert!(navigation.len() >= 100, "{} operators", navigation.len());
        for (a, from_a, to_a) in &navigation {
            for (b, from_b, to_b) in &navigation {
                assert_eq!(
                    classes[*a] == classes[*b],
                    to_a == to_b,
                    "goto_region {from_a} {to_a} and {from_b} {to_b}"
                );
            }
        }
    }
}
