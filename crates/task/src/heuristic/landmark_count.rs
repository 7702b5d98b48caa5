//! LAMA's path-dependent landmark-count heuristic (Richter & Westphal, JAIR 2010) over the
//! landmarks of [`super::landmarks`], with its preferred operators, and the side table of
//! accepted landmarks per search node that makes it path-dependent.
//!
//! Each search node has a set of *accepted* landmarks: the initial node accepts the
//! landmarks true initially; a node reached from a parent by an operator accepts the
//! parent's, and every landmark that is true after the operator (or in its middle state:
//! added by an unconditional start effect) whose predecessors (greedy-necessary and
//! natural orderings) the parent accepted. A node whose transition is reported again
//! ([`LandmarkCount::transition`], which the search does when it reopens a node reached
//! more cheaply) keeps the landmarks both paths accept (the intersection), as Fast Downward
//! does; the search drops costlier arrivals before they reach the table. The value of a
//! node is
//!
//! `h = |landmarks not accepted| + |accepted landmarks required again|`,
//!
//! an accepted landmark being *required again* when it is false now and is a goal or a
//! greedy-necessary predecessor of a landmark not accepted (it must hold once more right
//! before that one is first achieved).
//!
//! **Not admissible.** It counts facts, not costs, and one action may achieve several
//! landmarks: on a task whose single action of cost 1 adds two goal facts, h = 2 at the
//! start. (It is not even admissible for unit costs, for that reason.) It is meant only for
//! the satisficing searches; nothing is claimed of the cost of the plans it guides to.
//!
//! **Preferred operators.** The applicable operators that add a landmark that is not
//! accepted but whose predecessors all are (once every landmark is accepted: a goal
//! landmark false now); if there is none, those applicable operators that start a relaxed
//! plan to the nearest such landmark (a unit-cost relaxed exploration from the state,
//! stopped at the first layer holding one).

use super::RelaxedTask;
use super::landmarks::{LandmarkGraph, has};
use crate::task::{Condition, FactId, OpId, State, Task};

const NONE: usize = usize::MAX;

/// The landmark-count heuristic with its per-node table of accepted landmarks.
#[derive(Debug)]
pub struct LandmarkCount {
    graph: LandmarkGraph,
    relaxed: RelaxedTask,
    /// Words of one node's bitset.
    words: usize,
    /// Accepted landmarks, node after node, `words` words each.
    accepted: Vec<u64>,
    /// Whether a node's accepted set is known.
    known: Vec<bool>,
    /// The last value computed for a node (`NaN`: none).
    values: Vec<f64>,
    /// Per ground operator: the landmarks among its relaxed adds.
    achieves: Vec<Vec<usize>>,
    /// Per ground operator: the landmarks its unconditional start effects add.
    start_adds: Vec<Vec<usize>>,
    /// Per landmark: the landmarks it is ordered greedy-necessarily before.
    successors: Vec<Vec<usize>>,
    /// Per landmark: the landmarks ordered before it (greedy-necessarily or naturally),
    /// which must be accepted first.
    parents: Vec<Vec<usize>>,
    /// Per relaxed fact: its landmark (`NONE`: not one).
    landmark_of_fact: Vec<usize>,
    /// [`LandmarkCount::transition`]'s two bitsets, kept across calls (one call per
    /// successor: allocating them each time cost more than the rest of the call).
    parent_scratch: Vec<u64>,
    next_scratch: Vec<u64>,
}

