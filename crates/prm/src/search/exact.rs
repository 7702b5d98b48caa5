//! The exact label-correcting search over (cost, Σ) labels, and its Pareto variant.
//!
//! # The error bound of `exact`
//!
//! A new label `b` is pruned by a kept label `a` at the same node when, with `s = 1 + ε`,
//! `g_a ≤ s·g_b` and `Σ_a + T_a(e) ⪯ s·(Σ_b + T_b(e))` for the turn noise `T(e)` onto every
//! outgoing edge `e` (and `Σ_a ⪯ s·Σ_b` for ending here; with the same arrival edge the
//! turns are equal and the last test implies the others, as `(s − 1)·T ⪰ 0`).
//!
//! The cheapest-walk search ([`exact_with`]) also drops a label once `(1 + ε)·(g + to_go)`
//! reaches the best cost found for every region it could still improve (`to_go` its cost
//! floor to go): a weighted-A* style cut, worth most where the floors are loose.
//!
//! **Theorem.** Let the costs be non-decreasing in Σ (Loewner order) and subhomogeneous,
//! `c(αΣ) ≤ α·c(Σ)` for α ≥ 1 (the traces and trace-plus-length of [`crate::cost`] are),
//! and the observations maximum-likelihood (means follow the nominal walk). If the label cap
//! is not reached, the returned cost of a region is at most `(1 + ε)^(h+1) · C*`, where `C*`
//! is the least cost of a walk of `h` edges to it whose goal trace is at most
//! `η / (1 + ε)^h`. With ε = 0: the least-cost feasible walk on the roadmap.
//!
//! *Proof.* (i) One EKF step keeps a scaled order: if `X ⪯ αY`, α ≥ 1, then the prediction
//! `FXFᵀ + Q ⪯ α(FYFᵀ + Q)` (as `Q ⪰ 0`), an additive turn likewise, and the update
//! `(X⁻¹ + J)⁻¹ ⪯ α(Y⁻¹ + J)⁻¹` with `J = HᵀR⁻¹H ⪰ 0`, because `X⁻¹ ⪰ Y⁻¹/α` gives
//! `X⁻¹ + J ⪰ (Y⁻¹ + J)/α` (singular Σ by continuity). So along any fixed walk every
//! covariance from `a` stays `⪯ s·` the one from `b`, each arrival and terminal cost from
//! `a` is at most `s·` the one from `b`, and the total is at most `s·` b's. (ii) Take the
//! optimal walk `w` and follow it: its first label is created; whenever the label that
//! represents the prefix of `w` is pruned, the pruning label represents it within one more
//! factor `s` (an exact supersede adds no factor; pruned labels are never pruned again);
//! extending the representative along the next edge of `w` creates a label unless it is
//! pruned there, at most once per edge. So some created label at the goal represents `w`
//! within `s^h`: its cost is at most `s^h·C*` and its goal trace at most `s^h·` w's, hence
//! at most η. (iii) A representative dropped by the limit test had `s·(g + to_go) ≥ limit`,
//! and `g + to_go` is at most its cost continued along `w`, itself at most `s^h·C*` by (i)
//! and (ii), so the limit (a found cost) was already at most `s^(h+1)·C*`. (The same holds
//! for a representative left in the queue when the search ends: its key `g + to_go` was at
//! least the largest limit over `s`.) ∎
//!
//! A reached label cap voids the bound (the answer is then the best found, never above
//! bfs, and [`SearchStats::cap_reached`] says so). With sampled observations the mean
//! depends on Σ through the Kalman gain, so (i) fails and no bound is claimed. With a
//! collision budget (below) the bound is proven for ε = 0 only, against walks whose risk is
//! at most the budget less `h` risk allowances ([`RISK_ALLOWANCE`] of the budget per pruning
//! along the walk): a kept label may be up to that much riskier than one it prunes, and the
//! risk bound is monotone but not subhomogeneous in Σ, so ε > 0 bounds nothing on the
//! risk side.
//!
//! # Collision budgets
//!
//! With a finite [`Query::collision_budget`] every search also sums the collision-risk
//! bound of each edge it drives ([`Prepared::risk`], [`crate::risk`]) and refuses walks
//! whose sum exceeds the budget (a region reached only by such walks is
//! [`RegionOutcome::TooRisky`], not infeasible); the exact search's labels carry the sum
//! and a label dominates another only if its risk is no larger too (the risk is monotone
//! in Σ, so this keeps the dominance sound).
//!
//! The exact search prices an edge first by an upper bound of its risk
//! ([`Prepared::risk_bounded`], a table lookup): when the bound keeps the walk within
//! the budget, the risk itself is computed only if a comparison the bounds cannot settle,
//! or keeping the label, needs it (`dominance::CandidateRisk`). Every decision is the one
//! the risk itself gives, so the labels are the same as with the risk computed per edge.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use tmpnav_ekf::{Belief, Estimator};

