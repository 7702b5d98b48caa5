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
//!   roadmap and cost by callers of [`exact_with`]); a label that cannot beat any region's
//!   limit is dropped. Labels are expanded in order of g + least cost to go (A* fashion)
//!   and the search stops when that key reaches the largest limit. It explores walks, not
//!   only simple paths: a detour past a landmark and back can pay for itself. The search
//!   starts from the breadth-first answers: each region's answer is the better of the two,
//!   so `exact` is never above [`bfs`], whatever ε and whether or not the label cap stops it.
//! * [`shortest_length`]: Dijkstra on edge length, for the path-length cost; beliefs are
//!   then propagated along each instantiation's shortest path.
//!
//! # The error bound of `exact`
//!
//! A new label `b` is pruned by a kept label `a` at the same node when, with `s = 1 + ε`,
//! `g_a ≤ s·g_b` and `Σ_a + T_a(e) ⪯ s·(Σ_b + T_b(e))` for the turn noise `T(e)` onto every
//! outgoing edge `e` (and `Σ_a ⪯ s·Σ_b` for ending here; with the same arrival edge the
//! turns are equal and the last test implies the others, as `(s − 1)·T ⪰ 0`).
//!
//! **Theorem.** Let the costs be non-decreasing in Σ (Loewner order) and subhomogeneous,
//! `c(αΣ) ≤ α·c(Σ)` for α ≥ 1 (the traces and trace-plus-length of [`crate::cost`] are),
//! and the observations maximum-likelihood (means follow the nominal walk). If the label cap
//! is not reached, the returned cost of a region is at most `(1 + ε)^h · C*`, where `C*` is
//! the least cost of a walk of `h` edges to it whose goal trace is at most `η / (1 + ε)^h`.
//! With ε = 0: the least-cost feasible walk on the roadmap.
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
//! at most η. (iii) A representative dropped by the limit test had `g + to_go ≥ limit`, and
//! `to_go` is a lower bound of its continuation along `w`, so the limit (a found cost) was
//! already at most `s^h·C*`. ∎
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

use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, VecDeque};
use std::time::{Duration, Instant};

use nalgebra::Matrix3;
use tmpnav_ekf::{Belief, Estimator};

use crate::{NodeId, PrmError, cost::MotionCost, roadmap::Prepared, roadmap::Roadmap};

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

/// Options of [`exact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactOptions {
    /// Relative pruning slack ε ≥ 0: a kept label prunes a new one when it is no costlier
    /// than `(1 + ε)·` its cost and its covariance (after each turn) is `⪯ (1 + ε)·` the
    /// new one's. Zero is exact; the module docs prove the bound `(1 + ε)^h` for ε > 0.
    pub epsilon: f64,
    /// Stop after creating this many labels (reported in [`SearchStats::cap_reached`]).
    pub label_cap: usize,
}

/// The default ε of [`ExactOptions`]: far below any difference that matters (a returned
/// cost is within a factor `(1 + 1e-9)^h` of the optimum), yet it ends the ever smaller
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
        self.best[r].map_or(self.ceiling[r], |(c, _)| c.min(self.ceiling[r]))
    }

    /// Whether a label of cost `g` can still improve some wanted region (costs only grow).
    fn useful(&self, g: f64) -> bool {
        (0..self.best.len()).any(|r| self.wanted[r] && g + self.terminal_floor[r] < self.limit(r))
    }

    /// Whether a label of cost `g` at node `v` can still improve some wanted region by
    /// continuing along at least one edge.
    fn useful_at(&self, g: f64, v: NodeId) -> bool {
        let Some(floors) = self.floors else {
            return self.useful(g);
        };
        (0..self.best.len()).any(|r| self.wanted[r] && g + self.to_go(floors, r, v) < self.limit(r))
    }

    /// A lower bound of the cost of continuing from `v` along at least one edge to region
    /// `r`: the belief part from the floors plus the start-dependent terminal part.
    fn to_go(&self, floors: &CostFloors, r: usize, v: NodeId) -> f64 {
        floors.to_go[r][v] + self.terminal_floor[r]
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

/// The paper's breadth-first search (see the module docs for exactly what it does).
/// Builds the tree first; callers that search from one node many times (with other
/// beliefs) build it once with [`BfsTree::new`] and call [`bfs_on_tree`].
pub fn bfs<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    query: &Query,
) -> Result<SearchResult, PrmError> {
    if query.start >= roadmap.nodes.len() {
        return Err(PrmError::InvalidQuery(format!(
            "start node {} out of range",
            query.start
        )));
    }
    let tree = BfsTree::new(roadmap, query.start);
    bfs_on_tree(roadmap, prepared, cost, &tree, query)
}

