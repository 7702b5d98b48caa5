//! The landmark-cut heuristic (Helmert & Domshlak, ICAPS 2009) with incremental h_max.
//!
//! Each round finds a cut (a disjunctive action landmark) in the justification graph of
//! the current h_max values, adds its cheapest cost to the estimate and lowers the cost of
//! every operator in it by that much. The costs only fall, so h_max only falls: instead of
//! a new exploration from the state after each cut, the values are repaired from the cut's
//! operators alone, as Fast Downward does (`lm_cut_landmarks.cc`,
//! `increment_hmax_costs`): the cheaper operators lower their adds, and a lowered fact is
//! followed, in ascending order of its new value, only into the operators it is the
//! costliest precondition of (their *precondition choice*, `pcf`); an operator whose
//! costliest precondition fell takes the costliest of its preconditions now, and lowers
//! its adds if that is cheaper than before.
//!
//! **Same values as a full rerun.** h_max is the least fixpoint of
//! `h(f) = min over achievers o of (max over pre(o) of h(p)) + cost(o)`, and the repair
//! reaches that same fixpoint from above with the same floating-point operations (one
//! maximum and one addition per operator), so the values are bit for bit those of an
//! exploration from scratch with the lowered costs. The precondition choice (the first
//! precondition of greatest h_max, in the operator's order) is kept up to date rather than
//! recomputed: a precondition that falls and is not the choice leaves the first greatest
//! one where it was. The tests check the estimates against the full rerun's.
//!
//! All buffers are sized once for the relaxed task and reset by each evaluation.

