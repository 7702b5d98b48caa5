//! The delete relaxation of a task ([`RelaxedTask`]) that every heuristic of this module
//! works on: one relaxed operator per ground operator, the value facts of numeric flags,
//! and (for h_FF) linear numeric conditions as relaxed facts ([`super::numeric`]).

use super::numeric::NumericAtoms;
use crate::task::{Condition, Expr, FactId, FluentId, NumericOp, OpId, State, Task};

/// A delete-relaxed operator.
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxedOp {
    /// Facts needed (deduplicated).
    pub pre: Vec<FactId>,
    /// Facts added (deduplicated).
    pub add: Vec<FactId>,
    /// Lower bound of the operator's cost.
    pub cost: f64,
    /// The ground operator it relaxes.
    pub op: OpId,
}

/// The delete relaxation of a [`Task`].
#[derive(Debug, Clone)]
pub struct RelaxedTask {
    /// Number of facts.
    pub num_facts: usize,
    /// Relaxed operators (operators whose conditions are plainly false are left out).
    pub ops: Vec<RelaxedOp>,
    /// Goal facts.
    pub goal: Vec<FactId>,
    pub(super) precondition_of: Vec<Vec<usize>>,
    pub(super) no_pre: Vec<usize>,
    /// Relaxed facts `fluent = value` for fluents that only ever take constant values
    /// (see [`RelaxedTask::new`]); their ids follow the task's facts.
    pub(super) value_facts: Vec<(FluentId, f64)>,
    pub(super) num_task_facts: usize,
    pub(super) achievers: Vec<Vec<usize>>,
    /// Linear numeric conditions as relaxed facts (h_FF only, see [`numeric`]); their ids
    /// follow the value facts.
    pub(super) numeric: NumericAtoms,
}

pub(super) fn dedup(mut v: Vec<FactId>) -> Vec<FactId> {
    v.sort_unstable();
    v.dedup();
    v
}

/// Fluents whose every update assigns a constant (e.g. the office domain's `prepared`),
/// with the values they can take: the initial value (when defined) and those constants.
fn finite_domain_fluents(task: &Task) -> Vec<Option<Vec<f64>>> {
    const MAX_VALUES: usize = 16;
    let mut domains: Vec<Option<Vec<f64>>> = task
        .init
        .fluents
        .iter()
        .map(|v| Some(if v.is_nan() { Vec::new() } else { vec![*v] }))
        .collect();
    for &f in &task.indirect {
        domains[f] = None;
    }
    for op in &task.operators {
        for e in op.eff_start.iter().chain(&op.eff_end) {
            for n in &e.numeric {
                let slot = &mut domains[n.fluent];
                match (n.op, n.expr.as_const(), slot.as_mut()) {
                    (NumericOp::Assign, Some(c), Some(values)) => {
                        if !values.contains(&c) {
                            values.push(c);
                        }
                        if values.len() > MAX_VALUES {
                            *slot = None;
                        }
                    }
                    _ => *slot = None,
                }
            }
        }
    }
    domains
}

/// The single value of a finite-domain fluent that satisfies a comparison with a
/// constant: `Some(Some(v))`, `Some(None)` when no value does, `None` when it is not such
/// a comparison or several values do.
fn single_value(c: &Condition, domains: &[Option<Vec<f64>>]) -> Option<(FluentId, Option<f64>)> {
    let Condition::Compare(cmp, a, b) = c else {
        return None;
    };
    let (f, k, flipped) = match (a, b) {
        (Expr::Fluent(f), other) => (*f, other.as_const()?, false),
        (other, Expr::Fluent(f)) => (*f, other.as_const()?, true),
        _ => return None,
    };
    let values = domains[f].as_ref()?;
    let holds = |v: f64| {
        if flipped {
            cmp.holds(k, v)
        } else {
            cmp.holds(v, k)
        }
    };
    let sat: Vec<f64> = values.iter().copied().filter(|&v| holds(v)).collect();
    match sat.len() {
        0 => Some((f, None)),
        1 => Some((f, Some(sat[0]))),
        _ => None,
    }
}

pub(super) fn conjuncts(c: &Condition) -> Vec<&Condition> {
    match c {
        Condition::And(parts) => parts.iter().flat_map(conjuncts).collect(),
        other => vec![other],
    }
}

