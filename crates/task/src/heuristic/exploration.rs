//! The relaxed exploration h_max, LM-cut and h_FF share: a generalised Dijkstra over the
//! relaxed task from a state's relaxed facts, giving each fact its cost (h_max or h_add)
//! and best supporter.
//!
//! A heuristic keeps one [`Exploration`] for all its evaluations: its buffers are sized
//! once for the relaxed task and reset, not reallocated, by each run (the search
//! evaluates tens of thousands of states a second, and allocating the half-dozen vectors
//! per call cost about a fifth of the search's time).
//!
//! The relaxed task's graph is copied into two flat arrays of 32-bit ids (each operator's
//! adds, each fact's operators), in the relaxed task's order: the exploration's time is
//! mostly walking those lists, and one contiguous array of half-width ids is walked
//! faster than a vector per operator.
//!
//! **Order.** Facts leave the queue in ascending `(cost, fact)` order (costs by
//! [`f64::total_cmp`]), and every queue
//! entry is unique (a fact is queued again only at a strictly lower cost), so which
//! supporter wins a tie and the order in which costs are summed depend on nothing but the
//! relaxed task, the state and the costs. The state's own facts, all at cost 0 and
//! ascending, are not put on the heap but merged with it in that same order, which leaves
//! the results bit for bit as with every fact on the heap.

use super::RelaxedTask;
use crate::task::{FactId, State};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// How an operator's precondition costs combine.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Combine {
    /// h_max: the costliest precondition.
    Max,
    /// h_add: the sum of the preconditions' costs.
    Sum,
}

/// How far an exploration goes.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Until {
    /// Every reachable fact gets its cost (LM-cut needs them all).
    Exhausted,
    /// Until the last goal fact leaves the queue. Costs and supporters are final when a
    /// fact leaves it (costs only grow along the queue, and a supporter changes only for
    /// a strictly lower cost), and so are those of every fact a relaxed plan of the goal
    /// can reach back to (the preconditions of a fact's supporter left before it, so
    /// recursively): the goal's value, the relaxed plan and its preferred operators come
    /// out the same as with [`Until::Exhausted`]. Facts still queued keep an upper bound
    /// of their cost (or infinity) and must not be read.
    GoalsReached,
}

/// No supporter (a fact of the state, or unreached).
pub(super) const NONE: usize = usize::MAX;

/// An operator during an exploration (its two counters side by side: they are read and
/// written together).
#[derive(Clone, Copy)]
struct OpProgress {
    /// Its combined precondition cost so far.
    value: f64,
    /// Its preconditions not reached yet.
    unsat: u32,
}

/// The buffers and results of a relaxed exploration.
pub(super) struct Exploration {
    /// Each relaxed fact's cost from the state (infinite: unreached).
    pub(super) dist: Vec<f64>,
    /// Each relaxed fact's best supporter, a relaxed operator ([`NONE`] for the state's
    /// facts and unreached ones).
    pub(super) supporter: Vec<usize>,
    /// The relaxed facts of the state explored from, ascending.
    pub(super) state_facts: Vec<FactId>,
    /// Each operator's state at the start of a run: no precondition cost yet, all its
    /// preconditions unreached (what `ops` is reset to).
    ops_at_start: Vec<OpProgress>,
    /// Per relaxed fact: whether it is a goal fact.
    is_goal: Vec<bool>,
    /// The operators' adds, operator after operator: those of `o` are
    /// `adds[add_start[o]..add_start[o + 1]]`.
    adds: Vec<u32>,
    add_start: Vec<u32>,
    /// The operators each fact is a precondition of, fact after fact, as `adds`.
    precondition_of: Vec<u32>,
    precondition_start: Vec<u32>,
    /// Each operator's progress in the current run.
    ops: Vec<OpProgress>,
    /// Queue entries `(cost, fact)` as one integer ([`entry`]), least first.
    heap: BinaryHeap<Reverse<u128>>,
}

