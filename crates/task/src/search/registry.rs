//! The node registry: every node generated, its state in the [`StateStore`] (facts in one
//! arena, fluent vectors interned), the duplicate index over (state, attachment state
//! key) and the dominance classes over (state, dominance key).

use super::FastMap;
use super::state_store::{Probe, StateStore};
use crate::attachment::{AttachmentState, DominanceBounds};
use crate::task::{OpId, State};
use foldhash::fast::RandomState;
use std::hash::BuildHasher;

/// One search node (its state is in the registry's [`StateStore`], by the node's id).
pub(super) struct Node {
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
    /// Bumped each time a cheaper path rewrites this in-progress node in place
    /// ([`super::stepwise`]): the nodes reached from it before then are stale.
    pub(super) generation: u32,
    /// The parent's [`Node::generation`] when this node was reached from it.
    pub(super) parent_generation: u32,
    /// Its preferred operators, when the heuristic cache does not keep them by state
    /// (without an attachment, [`super::heuristic_cache::HeuristicCache`]); else empty.
    pub(super) preferred: Vec<OpId>,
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

/// A state and key hashed once, for [`Registry::find_hashed`] and
/// [`Registry::insert_hashed`]: the [`Probe`] of the state's fluents and the hash of the
/// whole in the duplicate index.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hashed {
    probe: Probe,
    hash: u64,
}

impl Hashed {
    /// The probe of the state's fluent values this hash was made with.
    pub(super) fn probe(&self) -> Probe {
        self.probe
    }
}

/// A dominance group found by [`Registry::group_ref`]: its hash and its place among the
/// groups of that hash.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct GroupRef {
    core: u64,
    index: usize,
}

/// The hash of a state (its facts and its fluents' [`Probe::fluent_hash`]) with a key: of
/// the attachment state for the duplicate index, of the dominance class for the
/// dominance groups (so that finding a new node's class costs one lookup however many
/// classes its facts have).
fn keyed_hash(hasher: &RandomState, facts: &[u64], fluent_hash: u64, key: &[u8]) -> u64 {
    hasher.hash_one((facts, fluent_hash, key))
}

/// The nodes of one state (facts and fluents) and one [`crate::attachment::Attachment::dominance_key`], for
/// dominance tests: a representative node of that class, and every node of it with its
/// cost `g` when it was stored, in
/// order of that cost, so that a new node is compared only with those no costlier than
/// itself. (A node reopened at a lower cost keeps its old place: it is then compared a
/// little less often, which loses pruning, never soundness.)
///
/// Beside the cost order, in contiguous memory at the same positions, each member's
/// [`DominanceBounds`] (`width` lower numbers then `width` upper ones per member) and
/// whether it is in progress, so that a scan rules most members out without touching
/// their nodes or asking the attachment.
struct DominanceGroup {
    representative: usize,
    /// The members' costs when stored, ascending, and their ids at the same positions.
    costs: Vec<f64>,
    ids: Vec<usize>,
    /// Whether each member is an in-progress node of a stepwise action.
    in_progress: Vec<bool>,
    /// Each member's attachment state (shared with its node, and rewritten with it), so
    /// that a scan hands it to `dominates` without reading the node.
    atts: Vec<AttachmentState>,
    /// Whether each member has bounds of length `width` (in `bounds`); without, it is
    /// always asked.
    has_bounds: Vec<bool>,
    /// `2 · width` numbers per member: its `lo`, then its `hi` (zeros without bounds).
    bounds: Vec<f64>,
    /// The length of the bounds this group keeps: that of the first member with bounds
    /// (0 until one has some).
    width: usize,
    /// The node that pruned a new node of this group most recently: tried first, since
    /// one good state prunes many (it changes which node prunes, never whether one does).
    last_pruner: Option<usize>,
    /// Where `last_pruner` stood among the members when it was noted: a hint, checked
    /// before use (inserts and removals shift positions), that spares most scans the
    /// search for it.
    last_pruner_at: usize,
}

