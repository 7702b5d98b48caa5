//! The required-concurrency checks (patterns 1 to 5 of the module docs of [`super`]).

use super::*;

fn relaxed_pre(op: &Operator) -> Vec<FactId> {
    let mut pre = Vec::new();
    op.pre_start.relaxed_facts(&mut pre);
    let mut start_adds = Vec::new();
    for e in &op.eff_start {
        start_adds.extend_from_slice(&e.adds);
    }
    let mut later = Vec::new();
    op.over_all.relaxed_facts(&mut later);
    op.pre_end.relaxed_facts(&mut later);
    pre.extend(later.into_iter().filter(|f| !start_adds.contains(f)));
    pre
}

/// Pattern 5 of the module docs: the goal (already reached by the snap relaxation, or it
/// would have folded to false) must be reached by the relaxation of sequential schedules.
pub(super) fn check_sequential_reachability(task: &Task) -> Result<(), String> {
    let mut goal = Vec::new();
    task.goal.relaxed_facts(&mut goal);
    let mut reached = vec![false; task.facts.len()];
    for f in task.init.facts() {
        reached[f] = true;
    }
    let mut applied = vec![false; task.operators.len()];
    loop {
        let mut progress = false;
        for (i, op) in task.operators.iter().enumerate() {
            if applied[i] || !relaxed_pre(op).iter().all(|&f| reached[f]) {
                continue;
            }
            applied[i] = true;
            for e in op.eff_start.iter().chain(&op.eff_end) {
                for &a in &e.adds {
                    progress |= !std::mem::replace(&mut reached[a], true);
                }
            }
        }
        if !progress {
            break;
        }
    }
    if goal.iter().all(|&f| reached[f]) {
        return Ok(());
    }
    // Name an action whose later conditions only an overlapping action can give.
    let culprit = task
        .operators
        .iter()
        .enumerate()
        .find(|(i, op)| {
            let mut start = Vec::new();
            op.pre_start.relaxed_facts(&mut start);
            !applied[*i] && start.iter().all(|&f| reached[f])
        })
        .map(|(_, op)| {
            let missing: Vec<&str> = relaxed_pre(op)
                .into_iter()
                .filter(|&f| !reached[f])
                .map(|f| task.facts[f].as_str())
                .collect();
            format!(
                ": `{}` needs {} during or at the end of its interval, which only an action running at the same time can give",
                op.display_name(),
                missing.join(", ")
            )
        })
        .unwrap_or_default();
    Err(format!(
        "not supported: required concurrency: the goal is reachable only by overlapping durative actions{culprit}"
    ))
}

/// Pattern 4 of the module docs: fluents changed at start and changed back at end.
fn numeric_envelope(task: &Task) -> Option<String> {
    let mut readers: Vec<Vec<usize>> = vec![Vec::new(); task.fluents.len()];
    for (i, op) in task.operators.iter().enumerate() {
        let mut read = Vec::new();
        op.pre_start.fluents_read(&mut read);
        op.over_all.fluents_read(&mut read);
        op.pre_end.fluents_read(&mut read);
        for f in read {
            readers[f].push(i);
        }
    }
    for (i, op) in task.operators.iter().enumerate() {
        if op.duration.is_none() {
            continue;
        }
        let at = |effects: &[Effect]| -> Vec<(FluentId, NumericOp, Expr)> {
            effects
                .iter()
                .flat_map(|e| e.numeric.iter())
                .map(|n| (n.fluent, n.op, n.expr.clone()))
                .collect()
        };
        let (start, end) = (at(&op.eff_start), at(&op.eff_end));
        for (f, op_s, e_s) in &start {
            let undone = end.iter().any(|(g, op_e, e_e)| {
                g == f
                    && match (op_s, op_e) {
                        (NumericOp::Increase, NumericOp::Decrease)
                        | (NumericOp::Decrease, NumericOp::Increase) => e_s == e_e,
                        (NumericOp::Assign, NumericOp::Assign) => true,
                        _ => false,
                    }
            });
            if undone && readers[*f].iter().any(|&r| r != i) {
                return Some(format!(
                    "not supported: required concurrency: `{}` changes {} at start and changes it back at end, and `{}` reads it, so it sees the change only while `{}` runs",
                    op.display_name(),
                    task.fluents[*f],
                    task.operators[readers[*f].iter().copied().find(|&r| r != i)?].display_name(),
                    op.display_name()
                ));
            }
        }
    }
    None
}