use super::dominance::{CandidateRisk, KeptSet, Mark, Rule, Turns, label_dominates};
use super::loewner::Sym3;
use super::{
    Board, CostFloors, Open, Query, RegionAnswer, RegionOutcome, SearchResult, SearchStats,
    better_outcome, bfs, drop_unreachable, outcomes, regions_of_nodes, validate, validate_slack,
};
use crate::{NodeId, PrmError, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

/// Options of [`exact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactOptions {
    /// Relative pruning slack ε ≥ 0: a kept label prunes a new one when it is no costlier
    /// than `(1 + ε)·` its cost and its covariance (after each turn) is `⪯ (1 + ε)·` the
    /// new one's. Zero is exact; the module docs prove the bound `(1 + ε)^(h+1)` for ε > 0.
    pub epsilon: f64,
    /// Stop after creating this many labels (reported in [`SearchStats::cap_reached`]).
    pub label_cap: usize,
}

/// The default ε of [`ExactOptions`]: far below any difference that matters (a returned
/// cost is within a factor `(1 + 1e-9)^(h+1)` of the optimum), yet it ends the ever smaller
/// improvements of going round a loop once more, which with ε = 0 can keep a search for a
/// target with no walk within η creating labels for minutes on a ten-node roadmap.
pub const DEFAULT_EPSILON: f64 = 1e-9;

/// With a collision budget, the exact search looks for a walk within it to a region whose
/// breadth-first walk is too risky only up to this multiple of that walk's cost (see
/// [`exact_with`]); a region with none is then reported [`RegionOutcome::TooRisky`].
pub const RISKY_CEILING: f64 = 2.0;

/// The share of the collision budget by which a kept label's risk may exceed a new one's
/// and still dominate it in the exact search (see [`exact_with`]).
pub const RISK_ALLOWANCE: f64 = 0.05;

impl Default for ExactOptions {
    fn default() -> Self {
        Self {
            epsilon: DEFAULT_EPSILON,
            label_cap: 2_000_000,
        }
    }
}

struct Label {
    node: NodeId,
    /// The edge it arrived over (the start label: the number of edges).
    arrival: usize,
    g: f64,
    belief: Belief,
    /// The summed collision risk of the walk so far (0 when the query has no budget).
    risk: f64,
    /// The number of edges of its walk, counted up to the history floors' top level
    /// ([`CostFloors::with_history`]), which is what those floors need.
    edges: usize,
    parent: usize,
    alive: bool,
}

impl Label {
    fn mark(&self, id: usize) -> Mark {
        let cov = Sym3::upper(&self.belief.cov);
        Mark {
            g: self.g,
            risk: self.risk,
            cov,
            cov_amax: cov.amax(),
            arrival: self.arrival,
            id,
        }
    }
}

/// The exact label-correcting search (see the module docs). Computes the cost floors
/// first; callers that search one roadmap many times compute them once and call
/// [`exact_with`].
pub fn exact<E: Estimator + Sync>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    query: &Query,
    options: &ExactOptions,
) -> Result<SearchResult, PrmError> {
    let floors = CostFloors::new(roadmap, prepared, cost)
        .with_turns(roadmap, prepared)
        .with_history(roadmap, prepared, cost, crate::roadmap::default_threads());
    exact_with(roadmap, prepared, cost, &floors, query, options)
}

/// [`exact`] with cost floors computed beforehand by [`CostFloors::new`] for the same
/// roadmap, estimator and cost.
pub fn exact_with<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    floors: &CostFloors,
    query: &Query,
    options: &ExactOptions,
) -> Result<SearchResult, PrmError> {
    let clock = Instant::now();
    let run = label_search(
        roadmap,
        prepared,
        cost,
        floors,
        query,
        options,
        Goal::Cheapest,
    )?;
    let outcomes = run.cheapest_outcomes();
    let mut stats = run.stats;
    stats.elapsed = clock.elapsed();
    Ok(SearchResult { outcomes, stats })
}