impl DominanceGroup {
    fn new(representative: usize) -> DominanceGroup {
        DominanceGroup {
            representative,
            costs: Vec::new(),
            ids: Vec::new(),
            in_progress: Vec::new(),
            atts: Vec::new(),
            has_bounds: Vec::new(),
            bounds: Vec::new(),
            width: 0,
            last_pruner: None,
            last_pruner_at: 0,
        }
    }

    /// The position of the last pruner among the first `split` members, if it is one of
    /// them (the hint when it still holds, else a scan).
    fn last_pruner_position(&self, split: usize) -> Option<usize> {
        let p = self.last_pruner?;
        let at = self.last_pruner_at;
        if at < split && self.ids[at] == p {
            return Some(at);
        }
        self.ids[..split].iter().position(|&i| i == p)
    }

    /// Adopt `bounds`' length as the group's width if it has none yet.
    fn widen(&mut self, bounds: Option<&DominanceBounds>) {
        if self.width == 0
            && let Some(b) = bounds
            && !b.lo.is_empty()
        {
            self.width = b.lo.len();
            // No member had bounds: all stay without.
            self.bounds = vec![0.0; self.ids.len() * 2 * self.width];
        }
    }

    /// Write `bounds` (or none) as the bounds of the member at `at`.
    fn set_bounds(&mut self, at: usize, bounds: Option<&DominanceBounds>) {
        self.widen(bounds);
        let w = self.width;
        let slot = &mut self.bounds[at * 2 * w..(at + 1) * 2 * w];
        match bounds {
            Some(b) if w > 0 && b.lo.len() == w && b.hi.len() == w => {
                slot[..w].copy_from_slice(&b.lo);
                slot[w..].copy_from_slice(&b.hi);
                self.has_bounds[at] = true;
            }
            _ => {
                slot.fill(0.0);
                self.has_bounds[at] = false;
            }
        }
    }

    fn insert(
        &mut self,
        g: f64,
        id: usize,
        in_progress: bool,
        bounds: Option<&DominanceBounds>,
        att: AttachmentState,
    ) {
        self.widen(bounds);
        let at = self.costs.partition_point(|&other| other <= g);
        self.costs.insert(at, g);
        self.ids.insert(at, id);
        self.in_progress.insert(at, in_progress);
        self.atts.insert(at, att);
        self.has_bounds.insert(at, false);
        let w = self.width;
        self.bounds
            .splice(at * 2 * w..at * 2 * w, std::iter::repeat_n(0.0, 2 * w));
        self.set_bounds(at, bounds);
    }

    /// Take the members `gone` out, keeping the order of the rest.
    fn remove(&mut self, gone: &[usize]) {
        let w2 = 2 * self.width;
        let mut kept = 0;
        for at in 0..self.ids.len() {
            if gone.contains(&self.ids[at]) {
                continue;
            }
            self.costs[kept] = self.costs[at];
            self.ids[kept] = self.ids[at];
            self.in_progress[kept] = self.in_progress[at];
            self.atts.swap(kept, at);
            self.has_bounds[kept] = self.has_bounds[at];
            self.bounds.copy_within(at * w2..(at + 1) * w2, kept * w2);
            kept += 1;
        }
        self.costs.truncate(kept);
        self.ids.truncate(kept);
        self.in_progress.truncate(kept);
        self.atts.truncate(kept);
        self.has_bounds.truncate(kept);
        self.bounds.truncate(kept * w2);
    }
}

/// Which way a scan of a [`DominanceGroup`] asks `dominates`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Direction {
    /// Whether a stored member dominates the new node: `dominates(member, new)`, possible
    /// only if `lo_member[i] <= hi_new[i]` for every `i`.
    MemberDominatesNew,
    /// Whether the new node dominates a stored member: `dominates(new, member)`, possible
    /// only if `lo_new[i] <= hi_member[i]` for every `i`.
    NewDominatesMember,
}

