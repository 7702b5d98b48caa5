//! Searches from a start belief to every instantiation of every region at once.
//!
//! * [`bfs`]: the paper's motion search (Thomas et al. §4, Algorithm 1 lines 8–14), kept
//!   as the baseline. A first-in first-out breadth-first search from the start node; each
//!   node keeps the belief (and the path) of the *first* time it is reached, propagated
//!   along the edge from the node that reached it; nodes are expanded in FIFO order and
//!   their outgoing edges in order of length. The paper runs one BFS per instantiation;
//!   a FIFO BFS builds the same tree whatever its goal (the goal only decides when it
//!   stops), so one BFS over the whole roadmap gives every instantiation the path the
//!   paper's per-instantiation search would return. Each region then takes its least-cost
//!   feasible instantiation. The tree depends on the roadmap alone ([`BfsTree`]), so a
//!   caller searching from one node with many beliefs builds it once, and beliefs are
//!   propagated only along its paths to the instantiations.
//! * [`exact`]: label-correcting search over (cost, Σ) labels. The state at a node is its
//!   covariance *and* its heading (the turn onto the next edge costs noise that depends on
//!   it). A new label is discarded when a kept label at the node ε-dominates it (below);
//!   a kept label is removed when a new one dominates it exactly. Labels over the same
//!   edge compare covariances directly; when they arrived over different edges and the
//!   estimator gives the turn as additive noise ([`Estimator::turn_noise`]), they compare
//!   after the turn onto every outgoing edge, which is then the whole difference their
//!   headings make. Pruning: a lower bound of the cost to go per (region, node) comes from
//!   propagating Σ = 0 over each edge (monotone Riccati map) and a Dijkstra on the
//!   reversed roadmap ([`CostFloors`], independent of the start, so computed once per
//!   roadmap and cost by callers of [`exact_with`]); tighter ones per (arrival edge,
//!   number of edges so far) bound the covariance a walk carries into each edge
//!   ([`CostFloors::with_history`], `history.rs`); a label that cannot beat any region's
//!   limit is dropped. Labels are expanded in order of g + least cost to go (A* fashion)
//!   and the search stops when that key reaches the largest limit. It explores walks, not
//!   only simple paths: a detour past a landmark and back can pay for itself. The search
//!   starts from the breadth-first answers: each region's answer is the better of the two,
//!   so `exact` is never above [`bfs`], whatever ε and whether or not the label cap stops it.
//! * [`shortest_length`]: Dijkstra on edge length, for the path-length cost; beliefs are
//!   then propagated along each instantiation's shortest path.
//!
//!
//! One file per search: [`bfs`](bfs()) in `bfs.rs`, [`exact`] (and its error bound) in
//! `exact.rs`, [`shortest_length`] in `shortest.rs`; the start-independent cost floors in
//! `floors.rs` (those that know a walk's last edges in `history.rs`) and the Loewner-order
//! test in `loewner.rs`. This file holds what they share:
//! the query, the answers and the board of best answers per region.

mod bfs;
mod dominance;
mod exact;
mod floors;
mod history;
mod loewner;
mod mission;
mod shortest;

pub use bfs::{BfsTree, bfs, bfs_on_tree};
pub use exact::{
    DEFAULT_EPSILON, ExactOptions, FrontCeiling, ParetoResult, RISK_ALLOWANCE, RISKY_CEILING,
    exact, exact_with, pareto_with,
};
pub use floors::CostFloors;
pub use loewner::loewner_le;
pub use mission::{MissionOptions, MissionQuery, MissionResult, mission};
pub use shortest::shortest_length;

use std::cmp::Ordering;
use std::time::Duration;

use tmpnav_ekf::{Belief, Estimator};

use crate::{NodeId, PrmError, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

/// Where a search starts and what it must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub struct Query {
    /// Start node.
    pub start: NodeId,
    /// Belief at the start node (a posterior: no update is applied there).
    pub belief: Belief,
    /// Bound η on trace(Σ) at the goal; `f64::INFINITY` for none.
    pub eta: f64,
    /// Regions to answer; `None` for all.
    pub targets: Option<Vec<usize>>,
    /// Bound on the summed collision risk of a walk ([`crate::risk`], priced by
    /// [`Prepared::risk`]); `f64::INFINITY` for none (the risk is then not computed).
    pub collision_budget: f64,
}

