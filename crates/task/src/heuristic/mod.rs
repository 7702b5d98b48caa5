//! Heuristics over the delete relaxation: blind, h_max, LM-cut, h_FF, and the landmarks
//! and landmark-count heuristic of LAMA ([`landmarks`], [`landmark_count`]), which the
//! greedy searches alternate with h_FF ([`HeuristicKind::Lama`]).
//!
//! All four work on a [`RelaxedTask`]: each operator becomes one relaxed operator whose
//! preconditions are the facts its start conditions need, plus the facts its over-all and
//! end conditions need that its start effects do not add; its add effects are every fact it
//! adds at start or end, conditional effects included with their conditions dropped.
//! Negative literals, disjunctions and **numeric conditions are ignored**, in operator
//! preconditions and in the goal, and numeric effects are ignored, with one exception: a
//! fluent whose every update assigns a constant (a numeric flag such as the office
//! domain's `prepared`) takes finitely many values, and `fluent = value` is then a relaxed
//! fact that a comparison satisfied by only one of those values needs (see
//! [`RelaxedTask::new`]). Every part of that is a relaxation (fewer conditions, more
//! effects, no deletes), so any real plan is also a relaxed plan: h_max and LM-cut stay
//! admissible, and a dead end they report (goal unreachable in the relaxation) is a real
//! dead end. h_FF keeps more: every linear numeric comparison becomes a relaxed fact of its
//! own, added by the operators that can raise its left side ([`numeric`]), which tells it
//! of resources to renew and of resources spent for good.
//!
//! Operator costs are *lower bounds* of what the operator can cost in any state (see
//! [`crate::costs`]): exact for constant action costs, the attachment's
//! [`crate::attachment::Attachment::lower_bound`] for costs an attachment computes, and 0
//! when nothing better is known. With lower-bound costs the admissible heuristics stay
//! admissible for the real costs.

pub mod landmark_count;
pub mod landmarks;
pub mod mutexes;
mod numeric;

use crate::task::{Condition, Expr, FactId, FluentId, NumericOp, OpId, State, Task};
use crate::total_order::Key;
use numeric::NumericAtoms;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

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
    precondition_of: Vec<Vec<usize>>,
    no_pre: Vec<usize>,
    /// Relaxed facts `fluent = value` for fluents that only ever take constant values
    /// (see [`RelaxedTask::new`]); their ids follow the task's facts.
    value_facts: Vec<(FluentId, f64)>,
    num_task_facts: usize,
    achievers: Vec<Vec<usize>>,
    /// Linear numeric conditions as relaxed facts (h_FF only, see [`numeric`]); their ids
    /// follow the value facts.
    numeric: NumericAtoms,
}

fn dedup(mut v: Vec<FactId>) -> Vec<FactId> {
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

fn conjuncts(c: &Condition) -> Vec<&Condition> {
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

    /// The relaxed facts that hold in `state`.
    pub fn state_facts(&self, state: &State) -> Vec<FactId> {
        let mut out: Vec<FactId> = state.facts().filter(|&f| f < self.num_task_facts).collect();
        for (i, &(f, v)) in self.value_facts.iter().enumerate() {
            if state.fluents[f] == v {
                out.push(self.num_task_facts + i);
            }
        }
        self.numeric.holding(state, &mut out);
        out
    }

    fn holds_in(&self, state: &State) -> Vec<bool> {
        let mut holds = vec![false; self.num_facts];
        for f in self.state_facts(state) {
            holds[f] = true;
        }
        holds
    }
}

/// A heuristic estimate of the cost to the goal.
pub trait Heuristic: Send {
    /// Name for reports (`lmcut`, `hmax`, `ff`, `blind`).
    fn name(&self) -> &'static str;
    /// Whether the estimate never exceeds the true cost (given lower-bound costs).
    fn admissible(&self) -> bool;
    /// The estimate for `state`, `None` for a dead end. When `preferred` is given, the
    /// heuristic may push preferred (helpful) operators into it.
    fn evaluate(&mut self, state: &State, preferred: Option<&mut Vec<OpId>>) -> Option<f64>;
}

/// Which heuristic to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeuristicKind {
    /// 0 at relaxed goals, the cheapest operator cost elsewhere.
    Blind,
    /// h_max with costs.
    HMax,
    /// Landmark-cut (Helmert & Domshlak 2009).
    LmCut,
    /// The relaxed-plan heuristic with helpful actions (Hoffmann & Nebel 2001), cost-based.
    Ff,
    /// h_FF with every action cost plus one (Fast Downward's `plusone` cost type, LAMA's
    /// first search): it counts actions as well as their costs, so it still guides where
    /// the costs are zero or dwarf one another. Not admissible.
    FfPlusOne,
    /// LAMA's first search (Richter & Westphal, JAIR 2010): h_FF over costs plus one
    /// ([`HeuristicKind::FfPlusOne`], the heuristic [`HeuristicKind::build`] builds) and
    /// the path-dependent landmark count ([`landmark_count`]), each with its preferred
    /// operators, in four alternating queues of the greedy searches. Neither is
    /// admissible; A* and weighted A* refuse it.
    Lama,
}

