//! The states of the search's nodes, stored as Fast Downward stores them: the facts of
//! every node packed in one arena, and the numeric part interned — each distinct vector
//! of fluent values is kept once, and a node refers to its vector by a 32-bit id.
//!
//! Every state of a task has the same number of fact words and of fluents (those of its
//! initial state), so node `i`'s facts are `words` words at `i · words` and its vector
//! `width` values at `id · width`: no per-node allocation and no per-node vector headers.
//! Fluent values are compared and hashed by their bits (as [`State`]'s equality does), so
//! interning never merges states the search tells apart.
//!
//! A state is hashed once per lookup: its fluent vector's hash finds (or makes) the
//! vector's id, and the node index hashes the facts with that fluent hash
//! ([`StateStore::probe`]); a stored vector keeps its hash, so a stored state is hashed
//! again without its values.

use super::FastMap;
use crate::task::State;
use foldhash::fast::RandomState;
use std::hash::BuildHasher;

/// No vector (end of a hash chain).
const NO_VECTOR: u32 = u32::MAX;

/// What one hashing of a state gives: its fluent vector's hash and id, if interned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Probe {
    /// The hash of the state's fluent values (bits).
    pub(super) fluent_hash: u64,
    /// The id of the state's fluent vector, when one equal to it is stored (without, no
    /// stored state equals the state).
    pub(super) fluents: Option<u32>,
}

/// The nodes' states, by node id (see the module docs).
pub(super) struct StateStore {
    /// Fact words per state.
    words: usize,
    /// Fluents per state.
    width: usize,
    /// Every node's facts, `words` per node.
    facts: Vec<u64>,
    /// Every node's fluent vector id.
    fluent_ids: Vec<u32>,
    /// The distinct fluent vectors, `width` values each.
    vectors: Vec<f64>,
    /// Each vector's hash.
    vector_hash: Vec<u64>,
    /// The first vector of each hash; the others follow in `next_same_hash`.
    by_hash: FastMap<u64, u32>,
    next_same_hash: Vec<u32>,
    hasher: RandomState,
}

impl StateStore {
    /// An empty store for states shaped as `like` (every state of its task).
    pub(super) fn new(like: &State) -> StateStore {
        StateStore {
            words: like.bits.len(),
            width: like.fluents.len(),
            facts: Vec::new(),
            fluent_ids: Vec::new(),
            vectors: Vec::new(),
            vector_hash: Vec::new(),
            by_hash: FastMap::default(),
            next_same_hash: Vec::new(),
            hasher: RandomState::default(),
        }
    }

    /// The number of states stored.
    pub(super) fn len(&self) -> usize {
        self.fluent_ids.len()
    }

    /// The number of distinct fluent vectors stored.
    #[cfg(test)]
    fn distinct_vectors(&self) -> usize {
        self.vector_hash.len()
    }

    /// Hash `state`'s fluent values and find their vector's id.
    pub(super) fn probe(&self, state: &State) -> Probe {
        let fluent_hash = self.hasher.hash_one(FluentBits(&state.fluents[..]));
        Probe {
            fluent_hash,
            fluents: self.find_vector(fluent_hash, &state.fluents),
        }
    }

