//! Concurrent schedules: the sequential plan the search returns, lifted to a partial order
//! and scheduled at earliest start times.
//!
//! **The partial order.** Every action is two happenings, its start and its end. Each
//! happening *reads* the facts and fluents of its own condition, of the action's `over all`
//! condition (so that nothing that touches an invariant can run inside the interval), of
//! its conditional effects' conditions and of the right-hand sides of its numeric and cost
//! effects (a start also reads what its duration reads), and *writes* the facts it adds or
//! deletes and the fluents it updates (those the state keeps and those it drops). Two
//! happenings of different actions *interfere* when one writes a fact the other reads or
//! writes, when one writes a fluent the other reads, when both write a fluent and not both
//! additively (`increase`/`decrease`, which commute), when both call the attachment (its
//! state is threaded through the plan in order) or when both are instances of the same
//! ground operator. For every pair of interfering happenings, the one earlier in the
//! sequential plan is ordered before the other, ε = [`EPSILON`] apart (VAL's separation,
//! `Validate -t 0.001`). Happenings that do not interfere commute, so every schedule that
//! keeps these orderings reaches, happening by happening, the states the sequential plan
//! reaches (with the happenings in another order), and every `over all` condition holds
//! throughout its interval: what could break it is ordered outside.
//!
//! **The schedule.** The happenings form a simple temporal network: an action's end is its
//! start plus its duration, and each ordering says the later happening comes at least ε
//! after the earlier one. Every ordering points forward in the sequential plan, so the
//! network's earliest solution is computed in one pass over the actions in plan order
//! (each start as early as its orderings and time 0 allow), with one amendment: no two
//! happenings share a time. A start or end that would coincide with one placed before
//! moves on by ε, so that validity never rests on VAL's rules for simultaneous happenings
//! (and the lifted validator, which does not judge those, can check every schedule). Times are whole milliseconds
//! (the 0.001 grid of plan files), so that the times VAL reads are the times checked.
//!
//! Tasks without durative actions are left as they are: their `total-time` counts actions.
//!
//! **What is optimal.** The search's costs, bounds and proofs of optimality are over
//! sequential schedules. With a `total-time` metric the scheduled plan's metric (reported)
//! can be lower than the sequential one and even than the search's proven bound: it is not
//! proven optimal among concurrent schedules.

use crate::search::{Plan, PlanStep};
use crate::task::{
    Condition, EPSILON, Effect, Expr, FactId, FluentId, Metric, NumericOp, Sense, Task,
};

/// A happening of an action: its start or its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Snap {
    /// The start (the happening of an instantaneous action).
    Start,
    /// The end.
    End,
}

/// One ordering of the partial order: `before` comes at least ε before `after`. Steps are
/// positions in the sequential plan (and in [`Schedule::plan`], which keeps that order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ordering {
    /// The earlier happening: (step, snap).
    pub before: (usize, Snap),
    /// The later happening: (step, snap).
    pub after: (usize, Snap),
}

/// A plan scheduled concurrently.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// The plan with the new start times, steps in the sequential plan's order; its
    /// `metric` and `makespan` are the scheduled plan's.
    pub plan: Plan,
    /// The partial order the schedule keeps (every interfering pair of happenings).
    pub orderings: Vec<Ordering>,
    /// The makespan of the sequential plan.
    pub sequential_makespan: f64,
    /// The metric of the sequential plan.
    pub sequential_metric: f64,
}

/// A plan that could not be scheduled: replaying it failed, which means it is not a plan
/// of the task.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// A step does not apply after the ones before it.
    #[error("step {step} `{action}` does not apply after the steps before it: {why}")]
    Inapplicable {
        /// Position in the plan.
        step: usize,
        /// The action.
        action: String,
        /// Why.
        why: String,
    },
    /// The metric reads a fluent without a value at the end of the plan.
    #[error("the metric is undefined at the end of the plan (a fluent it reads has no value)")]
    UndefinedMetric,
}

/// What one happening reads and writes (sorted, deduplicated).
#[derive(Debug, Default)]
struct Access {
    read_facts: Vec<FactId>,
    written_facts: Vec<FactId>,
    read_fluents: Vec<FluentId>,
    /// (fluent, whether every update of it here is additive).
    written_fluents: Vec<(FluentId, bool)>,
    /// Fluents the state does not keep ([`crate::task::DroppedUpdate::target`]).
    written_dropped: Vec<(usize, bool)>,
    calls_attachment: bool,
}

