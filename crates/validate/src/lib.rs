//! Plan validation on the lifted PDDL model.
//!
//! Owns: checking a plan (IPC temporal or sequential, as read by `tmpnav-pddl`'s plan
//! reader) against a parsed domain and problem, and the value of the plan's metric. Only
//! the plan's own actions are instantiated, from their schemas, and their conditions and
//! effects are evaluated on a state of ground atoms and fluent values ([`state`]). Nothing
//! here is shared with the task planner (`tmpnav-task` grounds, folds statics, prunes by
//! reachability and compiles costs; none of that is used), so a grounding bug cannot hide
//! from the validator: it would have to be made twice.
//!
//! **Semantics** (PDDL 2.1, with VAL's choices where the language leaves room; the tests
//! compare verdicts with VAL's `Validate -t 0.001`):
//! - A plan is a set of happenings: the start and the end of each durative action, each
//!   instantaneous action, each timed initial literal. Happenings are executed in time
//!   order; two of them closer than [`TOLERANCE`] would be simultaneous, and checking
//!   simultaneous happenings for interference is not supported (an error says so). A
//!   sequential plan file (no times) puts its steps at times 1, 2, 3, ... (as VAL does);
//!   durative actions need the temporal format (their durations are part of the plan).
//!   Without durative actions in the domain, VAL times the steps 1, 2, 3, ... in the order
//!   of their stated times, and so does this validator (`total-time` is then the number of
//!   actions).
//! - A durative action's `at start` conditions hold in the state before its start, its
//!   `over all` conditions in every state strictly inside its interval (the state after
//!   its start and after every happening before its end), its `at end` conditions in the
//!   state before its end. Its stated duration must satisfy its `:duration` constraints in
//!   the state at start (`=` to within 0.001, the plan files' precision).
//! - Effects of one happening are all evaluated in the state before it; deletes, then
//!   adds (an add wins). Several `increase`/`decrease` of one fluent add up; any other
//!   pair of updates of one fluent in a happening makes the plan invalid (VAL).
//! - Reading an undefined fluent (in a condition, a duration, an effect's value or the
//!   metric) makes the plan invalid (VAL: "attempt to access undefined expression"); an
//!   `increase`, `decrease` or scaling of an undefined fluent starts from 0 (VAL's store
//!   defaults to 0); `assign` defines it.
//! - The goal must hold after the last happening; the metric is evaluated there with
//!   `total-time` the time of the last happening.
//! - Indirect fluents (written by a semantic attachment, not by the domain's actions) keep
//!   their `:init` values unless [`validate_with_indirect`] is given their values per step
//!   ([`indirect`]): they then hold during that step's end happening only.
//!
//! ```
//! let domain = tmpnav_pddl::parse_domain(
//!     "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p)))",
//!     "d.pddl",
//! )
//! .unwrap();
//! let problem =
//!     tmpnav_pddl::parse_problem("(define (problem q) (:domain d) (:goal (p)))", "q.pddl")
//!         .unwrap();
//! let plan = tmpnav_pddl::parse_plan("(a)\n", "a.plan").unwrap();
//! let v = tmpnav_validate::validate(&domain, &problem, &plan, "a.plan").unwrap();
//! assert_eq!(v.actions, 1);
//! ```

mod eval;
pub mod indirect;
pub mod state;

use eval::{Binding, Evaluator};
use indirect::{IndirectValues, StepEnd};
use state::{GroundAtom, LiftedState};
use tmpnav_pddl as pddl;

/// Happenings closer than this are simultaneous (VAL's `-t 0.001`, less rounding slack).
pub const TOLERANCE: f64 = 0.001 - 1e-9;

/// How far a stated duration may be from the value of an `=` constraint.
pub const DURATION_TOLERANCE: f64 = 0.001;

/// An invalid plan (or one this validator cannot judge), with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct PlanError {
    /// `file:line:column` of the step, or the file name for the plan as a whole.
    pub location: String,
    /// What is wrong.
    pub message: String,
}

/// The figures of a valid plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// The metric's value (as written: a maximised metric is not negated); the number of
    /// actions when the problem has no metric.
    pub metric: f64,
    /// Time of the last happening.
    pub makespan: f64,
    /// Number of actions.
    pub actions: usize,
}