impl LandmarkCount {
    /// The heuristic for `task`, its landmarks found by [`LandmarkGraph`].
    pub fn new(task: &Task) -> LandmarkCount {
        let zero = vec![0.0; task.operators.len()];
        let relaxed = RelaxedTask::new(task, &zero);
        let graph = LandmarkGraph::of_relaxed(task, &relaxed);
        let n = graph.landmarks.len();
        let mut landmark_of_fact = vec![NONE; relaxed.num_facts];
        for (i, l) in graph.landmarks.iter().enumerate() {
            landmark_of_fact[l.fact] = i;
        }
        let mut achieves = vec![Vec::new(); task.operators.len()];
        for ro in &relaxed.ops {
            for &a in &ro.add {
                if landmark_of_fact[a] != NONE {
                    achieves[ro.op].push(landmark_of_fact[a]);
                }
            }
        }
        let start_adds = task
            .operators
            .iter()
            .map(|op| {
                let mut lms: Vec<usize> = op
                    .eff_start
                    .iter()
                    .filter(|e| matches!(e.condition, Condition::True))
                    .flat_map(|e| e.adds.iter())
                    .map(|&f| landmark_of_fact[f])
                    .filter(|&l| l != NONE)
                    .collect();
                lms.sort_unstable();
                lms.dedup();
                lms
            })
            .collect();
        let parents = graph
            .landmarks
            .iter()
            .map(|l| {
                l.greedy_necessary
                    .iter()
                    .chain(&l.natural)
                    .copied()
                    .collect()
            })
            .collect();
        let mut successors = vec![Vec::new(); n];
        for (i, l) in graph.landmarks.iter().enumerate() {
            for &p in &l.greedy_necessary {
                successors[p].push(i);
            }
        }
        LandmarkCount {
            words: n.div_ceil(64).max(1),
            graph,
            relaxed,
            accepted: Vec::new(),
            known: Vec::new(),
            values: Vec::new(),
            achieves,
            start_adds,
            successors,
            parents,
            landmark_of_fact,
            parent_scratch: Vec::new(),
            next_scratch: Vec::new(),
        }
    }

    /// The landmarks counted.
    pub fn graph(&self) -> &LandmarkGraph {
        &self.graph
    }

    fn reserve(&mut self, node: usize) {
        if self.known.len() <= node {
            let len = (node + 1).max(self.known.len() * 2);
            self.known.resize(len, false);
            self.values.resize(len, f64::NAN);
            self.accepted.resize(len * self.words, 0);
        }
    }

    fn bits(&self, node: usize) -> &[u64] {
        &self.accepted[node * self.words..(node + 1) * self.words]
    }

    /// Node `node` is the initial one, in `state`: it accepts the landmarks true there.
    pub fn start(&mut self, node: usize, state: &State) {
        self.reserve(node);
        let w = self.words;
        let slot = &mut self.accepted[node * w..(node + 1) * w];
        slot.iter_mut().for_each(|x| *x = 0);
        for (i, l) in self.graph.landmarks.iter().enumerate() {
            if state.has(l.fact) && self.parents[i].is_empty() {
                slot[i / 64] |= 1 << (i % 64);
            }
        }
        self.known[node] = true;
    }

    /// Node `child`, in `state`, was reached from node `parent` by operator `op`: its
    /// accepted set becomes the parent's progressed by the transition, intersected with the
    /// one it had when it was reached before. A parent without a known set (an in-progress
    /// node of a stepwise action) counts as accepting nothing.
    pub fn transition(&mut self, parent: usize, op: OpId, child: usize, state: &State) {
        self.reserve(parent.max(child));
        let w = self.words;
        let mut parent_bits = std::mem::take(&mut self.parent_scratch);
        parent_bits.clear();
        if self.known[parent] {
            parent_bits.extend_from_slice(self.bits(parent));
        } else {
            parent_bits.resize(w, 0);
        }
        let mut next = std::mem::take(&mut self.next_scratch);
        next.clone_from(&parent_bits);
        let start_adds = &self.start_adds[op];
        for (i, l) in self.graph.landmarks.iter().enumerate() {
            if has(&parent_bits, i) {
                continue;
            }
            let true_now = state.has(l.fact) || start_adds.binary_search(&i).is_ok();
            if true_now && l.greedy_necessary.iter().all(|&p| has(&parent_bits, p)) {
                next[i / 64] |= 1 << (i % 64);
            }
        }
        let slot = &mut self.accepted[child * w..(child + 1) * w];
        if self.known[child] {
            slot.iter_mut().zip(&next).for_each(|(a, b)| *a &= b);
        } else {
            slot.copy_from_slice(&next);
            self.known[child] = true;
        }
        self.parent_scratch = parent_bits;
        self.next_scratch = next;
    }

