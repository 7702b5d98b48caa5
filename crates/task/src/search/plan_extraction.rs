//! Replaying the path to a goal node into a [`Plan`] on the 0.001 grid, and the metric
//! helpers the driver needs.

use super::registry::{NO_PARENT, Node};
use super::{Plan, PlanStep, SearchError, StepTaken};
use crate::task::{EPSILON, LinearVar, Metric, Sense, Task};

/// The weight of `total-time` in the minimised metric (0 when it does not appear).
pub(super) fn time_weight(task: &Task) -> f64 {
    match &task.metric {
        Metric::Expression { sense, expr } => {
            let sign = if *sense == Sense::Minimize { 1.0 } else { -1.0 };
            expr.linear()
                .map(|(_, terms)| {
                    terms
                        .iter()
                        .filter(|(v, _)| *v == LinearVar::TotalTime)
                        .map(|(_, w)| w * sign)
                        .sum()
                })
                .unwrap_or(0.0)
        }
        Metric::PlanLength => 0.0,
    }
}

/// A plan's metric in the minimised sense.
pub(super) fn plan_minimised(task: &Task, plan: &Plan) -> f64 {
    match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -plan.metric,
        _ => plan.metric,
    }
}

/// `v` rounded to the 0.001 grid of plan files.
pub fn round_to_grid(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Replay the path to `goal` and schedule it.
pub(super) fn extract_plan(task: &Task, nodes: &[Node], goal: usize) -> Result<Plan, SearchError> {
    let mut chain = Vec::new();
    let mut i = goal;
    while nodes[i].parent != NO_PARENT {
        chain.push(i);
        i = nodes[i].parent;
    }
    chain.reverse();
    let mut steps = Vec::new();
    let mut t = 0.0;
    let mut state = task.init.clone();
    let mut cost_terms = 0.0;
    for &c in &chain {
        let n = &nodes[c];
        let parent = &nodes[n.parent];
        let op = &task.operators[n.op];
        let transition = task
            .apply(op, &state, n.indirect.as_deref())
            .map_err(|why| SearchError::NegativeCost {
                // Replaying what the search applied cannot fail; report it loudly if it does.
                action: format!("{} (replay failed: {why})", op.display_name()),
                amount: f64::NAN,
            })?;
        cost_terms += transition.cost_terms;
        state = transition.state;
        // The schedule lives on the 0.001 grid of the plan file, so that the times VAL
        // reads are the times we checked: durations are rounded to 3 decimals (VAL's
        // duration check has that tolerance) and each start is the previous end plus ε.
        let printed = round_to_grid(n.duration);
        steps.push(PlanStep {
            op: n.op,
            start: t,
            duration: printed,
            attachment_state: n.indirect.as_ref().map(|_| parent.att.clone()),
            indirect_values: n.indirect.clone(),
            alternative: n.alternative,
            steps: n
                .walk
                .as_deref()
                .map(<[StepTaken]>::to_vec)
                .unwrap_or_default(),
        });
        t = round_to_grid(t + printed + EPSILON);
    }
    let makespan = steps.last().map_or(0.0, |s| s.start + s.duration);
    let rest = task
        .metric_cost(&state, makespan, steps.len())
        .ok_or(SearchError::UndefinedMetric)?;
    let minimised = rest + cost_terms;
    let metric = match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -minimised,
        _ => minimised,
    };
    Ok(Plan {
        steps,
        metric,
        makespan,
    })
}