pub(super) fn check_required_concurrency(task: &Task) -> Result<(), String> {
    if let Some(why) = numeric_envelope(task) {
        return Err(why);
    }
    let mut adders: Vec<Vec<usize>> = vec![Vec::new(); task.facts.len()];
    let mut deleters: Vec<Vec<usize>> = vec![Vec::new(); task.facts.len()];
    for (i, op) in task.operators.iter().enumerate() {
        for e in op.eff_start.iter().chain(&op.eff_end) {
            for &a in &e.adds {
                adders[a].push(i);
            }
            for &d in &e.dels {
                deleters[d].push(i);
            }
        }
    }
    let start_adds = |op: &Operator| -> Vec<FactId> {
        op.eff_start.iter().flat_map(|e| e.adds.clone()).collect()
    };
    let start_dels = |op: &Operator| -> Vec<FactId> {
        op.eff_start.iter().flat_map(|e| e.dels.clone()).collect()
    };
    for (i, op) in task.operators.iter().enumerate() {
        if op.duration.is_none() {
            continue;
        }
        let (sa, sd) = (start_adds(op), start_dels(op));
        let mut later = Vec::new();
        op.over_all.relaxed_facts(&mut later);
        op.pre_end.relaxed_facts(&mut later);
        for f in later {
            if sd.contains(&f) && !sa.contains(&f) && adders[f].iter().any(|&o| o != i) {
                return Err(format!(
                    "not supported: required concurrency: `{}` deletes {} at start but needs it later, so another action would have to restore it during its interval",
                    op.display_name(),
                    task.facts[f]
                ));
            }
        }
        let mut neg = Vec::new();
        negative_facts(&op.over_all, &mut neg);
        negative_facts(&op.pre_end, &mut neg);
        for f in neg {
            if sa.contains(&f) && deleters[f].iter().any(|&o| o != i) {
                return Err(format!(
                    "not supported: required concurrency: `{}` adds {} at start but needs it false later, so another action would have to delete it during its interval",
                    op.display_name(),
                    task.facts[f]
                ));
            }
        }
    }
    // Envelopes: facts that only ever hold inside their achiever's interval.
    for (f, achievers) in adders.iter().enumerate() {
        if task.init.has(f) || achievers.is_empty() {
            continue;
        }
        let envelope = achievers.iter().all(|&o| {
            let op = &task.operators[o];
            op.duration.is_some()
                && op.eff_start.iter().any(|e| e.adds.contains(&f))
                && op
                    .eff_end
                    .iter()
                    .any(|e| e.condition == Condition::True && e.dels.contains(&f))
                && !op.eff_end.iter().any(|e| e.adds.contains(&f))
        });
        if !envelope {
            continue;
        }
        for (i, op) in task.operators.iter().enumerate() {
            if achievers.contains(&i) {
                continue;
            }
            let mut needs = Vec::new();
            op.pre_start.relaxed_facts(&mut needs);
            op.over_all.relaxed_facts(&mut needs);
            op.pre_end.relaxed_facts(&mut needs);
            if needs.contains(&f) {
                return Err(format!(
                    "not supported: required concurrency: {} holds only while `{}` runs, and `{}` needs it",
                    task.facts[f],
                    task.operators[achievers[0]].display_name(),
                    op.display_name()
                ));
            }
        }
    }
    Ok(())
}

fn negative_facts(c: &Condition, out: &mut Vec<FactId>) {
    match c {
        Condition::NotFact(f) => out.push(*f),
        Condition::And(parts) => parts.iter().for_each(|p| negative_facts(p, out)),
        _ => {}
    }
}
