//! Plans in the IPC temporal format (`0.000: (goto_region r s c4) [100.000]`).
//!
//! Successive actions of the sequential schedule start [`crate::task::EPSILON`] after the
//! previous one ends, which is what VAL accepts with `-t 0.001`; a concurrent schedule
//! ([`crate::schedule`]) keeps ε between the happenings it orders. Lines are written in
//! order of start time (ties in the plan's order). Instantaneous actions are
//! written without a duration. The text is produced by the PDDL crate's plan writer.

use crate::search::Plan;
use crate::task::Task;
use tmpnav_pddl::{Name, PlanFormat, PlanStep, Span};

/// The plan as a [`tmpnav_pddl::Plan`] (times, durations, `cost` = the metric).
pub fn to_pddl_plan(task: &Task, plan: &Plan) -> tmpnav_pddl::Plan {
    let name = |s: &str| Name::new(s, Span::new(0, 0));
    let mut order: Vec<&crate::search::PlanStep> = plan.steps.iter().collect();
    order.sort_by(|a, b| a.start.total_cmp(&b.start));
    tmpnav_pddl::Plan {
        steps: order
            .into_iter()
            .map(|step| {
                let op = &task.operators[step.op];
                PlanStep {
                    time: Some(step.start),
                    action: name(&op.name),
                    args: op.args.iter().map(|a| name(a)).collect(),
                    duration: op.duration.as_ref().map(|_| step.duration),
                    span: Span::new(0, 0),
                }
            })
            .collect(),
        cost: Some(plan.metric),
        format: PlanFormat::Temporal,
    }
}

/// The plan as IPC temporal plan text: a `; cost = N` comment with the metric, one
/// action per line, and a closing comment with the makespan.
pub fn format_plan(task: &Task, plan: &Plan) -> String {
    let mut out = to_pddl_plan(task, plan).to_temporal();
    out.push_str(&format!("; makespan = {:.3}\n", plan.makespan));
    out
}

/// A number printed without trailing noise (`12.5`, `3`).
pub fn format_number(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}