impl std::str::FromStr for HeuristicKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "blind" => Ok(HeuristicKind::Blind),
            "hmax" => Ok(HeuristicKind::HMax),
            "lmcut" => Ok(HeuristicKind::LmCut),
            "ff" => Ok(HeuristicKind::Ff),
            "ff-plus-one" => Ok(HeuristicKind::FfPlusOne),
            "lama" => Ok(HeuristicKind::Lama),
            other => Err(format!(
                "unknown heuristic `{other}` (expected blind, hmax, lmcut, ff, ff-plus-one or lama)"
            )),
        }
    }
}

impl HeuristicKind {
    /// The relaxation this heuristic is meant for: h_FF's keeps linear numeric
    /// conditions ([`RelaxedTask::with_numeric_conditions`]), the admissible ones drop
    /// them ([`RelaxedTask::new`]).
    pub fn relax(self, task: &Task, costs: &[f64]) -> RelaxedTask {
        match self {
            HeuristicKind::Ff | HeuristicKind::FfPlusOne | HeuristicKind::Lama => {
                RelaxedTask::with_numeric_conditions(task, costs)
            }
            _ => RelaxedTask::new(task, costs),
        }
    }

    /// Build the heuristic for `relaxed` (for [`HeuristicKind::Lama`] its h_FF part; the
    /// search builds the landmark count itself, since it is path-dependent).
    pub fn build(self, relaxed: RelaxedTask) -> Box<dyn Heuristic> {
        match self {
            HeuristicKind::Blind => Box::new(Blind::new(relaxed)),
            HeuristicKind::HMax => Box::new(HMax { relaxed }),
            HeuristicKind::LmCut => Box::new(LmCut { relaxed }),
            HeuristicKind::Ff => Box::new(Ff {
                relaxed,
                plus_one: false,
            }),
            HeuristicKind::FfPlusOne | HeuristicKind::Lama => Box::new(Ff {
                relaxed,
                plus_one: true,
            }),
        }
    }
}

/// The blind heuristic.
#[derive(Debug)]
pub struct Blind {
    relaxed: RelaxedTask,
    min_cost: f64,
}

impl Blind {
    /// Build it.
    pub fn new(relaxed: RelaxedTask) -> Blind {
        let min_cost = relaxed
            .ops
            .iter()
            .map(|o| o.cost)
            .fold(f64::INFINITY, f64::min);
        Blind {
            relaxed,
            min_cost: if min_cost.is_finite() { min_cost } else { 0.0 },
        }
    }
}

