//! The grounded task: what the search and the heuristics work on.
//!
//! Propositional facts are indices into [`Task::facts`]; numeric fluents are indices into
//! [`Task::fluents`] and hold an `f64` in a [`State`], `NaN` meaning "undefined".
//!
//! **Undefined fluents follow VAL** (KCL's validator, the reference for plans; each rule is
//! checked against it in `tests/semantics.rs`): a comparison that reads an undefined fluent
//! makes its condition fail, negated or not; an effect whose value, or a duration that,
//! reads an undefined fluent makes the action inapplicable; an `increase`, `decrease`,
//! `scale-up` or `scale-down` of an undefined fluent starts from 0 (VAL's store defaults
//! to 0), and `assign` defines it.
//!
//! **One happening, one update per fluent.** The effects of one happening (an
//! instantaneous action, or one end of a durative one) are all evaluated in the state
//! before it. Several `increase`/`decrease` of one fluent in a happening commute and add
//! up; any other pair of updates of one fluent (two `assign`s, `assign` with `increase`,
//! a `scale-up` with anything) makes the action inapplicable, as in VAL, which rejects
//! such a plan. Updates of fluents the state does not keep (metric-only costs, fluents
//! read nowhere) take part in both rules through [`Effect::dropped`].
//!
//! A ground operator is one grounded action. A durative action is kept as one atomic unit
//! executed in sequence: `at start` conditions on the state before it, its start effects,
//! then `over all` and `at end` conditions on the state after the start effects (nothing
//! else happens inside the interval of a sequential schedule), then its end effects. An
//! instantaneous `:action` has only the start part.

use std::fmt;

/// Index of a propositional fact.
pub type FactId = usize;
/// Index of a numeric fluent.
pub type FluentId = usize;
/// Index of a ground trigger fluent in [`Task::triggers`].
pub type TriggerId = usize;
/// Index of a ground operator.
pub type OpId = usize;

/// A ground numeric fluent (function applied to objects).
#[derive(Debug, Clone, PartialEq)]
pub struct Fluent {
    /// Function name, lower case.
    pub function: String,
    /// Object arguments, lower case.
    pub args: Vec<String>,
    /// True when an attachment writes this fluent (an indirect fluent such as `external`):
    /// its value exists only while the operator that called the attachment is applied.
    pub indirect: bool,
}

impl fmt::Display for Fluent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.function)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        write!(f, ")")
    }
}

/// A numeric expression over fluents.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A number.
    Const(f64),
    /// The current value of a fluent.
    Fluent(FluentId),
    /// `?duration` of the operator being applied.
    Duration,
    /// `total-time` (only inside the metric).
    TotalTime,
    /// Sum.
    Add(Box<Expr>, Box<Expr>),
    /// Difference.
    Sub(Box<Expr>, Box<Expr>),
    /// Product.
    Mul(Box<Expr>, Box<Expr>),
    /// Quotient (division by zero is undefined).
    Div(Box<Expr>, Box<Expr>),
    /// Negation.
    Neg(Box<Expr>),
}

impl Expr {
    /// Value in `fluents`, with `duration` for `?duration` and `total_time` for
    /// `total-time`; `None` when any fluent read is undefined.
    pub fn eval(&self, fluents: &[f64], duration: f64, total_time: f64) -> Option<f64> {
        let value = match self {
            Expr::Const(c) => *c,
            Expr::Fluent(f) => fluents[*f],
            Expr::Duration => duration,
            Expr::TotalTime => total_time,
            Expr::Add(a, b) => {
                a.eval(fluents, duration, total_time)? + b.eval(fluents, duration, total_time)?
            }
            Expr::Sub(a, b) => {
                a.eval(fluents, duration, total_time)? - b.eval(fluents, duration, total_time)?
            }
            Expr::Mul(a, b) => {
                a.eval(fluents, duration, total_time)? * b.eval(fluents, duration, total_time)?
            }
            Expr::Div(a, b) => {
                let d = b.eval(fluents, duration, total_time)?;
                if d == 0.0 {
                    return None;
                }
                a.eval(fluents, duration, total_time)? / d
            }
            Expr::Neg(a) => -a.eval(fluents, duration, total_time)?,
        };
        (!value.is_nan()).then_some(value)
    }

