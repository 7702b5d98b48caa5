//! The mission search: one label search for a whole collect-then-deliver mission (visit
//! every target region, in any order, then end in a final region), instead of one search
//! per navigation action.
//!
//! A label is (visited targets, node, arrival edge, g, Σ). It moves in two ways:
//! - over an edge `e`, to `e.to`, adding [`MotionCost::arrival`] with the belief there;
//! - by *ending a leg* at an instantiation of a target region it has not visited (or of
//!   the final region once every target is visited), adding [`MotionCost::terminal`],
//!   allowed when trace(Σ) ≤ η there: the leg's goal test, as in the per-action searches.
//!   The label then stays at its node, with its belief, for the next leg.
//!
//! Labels are expanded in order of `g + h`, A* over labels, with `h` the largest over the
//! goals still ahead (unvisited targets and the final region) of the start-independent
//! cost floor from the label's node to that goal ([`CostFloors`]; 0 for a goal the node is
//! an instantiation of), an admissible bound; so the first final-region end popped is the
//! cheapest mission found. (A bound over the orders of the goals ahead, Held–Karp on the
//! floors between regions, was tried: 1–2 % fewer labels on the office, not kept; the
//! floors from Σ = 0 are what is weak.) Nothing else enters: a leg ending in a region that is neither
//! a target nor the final one (a detour through S, say) costs its terminal term and adds
//! a goal test, while continuing the walk through that region does neither, so such ends
//! never pay and are not generated.
//!
//! **Dominance.** The exact search's ([`super::dominance`], `exact.rs`): a new label `b`
//! is pruned by a kept label `a` with the same visited set at the same node (and the same
//! leg start, when the cost's terminal term depends on where a leg started,
//! [`MotionCost::terminal_depends_on_start`]) when `g_a ≤ (1 + ε)·g_b` and
//! `Σ_a + T_a(e) ⪯ (1 + ε)·(Σ_b + T_b(e))` after the turn onto every outgoing edge `e`
//! and `Σ_a ⪯ (1 + ε)·Σ_b` without one (for a leg that ends here); labels over the same
//! arrival edge compare covariances directly. Without additive turn noise
//! ([`tmpnav_ekf::Estimator::turn_noise`]) only labels over the same edge compare. A new
//! label that dominates a kept one exactly supersedes it.
//!
//! **Theorem.** With maximum-likelihood observations (the caller's to ensure, as for the
//! exact search: with sampled readings the mean depends on Σ and nothing is claimed) and
//! costs that are non-negative, non-decreasing in Σ and subhomogeneous
//! (`c(αΣ) ≤ α·c(Σ)`, α ≥ 1; configuration 4's traces are), and if the label cap is not
//! reached, the returned cost is at most `(1 + ε)^(h+k) · C*`, where `C*` is the least
//! cost of a mission of `h` edges and `k` legs before the last (one per target) whose leg
//! ends all have trace(Σ) ≤ η / (1 + ε)^(h+k). With ε = 0: the least-cost feasible
//! mission on the roadmap (up to the relative 1e-12 with which [`loewner_le`] absorbs
//! rounding). Collision risk is not priced: there is no collision budget.
//!
//! *Proof.* The argument of the exact search's bound (`exact.rs`, parts (i) and (ii))
//! carries over, with leg ends as moves whose cost (a terminal term) is monotone and
//! subhomogeneous in Σ like an arrival's: (i) one EKF step, and so a fixed sequence of
//! moves, keeps `Σ_a ⪯ s·Σ_b` (`s = 1 + ε`), and costs then differ by at most the factor
//! `s`; the same arrival edge makes the means and the turns equal (the transfer ends every
//! edge on its nominal end pose), and the same visited set the remaining goals equal.
//! (ii) Follow an optimal mission: each time the label representing its prefix is pruned,
//! the pruning label represents it within one more factor `s`, at most once per move
//! that creates a compared label (each edge, and each of the `k` leg ends before the last;
//! the final end is never compared); so a label representing the whole mission within
//! `s^(h+k)` is created, its leg ends feasible by the trace condition, and since `h`
//! is admissible A* pops a final end no costlier than it. A label superseded by an exact
//! dominator adds no factor. Labels are never reached through a zero-edge leg, since the
//! start label may not end a leg and [`mission`] refuses goals that share an
//! instantiation. ∎
//!
//! This search is what the task planner's A* over per-action Pareto alternatives computes
//! for these missions, without repeating a label search per task state: on the office at
//! d = 0.5 (config4, c3 and c6 then the lift) it ends in 0.4 s at ε = 0.5 and 7 s at
//! ε = 0.1 where the task search over alternatives finds no plan in 240 s (README). It is
//! not yet reachable from `tmpnav plan`, whose task planner drives one navigation action
//! at a time.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use tmpnav_ekf::{Belief, Estimator};

use super::dominance::{CandidateRisk, KeptSet, Mark, Rule, Turns};
use super::loewner::{Sym3, loewner_le};
use super::{CostFloors, Open, RegionAnswer, SearchStats, validate_slack};
use crate::{NodeId, PrmError, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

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
}

/// Options of [`mission`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// Relative pruning slack ε ≥ 0 (see the module docs for the bound it gives).
    pub epsilon: f64,
    /// Stop once this many labels are created, checked before each expansion (one
    /// expansion may add its out-degree beyond it; [`SearchStats::cap_reached`]).
    pub label_cap: usize,
}

impl Default for MissionOptions {
    fn default() -> Self {
        Self {
            epsilon: 0.1,
            label_cap: 5_000_000,
        }
    }
}