impl Access {
    fn read_condition(&mut self, c: &Condition) {
        c.facts_mentioned(&mut self.read_facts);
        c.fluents_read(&mut self.read_fluents);
    }

    fn read_expr(&mut self, e: &Expr) {
        e.fluents_read(&mut self.read_fluents);
    }

    fn effects(&mut self, effects: &[Effect]) {
        for e in effects {
            self.read_condition(&e.condition);
            self.written_facts.extend_from_slice(&e.adds);
            self.written_facts.extend_from_slice(&e.dels);
            for n in &e.numeric {
                self.read_expr(&n.expr);
                self.written_fluents.push((n.fluent, additive(n.op)));
            }
            for (_, expr) in &e.cost {
                self.read_expr(expr);
            }
            for d in &e.dropped {
                self.read_expr(&d.expr);
                self.written_dropped.push((d.target, additive(d.op)));
            }
        }
    }

    fn finish(mut self) -> Self {
        for v in [
            &mut self.read_facts,
            &mut self.written_facts,
            &mut self.read_fluents,
        ] {
            v.sort_unstable();
            v.dedup();
        }
        self.written_fluents = merge_writes(self.written_fluents);
        self.written_dropped = merge_writes(self.written_dropped);
        self
    }
}

fn additive(op: NumericOp) -> bool {
    matches!(op, NumericOp::Increase | NumericOp::Decrease)
}

/// One entry per target, additive only when every update of it is.
fn merge_writes(mut writes: Vec<(usize, bool)>) -> Vec<(usize, bool)> {
    writes.sort_unstable();
    let mut out: Vec<(usize, bool)> = Vec::with_capacity(writes.len());
    for (t, add) in writes {
        match out.last_mut() {
            Some((last, a)) if *last == t => *a &= add,
            _ => out.push((t, add)),
        }
    }
    out
}

/// Whether two sorted lists share an element.
fn meet(a: &[usize], b: &[usize]) -> bool {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => return true,
        }
    }
    false
}

/// Whether two sorted write lists share a target that not both update additively.
fn clash(a: &[(usize, bool)], b: &[(usize, bool)]) -> bool {
    a.iter().any(|&(t, add_a)| {
        b.binary_search_by_key(&t, |&(u, _)| u)
            .is_ok_and(|k| !(add_a && b[k].1))
    })
}

fn targets(w: &[(usize, bool)]) -> Vec<usize> {
    w.iter().map(|&(t, _)| t).collect()
}

/// Whether happenings `a` and `b` (of different actions) interfere (module docs).
fn interfere(a: &Access, b: &Access) -> bool {
    meet(&a.written_facts, &b.read_facts)
        || meet(&a.written_facts, &b.written_facts)
        || meet(&a.read_facts, &b.written_facts)
        || meet(&targets(&a.written_fluents), &b.read_fluents)
        || meet(&a.read_fluents, &targets(&b.written_fluents))
        || clash(&a.written_fluents, &b.written_fluents)
        || clash(&a.written_dropped, &b.written_dropped)
        || (a.calls_attachment && b.calls_attachment)
}

/// What the start and the end of an operator read and write.
fn accesses(task: &Task, op: &crate::task::Operator) -> [Access; 2] {
    let mut start = Access::default();
    start.read_condition(&op.pre_start);
    start.read_condition(&op.over_all);
    if let Some(d) = &op.duration {
        start.read_expr(d);
    }
    for (_, e) in &op.duration_constraints {
        start.read_expr(e);
    }
    start.effects(&op.eff_start);
    let mut end = Access::default();
    end.read_condition(&op.pre_end);
    end.read_condition(&op.over_all);
    end.effects(&op.eff_end);
    if op.calls_attachment {
        // The attachment's answers are written at the end; its state is threaded through
        // the calls in plan order.
        start.calls_attachment = true;
        end.calls_attachment = true;
        end.written_fluents
            .extend(task.indirect.iter().map(|&f| (f, false)));
    }
    [start.finish(), end.finish()]
}

