//! The node registry: every node generated, the duplicate index over (state, attachment
//! state key) and the dominance classes over (state, dominance key).

use super::FastMap;
use crate::attachment::AttachmentState;
use crate::task::{OpId, State};
use foldhash::fast::RandomState;
use std::hash::BuildHasher;

/// One search node.
pub(super) struct Node {
    pub(super) state: State,
    pub(super) att: AttachmentState,
    pub(super) att_key: Vec<u8>,
    pub(super) parent: usize,
    pub(super) op: OpId,
    pub(super) g: f64,
    pub(super) h: f64,
    /// Whether `h` is the node's own value; a lazy search's successors carry their
    /// parent's until they are popped.
    pub(super) h_known: bool,
    pub(super) time: f64,
    pub(super) length: u32,
    pub(super) duration: f64,
    pub(super) indirect: Option<Vec<f64>>,
    pub(super) alternative: Option<usize>,
    /// [`crate::attachment::Attachment::dominance_key`] of `att` (empty while dominance pruning is off).
    pub(super) dominance_key: Vec<u8>,
    pub(super) open: bool,
    /// Set on a node inside an action planned stepwise ([`super::stepwise`]): its state is
    /// the action's mid state (start effects applied) and its only successors are the
    /// action's next steps.
    pub(super) progress: Option<Progress>,
    /// On a node that ended a stepwise action: the action's steps, recorded when the node
    /// was reached (an in-progress node may later be rewritten by a cheaper path).
    pub(super) walk: Option<std::sync::Arc<[super::StepTaken]>>,
}

/// What an in-progress node of a stepwise action remembers of the action.
#[derive(Debug, Clone)]
pub(super) struct Progress {
    /// The operators the walk may still end as (its family, `stepwise.rs`).
    pub(super) members: std::sync::Arc<[Member]>,
    /// The node the action started from, and its g, time and plan length then.
    pub(super) start: usize,
    pub(super) g: f64,
    pub(super) time: f64,
    pub(super) length: u32,
    /// The action's duration and the cost terms of its start effects.
    pub(super) duration: f64,
    pub(super) start_cost: f64,
    /// The least step cost of a member with zero values (what an in-progress g adds the
    /// weighted values so far to).
    pub(super) base: f64,
    /// Whether an operator of the family was preferred where the action started.
    pub(super) preferred: bool,
    /// Bytes of the key tag at the end of the node's attachment key (which nodes of the
    /// action share, `stepwise.rs`).
    pub(super) tag_len: usize,
}

/// An operator a walk in progress may end as.
#[derive(Debug, Clone, Copy)]
pub(super) struct Member {
    pub(super) op: crate::task::OpId,
    /// The heuristic value of the state it ends in (its facts do not depend on the walk).
    pub(super) h_after: f64,
    /// Its step cost from the start with zero values.
    pub(super) base: f64,
}

/// The parent of the initial node.
pub(super) const NO_PARENT: usize = usize::MAX;
/// Estimated bytes of a node besides its state and keys.
pub(super) const NODE_OVERHEAD: u64 = 160;

fn node_hash(hasher: &RandomState, state: &State, key: &[u8]) -> u64 {
    hasher.hash_one((state, key))
}

/// The hash of a dominance class: the state (facts and fluents) and the dominance key,
/// so that finding a new node's class costs one lookup however many classes its facts
/// have.
fn core_hash(hasher: &RandomState, state: &State, dominance_key: &[u8]) -> u64 {
    hasher.hash_one((state, dominance_key))
}

/// The nodes of one state (facts and fluents) and one [`crate::attachment::Attachment::dominance_key`], for
/// dominance tests: a representative node of that class, and every node of it with its
/// cost `g` when it was stored, in
/// order of that cost, so that a new node is compared only with those no costlier than
/// itself. (A node reopened at a lower cost keeps its old place: it is then compared a
/// little less often, which loses pruning, never soundness.)
struct DominanceGroup {
    representative: usize,
    by_cost: Vec<(f64, usize)>,
    /// The node that pruned a new node of this group most recently: tried first, since
    /// one good state prunes many (it changes which node prunes, never whether one does).
    last_pruner: Option<usize>,
}

impl DominanceGroup {
    fn insert(&mut self, g: f64, id: usize) {
        let at = self.by_cost.partition_point(|&(other, _)| other <= g);
        self.by_cost.insert(at, (g, id));
    }

    /// The nodes stored with a cost of at most `g`.
    fn no_costlier_than(&self, g: f64) -> impl Iterator<Item = usize> + '_ {
        self.by_cost
            .iter()
            .take_while(move |&&(other, _)| other <= g)
            .map(|&(_, id)| id)
    }
}

/// The group of `state` and dominance key `key` among the groups of one state hash.
fn same_state<'g>(
    groups: &'g mut [DominanceGroup],
    nodes: &[Node],
    state: &State,
    key: &[u8],
) -> Option<&'g mut DominanceGroup> {
    groups.iter_mut().find(|g| {
        let n = &nodes[g.representative];
        n.state == *state && n.dominance_key == key
    })
}