/// The tree the paper's FIFO breadth-first search builds from a start node. Which node
/// is reached first, and from where, depends on the roadmap alone (nodes in FIFO order,
/// their outgoing edges nearest first), not on the belief or the cost, so one tree serves
/// every search from that node.
#[derive(Debug, Clone, PartialEq)]
pub struct BfsTree {
    start: NodeId,
    /// Nodes in the order the search reaches them, the start first.
    order: Vec<NodeId>,
    /// `parent_edge[v]`: the edge that first reached `v` (`usize::MAX` for the start and
    /// for nodes never reached).
    parent_edge: Vec<usize>,
}

impl BfsTree {
    /// The tree from `start` (which must be a node of `roadmap`).
    pub fn new(roadmap: &Roadmap, start: NodeId) -> Self {
        let n = roadmap.nodes.len();
        let mut seen = vec![false; n];
        let mut parent_edge = vec![usize::MAX; n];
        let mut order = Vec::with_capacity(n);
        if start < n {
            seen[start] = true;
            let mut queue = VecDeque::from([start]);
            while let Some(u) = queue.pop_front() {
                order.push(u);
                for &e in &roadmap.outgoing[u] {
                    let v = roadmap.edges[e].to;
                    if !seen[v] {
                        seen[v] = true;
                        parent_edge[v] = e;
                        queue.push_back(v);
                    }
                }
            }
        }
        Self {
            start,
            order,
            parent_edge,
        }
    }

    /// The start node.
    pub fn start(&self) -> NodeId {
        self.start
    }
}

/// The paper's breadth-first search on a tree built beforehand for `query.start`:
/// beliefs are propagated only along the tree paths to the wanted regions'
/// instantiations (the other branches cannot change any answer).
pub fn bfs_on_tree<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    tree: &BfsTree,
    query: &Query,
) -> Result<SearchResult, PrmError> {
    let clock = Instant::now();
    let wanted = validate(roadmap, prepared, query)?;
    if tree.start != query.start || tree.parent_edge.len() != roadmap.nodes.len() {
        return Err(PrmError::InvalidQuery(format!(
            "breadth-first tree of node {} used for a search from node {}",
            tree.start, query.start
        )));
    }
    let regions_of = regions_of_nodes(roadmap, &wanted);
    let n = roadmap.nodes.len();
    // Mark the nodes on the tree paths to wanted instantiations.
    let mut needed = vec![false; n];
    for &v in &tree.order {
        if regions_of[v].is_empty() {
            continue;
        }
        let mut at = v;
        while !needed[at] {
            needed[at] = true;
            let e = tree.parent_edge[at];
            if e == usize::MAX {
                break;
            }
            at = roadmap.edges[e].from;
        }
    }
    let mut belief: Vec<Option<Belief>> = vec![None; n];
    let mut g = vec![0.0; n];
    let mut risk = vec![0.0; n];
    let priced = query.collision_budget.is_finite();
    let mut stats = SearchStats {
        labels: tree.order.len(),
        expansions: tree.order.len(),
        ..SearchStats::default()
    };
    let start_pos = roadmap.nodes[query.start].position;
    let mut board = Board::new(wanted);
    belief[query.start] = Some(query.belief);
    for &v in &tree.order {
        if !needed[v] {
            continue;
        }
        let e = tree.parent_edge[v];
        if e != usize::MAX {
            let u = roadmap.edges[e].from;
            let Some(bu) = belief[u] else { continue };
            let bv = prepared.propagate(roadmap, &bu, e);
            stats.propagations += 1;
            g[v] = g[u] + cost.arrival(roadmap.edges[e].length(), &bv);
            if priced {
                risk[v] = risk[u] + prepared.risk(roadmap, &bu, e);
            }
            belief[v] = Some(bv);
        }
        let Some(bv) = belief[v] else { continue };
        for &r in &regions_of[v] {
            let total = g[v] + cost.terminal(&start_pos, &roadmap.nodes[v].position, &bv);
            board.offer(r, (total, bv.trace(), risk[v]), query, v);
        }
    }
    let outcomes = outcomes(&board, |region, cost, goal| {
        let mut path = vec![goal];
        while let Some(&last) = path.last() {
            let e = tree.parent_edge[last];
            if e == usize::MAX {
                break;
            }
            path.push(roadmap.edges[e].from);
        }
        path.reverse();
        let beliefs: Vec<Belief> = path.iter().filter_map(|&v| belief[v]).collect();
        let goal_trace = beliefs.last().map_or(f64::NAN, Belief::trace);
        RegionAnswer {
            region,
            goal,
            cost,
            goal_trace,
            path,
            beliefs,
            risk: risk[goal],
        }
    });
    stats.elapsed = clock.elapsed();
    Ok(SearchResult { outcomes, stats })
}

