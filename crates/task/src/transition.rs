//! Applying a ground operator: durations, the two halves of an action (start conditions and
//! effects, then over-all and end conditions and end effects), one happening's effects
//! ([`apply_effects`]), and a step's cost. The rules (undefined fluents as in VAL, one
//! update per fluent and happening) are in the [`crate::task`] module docs; the types are
//! re-exported there.

use crate::task::{EPSILON, Effect, FluentId, NumericOp, Operator, State, Task};
use std::fmt;

/// Why an operator could not be applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inapplicable {
    /// A condition at start does not hold.
    StartCondition,
    /// The duration is undefined, negative or outside its constraints.
    Duration,
    /// An over-all condition does not hold.
    OverAll,
    /// A condition at end does not hold.
    EndCondition,
    /// An effect reads an undefined fluent (or divides by zero, or overflows).
    UndefinedFluent,
    /// One happening updates a fluent twice, not both additively.
    ConflictingUpdates,
}

impl fmt::Display for Inapplicable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Inapplicable::StartCondition => "a condition at start does not hold",
            Inapplicable::Duration => {
                "its duration is undefined, negative or outside its constraints"
            }
            Inapplicable::OverAll => "an over-all condition does not hold",
            Inapplicable::EndCondition => "a condition at end does not hold",
            Inapplicable::UndefinedFluent => "an effect reads an undefined fluent",
            Inapplicable::ConflictingUpdates => {
                "it updates a fluent twice at once, not both by increase or decrease"
            }
        })
    }
}

/// The result of applying an operator.
#[derive(Debug, Clone)]
pub struct Transition {
    /// The state after the operator.
    pub state: State,
    /// Its duration (0 for an instantaneous action).
    pub duration: f64,
    /// Sum of its action-cost terms.
    pub cost_terms: f64,
}

/// Apply one happening's effects, all evaluated in `before`, to `after` (the rules are
/// in the [`crate::task`] module docs).
pub fn apply_effects(
    effects: &[Effect],
    before: &State,
    after: &mut State,
    duration: f64,
) -> Result<f64, Inapplicable> {
    let mut cost = 0.0;
    let mut adds = Vec::new();
    let mut updates: Vec<(FluentId, NumericOp, f64)> = Vec::new();
    let mut dropped: Vec<(usize, NumericOp)> = Vec::new();
    for effect in effects {
        if !effect.condition.holds(before, duration) {
            continue;
        }
        for &d in &effect.dels {
            after.set(d, false);
        }
        adds.extend_from_slice(&effect.adds);
        for (coef, expr) in &effect.cost {
            let value = expr
                .eval(&before.fluents, duration, 0.0)
                .ok_or(Inapplicable::UndefinedFluent)?;
            cost += coef * value;
        }
        for d in &effect.dropped {
            d.expr
                .eval(&before.fluents, duration, 0.0)
                .ok_or(Inapplicable::UndefinedFluent)?;
            dropped.push((d.target, d.op));
        }
        for ne in &effect.numeric {
            let value = ne
                .expr
                .eval(&before.fluents, duration, 0.0)
                .ok_or(Inapplicable::UndefinedFluent)?;
            updates.push((ne.fluent, ne.op, value));
        }
    }
    let additive = |op: NumericOp| matches!(op, NumericOp::Increase | NumericOp::Decrease);
    let conflict = |a: NumericOp, b: NumericOp| !(additive(a) && additive(b));
    for (i, &(f, op, _)) in updates.iter().enumerate() {
        if updates[..i]
            .iter()
            .any(|&(g, o, _)| g == f && conflict(o, op))
        {
            return Err(Inapplicable::ConflictingUpdates);
        }
    }
    for (i, &(t, op)) in dropped.iter().enumerate() {
        if dropped[..i].iter().any(|&(u, o)| u == t && conflict(o, op)) {
            return Err(Inapplicable::ConflictingUpdates);
        }
    }
    for a in adds {
        after.set(a, true);
    }
    // What is left: at most one update per fluent, or additive ones, which add up.
    for (i, &(f, op, value)) in updates.iter().enumerate() {
        // VAL starts an update of an undefined fluent from 0; a later update of the same
        // fluent adds to what the earlier ones left.
        let base = if updates[..i].iter().any(|&(g, _, _)| g == f) {
            after.fluents[f]
        } else {
            before.fluent(f).unwrap_or(0.0)
        };
        let new = match op {
            NumericOp::Assign => value,
            NumericOp::Increase => base + value,
            NumericOp::Decrease => base - value,
            NumericOp::ScaleUp => base * value,
            NumericOp::ScaleDown => {
                if value == 0.0 {
                    return Err(Inapplicable::UndefinedFluent);
                }
                base / value
            }
        };
        after.set_fluent(f, new);
        if after.fluents[f].is_nan() || after.fluents[f].is_infinite() {
            return Err(Inapplicable::UndefinedFluent);
        }
    }
    Ok(cost)
}

