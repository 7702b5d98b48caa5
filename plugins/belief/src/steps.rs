//! Navigation actions answered one roadmap edge at a time (`alternatives=steps`, ABI 1.2
//! `evaluate_steps`): the task search then runs the motion search itself.
//!
//! From a belief at node `v` (an action's start state, or an in-progress state), the
//! steps are, in this order:
//! - when at least one edge was driven, `v` is an instantiation of the target region and
//!   trace(Σ) ≤ η: the *finished* step, whose values are the walk's cost with the
//!   terminal term (`external`) and trace(Σ) (`bound`), and whose state is the belief at
//!   `v`, as an alternative of the per-action searches would answer;
//! - for every outgoing edge `e` of `v` (roadmap order) whose summed collision risk stays
//!   within the budget: the walk one edge further, in progress, with the belief propagated
//!   over `e`, the cost so far plus `e`'s arrival cost as `external` (and 0 as `bound`),
//!   and as remaining bound the cost floor from `e`'s head to the region
//!   ([`CostFloors::to_go_after`], 0 at an instantiation, ∞ where no walk reaches it),
//!   weighted by the request. The walks on do not depend on the target (the planner shares
//!   them between the actions of one start, `tmpnav_task`'s `stepwise.rs`); only the
//!   finished step and the remaining bounds do.
//!
//! These are exactly the moves of the exact search's labels (`tmpnav_prm`'s `exact.rs`),
//! so the walks a stepwise action can take are every walk of at least one edge that ends
//! at an instantiation within η and within the budget, each at the cost the exact search
//! gives it.

use std::cell::RefCell;
use std::rc::Rc;

use tmpnav_ekf::Belief;
use tmpnav_prm::{CostFloors, MotionCost, NodeId, Prepared, Roadmap};

use crate::state::{BeliefState, InProgress, STATE_LEN};
use tmpnav_abi::{MotionPlan, Step, StepFamily, Waypoint};

/// What the steps of one call need of the engine.
pub struct StepContext<'a, E: tmpnav_ekf::Estimator> {
    /// The roadmap.
    pub roadmap: &'a Roadmap,
    /// Its prepared edges (maximum-likelihood transfer).
    pub prepared: &'a Prepared<E>,
    /// The cost floors (with history when the exact search has them).
    pub floors: &'a CostFloors,
    /// Bound η on the goal trace.
    pub eta: f64,
    /// The collision budget per action (∞ for none).
    pub budget: f64,
    /// An id of the engine, unique in the process (the per-thread cache of moves is keyed
    /// by it).
    pub engine_id: u64,
}

/// The steps from `state` (an action's start state or an in-progress one) towards region
/// `target`, weighed with `weights` (the request's: `external`, `bound`), with motion
/// plans when `plans`; `label` names a node for motion plans.
pub fn steps<E: tmpnav_ekf::Estimator>(
    context: &StepContext<'_, E>,
    cost: &impl MotionCost,
    state: &[u8],
    target: usize,
    weights: &[f64],
    plans: bool,
    label: impl Fn(NodeId) -> String,
) -> Result<Vec<Step>, String> {
    let roadmap = context.roadmap;
    let walk = walk_of(roadmap, state)?;
    let instances = roadmap
        .instances
        .get(target)
        .ok_or_else(|| format!("region {target} is not on the roadmap"))?;
    // The remaining bound weighs `external` only (`bound`'s least value is 0); a negative
    // weight would make it unsound, so it then claims nothing.
    let weight = match weights {
        [w, b] if *w >= 0.0 && *b >= 0.0 => *w,
        _ => 0.0,
    };
    let node = walk.at.node;
    let belief = walk.at.belief;
    let here = waypoint(node, &belief);
    let mut out = Vec::with_capacity(roadmap.outgoing[node].len() + 1);
    if walk.edges >= 1 && instances.contains(&node) && belief.trace() <= context.eta {
        let position = |v: NodeId| roadmap.nodes[v].position;
        let terminal = cost.terminal(&position(walk.leg_start), &position(node), &belief);
        out.push(Step {
            feasible: true,
            values: vec![walk.cost + terminal, belief.trace()],
            state: walk.at.encode(),
            motion_plan: plans.then(|| MotionPlan {
                instantiation: label(node),
                waypoints: vec![here.clone()],
            }),
            remaining_bound: 0.0,
            finished: true,
        });
    }
    let moves = moves_from(context, node, &belief, &state[..STATE_LEN]);
    for &(e, next, edge_risk) in moves.iter() {
        let edge = &roadmap.edges[e];
        let risk = walk.risk + edge_risk;
        if risk > context.budget {
            continue; // no continuation lowers the risk
        }
        let driven = walk.edges + 1;
        let floor = if instances.contains(&edge.to) {
            0.0
        } else {
            let level = usize::try_from(driven).unwrap_or(usize::MAX);
            context.floors.to_go_after(target, edge.to, e, level)
        };
        let so_far = walk.cost + cost.arrival(edge.length(), &next);
        let reached = InProgress {
            at: BeliefState {
                node: edge.to,
                belief: next,
            },
            arrival: e,
            leg_start: walk.leg_start,
            edges: driven,
            cost: so_far,
            risk,
        };
        out.push(Step {
            feasible: true,
            values: vec![so_far, 0.0],
            state: reached.encode(),
            motion_plan: plans.then(|| MotionPlan {
                instantiation: String::new(),
                waypoints: vec![here.clone(), waypoint(edge.to, &next)],
            }),
            // ∞ where the region cannot be reached from there; a zero weight claims 0.
            remaining_bound: if weight == 0.0 {
                0.0
            } else {
                weight * floor.max(0.0)
            },
            finished: false,
        });
    }
    Ok(out)
}