/// How costly a walk a Pareto front keeps ([`pareto_with`]): at most `absolute`, and at
/// most `relative` times the cheapest feasible walk to its region. The cheapest walk is
/// found by the same search (its limit falls as cheaper walks are found), so a relative
/// ceiling costs no search of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontCeiling {
    /// The factor over the region's cheapest walk, ≥ 1 (∞: no relative bound).
    pub relative: f64,
    /// The cost bound, ≥ 0 (∞: none).
    pub absolute: f64,
}

impl FrontCeiling {
    /// Walks of cost at most `cost`.
    pub fn absolute(cost: f64) -> Self {
        Self {
            relative: f64::INFINITY,
            absolute: cost,
        }
    }
}

/// The non-dominated feasible walks to each wanted region ([`pareto_with`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ParetoResult {
    /// Per region, every feasible walk found with cost at most the ceiling that no other
    /// dominates, cheapest first (ties: by goal node, then in the order found). Empty for
    /// a region not asked for or with none; [`Self::outcomes`] then says why.
    pub fronts: Vec<Vec<RegionAnswer>>,
    /// Per region, the cheapest answer (as [`exact_with`] reports it: never above bfs),
    /// or why there is none.
    pub outcomes: Vec<RegionOutcome>,
    /// Whether the fronts hold every non-dominated walk: no label was dropped for costing
    /// more than the ceiling and the label cap was not reached. With ε > 0 the fronts are
    /// then an ε-cover (see [`pareto_with`]).
    pub complete: bool,
    /// Counters.
    pub stats: SearchStats,
}

