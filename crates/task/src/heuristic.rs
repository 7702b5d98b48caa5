//! Heuristics over the delete relaxation: blind, h_max, LM-cut, h_FF.
//!
//! All four work on a [`RelaxedTask`]: each operator becomes one relaxed operator whose
//! preconditions are the facts its start conditions need, plus the facts its over-all and
//! end conditions need that its start effects do not add; its add effects are every fact it
//! adds at start or end, conditional effects included with their conditions dropped.
//! Negative literals, disjunctions and **numeric conditions are ignored**, in operator
//! preconditions and in the goal, and numeric effects are ignored. Every part of that is a
//! relaxation (fewer conditions, more effects, no deletes), so any real plan is also a
//! relaxed plan: h_max and LM-cut stay admissible, and a dead end they report (goal
//! unreachable in the relaxation) is a real dead end.
//!
//! Operator costs are *lower bounds* of what the operator can cost in any state (see
//! [`crate::costs`]): exact for constant action costs, the attachment's
//! [`crate::attachment::Attachment::lower_bound`] for costs an attachment computes, and 0
//! when nothing better is known. With lower-bound costs the admissible heuristics stay
//! admissible for the real costs.

use crate::task::{FactId, OpId, State, Task};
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
}

fn dedup(mut v: Vec<FactId>) -> Vec<FactId> {
    v.sort_unstable();
    v.dedup();
    v
}

impl RelaxedTask {
    /// Relax `task` with operator costs `costs` (one lower bound per operator).
    pub fn new(task: &Task, costs: &[f64]) -> RelaxedTask {
        let mut ops = Vec::new();
        for (id, op) in task.operators.iter().enumerate() {
            if [&op.pre_start, &op.over_all, &op.pre_end]
                .iter()
                .any(|c| c.is_false())
            {
                continue;
            }
            let mut start_adds = Vec::new();
            for e in &op.eff_start {
                start_adds.extend_from_slice(&e.adds);
            }
            let mut pre = Vec::new();
            op.pre_start.relaxed_facts(&mut pre);
            let mut later = Vec::new();
            op.over_all.relaxed_facts(&mut later);
            op.pre_end.relaxed_facts(&mut later);
            pre.extend(later.into_iter().filter(|f| !start_adds.contains(f)));
            let mut add = start_adds;
            for e in &op.eff_end {
                add.extend_from_slice(&e.adds);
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
        let num_facts = task.facts.len();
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
        RelaxedTask {
            num_facts,
            ops,
            goal: dedup(goal),
            precondition_of,
            no_pre,
        }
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
}

impl std::str::FromStr for HeuristicKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "blind" => Ok(HeuristicKind::Blind),
            "hmax" => Ok(HeuristicKind::HMax),
            "lmcut" => Ok(HeuristicKind::LmCut),
            "ff" => Ok(HeuristicKind::Ff),
            other => Err(format!(
                "unknown heuristic `{other}` (expected blind, hmax, lmcut or ff)"
            )),
        }
    }
}

impl HeuristicKind {
    /// Build the heuristic for `relaxed`.
    pub fn build(self, relaxed: RelaxedTask) -> Box<dyn Heuristic> {
        match self {
            HeuristicKind::Blind => Box::new(Blind::new(relaxed)),
            HeuristicKind::HMax => Box::new(HMax { relaxed }),
            HeuristicKind::LmCut => Box::new(LmCut { relaxed }),
            HeuristicKind::Ff => Box::new(Ff { relaxed }),
        }
    }
}

/// The blind heuristic.
#[derive(Debug)]
pub struct Blind {
    goal: Vec<FactId>,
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
            goal: relaxed.goal,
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
        if self.goal.iter().all(|&g| state.has(g)) {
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

#[derive(PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Generalised Dijkstra over the relaxed task (h_max with `Max`, h_add with `Sum`).
fn explore(rt: &RelaxedTask, state: &State, costs: &[f64], combine: Combine) -> Exploration {
    let mut dist = vec![f64::INFINITY; rt.num_facts];
    let mut supporter = vec![NONE; rt.num_facts];
    let mut unsat: Vec<usize> = rt.ops.iter().map(|o| o.pre.len()).collect();
    let mut value = vec![0.0f64; rt.ops.len()];
    let mut heap = BinaryHeap::new();
    for f in state.facts() {
        if f < rt.num_facts {
            dist[f] = 0.0;
            heap.push(Reverse((Key(0.0), f)));
        }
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
        let mut achievers: Vec<Vec<usize>> = vec![Vec::new(); rt.num_facts];
        for (i, o) in rt.ops.iter().enumerate() {
            for &a in &o.add {
                achievers[a].push(i);
            }
        }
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
            for f in state.facts() {
                if f < rt.num_facts && !reached[f] {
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

/// The cost-based relaxed-plan heuristic (h_FF over h_add best supporters).
#[derive(Debug)]
pub struct Ff {
    relaxed: RelaxedTask,
}

impl Heuristic for Ff {
    fn name(&self) -> &'static str {
        "ff"
    }
    fn admissible(&self) -> bool {
        false
    }
    fn evaluate(&mut self, state: &State, preferred: Option<&mut Vec<OpId>>) -> Option<f64> {
        let rt = &self.relaxed;
        let costs: Vec<f64> = rt.ops.iter().map(|o| o.cost).collect();
        let e = explore(rt, state, &costs, Combine::Sum);
        if !goal_value(rt, &e.dist, Combine::Sum).is_finite() {
            return None;
        }
        let mut marked = vec![false; rt.ops.len()];
        let mut fact_done = vec![false; rt.num_facts];
        let mut stack: Vec<FactId> = rt.goal.clone();
        let mut h = 0.0;
        let mut plan = Vec::new();
        while let Some(f) = stack.pop() {
            if fact_done[f] || state.has(f) {
                continue;
            }
            fact_done[f] = true;
            let o = e.supporter[f];
            if o == NONE || marked[o] {
                continue;
            }
            marked[o] = true;
            h += rt.ops[o].cost;
            plan.push(o);
            stack.extend_from_slice(&rt.ops[o].pre);
        }
        if let Some(preferred) = preferred {
            for o in plan {
                if rt.ops[o].pre.iter().all(|&p| state.has(p)) {
                    preferred.push(rt.ops[o].op);
                }
            }
        }
        Some(h)
    }
}