/// The steps from `state` towards every `(target region, weights)` of `targets` at once
/// (ABI 1.4's step family): the moves and the walks on computed once, the remaining
/// bound of each walk per target (`bounds[c * walks + w]`) and each target's finished
/// step, which [`steps`] answers one target at a time (written apart, and compared with
/// this in the crate's tests).
pub fn family<E: tmpnav_ekf::Estimator>(
    context: &StepContext<'_, E>,
    cost: &impl MotionCost,
    state: &[u8],
    targets: &[(usize, &[f64])],
    plans: bool,
    label: impl Fn(NodeId) -> String,
) -> Result<StepFamily, String> {
    let roadmap = context.roadmap;
    let walk = walk_of(roadmap, state)?;
    // Per target its instantiations and the weight of its remaining bound: `external`
    // only (`bound`'s least value is 0); a negative weight would make it unsound, so it
    // then claims nothing.
    let regions = targets
        .iter()
        .map(|&(target, weights)| {
            let instances = roadmap
                .instances
                .get(target)
                .ok_or_else(|| format!("region {target} is not on the roadmap"))?;
            let weight = match weights {
                [w, b] if *w >= 0.0 && *b >= 0.0 => *w,
                _ => 0.0,
            };
            Ok((target, instances.as_slice(), weight))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let node = walk.at.node;
    let belief = walk.at.belief;
    let here = waypoint(node, &belief);
    let mut finished = Vec::new();
    let mut finished_counts = Vec::with_capacity(regions.len());
    // The finished step is the same for every target that ends here but for its motion
    // plan's label; its values and state are computed once.
    let mut ending: Option<(Vec<f64>, Vec<u8>)> = None;
    for &(_, instances, _) in &regions {
        if walk.edges >= 1 && instances.contains(&node) && belief.trace() <= context.eta {
            let (values, state) = ending.get_or_insert_with(|| {
                let position = |v: NodeId| roadmap.nodes[v].position;
                let terminal = cost.terminal(&position(walk.leg_start), &position(node), &belief);
                (vec![walk.cost + terminal, belief.trace()], walk.at.encode())
            });
            finished.push(Step {
                feasible: true,
                values: values.clone(),
                state: state.clone(),
                motion_plan: plans.then(|| MotionPlan {
                    instantiation: label(node),
                    waypoints: vec![here.clone()],
                }),
                remaining_bound: 0.0,
                finished: true,
            });
            finished_counts.push(1);
        } else {
            finished_counts.push(0);
        }
    }
    let moves = moves_from(context, node, &belief, &state[..STATE_LEN]);
    let mut walks = Vec::with_capacity(moves.len());
    // Walk-major while collecting (one column per walk), transposed below.
    let mut columns: Vec<f64> = Vec::with_capacity(moves.len() * regions.len());
    for &(e, next, edge_risk) in moves.iter() {
        let edge = &roadmap.edges[e];
        let risk = walk.risk + edge_risk;
        if risk > context.budget {
            continue; // no continuation lowers the risk
        }
        let driven = walk.edges + 1;
        let level = usize::try_from(driven).unwrap_or(usize::MAX);
        for &(target, instances, weight) in &regions {
            // ∞ where the region cannot be reached from there; a zero weight claims 0.
            let bound = if weight == 0.0 || instances.contains(&edge.to) {
                0.0
            } else {
                weight
                    * context
                        .floors
                        .to_go_after(target, edge.to, e, level)
                        .max(0.0)
            };
            columns.push(bound);
        }
        let so_far = walk.cost + cost.arrival(edge.length(), &next);
        let reached = InProgress {
            at: BeliefState {
                node: edge.to,
                belief: next,
            },
            arrival: e,
            leg_start: walk.leg_start,
            edges: driven,
            cost: so_far,
            risk,
        };
        walks.push(Step {
            feasible: true,
            values: vec![so_far, 0.0],
            state: reached.encode(),
            motion_plan: plans.then(|| MotionPlan {
                instantiation: String::new(),
                waypoints: vec![here.clone(), waypoint(edge.to, &next)],
            }),
            // Per target in `bounds`; the least of them here.
            remaining_bound: 0.0,
            finished: false,
        });
    }
    let (n_walks, n_targets) = (walks.len(), regions.len());
    let mut bounds = vec![0.0; n_walks * n_targets];
    for w in 0..n_walks {
        for c in 0..n_targets {
            bounds[c * n_walks + w] = columns[w * n_targets + c];
        }
    }
    for (w, walk) in walks.iter_mut().enumerate() {
        walk.remaining_bound = (0..n_targets)
            .map(|c| bounds[c * n_walks + w])
            .fold(f64::INFINITY, f64::min);
    }
    Ok(StepFamily {
        walks,
        bounds,
        finished,
        finished_counts,
    })
}

/// The walk `state` stands for: an in-progress state as it is, an action's start state as
/// a walk of no edges from its node.
fn walk_of(roadmap: &Roadmap, state: &[u8]) -> Result<InProgress, String> {
    let (nodes, edges) = (roadmap.nodes.len(), roadmap.edges.len());
    if state.len() == STATE_LEN {
        let at = BeliefState::decode(state, nodes)?;
        Ok(InProgress {
            at,
            arrival: 0,
            leg_start: at.node,
            edges: 0,
            cost: 0.0,
            risk: 0.0,
        })
    } else {
        InProgress::decode(state, nodes, edges)
    }
}

/// One edge out of a node: the edge, the belief propagated over it, and its collision
/// risk from the belief at its tail (0 without a budget).
type Move = (usize, Belief, f64);

/// The engine's id, a belief's bytes, and the moves from it.
type CachedMoves = (u64, Vec<u8>, Rc<[Move]>);

thread_local! {
    /// The moves from the last belief asked on this thread, with the roadmap they belong
    /// to and the belief's bytes: the planner asks the steps of one in-progress state once
    /// per action that shares the walk (every target of one start), in a row, and the
    /// moves do not depend on the target.
    static LAST_MOVES: RefCell<Option<CachedMoves>> = const { RefCell::new(None) };
}

/// The moves out of `node` from `belief` (whose encoded bytes are `key`), computed once
/// for consecutive calls from the same belief.
fn moves_from<E: tmpnav_ekf::Estimator>(
    context: &StepContext<'_, E>,
    node: NodeId,
    belief: &Belief,
    key: &[u8],
) -> Rc<[Move]> {
    let roadmap = context.roadmap;
    let map_id = context.engine_id;
    if let Some(hit) = LAST_MOVES.with_borrow(|last| {
        last.as_ref()
            .filter(|(id, bytes, _)| *id == map_id && bytes.as_slice() == key)
            .map(|(_, _, moves)| Rc::clone(moves))
    }) {
        return hit;
    }
    let moves: Rc<[Move]> = roadmap.outgoing[node]
        .iter()
        .map(|&e| {
            let risk = if context.budget.is_finite() {
                context.prepared.risk(roadmap, belief, e)
            } else {
                0.0
            };
            (e, context.prepared.propagate(roadmap, belief, e), risk)
        })
        .collect();
    LAST_MOVES.with_borrow_mut(|last| *last = Some((map_id, key.to_vec(), Rc::clone(&moves))));
    moves
}

fn waypoint(node: NodeId, belief: &Belief) -> Waypoint {
    Waypoint {
        pose: [belief.mean.x, belief.mean.y, belief.mean.z],
        covariance: std::array::from_fn(|i| belief.cov[(i / 3, i % 3)]),
        node: Some(node as u64),
    }
}