/// A queue entry: `cost` mapped to 64 bits ordered as [`f64::total_cmp`] orders costs,
/// then `fact`, so that integer order is the order of `(Key(cost), fact)` (one integer
/// comparison per heap step instead of a float total order and a tie-break).
pub(super) fn entry(cost: f64, fact: usize) -> u128 {
    let b = cost.to_bits();
    // Negative: every bit flipped (more negative, smaller); otherwise the sign bit set.
    let ordered = if b >> 63 == 1 { !b } else { b | 1 << 63 };
    u128::from(ordered) << 64 | fact as u128
}

/// The cost and fact of an [`entry`].
pub(super) fn parts(e: u128) -> (f64, usize) {
    let ordered = (e >> 64) as u64;
    let b = if ordered >> 63 == 1 {
        ordered & !(1 << 63)
    } else {
        !ordered
    };
    (f64::from_bits(b), e as u64 as usize)
}

impl std::fmt::Debug for Exploration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Exploration")
            .field("facts", &self.dist.len())
            .field("ops", &self.ops.len())
            .finish_non_exhaustive()
    }
}

impl Exploration {
    /// Buffers for explorations of `rt`.
    ///
    /// # Panics
    /// When `rt` has 2³² facts, operators or adds or more (no task grounds to that).
    pub(super) fn new(rt: &RelaxedTask) -> Exploration {
        let id = |x: usize| u32::try_from(x).expect("a relaxed task of fewer than 2^32 ids");
        let ops_at_start: Vec<OpProgress> = rt
            .ops
            .iter()
            .map(|o| OpProgress {
                value: 0.0,
                unsat: id(o.pre.len()),
            })
            .collect();
        let (adds, add_start) = flatten(rt.ops.iter().map(|o| &o.add[..]));
        let (precondition_of, precondition_start) =
            flatten(rt.precondition_of.iter().map(|p| &p[..]));
        let mut is_goal = vec![false; rt.num_facts];
        for &g in &rt.goal {
            is_goal[g] = true;
        }
        Exploration {
            is_goal,
            adds,
            add_start,
            precondition_of,
            precondition_start,
            dist: vec![f64::INFINITY; rt.num_facts],
            supporter: vec![NONE; rt.num_facts],
            state_facts: Vec::new(),
            ops: ops_at_start.clone(),
            ops_at_start,
            heap: BinaryHeap::new(),
        }
    }

    /// Take `state`'s relaxed facts as those to explore from.
    pub(super) fn set_state(&mut self, rt: &RelaxedTask, state: &State) {
        rt.state_facts_into(state, &mut self.state_facts);
        debug_assert!(self.state_facts.is_sorted_by(|a, b| a < b));
    }

    /// Explore `rt` (the task these buffers were made for) from the facts of the last
    /// [`Exploration::set_state`] with operator costs `costs`, filling
    /// [`Exploration::dist`] and [`Exploration::supporter`] as far as `until` says.
    pub(super) fn run(&mut self, rt: &RelaxedTask, costs: &[f64], combine: Combine, until: Until) {
        let Exploration {
            dist,
            supporter,
            state_facts,
            ops_at_start,
            is_goal,
            adds,
            add_start,
            precondition_of,
            precondition_start,
            ops,
            heap,
        } = self;
        dist.fill(f64::INFINITY);
        supporter.fill(NONE);
        ops.copy_from_slice(ops_at_start);
        heap.clear();
        for &f in state_facts.iter() {
            dist[f] = 0.0;
        }
        let fire = |o: usize,
                    v: f64,
                    dist: &mut Vec<f64>,
                    supporter: &mut Vec<usize>,
                    heap: &mut BinaryHeap<Reverse<u128>>| {
            let c = v + costs[o];
            for &a in &adds[add_start[o] as usize..add_start[o + 1] as usize] {
                let a = a as usize;
                if c < dist[a] {
                    dist[a] = c;
                    supporter[a] = o;
                    heap.push(Reverse(entry(c, a)));
                }
            }
        };
        for &o in &rt.no_pre {
            fire(o, 0.0, dist, supporter, heap);
        }
        let mut next_state_fact = 0;
        // Goal facts that have not left the queue (the goal's facts are distinct).
        let mut goals_left = rt.goal.len();
        loop {
            if until == Until::GoalsReached && goals_left == 0 {
                break;
            }
            // The least of the state's next fact (at cost 0) and the heap's top.
            let from_state = match (state_facts.get(next_state_fact), heap.peek()) {
                (Some(&s), Some(Reverse(top))) => entry(0.0, s) < *top,
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (None, None) => break,
            };
            let (d, f) = if from_state {
                next_state_fact += 1;
                (0.0, state_facts[next_state_fact - 1])
            } else {
                match heap.pop() {
                    Some(Reverse(e)) => parts(e),
                    None => break,
                }
            };
            if d > dist[f] {
                continue;
            }
            if is_goal[f] {
                goals_left -= 1;
            }
            let of_f = &precondition_of
                [precondition_start[f] as usize..precondition_start[f + 1] as usize];
            for &o in of_f {
                let o = o as usize;
                let p = &mut ops[o];
                p.unsat -= 1;
                p.value = match combine {
                    Combine::Max => p.value.max(d),
                    Combine::Sum => p.value + d,
                };
                if p.unsat == 0 {
                    let v = p.value;
                    fire(o, v, dist, supporter, heap);
                }
            }
        }
    }

