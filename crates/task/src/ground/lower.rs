//! Lowering (build_model): an action under a binding becomes operators (one per
//! duration choice), with conditions, expressions and effects in the task's form.

use super::simplify::{fold, merge_effects};
use super::*;

impl Grounder<'_> {
    pub(super) fn ground_action(
        &mut self,
        action: &pddl::Action,
        binding: &Binding,
        args: Vec<String>,
    ) -> Result<Vec<Operator>, GroundError> {
        let src = self.domain.source.clone();
        let mut conds: [Vec<Condition>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        if let Some(c) = action.condition() {
            let t = if action.is_durative() {
                None
            } else {
                Some(Time::Start)
            };
            self.ground_timed_condition(c, binding, t, &mut conds, &src)?;
        }
        let [start, over_all, end] = conds;
        let pre_start = simplify(Condition::And(start));
        let over_all = simplify(Condition::And(over_all));
        let pre_end = simplify(Condition::And(end));
        if pre_start.is_false() || over_all.is_false() || pre_end.is_false() {
            return Ok(Vec::new());
        }
        let mut effs: [Vec<Effect>; 2] = [Vec::new(), Vec::new()];
        self.current_trigger = None;
        if let Some(e) = action.effect() {
            let t = if action.is_durative() {
                None
            } else {
                Some(Time::Start)
            };
            self.ground_effect(e, binding, t, Condition::True, &mut effs, &src)?;
        }
        let [eff_start, eff_end] = effs;
        let eff_start = merge_effects(eff_start);
        let eff_end = merge_effects(eff_end);
        let (durations, duration_constraints) = match &action.body {
            pddl::ActionBody::Instant { .. } => (vec![None], Vec::new()),
            pddl::ActionBody::Durative { duration, .. } => {
                let (variants, constraints) =
                    self.ground_duration(duration, binding, action, &src)?;
                (variants.into_iter().map(Some).collect(), constraints)
            }
        };
        // Which operators need the attachment.
        let mut read = Vec::new();
        for e in &eff_end {
            e.condition.fluents_read(&mut read);
            for n in &e.numeric {
                n.expr.fluents_read(&mut read);
            }
            for (_, x) in &e.cost {
                x.fluents_read(&mut read);
            }
        }
        over_all.fluents_read(&mut read);
        pre_end.fluents_read(&mut read);
        let calls_attachment = read.iter().any(|&f| self.fluents[f].indirect);
        let mut start_read = Vec::new();
        pre_start.fluents_read(&mut start_read);
        for e in &eff_start {
            e.condition.fluents_read(&mut start_read);
            for n in &e.numeric {
                n.expr.fluents_read(&mut start_read);
            }
            for (_, x) in &e.cost {
                x.fluents_read(&mut start_read);
            }
        }
        if start_read.iter().any(|&f| self.fluents[f].indirect) {
            return Err(err_at(
                &src,
                action.name.span,
                format!(
                    "not supported: `{}` reads an indirect fluent at start; the attachment answers only once the action has started (read it at end)",
                    action.name
                ),
            ));
        }
        let mut ops = Vec::new();
        for duration in durations {
            if let Some(Expr::Const(d)) = &duration
                && (d.is_nan() || *d < 0.0)
            {
                continue;
            }
            ops.push(Operator {
                name: action.name.text.clone(),
                args: args.clone(),
                duration,
                duration_constraints: duration_constraints.clone(),
                pre_start: pre_start.clone(),
                over_all: over_all.clone(),
                pre_end: pre_end.clone(),
                eff_start: eff_start.clone(),
                eff_end: eff_end.clone(),
                attachment_trigger: if calls_attachment {
                    self.current_trigger
                } else {
                    None
                },
                calls_attachment,
            });
        }
        Ok(ops)
    }

    pub(super) fn ground_duration(
        &mut self,
        constraints: &[pddl::DurationConstraint],
        binding: &Binding,
        action: &pddl::Action,
        src: &pddl::SourceFile,
    ) -> Result<DurationChoice, GroundError> {
        let mut exact = None;
        let mut lower = None;
        let mut upper = None;
        let mut bounds = Vec::new();
        for c in constraints {
            if c.time == Some(pddl::TimeSpec::AtEnd) {
                return Err(err_at(
                    src,
                    c.span,
                    "not supported: duration constraints `at end`",
                ));
            }
            let v = self.ground_expr(&c.value, binding, src)?;
            match c.op {
                pddl::CompareOp::Eq => exact = exact.or(Some(v.clone())),
                pddl::CompareOp::Ge => lower = Some(v.clone()),
                pddl::CompareOp::Le => upper = Some(v.clone()),
                pddl::CompareOp::Lt | pddl::CompareOp::Gt => {
                    return Err(err_at(
                        src,
                        c.span,
                        "not supported: strict duration inequalities",
                    ));
                }
            }
            let cmp = match c.op {
                pddl::CompareOp::Ge => Cmp::Ge,
                pddl::CompareOp::Le => Cmp::Le,
                _ => Cmp::Eq,
            };
            bounds.push((cmp, v));
        }
        // The search picks a duration: the exact one, or else the shortest and the longest
        // allowed (two operators), since an action whose effects read ?duration (a charge)
        // may be worth running long while a longer one otherwise only delays.
        if let Some(e) = exact {
            return Ok((vec![e], bounds));
        }
        match (lower, upper) {
            (Some(l), Some(u)) => Ok((vec![l, u], bounds)),
            (Some(e), None) | (None, Some(e)) => Ok((vec![e], bounds)),
            (None, None) => Err(err_at(
                src,
                action.name.span,
                format!("durative action `{}` has no duration", action.name),
            )),
        }
    }

    pub(super) fn ground_timed_condition(
        &mut self,
        c: &pddl::Condition,
        binding: &Binding,
        time: Option<Time>,
        out: &mut [Vec<Condition>; 3],
        src: &pddl::SourceFile,
    ) -> Result<(), GroundError> {
        use pddl::ConditionKind as K;
        match (&c.kind, time) {
            (K::And(parts), _) => {
                for p in parts {
                    self.ground_timed_condition(p, binding, time, out, src)?;
                }
                Ok(())
            }
            (K::Timed(spec, inner), _) => {
                let t = match spec {
                    pddl::TimeSpec::AtStart => Time::Start,
                    pddl::TimeSpec::OverAll => Time::OverAll,
                    pddl::TimeSpec::AtEnd => Time::End,
                };
                self.ground_timed_condition(inner, binding, Some(t), out, src)
            }
            (K::Forall(vars, inner), None) => {
                for b in self.extend_bindings(binding, vars) {
                    self.ground_timed_condition(inner, &b, None, out, src)?;
                }
                Ok(())
            }
            (_, t) => {
                let g = self.ground_condition(c, binding, src)?;
                let slot = match t.unwrap_or(Time::Start) {
                    Time::Start => 0,
                    Time::OverAll => 1,
                    Time::End => 2,
                };
                out[slot].push(g);
                Ok(())
            }
        }
    }

    pub(super) fn extend_bindings(
        &mut self,
        binding: &Binding,
        vars: &[pddl::TypedName],
    ) -> Vec<Binding> {
        let mut result = vec![binding.clone()];
        for v in vars {
            let objs = self.objects_of(&v.ty);
            let mut next = Vec::new();
            for b in &result {
                for o in &objs {
                    let mut nb = b.clone();
                    nb.insert(v.name.text.clone(), o.clone());
                    next.push(nb);
                }
            }
            result = next;
        }
        result
    }

    pub(super) fn term(
        &self,
        t: &pddl::Term,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<String, GroundError> {
        match t {
            pddl::Term::Name(n) => Ok(n.text.clone()),
            pddl::Term::Variable(v) => binding
                .get(&v.text)
                .cloned()
                .ok_or_else(|| err_at(src, v.span, format!("variable `{}` is not bound", v))),
        }
    }

    pub(super) fn ground_condition(
        &mut self,
        c: &pddl::Condition,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<Condition, GroundError> {
        use pddl::ConditionKind as K;
        Ok(match &c.kind {
            K::And(parts) => Condition::And(
                parts
                    .iter()
                    .map(|p| self.ground_condition(p, binding, src))
                    .collect::<Result<_, _>>()?,
            ),
            K::Or(parts) => Condition::Or(
                parts
                    .iter()
                    .map(|p| self.ground_condition(p, binding, src))
                    .collect::<Result<_, _>>()?,
            ),
            K::Not(inner) => negate(self.ground_condition(inner, binding, src)?),
            K::Imply(a, b) => Condition::Or(vec![
                negate(self.ground_condition(a, binding, src)?),
                self.ground_condition(b, binding, src)?,
            ]),
            K::Exists(vars, inner) => {
                let mut parts = Vec::new();
                for b in self.extend_bindings(binding, vars) {
                    parts.push(self.ground_condition(inner, &b, src)?);
                }
                Condition::Or(parts)
            }
            K::Forall(vars, inner) => {
                let mut parts = Vec::new();
                for b in self.extend_bindings(binding, vars) {
                    parts.push(self.ground_condition(inner, &b, src)?);
                }
                Condition::And(parts)
            }
            K::Atom(a) => {
                let args = a
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                if self.static_preds.contains(&a.predicate.text) {
                    if self.init_facts.contains(&(a.predicate.text.clone(), args)) {
                        Condition::True
                    } else {
                        Condition::False
                    }
                } else {
                    Condition::Fact(self.fact_id(&a.predicate.text, args))
                }
            }
            K::Equal(a, b) => {
                if self.term(a, binding, src)? == self.term(b, binding, src)? {
                    Condition::True
                } else {
                    Condition::False
                }
            }
            K::Compare(op, a, b) => {
                let a = self.ground_expr(a, binding, src)?;
                let b = self.ground_expr(b, binding, src)?;
                let cmp = match op {
                    pddl::CompareOp::Lt => Cmp::Lt,
                    pddl::CompareOp::Le => Cmp::Le,
                    pddl::CompareOp::Eq => Cmp::Eq,
                    pddl::CompareOp::Ge => Cmp::Ge,
                    pddl::CompareOp::Gt => Cmp::Gt,
                };
                match (a.as_const(), b.as_const()) {
                    // An undefined static fluent: kept as a comparison that fails under
                    // negation too (VAL rejects reading it, `not` or no `not`).
                    (Some(x), Some(y)) if x.is_nan() || y.is_nan() => {
                        Condition::Compare(cmp, Expr::Const(f64::NAN), Expr::Const(f64::NAN))
                    }
                    (Some(x), Some(y)) => {
                        if cmp.holds(x, y) {
                            Condition::True
                        } else {
                            Condition::False
                        }
                    }
                    _ => Condition::Compare(cmp, a, b),
                }
            }
            K::Timed(_, inner) => self.ground_condition(inner, binding, src)?,
        })
    }

    pub(super) fn ground_expr(
        &mut self,
        e: &pddl::NumExpr,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<Expr, GroundError> {
        Ok(match &e.kind {
            pddl::NumExprKind::Number(v) => Expr::Const(*v),
            pddl::NumExprKind::Duration => Expr::Duration,
            pddl::NumExprKind::TotalTime => Expr::TotalTime,
            pddl::NumExprKind::Fluent(f) => {
                let args = f
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                match self.role(&f.function.text) {
                    FunctionRole::Static => Expr::Const(
                        self.init_values
                            .get(&(f.function.text.clone(), args))
                            .copied()
                            .unwrap_or(f64::NAN),
                    ),
                    _ => Expr::Fluent(self.fluent_id(&f.function.text, args)),
                }
            }
            pddl::NumExprKind::Binary(op, a, b) => {
                let a = Box::new(self.ground_expr(a, binding, src)?);
                let b = Box::new(self.ground_expr(b, binding, src)?);
                let e = match op {
                    pddl::BinaryOp::Add => Expr::Add(a, b),
                    pddl::BinaryOp::Sub => Expr::Sub(a, b),
                    pddl::BinaryOp::Mul => Expr::Mul(a, b),
                    pddl::BinaryOp::Div => Expr::Div(a, b),
                };
                fold(e)
            }
            pddl::NumExprKind::Neg(a) => {
                fold(Expr::Neg(Box::new(self.ground_expr(a, binding, src)?)))
            }
        })
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn ground_effect(
        &mut self,
        e: &pddl::Effect,
        binding: &Binding,
        time: Option<Time>,
        when: Condition,
        out: &mut [Vec<Effect>; 2],
        src: &pddl::SourceFile,
    ) -> Result<(), GroundError> {
        use pddl::EffectKind as K;
        let slot = match time {
            Some(Time::End) => 1,
            _ => 0,
        };
        let empty = |condition: Condition| Effect {
            condition,
            adds: Vec::new(),
            dels: Vec::new(),
            numeric: Vec::new(),
            cost: Vec::new(),
            dropped: Vec::new(),
        };
        match &e.kind {
            K::And(parts) => {
                for p in parts {
                    self.ground_effect(p, binding, time, when.clone(), out, src)?;
                }
            }
            K::Timed(spec, inner) => {
                let t = match spec {
                    pddl::TimeSpec::AtEnd => Time::End,
                    _ => Time::Start,
                };
                self.ground_effect(inner, binding, Some(t), when, out, src)?;
            }
            K::Forall(vars, inner) => {
                for b in self.extend_bindings(binding, vars) {
                    self.ground_effect(inner, &b, time, when.clone(), out, src)?;
                }
            }
            K::When(c, inner) => {
                let effect_at = effect_time(inner).or(time);
                if let (Some(t), Some(ct)) = (effect_at, condition_time(c))
                    && t != ct
                {
                    return Err(err_at(
                        src,
                        c.span,
                        "not supported: a conditional effect whose condition is at a different time than its effect",
                    ));
                }
                let gc = simplify(self.ground_condition(c, binding, src)?);
                if gc.is_false() {
                    return Ok(());
                }
                let joined = simplify(Condition::And(vec![when, gc]));
                let t = time.or(condition_time(c));
                self.ground_effect(inner, binding, t, joined, out, src)?;
            }
            K::Add(a) | K::Delete(a) => {
                let args = a
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                let id = self.fact_id(&a.predicate.text, args);
                let mut eff = empty(when);
                if matches!(e.kind, K::Add(_)) {
                    eff.adds.push(id);
                } else {
                    eff.dels.push(id);
                }
                out[slot].push(eff);
            }
            K::Update(op, f, value) => {
                let args = f
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                let role = self.role(&f.function.text);
                let expr = self.ground_expr(value, binding, src)?;
                let numeric_op = match op {
                    pddl::AssignOp::Assign => NumericOp::Assign,
                    pddl::AssignOp::Increase => NumericOp::Increase,
                    pddl::AssignOp::Decrease => NumericOp::Decrease,
                    pddl::AssignOp::ScaleUp => NumericOp::ScaleUp,
                    pddl::AssignOp::ScaleDown => NumericOp::ScaleDown,
                };
                // A fluent that leaves the state still has its update evaluated and
                // counted (VAL rejects an undefined value or a second, clashing update).
                let mut dropped = |this: &mut Self, when: Condition, cost: Option<(f64, Expr)>| {
                    let key = (f.function.text.clone(), args.clone());
                    let next = this.dropped_ids.len();
                    let target = *this.dropped_ids.entry(key).or_insert(next);
                    let mut eff = empty(when);
                    eff.dropped.push(DroppedUpdate {
                        target,
                        op: numeric_op,
                        expr: expr.clone(),
                    });
                    eff.cost.extend(cost);
                    out[slot].push(eff);
                };
                match role {
                    FunctionRole::Unused => dropped(self, when, None),
                    FunctionRole::Trigger => {
                        if *op == pddl::AssignOp::Increase && time != Some(Time::End) {
                            self.current_trigger = Some(self.trigger_id(&f.function.text, args));
                        }
                    }
                    FunctionRole::Indirect | FunctionRole::Static => {
                        return Err(err_at(
                            src,
                            f.span,
                            format!(
                                "not supported: an action updates `{}`, which the attachment writes",
                                f.function
                            ),
                        ));
                    }
                    FunctionRole::Cost => {
                        let fid = self.fluent_id(&f.function.text, args.clone());
                        let w = self.metric_weights.get(&fid).copied().unwrap_or(0.0) * self.sign;
                        let coef = if *op == pddl::AssignOp::Increase {
                            w
                        } else {
                            -w
                        };
                        let cost = (w != 0.0).then(|| (coef, expr.clone()));
                        dropped(self, when, cost);
                    }
                    FunctionRole::State => {
                        let fid = self.fluent_id(&f.function.text, args);
                        let mut eff = empty(when);
                        eff.numeric.push(NumericEffect {
                            fluent: fid,
                            op: numeric_op,
                            expr,
                        });
                        out[slot].push(eff);
                    }
                }
            }
        }
        Ok(())
    }
}

fn effect_time(e: &pddl::Effect) -> Option<Time> {
    match &e.kind {
        pddl::EffectKind::Timed(spec, _) => Some(match spec {
            pddl::TimeSpec::AtEnd => Time::End,
            _ => Time::Start,
        }),
        pddl::EffectKind::And(parts) => parts.iter().find_map(effect_time),
        _ => None,
    }
}

fn condition_time(c: &pddl::Condition) -> Option<Time> {
    match &c.kind {
        pddl::ConditionKind::Timed(spec, _) => Some(match spec {
            pddl::TimeSpec::AtStart => Time::Start,
            pddl::TimeSpec::OverAll => Time::OverAll,
            pddl::TimeSpec::AtEnd => Time::End,
        }),
        pddl::ConditionKind::And(parts) => parts.iter().find_map(condition_time),
        _ => None,
    }
}