/// Every feasible walk from the query's belief to each wanted region whose cost is at
/// most the `ceiling` ([`FrontCeiling`]: absolute, and relative to the region's cheapest
/// walk) and which no other walk dominates, for the task planner's alternatives.
///
/// Walk `a` *dominates* walk `b` when both end at the same node, `a` costs no more, and
/// `Σ_a + T_a(e) ⪯ Σ_b + T_b(e)` after the turn onto every outgoing edge `e` of that node
/// and `Σ_a ⪯ Σ_b` without one (the relation the label search keeps its labels under,
/// with the walk's whole cost, terminal cost included, in place of `g`): every
/// continuation from `a` is then feasible when it is from `b` and costs no more (module
/// docs, part (i) of the proof). The search is [`exact_with`]'s, with the region's limit
/// the ceiling instead of the best cost found, so labels costlier than the cheapest walk
/// are kept when their covariance is smaller. The relative part is applied to the best
/// cost found so far (and, at the end, to the cheapest answer reported): a label it drops
/// is dropped by the final relative ceiling too, since the best cost only falls.
///
/// **What is proven.** With ε = 0, no collision budget and [`ParetoResult::complete`],
/// every feasible walk of cost at most the ceiling to a region is dominated by a walk of
/// that region's front (the label search prunes only by exact dominance, and a pruned
/// label's continuations are dominated by the pruning label's; part (ii) of the proof).
/// With ε > 0 the domination holds within `(1 + ε)^h` in cost and covariance for a walk
/// of `h` edges. The bfs walk of each region is added when no front walk dominates it, so
/// the cheapest front walk is never above bfs.
pub fn pareto_with<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    floors: &CostFloors,
    query: &Query,
    options: &ExactOptions,
    ceiling: FrontCeiling,
) -> Result<ParetoResult, PrmError> {
    let clock = Instant::now();
    if ceiling.absolute.is_nan() || ceiling.absolute < 0.0 {
        return Err(PrmError::InvalidQuery(format!(
            "the ceiling of a Pareto search must be >= 0 (got {})",
            ceiling.absolute
        )));
    }
    if ceiling.relative.is_nan() || ceiling.relative < 1.0 {
        return Err(PrmError::InvalidQuery(format!(
            "the relative ceiling of a Pareto search must be >= 1 (got {})",
            ceiling.relative
        )));
    }
    let run = label_search(
        roadmap,
        prepared,
        cost,
        floors,
        query,
        options,
        Goal::Pareto {
            ceiling: ceiling.absolute,
            relative: ceiling.relative,
        },
    )?;
    let outcomes = run.cheapest_outcomes();
    // Per region, the most a front walk may cost: the absolute ceiling, and the relative
    // one over the cheapest answer (never above bfs). Ties at it are kept.
    let limit_of = |r: usize| {
        let relative = match outcomes[r].answer() {
            Some(a) if ceiling.relative.is_finite() => ceiling.relative * a.cost,
            _ => f64::INFINITY,
        };
        let limit = relative.min(ceiling.absolute);
        limit + 1e-12 * (1.0 + limit.abs())
    };
    let start_pos = roadmap.nodes[query.start].position;
    let budget = query.collision_budget;
    let mut fronts = vec![Vec::new(); roadmap.instances.len()];
    for (r, front) in fronts.iter_mut().enumerate() {
        if !run.board.wanted[r] {
            continue;
        }
        let limit = limit_of(r);
        // Candidates per goal node: the kept labels there that meet η, the budget and the
        // ceiling, with the whole walk's cost.
        let mut candidates: Vec<(f64, usize)> = Vec::new();
        for &v in &roadmap.instances[r] {
            let position = roadmap.nodes[v].position;
            let here: Vec<(f64, usize)> = run.kept[v]
                .marks()
                .iter()
                .map(|k| k.id)
                .map(|l| {
                    let label = &run.labels[l];
                    (
                        label.g + cost.terminal(&start_pos, &position, &label.belief),
                        l,
                    )
                })
                .filter(|&(total, l)| {
                    let label = &run.labels[l];
                    label.belief.trace() <= query.eta && label.risk <= budget && total <= limit
                })
                .collect();
            // Keep those no other candidate at the node dominates (whole cost in place of
            // g; a tie in both keeps the first).
            for (i, &(total, l)) in here.iter().enumerate() {
                let beaten = here.iter().enumerate().any(|(j, &(other_total, k))| {
                    j != i
                        && walk_dominates(&run, (other_total, k), (total, l))
                        && !(j > i && walk_dominates(&run, (total, l), (other_total, k)))
                });
                if !beaten {
                    candidates.push((total, l));
                }
            }
        }
        candidates.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(run.labels[a.1].node.cmp(&run.labels[b.1].node))
                .then(a.1.cmp(&b.1))
        });
        *front = candidates
            .into_iter()
            .map(|(total, l)| run.answer(r, total, l))
            .collect();
    }
    for (r, seeded) in run.seed.outcomes.iter().enumerate() {
        // The breadth-first walk joins the front unless a front walk at its node is no
        // costlier with a covariance no larger (same arrival heading or not: compared
        // directly, which only keeps more).
        if let RegionOutcome::Feasible(a) = seeded {
            let covered = fronts[r].iter().any(|f| {
                super::walk_covers(
                    (f.goal, f.cost, f.beliefs.last()),
                    (a.goal, a.cost, a.beliefs.last()),
                )
            });
            if !covered && a.cost <= limit_of(r) && run.board.wanted[r] {
                let at = fronts[r].partition_point(|f| f.cost <= a.cost);
                fronts[r].insert(at, a.clone());
            }
        }
    }
    let mut stats = run.stats;
    stats.elapsed = clock.elapsed();
    Ok(ParetoResult {
        fronts,
        outcomes,
        complete: !run.cut && !stats.cap_reached,
        stats,
    })
}

/// Whether the walk ending in label `a` (with whole cost `total_a`) dominates the one
/// ending in `b` at the same node: [`label_dominates`] with the whole costs.
fn walk_dominates(
    run: &LabelRun<'_>,
    (total_a, a): (f64, usize),
    (total_b, b): (f64, usize),
) -> bool {
    let (la, lb) = (&run.labels[a], &run.labels[b]);
    if total_a > total_b {
        return false;
    }
    // The whole costs were compared; the labels' g must not decide again.
    let without_g = |label: &Label, id: usize| Mark {
        g: 0.0,
        ..label.mark(id)
    };
    label_dominates(
        &without_g(la, a),
        &without_g(lb, b),
        run.turns.of(la.arrival),
        run.turns.of(lb.arrival),
        (1.0, 0.0),
    )
}

/// What the label search is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Goal {
    /// The least-cost feasible walk per region: a region's limit is the best cost found
    /// (and the breadth-first cost, slightly raised).
    Cheapest,
    /// Every non-dominated feasible walk of cost at most `ceiling`: a region's limit is
    /// the ceiling.
    Pareto {
        /// The most a returned walk may cost.
        ceiling: f64,
        /// And at most this many times the region's cheapest walk.
        relative: f64,
    },
}

