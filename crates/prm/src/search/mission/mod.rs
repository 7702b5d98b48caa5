//! The mission search: one label search for a whole collect-then-deliver mission (visit
//! every target region, in any order, then end in a final region), instead of one search
//! per navigation action, with an optional collision budget for the whole mission.
//!
//! A *walk state* is (visited targets, node, arrival edge, leg start, g, Σ, risk). It
//! moves in two ways:
//! - over an edge `e`, to `e.to`, adding [`MotionCost::arrival`] with the belief there
//!   and, with a budget, the edge's collision-risk bound ([`crate::risk`], priced by
//!   [`Prepared::risk`], as the per-action searches price it);
//! - by *ending a leg* at an instantiation of a target region it has not visited (or of
//!   the final region once every target is visited), adding [`MotionCost::terminal`],
//!   allowed when trace(Σ) ≤ η there: the leg's goal test, as in the per-action searches.
//!   It then stays at its node, with its belief, for the next leg.
//!
//! **The collision budget** ([`MissionQuery::collision_budget`]) is per mission: the risk
//! bounds of every edge of every leg, summed, must not exceed it (the legs are driven one
//! after the other, so by Boole's inequality the sum bounds the chance of touching a wall
//! anywhere on the mission, as far as [`crate::risk`]'s model goes). A per-leg budget
//! would not bound the mission's chance, and a mission budget lets a safe leg leave room
//! to a hard one. Without a budget (∞) no risk is computed.
//!
//! # Apex–representative labels (A*pex, Zhang et al., ICAPS 2022)
//!
//! A label stands for a set of walk states at one node with one visited set, arrival edge
//! and leg start. It holds a *representative*, a real walk (what the search returns: its
//! cost `g_r`, covariance `Σ_r`, risk `ρ_r` and parent chain), and an *apex*, a lower
//! bound of every walk state it stands for: `g_A` (cost), `L` (covariance, Loewner order)
//! and `ρ_A`, a lower bound of their risks *priced with every covariance inflated by
//! `s = 1 + ε`* (`R_s` below: [`Prepared::risk_scaled`] with factor `s`). Write
//! `s = 1 + ε`. Every label keeps
//!
//! **(R)** `g_r ≤ s·g_A`, `Σ_r ⪯ s·L`, `ρ_r ≤ ρ_A`,
//!
//! and *covers* a walk state `u` (at its node, visited set and leg start) when
//! `g_A ≤ g_u`, `ρ_A ≤ R_s(u)`, `L ⪯ Σ_u`, and `L + T(e) ⪯ Σ_u + T_u(e)` after the turn
//! onto every outgoing edge `e` (`T` the label's turn noise, `T_u` u's; equal, and implied,
//! when both arrived over one edge). A new label is its own representative and apex
//! (`L = Σ_r`, `g_A = g_r`, `ρ_A = R_s` of its walk ≥ `ρ_r`).
//!
//! - **Extension.** A label moves as a walk state does; its representative moves along
//!   (an EKF propagation, its cost and its risk at factor 1) and its apex too: `L` is
//!   propagated with the representative's mean, `g_A` adds the arrival (or terminal) cost
//!   of `L`, `ρ_A` the edge's risk from `L` at factor `s`. (While a label's apex is its
//!   representative's own, the propagation is shared.)
//! - **Exact dominance (no ε)** prunes: a new label whose apex is dominated by a kept
//!   label's apex (`g`, `ρ` and the turn-aware covariance test of `dominance.rs`, at
//!   scale 1) is dropped; a kept label whose apex the new one's dominates is superseded.
//! - **Merging (ε > 0).** A new label `b` that survives is merged into a kept label `a`
//!   over the same arrival edge that has not been expanded: the apex becomes
//!   `(min(g_A,a, g_A,b), M, min(ρ_A,a, ρ_A,b))` with `M` a Loewner lower bound of `L_a`
//!   and `L_b` (`meet` (`labels.rs`)), and the representative `a`'s or `b`'s, whichever keeps (R)
//!   against that apex; if neither does, `b` is kept on its own. Only an unexpanded label
//!   is merged into, so no child was derived from its old apex.
//! - **Merging across arrivals** ([`MissionOptions::merge_across_arrivals`], off by
//!   default; needs the turn noises). A label may instead carry a *turned apex*: bounds
//!   `L_∅` (before any turn) and `L_e` for each outgoing edge `e` of its node (after the
//!   turn onto `e`); a plain apex `L` over arrival `α` stands for `L_∅ = L`,
//!   `L_e = L + T_α(e)`. A turned apex covers `u` when `g_A ≤ g_u`, `ρ_A ≤ R_s(u)`,
//!   `L_∅ ⪯ Σ_u` and `L_e ⪯ Σ_u + T_u(e)` for every `e`; (R) reads `Σ_r ⪯ s·L_∅` and
//!   `Σ_r + T_r(e) ⪯ s·L_e` (a plain apex's (R) implies these:
//!   `Σ_r + T ⪯ sL + T ⪯ s(L + T)`). Then `b` may merge into an unexpanded `a` at the same
//!   node, visited set and leg start *whatever their arrivals*: each bound of the merged
//!   apex is a `meet` (`labels.rs`) of the two apexes' bounds for that turn (before any turn, onto
//!   each `e`), kept if one representative keeps (R) against every one of them. Along
//!   edge `e` a turned apex propagates from `L_e` on the edge's own heading (so no turn
//!   is added); its child has a plain apex again. Turned apexes are kept out of the
//!   exact-dominance sets (whose marks are plain) and prune a new label whose (plain or
//!   turned) apex lies above theirs bound by bound.
//! - Labels are expanded in order of `g_A + h`, `h` the largest over the goals still ahead
//!   (unvisited targets and the final region) of the start-independent cost floor from the
//!   label's node to that goal ([`CostFloors`]; 0 for a goal the node is an instantiation
//!   of), admissible. A label whose representative's risk exceeds the budget is dropped.
//!   The search ends when a final-region end is popped (keyed by its `g_A`) and returns
//!   its representative.
//!
//! (This replaces an earlier ε-dominance, where a kept label pruned a new one within
//! `1 + ε` and the factors multiplied along the mission, `(1 + ε)^(h+k)`; at ε = 0 both
//! are the exact search. With a budget that rule had no bound at ε > 0 at all, as the risk
//! is not subhomogeneous in Σ.)
//!
//! **Theorem.** Let the observations be maximum likelihood (the caller's to ensure: with
//! sampled readings the mean depends on Σ and nothing is claimed), the costs non-negative,
//! non-decreasing in Σ and subhomogeneous (`c(αΣ) ≤ α·c(Σ)`, α ≥ 1; configuration 4's
//! traces are), and let the label cap not be reached. Let `C*` be the least cost of a
//! mission on the roadmap whose leg ends all have trace(Σ) ≤ η / s and whose risk priced
//! with every covariance inflated by `s` is within the budget, `R_s(w) ≤ B` (no condition
//! without a budget). Then the search returns a mission (if such a `w` exists) whose leg
//! ends have trace(Σ) ≤ η, whose risk (factor 1) is at most `B`, and whose cost is at most
//! `s·C*` — one factor `1 + ε` for the whole mission, whatever its length. With ε = 0:
//! the least-cost mission within η and the budget (up to the relative 1e-12 by which
//! [`loewner_le`] absorbs rounding, and the 1e-9 by which `meet` (`labels.rs`) lowers its result).
//!
//! *Proof.* (i) *Scaled monotonicity of one EKF step.* With maximum-likelihood readings the
//! means follow the nominal walk, so the covariance map of an edge is fixed: a turn
//! `X ↦ X + T`, predictions `X ↦ FXFᵀ + Q` and updates `X ↦ (X⁻¹ + J)⁻¹` (`Q, T, J ⪰ 0`).
//! Each is Loewner-monotone (`X ⪯ Y ⇒ FXFᵀ ⪯ FYFᵀ`; `X⁻¹ ⪰ Y⁻¹`). For `c ≥ 1` each maps
//! `cX` below `c·` its image of `X`: `F(cX)Fᵀ + Q ⪯ c(FXFᵀ + Q)` and `cX + T ⪯ c(X + T)`
//! as `(c − 1)Q ⪰ 0`, and `((cX)⁻¹ + J)⁻¹ ⪯ c(X⁻¹ + J)⁻¹` because
//! `X⁻¹/c + J ⪰ (X⁻¹ + J)/c` (singular X by continuity). So `X ⪯ cY` gives, step by
//! step, every later prior and posterior of X below c times Y's.
//! (ii) *Extension keeps (R) and covering.* Let label `a` keep (R) and cover `u`, and both
//! take edge `e`. Turned, `L + T ⪯ Σ_u + T_u` (for a turned apex `L_e ⪯ Σ_u + T_u`, and
//! below `L + T` read `L_e` and below `Σ_r + T` read `Σ_r + T_r(e) ⪯ s·L_e`: the map after
//! the turn does not depend on the arrival heading, [`Estimator::turn_noise`], so
//! propagating `L_e` on the edge's heading is that map), so by (i) (c = 1) the apex's new `L'` and
//! every step prior from it are below u's: `g_A' = g_A + c(L') ≤ g_u + c(Σ_u') = g_u'`,
//! and, the risk bound of a step being non-decreasing in the covariance it reads
//! ([`crate::risk`]), `ρ_A' = ρ_A + r_s(L; e) ≤ R_s(u) + r_s(u; e) = R_s(u')`.
//! The representative, `Σ_r + T ⪯ sL + T ⪯ s(L + T)`, so by (i) (c = s) its covariance
//! and step priors stay below s times the apex's: `Σ_r' ⪯ sL'`,
//! `g_r' = g_r + c(Σ_r') ≤ s·g_A + c(sL') ≤ s·g_A + s·c(L') = s·g_A'`, and each step's
//! risk, read at factor 1 from a prior below s times the apex's, is at most the apex's
//! step risk read at factor s (the same monotone bound of the same covariance or a larger
//! one): `ρ_r' ≤ ρ_A'`. A leg end (no turn, no risk, the terminal cost in place of the
//! arrival) likewise, and trace(Σ_r) ≤ s·trace(L) ≤ s·trace(Σ_u) ≤ η when u's end is
//! within η/s, so the representative may end the leg wherever u does.
//! (iii) *Pruning and merging keep covering.* A label whose apex is dominated exactly by
//! `a`'s apex covers nothing `a` does not: each of a's lower bounds is below its. A merged
//! apex is below both apexes (componentwise; `M ⪯ L_a, L_b`, and with one arrival edge
//! the turns are equal), so it covers what either covered, and the merge is made only when
//! the representative chosen keeps (R) against it. A dropped label's representative risk
//! exceeds B, so by (R) `ρ_A > B` and every state it covers has `R_s > B`; as risks only
//! grow along a walk, no continuation of those states is in the comparison class.
//! (iv) *A*.* Let `w` be a mission of cost `C*` in the class. The start label covers its
//! first state. By (ii)–(iii), at every moment before the search ends some label that is
//! alive and not yet expanded covers a prefix state of `w`: when the covering label is
//! expanded, its move along `w` creates a label covering the next prefix state (it is not
//! dropped for risk, by (iii), and may end the leg, by (ii)), which is kept, merged into a
//! kept label that then covers it, or pruned by a kept label that covers it — alive, or
//! superseded by one that covers it, and either not yet expanded or expanded, in which
//! case the same argument applies to its child along `w`; the final end of `w` is covered
//! by a final-region end. The covering label's key is `g_A + h ≤ g_u + h ≤ C*` (h
//! admissible for the rest of `w`). So the first final-region end popped has
//! `g_A ≤ C*`, and its representative, a real mission within η and B, costs
//! `g_r ≤ s·g_A ≤ s·C*`. ∎
//!
//! A reached label cap voids the bound (nothing is returned). This search is what the
//! task planner's A* over per-action Pareto alternatives computes for these missions,
//! without repeating a label search per task state. It is not yet reachable from
//! `tmpnav plan`, whose task planner drives one navigation action at a time.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use nalgebra::Vector3;
use tmpnav_ekf::{Belief, Estimator};