/// The chosen motion plan to one region.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionAnswer {
    /// Region index.
    pub region: usize,
    /// The chosen instantiation.
    pub goal: NodeId,
    /// Motion cost of the plan.
    pub cost: f64,
    /// trace(Σ) at the goal (`c_Σg`, the `bound` fluent).
    pub goal_trace: f64,
    /// Nodes of the plan, start first (a walk: nodes may repeat).
    pub path: Vec<NodeId>,
    /// Belief at each node of `path`.
    pub beliefs: Vec<Belief>,
    /// The summed collision-risk bound of the walk (0 when the query set no budget).
    pub risk: f64,
}

/// What a search found for one region.
#[derive(Debug, Clone, PartialEq)]
pub enum RegionOutcome {
    /// The least-cost feasible plan found.
    Feasible(RegionAnswer),
    /// Instantiations were reached, but none with trace(Σ) ≤ η.
    Infeasible {
        /// The least goal trace seen.
        best_goal_trace: f64,
    },
    /// Instantiations were reached with trace(Σ) ≤ η, but only by walks whose collision
    /// risk exceeds the query's budget.
    TooRisky {
        /// The least risk of such a walk.
        least_risk: f64,
    },
    /// No instantiation reached (or the region was not a target).
    Unreached,
}

impl RegionOutcome {
    /// The answer when feasible.
    pub fn answer(&self) -> Option<&RegionAnswer> {
        match self {
            RegionOutcome::Feasible(a) => Some(a),
            _ => None,
        }
    }
}

/// Counters of a search.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SearchStats {
    /// Labels (or nodes, for bfs/Dijkstra) created.
    pub labels: usize,
    /// Labels expanded.
    pub expansions: usize,
    /// New labels refused because a kept label dominated them.
    pub dominated: usize,
    /// Kept labels removed because a new label dominated them.
    pub superseded: usize,
    /// Edge propagations.
    pub propagations: usize,
    /// Whether the label cap stopped the search (answers are then the best found, not
    /// proven optimal).
    pub cap_reached: bool,
    /// Wall-clock time.
    pub elapsed: Duration,
}

/// Per-region outcomes (indexed by region) and counters.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Outcome per region of the roadmap.
    pub outcomes: Vec<RegionOutcome>,
    /// Counters.
    pub stats: SearchStats,
}

fn validate<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    query: &Query,
) -> Result<Vec<bool>, PrmError> {
    if query.start >= roadmap.nodes.len() {
        return Err(PrmError::InvalidQuery(format!(
            "start node {} out of range",
            query.start
        )));
    }
    if prepared.edges.len() != roadmap.edges.len() {
        return Err(PrmError::InvalidQuery(format!(
            "prepared data for {} edges, roadmap has {}",
            prepared.edges.len(),
            roadmap.edges.len()
        )));
    }
    if query.eta.is_nan() {
        return Err(PrmError::InvalidQuery("eta is NaN".into()));
    }
    if query.collision_budget.is_nan() || query.collision_budget < 0.0 {
        return Err(PrmError::InvalidQuery(format!(
            "collision budget must be >= 0 (got {})",
            query.collision_budget
        )));
    }
    let mut wanted = vec![query.targets.is_none(); roadmap.instances.len()];
    for &t in query.targets.iter().flatten() {
        *wanted
            .get_mut(t)
            .ok_or_else(|| PrmError::InvalidQuery(format!("no region {t}")))? = true;
    }
    Ok(wanted)
}

/// The options every label search shares: a finite pruning slack ε ≥ 0 and a label cap of
/// at least 1.
fn validate_slack(epsilon: f64, label_cap: usize) -> Result<(), PrmError> {
    if !(epsilon.is_finite() && epsilon >= 0.0) {
        return Err(PrmError::InvalidParameter {
            name: "epsilon",
            reason: format!("must be a finite number >= 0, got {epsilon}"),
        });
    }
    if label_cap == 0 {
        return Err(PrmError::InvalidParameter {
            name: "label_cap",
            reason: "must be at least 1".to_owned(),
        });
    }
    Ok(())
}

