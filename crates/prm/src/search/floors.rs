//! Start-independent lower bounds of the cost to go, shared by every exact search on a
//! roadmap and by the plugins' task-level lower bounds.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::Matrix3;
use tmpnav_ekf::{Belief, Estimator};

use super::Open;
use super::history::{HISTORY_LEVELS, HistoryFloors, ROUNDING};
use super::loewner::Sym3;
use crate::{NodeId, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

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
    pub(super) to_go: Vec<Vec<f64>>,
    /// `turns[e][i]`: the noise of the turn from edge `e`'s heading onto the `i`-th
    /// outgoing edge of its head, when the estimator gives turns as additive noise
    /// ([`Estimator::turn_noise`]); with it the exact search compares labels that arrived
    /// at a node over different edges.
    pub(super) turns: Option<Vec<Vec<Sym3>>>,
    /// Tighter floors for walks of at least one edge, per arrival edge and number of edges
    /// ([`CostFloors::with_history`]); absent, every label uses `to_go`.
    pub(super) history: Option<HistoryFloors>,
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
        Self {
            to_go,
            turns: None,
            history: None,
        }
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
                            .map(|t| Sym3::upper(&t))
                    })
                    .collect::<Option<Vec<_>>>()
            })
            .collect::<Option<Vec<_>>>();
        self
    }

    /// Whether a walk that reached `node` over edge `arrival_a` with covariance `cov_a`
    /// dominates one that reached it over `arrival_b` with `cov_b`, within the factor
    /// `scale` ≥ 1: `Σ_a ⪯ scale·Σ_b`, and, when the arrivals differ, also
    /// `Σ_a + T_a(e) ⪯ scale·(Σ_b + T_b(e))` after the turn onto every outgoing edge `e`
    /// (the exact search's rule, `exact.rs`: after the turn both walks drive `e` from the
    /// same pose, so their futures compare). Walks over different edges compare only when
    /// the turn noises are known ([`CostFloors::with_turns`] with an estimator of additive
    /// turn noise); otherwise the answer is no.
    pub fn arrivals_dominate(
        &self,
        roadmap: &Roadmap,
        node: NodeId,
        (arrival_a, cov_a): (crate::EdgeId, &nalgebra::Matrix3<f64>),
        (arrival_b, cov_b): (crate::EdgeId, &nalgebra::Matrix3<f64>),
        scale: f64,
    ) -> bool {
        if !super::loewner_le(cov_a, &(cov_b * scale), 0.0) {
            return false;
        }
        if arrival_a == arrival_b {
            return true;
        }
        let Some(turns) = &self.turns else {
            return false;
        };
        let (Some(ta), Some(tb)) = (turns.get(arrival_a), turns.get(arrival_b)) else {
            return false;
        };
        let full = |t: &Sym3| {
            let [xx, xy, xt, yy, yt, tt] = t.0;
            nalgebra::Matrix3::new(xx, xy, xt, xy, yy, yt, xt, yt, tt)
        };
        roadmap.outgoing[node].len() == ta.len()
            && ta.len() == tb.len()
            && ta.iter().zip(tb).all(|(ta, tb)| {
                super::loewner_le(&(cov_a + full(ta)), &((cov_b + full(tb)) * scale), 0.0)
            })
    }

    /// These floors with the tighter ones that know a walk's last edge and its number of
    /// edges (module `history.rs`: a walk's covariance is never back at zero), which the
    /// exact search prunes and orders its labels with. They cost a few propagations per
    /// pair of consecutive edges (computed on `threads` threads), so only callers of the
    /// exact search should ask for them; a cost that does not depend on Σ gains nothing.
    pub fn with_history<E: Estimator + Sync>(
        mut self,
        roadmap: &Roadmap,
        prepared: &Prepared<E>,
        cost: &impl MotionCost,
        threads: usize,
    ) -> Self {
        if cost.depends_on_covariance() {
            self.history = Some(HistoryFloors::new(
                roadmap,
                prepared,
                cost,
                HISTORY_LEVELS,
                threads,
            ));
        }
        self
    }

    /// A lower bound of the belief-dependent cost of continuing, along at least one edge
    /// to `region`, a walk of `edges` edges (0: the start, whose `arrival` is then not
    /// read) whose last edge is `arrival`, from node `node` (its head), whatever its
    /// belief, as long as that belief arrived over `arrival` after at least `edges` edges
    /// of propagation from some Σ ⪰ 0 (a robot's history only adds edges, so counting
    /// from an action's start is sound): the history floors when computed
    /// ([`CostFloors::with_history`]), else [`CostFloors::to_go`].
    pub fn to_go_after(
        &self,
        region: usize,
        node: NodeId,
        arrival: crate::EdgeId,
        edges: usize,
    ) -> f64 {
        match &self.history {
            Some(history) if edges >= 1 => history.to_go(edges, region, arrival),
            // Lowered as the history floors are, so that a key never falls from the start
            // label to its children (the exact search's A*-order stop needs it).
            Some(_) => self.to_go(region, node) * (1.0 - ROUNDING),
            None => self.to_go(region, node),
        }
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
        least_over_sources(roadmap, sources, region, |s| self.to_go(region, s))
    }

    /// [`CostFloors::from_sources`] for a motion that continues a robot's trajectory: at
    /// every source but `first` (the node of the initial belief) the belief arrived over
    /// one of the node's incoming edges, so the history floors of a walk of at least one
    /// edge apply there (the least over those edges); at `first`, the per-node floor.
    /// Without history floors, the same as [`CostFloors::from_sources`].
    pub fn from_sources_after(
        &self,
        roadmap: &Roadmap,
        sources: &[NodeId],
        region: usize,
        first: NodeId,
    ) -> f64 {
        let Some(history) = &self.history else {
            return self.from_sources(roadmap, sources, region);
        };
        least_over_sources(roadmap, sources, region, |s| {
            if s == first {
                self.to_go(region, s)
            } else {
                history.to_go_arrived(region, s)
            }
        })
    }
}

/// The least of `floor` over `sources`, zero at a source that is an instantiation of
/// `region` (the motion may be empty).
fn least_over_sources(
    roadmap: &Roadmap,
    sources: &[NodeId],
    region: usize,
    floor: impl Fn(NodeId) -> f64,
) -> f64 {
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
                floor(s)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The belief on arrival over edge `id` when leaving with Σ = 0 on the edge's own heading:
/// its covariance is a lower bound for any start covariance and arrival heading (a turn
/// only adds noise).
fn edge_floor<E: Estimator>(roadmap: &Roadmap, prepared: &Prepared<E>, id: usize) -> Belief {
    let e = &roadmap.edges[id];
    let at = nalgebra::Vector3::new(e.drive.from.x, e.drive.from.y, e.drive.heading);
    prepared.propagate(roadmap, &Belief::new(at, Matrix3::zeros()), id)
}
