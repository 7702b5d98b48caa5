//! Fact landmarks of a grounded task and their orderings: what LAMA's landmark-count
//! heuristic ([`super::landmark_count`]) counts.
//!
//! A *fact landmark* is a fact that every plan makes true at some point: in the initial
//! state, after some action, or between the start and the end of a durative action
//! (after its start effects). Landmarks are found by backchaining from the goal over the
//! delete relaxation: the causal landmarks of the goal by Zhu & Givan's label propagation
//! over the relaxed planning graph (2003), and the shared preconditions of each
//! landmark's first achievers (Hoffmann, Porteous & Sebastia, JAIR 2004; the
//! greedy-necessary orderings of Richter, Helmert & Westphal, AAAI 2008). **Every landmark
//! reported is verified**: fact `f` (false initially) is kept only if the relaxed task in which no
//! operator ever adds `f` cannot reach the goal.
//!
//! **Why a verified fact is a real landmark.** The relaxation is [`RelaxedTask::new`]'s:
//! an operator's relaxed preconditions are the facts of its start conditions and the facts
//! of its over-all and end conditions that its start effects do not add, its relaxed adds
//! are every fact it may add at start or at end (conditional effects with their conditions
//! dropped), and numeric conditions are ignored (treated as satisfiable) except numeric
//! flags, whose `fluent = value` facts are exact. Take a real plan whose states (the
//! middle states of durative actions included) never contain `f`. Each of its actions is
//! applied in a state `s` that holds its relaxed preconditions: a fact needed over all or
//! at end that the start effects do not add was already in `s`. Every fact it actually
//! adds is one of its relaxed adds, and none is `f`. By induction every fact of every state
//! of the plan is reached by the relaxed exploration that never adds `f`, the goal's
//! among them; so if that exploration misses the goal, no such plan exists. Ignoring a
//! numeric condition only lets more operators apply, which keeps this argument: a
//! landmark of the relaxation is a landmark of the task. (Counting numeric conditions
//! could only add landmarks, never remove one, so this is conservative.)
//!
//! **Orderings.** For a landmark `b` false initially, its *first achievers* are the
//! operators that add `b` and whose relaxed preconditions are reached by the exploration
//! without `b`. The first time a real plan makes `b` true, it does so by such an operator
//! (the state before it lies in that exploration), so a fact `a` in every first
//! achiever's preconditions holds in the state right before `b` first becomes true: `a` is
//! a landmark, ordered *greedy-necessarily* before `b` (`a →gn b`). Those shared
//! preconditions are the candidates of the backchaining, each verified as above before it
//! is kept. A landmark `a` in the label of `b` (`causal_labels`) is ordered *naturally*
//! before it: `a` holds in some state (or middle state) before the action that first
//! makes `b` true. Proof: in the relaxation in which nothing adds `a` (and `a` false
//! initially), no fact whose label holds `a` is reachable (induction over the order in
//! which facts are reached: such a fact `f ≠ a` is not initial, its label's `a` comes
//! from a precondition of the achiever that reached it, which is `a` itself or again a
//! fact whose label holds `a`, reached earlier). If `a` never held before that action,
//! the plan's actions up to it would reach `b` in that relaxation, by the induction of the
//! verification argument. Only facts of the task are reported (numeric-flag facts take part in the
//! exploration, not in the graph), and no disjunctive landmarks or reasonable orderings
//! are computed. When the relaxation cannot reach the goal at all, the task is unsolvable
//! and the graph is left empty.

use super::RelaxedTask;
use crate::task::{FactId, OpId, Task};
use std::collections::VecDeque;

/// One fact landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmark {
    /// The fact (a [`Task::facts`] index).
    pub fact: FactId,
    /// Whether the fact is part of the goal.
    pub is_goal: bool,
    /// Whether the fact holds in the initial state.
    pub in_init: bool,
    /// Landmarks (indices into [`LandmarkGraph::landmarks`]) ordered greedy-necessarily
    /// before this one: each holds in the state right before this one first becomes true.
    pub greedy_necessary: Vec<usize>,
    /// Landmarks ordered *naturally* before this one and not greedy-necessarily: each
    /// holds at some point before this one first becomes true (in a state before the
    /// action that first achieves it).
    pub natural: Vec<usize>,
    /// The ground operators that can first achieve it (empty when it holds initially).
    pub first_achievers: Vec<OpId>,
}

