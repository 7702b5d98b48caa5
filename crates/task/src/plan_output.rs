//! Plans in the IPC temporal format (`0.000: (goto_region r s c4) [100.000]`).
//!
//! Successive actions of the sequential schedule start [`crate::task::EPSILON`] after the
//! previous one ends, which is what VAL accepts with `-t 0.001`. Instantaneous actions are
//! written without a duration.

use crate::search::Plan;
use crate::task::Task;
use std::fmt::Write;

/// The plan as IPC temporal plan text, one action per line, ending with a comment that
/// states the metric and the makespan.
pub fn format_plan(task: &Task, plan: &Plan) -> String {
    let mut out = String::new();
    for step in &plan.steps {
        let op = &task.operators[step.op];
        let _ = match op.duration {
            Some(_) => writeln!(
                out,
                "{:.3}: {} [{:.3}]",
                step.start,
                op.display_name(),
                step.duration
            ),
            None => writeln!(out, "{:.3}: {}", step.start, op.display_name()),
        };
    }
    let _ = writeln!(
        out,
        "; metric = {} makespan = {:.3}",
        format_number(plan.metric),
        plan.makespan
    );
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
