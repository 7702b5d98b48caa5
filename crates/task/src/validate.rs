//! Plan validation against the PDDL semantics, and the metric value of a valid plan.
//!
//! A plan (IPC temporal format `time: (action args) [duration]`, or sequential lines
//! `(action args)`) is checked step by step on the grounded task: each action must exist,
//! its stated duration must equal the one its `:duration` gives, its start conditions must
//! hold in the state before it, its over-all and end conditions in the state after its start
//! effects, and no effect may read or update an undefined fluent; the goal must hold at the
//! end. Actions are applied in order of start time and must not overlap: the validator
//! checks sequential schedules (what `tmpnav solve` produces), successive happenings at
//! least [`EPSILON`] apart as VAL's `-t 0.001` demands; an overlapping plan is refused
//! with "not supported".
//!
//! Indirect fluents (written by an attachment) cannot be checked without the attachment:
//! [`validate_with`] takes a function that supplies their values per step (`tmpnav
//! validate --plugin` re-evaluates the navigation actions with the plugin); [`validate`]
//! leaves them at their initial values.

use crate::task::{EPSILON, Metric, Sense, Task};

/// How far a stated duration may be from the computed one (plan files print 3 decimals).
pub const DURATION_TOLERANCE: f64 = 0.001;

/// One line of a plan file.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanLine {
    /// 1-based line number in the file.
    pub line: usize,
    /// Start time (`None` in a sequential plan).
    pub time: Option<f64>,
    /// Action name, lower case.
    pub action: String,
    /// Arguments, lower case.
    pub args: Vec<String>,
    /// Stated duration, if any.
    pub duration: Option<f64>,
}

/// A plan file that cannot be read or a plan that is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct PlanError {
    /// `file:line` (or just `file`).
    pub location: String,
    /// What is wrong.
    pub message: String,
}

/// Read a plan in the IPC temporal or the sequential format. `;` starts a comment.
pub fn parse_plan(text: &str, file: &str) -> Result<Vec<PlanLine>, PlanError> {
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let err = |m: String| PlanError {
            location: format!("{file}:{line_no}"),
            message: m,
        };
        let line = raw.split(';').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (time, rest) = match line.find('(') {
            Some(open) => {
                let head = line[..open].trim();
                if head.is_empty() {
                    (None, &line[open..])
                } else {
                    let t = head.strip_suffix(':').ok_or_else(|| {
                        err(format!("expected `time: (action ...)`, found `{line}`"))
                    })?;
                    let t: f64 = t
                        .trim()
                        .parse()
                        .map_err(|_| err(format!("`{}` is not a time", t.trim())))?;
                    (Some(t), &line[open..])
                }
            }
            None => return Err(err(format!("expected `(action ...)`, found `{line}`"))),
        };
        let close = rest
            .find(')')
            .ok_or_else(|| err("the action's `(` is never closed".to_owned()))?;
        let mut words = rest[1..close].split_whitespace().map(str::to_lowercase);
        let action = words
            .next()
            .ok_or_else(|| err("empty action `()`".to_owned()))?;
        let args: Vec<String> = words.collect();
        let after = rest[close + 1..].trim();
        let duration = if after.is_empty() {
            None
        } else {
            let inner = after
                .strip_prefix('[')
                .and_then(|s| s.strip_suffix(']'))
                .ok_or_else(|| err(format!("expected `[duration]`, found `{after}`")))?;
            Some(
                inner
                    .trim()
                    .parse::<f64>()
                    .map_err(|_| err(format!("`{}` is not a duration", inner.trim())))?,
            )
        };
        lines.push(PlanLine {
            line: line_no,
            time,
            action,
            args,
            duration,
        });
    }
    Ok(lines)
}

fn is_inequality(op: &crate::task::Operator) -> bool {
    op.duration_constraints
        .iter()
        .any(|(cmp, _)| *cmp != crate::task::Cmp::Eq)
}

/// A valid plan's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// The metric's value at the end, as PDDL states it.
    pub metric: f64,
    /// End of the last action.
    pub makespan: f64,
    /// Number of actions.
    pub actions: usize,
}

/// Check `plan` on `task` (see the module documentation), indirect fluents at their
/// initial values.
pub fn validate(task: &Task, plan: &[PlanLine], file: &str) -> Result<Validation, PlanError> {
    validate_with(task, plan, file, &mut |_, _| Ok(None))
}

/// The values of the indirect fluents for one step: called with each operator in plan
/// order and the state its end effects will see (after its start effects), it returns
/// the values (aligned with `Task::indirect`), `None` to leave them, or why it cannot.
pub type IndirectValues<'a> =
    dyn FnMut(&crate::task::Operator, &crate::task::State) -> Result<Option<Vec<f64>>, String> + 'a;