impl Heuristic for Blind {
    fn name(&self) -> &'static str {
        "blind"
    }
    fn admissible(&self) -> bool {
        true
    }
    fn evaluate(&mut self, state: &State, _: Option<&mut Vec<OpId>>) -> Option<f64> {
        // The real goal may have numeric parts, so "relaxed goal holds" can only promise 0.
        let holds = self.relaxed.holds_in(state);
        if self.relaxed.goal.iter().all(|&g| holds[g]) {
            Some(0.0)
        } else {
            Some(self.min_cost)
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Combine {
    Max,
    Sum,
}

/// Result of a relaxed exploration: cost of each fact and its best supporter.
struct Exploration {
    dist: Vec<f64>,
    supporter: Vec<usize>,
}

const NONE: usize = usize::MAX;

/// Generalised Dijkstra over the relaxed task (h_max with `Max`, h_add with `Sum`).
fn explore(rt: &RelaxedTask, state: &State, costs: &[f64], combine: Combine) -> Exploration {
    let mut dist = vec![f64::INFINITY; rt.num_facts];
    let mut supporter = vec![NONE; rt.num_facts];
    let mut unsat: Vec<usize> = rt.ops.iter().map(|o| o.pre.len()).collect();
    let mut value = vec![0.0f64; rt.ops.len()];
    let mut heap = BinaryHeap::new();
    for f in rt.state_facts(state) {
        dist[f] = 0.0;
        heap.push(Reverse((Key(0.0), f)));
    }
    let fire = |o: usize,
                v: f64,
                dist: &mut Vec<f64>,
                supporter: &mut Vec<usize>,
                heap: &mut BinaryHeap<Reverse<(Key, usize)>>| {
        let c = v + costs[o];
        for &a in &rt.ops[o].add {
            if c < dist[a] {
                dist[a] = c;
                supporter[a] = o;
                heap.push(Reverse((Key(c), a)));
            }
        }
    };
    for &o in &rt.no_pre {
        fire(o, 0.0, &mut dist, &mut supporter, &mut heap);
    }
    while let Some(Reverse((Key(d), f))) = heap.pop() {
        if d > dist[f] {
            continue;
        }
        for &o in &rt.precondition_of[f] {
            unsat[o] -= 1;
            value[o] = match combine {
                Combine::Max => value[o].max(d),
                Combine::Sum => value[o] + d,
            };
            if unsat[o] == 0 {
                fire(o, value[o], &mut dist, &mut supporter, &mut heap);
            }
        }
    }
    Exploration { dist, supporter }
}

fn goal_value(rt: &RelaxedTask, dist: &[f64], combine: Combine) -> f64 {
    let mut v = 0.0f64;
    for &g in &rt.goal {
        v = match combine {
            Combine::Max => v.max(dist[g]),
            Combine::Sum => v + dist[g],
        };
    }
    v
}

/// h_max with costs (Bonet & Geffner 2001).
#[derive(Debug)]
pub struct HMax {
    relaxed: RelaxedTask,
}

impl Heuristic for HMax {
    fn name(&self) -> &'static str {
        "hmax"
    }
    fn admissible(&self) -> bool {
        true
    }
    fn evaluate(&mut self, state: &State, _: Option<&mut Vec<OpId>>) -> Option<f64> {
        let costs: Vec<f64> = self.relaxed.ops.iter().map(|o| o.cost).collect();
        let e = explore(&self.relaxed, state, &costs, Combine::Max);
        let h = goal_value(&self.relaxed, &e.dist, Combine::Max);
        h.is_finite().then_some(h)
    }
}

/// The landmark-cut heuristic (Helmert & Domshlak, ICAPS 2009).
#[derive(Debug)]
pub struct LmCut {
    relaxed: RelaxedTask,
}

/// Below this the remaining h_max of the goal counts as zero (float residue of the cost
/// reductions).
const LMCUT_EPS: f64 = 1e-9;

impl Heuristic for LmCut {
    fn name(&self) -> &'static str {
        "lmcut"
    }
    fn admissible(&self) -> bool {
        true
    }
    fn evaluate(&mut self, state: &State, _: Option<&mut Vec<OpId>>) -> Option<f64> {
        let rt = &self.relaxed;
        let n_ops = rt.ops.len();
        let mut costs: Vec<f64> = rt.ops.iter().map(|o| o.cost).collect();
        let achievers = &rt.achievers;
        let mut h = 0.0;
        let mut pcf = vec![NONE; n_ops];
        let mut in_goal_zone = vec![false; rt.num_facts];
        let mut reached = vec![false; rt.num_facts];
        let mut in_cut = vec![false; n_ops];
        loop {
            let e = explore(rt, state, &costs, Combine::Max);
            let goal_h = goal_value(rt, &e.dist, Combine::Max);
            if !goal_h.is_finite() {
                return None;
            }
            if goal_h <= LMCUT_EPS {
                break;
            }
            // Precondition choice function: the costliest precondition (ties: first).
            for (i, o) in rt.ops.iter().enumerate() {
                pcf[i] = NONE;
                let mut best = -1.0;
                let mut ok = true;
                for &p in &o.pre {
                    if !e.dist[p].is_finite() {
                        ok = false;
                        break;
                    }
                    if e.dist[p] > best {
                        best = e.dist[p];
                        pcf[i] = p;
                    }
                }
                if !ok {
                    pcf[i] = NONE - 1; // unreachable operator: not in the graph
                }
            }
            // Goal zone: facts from which the artificial goal is reached by zero-cost edges.
            in_goal_zone.iter_mut().for_each(|x| *x = false);
            let mut stack = Vec::new();
            let goal_pcf = rt
                .goal
                .iter()
                .copied()
                .max_by(|&a, &b| e.dist[a].total_cmp(&e.dist[b]));
            if let Some(g) = goal_pcf {
                in_goal_zone[g] = true;
                stack.push(g);
            }
            while let Some(f) = stack.pop() {
                for &o in &achievers[f] {
                    let p = pcf[o];
                    if costs[o] == 0.0 && p < NONE - 1 && !in_goal_zone[p] {
                        in_goal_zone[p] = true;
                        stack.push(p);
                    }
                }
            }
            // Forward from the state without entering the goal zone; the cut is every
            // operator leaving the reached part into the goal zone.
            reached.iter_mut().for_each(|x| *x = false);
            in_cut.iter_mut().for_each(|x| *x = false);
            let mut cut = Vec::new();
            let mut queue: Vec<FactId> = Vec::new();
            let mut visit_op = |o: usize,
                                reached: &mut Vec<bool>,
                                queue: &mut Vec<FactId>,
                                cut: &mut Vec<usize>| {
                for &a in &rt.ops[o].add {
                    if in_goal_zone[a] {
                        if !in_cut[o] {
                            in_cut[o] = true;
                            cut.push(o);
                        }
                    } else if !reached[a] {
                        reached[a] = true;
                        queue.push(a);
                    }
                }
            };
            for f in rt.state_facts(state) {
                if !reached[f] {
                    reached[f] = true;
                    queue.push(f);
                }
            }
            for &o in &rt.no_pre {
                visit_op(o, &mut reached, &mut queue, &mut cut);
            }
            while let Some(f) = queue.pop() {
                for &o in &rt.precondition_of[f] {
                    if pcf[o] == f {
                        visit_op(o, &mut reached, &mut queue, &mut cut);
                    }
                }
            }
            let m = cut.iter().map(|&o| costs[o]).fold(f64::INFINITY, f64::min);
            if !m.is_finite() || cut.is_empty() {
                // Cannot happen for a finite positive goal h_max; stop rather than loop.
                break;
            }
            h += m;
            for &o in &cut {
                costs[o] -= m;
                if costs[o] < 0.0 {
                    costs[o] = 0.0;
                }
            }
        }
        Some(h)
    }
}