use super::exploration::{Combine, Exploration, NONE, Until, entry, parts};
use super::{Heuristic, RelaxedTask};
use crate::task::{FactId, OpId, State};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Below this the remaining h_max of the goal counts as zero (float residue of the cost
/// reductions).
pub(super) const LMCUT_EPS: f64 = 1e-9;

/// The precondition choice of an operator with a precondition never reached: it is not
/// in the justification graph (distinct from [`NONE`], an operator without
/// preconditions, which is).
pub(super) const UNREACHED: usize = NONE - 1;

/// The landmark-cut heuristic.
#[derive(Debug)]
pub struct LmCut {
    relaxed: RelaxedTask,
    /// The first h_max exploration of each evaluation; afterwards its `dist` holds the
    /// h_max values under the lowered costs, repaired in place.
    exploration: Exploration,
    /// Each operator's cost in the current round.
    costs: Vec<f64>,
    /// Each operator's precondition choice: its first precondition of greatest h_max
    /// ([`NONE`] without preconditions, [`UNREACHED`] with one unreached).
    pcf: Vec<usize>,
    /// Each operator's h_max of its preconditions (that of its choice; 0 without
    /// preconditions) when the choice was last made.
    pcf_cost: Vec<f64>,
    in_goal_zone: Vec<bool>,
    reached: Vec<bool>,
    in_cut: Vec<bool>,
    cut: Vec<usize>,
    /// The goal-zone search's stack and the forward search's queue.
    stack: Vec<FactId>,
    queue: Vec<FactId>,
    /// The repair's queue: entries `(h_max, fact)` ([`entry`]), least first.
    heap: BinaryHeap<Reverse<u128>>,
}

impl LmCut {
    /// LM-cut over `relaxed`.
    pub fn new(relaxed: RelaxedTask) -> LmCut {
        let (n_ops, n_facts) = (relaxed.ops.len(), relaxed.num_facts);
        LmCut {
            exploration: Exploration::new(&relaxed),
            costs: relaxed.ops.iter().map(|o| o.cost).collect(),
            pcf: vec![NONE; n_ops],
            pcf_cost: vec![0.0; n_ops],
            in_goal_zone: vec![false; n_facts],
            reached: vec![false; n_facts],
            in_cut: vec![false; n_ops],
            cut: Vec::new(),
            stack: Vec::new(),
            queue: Vec::new(),
            heap: BinaryHeap::new(),
            relaxed,
        }
    }
}

/// The precondition choice of `pre` under h_max `dist`: the first precondition of
/// greatest value and that value ([`NONE`] and 0 for none, [`UNREACHED`] and infinity when
/// one is unreached).
fn choose(pre: &[FactId], dist: &[f64]) -> (usize, f64) {
    let (mut choice, mut best) = (NONE, -1.0);
    for &p in pre {
        if !dist[p].is_finite() {
            return (UNREACHED, f64::INFINITY);
        }
        if dist[p] > best {
            best = dist[p];
            choice = p;
        }
    }
    (choice, best.max(0.0))
}

/// Lower the h_max of `o`'s adds to `value` where that is less, queueing each lowered one.
fn lower_adds(
    rt: &RelaxedTask,
    o: usize,
    value: f64,
    dist: &mut [f64],
    heap: &mut BinaryHeap<Reverse<u128>>,
) {
    for &a in &rt.ops[o].add {
        if value < dist[a] {
            dist[a] = value;
            heap.push(Reverse(entry(value, a)));
        }
    }
}

impl Heuristic for LmCut {
    fn name(&self) -> &'static str {
        "lmcut"
    }
    fn admissible(&self) -> bool {
        true
    }
    fn evaluate(&mut self, state: &State, _: Option<&mut Vec<OpId>>) -> Option<f64> {
        let LmCut {
            relaxed: rt,
            exploration: e,
            costs,
            pcf,
            pcf_cost,
            in_goal_zone,
            reached,
            in_cut,
            cut,
            stack,
            queue,
            heap,
        } = self;
        for (c, o) in costs.iter_mut().zip(&rt.ops) {
            *c = o.cost;
        }
        e.set_state(rt, state);
        e.run(rt, costs, Combine::Max, Until::Exhausted);
        let mut h = 0.0;
        for round in 0.. {
            let dist = &mut e.dist;
            let goal_h = rt.goal.iter().fold(0.0f64, |v, &g| v.max(dist[g]));
            if !goal_h.is_finite() {
                return None;
            }
            if goal_h <= LMCUT_EPS {
                break;
            }
            // The choices, made once the first cut is needed (a dead end or a goal of h_max
            // 0 needs none); the repair keeps them up to date.
            if round == 0 {
                for (o, op) in rt.ops.iter().enumerate() {
                    (pcf[o], pcf_cost[o]) = choose(&op.pre, dist);
                }
            }
            // Goal zone: facts from which the artificial goal is reached by zero-cost edges.
            in_goal_zone.fill(false);
            stack.clear();
            let goal_pcf = rt
                .goal
                .iter()
                .copied()
                .max_by(|&a, &b| dist[a].total_cmp(&dist[b]));
            if let Some(g) = goal_pcf {
                in_goal_zone[g] = true;
                stack.push(g);
            }
            while let Some(f) = stack.pop() {
                for &o in &rt.achievers[f] {
                    let p = pcf[o];
                    if costs[o] == 0.0 && p < UNREACHED && !in_goal_zone[p] {
                        in_goal_zone[p] = true;
                        stack.push(p);
                    }
                }
            }
            // Forward from the state without entering the goal zone; the cut is every
            // operator leaving the reached part into the goal zone.
            reached.fill(false);
            in_cut.fill(false);
            cut.clear();
            queue.clear();
            let visit_op = |o: usize,
                            reached: &mut [bool],
                            queue: &mut Vec<FactId>,
                            cut: &mut Vec<usize>,
                            in_cut: &mut [bool]| {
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
            for &f in &e.state_facts {
                if !reached[f] {
                    reached[f] = true;
                    queue.push(f);
                }
            }
            for &o in &rt.no_pre {
                visit_op(o, reached, queue, cut, in_cut);
            }
            while let Some(f) = queue.pop() {
                for &o in &rt.precondition_of[f] {
                    if pcf[o] == f {
                        visit_op(o, reached, queue, cut, in_cut);
                    }
                }
            }
            let m = cut.iter().map(|&o| costs[o]).fold(f64::INFINITY, f64::min);
            if !m.is_finite() || cut.is_empty() {
                // Cannot happen for a finite positive goal h_max; stop rather than loop.
                break;
            }
            h += m;
            // Lower the cut's costs, then repair h_max from the cut's operators.
            heap.clear();
            for &o in cut.iter() {
                costs[o] -= m;
                if costs[o] < 0.0 {
                    costs[o] = 0.0;
                }
                lower_adds(rt, o, pcf_cost[o] + costs[o], dist, heap);
            }
            while let Some(Reverse(top)) = heap.pop() {
                let (d, f) = parts(top);
                if d > dist[f] {
                    continue; // a stale entry: f fell further since
                }
                for &o in &rt.precondition_of[f] {
                    if pcf[o] != f || pcf_cost[o] <= d {
                        continue;
                    }
                    let old = pcf_cost[o];
                    (pcf[o], pcf_cost[o]) = choose(&rt.ops[o].pre, dist);
                    if pcf_cost[o] != old {
                        lower_adds(rt, o, pcf_cost[o] + costs[o], dist, heap);
                    }
                }
            }
        }
        Some(h)
    }
}

#[cfg(test)]
mod tests {
    //! The incremental LM-cut against the full rerun it replaced (kept here, unchanged, as
    //! the reference: a new h_max exploration from the state after every cut), on states
    //! of random walks in IPC-2002 instances and in static office problems, with the
    //! tasks' costs and with random ones.
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::{LMCUT_EPS, LmCut};
    use crate::heuristic::exploration::{Combine, Exploration, NONE, Until};
    use crate::heuristic::{Heuristic, HeuristicKind, RelaxedTask};
    use crate::task::{FactId, State, Task};

    /// LM-cut as it was before the incremental h_max, verbatim but for the signature.
    fn full_rerun(rt: &RelaxedTask, e: &mut Exploration, state: &State) -> Option<f64> {
        let n_ops = rt.ops.len();
        let mut costs: Vec<f64> = rt.ops.iter().map(|o| o.cost).collect();
        let achievers = &rt.achievers;
        let mut h = 0.0;
        let mut pcf = vec![NONE; n_ops];
        let mut in_goal_zone = vec![false; rt.num_facts];
        let mut reached = vec![false; rt.num_facts];
        let mut in_cut = vec![false; n_ops];
        e.set_state(rt, state);
        loop {
            e.run(rt, &costs, Combine::Max, Until::Exhausted);
            let goal_h = e.goal_value(rt, Combine::Max);
            if !goal_h.is_finite() {
                return None;
            }
            if goal_h <= LMCUT_EPS {
                break;
            }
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
                    pcf[i] = NONE - 1;
                }
            }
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
            for &f in &e.state_facts {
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

    /// A static office problem (the domain of `crates/task/tests/domains`): `k` of nine
    /// cubicles requested, places at seeded random points, distances Euclidean.
    fn office(seed: u64, k: usize) -> Task {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 10_000) as f64 / 100.0
        };
        let names: Vec<String> = std::iter::once("s".to_string())
            .chain((1..=9).map(|c| format!("c{c}")))
            .chain(std::iter::once("l".to_string()))
            .collect();
        let at: Vec<(f64, f64)> = names.iter().map(|_| (next(), next())).collect();
        let mut p = format!(
            "(define (problem office-lmcut) (:domain office-static)\n (:objects r - robot {} - region)\n (:init (robot_in r s) (lift l) (= (act-cost) 0)\n",
            names.join(" ")
        );
        for c in 1..=9 {
            let get = usize::from(c <= k);
            p += &format!("  (cubicle c{c}) (= (get c{c}) {get})\n");
        }
        for (a, pa) in names.iter().zip(&at) {
            for (b, pb) in names.iter().zip(&at) {
                let d = ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt();
                p += &format!("  (= (dist {a} {b}) {d:.3})\n");
            }
        }
        p += " )\n (:goal (and (reached l)";
        for c in 1..=k {
            p += &format!(" (collected c{c})");
        }
        p += "))\n (:metric minimize (act-cost)))\n";
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/domains");
        let domain_text = std::fs::read_to_string(dir.join("office_static.pddl")).unwrap();
        let domain = tmpnav_pddl::parse_domain(&domain_text, "office_static.pddl").unwrap();
        let problem = tmpnav_pddl::parse_problem(&p, "office-lmcut.pddl").unwrap();
        crate::ground::ground(&domain, &problem, None).unwrap()
    }

    /// The tasks and their walks' states.
    fn tasks_and_states() -> Vec<(String, Task, Vec<State>)> {
        let mut out = Vec::new();
        for (i, (dir, instance)) in [
            ("ipc-2002/satellite-numeric-automatic", "instance-4"),
            ("ipc-2002/rovers-numeric-automatic", "instance-4"),
            ("ipc-2002/depots-time-automatic", "instance-4"),
            ("ipc-2002/depots-numeric-automatic", "instance-5"),
            ("ipc-2002/zenotravel-numeric-automatic", "instance-5"),
            ("ipc-2002/driverlog-time-automatic", "instance-4"),
            ("ipc-2002/satellite-time-automatic", "instance-5"),
        ]
        .into_iter()
        .enumerate()
        {
            let task = crate::corpus_tasks::grounded(dir, instance);
            let states = crate::corpus_tasks::walk_states(&task, 0x5eed + i as u64, 8, 30);
            out.push((format!("{dir}/{instance}"), task, states));
        }
        for seed in 0..4 {
            let task = office(seed, 3 + 2 * seed as usize);
            let states = crate::corpus_tasks::walk_states(&task, 0x0ff1ce + seed, 8, 12);
            out.push((format!("office seed {seed}"), task, states));
        }
        out
    }

    /// `rt` with every operator's cost drawn from a few values with fractions (xorshift
    /// from `seed`), zero among them.
    fn random_costs(rt: &RelaxedTask, seed: u64) -> RelaxedTask {
        const VALUES: [f64; 8] = [0.0, 0.1, 0.25, 1.0, 1.7, 2.3, 3.0, 12.9];
        let mut rt = rt.clone();
        let mut x = seed | 1;
        for o in &mut rt.ops {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            o.cost = VALUES[(x % VALUES.len() as u64) as usize];
        }
        rt
    }

    #[test]
    fn incremental_lm_cut_equals_the_full_rerun() {
        let (mut compared, mut positive, mut dead) = (0, 0, 0);
        for (name, task, states) in tasks_and_states() {
            let costs = crate::costs::lower_bounds(&task, None).unwrap();
            let rt = HeuristicKind::LmCut.relax(&task, &costs);
            for (variant, rt) in [("costs", rt.clone()), ("random", random_costs(&rt, 77))] {
                let mut reference = Exploration::new(&rt);
                let mut lmcut = LmCut::new(rt.clone());
                for (i, state) in states.iter().enumerate() {
                    let want = full_rerun(&rt, &mut reference, state);
                    let got = lmcut.evaluate(state, None);
                    match (got, want) {
                        (Some(g), Some(w)) => assert!(
                            g.to_bits() == w.to_bits(),
                            "{name} ({variant}), state {i}: {g} against {w}"
                        ),
                        (None, None) => dead += 1,
                        _ => panic!("{name} ({variant}), state {i}: {got:?} against {want:?}"),
                    }
                    positive += usize::from(want.is_some_and(|w| w > 0.0));
                    compared += 1;
                }
            }
        }
        // Enough states, most with cuts to make (else the repair went untested).
        assert!(
            compared > 2000 && positive > 1500,
            "{compared} compared, {positive} positive, {dead} dead ends"
        );
    }
}