/// The members of one dominance group a new node is to be compared with, in the order of
/// the scan, without those its bounds rule out (counted in `ruled_out`) and without those
/// of the other kind (in progress or not). Allocates nothing.
pub(super) struct Candidates<'r> {
    group: Option<&'r DominanceGroup>,
    /// The positions `pos..end` still to visit.
    pos: usize,
    end: usize,
    /// The position visited first (the last pruner), skipped when the scan reaches it.
    first: Option<usize>,
    first_pending: bool,
    in_progress: bool,
    /// The new node's bounds, when they have the group's width.
    new: Option<&'r DominanceBounds>,
    direction: Direction,
    /// Members the bounds ruled out so far.
    pub(super) ruled_out: u64,
    /// The position in its group of the member yielded last.
    pub(super) last_at: usize,
}

impl<'r> Candidates<'r> {
    /// The attachment state of the member yielded last (that of its node).
    pub(super) fn last_att(&self) -> Option<&'r AttachmentState> {
        self.group?.atts.get(self.last_at)
    }

    /// Whether the bounds rule out the member at `at`.
    fn ruled_out_at(&self, group: &DominanceGroup, at: usize) -> bool {
        let Some(new) = self.new else {
            return false;
        };
        if !group.has_bounds[at] {
            return false;
        }
        let w = group.width;
        let member = &group.bounds[at * 2 * w..(at + 1) * 2 * w];
        let (member_lo, member_hi) = member.split_at(w);
        match self.direction {
            Direction::MemberDominatesNew => member_lo.iter().zip(&new.hi).any(|(l, h)| l > h),
            Direction::NewDominatesMember => new.lo.iter().zip(member_hi).any(|(l, h)| l > h),
        }
    }
}

impl Iterator for Candidates<'_> {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        let group = self.group?;
        loop {
            let at = if self.first_pending {
                self.first_pending = false;
                self.first?
            } else {
                if self.pos >= self.end {
                    return None;
                }
                let at = self.pos;
                self.pos += 1;
                if Some(at) == self.first {
                    continue;
                }
                at
            };
            if group.in_progress[at] != self.in_progress {
                continue;
            }
            if self.ruled_out_at(group, at) {
                self.ruled_out += 1;
                continue;
            }
            self.last_at = at;
            return Some(group.ids[at]);
        }
    }
}

/// The group of dominance key `key` whose representative's state `is_state` accepts,
/// among the groups of one hash.
fn same_state<'g>(
    groups: &'g mut [DominanceGroup],
    nodes: &[Node],
    is_state: impl Fn(usize) -> bool,
    key: &[u8],
) -> Option<&'g mut DominanceGroup> {
    groups
        .iter_mut()
        .find(|g| nodes[g.representative].dominance_key == key && is_state(g.representative))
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
    /// Their states, by node id.
    states: StateStore,
    /// The buffer [`Registry::view`] writes a node's state into.
    scratch: State,
    hasher: RandomState,
    /// The first node of each hash of (state, attachment key); the others of that hash
    /// follow in `next_same_hash`, in the order they were stored (a chain rather than a
    /// vector per hash: one allocation fewer per node, to make and to free).
    index: FastMap<u64, usize>,
    /// Per node: the next node of the same hash ([`NO_PARENT`]: none).
    next_same_hash: Vec<usize>,
    // Nodes grouped by exact state (facts and fluents) and dominance key, for dominance:
    // one lookup and equality test find the group, then only attachment states are
    // compared. Kept only when `dominance` (with an attachment; without one no node
    // can dominate another, and the groups would only cost time and memory).
    by_core: FastMap<u64, Vec<DominanceGroup>>,
    dominance: bool,
}

