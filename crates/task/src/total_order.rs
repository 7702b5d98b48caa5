//! `f64` ordered by `f64::total_cmp`, for the binary heaps of the heuristics and the
//! open list.

/// An `f64` priority, ordered by `f64::total_cmp`.
#[derive(PartialEq, Debug, Clone, Copy)]
pub(crate) struct Key(pub(crate) f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
