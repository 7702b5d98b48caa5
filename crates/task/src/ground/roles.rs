//! Role analysis (normalize): which predicates are static and what each function is
//! (static, state, action cost, unused, trigger, indirect), from the lifted actions, the
//! goal and the metric.

use super::*;

fn collect_updates(effect: &pddl::Effect, out: &mut Vec<(pddl::AssignOp, String)>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| collect_updates(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => collect_updates(e, out),
        pddl::EffectKind::Update(op, f, _) => out.push((*op, f.function.text.clone())),
        _ => {}
    }
}

fn collect_changed_preds(effect: &pddl::Effect, out: &mut HashSet<String>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| collect_changed_preds(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => collect_changed_preds(e, out),
        pddl::EffectKind::Add(a) | pddl::EffectKind::Delete(a) => {
            out.insert(a.predicate.text.clone());
        }
        pddl::EffectKind::Update(..) => {}
    }
}

fn num_reads(e: &pddl::NumExpr, out: &mut HashSet<String>) {
    match &e.kind {
        pddl::NumExprKind::Fluent(f) => {
            out.insert(f.function.text.clone());
        }
        pddl::NumExprKind::Binary(_, a, b) => {
            num_reads(a, out);
            num_reads(b, out);
        }
        pddl::NumExprKind::Neg(a) => num_reads(a, out),
        _ => {}
    }
}

fn condition_reads(c: &pddl::Condition, out: &mut HashSet<String>) {
    use pddl::ConditionKind as K;
    match &c.kind {
        K::And(parts) | K::Or(parts) => parts.iter().for_each(|p| condition_reads(p, out)),
        K::Not(a) | K::Exists(_, a) | K::Forall(_, a) | K::Timed(_, a) => condition_reads(a, out),
        K::Imply(a, b) => {
            condition_reads(a, out);
            condition_reads(b, out);
        }
        K::Compare(_, a, b) => {
            num_reads(a, out);
            num_reads(b, out);
        }
        K::Atom(_) | K::Equal(..) => {}
    }
}

/// Reads in effects: conditions of `when`, and right-hand sides, per target function.
fn effect_reads(
    e: &pddl::Effect,
    cond_out: &mut HashSet<String>,
    rhs: &mut Vec<(String, HashSet<String>)>,
) {
    match &e.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| effect_reads(p, cond_out, rhs)),
        pddl::EffectKind::Forall(_, x) | pddl::EffectKind::Timed(_, x) => {
            effect_reads(x, cond_out, rhs)
        }
        pddl::EffectKind::When(c, x) => {
            condition_reads(c, cond_out);
            effect_reads(x, cond_out, rhs);
        }
        pddl::EffectKind::Update(_, f, value) => {
            let mut r = HashSet::new();
            num_reads(value, &mut r);
            rhs.push((f.function.text.clone(), r));
        }
        _ => {}
    }
}