/// The cheapest mission found.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionResult {
    /// Its motion cost (the sum of its legs' costs), or `None` when no feasible mission
    /// was found (none exists, or the label cap stopped the search first).
    pub cost: Option<f64>,
    /// Its legs in order, the final region's last: each a walk with its cost, goal and
    /// beliefs, as the per-action searches answer.
    pub legs: Vec<RegionAnswer>,
    /// Counters.
    pub stats: SearchStats,
}

struct Label {
    node: NodeId,
    /// The edge it arrived over (the start label: the number of edges).
    arrival: usize,
    visited: u32,
    /// Where its current leg started.
    leg_start: NodeId,
    g: f64,
    belief: Belief,
    parent: usize,
    /// A final-region end: popping it ends the search.
    done: bool,
    /// Superseded by a dominating label: skipped when popped.
    alive: bool,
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
    let rule = Rule {
        scale,
        risk_allowance: 0.0,
        guard_trace: f64::INFINITY,
    };
    let no_risk = || 0.0;
    let no_risk: &dyn Fn() -> f64 = &no_risk;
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

    let mut labels: Vec<Label> = Vec::new();
    let mut kept: HashMap<(u32, usize, NodeId), KeptSet> = HashMap::new();
    let mut open: BinaryHeap<Reverse<Open>> = BinaryHeap::new();
    let mut stats = SearchStats::default();

    // Keeps `label` (and queues it) unless a kept one dominates it; drops the kept ones it
    // dominates exactly.
    let mut offer = |label: Label,
                     labels: &mut Vec<Label>,
                     open: &mut BinaryHeap<Reverse<Open>>,
                     stats: &mut SearchStats| {
        if !label.done {
            // With additive turns a label can dominate one that arrived over another edge,
            // so a set holds a node's labels; without, only labels over one edge compare.
            let key = (
                label.visited,
                if cross_arrival {
                    label.node
                } else {
                    label.arrival
                },
                if by_start { label.leg_start } else { 0 },
            );
            let id = labels.len();
            let cov = Sym3::upper(&label.belief.cov);
            let mark = Mark {
                g: label.g,
                risk: 0.0,
                cov,
                cov_amax: cov.amax(),
                arrival: label.arrival,
                id,
            };
            let fresh = kept.entry(key).or_default().offer(
                mark,
                &CandidateRisk::between(0.0, 0.0, no_risk),
                rule,
                &turns,
                |k| {
                    if let Some(l) = labels.get_mut(k) {
                        l.alive = false;
                    }
                    stats.superseded += 1;
                },
            );
            if !fresh {
                stats.dominated += 1;
                return;
            }

            let f = label.g + heuristic(label.visited, label.node);
            if f.is_finite() {
                open.push(Reverse(Open(f, id)));
            }
            labels.push(label);
        } else {
            let id = labels.len();
            open.push(Reverse(Open(label.g, id)));
            labels.push(label);
        }
        stats.labels += 1;
    };

    offer(
        Label {
            node: query.start,
            arrival: start_key,
            visited: 0,
            leg_start: query.start,
            g: 0.0,
            belief: query.belief,
            parent: usize::MAX,
            done: false,
            alive: true,
        },
        &mut labels,
        &mut open,
        &mut stats,
    );
    let start_pos = |v: NodeId| roadmap.nodes[v].position;
    let mut found = None;
    while let Some(Reverse(Open(_, id))) = open.pop() {
        let g = labels[id].g;
        if labels[id].done {
            found = Some(id);
            break;
        }
        if !labels[id].alive {
            continue;
        }
        if stats.labels >= options.label_cap {
            stats.cap_reached = true;
            break;
        }
        stats.expansions += 1;
        let (node, arrival, visited, leg_start, belief) = {
            let l = &labels[id];
            (l.node, l.arrival, l.visited, l.leg_start, l.belief)
        };
        // End a leg here (never at the start label: every leg drives at least one edge).
        if arrival != start_key && belief.trace() <= query.eta {
            let terminal = cost.terminal(&start_pos(leg_start), &start_pos(node), &belief);
            let fresh = target_bits[node] & !visited;
            let end_here = |visited: u32, done: bool| Label {
                node,
                arrival,
                visited,
                leg_start: node,
                g: g + terminal,
                belief,
                parent: id,
                done,
                alive: true,
            };
            for i in 0..query.targets.len() {
                if fresh & (1 << i) != 0 {
                    let label = end_here(visited | (1 << i), false);
                    offer(label, &mut labels, &mut open, &mut stats);
                }
            }
            if visited == all && is_last[node] {
                offer(end_here(visited, true), &mut labels, &mut open, &mut stats);
            }
        }
        for &e in &roadmap.outgoing[node] {
            let edge = &roadmap.edges[e];
            let next = prepared.propagate(roadmap, &belief, e);
            stats.propagations += 1;
            offer(
                Label {
                    node: edge.to,
                    arrival: e,
                    visited,
                    leg_start,
                    g: g + cost.arrival(edge.length(), &next),
                    belief: next,
                    parent: id,
                    done: false,
                    alive: true,
                },
                &mut labels,
                &mut open,
                &mut stats,
            );
        }
    }
    stats.elapsed = clock.elapsed();
    let Some(end) = found else {
        return Ok(MissionResult {
            cost: None,
            legs: Vec::new(),
            stats,
        });
    };
    Ok(MissionResult {
        cost: Some(labels[end].g),
        legs: legs_of(query, &labels, end),
        stats,
    })
}

/// The legs of the mission ending in label `end`: its chain of labels, split at the leg
/// ends (a leg end repeats its node with a higher g).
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
    let mut leg_g0 = 0.0;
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
                risk: 0.0,
            });
            leg_g0 = next.g;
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
            collision_budget: f64::INFINITY,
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