/// The landmarks of a task and their orderings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LandmarkGraph {
    /// The landmarks; goal landmarks first.
    pub landmarks: Vec<Landmark>,
}

const NONE: usize = usize::MAX;

/// Relaxed reachability from `init` in which fact `banned` (or none, `NONE`) is never
/// added: `reached[f]` for every relaxed fact.
fn reachable_without(rt: &RelaxedTask, init: &[FactId], banned: FactId) -> Vec<bool> {
    let mut reached = vec![false; rt.num_facts];
    let mut unsat: Vec<usize> = rt.ops.iter().map(|o| o.pre.len()).collect();
    let mut queue: Vec<FactId> = Vec::new();
    let fire = |o: usize, reached: &mut Vec<bool>, queue: &mut Vec<FactId>| {
        for &a in &rt.ops[o].add {
            if a != banned && !reached[a] {
                reached[a] = true;
                queue.push(a);
            }
        }
    };
    for &f in init {
        if f != banned && !reached[f] {
            reached[f] = true;
            queue.push(f);
        }
    }
    for &o in &rt.no_pre {
        fire(o, &mut reached, &mut queue);
    }
    while let Some(f) = queue.pop() {
        for &o in &rt.precondition_of[f] {
            unsat[o] -= 1;
            if unsat[o] == 0 {
                fire(o, &mut reached, &mut queue);
            }
        }
    }
    reached
}

/// Whether bit `i` of the bit set `bits` (64 to a word) is set; the landmark count's
/// accepted sets are read the same way.
pub(super) fn has(bits: &[u64], i: usize) -> bool {
    bits[i / 64] >> (i % 64) & 1 == 1
}

/// The causal landmarks of every relaxed fact (Zhu & Givan's label propagation over the
/// relaxed planning graph): `labels[f]` holds `f` and every fact that each relaxed plan
/// reaching `f` from `init` makes true before it (`None`: `f` is unreachable). The labels
/// start at `{f}` for the facts of `init` and shrink to a fixpoint of
/// `label(f) = ∩ over the achievers o of f of ({f} ∪ ⋃ over o's preconditions p of label(p))`.
fn causal_labels(rt: &RelaxedTask, init: &[FactId]) -> Vec<Option<Vec<u64>>> {
    let words = rt.num_facts.div_ceil(64);
    let mut labels: Vec<Option<Vec<u64>>> = vec![None; rt.num_facts];
    for &f in init {
        let mut l = vec![0u64; words];
        l[f / 64] |= 1 << (f % 64);
        labels[f] = Some(l);
    }
    let mut queued = vec![true; rt.ops.len()];
    let mut queue: VecDeque<usize> = (0..rt.ops.len()).collect();
    let mut op_label = vec![0u64; words];
    while let Some(o) = queue.pop_front() {
        queued[o] = false;
        let op = &rt.ops[o];
        if op.pre.iter().any(|&p| labels[p].is_none()) {
            continue;
        }
        op_label.iter_mut().for_each(|x| *x = 0);
        for &p in &op.pre {
            if let Some(l) = &labels[p] {
                op_label.iter_mut().zip(l).for_each(|(x, y)| *x |= y);
            }
        }
        for &a in &op.add {
            let mut new = op_label.clone();
            new[a / 64] |= 1 << (a % 64);
            let changed = match &mut labels[a] {
                None => {
                    labels[a] = Some(new);
                    true
                }
                Some(old) => {
                    let mut changed = false;
                    for (x, y) in old.iter_mut().zip(&new) {
                        let z = *x & y;
                        changed |= z != *x;
                        *x = z;
                    }
                    changed
                }
            };
            if changed {
                for &next in &rt.precondition_of[a] {
                    if !queued[next] {
                        queued[next] = true;
                        queue.push_back(next);
                    }
                }
            }
        }
    }
    labels
}

/// The graph under construction: landmarks by fact, and those still to backchain from.
struct Builder {
    graph: LandmarkGraph,
    index_of: Vec<usize>,
    queue: VecDeque<usize>,
    init_holds: Vec<bool>,
}

impl Builder {
    /// The landmark of `fact`, added (and queued) when new.
    fn add(&mut self, fact: FactId, is_goal: bool) -> usize {
        if self.index_of[fact] == NONE {
            self.index_of[fact] = self.graph.landmarks.len();
            self.graph.landmarks.push(Landmark {
                fact,
                is_goal,
                in_init: self.init_holds[fact],
                greedy_necessary: Vec::new(),
                natural: Vec::new(),
                first_achievers: Vec::new(),
            });
            self.queue.push_back(self.index_of[fact]);
        }
        self.index_of[fact]
    }
}