use super::dominance::{CandidateRisk, KeptSet, Rule, Turns};
use super::loewner::loewner_le;
use super::{CostFloors, Open, RegionAnswer, SearchStats, validate_slack};
use crate::{NodeId, PrmError, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

mod labels;
use labels::{Label, apex_below, merged, merged_across};

/// How many unexpanded labels over the same edge a new label is tried against for a
/// merge (the latest first).
const MERGE_SCAN: usize = 16;

/// A mission: where it starts, the regions it must visit, and where it ends.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionQuery {
    /// Start node.
    pub start: NodeId,
    /// Belief at the start node.
    pub belief: Belief,
    /// Bound η on trace(Σ) at every leg's end; `f64::INFINITY` for none.
    pub eta: f64,
    /// Regions to visit, in any order (at most 16, distinct).
    pub targets: Vec<usize>,
    /// The region the mission ends in, after every target.
    pub last: usize,
    /// Bound on the collision risk summed over the whole mission ([`crate::risk`], priced
    /// by [`Prepared::risk`]); `f64::INFINITY` for none (the risk is then not computed).
    pub collision_budget: f64,
}

/// Options of [`mission`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// Relative slack ε ≥ 0 of the apex merging (see the module docs for the bound it
    /// gives: one factor `1 + ε` for the whole mission).
    pub epsilon: f64,
    /// Stop once this many labels are created, checked before each expansion (one
    /// expansion may add its out-degree beyond it; [`SearchStats::cap_reached`]).
    pub label_cap: usize,
    /// The earlier rule instead of the apexes: a kept label prunes a new one when its cost
    /// and (turn-aware) covariance are within `1 + ε` of the new one's and its risk is no
    /// larger, no merging. Without a budget its bound is `(1 + ε)^(h+k)` (h edges, k leg
    /// ends; the factors multiply along the mission); with a budget at ε > 0 *nothing* is
    /// proven (a kept covariance up to `1 + ε` larger can take more risk later). Kept
    /// because on the office at d ≥ 1 it finishes where the apex search does not (the
    /// apexes merge only over one arrival edge, while this rule prunes across arrivals).
    pub per_pruning: bool,
    /// Merge apexes of labels that arrived at a node over different edges (the apex then
    /// keeps one covariance bound per outgoing turn; module docs), not only over the same
    /// edge. Needs the estimator's turn noises (maximum-likelihood readings); ignored
    /// without them, and under [`Self::per_pruning`]. Off by default: proven (module
    /// docs) and passing the oracles, but on the office (d = 0.5, c3 c6 then l, ε = 0.5,
    /// cap 100k labels) it made no fewer labels than same-edge merging (both hit the cap;
    /// 75.7k against 86.1k expansions) and took 64 s against 5.5 s.
    pub merge_across_arrivals: bool,
}