impl<'a> Grounder<'a> {
    pub(super) fn new(
        domain: &'a pddl::Domain,
        problem: &'a pddl::Problem,
        attachment: Option<(&'a [String], &'a str)>,
    ) -> Result<Self, GroundError> {
        let src = &problem.source;
        let mut objects: Vec<(String, pddl::TypeRef)> = Vec::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            if !objects.iter().any(|(n, _)| *n == o.name.text) {
                objects.push((o.name.text.clone(), o.ty.clone()));
            }
        }
        let mut init_facts = HashSet::new();
        let mut init_values = HashMap::new();
        for e in &problem.init {
            match &e.kind {
                pddl::InitKind::Fact(a) => {
                    init_facts.insert((a.predicate.text.clone(), term_names(&a.args)));
                }
                pddl::InitKind::Value(f, v) => {
                    init_values.insert((f.function.text.clone(), term_names(&f.args)), *v);
                }
                pddl::InitKind::Timed { .. } => {
                    return Err(err_at(src, e.span, "not supported: timed initial literals"));
                }
            }
        }
        // Roles of predicates and functions, from the lifted actions.
        let mut changed = HashSet::new();
        let mut updates = Vec::new();
        let mut cond_reads = HashSet::new();
        let mut rhs_reads: Vec<(String, HashSet<String>)> = Vec::new();
        for a in &domain.actions {
            if let Some(e) = a.effect() {
                collect_changed_preds(e, &mut changed);
                collect_updates(e, &mut updates);
                effect_reads(e, &mut cond_reads, &mut rhs_reads);
            }
            if let Some(c) = a.condition() {
                condition_reads(c, &mut cond_reads);
            }
            if let pddl::ActionBody::Durative { duration, .. } = &a.body {
                for d in duration {
                    num_reads(&d.value, &mut cond_reads);
                }
            }
        }
        condition_reads(&problem.goal, &mut cond_reads);
        let mut metric_reads = HashSet::new();
        if let Some(m) = &problem.metric {
            num_reads(&m.expr, &mut metric_reads);
        }
        let static_preds: HashSet<String> = domain
            .predicates
            .iter()
            .map(|p| p.name.text.clone())
            .filter(|p| !changed.contains(p))
            .collect();
        let mut roles = HashMap::new();
        for f in &domain.functions {
            let name = f.name.text.clone();
            let updated: Vec<pddl::AssignOp> = updates
                .iter()
                .filter(|(_, n)| *n == name)
                .map(|(op, _)| *op)
                .collect();
            // Read by a condition, a duration, the goal, or the right-hand side of an update
            // of some *other* function that is itself kept (reads feeding a cost are fine).
            let read_by_condition = cond_reads.contains(&name);
            let read_by_rhs_of = |target: &str| {
                rhs_reads
                    .iter()
                    .any(|(t, r)| t == target && r.contains(&name))
            };
            let read_in_rhs = rhs_reads.iter().any(|(_, r)| r.contains(&name));
            let role = if let Some((indirect, trigger)) = attachment {
                if indirect.contains(&name) {
                    Some(FunctionRole::Indirect)
                } else if name == trigger {
                    Some(FunctionRole::Trigger)
                } else {
                    None
                }
            } else {
                None
            };
            let role = role.unwrap_or(if updated.is_empty() {
                FunctionRole::Static
            } else if read_by_condition || read_by_rhs_of(&name) {
                FunctionRole::State
            } else if metric_reads.contains(&name)
                && !read_in_rhs
                && updated
                    .iter()
                    .all(|op| matches!(op, pddl::AssignOp::Increase | pddl::AssignOp::Decrease))
            {
                FunctionRole::Cost
            } else if metric_reads.contains(&name) || read_in_rhs {
                FunctionRole::State
            } else {
                FunctionRole::Unused
            });
            roles.insert(name, role);
        }
        // A function read in the right-hand side of a kept update must itself be kept.
        loop {
            let mut changed_any = false;
            for (target, reads) in &rhs_reads {
                if roles.get(target) == Some(&FunctionRole::State) {
                    for r in reads {
                        if roles.get(r) == Some(&FunctionRole::Unused)
                            || roles.get(r) == Some(&FunctionRole::Cost)
                        {
                            roles.insert(r.clone(), FunctionRole::State);
                            changed_any = true;
                        }
                    }
                }
            }
            if !changed_any {
                break;
            }
        }
        let sign = match &problem.metric {
            Some(m) if m.optimization == pddl::Optimization::Maximize => -1.0,
            _ => 1.0,
        };
        Ok(Grounder {
            domain,
            problem,
            objects,
            type_cache: HashMap::new(),
            static_preds,
            init_facts,
            init_values,
            roles,
            metric_weights: HashMap::new(),
            facts: Vec::new(),
            fact_ids: HashMap::new(),
            fluents: Vec::new(),
            fluent_ids: HashMap::new(),
            sign,
            attachment,
            current_trigger: None,
            triggers: Vec::new(),
            trigger_ids: HashMap::new(),
            dropped_ids: HashMap::new(),
        })
    }
}

pub(super) fn term_names(terms: &[pddl::Term]) -> Vec<String> {
    terms.iter().map(|t| t.name().text.clone()).collect()
}