    /// The fluents this expression reads.
    pub fn fluents_read(&self, out: &mut Vec<FluentId>) {
        match self {
            Expr::Fluent(f) => out.push(*f),
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                a.fluents_read(out);
                b.fluents_read(out);
            }
            Expr::Neg(a) => a.fluents_read(out),
            Expr::Const(_) | Expr::Duration | Expr::TotalTime => {}
        }
    }

    /// The constant value, when the expression reads no fluent, duration or time.
    pub fn as_const(&self) -> Option<f64> {
        match self {
            Expr::Const(c) => Some(*c),
            Expr::Fluent(_) | Expr::Duration | Expr::TotalTime => None,
            Expr::Neg(a) => Some(-a.as_const()?),
            Expr::Add(a, b) => Some(a.as_const()? + b.as_const()?),
            Expr::Sub(a, b) => Some(a.as_const()? - b.as_const()?),
            Expr::Mul(a, b) => Some(a.as_const()? * b.as_const()?),
            Expr::Div(a, b) => {
                let d = b.as_const()?;
                (d != 0.0).then(|| a.as_const().map(|n| n / d))?
            }
        }
    }

    /// `Some((constant, [(variable, coefficient)]))` when the expression is linear in its
    /// fluents, `?duration` and `total-time` (variables are returned as [`LinearVar`]).
    pub fn linear(&self) -> Option<(f64, Vec<(LinearVar, f64)>)> {
        fn add(into: &mut Vec<(LinearVar, f64)>, var: LinearVar, coef: f64) {
            match into.iter_mut().find(|(v, _)| *v == var) {
                Some((_, c)) => *c += coef,
                None => into.push((var, coef)),
            }
        }
        fn scale(terms: (f64, Vec<(LinearVar, f64)>), k: f64) -> (f64, Vec<(LinearVar, f64)>) {
            (
                terms.0 * k,
                terms.1.into_iter().map(|(v, c)| (v, c * k)).collect(),
            )
        }
        Some(match self {
            Expr::Const(c) => (*c, Vec::new()),
            Expr::Fluent(f) => (0.0, vec![(LinearVar::Fluent(*f), 1.0)]),
            Expr::Duration => (0.0, vec![(LinearVar::Duration, 1.0)]),
            Expr::TotalTime => (0.0, vec![(LinearVar::TotalTime, 1.0)]),
            Expr::Neg(a) => scale(a.linear()?, -1.0),
            Expr::Add(a, b) | Expr::Sub(a, b) => {
                let sign = if matches!(self, Expr::Sub(..)) {
                    -1.0
                } else {
                    1.0
                };
                let (ca, mut ta) = a.linear()?;
                let (cb, tb) = b.linear()?;
                for (v, c) in tb {
                    add(&mut ta, v, sign * c);
                }
                (ca + sign * cb, ta)
            }
            Expr::Mul(a, b) => {
                if let Some(k) = a.as_const() {
                    scale(b.linear()?, k)
                } else {
                    scale(a.linear()?, b.as_const()?)
                }
            }
            Expr::Div(a, b) => {
                let d = b.as_const()?;
                if d == 0.0 {
                    return None;
                }
                scale(a.linear()?, 1.0 / d)
            }
        })
    }
}

/// A variable of a linear expression (see [`Expr::linear`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearVar {
    /// A fluent.
    Fluent(FluentId),
    /// `?duration`.
    Duration,
    /// `total-time`.
    TotalTime,
}

/// A numeric comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `=`
    Eq,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

impl Cmp {
    /// Whether `a cmp b` holds.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Eq => a == b,
            Cmp::Ge => a >= b,
            Cmp::Gt => a > b,
        }
    }
}

/// A condition over a state.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    /// Always true.
    True,
    /// Always false.
    False,
    /// The fact holds.
    Fact(FactId),
    /// The fact does not hold.
    NotFact(FactId),
    /// A numeric comparison; false when either side is undefined.
    Compare(Cmp, Expr, Expr),
    /// All hold.
    And(Vec<Condition>),
    /// At least one holds.
    Or(Vec<Condition>),
}