    /// The heuristic value of node `node` in `state` (its accepted set must be known);
    /// also remembered for [`LandmarkCount::value`].
    pub fn evaluate(&mut self, node: usize, state: &State) -> f64 {
        let bits = self.bits(node);
        let mut h = 0usize;
        for (i, l) in self.graph.landmarks.iter().enumerate() {
            let required_again = || {
                !state.has(l.fact)
                    && (l.is_goal || self.successors[i].iter().any(|&j| !has(bits, j)))
            };
            if !has(bits, i) || required_again() {
                h += 1;
            }
        }
        self.values[node] = h as f64;
        h as f64
    }

    /// The value last computed for `node` by [`LandmarkCount::evaluate`].
    pub fn value(&self, node: usize) -> Option<f64> {
        self.values.get(node).copied().filter(|v| !v.is_nan())
    }

    /// Whether landmark `i` is one to achieve next at a node accepting `bits` in `state`.
    fn interesting(&self, bits: &[u64], all_accepted: bool, i: usize, state: &State) -> bool {
        let l = &self.graph.landmarks[i];
        if all_accepted {
            l.is_goal && !state.has(l.fact)
        } else {
            !has(bits, i) && self.parents[i].iter().all(|&p| has(bits, p))
        }
    }

    /// Push into `out` the preferred operators of node `node` in `state` among
    /// `applicable` (see the module docs).
    pub fn preferred(&self, node: usize, state: &State, applicable: &[OpId], out: &mut Vec<OpId>) {
        if !self.known.get(node).copied().unwrap_or(false) || self.graph.landmarks.is_empty() {
            return;
        }
        let bits = self.bits(node);
        let n = self.graph.landmarks.len();
        let all_accepted = (0..n).all(|i| has(bits, i));
        let before = out.len();
        for &o in applicable {
            if self.achieves[o]
                .iter()
                .any(|&i| self.interesting(bits, all_accepted, i, state))
            {
                out.push(o);
            }
        }
        if out.len() == before {
            self.nearest_landmark_plan(bits, all_accepted, state, applicable, out);
        }
    }

    /// The applicable operators of a relaxed plan to the nearest interesting landmark.
    fn nearest_landmark_plan(
        &self,
        bits: &[u64],
        all_accepted: bool,
        state: &State,
        applicable: &[OpId],
        out: &mut Vec<OpId>,
    ) {
        let rt = &self.relaxed;
        let mut supporter = vec![NONE; rt.num_facts];
        let mut reached = vec![false; rt.num_facts];
        let mut unsat: Vec<usize> = rt.ops.iter().map(|o| o.pre.len()).collect();
        let mut queue = std::collections::VecDeque::new();
        let holds = rt.state_facts(state);
        for &f in &holds {
            reached[f] = true;
            queue.push_back(f);
        }
        let mut target = NONE;
        let mut fire = |o: usize,
                        reached: &mut Vec<bool>,
                        queue: &mut std::collections::VecDeque<FactId>,
                        target: &mut usize| {
            for &a in &rt.ops[o].add {
                if !reached[a] {
                    reached[a] = true;
                    supporter[a] = o;
                    queue.push_back(a);
                    let lm = self.landmark_of_fact[a];
                    if *target == NONE
                        && lm != NONE
                        && self.interesting(bits, all_accepted, lm, state)
                    {
                        *target = a;
                    }
                }
            }
        };
        for &o in &rt.no_pre {
            fire(o, &mut reached, &mut queue, &mut target);
        }
        // Facts leave the queue in the order of their layers, so the first interesting
        // landmark reached is one of the nearest.
        while target == NONE {
            let Some(f) = queue.pop_front() else {
                return;
            };
            for &o in &rt.precondition_of[f] {
                unsat[o] -= 1;
                if unsat[o] == 0 {
                    fire(o, &mut reached, &mut queue, &mut target);
                }
            }
        }
        let mut in_state = vec![false; rt.num_facts];
        for &f in &holds {
            in_state[f] = true;
        }
        let mut done = vec![false; rt.num_facts];
        let mut stack = vec![target];
        while let Some(f) = stack.pop() {
            if done[f] || in_state[f] {
                continue;
            }
            done[f] = true;
            let o = supporter[f];
            if o == NONE {
                continue;
            }
            let ro = &rt.ops[o];
            if ro.pre.iter().all(|&p| in_state[p]) && applicable.contains(&ro.op) {
                out.push(ro.op);
            }
            stack.extend_from_slice(&ro.pre);
        }
    }
}