impl Registry {
    /// An empty registry for states shaped as `like` (every state of its task), keeping
    /// dominance classes when `dominance` (the search has an attachment); without,
    /// [`Registry::candidates`] finds none.
    pub(super) fn new(dominance: bool, like: &State) -> Self {
        Registry {
            nodes: Vec::new(),
            states: StateStore::new(like),
            scratch: like.clone(),
            hasher: RandomState::default(),
            index: FastMap::default(),
            next_same_hash: Vec::new(),
            by_core: FastMap::default(),
            dominance,
        }
    }

    /// The nodes of hash `hash`, in the order they were stored.
    fn same_hash(&self, hash: u64) -> impl Iterator<Item = usize> + '_ {
        let mut next = self.index.get(&hash).copied().unwrap_or(NO_PARENT);
        std::iter::from_fn(move || {
            (next != NO_PARENT).then(|| {
                let id = next;
                next = self.next_same_hash[id];
                id
            })
        })
    }

    /// The state of node `id`, as a new [`State`].
    pub(super) fn state(&self, id: usize) -> State {
        self.states.get(id)
    }

    /// The state of node `id`, written into a buffer the registry keeps (no allocation).
    pub(super) fn view(&mut self, id: usize) -> &State {
        self.states.load(id, &mut self.scratch);
        &self.scratch
    }

    /// `state` and attachment state key `key` hashed for the duplicate index, for
    /// [`Registry::find_hashed`] and [`Registry::insert_hashed`] (hashing a state once
    /// for both).
    pub(super) fn hash(&self, state: &State, key: &[u8]) -> Hashed {
        let probe = self.states.probe(state);
        Hashed {
            probe,
            hash: keyed_hash(&self.hasher, &state.bits, probe.fluent_hash, key),
        }
    }

    /// The node of `state` and attachment state key `key`, in progress of a stepwise
    /// action or not as `in_progress` says, if one was generated; `hashed` is
    /// [`Registry::hash`] of `state` and `key`.
    pub(super) fn find_hashed(
        &self,
        hashed: Hashed,
        state: &State,
        key: &[u8],
        in_progress: bool,
    ) -> Option<usize> {
        debug_assert_eq!(hashed.hash, self.hash(state, key).hash);
        // No stored state has these fluent values.
        hashed.probe.fluents?;
        self.same_hash(hashed.hash).find(|&i| {
            let n = &self.nodes[i];
            n.att_key == key
                && n.progress.is_some() == in_progress
                && self.states.equals(i, state, hashed.probe)
        })
    }

    /// The dominance group of `state` and dominance class `class`, if one was stored, as
    /// a [`GroupRef`] that later calls of the same scan reuse (a group is never removed
    /// nor moved within its hash's list, so the reference stays valid).
    pub(super) fn group_ref(&self, state: &State, class: &[u8]) -> Option<GroupRef> {
        self.group_ref_probed(state, self.states.probe(state), class)
    }

    /// [`Registry::group_ref`] with `state`'s probe already made (by [`Registry::hash`]),
    /// so that a caller that looks the state up as a duplicate too hashes its fluent
    /// values once.
    pub(super) fn group_ref_probed(
        &self,
        state: &State,
        probe: Probe,
        class: &[u8],
    ) -> Option<GroupRef> {
        debug_assert_eq!(probe, self.states.probe(state));
        let core = keyed_hash(&self.hasher, &state.bits, probe.fluent_hash, class);
        let index = self.by_core.get(&core)?.iter().position(|grp| {
            let r = grp.representative;
            self.nodes[r].dominance_key == class && self.states.equals(r, state, probe)
        })?;
        Some(GroupRef { core, index })
    }

    /// The group `group` refers to.
    fn group_of(&self, group: GroupRef) -> Option<&DominanceGroup> {
        self.by_core.get(&group.core)?.get(group.index)
    }

    /// The group `group` refers to, to change.
    fn group_of_mut(&mut self, group: GroupRef) -> Option<&mut DominanceGroup> {
        self.by_core.get_mut(&group.core)?.get_mut(group.index)
    }

    /// The dominance-group hash of stored node `id`.
    fn stored_core_hash(&self, id: usize) -> u64 {
        keyed_hash(
            &self.hasher,
            self.states.facts(id),
            self.states.fluent_hash(id),
            &self.nodes[id].dominance_key,
        )
    }

    /// The stored nodes of `state` and dominance class `class`, in progress or not as
    /// `in_progress` says, whose cost was at most `g` when they were stored (`Direction::
    /// MemberDominatesNew`: cheapest first, the last pruner of the class first of all) or
    /// above `g` (`Direction::NewDominatesMember`: cheapest first), without those that
    /// `new`'s bounds rule out for that direction.
    ///
    /// `group` is the [`Registry::group_ref`] of `state` and `class`.
    pub(super) fn candidates<'r>(
        &'r self,
        group: Option<GroupRef>,
        g: f64,
        in_progress: bool,
        new: Option<&'r DominanceBounds>,
        direction: Direction,
    ) -> Candidates<'r> {
        let group = group.and_then(|r| self.group_of(r));
        let (pos, end, first) = match group {
            None => (0, 0, None),
            Some(group) => {
                let split = group.costs.partition_point(|&other| other <= g);
                match direction {
                    Direction::MemberDominatesNew => (0, split, group.last_pruner_position(split)),
                    Direction::NewDominatesMember => (split, group.ids.len(), None),
                }
            }
        };
        let new = new.filter(|b| {
            group.is_some_and(|grp| {
                grp.width > 0 && b.lo.len() == grp.width && b.hi.len() == grp.width
            })
        });
        Candidates {
            group,
            pos,
            end,
            first,
            first_pending: first.is_some(),
            in_progress,
            new,
            direction,
            ruled_out: 0,
            last_at: 0,
        }
    }

    /// Take the nodes `gone` out of the dominance class `group` (they stay nodes; they
    /// are only no longer compared with).
    pub(super) fn forget(&mut self, group: GroupRef, gone: &[usize]) {
        if let Some(group) = self.group_of_mut(group) {
            group.remove(gone);
        }
    }

    /// Give node `id`, whose attachment state was rewritten (reopened more cheaply), its
    /// new state and that state's bounds in its dominance class.
    pub(super) fn rewrite_bounds(&mut self, id: usize, bounds: Option<&DominanceBounds>) {
        let core = self.stored_core_hash(id);
        let Some(groups) = self.by_core.get_mut(&core) else {
            return;
        };
        let states = &self.states;
        if let Some(group) = same_state(
            groups,
            &self.nodes,
            |r| states.same(r, id),
            &self.nodes[id].dominance_key,
        ) && let Some(at) = group.ids.iter().position(|&i| i == id)
        {
            group.set_bounds(at, bounds);
            group.atts[at] = self.nodes[id].att.clone();
        }
    }

    /// Remember that `pruner`, at position `at` of the dominance class `group` (its
    /// [`Candidates::last_at`]), pruned a new node of that class.
    pub(super) fn note_pruner(&mut self, group: GroupRef, pruner: usize, at: usize) {
        if let Some(group) = self.group_of_mut(group) {
            debug_assert_eq!(group.ids.get(at), Some(&pruner));
            group.last_pruner = Some(pruner);
            group.last_pruner_at = at;
        }
    }

    /// Store a new node (not a duplicate) of state `state` and index it, with `bounds`
    /// (its attachment state's [`DominanceBounds`], if any) in its dominance class;
    /// returns its id.
    pub(super) fn insert(
        &mut self,
        node: Node,
        state: &State,
        bounds: Option<&DominanceBounds>,
    ) -> usize {
        let hashed = self.hash(state, &node.att_key);
        self.insert_hashed(node, state, bounds, hashed)
    }

    /// [`Registry::insert`] with `hashed`, [`Registry::hash`] of `state` and the node's
    /// key.
    pub(super) fn insert_hashed(
        &mut self,
        node: Node,
        state: &State,
        bounds: Option<&DominanceBounds>,
        hashed: Hashed,
    ) -> usize {
        debug_assert_eq!(hashed.hash, self.hash(state, &node.att_key).hash);
        let hash = hashed.hash;
        let new_id = self.nodes.len();
        debug_assert_eq!(self.states.len(), new_id);
        let g = node.g;
        let in_progress = node.progress.is_some();
        let att = node.att.clone();
        self.nodes.push(node);
        self.states.push(state, hashed.probe);
        self.next_same_hash.push(NO_PARENT);
        match self.same_hash(hash).last() {
            Some(last) => self.next_same_hash[last] = new_id,
            None => {
                self.index.insert(hash, new_id);
            }
        }
        if !self.dominance {
            return new_id;
        }
        let core = self.stored_core_hash(new_id);
        let groups = self.by_core.entry(core).or_default();
        let states = &self.states;
        match same_state(
            groups,
            &self.nodes,
            |r| states.same(r, new_id),
            &self.nodes[new_id].dominance_key,
        ) {
            Some(group) => group.insert(g, new_id, in_progress, bounds, att),
            None => {
                let mut group = DominanceGroup::new(new_id);
                group.insert(g, new_id, in_progress, bounds, att);
                groups.push(group);
            }
        }
        new_id
    }
}