impl RelaxedTask {
    /// Relax `task` with operator costs `costs` (one lower bound per operator).
    ///
    /// Numeric conditions are dropped, except comparisons of a constant with a fluent
    /// whose every update assigns a constant (a numeric flag such as `(= (prepared) 1)`):
    /// such a fluent takes finitely many values, so `fluent = value` becomes a relaxed
    /// fact, true in a state when the fluent has that value and added by the operators
    /// that assign it. A comparison that only one of those values satisfies needs that
    /// fact. Every real value is one of them, so this is still a relaxation.
    pub fn new(task: &Task, costs: &[f64]) -> RelaxedTask {
        Self::build(task, costs, false)
    }

    /// [`RelaxedTask::new`], and every linear numeric comparison of an operator's
    /// conditions or of the goal besides becomes a relaxed fact (h_FF's relaxation; see
    /// [`numeric`]).
    pub fn with_numeric_conditions(task: &Task, costs: &[f64]) -> RelaxedTask {
        Self::build(task, costs, true)
    }

    fn build(task: &Task, costs: &[f64], with_numeric: bool) -> RelaxedTask {
        let mut numeric = NumericAtoms::none();
        // Atom ids each relaxed operator needs, numbered as facts once the value facts are.
        let mut op_atoms: Vec<Vec<usize>> = Vec::new();
        let mut goal_atoms: Vec<usize> = Vec::new();
        let domains = finite_domain_fluents(task);
        // Comparisons of a numeric flag are value facts already.
        let is_flag = |c: &Condition| single_value(c, &domains).is_some();
        let num_task_facts = task.facts.len();
        let mut value_facts: Vec<(FluentId, f64)> = Vec::new();
        let value_fact =
            |f: FluentId, v: f64, value_facts: &mut Vec<(FluentId, f64)>| match value_facts
                .iter()
                .position(|&(g, w)| g == f && w == v)
            {
                Some(i) => num_task_facts + i,
                None => {
                    value_facts.push((f, v));
                    num_task_facts + value_facts.len() - 1
                }
            };
        // Relaxed facts a condition needs; `None` if it can never hold.
        let numeric_needs =
            |c: &Condition, value_facts: &mut Vec<(FluentId, f64)>| -> Option<Vec<FactId>> {
                let mut out = Vec::new();
                for part in conjuncts(c) {
                    match single_value(part, &domains) {
                        Some((_, None)) => return None,
                        Some((f, Some(v))) => out.push(value_fact(f, v, value_facts)),
                        None => {}
                    }
                }
                Some(out)
            };
        let mut ops = Vec::new();
        for (id, op) in task.operators.iter().enumerate() {
            if [&op.pre_start, &op.over_all, &op.pre_end]
                .iter()
                .any(|c| c.is_false())
            {
                continue;
            }
            let mut start_adds = Vec::new();
            let mut start_assigned = Vec::new();
            for e in &op.eff_start {
                start_adds.extend_from_slice(&e.adds);
                start_assigned.extend(e.numeric.iter().map(|n| n.fluent));
            }
            let mut pre = Vec::new();
            op.pre_start.relaxed_facts(&mut pre);
            let Some(numeric_start) = numeric_needs(&op.pre_start, &mut value_facts) else {
                continue;
            };
            pre.extend(numeric_start);
            let mut later = Vec::new();
            op.over_all.relaxed_facts(&mut later);
            op.pre_end.relaxed_facts(&mut later);
            pre.extend(later.into_iter().filter(|f| !start_adds.contains(f)));
            // Later numeric conditions count only on fluents the start effects leave alone.
            for c in [&op.over_all, &op.pre_end] {
                for part in conjuncts(c) {
                    if let Some((f, v)) = single_value(part, &domains)
                        && !start_assigned.contains(&f)
                    {
                        match v {
                            Some(v) => pre.push(value_fact(f, v, &mut value_facts)),
                            None => pre.push(usize::MAX),
                        }
                    }
                }
            }
            if pre.contains(&usize::MAX) {
                continue;
            }
            if with_numeric {
                let mut atoms = Vec::new();
                numeric.needs(task, &op.pre_start, is_flag, &mut atoms);
                for c in [&op.over_all, &op.pre_end] {
                    let mut later = Vec::new();
                    numeric.needs(
                        task,
                        c,
                        |part| {
                            let mut read = Vec::new();
                            if let Condition::Compare(_, a, b) = part {
                                a.fluents_read(&mut read);
                                b.fluents_read(&mut read);
                            }
                            is_flag(part) || read.iter().any(|f| start_assigned.contains(f))
                        },
                        &mut later,
                    );
                    atoms.extend(later);
                }
                op_atoms.push(atoms);
            }
            let mut add = start_adds;
            for e in &op.eff_end {
                add.extend_from_slice(&e.adds);
            }
            for e in op.eff_start.iter().chain(&op.eff_end) {
                for n in &e.numeric {
                    if let (Some(_), Some(c)) = (&domains[n.fluent], n.expr.as_const()) {
                        add.push(value_fact(n.fluent, c, &mut value_facts));
                    }
                }
            }
            ops.push(RelaxedOp {
                pre: dedup(pre),
                add: dedup(add),
                cost: costs.get(id).copied().unwrap_or(0.0).max(0.0),
                op: id,
            });
        }
        let mut goal = Vec::new();
        task.goal.relaxed_facts(&mut goal);
        match numeric_needs(&task.goal, &mut value_facts) {
            Some(extra) => goal.extend(extra),
            // The goal can never hold: a goal fact nothing adds makes every state a dead end.
            None => goal.push(usize::MAX),
        }
        if with_numeric {
            numeric.needs(task, &task.goal, is_flag, &mut goal_atoms);
            numeric.number_from(num_task_facts + value_facts.len());
            for (op, atoms) in ops.iter_mut().zip(&op_atoms) {
                op.pre.extend(atoms.iter().map(|&i| numeric.fact(i)));
                op.pre = dedup(std::mem::take(&mut op.pre));
            }
            goal.extend(goal_atoms.iter().map(|&i| numeric.fact(i)));
            let ground: Vec<usize> = ops.iter().map(|o| o.op).collect();
            for (op, adds) in ops.iter_mut().zip(numeric.find_achievers(task, &ground)) {
                op.add.extend(adds);
                op.add = dedup(std::mem::take(&mut op.add));
            }
        }
        let unreachable_goal = goal.contains(&usize::MAX);
        let num_facts =
            num_task_facts + value_facts.len() + numeric.len() + usize::from(unreachable_goal);
        if unreachable_goal {
            goal.retain(|&g| g != usize::MAX);
            goal.push(num_facts - 1);
        }
        let mut precondition_of = vec![Vec::new(); num_facts];
        let mut no_pre = Vec::new();
        for (i, op) in ops.iter().enumerate() {
            if op.pre.is_empty() {
                no_pre.push(i);
            }
            for &p in &op.pre {
                precondition_of[p].push(i);
            }
        }
        let mut achievers: Vec<Vec<usize>> = vec![Vec::new(); num_facts];
        for (i, o) in ops.iter().enumerate() {
            for &a in &o.add {
                achievers[a].push(i);
            }
        }
        RelaxedTask {
            achievers,
            num_facts,
            ops,
            goal: dedup(goal),
            precondition_of,
            no_pre,
            value_facts,
            num_task_facts,
            numeric,
        }
    }

    /// The relaxed facts that hold in `state`, ascending.
    pub fn state_facts(&self, state: &State) -> Vec<FactId> {
        let mut out = Vec::new();
        self.state_facts_into(state, &mut out);
        out
    }

    /// [`RelaxedTask::state_facts`] into `out` (cleared first).
    pub(super) fn state_facts_into(&self, state: &State, out: &mut Vec<FactId>) {
        out.clear();
        out.extend(state.facts().filter(|&f| f < self.num_task_facts));
        for (i, &(f, v)) in self.value_facts.iter().enumerate() {
            if state.fluents[f] == v {
                out.push(self.num_task_facts + i);
            }
        }
        self.numeric.holding(state, out);
    }

    pub(super) fn holds_in(&self, state: &State) -> Vec<bool> {
        let mut holds = vec![false; self.num_facts];
        for f in self.state_facts(state) {
            holds[f] = true;
        }
        holds
    }
}
