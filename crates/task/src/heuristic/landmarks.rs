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
//! exploration, not in the graph), and no disjunctive landmarks are computed. When the
//! relaxation cannot reach the goal at all, the task is unsolvable and the graph is left
//! empty.
//!
//! **Reasonable orderings** (Hoffmann, Porteous & Sebastia 2004; LAMA's approximation,
//! Richter & Westphal, JAIR 2010, §4). A landmark `a` is ordered *reasonably* before a
//! goal landmark `b` (`a →r b`) when `a` *interferes* with `b`: after every happening
//! (start or end of an operator) that adds `a`, `b` is false. Then a plan that achieves
//! `b` and later `a` must achieve `b` again, since `b` is a goal. Interference is shown,
//! for a pair `a ≠ b` with `a` false initially, by one of: `a` and `b` are mutex
//! ([`super::mutexes`], h² over the snaps of the operators, middle states included), or
//! for every happening that may add `a` (a conditional add counts), none of its effects
//! adds `b` and either an unconditional effect of it deletes `b`, or a fact of its
//! condition (for an end: the over-all and end conditions; and the condition of the
//! conditional effect adding `a`) is mutex with `b`, or it is an end and its start leaves
//! `b` false by the same rules (the middle state lacks `b`, and the end does not add it).
//! An ordering that would close a cycle with the greedy-necessary and natural orderings
//! (`b` ordered, through them, before `a`; a natural ordering from a landmark true
//! initially does not count, it holds before anything; nor does any ordering into a goal
//! `b` true initially: `a →r b` then says that `b` must be achieved again after `a`) or
//! with another reasonable ordering (`b →r a` as well) is dropped, as Fast Downward drops
//! cycles; reasonable orderings are only computed into goal landmarks (LAMA's case that
//! needs no further approximation). The landmark count does not use them (they did not
//! pay there, measured); the goal agenda does ([`crate::goal_agenda`]).

use super::RelaxedTask;
use super::mutexes::Mutexes;
use crate::task::{Condition, Effect, FactId, OpId, Task};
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
    /// Landmarks ordered *reasonably* before this one (a goal; module docs): after every
    /// happening that adds one of them, this one is false.
    pub reasonable: Vec<usize>,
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
                reasonable: Vec::new(),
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
        add_reasonable_orderings(task, &mut b.graph);
        b.graph
    }

    /// The landmark of fact `f`, if it is one.
    pub fn landmark_of(&self, f: FactId) -> Option<usize> {
        self.landmarks.iter().position(|l| l.fact == f)
    }
}

/// Whether some effect of `effects` may add `f`.
fn may_add(effects: &[Effect], f: FactId) -> bool {
    effects.iter().any(|e| e.adds.contains(&f))
}

/// Whether `b` is false after a happening with conditions `conditions` and effects
/// `effects`, from these alone: no effect may add `b`, and an unconditional one deletes
/// it or a fact of the conditions (which held before) is mutex with it.
fn leaves_false(
    mutexes: &Mutexes,
    conditions: &[&Condition],
    effects: &[Effect],
    b: FactId,
) -> bool {
    if may_add(effects, b) {
        return false;
    }
    let deletes = effects
        .iter()
        .any(|e| matches!(e.condition, Condition::True) && e.dels.contains(&b));
    let mut pre = Vec::new();
    for c in conditions {
        c.relaxed_facts(&mut pre);
    }
    deletes || pre.iter().any(|&x| mutexes.are_mutex(x, b))
}

/// Whether `a` interferes with `b` (module docs): `b` is false after every happening that
/// adds `a`.
fn interferes(task: &Task, mutexes: &Mutexes, a: FactId, b: FactId) -> bool {
    if mutexes.are_mutex(a, b) {
        return true;
    }
    task.operators.iter().all(|op| {
        let start_ok = || {
            op.eff_start
                .iter()
                .filter(|e| e.adds.contains(&a))
                .all(|e| leaves_false(mutexes, &[&op.pre_start, &e.condition], &op.eff_start, b))
        };
        let end_ok = || {
            op.eff_end.iter().filter(|e| e.adds.contains(&a)).all(|e| {
                leaves_false(
                    mutexes,
                    &[&op.over_all, &op.pre_end, &e.condition],
                    &op.eff_end,
                    b,
                ) || (!may_add(&op.eff_end, b)
                    && leaves_false(mutexes, &[&op.pre_start], &op.eff_start, b))
            })
        };
        let never_applies =
            op.pre_start.is_false() || op.over_all.is_false() || op.pre_end.is_false();
        never_applies || (start_ok() && end_ok())
    })
}

/// The reasonable orderings into the goal landmarks of `graph` (module docs).
fn add_reasonable_orderings(task: &Task, graph: &mut LandmarkGraph) {
    let n = graph.landmarks.len();
    if n == 0 || !graph.landmarks.iter().any(|l| l.is_goal) {
        return;
    }
    let mutexes = Mutexes::new(task);
    // before[i]: the landmarks ordered (transitively, greedy-necessarily or naturally)
    // before landmark i. A natural ordering from a landmark true initially says nothing
    // (it holds before anything), so it does not count.
    let words = n.div_ceil(64);
    let mut before = vec![0u64; n * words];
    let parents: Vec<Vec<usize>> = graph
        .landmarks
        .iter()
        .map(|l| {
            let natural = l.natural.iter().filter(|&&p| !graph.landmarks[p].in_init);
            l.greedy_necessary.iter().chain(natural).copied().collect()
        })
        .collect();
    for i in 0..n {
        let mut stack = parents[i].clone();
        while let Some(p) = stack.pop() {
            let slot = &mut before[i * words + p / 64];
            if *slot >> (p % 64) & 1 == 0 {
                *slot |= 1 << (p % 64);
                stack.extend_from_slice(&parents[p]);
            }
        }
    }
    let is_before = |x: usize, y: usize| has(&before[y * words..(y + 1) * words], x);
    let mut reasonable = vec![Vec::new(); n];
    for (i, lb) in graph
        .landmarks
        .iter()
        .enumerate()
        .filter(|(_, l)| l.is_goal)
    {
        for (j, la) in graph.landmarks.iter().enumerate() {
            // A goal true initially is first achieved before anything; the ordering
            // then says it must be achieved again after `a`.
            if j == i || la.in_init || is_before(j, i) || (!lb.in_init && is_before(i, j)) {
                continue;
            }
            if interferes(task, &mutexes, la.fact, lb.fact) {
                reasonable[i].push(j);
            }
        }
    }
    for i in 0..n {
        let kept: Vec<usize> = reasonable[i]
            .iter()
            .copied()
            .filter(|&j| !reasonable[j].contains(&i))
            .collect();
        graph.landmarks[i].reasonable = kept;
    }
}