#[cfg(test)]
mod tests {
    //! The group's parallel arrays against a plain list of members kept the same way, and
    //! its scans against a filter written out over that list.
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A member as the model keeps it: cost, id, in progress, bounds.
    type Model = Vec<(f64, usize, bool, Option<DominanceBounds>)>;

    /// An attachment state naming member `id`, to check that the states move with ids.
    fn id_att(id: usize) -> AttachmentState {
        AttachmentState::from(id.to_le_bytes().to_vec())
    }

    fn random_bounds(rng: &mut ChaCha8Rng) -> Option<DominanceBounds> {
        let n = [0, 2, 2, 2, 3][rng.random_range(0..5)];
        (n > 0).then(|| DominanceBounds {
            lo: (0..n)
                .map(|_| f64::from(rng.random_range(0..4u8)))
                .collect(),
            hi: (0..n)
                .map(|_| f64::from(rng.random_range(0..4u8)))
                .collect(),
        })
    }

    /// Whether the model rules the pair out as the group must (same width as the group).
    fn model_rules_out(
        width: usize,
        member: &Option<DominanceBounds>,
        new: &Option<DominanceBounds>,
        direction: Direction,
    ) -> bool {
        let (Some(m), Some(n)) = (member, new) else {
            return false;
        };
        if width == 0 || m.lo.len() != width || n.lo.len() != width {
            return false;
        }
        match direction {
            Direction::MemberDominatesNew => m.lo.iter().zip(&n.hi).any(|(l, h)| l > h),
            Direction::NewDominatesMember => n.lo.iter().zip(&m.hi).any(|(l, h)| l > h),
        }
    }