impl Default for MissionOptions {
    fn default() -> Self {
        Self {
            epsilon: 0.1,
            label_cap: 5_000_000,
            per_pruning: false,
            merge_across_arrivals: false,
        }
    }
}

/// The cheapest mission found.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionResult {
    /// Its motion cost (the sum of its legs' costs), or `None` when no feasible mission
    /// was found (none exists, or the label cap stopped the search first).
    pub cost: Option<f64>,
    /// Its summed collision-risk bound (0 when the query set no budget).
    pub risk: f64,
    /// Its legs in order, the final region's last: each a walk with its cost, goal,
    /// beliefs and risk, as the per-action searches answer.
    pub legs: Vec<RegionAnswer>,
    /// Counters.
    pub stats: SearchStats,
    /// New labels merged into a kept one (apex lowered) instead of being kept.
    pub merged: usize,
}

/// The search's mutable state, one value so that [`mission`]'s helpers take it whole.
struct State {
    labels: Vec<Label>,
    /// Per set (visited, node or arrival, leg start): the exact-dominance marks of the
    /// labels with a plain apex.
    kept: HashMap<(u32, usize, NodeId), KeptSet>,
    /// Per merge group: the labels that may still be merged into.
    mergeable: HashMap<(u32, usize, NodeId), Vec<usize>>,
    /// Per set: the labels with a turned apex (merged across arrivals), which the kept
    /// sets cannot hold; they prune new labels from here.
    turned: HashMap<(u32, usize, NodeId), Vec<usize>>,
    open: BinaryHeap<Reverse<Open>>,
    stats: SearchStats,
    merges: usize,
}

