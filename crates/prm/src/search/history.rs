//! Cost floors that know a walk's last edge and how many edges it has: far tighter than
//! the per-node floors of [`CostFloors::new`], which let every edge start from Σ = 0.
//!
//! A walk's covariance at a node is never back at zero: it arrived over some edge `e`,
//! after a turn, from a covariance that itself arrived over an edge. So, with `P_e` the
//! propagation over edge `e` (prediction along it and the update at its head) and `T(e, o)`
//! the turn noise from `e`'s heading onto edge `o`:
//!
//! * `A¹(o) = P_o(0)` bounds, in the Loewner order, the covariance of every walk of at
//!   least one edge whose last edge is `o` (the EKF is monotone for a fixed linearisation
//!   and a turn only adds noise);
//! * `Aʲ⁺¹(o) = meet { P_o(Aʲ(e) + T(e, o)) : e an edge into o's tail }` bounds every walk
//!   of at least `j + 1` edges whose last edge is `o`, where `meet` is any covariance below
//!   all of them (a Loewner lower bound of a set: below, a cheap one).
//!
//! The cost to go of a walk at level `j` (at least `j` edges; the top level `K` stands for
//! `K` or more) that arrived over `e`, continuing over `o`, is at least
//! `arrival(P_o(Aʲ(e) + T(e, o)))`, its level then `min(j + 1, K)`; a Dijkstra over edge
//! states at level `K` and one backward pass per lower level give the floors. They are
//! consistent (a label's key never falls along an edge), so the exact search keeps its
//! A*-order stop and its error bound with them (whose proof needs only that `to_go` is a
//! lower bound of each label's own continuation, and the stop that keys never fall).
//! On the office at d = 0.5 (ε = 0.1) the cheapest-walk searches from the start create
//! 1.1–5.4× fewer labels with them (c1: 30,001 → 14,792; c3: 5,052 → 928; c6–c9, behind
//! dark stretches the floors cannot see: about 1.1×); a prototype of the same bound with
//! three to six levels raised the floor from the start from 7–43 % of the cheapest walk's
//! cost to 15–78 %.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::{Matrix3, Vector3};
use tmpnav_ekf::{Belief, Estimator};

use super::Open;
use crate::{EdgeId, cost::MotionCost, prepared::Prepared, roadmap::Roadmap};

/// The number of levels. Office, d = 0.5, config4, cheapest walks from the start to each
/// region (ε = 0.1): one level leaves 1.2–1.8× the labels of two on five of the eleven
/// regions; three or eight give counts within 25 % of two's, lower on some regions and
/// higher on others (ε-pruning depends on the order labels come), for 1.3× and 6× the
/// computing time.
pub(super) const HISTORY_LEVELS: usize = 2;

/// Rounding allowance: every floor is lowered by this relative amount, so that the
/// eigen-decompositions and propagations behind it can never lift it above a true cost.
pub(super) const ROUNDING: f64 = 1e-9;

/// Floors of the cost to go per (level, region, arrival edge); see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct HistoryFloors {
    /// `to_go[j - 1][r][e]`: the floor of continuing along at least one edge to region `r`
    /// for a walk of at least `j` edges (exactly `j` below the top level) that arrived
    /// over `e`.
    to_go: Vec<Vec<Vec<f64>>>,
    /// `arrived[r][v]`: the least level-1 floor to region `r` over the edges into `v`,
    /// what any belief that reached `v` over an edge has at least to go.
    arrived: Vec<Vec<f64>>,
}

impl HistoryFloors {
    /// The levels (the top one stands for walks of that many edges or more).
    pub(super) fn levels(&self) -> usize {
        self.to_go.len()
    }