impl LandmarkGraph {
    /// The landmarks of `task` (see the module docs); every one verified.
    pub fn new(task: &Task) -> LandmarkGraph {
        let zero = vec![0.0; task.operators.len()];
        Self::of_relaxed(task, &RelaxedTask::new(task, &zero))
    }

    /// The landmarks of `task` over its relaxation `rt` (built by [`RelaxedTask::new`]).
    pub(super) fn of_relaxed(task: &Task, rt: &RelaxedTask) -> LandmarkGraph {
        let num_task_facts = task.facts.len();
        let init = rt.state_facts(&task.init);
        let goal_reached = |reached: &[bool]| rt.goal.iter().all(|&g| reached[g]);
        if !goal_reached(&reachable_without(rt, &init, NONE)) {
            return LandmarkGraph::default();
        }
        let mut init_holds = vec![false; rt.num_facts];
        for &f in &init {
            init_holds[f] = true;
        }
        let mut b = Builder {
            graph: LandmarkGraph::default(),
            index_of: vec![NONE; num_task_facts],
            queue: VecDeque::new(),
            init_holds,
        };
        // A goal fact is a landmark by definition (the plan's last state holds it).
        for &g in rt.goal.iter().filter(|&&g| g < num_task_facts) {
            b.add(g, true);
        }
        // Verified non-landmarks, not to be tested twice.
        let mut rejected = vec![false; num_task_facts];
        // The causal landmarks of the goal, each verified.
        let labels = causal_labels(rt, &init);
        let mut candidates = vec![0u64; rt.num_facts.div_ceil(64)];
        for &g in &rt.goal {
            if let Some(l) = &labels[g] {
                candidates.iter_mut().zip(l).for_each(|(c, x)| *c |= x);
            }
        }
        for a in (0..num_task_facts).filter(|&a| has(&candidates, a)) {
            if b.index_of[a] != NONE {
                continue;
            }
            if !b.init_holds[a] && goal_reached(&reachable_without(rt, &init, a)) {
                rejected[a] = true;
            } else {
                b.add(a, false);
            }
        }
        while let Some(lm) = b.queue.pop_front() {
            let fact = b.graph.landmarks[lm].fact;
            if b.graph.landmarks[lm].in_init {
                continue;
            }
            let reached = reachable_without(rt, &init, fact);
            let first: Vec<usize> = rt.achievers[fact]
                .iter()
                .copied()
                .filter(|&o| rt.ops[o].pre.iter().all(|&p| reached[p]))
                .collect();
            b.graph.landmarks[lm].first_achievers = first.iter().map(|&o| rt.ops[o].op).collect();
            let Some((&head, rest)) = first.split_first() else {
                continue;
            };
            let mut shared: Vec<FactId> = rt.ops[head]
                .pre
                .iter()
                .copied()
                .filter(|&p| p < num_task_facts)
                .collect();
            for &o in rest {
                shared.retain(|p| rt.ops[o].pre.contains(p));
            }
            for a in shared {
                if rejected[a] {
                    continue;
                }
                // Verify a new candidate: without it the relaxation must miss the goal.
                if b.index_of[a] == NONE
                    && !b.init_holds[a]
                    && goal_reached(&reachable_without(rt, &init, a))
                {
                    rejected[a] = true;
                    continue;
                }
                let i = b.add(a, false);
                let before = &mut b.graph.landmarks[lm].greedy_necessary;
                if i != lm && !before.contains(&i) {
                    before.push(i);
                }
            }
        }
        // Natural orderings from the labels: `a` in the label of `b` holds before `b`.
        let n = b.graph.landmarks.len();
        for i in 0..n {
            let Some(label) = &labels[b.graph.landmarks[i].fact] else {
                continue;
            };
            let natural: Vec<usize> = (0..n)
                .filter(|&j| {
                    j != i
                        && has(label, b.graph.landmarks[j].fact)
                        && !b.graph.landmarks[i].greedy_necessary.contains(&j)
                })
                .collect();
            b.graph.landmarks[i].natural = natural;
        }
        b.graph
    }

    /// The landmark of fact `f`, if it is one.
    pub fn landmark_of(&self, f: FactId) -> Option<usize> {
        self.landmarks.iter().position(|l| l.fact == f)
    }
}