/// [`validate`] with the indirect fluents' values supplied by `indirect` for every step.
pub fn validate_with(
    task: &Task,
    plan: &[PlanLine],
    file: &str,
    indirect: &mut IndirectValues<'_>,
) -> Result<Validation, PlanError> {
    let mut steps: Vec<&PlanLine> = plan.iter().collect();
    let sequential = steps.iter().all(|s| s.time.is_none());
    if !sequential && steps.iter().any(|s| s.time.is_none()) {
        return Err(PlanError {
            location: file.to_owned(),
            message: "mixes timed and untimed actions".to_owned(),
        });
    }
    if !sequential {
        steps.sort_by(|a, b| a.time.unwrap_or(0.0).total_cmp(&b.time.unwrap_or(0.0)));
    }
    let mut state = task.init.clone();
    let mut cost_terms = 0.0;
    let mut clock = 0.0f64;
    let mut last_end: Option<f64> = None;
    let mut makespan = 0.0f64;
    for step in &steps {
        let at = |m: String| PlanError {
            location: format!("{file}:{}", step.line),
            message: m,
        };
        let name = if step.args.is_empty() {
            format!("({})", step.action)
        } else {
            format!("({} {})", step.action, step.args.join(" "))
        };
        let op = task
            .operators
            .iter()
            .find(|o| o.name == step.action && o.args == step.args)
            .ok_or_else(|| {
                at(format!(
                    "{name} is not an action of this problem, or one whose conditions can never hold"
                ))
            })?;
        let start = match step.time {
            Some(t) => t,
            None => clock,
        };
        if let Some(end) = last_end
            && start < end + EPSILON - 1e-9
        {
            return Err(at(format!(
                "not supported: {name} starts at {start:.3}, before the previous action ended at {end:.3} plus {EPSILON}: the validator checks sequential plans"
            )));
        }
        // With duration inequalities an action has one operator per duration the planner
        // may choose; any stated duration within the constraints is valid.
        let duration = match (step.duration, op.duration.is_some()) {
            (Some(d), true) if !op.duration_constraints.is_empty() && is_inequality(op) => {
                if !task.duration_allowed(op, &state, d) {
                    return Err(at(format!(
                        "{name} is stated to last {d}, outside its duration constraints"
                    )));
                }
                d
            }
            (Some(d), true) => {
                let expected = task
                    .duration(op, &state)
                    .map_err(|why| at(format!("{name} cannot start: {why}")))?;
                // Plan files carry 3 decimals.
                if (d - expected).abs() > DURATION_TOLERANCE {
                    return Err(at(format!(
                        "{name} is stated to last {d}, but its duration is {expected}"
                    )));
                }
                expected
            }
            (None, true) => task
                .duration(op, &state)
                .map_err(|why| at(format!("{name} cannot start: {why}")))?,
            (Some(d), false) if d != 0.0 => {
                return Err(at(format!(
                    "{name} is instantaneous but is given a duration of {d}"
                )));
            }
            _ => 0.0,
        };
        let (mid, _, start_cost) = task
            .apply_start_with(op, &state, op.duration.as_ref().map(|_| duration))
            .map_err(|why| at(format!("{name} is not applicable: {why}")))?;
        let values = indirect(op, &mid).map_err(|why| at(format!("{name}: {why}")))?;
        let (next, end_cost) = task
            .apply_end(op, mid, duration, values.as_deref())
            .map_err(|why| at(format!("{name} is not applicable: {why}")))?;
        cost_terms += start_cost + end_cost;
        state = next;
        // Timing follows the file, as in VAL: the stated duration, when there is one.
        let end = start
            + step
                .duration
                .filter(|_| op.duration.is_some())
                .unwrap_or(duration);
        makespan = makespan.max(end);
        last_end = Some(end);
        clock = end + EPSILON;
    }
    if !task.is_goal(&state) {
        return Err(PlanError {
            location: file.to_owned(),
            message: "the goal does not hold at the end of the plan".to_owned(),
        });
    }
    let rest = task
        .metric_cost(&state, makespan, steps.len())
        .ok_or_else(|| PlanError {
            location: file.to_owned(),
            message: "the metric reads a fluent that is undefined at the end of the plan"
                .to_owned(),
        })?;
    let minimised = rest + cost_terms;
    let metric = match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -minimised,
        _ => minimised,
    };
    Ok(Validation {
        metric,
        makespan,
        actions: steps.len(),
    })
}
