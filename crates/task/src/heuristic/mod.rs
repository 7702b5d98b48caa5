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

mod exploration;
pub mod landmark_count;
pub mod landmarks;
mod lm_cut;
pub mod mutexes;
mod numeric;
mod relaxation;

pub use lm_cut::LmCut;
pub use relaxation::{RelaxedOp, RelaxedTask};

use crate::task::{FactId, OpId, State, Task};
use exploration::{Combine, Exploration, NONE, Until};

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
            HeuristicKind::HMax => Box::new(HMax::new(relaxed)),
            HeuristicKind::LmCut => Box::new(LmCut::new(relaxed)),
            HeuristicKind::Ff => Box::new(Ff::new(relaxed, false)),
            HeuristicKind::FfPlusOne | HeuristicKind::Lama => Box::new(Ff::new(relaxed, true)),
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

/// h_max with costs (Bonet & Geffner 2001).
#[derive(Debug)]
pub struct HMax {
    relaxed: RelaxedTask,
    costs: Vec<f64>,
    exploration: Exploration,
}

impl HMax {
    /// h_max over `relaxed`.
    pub fn new(relaxed: RelaxedTask) -> HMax {
        HMax {
            costs: relaxed.ops.iter().map(|o| o.cost).collect(),
            exploration: Exploration::new(&relaxed),
            relaxed,
        }
    }
}

impl Heuristic for HMax {
    fn name(&self) -> &'static str {
        "hmax"
    }
    fn admissible(&self) -> bool {
        true
    }
    fn evaluate(&mut self, state: &State, _: Option<&mut Vec<OpId>>) -> Option<f64> {
        let e = &mut self.exploration;
        e.set_state(&self.relaxed, state);
        e.run(
            &self.relaxed,
            &self.costs,
            Combine::Max,
            Until::GoalsReached,
        );
        let h = e.goal_value(&self.relaxed, Combine::Max);
        h.is_finite().then_some(h)
    }
}

/// The cost-based relaxed-plan heuristic (h_FF over h_add best supporters), optionally
/// with every cost plus one ([`HeuristicKind::FfPlusOne`]).
#[derive(Debug)]
pub struct Ff {
    relaxed: RelaxedTask,
    plus_one: bool,
    /// Each relaxed operator's cost, plus one with `plus_one`.
    costs: Vec<f64>,
    exploration: Exploration,
    scratch: RelaxedPlanScratch,
}

/// The buffers of h_FF's relaxed-plan extraction, kept across evaluations and reset by
/// each ([`exploration`] says why).
#[derive(Debug)]
struct RelaxedPlanScratch {
    /// Per relaxed fact: whether it holds in the state.
    holds: Vec<bool>,
    /// Per relaxed fact: whether the extraction has handled it.
    fact_done: Vec<bool>,
    /// Per relaxed operator: whether it is in the relaxed plan.
    marked: Vec<bool>,
    /// Per relaxed operator: how often it runs (1 but for numeric supporters; 1 again
    /// after each evaluation).
    runs: Vec<f64>,
    stack: Vec<FactId>,
    /// The relaxed plan, in the order of extraction.
    plan: Vec<usize>,
}

impl Ff {
    /// h_FF over `relaxed`, with every cost plus one when `plus_one`.
    pub fn new(relaxed: RelaxedTask, plus_one: bool) -> Ff {
        let extra = if plus_one { 1.0 } else { 0.0 };
        Ff {
            costs: relaxed.ops.iter().map(|o| o.cost + extra).collect(),
            exploration: Exploration::new(&relaxed),
            scratch: RelaxedPlanScratch {
                holds: vec![false; relaxed.num_facts],
                fact_done: vec![false; relaxed.num_facts],
                marked: vec![false; relaxed.ops.len()],
                runs: vec![1.0; relaxed.ops.len()],
                stack: Vec::new(),
                plan: Vec::new(),
            },
            relaxed,
            plus_one,
        }
    }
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
        let costs = &self.costs;
        let e = &mut self.exploration;
        e.set_state(rt, state);
        e.run(rt, costs, Combine::Sum, Until::GoalsReached);
        if !e.goal_value(rt, Combine::Sum).is_finite() {
            return None;
        }
        let RelaxedPlanScratch {
            holds,
            fact_done,
            marked,
            runs,
            stack,
            plan,
        } = &mut self.scratch;
        holds.fill(false);
        for &f in &e.state_facts {
            holds[f] = true;
        }
        fact_done.fill(false);
        marked.fill(false);
        plan.clear();
        stack.clear();
        stack.extend_from_slice(&rt.goal);
        let mut h = 0.0;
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
        for i in 0..rt.numeric.len() {
            let f = rt.numeric.fact(i);
            let o = e.supporter[f];
            if fact_done[f] && o != NONE {
                runs[o] = runs[o].max(rt.numeric.repetitions(i, o, state));
            }
        }
        for &o in plan.iter() {
            h += (runs[o] - 1.0) * costs[o];
        }
        // Every operator whose runs were raised is in the plan (its fact was handled).
        for &o in plan.iter() {
            runs[o] = 1.0;
        }
        if let Some(preferred) = preferred {
            for &o in plan.iter() {
                if rt.ops[o].pre.iter().all(|&p| holds[p]) {
                    preferred.push(rt.ops[o].op);
                }
            }
        }
        Some(h)
    }
}