/// One step of the plan, instantiated.
struct Instance<'a> {
    action: &'a pddl::Action,
    binding: Binding,
    args: Vec<String>,
    name: String,
    start: f64,
    duration: Option<f64>,
    location: String,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Event {
    /// An instantaneous action.
    Instant(usize),
    /// The start of a durative action.
    Start(usize),
    /// The end of a durative action.
    End(usize),
    /// A timed initial literal (index into the problem's `:init`).
    Literal(usize),
}

/// Check `plan` against `domain` and `problem` (see the crate docs). `file` names the
/// plan in messages; the steps' spans are turned into line and column through
/// `plan_source` when given.
pub fn validate(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    plan: &pddl::Plan,
    file: &str,
) -> Result<Validation, PlanError> {
    validate_with_source(domain, problem, plan, file, None)
}

/// [`validate`], with the plan's source file to report line and column of a bad step.
pub fn validate_with_source(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    plan: &pddl::Plan,
    file: &str,
    plan_source: Option<&pddl::SourceFile>,
) -> Result<Validation, PlanError> {
    validate_with_indirect(
        domain,
        problem,
        plan,
        file,
        plan_source,
        &mut indirect::none,
    )
}

/// [`validate_with_source`], with the indirect fluents' values of every step supplied by
/// `indirect` (see [`indirect`]): it is called at each step's end happening, in time order,
/// before that happening's conditions and effects are evaluated.
pub fn validate_with_indirect(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    plan: &pddl::Plan,
    file: &str,
    plan_source: Option<&pddl::SourceFile>,
    indirect: &mut IndirectValues<'_>,
) -> Result<Validation, PlanError> {
    let whole = |message: String| PlanError {
        location: file.to_owned(),
        message,
    };
    let ev = Evaluator::new(domain, problem);
    let mut state = LiftedState::from_problem(problem);
    let sequential = plan.format == pddl::PlanFormat::Sequential;
    // Without durative actions VAL times the steps 1, 2, 3, ... in the order of their stated
    // times, whatever those are (so `total-time` is the number of actions): do the same.
    let instantaneous = domain
        .actions
        .iter()
        .all(|a| matches!(a.body, pddl::ActionBody::Instant { .. }));
    let mut order: Vec<usize> = (0..plan.steps.len()).collect();
    order.sort_by(|&a, &b| {
        let time = |i: usize| plan.steps[i].time.unwrap_or(i as f64);
        time(a).total_cmp(&time(b))
    });
    let mut step_time = vec![0.0; plan.steps.len()];
    for (rank, &i) in order.iter().enumerate() {
        step_time[i] = (rank + 1) as f64;
    }

    // Instantiate the steps (sequential ones are timed as they are executed, below).
    let mut instances: Vec<Instance> = Vec::new();
    for (k, step) in plan.steps.iter().enumerate() {
        let location = match plan_source {
            Some(src) => {
                let lc = src.line_column(step.span.start);
                format!("{file}:{}:{}", lc.line, lc.column)
            }
            None => format!("{file}: step {}", k + 1),
        };
        let at = |message: String| PlanError {
            location: location.clone(),
            message,
        };
        let args: Vec<String> = step.args.iter().map(|a| a.text.clone()).collect();
        let name = if args.is_empty() {
            format!("({})", step.action.text)
        } else {
            format!("({} {})", step.action.text, args.join(" "))
        };
        let action = domain.action(step.action.as_str()).ok_or_else(|| {
            at(format!(
                "{name}: the domain has no action `{}`",
                step.action.text
            ))
        })?;
        if action.parameters.len() != args.len() {
            return Err(at(format!(
                "{name}: `{}` takes {} arguments, the plan gives {}",
                action.name.text,
                action.parameters.len(),
                args.len()
            )));
        }
        let mut binding = Binding::new();
        for (param, arg) in action.parameters.iter().zip(&args) {
            let ty = ev
                .object_type(arg)
                .ok_or_else(|| at(format!("{name}: `{arg}` is not an object of the problem")))?;
            if !domain.type_matches(ty, &param.ty) {
                return Err(at(format!(
                    "{name}: `{arg}` is a {ty}, but `{}` is a {}",
                    param.name.text, param.ty
                )));
            }
            binding.insert(param.name.text.clone(), arg.clone());
        }
        let durative = matches!(action.body, pddl::ActionBody::Durative { .. });
        if durative && sequential {
            return Err(at(format!(
                "not supported: {name} is a durative action in a sequential plan file; write the plan in the IPC temporal format (`0.000: {name} [DURATION]`)"
            )));
        }
        if !durative && step.duration.is_some_and(|d| d != 0.0) {
            return Err(at(format!(
                "{name} is instantaneous but is given a duration"
            )));
        }
        instances.push(Instance {
            action,
            binding,
            args,
            name,
            start: if instantaneous || sequential {
                step_time[k]
            } else {
                step.time.unwrap_or(step_time[k])
            },
            duration: if durative { step.duration } else { None },
            location,
        });
    }

    // Happenings in time order. Sequential durative steps get their times while running.
    let mut events: Vec<(f64, Event)> = Vec::new();
    for (i, inst) in instances.iter().enumerate() {
        match inst.action.body {
            pddl::ActionBody::Instant { .. } => events.push((inst.start, Event::Instant(i))),
            pddl::ActionBody::Durative { .. } => events.push((inst.start, Event::Start(i))),
        }
    }
    for (i, element) in problem.init.iter().enumerate() {
        if let pddl::InitKind::Timed { time, .. } = element.kind {
            events.push((time, Event::Literal(i)));
        }
    }
    let mut running: Vec<usize> = Vec::new();
    let mut makespan = 0.0_f64;
    let mut pending: Vec<(f64, Event)> = events;
    // The earliest happening left (simultaneous ones are refused below, so the order
    // among equal times only picks which one the message names).
    while let Some(next) = pending
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.0.total_cmp(&b.1.0))
        .map(|(i, _)| i)
    {
        let (time, event) = pending.swap_remove(next);
        if let Some((other_time, other)) =
            pending.iter().find(|(t, _)| (t - time).abs() < TOLERANCE)
        {
            let what = |e: &Event| describe(e, &instances, problem);
            return Err(whole(format!(
                "not supported: {} at {time:.3} and {} at {other_time:.3} are closer than {}: this validator does not check simultaneous happenings for interference",
                what(&event),
                what(other),
                TOLERANCE + 1e-9
            )));
        }
        if time < 0.0 {
            return Err(whole(format!(
                "{} happens at {time:.3}, before time 0",
                describe(&event, &instances, problem)
            )));
        }
        makespan = makespan.max(time);
        // The step's indirect values hold during its end happening only.
        let saved = match event {
            Event::Instant(i) | Event::End(i) => {
                let inst = &instances[i];
                let step = StepEnd {
                    step: i,
                    action: &inst.action.name.text,
                    args: &inst.args,
                    time,
                };
                let at = |m: String| PlanError {
                    location: inst.location.clone(),
                    message: format!("{}: {m}", inst.name),
                };
                let values = indirect(&step).map_err(at)?;
                Some(indirect::overlay(domain, &mut state, values).map_err(at)?)
            }
            Event::Start(_) | Event::Literal(_) => None,
        };
        let before = state.clone();
        match event {
            Event::Literal(i) => {
                if let pddl::InitKind::Timed { atom, positive, .. } = &problem.init[i].kind {
                    let ground = GroundAtom::of(atom);
                    if *positive {
                        state.facts.insert(ground);
                    } else {
                        state.facts.remove(&ground);
                    }
                }
            }
            Event::Instant(i) => {
                let inst = &instances[i];
                let at = |m: String| PlanError {
                    location: inst.location.clone(),
                    message: format!("{} is not applicable: {m}", inst.name),
                };
                if let pddl::ActionBody::Instant {
                    precondition,
                    effect,
                } = &inst.action.body
                {
                    if let Some(c) = precondition
                        && !ev
                            .holds(c, &inst.binding, &before, None, None)
                            .map_err(at)?
                    {
                        return Err(at("its precondition does not hold".to_owned()));
                    }
                    if let Some(e) = effect {
                        ev.apply(e, &inst.binding, &before, &mut state, None, None)
                            .map_err(at)?;
                    }
                }
            }
            Event::Start(i) => {
                let (condition, duration_constraints) = match &instances[i].action.body {
                    pddl::ActionBody::Durative {
                        condition,
                        duration,
                        ..
                    } => (condition.as_ref(), duration),
                    pddl::ActionBody::Instant { .. } => continue,
                };
                let inst = &instances[i];
                let (location, name) = (inst.location.clone(), inst.name.clone());
                let at = |m: String| PlanError {
                    location: location.clone(),
                    message: format!("{name} cannot start: {m}"),
                };
                if let Some(c) = condition
                    && !ev
                        .holds(
                            c,
                            &inst.binding,
                            &before,
                            Some(pddl::TimeSpec::AtStart),
                            None,
                        )
                        .map_err(at)?
                {
                    return Err(at("a condition at start does not hold".to_owned()));
                }
                let duration = ev
                    .duration(duration_constraints, &inst.binding, &before, inst.duration)
                    .map_err(at)?;
                if duration <= 0.0 {
                    return Err(at(format!(
                        "its duration must be positive, it is {duration}"
                    )));
                }
                instances[i].duration = Some(duration);
                let inst = &instances[i];
                if let pddl::ActionBody::Durative {
                    effect: Some(e), ..
                } = &inst.action.body
                {
                    ev.apply(
                        e,
                        &inst.binding,
                        &before,
                        &mut state,
                        Some(pddl::TimeSpec::AtStart),
                        Some(duration),
                    )
                    .map_err(at)?;
                }
                running.push(i);
                pending.push((time + duration, Event::End(i)));
            }
            Event::End(i) => {
                running.retain(|&r| r != i);
                let inst = &instances[i];
                let duration = inst.duration.unwrap_or(0.0);
                let at = |m: String| PlanError {
                    location: inst.location.clone(),
                    message: format!("{} cannot end at {time:.3}: {m}", inst.name),
                };
                if let pddl::ActionBody::Durative {
                    condition, effect, ..
                } = &inst.action.body
                {
                    if let Some(c) = condition
                        && !ev
                            .holds(
                                c,
                                &inst.binding,
                                &before,
                                Some(pddl::TimeSpec::AtEnd),
                                Some(duration),
                            )
                            .map_err(at)?
                    {
                        return Err(at("a condition at end does not hold".to_owned()));
                    }
                    if let Some(e) = effect {
                        ev.apply(
                            e,
                            &inst.binding,
                            &before,
                            &mut state,
                            Some(pddl::TimeSpec::AtEnd),
                            Some(duration),
                        )
                        .map_err(at)?;
                    }
                }
            }
        }
        if let Some(saved) = saved {
            indirect::restore(&mut state, saved);
        }
        // Over-all conditions of every action still running hold after this happening.
        for &r in &running {
            let inst = &instances[r];
            if let pddl::ActionBody::Durative {
                condition: Some(c), ..
            } = &inst.action.body
            {
                let at = |m: String| PlanError {
                    location: inst.location.clone(),
                    message: format!("{}: {m}", inst.name),
                };
                if !ev
                    .holds(
                        c,
                        &inst.binding,
                        &state,
                        Some(pddl::TimeSpec::OverAll),
                        inst.duration,
                    )
                    .map_err(at)?
                {
                    return Err(at(format!(
                        "an over-all condition does not hold after the happening at {time:.3}"
                    )));
                }
            }
        }
    }
    if !ev
        .holds(&problem.goal, &Binding::new(), &state, None, None)
        .map_err(|m| whole(format!("the goal cannot be evaluated: {m}")))?
    {
        return Err(whole(
            "the goal does not hold at the end of the plan".to_owned(),
        ));
    }
    let metric = match &problem.metric {
        None => instances.len() as f64,
        Some(m) => ev
            .metric(&m.expr, &state, makespan)
            .map_err(|e| whole(format!("the metric cannot be evaluated: {e}")))?,
    };
    Ok(Validation {
        metric,
        makespan,
        actions: instances.len(),
    })
}

fn describe(event: &Event, instances: &[Instance], problem: &pddl::Problem) -> String {
    match *event {
        Event::Instant(i) => instances[i].name.clone(),
        Event::Start(i) => format!("the start of {}", instances[i].name),
        Event::End(i) => format!("the end of {}", instances[i].name),
        Event::Literal(i) => match &problem.init[i].kind {
            pddl::InitKind::Timed { atom, .. } => {
                format!("the timed literal {}", GroundAtom::of(atom))
            }
            _ => "a timed literal".to_owned(),
        },
    }
}