/// A finished label search: every label created, the kept ones per node, the board of
/// best answers, the breadth-first seed and the counters.
struct LabelRun<'f> {
    labels: Vec<Label>,
    kept: Vec<KeptSet>,
    board: Board<'f>,
    seed: SearchResult,
    turns: Turns<'f>,
    stats: SearchStats,
    /// Whether a label that could still reach a wanted region was dropped because it
    /// could not come in under the region's limit.
    cut: bool,
}

impl LabelRun<'_> {
    /// Per region, the cheapest answer, never above the paper's search: with ε > 0, the
    /// risk allowance or a reached cap the labels may have lost the breadth-first walk,
    /// whose answer then stands; and walks over the budget are never labelled, so a region
    /// reached only by them shows no risk here while the breadth-first seed saw one.
    fn cheapest_outcomes(&self) -> Vec<RegionOutcome> {
        outcomes(&self.board, |region, cost, label| {
            self.answer(region, cost, label)
        })
        .into_iter()
        .zip(&self.seed.outcomes)
        .map(|(mine, seeded)| better_outcome(mine, seeded.clone()))
        .collect()
    }

    /// The walk ending in `label`, as the answer for `region` at `cost`.
    fn answer(&self, region: usize, cost: f64, label: usize) -> RegionAnswer {
        let mut chain = vec![label];
        while let Some(&last) = chain.last() {
            let p = self.labels[last].parent;
            if p == usize::MAX {
                break;
            }
            chain.push(p);
        }
        chain.reverse();
        RegionAnswer {
            region,
            goal: self.labels[label].node,
            cost,
            goal_trace: self.labels[label].belief.trace(),
            path: chain.iter().map(|&l| self.labels[l].node).collect(),
            beliefs: chain.iter().map(|&l| self.labels[l].belief).collect(),
            risk: self.labels[label].risk,
        }
    }
}