impl Condition {
    /// Whether the condition holds in `state` (with `duration` for `?duration`).
    pub fn holds(&self, state: &State, duration: f64) -> bool {
        match self {
            Condition::True => true,
            Condition::False => false,
            Condition::Fact(f) => state.has(*f),
            Condition::NotFact(f) => !state.has(*f),
            Condition::Compare(cmp, a, b) => {
                match (
                    a.eval(&state.fluents, duration, 0.0),
                    b.eval(&state.fluents, duration, 0.0),
                ) {
                    (Some(x), Some(y)) => cmp.holds(x, y),
                    _ => false,
                }
            }
            Condition::And(parts) => parts.iter().all(|c| c.holds(state, duration)),
            Condition::Or(parts) => parts.iter().any(|c| c.holds(state, duration)),
        }
    }

    /// Facts that must hold for the condition to hold (its positive conjunctive part):
    /// the condition's delete relaxation. Negative literals, disjunctions and numeric
    /// comparisons are dropped, which only weakens the condition.
    pub fn relaxed_facts(&self, out: &mut Vec<FactId>) {
        match self {
            Condition::Fact(f) => out.push(*f),
            Condition::And(parts) => parts.iter().for_each(|p| p.relaxed_facts(out)),
            _ => {}
        }
    }

    /// Whether the condition can never hold.
    pub fn is_false(&self) -> bool {
        matches!(self, Condition::False)
    }

    /// The fluents the condition reads.
    pub fn fluents_read(&self, out: &mut Vec<FluentId>) {
        match self {
            Condition::Compare(_, a, b) => {
                a.fluents_read(out);
                b.fluents_read(out);
            }
            Condition::And(parts) | Condition::Or(parts) => {
                parts.iter().for_each(|p| p.fluents_read(out))
            }
            _ => {}
        }
    }

    /// Facts mentioned (positively or negatively).
    pub fn facts_mentioned(&self, out: &mut Vec<FactId>) {
        match self {
            Condition::Fact(f) | Condition::NotFact(f) => out.push(*f),
            Condition::And(parts) | Condition::Or(parts) => {
                parts.iter().for_each(|p| p.facts_mentioned(out))
            }
            _ => {}
        }
    }
}

/// How a numeric effect changes its fluent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumericOp {
    /// `assign`
    Assign,
    /// `increase`
    Increase,
    /// `decrease`
    Decrease,
    /// `scale-up`
    ScaleUp,
    /// `scale-down`
    ScaleDown,
}

/// One numeric effect.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericEffect {
    /// The fluent changed.
    pub fluent: FluentId,
    /// How.
    pub op: NumericOp,
    /// By what (evaluated in the state before the effect's happening).
    pub expr: Expr,
}

/// A (possibly conditional) effect: when `condition` holds in the state before the
/// happening, delete `dels`, add `adds` (adds win over deletes, PDDL 2.1) and apply
/// `numeric`.
#[derive(Debug, Clone, PartialEq)]
pub struct Effect {
    /// `True` for an unconditional effect.
    pub condition: Condition,
    /// Facts added.
    pub adds: Vec<FactId>,
    /// Facts deleted.
    pub dels: Vec<FactId>,
    /// Numeric effects.
    pub numeric: Vec<NumericEffect>,
    /// Action-cost terms `(coefficient, expr)`: what this effect adds to the cost being
    /// minimised. A fluent that is only increased or decreased and appears only in the
    /// metric (`act-cost`, `total-cost`) is not kept in the state; its effects become these
    /// terms, `coefficient` being its weight in the metric (negated for `maximize`).
    pub cost: Vec<(f64, Expr)>,
    /// Updates of fluents the state does not keep (cost fluents, fluents read nowhere):
    /// their values are still evaluated (an undefined one makes the action inapplicable)
    /// and their targets still count against the one-update rule (see the module docs).
    pub dropped: Vec<DroppedUpdate>,
}

/// An update of a fluent that is not kept in the state (see [`Effect::dropped`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DroppedUpdate {
    /// Identifies the ground fluent among dropped ones (not a [`FluentId`]).
    pub target: usize,
    /// How it is updated.
    pub op: NumericOp,
    /// By what.
    pub expr: Expr,
}