/// The cheapest mission on the roadmap (see the module docs for what is proven).
pub fn mission<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    query: &MissionQuery,
    options: &MissionOptions,
) -> Result<MissionResult, PrmError> {
    let clock = Instant::now();
    validate(roadmap, prepared, query, options)?;
    let scale = 1.0 + options.epsilon;
    let budget = query.collision_budget;
    let priced = budget.is_finite();
    let n = roadmap.nodes.len();
    // Per node: the target bits it is an instantiation of, and whether it ends the mission.
    let mut target_bits = vec![0u32; n];
    for (i, &r) in query.targets.iter().enumerate() {
        for &v in &roadmap.instances[r] {
            target_bits[v] |= 1 << i;
        }
    }
    let mut is_last = vec![false; n];
    for &v in &roadmap.instances[query.last] {
        is_last[v] = true;
    }
    let all = if query.targets.is_empty() {
        0
    } else {
        u32::MAX >> (32 - query.targets.len())
    };
    let by_start = cost.terminal_depends_on_start();
    let floors = CostFloors::new(roadmap, prepared, cost).with_turns(roadmap, prepared);
    let turns = Turns::at_start(&floors, roadmap, prepared, query.start, &query.belief);
    let cross_arrival = floors.turns.is_some();
    // Exact dominance between apexes: no slack on any component (the per-pruning rule:
    // ε on cost and covariance).
    let per_pruning = options.per_pruning;
    let apex_scale = if per_pruning { 1.0 } else { scale };
    let rule = Rule {
        scale: if per_pruning { scale } else { 1.0 },
        risk_allowance: 0.0,
        guard_trace: f64::INFINITY,
    };
    // The floor from node v to each goal still ahead (0 where v can end a leg in it).
    let heuristic = |visited: u32, v: NodeId| -> f64 {
        let targets = query
            .targets
            .iter()
            .enumerate()
            .filter(|&(i, _)| visited & (1 << i) == 0 && target_bits[v] & (1 << i) == 0)
            .map(|(_, &r)| floors.to_go[r][v]);
        let last = if is_last[v] {
            0.0
        } else {
            floors.to_go[query.last][v]
        };
        targets.fold(last, f64::max)
    };
    let start_key = roadmap.edges.len();
    let set_key = |l: &Label| {
        (
            l.visited,
            if cross_arrival { l.node } else { l.arrival },
            if by_start { l.leg_start } else { 0 },
        )
    };
    // Merges across arrivals need the turn noises (the apex becomes one bound per turn).
    let across = options.merge_across_arrivals && cross_arrival;
    let merge_key = |l: &Label| {
        (
            l.visited,
            if across { l.node } else { l.arrival },
            if by_start { l.leg_start } else { 0 },
        )
    };
    let degree = |l: &Label| roadmap.outgoing[l.node].len();

    let mut st = State {
        labels: Vec::new(),
        kept: HashMap::new(),
        mergeable: HashMap::new(),
        turned: HashMap::new(),
        open: BinaryHeap::new(),
        stats: SearchStats::default(),
        merges: 0,
    };

    // Offers the apex mark of label `id` to its set: `false` when a kept apex dominates
    // it exactly; else the kept labels it dominates exactly are superseded.
    let offer_mark = |id: usize, st: &mut State| {
        let mark = st.labels[id].mark(id);
        let risk = st.labels[id].apex_risk;
        let none: &dyn Fn() -> f64 = &|| risk;
        let State {
            labels,
            kept,
            stats,
            ..
        } = st;
        kept.entry(set_key(&labels[id])).or_default().offer(
            mark,
            &CandidateRisk::between(risk, risk, none),
            rule,
            &turns,
            |k| {
                if let Some(l) = labels.get_mut(k) {
                    l.alive = false;
                }
                stats.superseded += 1;
            },
        )
    };

    // Whether a turned apex (one bound per turn, kept out of the kept sets) at label
    // `id`'s set dominates its apex exactly (the latest MERGE_SCAN of them are tried).
    let turned_prunes = |id: usize, st: &State| {
        let c = &st.labels[id];
        st.turned.get(&set_key(c)).is_some_and(|ids| {
            ids.iter()
                .rev()
                .take(MERGE_SCAN)
                .any(|&k| k != id && apex_below(&st.labels[k], c, &turns, degree(c)))
        })
    };

    // Keeps `label` (and queues it) unless a kept apex dominates it exactly; merges it into
    // a kept unexpanded label of its merge group when (R) allows.
    let offer = |mut label: Label, st: &mut State| {
        let id = st.labels.len();
        if label.done {
            // A real mission of cost g: popped once g/s is at most every other key (the
            // theorem's step (iv) needs only g_r ≤ s·key, and g_r/s ≤ g_A by (R)).
            label.key = label.g / apex_scale;
            st.open.push(Reverse(Open(label.key, id)));
            st.labels.push(label);
            st.stats.labels += 1;
            return;
        }
        let h = heuristic(label.visited, label.node);
        let is_turned = label.turned.is_some();
        st.labels.push(label);
        if turned_prunes(id, st) || (!is_turned && !offer_mark(id, st)) {
            st.labels.pop();
            st.stats.dominated += 1;
            return;
        }
        if apex_scale > 1.0 {
            let key = merge_key(&st.labels[id]);
            let labels = &st.labels;
            let group = st.mergeable.entry(key).or_default();
            group.retain(|&k| labels[k].alive && !labels[k].expanded);
            // The most recent partners first, and at most MERGE_SCAN of them: merging is
            // optional (the bound holds with any subset of the merges), its scan is not free.
            let partner = group.iter().rev().take(MERGE_SCAN).find_map(|&k| {
                let (a, b) = (&labels[k], &labels[id]);
                let m = if a.arrival == b.arrival && a.turned.is_none() && b.turned.is_none() {
                    merged(a, b, scale)
                } else {
                    merged_across(a, b, scale, &turns, degree(a))
                };
                m.map(|m| (k, m))
            });
            if let Some((k, m)) = partner {
                // The new label's and the partner's old marks go; the merged apex is offered
                // (a turned one is kept out of the kept sets, and prunes from its own list).
                let set = st.kept.entry(set_key(&m)).or_default();
                set.remove(id);
                set.remove(k);
                st.labels.pop();
                let turned = m.turned.is_some();
                st.labels[k] = m;
                st.merges += 1;
                let keep = if turned {
                    let list = st.turned.entry(set_key(&st.labels[k])).or_default();
                    if !list.contains(&k) {
                        list.push(k);
                    }
                    true
                } else {
                    offer_mark(k, st)
                };
                if keep {
                    let key = st.labels[k].apex_g + h;
                    st.labels[k].key = key;
                    if key.is_finite() {
                        st.open.push(Reverse(Open(key, k)));
                    }
                } else {
                    st.labels[k].alive = false;
                    st.stats.dominated += 1;
                }
                return;
            }
            group.push(id);
        }
        if is_turned {
            st.turned
                .entry(set_key(&st.labels[id]))
                .or_default()
                .push(id);
        }
        let key = st.labels[id].apex_g + h;
        st.labels[id].key = key;
        if key.is_finite() {
            st.open.push(Reverse(Open(key, id)));
        }
        st.stats.labels += 1;
    };

    offer(
        Label {
            node: query.start,
            arrival: start_key,
            visited: 0,
            leg_start: query.start,
            g: 0.0,
            belief: query.belief,
            risk: 0.0,
            parent: usize::MAX,
            apex_g: 0.0,
            apex_cov: query.belief.cov,
            apex_risk: 0.0,
            turned: None,
            own_apex: true,
            done: false,
            alive: true,
            expanded: false,
            key: 0.0,
        },
        &mut st,
    );
    let start_pos = |v: NodeId| roadmap.nodes[v].position;
    let mut found = None;
    while let Some(Reverse(Open(key, id))) = st.open.pop() {
        let label = &st.labels[id];
        if label.key.to_bits() != key.to_bits() {
            continue; // stale: merged since, with a lower key
        }
        if label.done {
            found = Some(id);
            break;
        }
        if !label.alive || label.expanded {
            continue;
        }
        if st.stats.labels >= options.label_cap {
            st.stats.cap_reached = true;
            break;
        }
        st.stats.expansions += 1;
        st.labels[id].expanded = true;
        let parent = st.labels[id].clone();
        let (node, arrival, visited) = (parent.node, parent.arrival, parent.visited);
        let apex_belief = Belief {
            mean: parent.belief.mean,
            cov: parent.apex_cov,
        };
        // End a leg here (never at the start label: every leg drives at least one edge).
        if arrival != start_key && parent.belief.trace() <= query.eta {
            let (from, to) = (start_pos(parent.leg_start), start_pos(node));
            let terminal = cost.terminal(&from, &to, &parent.belief);
            let apex_terminal = if parent.own_apex {
                terminal
            } else {
                cost.terminal(&from, &to, &apex_belief)
            };
            let fresh = target_bits[node] & !visited;
            let end_here = |visited: u32, done: bool| Label {
                visited,
                leg_start: node,
                g: parent.g + terminal,
                parent: id,
                apex_g: parent.apex_g + apex_terminal,
                done,
                alive: true,
                expanded: false,
                ..parent.clone()
            };
            for i in 0..query.targets.len() {
                if fresh & (1 << i) != 0 {
                    offer(end_here(visited | (1 << i), false), &mut st);
                }
            }
            if visited == all && is_last[node] {
                offer(end_here(visited, true), &mut st);
            }
        }
        for (j, &e) in roadmap.outgoing[node].iter().enumerate() {
            let edge = &roadmap.edges[e];
            // A turned apex's bound after this edge's turn, met on the edge's own heading
            // (no turn is then applied): the map after the turn is the same from any
            // arrival heading.
            let apex_belief = match &parent.turned {
                Some(bounds) => Belief {
                    mean: Vector3::new(
                        parent.belief.mean.x,
                        parent.belief.mean.y,
                        edge.drive.heading,
                    ),
                    cov: bounds[j],
                },
                None => apex_belief,
            };
            let (risk, apex_risk) = if priced {
                let risk = parent.risk + prepared.risk(roadmap, &parent.belief, e);
                if risk > budget {
                    continue; // too risky: no continuation lowers the risk
                }
                let apex = if apex_scale == 1.0 && parent.own_apex {
                    risk
                } else {
                    parent.apex_risk + prepared.risk_scaled(roadmap, &apex_belief, e, apex_scale)
                };
                (risk, apex)
            } else {
                (0.0, 0.0)
            };
            let next = prepared.propagate(roadmap, &parent.belief, e);
            st.stats.propagations += 1;
            let g = parent.g + cost.arrival(edge.length(), &next);
            let (apex_g, apex_cov) = if parent.own_apex {
                (parent.apex_g + (g - parent.g), next.cov)
            } else {
                let low = prepared.propagate(roadmap, &apex_belief, e);
                st.stats.propagations += 1;
                let low = Belief {
                    mean: next.mean,
                    cov: low.cov,
                };
                (parent.apex_g + cost.arrival(edge.length(), &low), low.cov)
            };
            offer(
                Label {
                    node: edge.to,
                    arrival: e,
                    visited,
                    leg_start: parent.leg_start,
                    g,
                    belief: next,
                    risk,
                    parent: id,
                    apex_g,
                    apex_cov,
                    apex_risk,
                    turned: None,
                    own_apex: parent.own_apex,
                    done: false,
                    alive: true,
                    expanded: false,
                    key: 0.0,
                },
                &mut st,
            );
        }
    }
    let State {
        labels,
        mut stats,
        merges,
        ..
    } = st;
    stats.elapsed = clock.elapsed();
    let Some(end) = found else {
        return Ok(MissionResult {
            cost: None,
            risk: 0.0,
            legs: Vec::new(),
            stats,
            merged: merges,
        });
    };
    Ok(MissionResult {
        cost: Some(labels[end].g),
        risk: labels[end].risk,
        legs: legs_of(query, &labels, end),
        stats,
        merged: merges,
    })
}