/// The label-correcting search behind [`exact_with`] and [`pareto_with`].
fn label_search<'f, E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    floors: &'f CostFloors,
    query: &Query,
    options: &ExactOptions,
    goal: Goal,
) -> Result<LabelRun<'f>, PrmError> {
    if floors.to_go.len() != roadmap.instances.len()
        || floors
            .to_go
            .first()
            .is_some_and(|row| row.len() != roadmap.nodes.len())
    {
        return Err(PrmError::InvalidQuery(
            "cost floors were computed for another roadmap".to_owned(),
        ));
    }
    validate_slack(options.epsilon, options.label_cap)?;
    let scale = 1.0 + options.epsilon;
    let mut wanted = validate(roadmap, prepared, query)?;
    drop_unreachable(roadmap, query.start, &mut wanted);
    let regions_of = regions_of_nodes(roadmap, &wanted);
    let start_pos = roadmap.nodes[query.start].position;
    let mut board = Board::new(wanted.clone()).with_floors(roadmap, query.start, cost);
    // The paper's search gives an achievable cost per region at the price of one
    // propagation per node; with it, and with costs to go, most labels are never created.
    let seed = bfs(roadmap, prepared, cost, query)?;
    // For a region whose breadth-first walk meets η but not the collision budget, the cost
    // of the unconstrained one: without a bound nothing would stop the search for a walk
    // within the budget, which then runs into the label cap (seconds per search); so one
    // is looked for only up to RISKY_CEILING times that cost.
    let risky_bound = |r: usize| -> Result<Option<f64>, PrmError> {
        let free = Query {
            collision_budget: f64::INFINITY,
            targets: Some(vec![r]),
            ..query.clone()
        };
        Ok(bfs(roadmap, prepared, cost, &free)?.outcomes[r]
            .answer()
            .map(|a| RISKY_CEILING * a.cost))
    };
    match goal {
        Goal::Pareto { ceiling, relative } => {
            board.pareto = true;
            board.relative = relative;
            for (r, outcome) in seed.outcomes.iter().enumerate() {
                // The breadth-first walk is achievable, so the cheapest costs no more and
                // the relative ceiling is at most `relative` times it.
                let cheapest_bound = match outcome {
                    RegionOutcome::Feasible(a) => Some(a.cost),
                    RegionOutcome::TooRisky { .. } => risky_bound(r)?,
                    _ => None,
                };
                let bound = match cheapest_bound {
                    Some(c) if relative.is_finite() => ceiling.min(relative * c),
                    _ => ceiling,
                };
                // Ties at the ceiling are wanted (`limit` is compared with `<`).
                board.ceiling[r] = bound + 1e-12 * (1.0 + bound.abs());
            }
        }
        Goal::Cheapest => {
            // Proof part (iii): a label whose (1 + ε)-fold lower bound reaches the best
            // cost found cannot bring it below 1/(1 + ε) of that cost.
            board.slack = scale;
            for (r, outcome) in seed.outcomes.iter().enumerate() {
                if let Some(a) = outcome.answer() {
                    board.ceiling[r] = a.cost + 1e-9 * (1.0 + a.cost.abs());
                } else if let RegionOutcome::TooRisky { .. } = outcome
                    && let Some(bound) = risky_bound(r)?
                {
                    board.ceiling[r] = bound + 1e-9 * (1.0 + bound.abs());
                }
            }
        }
    }
    board.floors = Some(floors);
    let mut stats = SearchStats {
        propagations: seed.stats.propagations,
        ..SearchStats::default()
    };
    // Risks that differ by less than this do not keep two labels apart (without it,
    // labels whose risks differ in the fifth digit are incomparable and the search
    // creates ten times as many): a kept label then dominates a new one whose risk is up
    // to 5 % of the budget lower, so the search can miss a walk that meets the budget
    // only by that margin. Every walk it returns is within the budget.
    let risk_allowance = if query.collision_budget.is_finite() {
        RISK_ALLOWANCE * query.collision_budget
    } else {
        0.0
    };
    let start_key = roadmap.edges.len();
    let turns = Turns::at_start(floors, roadmap, prepared, query.start, &query.belief);
    let mut cut = false;
    // Kept labels per node, whatever edge they arrived over: with additive turns
    // (`floors.turns`) a label can dominate one that arrived over another edge; without,
    // only labels over the same edge compare.
    let mut kept: Vec<KeptSet> = vec![KeptSet::default(); roadmap.nodes.len()];
    let mut labels = vec![Label {
        node: query.start,
        arrival: start_key,
        g: 0.0,
        belief: query.belief,
        risk: 0.0,
        edges: 0,
        parent: usize::MAX,
        alive: true,
    }];
    kept[query.start].push(labels[0].mark(0));
    for &r in &regions_of[query.start] {
        let total = cost.terminal(&start_pos, &start_pos, &query.belief);
        board.offer(r, (total, query.belief.trace(), 0.0), query, 0);
    }
    // Labels are expanded in order of g + (least cost to go to any wanted region), A*
    // fashion, so that every region gets an answer (and a tighter limit) early. Once the
    // least such key reaches the largest limit, no open label can improve any region.
    let least_to_go: Vec<f64> = (0..roadmap.nodes.len())
        .map(|v| {
            (0..board.best.len())
                .filter(|&r| board.wanted[r])
                .map(|r| floors.to_go_after(r, v, start_key, 0) + board.terminal_floor[r])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    // The same per (walk length, arrival edge) with the history floors.
    let top_level = floors.history.as_ref().map_or(0, |h| h.levels());
    let least_after: Vec<Vec<f64>> = (1..=top_level)
        .map(|level| {
            (0..roadmap.edges.len())
                .map(|e| {
                    (0..board.best.len())
                        .filter(|&r| board.wanted[r])
                        .map(|r| {
                            floors.to_go_after(r, roadmap.edges[e].to, e, level)
                                + board.terminal_floor[r]
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .collect()
        })
        .collect();
    let least = |v: NodeId, arrival: usize, edges: usize| {
        if edges >= 1 && top_level >= 1 {
            least_after[edges.min(top_level) - 1][arrival]
        } else {
            least_to_go[v]
        }
    };
    let key = |g: f64, v: NodeId, arrival: usize, edges: usize| {
        let to_go = least(v, arrival, edges);
        if to_go.is_finite() { g + to_go } else { g }
    };
    let mut open = BinaryHeap::from([Reverse(Open(key(0.0, query.start, start_key, 0), 0))]);
    'search: while let Some(Reverse(Open(f, id))) = open.pop() {
        if !labels[id].alive {
            continue;
        }
        let g = labels[id].g;
        let largest_limit = (0..board.best.len())
            .filter(|&r| board.wanted[r])
            .map(|r| board.limit(r))
            .fold(f64::NEG_INFINITY, f64::max);
        // Keys only grow from here (the floors are consistent), so no open label can
        // improve any region once the least key reaches the largest limit. (Whether this
        // label's g could help is decided per region by `useful_after`: regions have
        // different terminal floors, so no test on g alone may end the search.)
        if f * board.slack >= largest_limit {
            cut |= largest_limit.is_finite();
            break;
        }
        let (here, arrived, edges) = (labels[id].node, labels[id].arrival, labels[id].edges);
        if !board.useful_after(g, here, arrived, edges) {
            cut |= least(here, arrived, edges).is_finite();
            continue;
        }
        let child_edges = (edges + 1).min(top_level.max(1));
        stats.expansions += 1;
        let (u, bu) = (labels[id].node, labels[id].belief);
        for &e in &roadmap.outgoing[u] {
            let edge = &roadmap.edges[e];
            // The walk's risk with this edge, known to lie in [lower, upper]: an upper
            // bound of the edge's (a table lookup) settles the budget for most edges, and
            // most candidates are pruned with no more than the bounds (see
            // `dominance::CandidateRisk`); the value is computed only when needed.
            let parent_risk = labels[id].risk;
            let priced = query.collision_budget.is_finite().then(|| {
                prepared.risk_bounded(roadmap, &bu, e, |bound| {
                    parent_risk + bound <= query.collision_budget
                })
            });
            let exact_risk = || priced.as_ref().map_or(0.0, |p| parent_risk + p.exact());
            let (lower, upper) = match &priced {
                None => (0.0, 0.0),
                Some(p) => {
                    let upper = parent_risk + p.bound;
                    if upper > query.collision_budget {
                        let risk = exact_risk();
                        if risk > query.collision_budget {
                            continue; // too risky: no continuation can lower the risk
                        }
                        (risk, risk)
                    } else {
                        (parent_risk, upper)
                    }
                }
            };
            let bv = prepared.propagate(roadmap, &bu, e);
            stats.propagations += 1;
            let gv = g + cost.arrival(edge.length(), &bv);
            let improves_here = regions_of[edge.to].iter().any(|&r| {
                gv + cost.terminal(&start_pos, &roadmap.nodes[edge.to].position, &bv)
                    < board.limit(r)
            });
            if !improves_here && !board.useful_after(gv, edge.to, e, child_edges) {
                cut |= least(edge.to, e, child_edges).is_finite();
                continue;
            }
            let candidate = Label {
                node: edge.to,
                arrival: e,
                g: gv,
                belief: bv,
                risk: lower,
                edges: child_edges,
                parent: id,
                alive: true,
            };
            let nid = labels.len();
            let mark = candidate.mark(nid);
            // At an instantiation, a kept label over η does not ε-prune a candidate within
            // it: the candidate's walk may end here, feasibly, and its representative
            // would not (the ε-bound's η caveat, closed where it costs least).
            let ends_here = !regions_of[edge.to].is_empty() && bv.trace() <= query.eta;
            let rule = Rule {
                scale,
                risk_allowance,
                guard_trace: if ends_here && scale > 1.0 {
                    query.eta
                } else {
                    f64::INFINITY
                },
            };
            let exact_risk: &dyn Fn() -> f64 = &exact_risk;
            let risk = CandidateRisk::between(lower, upper, exact_risk);
            let fresh = kept[edge.to].offer(mark, &risk, rule, &turns, |id| {
                labels[id].alive = false;
                stats.superseded += 1;
            });
            if !fresh {
                stats.dominated += 1;
                continue;
            }
            let risk = if lower == upper { lower } else { risk.get() };
            labels.push(Label { risk, ..candidate });
            for &r in &regions_of[edge.to] {
                let total = gv + cost.terminal(&start_pos, &roadmap.nodes[edge.to].position, &bv);
                board.offer(r, (total, bv.trace(), risk), query, nid);
            }
            open.push(Reverse(Open(key(gv, edge.to, e, child_edges), nid)));
            if labels.len() >= options.label_cap {
                stats.cap_reached = true;
                break 'search;
            }
        }
    }
    stats.labels = labels.len();
    Ok(LabelRun {
        labels,
        kept,
        board,
        seed,
        turns,
        stats,
        cut,
    })
}