    /// The floor for region `r` of a walk at `level` (≥ 1) that arrived over `edge`.
    pub(super) fn to_go(&self, level: usize, r: usize, edge: EdgeId) -> f64 {
        let level = level.clamp(1, self.levels());
        self.to_go[level - 1]
            .get(r)
            .and_then(|row| row.get(edge))
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// The least floor to region `r` of a walk of at least one edge that ends at `node`
    /// (over any of its incoming edges).
    pub(super) fn to_go_arrived(&self, r: usize, node: crate::NodeId) -> f64 {
        self.arrived
            .get(r)
            .and_then(|row| row.get(node))
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// Computes the floors of `cost` on `roadmap` with `levels` levels (≥ 1), on `threads`
    /// threads.
    pub(super) fn new<E: Estimator + Sync>(
        roadmap: &Roadmap,
        prepared: &Prepared<E>,
        cost: &impl MotionCost,
        levels: usize,
        threads: usize,
    ) -> Self {
        let levels = levels.max(1);
        let edges = roadmap.edges.len();
        let mut incoming = vec![Vec::new(); roadmap.nodes.len()];
        for (id, e) in roadmap.edges.iter().enumerate() {
            incoming[e.to].push(id);
        }
        // `slot[o]`: o's index among its tail's outgoing edges (pairs (e, o) are stored
        // per e in the order of `outgoing[e.to]`).
        let mut slot = vec![0; edges];
        for list in &roadmap.outgoing {
            for (i, &o) in list.iter().enumerate() {
                slot[o] = i;
            }
        }
        let propagate = |cov: Matrix3<f64>, o: EdgeId| -> Belief {
            let drive = &roadmap.edges[o].drive;
            let at = Vector3::new(drive.from.x, drive.from.y, drive.heading);
            prepared.propagate(roadmap, &Belief::new(at, cov), o)
        };
        let turn = |e: EdgeId, o: EdgeId| -> Matrix3<f64> {
            prepared
                .estimator
                .turn_noise(roadmap.edges[e].drive.heading, &roadmap.edges[o].drive)
                .unwrap_or_else(Matrix3::zeros)
        };
        // The covariance bounds A¹ … Aᴷ per edge.
        let mut bounds: Vec<Vec<Matrix3<f64>>> = vec![parallel_map(edges, threads, |o| {
            propagate(Matrix3::zeros(), o).cov
        })];
        for _ in 1..levels {
            let below = &bounds[bounds.len() - 1];
            let next = parallel_map(edges, threads, |o| {
                incoming[roadmap.edges[o].from]
                    .iter()
                    .map(|&e| propagate(below[e] + turn(e, o), o).cov)
                    .reduce(|x, y| meet(&x, &y))
                    // No walk of two edges ends over `o`: the bound is never used.
                    .unwrap_or(below[o])
            });
            bounds.push(next);
        }
        // Per level, the floor of each pair (e, o): (arrival, arrival + terminal).
        let pair_costs = |bound: &[Matrix3<f64>]| -> Vec<Vec<(f64, f64)>> {
            parallel_map(edges, threads, |e| {
                roadmap.outgoing[roadmap.edges[e].to]
                    .iter()
                    .map(|&o| {
                        let b = propagate(bound[e] + turn(e, o), o);
                        let step = cost.arrival(roadmap.edges[o].length(), &b).max(0.0);
                        (step, step + cost.terminal_belief_floor(&b).max(0.0))
                    })
                    .collect()
            })
        };
        let regions = roadmap.instances.len();
        let is_goal: Vec<Vec<bool>> = roadmap
            .instances
            .iter()
            .map(|list| {
                let mut goal = vec![false; roadmap.nodes.len()];
                for &g in list {
                    goal[g] = true;
                }
                goal
            })
            .collect();
        let mut to_go = vec![Vec::new(); levels];
        // The top level: a Dijkstra over edge states on the reversed pairs.
        let top = pair_costs(&bounds[levels - 1]);
        to_go[levels - 1] = (0..regions)
            .map(|r| {
                let mut dist = vec![f64::INFINITY; edges];
                for (e, pairs) in top.iter().enumerate() {
                    for (&o, &(_, end)) in roadmap.outgoing[roadmap.edges[e].to].iter().zip(pairs) {
                        if is_goal[r][roadmap.edges[o].to] {
                            dist[e] = dist[e].min(end);
                        }
                    }
                }
                let mut open: BinaryHeap<Reverse<Open>> = dist
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.is_finite())
                    .map(|(e, d)| Reverse(Open(*d, e)))
                    .collect();
                while let Some(Reverse(Open(d, o))) = open.pop() {
                    if d > dist[o] {
                        continue;
                    }
                    for &e in &incoming[roadmap.edges[o].from] {
                        let nd = top[e][slot[o]].0 + d;
                        if nd < dist[e] {
                            dist[e] = nd;
                            open.push(Reverse(Open(nd, e)));
                        }
                    }
                }
                dist
            })
            .collect();
        drop(top);
        // Lower levels: one step, then the level above.
        for level in (0..levels - 1).rev() {
            let pairs = pair_costs(&bounds[level]);
            let above = &to_go[level + 1];
            let rows: Vec<Vec<f64>> = (0..regions)
                .map(|r| {
                    (0..edges)
                        .map(|e| {
                            roadmap.outgoing[roadmap.edges[e].to]
                                .iter()
                                .zip(&pairs[e])
                                .map(|(&o, &(step, end))| {
                                    let on = step + above[r][o];
                                    if is_goal[r][roadmap.edges[o].to] {
                                        on.min(end)
                                    } else {
                                        on
                                    }
                                })
                                .fold(f64::INFINITY, f64::min)
                        })
                        .collect()
                })
                .collect();
            to_go[level] = rows;
        }
        for row in to_go.iter_mut().flatten().flatten() {
            *row *= 1.0 - ROUNDING;
        }
        let arrived = to_go[0]
            .iter()
            .map(|row| {
                let mut least = vec![f64::INFINITY; roadmap.nodes.len()];
                for (e, &floor) in row.iter().enumerate() {
                    let head = roadmap.edges[e].to;
                    least[head] = least[head].min(floor);
                }
                least
            })
            .collect();
        Self { to_go, arrived }
    }
}

/// A covariance below both `x` and `y` in the Loewner order (both symmetric PSD): the
/// smaller when they are ordered; else `x − (x − y)₊`, which is below both (`(x − y)₊`
/// is above `x − y` and above 0) when it is PSD; else the larger in trace of `c·x` and
/// `c'·y` scaled down until below the other; else zero.
fn meet(x: &Matrix3<f64>, y: &Matrix3<f64>) -> Matrix3<f64> {
    // A non-finite covariance (never one of the filter's) would keep the eigen-solver
    // iterating; zero is below every covariance.
    if !(x.iter().chain(y.iter()).all(|v| v.is_finite())) {
        return Matrix3::zeros();
    }
    let difference = (x - y).symmetric_eigen();
    let values = difference.eigenvalues;
    if values.iter().all(|&v| v >= 0.0) {
        return *y;
    }
    if values.iter().all(|&v| v <= 0.0) {
        return *x;
    }
    let mut positive = Matrix3::zeros();
    for i in 0..3 {
        if values[i] > 0.0 {
            let u = difference.eigenvectors.column(i);
            positive += values[i] * u * u.transpose();
        }
    }
    let lowered = x - positive;
    let lowered = (lowered + lowered.transpose()) * 0.5;
    if lowered.symmetric_eigenvalues().min() >= 0.0 {
        return lowered;
    }
    let scaled_x = x * scale_below(x, y);
    let scaled_y = y * scale_below(y, x);
    if scaled_x.trace() >= scaled_y.trace() {
        scaled_x
    } else {
        scaled_y
    }
}

/// The largest `c` in [0, 1] with `c·x ⪯ y` (the least generalised eigenvalue of (y, x)),
/// lowered by the rounding allowance; 0 when `x` is singular.
fn scale_below(x: &Matrix3<f64>, y: &Matrix3<f64>) -> f64 {
    let Some(cholesky) = x.cholesky() else {
        return 0.0;
    };
    let l = cholesky.l();
    let Some(l_inv) = l.try_inverse() else {
        return 0.0;
    };
    let m = l_inv * y * l_inv.transpose();
    let m = (m + m.transpose()) * 0.5;
    (m.symmetric_eigenvalues().min() * (1.0 - ROUNDING)).clamp(0.0, 1.0)
}

/// `(0..n).map(f)` on up to `threads` threads, in order (the roadmap build's pool-free
/// parallel map).
fn parallel_map<T: Send>(n: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let ids: Vec<usize> = (0..n).collect();
    crate::parallel::parallel_map(&ids, threads, |&i| f(i))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn psd_le(a: &Matrix3<f64>, b: &Matrix3<f64>) -> bool {
        (b - a).symmetric_eigenvalues().min() >= -1e-12
    }

    #[test]
    fn the_meet_is_below_both() {
        let cases = [
            (
                Matrix3::new(1.0, 0.2, 0.0, 0.2, 0.5, 0.1, 0.0, 0.1, 0.3),
                Matrix3::new(0.4, -0.1, 0.0, -0.1, 0.9, 0.0, 0.0, 0.0, 0.2),
            ),
            (
                Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.1),
                Matrix3::new(1.0, -1.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.2),
            ),
            (Matrix3::identity(), Matrix3::identity() * 2.0),
        ];
        for (x, y) in cases {
            let m = meet(&x, &y);
            assert!(
                psd_le(&m, &x) && psd_le(&m, &y),
                "{m} not below {x} and {y}"
            );
            assert!(m.symmetric_eigenvalues().min() >= -1e-12, "{m} not PSD");
        }
        assert_eq!(
            meet(&Matrix3::identity(), &(Matrix3::identity() * 2.0)),
            Matrix3::identity()
        );
    }
}
