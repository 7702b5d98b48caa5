//! Lower bounds of operator costs, for the heuristics.
//!
//! The cost of applying an operator is what it adds to the metric being minimised: its
//! action-cost terms (effects on fluents that appear only in the metric, such as
//! `act-cost`), plus the change of the rest of the metric (e.g. `total-time`, which grows by
//! the duration plus the ε gap). The search computes the exact cost of each step and refuses
//! negative ones; the heuristics need a bound that holds in *every* state, which this
//! module derives:
//! - a term with a constant value (after static fluents were folded) counts exactly;
//! - a term that is a non-negative combination of indirect fluents counts the attachment's
//!   [`Attachment::lower_bound`] for the operator's trigger arguments, 0 when the attachment
//!   gives none (the test attachment and plugins that know a geometric bound do);
//! - a conditional term counts at most 0 (it may not fire), anything else is unknown;
//! - the sum is clamped at 0 from below, which is sound because real step costs are never
//!   negative (the search stops with an error if one is).

use crate::attachment::{Attachment, AttachmentError};
use crate::task::{Condition, EPSILON, Expr, LinearVar, Metric, Operator, Sense, Task};

/// One lower bound per operator (see the module documentation).
pub fn lower_bounds(
    task: &Task,
    attachment: Option<&dyn Attachment>,
) -> Result<Vec<f64>, AttachmentError> {
    task.operators
        .iter()
        .map(|op| operator_lower_bound(task, op, attachment))
        .collect()
}

fn operator_lower_bound(
    task: &Task,
    op: &Operator,
    attachment: Option<&dyn Attachment>,
) -> Result<f64, AttachmentError> {
    let (sense, metric) = match &task.metric {
        Metric::PlanLength => return Ok(1.0),
        Metric::Expression { sense, expr } => (*sense, expr),
    };
    let sign = if sense == Sense::Minimize { 1.0 } else { -1.0 };
    let const_duration = match &op.duration {
        None => Some(0.0),
        Some(e) => e.as_const(),
    };
    let indirect_bounds = match attachment {
        Some(att) => indirect_lower_bounds(task, op, att)?,
        None => None,
    };
    let mut total = 0.0f64;
    for effect in op.eff_start.iter().chain(&op.eff_end) {
        for (coef, expr) in &effect.cost {
            let bound = term_lower_bound(
                task,
                *coef,
                expr,
                const_duration,
                indirect_bounds.as_deref(),
            );
            total += if effect.condition == Condition::True {
                bound
            } else {
                bound.min(0.0)
            };
        }
    }
    // The rest of the metric: total-time and fluents kept in the state.
    match metric.linear() {
        Some((_, terms)) => {
            for (var, w) in terms {
                let w = w * sign;
                match var {
                    LinearVar::TotalTime => {
                        total += match const_duration {
                            Some(d) => w * (d + EPSILON),
                            None if w >= 0.0 => w * EPSILON,
                            None => f64::NEG_INFINITY,
                        }
                    }
                    LinearVar::Fluent(f) => {
                        if modifies(op, f) {
                            total = f64::NEG_INFINITY;
                        }
                    }
                    LinearVar::Duration => {}
                }
            }
        }
        None => {
            let mut read = Vec::new();
            metric.fluents_read(&mut read);
            if task.metric_uses_time() || read.iter().any(|&f| modifies(op, f)) {
                total = f64::NEG_INFINITY;
            }
        }
    }
    Ok(if total.is_nan() { 0.0 } else { total.max(0.0) })
}

/// The attachment's [`Attachment::lower_bound`] of each indirect value of `op`'s call, from
/// any state; `None` when the operator calls no attachment or the attachment gives none.
pub fn indirect_lower_bounds(
    task: &Task,
    op: &Operator,
    attachment: &dyn Attachment,
) -> Result<Option<Vec<f64>>, AttachmentError> {
    if !op.calls_attachment || op.attachment_trigger.is_none() {
        return Ok(None);
    }
    let (args, trigger_args) = task.call_arguments(op);
    attachment.lower_bound(&op.name, &args, &trigger_args)
}

fn modifies(op: &Operator, fluent: usize) -> bool {
    op.eff_start
        .iter()
        .chain(&op.eff_end)
        .any(|e| e.numeric.iter().any(|n| n.fluent == fluent))
}

fn term_lower_bound(
    task: &Task,
    coef: f64,
    expr: &Expr,
    const_duration: Option<f64>,
    indirect_bounds: Option<&[f64]>,
) -> f64 {
    if let Some(c) = expr.as_const() {
        return coef * c;
    }
    let Some((constant, terms)) = expr.linear() else {
        return f64::NEG_INFINITY;
    };
    let mut bound = coef * constant;
    for (var, a) in terms {
        let k = coef * a;
        match var {
            LinearVar::Duration => match const_duration {
                Some(d) => bound += k * d,
                None if k >= 0.0 => {}
                None => return f64::NEG_INFINITY,
            },
            LinearVar::Fluent(f) => {
                let slot = task.indirect.iter().position(|&i| i == f);
                match (slot, indirect_bounds) {
                    (Some(i), Some(bounds)) if k >= 0.0 => {
                        bound += k * bounds.get(i).copied().unwrap_or(f64::NEG_INFINITY)
                    }
                    // An indirect value without a bound: its cost is at least 0 only if
                    // the attachment's values are non-negative, which is not promised.
                    _ => return f64::NEG_INFINITY,
                }
            }
            LinearVar::TotalTime => return f64::NEG_INFINITY,
        }
    }
    bound
}

/// The weight of each indirect fluent (aligned with [`Task::indirect`]) in what applying
/// `op` adds to the metric being minimised, for [`crate::attachment::Request`]: the
/// coefficients of the indirect fluents in the operator's unconditional action-cost terms.
/// Empty when the cost is not such a non-negative linear combination (an indirect fluent
/// in a conditional, non-linear or negatively weighted term, or written into a fluent the
/// state keeps), so that the attachment is not asked to leave anything out by a weighing
/// that would be wrong.
pub fn indirect_weights(task: &Task, op: &Operator) -> Vec<f64> {
    let n = task.indirect.len();
    if matches!(task.metric, Metric::PlanLength) {
        return vec![0.0; n];
    }
    let mut weights = vec![0.0; n];
    let mut read = Vec::new();
    for effect in op.eff_start.iter().chain(&op.eff_end) {
        for numeric in &effect.numeric {
            read.clear();
            numeric.expr.fluents_read(&mut read);
            if read.iter().any(|f| task.indirect.contains(f)) {
                return Vec::new();
            }
        }
        for (coef, expr) in &effect.cost {
            read.clear();
            expr.fluents_read(&mut read);
            if !read.iter().any(|f| task.indirect.contains(f)) {
                continue;
            }
            let (true, Some((_, terms))) = (effect.condition == Condition::True, expr.linear())
            else {
                return Vec::new();
            };
            for (var, a) in terms {
                if let LinearVar::Fluent(f) = var
                    && let Some(slot) = task.indirect.iter().position(|&i| i == f)
                {
                    weights[slot] += coef * a;
                }
            }
        }
    }
    if weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
        return Vec::new();
    }
    weights
}