/// The legs of the mission ending in label `end`: its chain of labels, split at the leg
/// ends (a leg end repeats its node and arrival with a higher g and another visited set).
fn legs_of(query: &MissionQuery, labels: &[Label], end: usize) -> Vec<RegionAnswer> {
    let mut chain = vec![end];
    while let Some(&last) = chain.last() {
        match labels[last].parent {
            usize::MAX => break,
            p => chain.push(p),
        }
    }
    chain.reverse();
    let region_of = |prev: &Label, next: &Label| {
        if next.done {
            query.last
        } else {
            let bit = (next.visited & !prev.visited).trailing_zeros() as usize;
            query.targets[bit]
        }
    };
    let mut legs = Vec::new();
    let mut leg_nodes = vec![labels[chain[0]].node];
    let mut leg_beliefs = vec![labels[chain[0]].belief];
    let (mut leg_g0, mut leg_risk0) = (0.0, 0.0);
    for pair in chain.windows(2) {
        let (prev, next) = (&labels[pair[0]], &labels[pair[1]]);
        let ended = next.node == prev.node
            && next.arrival == prev.arrival
            && next.g >= prev.g
            && (next.done || next.visited != prev.visited);
        if ended {
            let goal = next.node;
            legs.push(RegionAnswer {
                region: region_of(prev, next),
                goal,
                cost: next.g - leg_g0,
                goal_trace: next.belief.trace(),
                path: std::mem::replace(&mut leg_nodes, vec![goal]),
                beliefs: std::mem::replace(&mut leg_beliefs, vec![next.belief]),
                risk: next.risk - leg_risk0,
            });
            leg_g0 = next.g;
            leg_risk0 = next.risk;
        } else {
            leg_nodes.push(next.node);
            leg_beliefs.push(next.belief);
        }
    }
    legs
}

