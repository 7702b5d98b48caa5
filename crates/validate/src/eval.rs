//! Evaluating the lifted model: conditions, numeric expressions, durations and effects of
//! one action instance, under a binding of its variables, on a [`LiftedState`].

use crate::DURATION_TOLERANCE;
use crate::state::{GroundAtom, LiftedState};
use std::collections::HashMap;
use tmpnav_pddl as pddl;

/// Variable (lower case, with `?`) to object.
pub type Binding = HashMap<String, String>;

/// Why something could not be evaluated (an undefined fluent, a division by zero, ...):
/// the plan is invalid there.
pub type EvalError = String;

/// What one happening changes, gathered in the state before it.
#[derive(Default)]
struct Changes {
    adds: Vec<GroundAtom>,
    dels: Vec<GroundAtom>,
    updates: Vec<(GroundAtom, pddl::AssignOp, f64)>,
}

/// Evaluates conditions and effects of the domain's schemas for the problem's objects.
pub struct Evaluator<'a> {
    domain: &'a pddl::Domain,
    objects: Vec<(String, &'a pddl::TypeRef)>,
}

impl<'a> Evaluator<'a> {
    /// The domain's constants and the problem's objects.
    pub fn new(domain: &'a pddl::Domain, problem: &'a pddl::Problem) -> Evaluator<'a> {
        let objects = domain
            .constants
            .iter()
            .chain(&problem.objects)
            .map(|o| (o.name.text.clone(), &o.ty))
            .collect();
        Evaluator { domain, objects }
    }

    /// The declared type of object `name`, if it is one.
    pub fn object_type(&self, name: &str) -> Option<&'a pddl::TypeRef> {
        self.objects
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, t)| *t)
    }

    fn objects_of(&self, ty: &pddl::TypeRef) -> Vec<String> {
        self.objects
            .iter()
            .filter(|(_, t)| self.domain.type_matches(t, ty))
            .map(|(n, _)| n.clone())
            .collect()
    }

    /// Every extension of `binding` by `vars`, over the objects of their types.
    fn extensions(&self, binding: &Binding, vars: &[pddl::TypedName]) -> Vec<Binding> {
        let mut out = vec![binding.clone()];
        for var in vars {
            let objects = self.objects_of(&var.ty);
            out = out
                .into_iter()
                .flat_map(|b| {
                    objects.iter().map(move |o| {
                        let mut b = b.clone();
                        b.insert(var.name.text.clone(), o.clone());
                        b
                    })
                })
                .collect();
        }
        out
    }

    fn term(&self, t: &pddl::Term, binding: &Binding) -> Result<String, EvalError> {
        match t {
            pddl::Term::Name(n) => Ok(n.text.clone()),
            pddl::Term::Variable(v) => binding
                .get(&v.text)
                .cloned()
                .ok_or_else(|| format!("`{}` is not bound", v.original)),
        }
    }

    fn ground(
        &self,
        name: &pddl::Name,
        args: &[pddl::Term],
        binding: &Binding,
    ) -> Result<GroundAtom, EvalError> {
        Ok(GroundAtom {
            name: name.text.clone(),
            args: args
                .iter()
                .map(|t| self.term(t, binding))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Value of `e`; `duration` stands for `?duration`, `total_time` for `total-time`.
    fn eval(
        &self,
        e: &pddl::NumExpr,
        binding: &Binding,
        state: &LiftedState,
        duration: Option<f64>,
        total_time: Option<f64>,
    ) -> Result<f64, EvalError> {
        use pddl::NumExprKind as K;
        let value = match &e.kind {
            K::Number(v) => *v,
            K::Duration => duration.ok_or("`?duration` has no value here")?,
            K::TotalTime => total_time.ok_or("`total-time` has no value here")?,
            K::Fluent(f) => {
                let atom = self.ground(&f.function, &f.args, binding)?;
                match state.values.get(&atom) {
                    Some(v) => *v,
                    None => return Err(format!("{atom} is undefined")),
                }
            }
            K::Neg(a) => -self.eval(a, binding, state, duration, total_time)?,
            K::Binary(op, a, b) => {
                let x = self.eval(a, binding, state, duration, total_time)?;
                let y = self.eval(b, binding, state, duration, total_time)?;
                match op {
                    pddl::BinaryOp::Add => x + y,
                    pddl::BinaryOp::Sub => x - y,
                    pddl::BinaryOp::Mul => x * y,
                    pddl::BinaryOp::Div if y == 0.0 => {
                        return Err("a division by zero".to_owned());
                    }
                    pddl::BinaryOp::Div => x / y,
                }
            }
        };
        if value.is_finite() {
            Ok(value)
        } else {
            Err(format!("an expression evaluates to {value}"))
        }
    }

    /// The metric's value at the end of a plan of makespan `total_time`.
    pub fn metric(
        &self,
        e: &pddl::NumExpr,
        state: &LiftedState,
        total_time: f64,
    ) -> Result<f64, EvalError> {
        self.eval(e, &Binding::new(), state, None, Some(total_time))
    }

    /// Whether the part of `c` timed `part` holds in `state` (`None`: all of it, for an
    /// instantaneous action's precondition or the goal). Untimed parts of a durative
    /// action's condition (the checker refuses them) count as `at start`.
    pub fn holds(
        &self,
        c: &pddl::Condition,
        binding: &Binding,
        state: &LiftedState,
        part: Option<pddl::TimeSpec>,
        duration: Option<f64>,
    ) -> Result<bool, EvalError> {
        use pddl::ConditionKind as K;
        if let Some(want) = part {
            match &c.kind {
                K::And(parts) => {
                    for p in parts {
                        if !self.holds(p, binding, state, part, duration)? {
                            return Ok(false);
                        }
                    }
                    return Ok(true);
                }
                K::Forall(vars, inner) if has_timed(inner) => {
                    for b in self.extensions(binding, vars) {
                        if !self.holds(inner, &b, state, part, duration)? {
                            return Ok(false);
                        }
                    }
                    return Ok(true);
                }
                K::Timed(spec, inner) => {
                    return if *spec == want {
                        self.holds(inner, binding, state, None, duration)
                    } else {
                        Ok(true)
                    };
                }
                _ if want != pddl::TimeSpec::AtStart => return Ok(true),
                _ => {}
            }
        }
        Ok(match &c.kind {
            K::And(parts) => {
                for p in parts {
                    if !self.holds(p, binding, state, None, duration)? {
                        return Ok(false);
                    }
                }
                true
            }
            K::Or(parts) => {
                for p in parts {
                    if self.holds(p, binding, state, None, duration)? {
                        return Ok(true);
                    }
                }
                false
            }
            K::Not(inner) => !self.holds(inner, binding, state, None, duration)?,
            K::Imply(a, b) => {
                !self.holds(a, binding, state, None, duration)?
                    || self.holds(b, binding, state, None, duration)?
            }
            K::Exists(vars, inner) => {
                for b in self.extensions(binding, vars) {
                    if self.holds(inner, &b, state, None, duration)? {
                        return Ok(true);
                    }
                }
                false
            }
            K::Forall(vars, inner) => {
                for b in self.extensions(binding, vars) {
                    if !self.holds(inner, &b, state, None, duration)? {
                        return Ok(false);
                    }
                }
                true
            }
            K::Atom(a) => state
                .facts
                .contains(&self.ground(&a.predicate, &a.args, binding)?),
            K::Equal(a, b) => self.term(a, binding)? == self.term(b, binding)?,
            K::Compare(op, a, b) => {
                let x = self.eval(a, binding, state, duration, None)?;
                let y = self.eval(b, binding, state, duration, None)?;
                match op {
                    pddl::CompareOp::Lt => x < y,
                    pddl::CompareOp::Le => x <= y,
                    pddl::CompareOp::Eq => x == y,
                    pddl::CompareOp::Ge => x >= y,
                    pddl::CompareOp::Gt => x > y,
                }
            }
            K::Timed(_, inner) => self.holds(inner, binding, state, None, duration)?,
        })
    }

    /// The duration of a durative action started in `state`: the stated one, checked
    /// against every constraint, or the value of its `=` constraint when none is stated.
    pub fn duration(
        &self,
        constraints: &[pddl::DurationConstraint],
        binding: &Binding,
        state: &LiftedState,
        stated: Option<f64>,
    ) -> Result<f64, EvalError> {
        let mut exact = None;
        let mut checks = Vec::new();
        for c in constraints {
            if c.time == Some(pddl::TimeSpec::AtEnd) {
                return Err("not supported: a duration constraint `at end`".to_owned());
            }
            let v = self.eval(&c.value, binding, state, None, None)?;
            if c.op == pddl::CompareOp::Eq {
                exact = Some(v);
            }
            checks.push((c.op, v));
        }
        let d = match (stated, exact) {
            (Some(d), _) => d,
            (None, Some(v)) => v,
            (None, None) => {
                return Err(
                    "the plan must state its duration (it has no `=` constraint)".to_owned(),
                );
            }
        };
        for (op, v) in checks {
            let ok = match op {
                pddl::CompareOp::Eq => (d - v).abs() <= DURATION_TOLERANCE,
                pddl::CompareOp::Le => d <= v + DURATION_TOLERANCE,
                pddl::CompareOp::Lt => d < v,
                pddl::CompareOp::Ge => d >= v - DURATION_TOLERANCE,
                pddl::CompareOp::Gt => d > v,
            };
            if !ok {
                let sym = match op {
                    pddl::CompareOp::Eq => "=",
                    pddl::CompareOp::Le => "<=",
                    pddl::CompareOp::Lt => "<",
                    pddl::CompareOp::Ge => ">=",
                    pddl::CompareOp::Gt => ">",
                };
                return Err(format!(
                    "its duration {d} breaks its constraint ?duration {sym} {v}"
                ));
            }
        }
        Ok(d)
    }

    /// Apply the part of `e` timed `part` (`None`: an instantaneous action's effect), all
    /// evaluated in `before`, to `after` (see the crate docs for the rules).
    pub fn apply(
        &self,
        e: &pddl::Effect,
        binding: &Binding,
        before: &LiftedState,
        after: &mut LiftedState,
        part: Option<pddl::TimeSpec>,
        duration: Option<f64>,
    ) -> Result<(), EvalError> {
        let mut changes = Changes::default();
        self.gather(
            e,
            binding,
            before,
            part,
            part.is_none(),
            duration,
            &mut changes,
        )?;
        for d in changes.dels {
            after.facts.remove(&d);
        }
        for a in changes.adds {
            after.facts.insert(a);
        }
        let additive =
            |op: pddl::AssignOp| matches!(op, pddl::AssignOp::Increase | pddl::AssignOp::Decrease);
        for (i, (target, op, _)) in changes.updates.iter().enumerate() {
            if changes.updates[..i]
                .iter()
                .any(|(t, o, _)| t == target && !(additive(*o) && additive(*op)))
            {
                return Err(format!(
                    "it updates {target} twice in one happening, not both by increase or decrease"
                ));
            }
        }
        let mut seen: Vec<&GroundAtom> = Vec::new();
        for (target, op, value) in &changes.updates {
            // VAL starts an update of an undefined fluent from 0.
            let base = if seen.contains(&target) {
                after.values.get(target).copied().unwrap_or(0.0)
            } else {
                seen.push(target);
                before.values.get(target).copied().unwrap_or(0.0)
            };
            let new = match op {
                pddl::AssignOp::Assign => *value,
                pddl::AssignOp::Increase => base + value,
                pddl::AssignOp::Decrease => base - value,
                pddl::AssignOp::ScaleUp => base * value,
                pddl::AssignOp::ScaleDown if *value == 0.0 => {
                    return Err(format!("it scales {target} down by 0"));
                }
                pddl::AssignOp::ScaleDown => base / value,
            };
            if !new.is_finite() {
                return Err(format!("it makes {target} {new}"));
            }
            after.values.insert(target.clone(), new);
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn gather(
        &self,
        e: &pddl::Effect,
        binding: &Binding,
        before: &LiftedState,
        part: Option<pddl::TimeSpec>,
        in_part: bool,
        duration: Option<f64>,
        out: &mut Changes,
    ) -> Result<(), EvalError> {
        use pddl::EffectKind as K;
        match &e.kind {
            K::And(parts) => {
                for p in parts {
                    self.gather(p, binding, before, part, in_part, duration, out)?;
                }
            }
            K::Forall(vars, inner) => {
                for b in self.extensions(binding, vars) {
                    self.gather(inner, &b, before, part, in_part, duration, out)?;
                }
            }
            K::Timed(spec, inner) => {
                let here = part == Some(*spec);
                self.gather(inner, binding, before, part, here, duration, out)?;
            }
            K::When(c, inner) => {
                let effect_time = effect_time(inner);
                let applies_here = match effect_time {
                    Some(t) => part == Some(t),
                    None => in_part,
                };
                if !applies_here {
                    return Ok(());
                }
                if let (Some(ct), Some(et)) = (condition_time(c), effect_time.or(part))
                    && ct != et
                {
                    return Err("not supported: a conditional effect whose condition is at a different time than its effect".to_owned());
                }
                if self.holds(c, binding, before, None, duration)? {
                    self.gather(inner, binding, before, part, true, duration, out)?;
                }
            }
            _ if !in_part => {}
            K::Add(a) => out.adds.push(self.ground(&a.predicate, &a.args, binding)?),
            K::Delete(a) => out.dels.push(self.ground(&a.predicate, &a.args, binding)?),
            K::Update(op, f, value) => {
                let target = self.ground(&f.function, &f.args, binding)?;
                let v = self.eval(value, binding, before, duration, None)?;
                out.updates.push((target, *op, v));
            }
        }
        Ok(())
    }
}

fn has_timed(c: &pddl::Condition) -> bool {
    use pddl::ConditionKind as K;
    match &c.kind {
        K::Timed(..) => true,
        K::And(parts) => parts.iter().any(has_timed),
        K::Forall(_, inner) => has_timed(inner),
        _ => false,
    }
}

fn effect_time(e: &pddl::Effect) -> Option<pddl::TimeSpec> {
    match &e.kind {
        pddl::EffectKind::Timed(t, _) => Some(*t),
        _ => None,
    }
}

fn condition_time(c: &pddl::Condition) -> Option<pddl::TimeSpec> {
    match &c.kind {
        pddl::ConditionKind::Timed(t, _) => Some(*t),
        _ => None,
    }
}