/// Milliseconds on the plan-file grid.
fn to_ms(v: f64) -> i64 {
    (v * 1000.0).round() as i64
}

/// Lift `plan` (a sequential plan of `task`, as the search returns it) to a partial order
/// and schedule it at earliest start times (module docs). A task without durative actions
/// gets its plan back unchanged, with no orderings.
pub fn schedule(task: &Task, plan: &Plan) -> Result<Schedule, ScheduleError> {
    let sequential_makespan = plan.makespan;
    let sequential_metric = plan.metric;
    if !task.has_durative_actions() {
        return Ok(Schedule {
            plan: plan.clone(),
            orderings: Vec::new(),
            sequential_makespan,
            sequential_metric,
        });
    }
    let access: Vec<[Access; 2]> = plan
        .steps
        .iter()
        .map(|s| accesses(task, &task.operators[s.op]))
        .collect();
    let eps = to_ms(EPSILON);
    let duration: Vec<i64> = plan.steps.iter().map(|s| to_ms(s.duration)).collect();
    let mut start: Vec<i64> = Vec::with_capacity(plan.steps.len());
    let mut orderings = Vec::new();
    let mut occupied: std::collections::HashSet<i64> = std::collections::HashSet::new();
    let snaps = [Snap::Start, Snap::End];
    for j in 0..plan.steps.len() {
        let mut earliest = 0;
        for i in 0..j {
            let same_op = plan.steps[i].op == plan.steps[j].op;
            for (ka, &sa) in snaps.iter().enumerate() {
                let at = start[i] + if sa == Snap::End { duration[i] } else { 0 };
                for (kb, &sb) in snaps.iter().enumerate() {
                    if same_op || interfere(&access[i][ka], &access[j][kb]) {
                        orderings.push(Ordering {
                            before: (i, sa),
                            after: (j, sb),
                        });
                        let offset = if sb == Snap::End { duration[j] } else { 0 };
                        earliest = earliest.max(at + eps - offset);
                    }
                }
            }
        }
        // No two happenings at the same time: a start or end that would coincide with
        // one placed before moves on by ε. (Simultaneous happenings that do not interfere
        // are valid PDDL 2.1, but then VAL's mutex rules would decide, and the lifted
        // validator does not judge simultaneous happenings; the makespan pays ε at most
        // per coincidence.)
        let mut t = earliest;
        while occupied.contains(&t) || occupied.contains(&(t + duration[j])) {
            t += eps;
        }
        occupied.insert(t);
        occupied.insert(t + duration[j]);
        start.push(t);
    }
    let steps: Vec<PlanStep> = plan
        .steps
        .iter()
        .zip(&start)
        .map(|(s, &t)| PlanStep {
            start: t as f64 / 1000.0,
            ..s.clone()
        })
        .collect();
    let makespan_ms = start
        .iter()
        .zip(&duration)
        .map(|(s, d)| s + d)
        .max()
        .unwrap_or(0);
    let makespan = makespan_ms as f64 / 1000.0;
    let metric = replay_metric(task, &steps, makespan)?;
    Ok(Schedule {
        plan: Plan {
            steps,
            metric,
            makespan,
        },
        orderings,
        sequential_makespan,
        sequential_metric,
    })
}

/// The metric of the plan `steps` (replayed in their order) ending at `makespan`, as PDDL
/// states it.
fn replay_metric(task: &Task, steps: &[PlanStep], makespan: f64) -> Result<f64, ScheduleError> {
    let mut state = task.init.clone();
    let mut cost_terms = 0.0;
    for (k, step) in steps.iter().enumerate() {
        let op = &task.operators[step.op];
        let t = task
            .apply(op, &state, step.indirect_values.as_deref())
            .map_err(|why| ScheduleError::Inapplicable {
                step: k,
                action: op.display_name(),
                why: format!("{why:?}"),
            })?;
        cost_terms += t.cost_terms;
        state = t.state;
    }
    let rest = task
        .metric_cost(&state, makespan, steps.len())
        .ok_or(ScheduleError::UndefinedMetric)?;
    let minimised = rest + cost_terms;
    Ok(match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -minimised,
        _ => minimised,
    })
}