impl Task {
    /// The duration of `op` in `state` (0 for an instantaneous action).
    pub fn duration(&self, op: &Operator, state: &State) -> Result<f64, Inapplicable> {
        let d = match &op.duration {
            None => return Ok(0.0),
            Some(e) => match e.eval(&state.fluents, 0.0, 0.0) {
                Some(d) => d,
                None => return Err(Inapplicable::Duration),
            },
        };
        if self.duration_allowed(op, state, d) {
            Ok(d)
        } else {
            Err(Inapplicable::Duration)
        }
    }

    /// Whether `d` is a valid duration of `op` started in `state`.
    pub fn duration_allowed(&self, op: &Operator, state: &State, d: f64) -> bool {
        d >= 0.0
            && op.duration_constraints.iter().all(|(cmp, e)| {
                e.eval(&state.fluents, 0.0, 0.0)
                    .is_some_and(|v| cmp.holds(d, v))
            })
    }

    /// First half of applying `op`: start conditions, duration, start effects.
    /// Returns the state after the start effects, the duration and the start effects'
    /// action-cost terms.
    pub fn apply_start(
        &self,
        op: &Operator,
        state: &State,
    ) -> Result<(State, f64, f64), Inapplicable> {
        self.apply_start_with(op, state, None)
    }

    /// [`Task::apply_start`] with a stated duration (checked against the constraints)
    /// instead of the operator's own.
    pub fn apply_start_with(
        &self,
        op: &Operator,
        state: &State,
        stated: Option<f64>,
    ) -> Result<(State, f64, f64), Inapplicable> {
        if !op.pre_start.holds(state, 0.0) {
            return Err(Inapplicable::StartCondition);
        }
        let duration = match stated {
            Some(d) if self.duration_allowed(op, state, d) => d,
            Some(_) => return Err(Inapplicable::Duration),
            None => self.duration(op, state)?,
        };
        let mut mid = state.clone();
        let cost = apply_effects(&op.eff_start, state, &mut mid, duration)?;
        Ok((mid, duration, cost))
    }

    /// Second half: write the attachment's indirect values (if any) into the middle
    /// state, check over-all and end conditions, apply end effects, and forget the
    /// indirect values again (they exist only during the action). Returns the end state
    /// and the end effects' action-cost terms.
    pub fn apply_end(
        &self,
        op: &Operator,
        mut mid: State,
        duration: f64,
        indirect_values: Option<&[f64]>,
    ) -> Result<(State, f64), Inapplicable> {
        if let Some(values) = indirect_values {
            for (&f, &v) in self.indirect.iter().zip(values) {
                mid.set_fluent(f, v);
            }
        }
        self.end_half(op, &mid, duration)
    }

    /// [`Task::apply_end`] from a borrowed middle state: without indirect values it
    /// copies the state once (for the end state) instead of twice.
    pub fn apply_end_from(
        &self,
        op: &Operator,
        mid: &State,
        duration: f64,
        indirect_values: Option<&[f64]>,
    ) -> Result<(State, f64), Inapplicable> {
        match indirect_values {
            Some(_) => self.apply_end(op, mid.clone(), duration, indirect_values),
            None => self.end_half(op, mid, duration),
        }
    }

    /// The checks and end effects of [`Task::apply_end`] once the indirect values are in
    /// `mid`.
    fn end_half(
        &self,
        op: &Operator,
        mid: &State,
        duration: f64,
    ) -> Result<(State, f64), Inapplicable> {
        if !op.over_all.holds(mid, duration) {
            return Err(Inapplicable::OverAll);
        }
        if !op.pre_end.holds(mid, duration) {
            return Err(Inapplicable::EndCondition);
        }
        let mut end = mid.clone();
        let cost = apply_effects(&op.eff_end, mid, &mut end, duration)?;
        for &f in &self.indirect {
            end.set_fluent(f, self.init.fluents[f]);
        }
        Ok((end, cost))
    }

    /// Apply `op` in `state` with the attachment's indirect values, if any.
    pub fn apply(
        &self,
        op: &Operator,
        state: &State,
        indirect_values: Option<&[f64]>,
    ) -> Result<Transition, Inapplicable> {
        let (mid, duration, c1) = self.apply_start(op, state)?;
        let (state, c2) = self.apply_end(op, mid, duration, indirect_values)?;
        Ok(Transition {
            state,
            duration,
            cost_terms: c1 + c2,
        })
    }

    /// The cost of a step from `before` (after `length` actions, next start `time`) by a
    /// transition: action-cost terms plus the change in the metric's remaining part.
    pub fn step_cost(
        &self,
        before: &State,
        time: f64,
        length: usize,
        transition: &Transition,
    ) -> Option<f64> {
        let after_time = time + transition.duration + EPSILON;
        let delta = self.metric_cost(&transition.state, after_time, length + 1)?
            - self.metric_cost(before, time, length)?;
        Some(transition.cost_terms + delta)
    }
}