/// `min over open (g + h_admissible)` (deferred entries included), and the incumbent's g: a lower bound on the optimum
/// in the minimised sense, without the initial metric value added.
pub(super) fn open_bound(
    nodes: &[Node],
    pending: &[super::deferred_calls::Pending],
    admissible: bool,
    incumbent: Option<usize>,
) -> Option<f64> {
    let mut bound = f64::INFINITY;
    for n in nodes.iter().filter(|n| n.open) {
        bound = bound.min(n.g + if admissible && n.h_known { n.h } else { 0.0 });
    }
    for p in pending.iter().filter(|p| p.open) {
        bound = bound.min(p.g + if admissible { p.h } else { 0.0 });
    }
    if let Some(i) = incumbent {
        bound = bound.min(nodes[i].g);
    }
    bound.is_finite().then_some(bound)
}

/// Every node generated, indexed for duplicate detection and for dominance tests.
pub(super) struct Registry {
    /// The nodes, by id (the initial node is 0).
    pub(super) nodes: Vec<Node>,
    hasher: RandomState,
    index: FastMap<u64, Vec<usize>>,
    // Nodes grouped by exact state (facts and fluents) and dominance key, for dominance:
    // one lookup and equality test find the group, then only attachment states are
    // compared.
    by_core: FastMap<u64, Vec<DominanceGroup>>,
}

impl Registry {
    pub(super) fn new() -> Self {
        Registry {
            nodes: Vec::new(),
            hasher: RandomState::default(),
            index: FastMap::default(),
            by_core: FastMap::default(),
        }
    }

    /// The node of `state` and attachment state key `key`, in progress of a stepwise
    /// action or not as `in_progress` says, if one was generated.
    pub(super) fn find(&self, state: &State, key: &[u8], in_progress: bool) -> Option<usize> {
        let hash = node_hash(&self.hasher, state, key);
        self.index.get(&hash).and_then(|ids| {
            ids.iter().copied().find(|&i| {
                let n = &self.nodes[i];
                n.state == *state && n.att_key == key && n.progress.is_some() == in_progress
            })
        })
    }

    /// The dominance group of `state` and dominance class `class`, if one was stored.
    fn group(&self, state: &State, class: &[u8]) -> Option<&DominanceGroup> {
        let core = core_hash(&self.hasher, state, class);
        self.by_core.get(&core)?.iter().find(|grp| {
            let n = &self.nodes[grp.representative];
            n.state == *state && n.dominance_key == class
        })
    }

    /// [`Registry::group`], to change.
    fn group_mut(&mut self, state: &State, class: &[u8]) -> Option<&mut DominanceGroup> {
        let core = core_hash(&self.hasher, state, class);
        same_state(self.by_core.get_mut(&core)?, &self.nodes, state, class)
    }

    /// The stored nodes of `state` and dominance class `class` whose cost was at most `g`
    /// when they were stored, cheapest first (the last pruner of the class first of all).
    pub(super) fn no_costlier_than(&self, state: &State, class: &[u8], g: f64) -> Vec<usize> {
        self.group(state, class)
            .map(|group| {
                let mut ids: Vec<usize> = group.no_costlier_than(g).collect();
                if let Some(p) = group.last_pruner
                    && let Some(at) = ids.iter().position(|&i| i == p)
                {
                    ids[..=at].rotate_right(1);
                }
                ids
            })
            .unwrap_or_default()
    }

    /// The stored nodes of `state` and dominance class `class` whose cost was above `g`
    /// when they were stored.
    pub(super) fn costlier_than(&self, state: &State, class: &[u8], g: f64) -> Vec<usize> {
        self.group(state, class)
            .map(|group| {
                let at = group.by_cost.partition_point(|&(other, _)| other <= g);
                group.by_cost[at..].iter().map(|&(_, id)| id).collect()
            })
            .unwrap_or_default()
    }

    /// Take the nodes `gone` out of the dominance class of `state` and `class` (they stay
    /// nodes; they are only no longer compared with).
    pub(super) fn forget(&mut self, state: &State, class: &[u8], gone: &[usize]) {
        if let Some(group) = self.group_mut(state, class) {
            group.by_cost.retain(|(_, id)| !gone.contains(id));
        }
    }

    /// Remember that `pruner` pruned a new node of `state` and dominance class `class`.
    pub(super) fn note_pruner(&mut self, state: &State, class: &[u8], pruner: usize) {
        if let Some(group) = self.group_mut(state, class) {
            group.last_pruner = Some(pruner);
        }
    }

    /// Store a new node (not a duplicate) and index it; returns its id.
    pub(super) fn insert(&mut self, node: Node) -> usize {
        let new_id = self.nodes.len();
        let g = node.g;
        let hash = node_hash(&self.hasher, &node.state, &node.att_key);
        let core = core_hash(&self.hasher, &node.state, &node.dominance_key);
        self.nodes.push(node);
        self.index.entry(hash).or_default().push(new_id);
        let groups = self.by_core.entry(core).or_default();
        match same_state(
            groups,
            &self.nodes,
            &self.nodes[new_id].state,
            &self.nodes[new_id].dominance_key,
        ) {
            Some(group) => group.insert(g, new_id),
            None => groups.push(DominanceGroup {
                representative: new_id,
                by_cost: vec![(g, new_id)],
                last_pruner: None,
            }),
        }
        new_id
    }
}