/// A ground operator (one grounded action).
#[derive(Debug, Clone, PartialEq)]
pub struct Operator {
    /// Action name, lower case.
    pub name: String,
    /// Object arguments, lower case.
    pub args: Vec<String>,
    /// `None` for an instantaneous action; the duration expression (evaluated in the state
    /// at start) for a durative one.
    pub duration: Option<Expr>,
    /// Constraints `?duration cmp expr` the chosen duration must meet in the state at
    /// start (from `:duration-inequalities`; empty for an exact duration).
    pub duration_constraints: Vec<(Cmp, Expr)>,
    /// Conditions at start (or the precondition of an instantaneous action).
    pub pre_start: Condition,
    /// Conditions over all, checked on the state after the start effects.
    pub over_all: Condition,
    /// Conditions at end, checked on the state after the start effects.
    pub pre_end: Condition,
    /// Effects at start (or the effect of an instantaneous action).
    pub eff_start: Vec<Effect>,
    /// Effects at end.
    pub eff_end: Vec<Effect>,
    /// The trigger fluent this operator raises at start (`(triggered ?from ?to)`, in
    /// [`Task::triggers`]), when an attachment is in use and the operator reads one of its
    /// indirect fluents.
    pub attachment_trigger: Option<TriggerId>,
    /// Whether the operator reads an indirect fluent and so needs an attachment answer.
    pub calls_attachment: bool,
}

impl Operator {
    /// `(name arg1 arg2 ...)`, as in a plan file.
    pub fn display_name(&self) -> String {
        let mut s = format!("({}", self.name);
        for a in &self.args {
            s.push(' ');
            s.push_str(a);
        }
        s.push(')');
        s
    }
}

/// Whether the metric is minimised or maximised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// `minimize`
    Minimize,
    /// `maximize`
    Maximize,
}

/// The plan metric.
#[derive(Debug, Clone, PartialEq)]
pub enum Metric {
    /// No `:metric`: minimise the number of actions.
    PlanLength,
    /// `(:metric minimize|maximize expr)`, `expr` possibly with `total-time`.
    Expression {
        /// Minimise or maximise.
        sense: Sense,
        /// The expression.
        expr: Expr,
    },
}

/// A state: the facts that hold and the fluents' values (`NaN` = undefined).
///
/// Values are canonical (one `NaN`, no `-0.0`), so equality and hashing go through the
/// bits of the values.
#[derive(Debug, Clone)]
pub struct State {
    /// Bitset of facts.
    pub bits: Vec<u64>,
    /// Values of fluents (`NaN` = undefined); change them with [`State::set_fluent`].
    pub fluents: Vec<f64>,
}

impl PartialEq for State {
    fn eq(&self, other: &Self) -> bool {
        self.bits == other.bits
            && self.fluents.len() == other.fluents.len()
            && self
                .fluents
                .iter()
                .zip(&other.fluents)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}
impl Eq for State {}
impl std::hash::Hash for State {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.bits.hash(h);
        for v in &self.fluents {
            v.to_bits().hash(h);
        }
    }
}

fn canonical(value: f64) -> f64 {
    if value.is_nan() {
        f64::NAN
    } else if value == 0.0 {
        0.0
    } else {
        value
    }
}

impl State {
    /// A state with `num_facts` facts all false and the given fluent values.
    pub fn new(num_facts: usize, fluents: Vec<f64>) -> State {
        State {
            bits: vec![0; num_facts.div_ceil(64)],
            fluents: fluents.into_iter().map(canonical).collect(),
        }
    }

    /// Whether fact `f` holds.
    pub fn has(&self, f: FactId) -> bool {
        self.bits[f / 64] >> (f % 64) & 1 == 1
    }

    /// Make fact `f` hold or not.
    pub fn set(&mut self, f: FactId, value: bool) {
        if value {
            self.bits[f / 64] |= 1 << (f % 64);
        } else {
            self.bits[f / 64] &= !(1 << (f % 64));
        }
    }

    /// Value of fluent `f` (`None` when undefined).
    pub fn fluent(&self, f: FluentId) -> Option<f64> {
        let v = self.fluents[f];
        (!v.is_nan()).then_some(v)
    }

    /// Set fluent `f` (`NaN` makes it undefined).
    pub fn set_fluent(&mut self, f: FluentId, value: f64) {
        self.fluents[f] = canonical(value);
    }

    /// The facts that hold.
    pub fn facts(&self) -> impl Iterator<Item = FactId> + '_ {
        // Lowest set bit first: ascending, one step per fact rather than per bit.
        self.bits.iter().enumerate().flat_map(|(w, &bits)| {
            let mut rest = bits;
            std::iter::from_fn(move || {
                (rest != 0).then(|| {
                    let b = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    w * 64 + b
                })
            })
        })
    }

    /// Approximate heap size in bytes (for the memory limit).
    pub fn heap_bytes(&self) -> usize {
        self.bits.len() * 8 + self.fluents.len() * 8
    }
}