    #[test]
    fn the_arrays_and_the_scans_agree_with_a_plain_list() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut checked = [0usize; 2];
        for _ in 0..300 {
            let mut group = DominanceGroup::new(0);
            let mut model: Model = Vec::new();
            let mut next_id = 0;
            for _ in 0..40 {
                match rng.random_range(0..10) {
                    0 if !model.is_empty() => {
                        let gone: Vec<usize> = model
                            .iter()
                            .filter(|_| rng.random_bool(0.3))
                            .map(|m| m.1)
                            .collect();
                        group.remove(&gone);
                        model.retain(|m| !gone.contains(&m.1));
                    }
                    1 if !model.is_empty() => {
                        let at = rng.random_range(0..model.len());
                        let b = random_bounds(&mut rng);
                        group.set_bounds(at, b.as_ref());
                        model[at].3 = b;
                    }
                    _ => {
                        let g = f64::from(rng.random_range(0..6u8));
                        let (p, b) = (rng.random_bool(0.7), random_bounds(&mut rng));
                        group.insert(g, next_id, p, b.as_ref(), id_att(next_id));
                        let at = model.partition_point(|m| m.0 <= g);
                        model.insert(at, (g, next_id, p, b));
                        next_id += 1;
                    }
                }
                if rng.random_bool(0.2) && !model.is_empty() {
                    group.last_pruner = Some(model[rng.random_range(0..model.len())].1);
                }
                // The arrays hold the model, at the same positions.
                let w = group.width;
                assert_eq!(group.ids, model.iter().map(|m| m.1).collect::<Vec<_>>());
                let atts: Vec<AttachmentState> = model.iter().map(|m| id_att(m.1)).collect();
                assert_eq!(group.atts, atts);
                assert_eq!(group.costs, model.iter().map(|m| m.0).collect::<Vec<_>>());
                assert_eq!(group.bounds.len(), 2 * w * model.len());
                for (at, m) in model.iter().enumerate() {
                    assert_eq!(group.in_progress[at], m.2);
                    let kept = m.3.as_ref().filter(|b| w > 0 && b.lo.len() == w);
                    assert_eq!(group.has_bounds[at], kept.is_some());
                    if let Some(b) = kept {
                        let slot = &group.bounds[at * 2 * w..(at + 1) * 2 * w];
                        assert_eq!(&slot[..w], &b.lo[..]);
                        assert_eq!(&slot[w..], &b.hi[..]);
                    }
                }
                // A scan yields what the filter over the model yields, in the same order.
                let (g, in_progress) = (f64::from(rng.random_range(0..6u8)), rng.random_bool(0.7));
                let new = random_bounds(&mut rng);
                for direction in [Direction::MemberDominatesNew, Direction::NewDominatesMember] {
                    let split = model.partition_point(|m| m.0 <= g);
                    let range = match direction {
                        Direction::MemberDominatesNew => 0..split,
                        Direction::NewDominatesMember => split..model.len(),
                    };
                    let mut order: Vec<usize> = range.collect();
                    if direction == Direction::MemberDominatesNew
                        && let Some(p) = group.last_pruner
                        && let Some(at) = order.iter().position(|&i| model[i].1 == p)
                    {
                        order[..=at].rotate_right(1);
                    }
                    let (mut expected, mut ruled_out) = (Vec::new(), 0);
                    for i in order {
                        let m = &model[i];
                        if m.2 != in_progress {
                            continue;
                        }
                        if model_rules_out(w, &m.3, &new, direction) {
                            ruled_out += 1;
                        } else {
                            expected.push(m.1);
                        }
                    }
                    let first = match direction {
                        Direction::MemberDominatesNew => group
                            .last_pruner
                            .and_then(|p| group.ids[..split].iter().position(|&i| i == p)),
                        Direction::NewDominatesMember => None,
                    };
                    let (pos, end) = match direction {
                        Direction::MemberDominatesNew => (0, split),
                        Direction::NewDominatesMember => (split, group.ids.len()),
                    };
                    let mut scan = Candidates {
                        group: Some(&group),
                        pos,
                        end,
                        first,
                        first_pending: first.is_some(),
                        in_progress,
                        new: new
                            .as_ref()
                            .filter(|b| w > 0 && b.lo.len() == w && b.hi.len() == w),
                        direction,
                        ruled_out: 0,
                        last_at: 0,
                    };
                    let mut found = Vec::new();
                    while let Some(id) = scan.next() {
                        // The state handed out is the member's.
                        assert_eq!(scan.last_att(), Some(&id_att(id)));
                        found.push(id);
                    }
                    assert_eq!(found, expected);
                    assert_eq!(scan.ruled_out, ruled_out);
                    checked[usize::from(ruled_out > 0)] += 1;
                }
            }
        }
        // Both kinds of scans occurred: with members ruled out and without.
        assert!(checked[0] > 1000 && checked[1] > 1000, "{checked:?}");
    }
}
