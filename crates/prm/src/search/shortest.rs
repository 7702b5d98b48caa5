//! Dijkstra on edge length, for the path-length cost.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use tmpnav_ekf::{Belief, Estimator};

use super::{Board, Open, Query, RegionAnswer, SearchResult, SearchStats, outcomes, validate};
use crate::{NodeId, PrmError, prepared::Prepared, roadmap::Roadmap};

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