/// For each node, the wanted regions it instantiates.
/// Drops from `wanted` the regions with no instantiation reachable from `start`: nothing
/// can improve them, so they must not keep the search's bound open.
fn drop_unreachable(roadmap: &Roadmap, start: NodeId, wanted: &mut [bool]) {
    let seen = roadmap.reachable_from(start);
    for (r, list) in roadmap.instances.iter().enumerate() {
        if !list.iter().any(|&n| seen[n]) {
            wanted[r] = false;
        }
    }
}

fn regions_of_nodes(roadmap: &Roadmap, wanted: &[bool]) -> Vec<Vec<usize>> {
    let mut of = vec![Vec::new(); roadmap.nodes.len()];
    for (r, list) in roadmap.instances.iter().enumerate() {
        if wanted[r] {
            for &n in list {
                of[n].push(r);
            }
        }
    }
    of
}

/// Total cost and beliefs of following `walk` (start node first) from `query.belief`:
/// the independent evaluation the searches' answers can be checked against. `None` when
/// two consecutive nodes are not connected.
pub fn evaluate_walk<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    belief: &Belief,
    walk: &[NodeId],
) -> Option<(f64, Vec<Belief>)> {
    let (&first, rest) = walk.split_first()?;
    let mut beliefs = vec![*belief];
    let mut total = 0.0;
    let mut at = first;
    for &next in rest {
        let e = roadmap.edge_between(at, next)?;
        let b = prepared.propagate(roadmap, beliefs.last()?, e);
        total += cost.arrival(roadmap.edges[e].length(), &b);
        beliefs.push(b);
        at = next;
    }
    let goal = beliefs.last()?;
    total += cost.terminal(
        &roadmap.nodes[first].position,
        &roadmap.nodes[at].position,
        goal,
    );
    Some((total, beliefs))
}

/// Best (cost, trace, label) per region while a search runs.
struct Board<'f> {
    best: Vec<Option<(f64, usize)>>,
    least_trace: Vec<f64>,
    /// Per region, the least risk of a walk that met η (for [`RegionOutcome::TooRisky`]).
    least_risk: Vec<f64>,
    wanted: Vec<bool>,
    /// Per region, a lower bound of the terminal cost at any of its instantiations.
    terminal_floor: Vec<f64>,
    /// Per region, a cost known to be achievable (from the breadth-first search), slightly
    /// raised so the exact search still finds a walk of that cost itself.
    ceiling: Vec<f64>,
    /// Start-independent lower bounds of the cost to go (absent for the searches that do
    /// not prune with them).
    floors: Option<&'f CostFloors>,
    /// Whether each region's limit is its ceiling (and `relative` times the best found)
    /// rather than the best found: a Pareto search keeps walks costlier than the best.
    pareto: bool,
    /// A Pareto search's relative ceiling (∞: none).
    relative: f64,
    /// A label is worth continuing only if this multiple of its cost plus its cost to go
    /// is below a limit: 1 for a search that must find every walk under the limit, `1 + ε`
    /// for the exact search's cheapest walks (what that does to the bound: `exact.rs`).
    slack: f64,
}

impl<'f> Board<'f> {
    fn new(wanted: Vec<bool>) -> Self {
        let n = wanted.len();
        Self {
            best: vec![None; n],
            least_trace: vec![f64::INFINITY; n],
            least_risk: vec![f64::INFINITY; n],
            wanted,
            terminal_floor: vec![0.0; n],
            ceiling: vec![f64::INFINITY; n],
            floors: None,
            pareto: false,
            relative: f64::INFINITY,
            slack: 1.0,
        }
    }

    fn with_floors(mut self, roadmap: &Roadmap, start: NodeId, cost: &impl MotionCost) -> Self {
        let from = roadmap.nodes[start].position;
        for (r, list) in roadmap.instances.iter().enumerate() {
            self.terminal_floor[r] = list
                .iter()
                .map(|&n| cost.terminal_lower_bound(&from, &roadmap.nodes[n].position))
                .fold(f64::INFINITY, f64::min)
                .max(0.0);
        }
        self
    }

    fn limit(&self, r: usize) -> f64 {
        if self.pareto {
            // The ceiling, and at most `relative` times the cheapest walk found so far
            // (which only falls, so what this drops the final limit drops too); ties at
            // it are wanted, as at the ceiling (`limit` is compared with `<`).
            return match self.best[r] {
                Some((c, _)) if self.relative.is_finite() => {
                    let relative = self.relative * c;
                    (relative + 1e-12 * (1.0 + relative.abs())).min(self.ceiling[r])
                }
                _ => self.ceiling[r],
            };
        }
        self.best[r].map_or(self.ceiling[r], |(c, _)| c.min(self.ceiling[r]))
    }