/// Whether `d` (symmetric) is positive semidefinite up to `allowance`.
fn psd_within(d: &Matrix3<f64>, allowance: f64) -> bool {
    // Cheap necessary conditions first: most non-dominated pairs fail on a diagonal entry.
    if d[(0, 0)] < -allowance || d[(1, 1)] < -allowance || d[(2, 2)] < -allowance {
        return false;
    }
    // D + aI positive definite ⇔ every eigenvalue of D above −a ⇔ (Sylvester) its leading
    // principal minors are positive; in closed form, since this runs once per pair of
    // labels an exact search compares.
    let a = allowance.max(f64::MIN_POSITIVE);
    let s = d + Matrix3::identity() * a;
    let m1 = s[(0, 0)];
    let m2 = m1 * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
    m1 > 0.0 && m2 > 0.0 && s.determinant() > 0.0
}

/// Whether `a ⪯ b + tolerance·I` in the Loewner order (`b − a` positive semidefinite up
/// to the tolerance), for symmetric covariances. A relative floor of 1e-12 absorbs the
/// rounding noise of covariances reached by different walks, which would otherwise keep
/// two equal covariances from comparing.
pub fn loewner_le(a: &Matrix3<f64>, b: &Matrix3<f64>, tolerance: f64) -> bool {
    let d = b - a;
    let d = (d + d.transpose()) * 0.5;
    let floor = 1e-12 * a.amax().max(b.amax());
    psd_within(&d, tolerance + floor)
}

struct Label {
    node: NodeId,
    /// The edge it arrived over (the start label: the number of edges).
    arrival: usize,
    g: f64,
    belief: Belief,
    /// The summed collision risk of the walk so far (0 when the query has no budget).
    risk: f64,
    parent: usize,
    alive: bool,
}