/// A grounded planning task.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Names of facts, `(pred arg ...)`.
    pub facts: Vec<String>,
    /// The numeric fluents.
    pub fluents: Vec<Fluent>,
    /// The ground trigger fluents (`(triggered s c4)`): each names the call of the
    /// operators that raise it (their [`Operator::attachment_trigger`]). The grounder
    /// lowers no update of a trigger, so none is in the state: a value that never changes
    /// would only make every state larger.
    pub triggers: Vec<Fluent>,
    /// The ground operators.
    pub operators: Vec<Operator>,
    /// The initial state.
    pub init: State,
    /// The goal.
    pub goal: Condition,
    /// The metric.
    pub metric: Metric,
    /// Fluents written by the attachment, in [`crate::attachment::Attachment::indirect_fluents`]
    /// order (empty without an attachment).
    pub indirect: Vec<FluentId>,
    /// True when no operator is durative. VAL times the steps of such a plan 1, 2, 3, ...
    /// whatever the file says, so `total-time` in the metric is the number of actions.
    pub steps_are_time_units: bool,
}

/// The gap between successive actions of a sequential schedule (VAL's `-t 0.001`).
pub const EPSILON: f64 = 0.001;

pub use crate::transition::{Inapplicable, Transition, apply_effects};

impl Task {
    /// Whether any operator is durative. The search runs durative actions one after
    /// another, so on such a task an exhausted search proves only that no *sequential*
    /// schedule exists (see the `ground` module docs on required concurrency).
    pub fn has_durative_actions(&self) -> bool {
        self.operators.iter().any(|op| op.duration.is_some())
    }

    /// Whether the goal holds in `state`.
    pub fn is_goal(&self, state: &State) -> bool {
        self.goal.holds(state, 0.0)
    }

    /// The metric's value to minimise after a plan with makespan `total_time` ends in
    /// `state` (a maximised metric is negated). `None` when it reads an undefined fluent.
    pub fn metric_cost(&self, state: &State, total_time: f64, plan_length: usize) -> Option<f64> {
        let total_time = self.total_time(total_time, plan_length);
        match &self.metric {
            Metric::PlanLength => Some(plan_length as f64),
            Metric::Expression { sense, expr } => {
                let v = expr.eval(&state.fluents, 0.0, total_time)?;
                Some(if *sense == Sense::Minimize { v } else { -v })
            }
        }
    }

    /// The metric's value as PDDL states it (not negated), for reports.
    pub fn metric_value(&self, state: &State, total_time: f64, plan_length: usize) -> Option<f64> {
        let total_time = self.total_time(total_time, plan_length);
        match &self.metric {
            Metric::PlanLength => Some(plan_length as f64),
            Metric::Expression { expr, .. } => expr.eval(&state.fluents, 0.0, total_time),
        }
    }

    /// The arguments of an attachment call by `op`: the action's, and the trigger
    /// fluent's (empty when the operator raises none).
    pub fn call_arguments<'t>(&'t self, op: &'t Operator) -> (Vec<&'t str>, Vec<&'t str>) {
        let args = op.args.iter().map(String::as_str).collect();
        let trigger_args = op
            .attachment_trigger
            .and_then(|t| self.triggers.get(t))
            .map(|t| t.args.iter().map(String::as_str).collect())
            .unwrap_or_default();
        (args, trigger_args)
    }

    /// `total-time` after `plan_length` actions ending at `makespan`: the makespan, or the
    /// number of actions when no operator is durative (see [`Task::steps_are_time_units`]).
    pub fn total_time(&self, makespan: f64, plan_length: usize) -> f64 {
        if self.steps_are_time_units {
            plan_length as f64
        } else {
            makespan
        }
    }

    /// Whether the metric reads `total-time`.
    pub fn metric_uses_time(&self) -> bool {
        fn uses(e: &Expr) -> bool {
            match e {
                Expr::TotalTime => true,
                Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                    uses(a) || uses(b)
                }
                Expr::Neg(a) => uses(a),
                _ => false,
            }
        }
        matches!(&self.metric, Metric::Expression { expr, .. } if uses(expr))
    }
}