    /// Whether a label of cost `g` can still improve some wanted region (costs only grow).
    fn useful(&self, g: f64) -> bool {
        (0..self.best.len())
            .any(|r| self.wanted[r] && (g + self.terminal_floor[r]) * self.slack < self.limit(r))
    }

    /// Whether a label of cost `g` at node `v`, whose walk has `edges` edges the last of
    /// which is `arrival`, can still improve some wanted region by continuing along at
    /// least one edge.
    fn useful_after(&self, g: f64, v: NodeId, arrival: crate::EdgeId, edges: usize) -> bool {
        let Some(floors) = self.floors else {
            return self.useful(g);
        };
        (0..self.best.len()).any(|r| {
            self.wanted[r]
                && (g + floors.to_go_after(r, v, arrival, edges) + self.terminal_floor[r])
                    * self.slack
                    < self.limit(r)
        })
    }

    /// Offers a walk to `region`: feasible when `trace ≤ query.eta` and `risk ≤
    /// query.collision_budget`.
    fn offer(
        &mut self,
        region: usize,
        (total, trace, risk): (f64, f64, f64),
        query: &Query,
        label: usize,
    ) {
        self.least_trace[region] = self.least_trace[region].min(trace);
        if trace > query.eta {
            return;
        }
        self.least_risk[region] = self.least_risk[region].min(risk);
        if risk <= query.collision_budget && self.best[region].is_none_or(|(c, _)| total < c) {
            self.best[region] = Some((total, label));
        }
    }
}

fn outcomes(
    board: &Board,
    mut answer: impl FnMut(usize, f64, usize) -> RegionAnswer,
) -> Vec<RegionOutcome> {
    (0..board.best.len())
        .map(|r| match board.best[r] {
            Some((cost, label)) => RegionOutcome::Feasible(answer(r, cost, label)),
            None if board.least_risk[r].is_finite() => RegionOutcome::TooRisky {
                least_risk: board.least_risk[r],
            },
            None if board.least_trace[r].is_finite() => RegionOutcome::Infeasible {
                best_goal_trace: board.least_trace[r],
            },
            None => RegionOutcome::Unreached,
        })
        .collect()
}
#[derive(PartialEq)]
struct Open(f64, usize);
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// Whether walk `a` (goal node, cost, belief at the goal) makes walk `b` redundant as an
/// alternative: same goal node and mean, no costlier, and a covariance no larger (compared
/// directly, which keeps more walks than the turn-aware test of the label search).
pub fn walk_covers(
    (goal_a, cost_a, end_a): (NodeId, f64, Option<&Belief>),
    (goal_b, cost_b, end_b): (NodeId, f64, Option<&Belief>),
) -> bool {
    goal_a == goal_b
        && cost_a <= cost_b
        && end_a
            .zip(end_b)
            .is_some_and(|(x, y)| x.mean == y.mean && loewner_le(&x.cov, &y.cov, 0.0))
}

/// The better of two outcomes for one region: the cheaper feasible answer (the first on a
/// tie), else a walk within η that was too risky (the least risk), else the least goal
/// trace seen.
fn better_outcome(a: RegionOutcome, b: RegionOutcome) -> RegionOutcome {
    use RegionOutcome::{Feasible, Infeasible, TooRisky, Unreached};
    match (a, b) {
        (Feasible(x), Feasible(y)) => Feasible(if y.cost < x.cost { y } else { x }),
        (f @ Feasible(_), _) | (_, f @ Feasible(_)) => f,
        (TooRisky { least_risk: x }, TooRisky { least_risk: y }) => TooRisky {
            least_risk: x.min(y),
        },
        (r @ TooRisky { .. }, _) | (_, r @ TooRisky { .. }) => r,
        (Infeasible { best_goal_trace: x }, Infeasible { best_goal_trace: y }) => Infeasible {
            best_goal_trace: x.min(y),
        },
        (i @ Infeasible { .. }, Unreached) | (Unreached, i @ Infeasible { .. }) => i,
        (Unreached, Unreached) => Unreached,
    }
}