/// Whether label `a` dominates label `b` at the same node for every continuation, within
/// the factor `scale = 1 + ε` (1 for exact dominance): `g_a ≤ scale·g_b` and
/// `Σ_a + T_a ⪯ scale·(Σ_b + T_b)` after the turn onto each outgoing edge (the turn is the
/// only part of the future that depends on the arrival heading) and before any (for a plan
/// that ends here). Labels over the same edge compare covariances directly (the module
/// docs say why that suffices).
fn label_dominates(
    a: &Label,
    b: &Label,
    turns_a: Option<&[Matrix3<f64>]>,
    turns_b: Option<&[Matrix3<f64>]>,
    (scale, risk_allowance): (f64, f64),
) -> bool {
    if a.g > scale * b.g || a.risk > b.risk + risk_allowance {
        return false;
    }
    // loewner_le's test, with the difference formed once for the node and then shifted
    // by each edge's turn difference: s(Σb + Tb) − (Σa + Ta) = (sΣb − Σa) + (sTb − Ta).
    let (sa, sb) = (&a.belief.cov, &b.belief.cov);
    let d = sb * scale - sa;
    let d = (d + d.transpose()) * 0.5;
    // Rounding noise of covariances reached by different walks (see `loewner_le`).
    let allowance = 1e-12 * sa.amax().max(sb.amax());
    if !psd_within(&d, allowance) {
        return false;
    }
    if a.arrival == b.arrival {
        return true;
    }
    match (turns_a, turns_b) {
        (Some(ta), Some(tb)) if ta.len() == tb.len() => ta
            .iter()
            .zip(tb)
            .all(|(x, y)| psd_within(&(d + (y * scale - x)), allowance)),
        _ => false,
    }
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

/// Lower bounds of the cost to go that hold from *any* start belief, per region and node,
/// for a monotone estimator and cost; built once per roadmap and cost and shared by every
/// search on them (and by task-level lower bounds).
///
/// Why they are sound: the covariance on arrival over an edge is at least what the edge
/// gives from Σ = 0 (the EKF's prediction and update are monotone in the Loewner order for
/// fixed linearisation points, and a turn only adds noise), so each edge costs at least
/// `arrival(length, that floor belief)` and ending over it at least
/// `terminal_belief_floor` of it; what a terminal cost adds on top depends only on the
/// start and goal positions ([`MotionCost::terminal_lower_bound`]) and is left to the
/// caller. One multi-source Dijkstra per region over the reversed roadmap.
#[derive(Debug, Clone, PartialEq)]
pub struct CostFloors {
    /// `to_go[r][v]`: the least floor cost of a walk of at least one edge from node `v` to
    /// an instantiation of region `r` (∞ when none exists).
    to_go: Vec<Vec<f64>>,
    /// `turns[e][i]`: the noise of the turn from edge `e`'s heading onto the `i`-th
    /// outgoing edge of its head, when the estimator gives turns as additive noise
    /// ([`Estimator::turn_noise`]); with it the exact search compares labels that arrived
    /// at a node over different edges.
    turns: Option<Vec<Vec<Matrix3<f64>>>>,
}

impl CostFloors {
    /// Computes the floors of `cost` on `roadmap` that hold from any start belief: each
    /// edge's floor is its arrival covariance from Σ = 0.
    pub fn new<E: Estimator>(
        roadmap: &Roadmap,
        prepared: &Prepared<E>,
        cost: &impl MotionCost,
    ) -> Self {
        let floor: Vec<Belief> = (0..roadmap.edges.len())
            .map(|id| edge_floor(roadmap, prepared, id))
            .collect();
        let weight: Vec<f64> = roadmap
            .edges
            .iter()
            .zip(&floor)
            .map(|(e, b)| cost.arrival(e.length(), b).max(0.0))
            .collect();
        let mut incoming = vec![Vec::new(); roadmap.nodes.len()];
        for (id, e) in roadmap.edges.iter().enumerate() {
            incoming[e.to].push(id);
        }
        let to_go = roadmap
            .instances
            .iter()
            .map(|list| {
                let mut to_go = vec![f64::INFINITY; roadmap.nodes.len()];
                for &goal in list {
                    for &e in &incoming[goal] {
                        let end = weight[e] + cost.terminal_belief_floor(&floor[e]).max(0.0);
                        let from = roadmap.edges[e].from;
                        to_go[from] = to_go[from].min(end);
                    }
                }
                let mut open: BinaryHeap<Reverse<Open>> = to_go
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.is_finite())
                    .map(|(v, d)| Reverse(Open(*d, v)))
                    .collect();
                while let Some(Reverse(Open(d, v))) = open.pop() {
                    if d > to_go[v] {
                        continue;
                    }
                    for &e in &incoming[v] {
                        let u = roadmap.edges[e].from;
                        let nd = d + weight[e];
                        if nd < to_go[u] {
                            to_go[u] = nd;
                            open.push(Reverse(Open(nd, u)));
                        }
                    }
                }
                to_go
            })
            .collect();
        Self { to_go, turns: None }
    }

    /// These floors with the turn noise of every pair of consecutive edges, which lets
    /// [`exact_with`] compare labels that arrived over different edges (when the estimator
    /// gives turns as additive noise). [`CostFloors::new`] leaves it out: it costs one
    /// process-noise evaluation per pair, and only the exact search uses it.
    pub fn with_turns<E: Estimator>(mut self, roadmap: &Roadmap, prepared: &Prepared<E>) -> Self {
        self.turns = roadmap
            .edges
            .iter()
            .map(|e| {
                roadmap.outgoing[e.to]
                    .iter()
                    .map(|&o| {
                        prepared
                            .estimator
                            .turn_noise(e.drive.heading, &roadmap.edges[o].drive)
                    })
                    .collect::<Option<Vec<_>>>()
            })
            .collect::<Option<Vec<_>>>();
        self
    }

    /// A lower bound of the belief-dependent cost of continuing from `node` along at least
    /// one edge to an instantiation of `region` (∞ when no such walk exists).
    pub fn to_go(&self, region: usize, node: NodeId) -> f64 {
        self.to_go
            .get(region)
            .and_then(|row| row.get(node))
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// A lower bound of the belief-dependent cost of any motion from one of `sources` to
    /// `region` (zero when a source is an instantiation of it: the motion may be empty),
    /// from any start belief.
    pub fn from_sources(&self, roadmap: &Roadmap, sources: &[NodeId], region: usize) -> f64 {
        sources
            .iter()
            .map(|&s| {
                if roadmap
                    .instances
                    .get(region)
                    .is_some_and(|l| l.contains(&s))
                {
                    0.0
                } else {
                    self.to_go(region, s)
                }
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The belief on arrival over edge `id` when leaving with Σ = 0 on the edge's own heading:
/// its covariance is a lower bound for any start covariance and arrival heading (a turn
/// only adds noise).
fn edge_floor<E: Estimator>(roadmap: &Roadmap, prepared: &Prepared<E>, id: usize) -> Belief {
    let e = &roadmap.edges[id];
    let at = nalgebra::Vector3::new(e.drive.from.x, e.drive.from.y, e.drive.heading);
    prepared.propagate(roadmap, &Belief::new(at, Matrix3::zeros()), id)
}

/// The exact label-correcting search (see the module docs). Computes the cost floors
/// first; callers that search one roadmap many times compute them once and call
/// [`exact_with`].
pub fn exact<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    cost: &impl MotionCost,
    query: &Query,
    options: &ExactOptions,
) -> Result<SearchResult, PrmError> {
    let floors = CostFloors::new(roadmap, prepared, cost).with_turns(roadmap, prepared);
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
    if !(options.epsilon.is_finite() && options.epsilon >= 0.0) {
        return Err(PrmError::InvalidParameter {
            name: "epsilon",
            reason: format!("must be a finite number >= 0, got {}", options.epsilon),
        });
    }
    if options.label_cap == 0 {
        return Err(PrmError::InvalidParameter {
            name: "label_cap",
            reason: "must be at least 1".to_owned(),
        });
    }
    let scale = 1.0 + options.epsilon;
    let mut wanted = validate(roadmap, prepared, query)?;
    drop_unreachable(roadmap, query.start, &mut wanted);
    let regions_of = regions_of_nodes(roadmap, &wanted);
    let start_pos = roadmap.nodes[query.start].position;
    let mut board = Board::new(wanted.clone()).with_floors(roadmap, query.start, cost);
    // The paper's search gives an achievable cost per region at the price of one
    // propagation per node; with it, and with costs to go, most labels are never created.
    let seed = bfs(roadmap, prepared, cost, query)?;
    for (r, outcome) in seed.outcomes.iter().enumerate() {
        if let Some(a) = outcome.answer() {
            board.ceiling[r] = a.cost + 1e-9 * (1.0 + a.cost.abs());
        } else if let RegionOutcome::TooRisky { .. } = outcome {
            // The breadth-first walk meets η but not the collision budget. Without a
            // ceiling nothing would bound the search for this region, which then runs
            // into the label cap (seconds per search); so a walk within the budget is
            // looked for only up to RISKY_CEILING times the cost of the unconstrained one.
            let free = Query {
                collision_budget: f64::INFINITY,
                targets: Some(vec![r]),
                ..query.clone()
            };
            if let Some(a) = bfs(roadmap, prepared, cost, &free)?.outcomes[r].answer() {
                board.ceiling[r] = RISKY_CEILING * a.cost + 1e-9 * (1.0 + a.cost.abs());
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
    // The start label's turns onto its node's edges, from its own heading.
    let start_turns: Option<Vec<Matrix3<f64>>> = floors.turns.as_ref().and_then(|_| {
        roadmap.outgoing[query.start]
            .iter()
            .map(|&o| {
                prepared
                    .estimator
                    .turn_noise(query.belief.mean.z, &roadmap.edges[o].drive)
            })
            .collect()
    });
    let turns_of = |arrival: usize| -> Option<&[Matrix3<f64>]> {
        if arrival == start_key {
            start_turns.as_deref()
        } else {
            floors
                .turns
                .as_ref()
                .and_then(|t| t.get(arrival))
                .map(Vec::as_slice)
        }
    };
    // Kept labels per node, whatever edge they arrived over: with additive turns
    // (`floors.turns`) a label can dominate one that arrived over another edge; without,
    // only labels over the same edge compare.
    let mut kept: Vec<Vec<usize>> = vec![Vec::new(); roadmap.nodes.len()];
    let mut labels = vec![Label {
        node: query.start,
        arrival: start_key,
        g: 0.0,
        belief: query.belief,
        risk: 0.0,
        parent: usize::MAX,
        alive: true,
    }];
    kept[query.start].push(0);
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
                .map(|r| board.to_go(floors, r, v))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let key = |g: f64, v: NodeId| {
        if least_to_go[v].is_finite() {
            g + least_to_go[v]
        } else {
            g
        }
    };
    let mut open = BinaryHeap::from([Reverse(Open(key(0.0, query.start), 0))]);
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
        // label's g could help is decided per region by `useful_at`: regions have
        // different terminal floors, so no test on g alone may end the search.)
        if f >= largest_limit {
            break;
        }
        if !board.useful_at(g, labels[id].node) {
            continue;
        }
        stats.expansions += 1;
        let (u, bu) = (labels[id].node, labels[id].belief);
        for &e in &roadmap.outgoing[u] {
            let edge = &roadmap.edges[e];
            let risk = if query.collision_budget.is_finite() {
                labels[id].risk + prepared.risk(roadmap, &bu, e)
            } else {
                0.0
            };
            if risk > query.collision_budget {
                continue; // too risky: no continuation can lower the risk
            }
            let bv = prepared.propagate(roadmap, &bu, e);
            stats.propagations += 1;
            let gv = g + cost.arrival(edge.length(), &bv);
            let improves_here = regions_of[edge.to].iter().any(|&r| {
                gv + cost.terminal(&start_pos, &roadmap.nodes[edge.to].position, &bv)
                    < board.limit(r)
            });
            if !improves_here && !board.useful_at(gv, edge.to) {
                continue;
            }
            let candidate = Label {
                node: edge.to,
                arrival: e,
                g: gv,
                belief: bv,
                risk,
                parent: id,
                alive: true,
            };
            // The kept labels of a node are in order of cost: only those before the
            // candidate's place can dominate it, only those after can be superseded.
            let set = &mut kept[edge.to];
            let place = set.partition_point(|&k| labels[k].g <= gv);
            if set[..place].iter().any(|&k| {
                label_dominates(
                    &labels[k],
                    &candidate,
                    turns_of(labels[k].arrival),
                    turns_of(e),
                    (scale, risk_allowance),
                )
            }) {
                stats.dominated += 1;
                continue;
            }
            let mut kept_to = place;
            for read in place..set.len() {
                let k = set[read];
                let beaten = label_dominates(
                    &candidate,
                    &labels[k],
                    turns_of(e),
                    turns_of(labels[k].arrival),
                    (1.0, 0.0),
                );
                if beaten {
                    labels[k].alive = false;
                    stats.superseded += 1;
                } else {
                    set[kept_to] = k;
                    kept_to += 1;
                }
            }
            set.truncate(kept_to);
            let nid = labels.len();
            labels.push(candidate);
            set.insert(place, nid);
            for &r in &regions_of[edge.to] {
                let total = gv + cost.terminal(&start_pos, &roadmap.nodes[edge.to].position, &bv);
                board.offer(r, (total, bv.trace(), risk), query, nid);
            }
            open.push(Reverse(Open(key(gv, edge.to), nid)));
            if labels.len() >= options.label_cap {
                stats.cap_reached = true;
                break 'search;
            }
        }
    }
    stats.labels = labels.len();
    let mut outcomes = outcomes(&board, |region, cost, label| {
        let mut chain = vec![label];
        while let Some(&last) = chain.last() {
            let p = labels[last].parent;
            if p == usize::MAX {
                break;
            }
            chain.push(p);
        }
        chain.reverse();
        let path: Vec<NodeId> = chain.iter().map(|&l| labels[l].node).collect();
        let beliefs: Vec<Belief> = chain.iter().map(|&l| labels[l].belief).collect();
        RegionAnswer {
            region,
            goal: labels[label].node,
            cost,
            goal_trace: labels[label].belief.trace(),
            path,
            beliefs,
            risk: labels[label].risk,
        }
    });
    // Never above the paper's search: with ε > 0, the risk allowance or a reached cap the
    // labels may have lost the breadth-first walk, whose answer then stands; and walks over
    // the budget are never labelled, so a region reached only by them shows no risk here
    // while the breadth-first seed saw one.
    for (mine, seeded) in outcomes.iter_mut().zip(seed.outcomes) {
        *mine = better_outcome(std::mem::replace(mine, RegionOutcome::Unreached), seeded);
    }
    stats.elapsed = clock.elapsed();
    Ok(SearchResult { outcomes, stats })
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

/// Dijkstra on edge length from the start; each region takes its shortest feasible
/// instantiation, with beliefs propagated along that path. The cost is the path length.
pub fn shortest_length<E: Estimator>(
    roadmap: &Roadmap,
    prepared: &Prepared<E>,
    query: &Query,
) -> Result<SearchResult, PrmError> {
    let clock = Instant::now();
    let wanted = validate(roadmap, prepared, query)?;
    let n = roadmap.nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut stats = SearchStats::default();
    dist[query.start] = 0.0;
    let mut open = BinaryHeap::from([Reverse(Open(0.0, query.start))]);
    while let Some(Reverse(Open(d, u))) = open.pop() {
        if d > dist[u] {
            continue;
        }
        stats.expansions += 1;
        for &e in &roadmap.outgoing[u] {
            let edge = &roadmap.edges[e];
            let nd = d + edge.length();
            if nd < dist[edge.to] {
                dist[edge.to] = nd;
                parent[edge.to] = u;
                open.push(Reverse(Open(nd, edge.to)));
            }
        }
    }
    stats.labels = dist.iter().filter(|d| d.is_finite()).count();
    let mut board = Board::new(wanted);
    let mut plans: Vec<(Vec<NodeId>, Vec<Belief>, f64)> = Vec::new();
    for (r, list) in roadmap.instances.iter().enumerate() {
        if !board.wanted[r] {
            continue;
        }
        for &goal in list {
            if !dist[goal].is_finite() {
                continue;
            }
            let mut path = vec![goal];
            while let Some(&last) = path.last() {
                if parent[last] == usize::MAX {
                    break;
                }
                path.push(parent[last]);
            }
            path.reverse();
            let mut beliefs = vec![query.belief];
            let mut risk = 0.0;
            for pair in path.windows(2) {
                let Some(e) = roadmap.edge_between(pair[0], pair[1]) else {
                    break;
                };
                let Some(last) = beliefs.last() else { break };
                if query.collision_budget.is_finite() {
                    risk += prepared.risk(roadmap, last, e);
                }
                beliefs.push(prepared.propagate(roadmap, last, e));
                stats.propagations += 1;
            }
            let trace = beliefs.last().map_or(f64::INFINITY, Belief::trace);
            board.offer(r, (dist[goal], trace, risk), query, plans.len());
            plans.push((path, beliefs, risk));
        }
    }
    let outcomes = outcomes(&board, |region, cost, plan| {
        let (path, beliefs, risk) = plans[plan].clone();
        let goal = *path.last().unwrap_or(&query.start);
        let goal_trace = beliefs.last().map_or(f64::NAN, Belief::trace);
        RegionAnswer {
            region,
            goal,
            cost,
            goal_trace,
            path,
            beliefs,
            risk,
        }
    });
    stats.elapsed = clock.elapsed();
    Ok(SearchResult { outcomes, stats })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The closed-form Loewner test decides as the eigenvalues do, away from the boundary.
    #[test]
    fn loewner_test_agrees_with_eigenvalues() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let random_cov = |rng: &mut ChaCha8Rng| {
            let a = Matrix3::from_fn(|_, _| rng.random::<f64>() - 0.5);
            a * a.transpose() * 0.1
        };
        let mut decided = [0usize; 2];
        for _ in 0..20_000 {
            let a = random_cov(&mut rng);
            // Often b = a + a small random symmetric matrix, so both verdicts occur.
            let e = random_cov(&mut rng) * 0.05;
            let b = if rng.random::<bool>() {
                a + e
            } else {
                a + e - random_cov(&mut rng) * 0.05
            };
            let least = (b - a).symmetric_eigenvalues().min();
            if least.abs() < 1e-9 {
                continue;
            }
            let expected = least >= 0.0;
            assert_eq!(loewner_le(&a, &b, 0.0), expected, "a = {a}, b = {b}");
            decided[usize::from(expected)] += 1;
        }
        assert!(decided[0] > 1000 && decided[1] > 1000, "{decided:?}");
    }
}