    /// The id of the stored vector equal (bit for bit) to `values`, of hash `hash`.
    fn find_vector(&self, hash: u64, values: &[f64]) -> Option<u32> {
        if values.len() != self.width {
            return None;
        }
        let mut v = self.by_hash.get(&hash).copied().unwrap_or(NO_VECTOR);
        while v != NO_VECTOR {
            let stored = self.vector(v);
            if stored
                .iter()
                .zip(values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
            {
                return Some(v);
            }
            v = self.next_same_hash[v as usize];
        }
        None
    }

    fn vector(&self, id: u32) -> &[f64] {
        let at = id as usize * self.width;
        &self.vectors[at..at + self.width]
    }

    /// The facts of stored state `i`.
    pub(super) fn facts(&self, i: usize) -> &[u64] {
        &self.facts[i * self.words..(i + 1) * self.words]
    }

    /// The fluent hash of stored state `i` ([`Probe::fluent_hash`] of it).
    pub(super) fn fluent_hash(&self, i: usize) -> u64 {
        self.vector_hash[self.fluent_ids[i] as usize]
    }

    /// Whether stored state `i` is `state`, whose [`StateStore::probe`] is `probe`.
    pub(super) fn equals(&self, i: usize, state: &State, probe: Probe) -> bool {
        probe.fluents == Some(self.fluent_ids[i]) && self.facts(i) == &state.bits[..]
    }

    /// Whether stored states `i` and `j` are equal.
    pub(super) fn same(&self, i: usize, j: usize) -> bool {
        self.fluent_ids[i] == self.fluent_ids[j] && self.facts(i) == self.facts(j)
    }

    /// Store `state` (probed as `probe`) as state number [`StateStore::len`], interning
    /// its fluent vector.
    ///
    /// # Panics
    /// When `state` is not shaped as the store's states (another task's), or past 2³²
    /// distinct fluent vectors.
    pub(super) fn push(&mut self, state: &State, probe: Probe) {
        assert!(
            state.bits.len() == self.words && state.fluents.len() == self.width,
            "a state of another task"
        );
        debug_assert_eq!(probe.fluent_hash, self.probe(state).fluent_hash);
        // A vector interned since the probe is found again by its hash.
        let id = match probe
            .fluents
            .or_else(|| self.find_vector(probe.fluent_hash, &state.fluents))
        {
            Some(id) => id,
            None => {
                let id = u32::try_from(self.vector_hash.len())
                    .ok()
                    .filter(|&id| id != NO_VECTOR)
                    .expect("fewer than 2^32 - 1 distinct fluent vectors");
                self.vectors.extend_from_slice(&state.fluents);
                self.vector_hash.push(probe.fluent_hash);
                let first = self.by_hash.entry(probe.fluent_hash).or_insert(id);
                // Chain it after the first of its hash (order within a chain is free).
                if *first != id {
                    self.next_same_hash
                        .push(self.next_same_hash[*first as usize]);
                    self.next_same_hash[*first as usize] = id;
                } else {
                    self.next_same_hash.push(NO_VECTOR);
                }
                id
            }
        };
        self.facts.extend_from_slice(&state.bits);
        self.fluent_ids.push(id);
    }

    /// Write stored state `i` into `out` (reusing its buffers).
    pub(super) fn load(&self, i: usize, out: &mut State) {
        out.bits.clear();
        out.bits.extend_from_slice(self.facts(i));
        out.fluents.clear();
        out.fluents
            .extend_from_slice(self.vector(self.fluent_ids[i]));
    }

    /// Stored state `i`, as a new [`State`].
    pub(super) fn get(&self, i: usize) -> State {
        State {
            bits: self.facts(i).to_vec(),
            fluents: self.vector(self.fluent_ids[i]).to_vec(),
        }
    }
}

/// Fluent values hashed by their bits (equal bits, equal hash).
struct FluentBits<'a>(&'a [f64]);

impl std::hash::Hash for FluentBits<'_> {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        h.write_usize(self.0.len());
        for v in self.0 {
            h.write_u64(v.to_bits());
        }
    }
}

#[cfg(test)]
mod tests {
    //! The store against the states themselves: every stored state comes back equal, and
    //! equality and vector sharing are those of [`State`]'s own equality.
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::StateStore;
    use crate::task::State;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_state(rng: &mut ChaCha8Rng) -> State {
        let mut s = State::new(70, vec![0.0; 3]);
        for f in 0..70 {
            if rng.random_bool(0.1) {
                s.set(f, true);
            }
        }
        for v in 0..3 {
            // Few values, so that vectors repeat; -0.0 and NaN tell apart by bits.
            let x = [0.0, -0.0, 1.5, 2.0, f64::NAN][rng.random_range(0..5)];
            s.fluents[v] = x;
        }
        s
    }

    #[test]
    fn stored_states_come_back_and_compare_as_states_do() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut store = StateStore::new(&State::new(70, vec![0.0; 3]));
        let mut stored: Vec<State> = Vec::new();
        let mut scratch = State::new(1, Vec::new());
        for _ in 0..3000 {
            let s = random_state(&mut rng);
            let probe = store.probe(&s);
            // Interned exactly when some stored state has the same fluent bits.
            let bits = |x: &State| x.fluents.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let seen = stored.iter().any(|t| bits(t) == bits(&s));
            assert_eq!(probe.fluents.is_some(), seen);
            for (i, t) in stored.iter().enumerate() {
                assert_eq!(store.equals(i, &s, probe), *t == s, "state {i}");
            }
            store.push(&s, probe);
            stored.push(s);
        }
        // At most 5^3 distinct vectors, however many states.
        assert!(
            store.distinct_vectors() <= 125,
            "{}",
            store.distinct_vectors()
        );
        for (i, t) in stored.iter().enumerate() {
            assert_eq!(bits_of(&store.get(i)), bits_of(t));
            store.load(i, &mut scratch);
            assert_eq!(bits_of(&scratch), bits_of(t));
            assert_eq!(store.fluent_hash(i), store.probe(t).fluent_hash);
            let j = rng.random_range(0..stored.len());
            assert_eq!(store.same(i, j), stored[i] == stored[j]);
        }
    }

    /// A state as bits (NaN compared by bits).
    fn bits_of(s: &State) -> (Vec<u64>, Vec<u64>) {
        (
            s.bits.clone(),
            s.fluents.iter().map(|v| v.to_bits()).collect(),
        )
    }
}
