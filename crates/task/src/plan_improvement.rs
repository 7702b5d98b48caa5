//! Greedy action elimination (Nakhost and Müller, ICAPS 2010): a satisficing plan often
//! carries actions it does not need (a truck driven there and back, an image taken
//! twice). Each action is tried out in turn: it is removed, the rest of the plan is replayed
//! from the state before it, and every later action that is no longer applicable is
//! removed as well; when the shorter plan still reaches the goal at no greater metric, it
//! replaces the plan. Replaying checks every condition, so the result is a plan of the
//! task by construction; a plan whose steps took an attachment's values is left alone (its
//! replay would need new calls).

use crate::search::{Plan, PlanStep, round_to_grid};
use crate::task::{EPSILON, Metric, OpId, Sense, Task};

/// `plan` without the actions greedy elimination finds redundant, and how many it removed
/// (0, and the plan unchanged, when none or when a step has attachment values).
pub fn eliminate_redundant_actions(task: &Task, plan: &Plan) -> (Plan, usize) {
    if plan.steps.iter().any(|s| s.indirect_values.is_some()) {
        return (plan.clone(), 0);
    }
    let mut ops: Vec<OpId> = plan.steps.iter().map(|s| s.op).collect();
    let Some(mut best) = replay(task, &ops, None) else {
        return (plan.clone(), 0);
    };
    let original = ops.len();
    let mut i = 0;
    while i < ops.len() {
        match replay(task, &ops, Some(i)) {
            Some(shorter)
                if shorter.steps.len() < ops.len()
                    && minimised(task, &shorter) <= minimised(task, &best) + 1e-9 =>
            {
                ops = shorter.steps.iter().map(|s| s.op).collect();
                best = shorter;
            }
            _ => i += 1,
        }
    }
    let removed = original - ops.len();
    (best, removed)
}

/// The plan of the operators `ops` in the sequential schedule of the search (each start
/// the previous end plus ε), replayed from the initial state; `None` when a step does not
/// apply, the goal is not reached or the metric is undefined.
pub fn sequential_plan(task: &Task, ops: &[OpId]) -> Option<Plan> {
    replay(task, ops, None)
}

/// The plan's metric in the minimised sense.
fn minimised(task: &Task, plan: &Plan) -> f64 {
    match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -plan.metric,
        _ => plan.metric,
    }
}

/// Replay `ops` from the initial state in the sequential schedule of the search (each start
/// the previous end plus ε, durations on the 0.001 grid), without the action at `skip` and
/// without every later action that is then inapplicable; `None` when the result does not
/// reach the goal or its metric is undefined.
fn replay(task: &Task, ops: &[OpId], skip: Option<usize>) -> Option<Plan> {
    let mut state = task.init.clone();
    let mut steps = Vec::new();
    let mut t = 0.0;
    let mut cost_terms = 0.0;
    let mut skipping = false;
    for (k, &op_id) in ops.iter().enumerate() {
        if Some(k) == skip {
            skipping = true;
            continue;
        }
        let op = &task.operators[op_id];
        let transition = match task.apply(op, &state, None) {
            Ok(tr) => tr,
            Err(_) if skipping => continue,
            Err(_) => return None,
        };
        cost_terms += transition.cost_terms;
        state = transition.state;
        let printed = round_to_grid(transition.duration);
        steps.push(PlanStep {
            op: op_id,
            start: t,
            duration: printed,
            attachment_state: None,
            indirect_values: None,
            alternative: None,
            steps: Vec::new(),
        });
        t = round_to_grid(t + printed + EPSILON);
    }
    if !task.is_goal(&state) {
        return None;
    }
    let makespan = steps.last().map_or(0.0, |s| s.start + s.duration);
    let minimised = task.metric_cost(&state, makespan, steps.len())? + cost_terms;
    let metric = match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -minimised,
        _ => minimised,
    };
    Some(Plan {
        steps,
        metric,
        makespan,
    })
}