/// The cost-based relaxed-plan heuristic (h_FF over h_add best supporters), optionally
/// with every cost plus one ([`HeuristicKind::FfPlusOne`]).
#[derive(Debug)]
pub struct Ff {
    relaxed: RelaxedTask,
    plus_one: bool,
}

impl Heuristic for Ff {
    fn name(&self) -> &'static str {
        if self.plus_one { "ff-plus-one" } else { "ff" }
    }
    fn admissible(&self) -> bool {
        false
    }
    fn evaluate(&mut self, state: &State, preferred: Option<&mut Vec<OpId>>) -> Option<f64> {
        let rt = &self.relaxed;
        let extra = if self.plus_one { 1.0 } else { 0.0 };
        let costs: Vec<f64> = rt.ops.iter().map(|o| o.cost + extra).collect();
        let e = explore(rt, state, &costs, Combine::Sum);
        if !goal_value(rt, &e.dist, Combine::Sum).is_finite() {
            return None;
        }
        let holds = rt.holds_in(state);
        let mut marked = vec![false; rt.ops.len()];
        let mut fact_done = vec![false; rt.num_facts];
        let mut stack: Vec<FactId> = rt.goal.clone();
        let mut h = 0.0;
        let mut plan = Vec::new();
        while let Some(f) = stack.pop() {
            if fact_done[f] || holds[f] {
                continue;
            }
            fact_done[f] = true;
            let o = e.supporter[f];
            if o == NONE || marked[o] {
                continue;
            }
            marked[o] = true;
            h += costs[o];
            plan.push(o);
            stack.extend_from_slice(&rt.ops[o].pre);
        }
        // A numeric atom's supporter runs as often as the gap needs (see [`numeric`]).
        let mut runs = vec![1.0f64; rt.ops.len()];
        for i in 0..rt.numeric.len() {
            let f = rt.numeric.fact(i);
            let o = e.supporter[f];
            if fact_done[f] && o != NONE {
                runs[o] = runs[o].max(rt.numeric.repetitions(i, o, state));
            }
        }
        for &o in &plan {
            h += (runs[o] - 1.0) * costs[o];
        }
        if let Some(preferred) = preferred {
            for o in plan {
                if rt.ops[o].pre.iter().all(|&p| holds[p]) {
                    preferred.push(rt.ops[o].op);
                }
            }
        }
        Some(h)
    }
}