    /// The goal's cost after a [`Exploration::run`]: its facts' costs combined.
    pub(super) fn goal_value(&self, rt: &RelaxedTask, combine: Combine) -> f64 {
        let mut v = 0.0f64;
        for &g in &rt.goal {
            v = match combine {
                Combine::Max => v.max(self.dist[g]),
                Combine::Sum => v + self.dist[g],
            };
        }
        v
    }
}

/// `lists` in one array, and where each list starts in it (one more start than lists:
/// the end).
fn flatten<'a>(lists: impl Iterator<Item = &'a [usize]>) -> (Vec<u32>, Vec<u32>) {
    let id = |x: usize| u32::try_from(x).expect("a relaxed task of fewer than 2^32 ids");
    let mut flat = Vec::new();
    let mut start = vec![0];
    for list in lists {
        flat.extend(list.iter().map(|&x| id(x)));
        start.push(id(flat.len()));
    }
    (flat, start)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::{Combine, Exploration, NONE, Until, entry, parts};
    use crate::heuristic::{HeuristicKind, RelaxedTask};
    use crate::task::{State, Task};
    use crate::total_order::Key;

    /// Tasks of the IPC-2002 corpus (numeric and temporal), relaxed as h_FF relaxes them
    /// (numeric atoms included) with costs plus one, and states of seeded random walks.
    fn tasks_and_states() -> Vec<(Task, RelaxedTask, Vec<f64>, Vec<State>)> {
        let mut out = Vec::new();
        for (dir, instance) in [
            ("ipc-2002/satellite-numeric-automatic", "instance-4"),
            ("ipc-2002/rovers-numeric-automatic", "instance-4"),
            ("ipc-2002/depots-time-automatic", "instance-4"),
            ("ipc-2002/zenotravel-numeric-automatic", "instance-5"),
        ] {
            let task = crate::corpus_tasks::grounded(dir, instance);
            let costs = crate::costs::lower_bounds(&task, None).unwrap();
            let rt = HeuristicKind::Ff.relax(&task, &costs);
            let op_costs: Vec<f64> = rt.ops.iter().map(|o| o.cost + 1.0).collect();
            let states = crate::corpus_tasks::walk_states(&task, 0x2545_f491_4f6c_dd1d, 10, 25);
            out.push((task, rt, op_costs, states));
        }
        out
    }

    /// Costs of every relaxed fact by value iteration to the fixpoint (Bellman-Ford over
    /// the operators, no queue): the oracle for [`Exploration::run`]'s costs.
    fn fixpoint(rt: &RelaxedTask, state: &State, costs: &[f64], combine: Combine) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; rt.num_facts];
        for f in rt.state_facts(state) {
            dist[f] = 0.0;
        }
        loop {
            let mut changed = false;
            for (o, op) in rt.ops.iter().enumerate() {
                let pre = op.pre.iter().map(|&p| dist[p]);
                let v = match combine {
                    Combine::Max => pre.fold(0.0, f64::max),
                    Combine::Sum => pre.sum(),
                };
                let c = v + costs[o];
                for &a in &op.add {
                    // A relative margin: the sums may round differently in another order.
                    if c < dist[a] - 1e-9 * dist[a].abs().max(1.0)
                        || (dist[a].is_infinite() && c.is_finite())
                    {
                        dist[a] = c;
                        changed = true;
                    }
                }
            }
            if !changed {
                return dist;
            }
        }
    }

    #[test]
    fn exhaustive_costs_are_the_fixpoint_of_h_max_and_h_add() {
        let mut checked = 0;
        for (_task, rt, costs, states) in tasks_and_states() {
            let mut e = Exploration::new(&rt);
            for state in &states {
                e.set_state(&rt, state);
                for combine in [Combine::Max, Combine::Sum] {
                    e.run(&rt, &costs, combine, Until::Exhausted);
                    let expected = fixpoint(&rt, state, &costs, combine);
                    for (f, (&got, &want)) in e.dist.iter().zip(&expected).enumerate() {
                        let close = (got.is_infinite() && want.is_infinite())
                            || (got - want).abs() <= 1e-9 * want.abs().max(1.0);
                        assert!(close, "fact {f}: {got} against {want}");
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 400, "only {checked} explorations");
    }

    /// Stopping at the last goal fact leaves the goal's value, and the cost and supporter of
    /// every fact a relaxed plan reaches back to, as the exhaustive run has them.
    #[test]
    fn stopping_at_the_goals_changes_nothing_a_relaxed_plan_reads() {
        let mut stopped_early = 0;
        for (_task, rt, costs, states) in tasks_and_states() {
            let (mut full, mut early) = (Exploration::new(&rt), Exploration::new(&rt));
            for state in &states {
                full.set_state(&rt, state);
                early.set_state(&rt, state);
                for combine in [Combine::Max, Combine::Sum] {
                    full.run(&rt, &costs, combine, Until::Exhausted);
                    early.run(&rt, &costs, combine, Until::GoalsReached);
                    let goal = full.goal_value(&rt, combine);
                    assert_eq!(early.goal_value(&rt, combine).to_bits(), goal.to_bits());
                    if !goal.is_finite() {
                        continue;
                    }
                    let mut stack = rt.goal.clone();
                    let mut seen = vec![false; rt.num_facts];
                    while let Some(f) = stack.pop() {
                        if std::mem::replace(&mut seen[f], true) {
                            continue;
                        }
                        assert_eq!(early.dist[f].to_bits(), full.dist[f].to_bits(), "fact {f}");
                        assert_eq!(early.supporter[f], full.supporter[f], "fact {f}");
                        if full.supporter[f] != NONE {
                            stack.extend_from_slice(&rt.ops[full.supporter[f]].pre);
                        }
                    }
                    if early.dist != full.dist {
                        stopped_early += 1;
                    }
                }
            }
        }
        // The stop did leave facts unexplored, or the test shows nothing.
        assert!(
            stopped_early > 50,
            "stopped early only {stopped_early} times"
        );
    }

    /// Integer order of entries is the order of `(Key(cost), fact)`, and an entry gives its
    /// cost and fact back bit for bit, over costs of every kind.
    #[test]
    fn entries_order_as_cost_then_fact_and_decode_exactly() {
        let costs = [
            0.0,
            -0.0,
            1e-300,
            0.5,
            1.0,
            1.0 + f64::EPSILON,
            3.25,
            1e300,
            f64::INFINITY,
            -1.0,
            -f64::INFINITY,
            f64::MIN_POSITIVE / 2.0,
        ];
        let facts = [0usize, 1, 7, 1 << 20, u32::MAX as usize];
        let all: Vec<(f64, usize)> = costs
            .iter()
            .flat_map(|&c| facts.iter().map(move |&f| (c, f)))
            .collect();
        for &(c, f) in &all {
            let (c2, f2) = parts(entry(c, f));
            assert_eq!((c2.to_bits(), f2), (c.to_bits(), f));
            for &(d, g) in &all {
                assert_eq!(
                    entry(c, f).cmp(&entry(d, g)),
                    (Key(c), f).cmp(&(Key(d), g)),
                    "({c}, {f}) against ({d}, {g})"
                );
            }
        }
    }
}