fn validate<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    query: &MissionQuery,
    options: &MissionOptions,
) -> Result<(), PrmError> {
    let invalid = |m: String| Err(PrmError::InvalidQuery(m));
    // The start node, the prepared edges and η, as every search checks them.
    super::validate(
        roadmap,
        prepared,
        &super::Query {
            start: query.start,
            belief: query.belief,
            eta: query.eta,
            targets: None,
            collision_budget: query.collision_budget,
        },
    )?;
    let belief = &query.belief;
    if !belief
        .mean
        .iter()
        .chain(belief.cov.iter())
        .all(|x| x.is_finite())
        || !loewner_le(&nalgebra::Matrix3::zeros(), &belief.cov, 0.0)
    {
        return invalid(
            "the start belief must have a finite mean and a finite positive semidefinite \
             covariance"
                .to_owned(),
        );
    }
    if query.targets.len() > 16 {
        return invalid(format!(
            "not supported: {} target regions (at most 16)",
            query.targets.len()
        ));
    }
    let regions = roadmap.instances.len();
    let mut goals = query.targets.clone();
    goals.push(query.last);
    for (i, &r) in goals.iter().enumerate() {
        if r >= regions {
            return invalid(format!("region {r} is not on the roadmap"));
        }
        if goals[..i].contains(&r) {
            return invalid(format!(
                "region `{}` is asked for twice",
                roadmap.region_names[r]
            ));
        }
        if roadmap.instances[r].is_empty() {
            return invalid(format!(
                "region `{}` has no instantiation",
                roadmap.region_names[r]
            ));
        }
    }
    // A node shared by two goals would allow a leg of no edge between them.
    for (i, &a) in goals.iter().enumerate() {
        for &b in &goals[i + 1..] {
            if roadmap.instances[a]
                .iter()
                .any(|v| roadmap.instances[b].contains(v))
            {
                return invalid(format!(
                    "not supported: regions `{}` and `{}` share an instantiation",
                    roadmap.region_names[a], roadmap.region_names[b]
                ));
            }
        }
    }
    validate_slack(options.epsilon, options.label_cap)?;
    Ok(())
}
