//! The paper's breadth-first search (Thomas et al. §4, Algorithm 1 lines 8–14).

use std::collections::VecDeque;
use std::time::Instant;

use tmpnav_ekf::{Belief, Estimator};

use super::{
    Board, Query, RegionAnswer, SearchResult, SearchStats, outcomes, regions_of_nodes, validate,
};
use crate::{NodeId, PrmError, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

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
