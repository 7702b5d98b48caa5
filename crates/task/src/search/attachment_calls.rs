//! The attachment calls of one search, cached by (operator, state key), and their
//! prefetch on several threads.

use super::FastMap;
use super::{SearchError, Stats};
use crate::attachment::{Alternative, Attachment, AttachmentError, AttachmentState, Call};
use crate::task::{OpId, Task};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Attachment calls of one search, cached by (operator, state key).
///
/// An answer computed ahead by [`AttachmentCalls::prefetch`] is marked until its first
/// lookup, which is then not counted as a cache hit: the statistics (and so plan.json)
/// must not depend on the thread count.
pub(super) struct AttachmentCalls<'a> {
    pub(super) attachment: &'a dyn Attachment,
    pub(super) cache: Mutex<FastMap<(OpId, Vec<u8>), CachedAnswer>>,
    pub(super) arity: usize,
    /// Per operator, the weights of the indirect fluents in its cost (the request's).
    pub(super) weights: Vec<Vec<f64>>,
}

/// Every alternative of one call, shared between the cache and the expansion.
pub(super) type Outcomes = Arc<[Alternative]>;

/// A cached answer, and whether it was prefetched and not yet looked up.
pub(super) struct CachedAnswer {
    outcomes: Outcomes,
    prefetched: bool,
}

impl AttachmentCalls<'_> {
    pub(super) fn call(
        &self,
        task: &Task,
        op: OpId,
        state: &AttachmentState,
        key: &[u8],
        stats: &mut Stats,
    ) -> Result<Outcomes, SearchError> {
        let cache_key = (op, key.to_vec());
        if let Some(cached) = self.lock().get_mut(&cache_key) {
            if cached.prefetched {
                cached.prefetched = false;
            } else {
                stats.cache_hits += 1;
            }
            return Ok(cached.outcomes.clone());
        }
        let outcomes = self.evaluate(task, op, state)?;
        count_call(stats, &outcomes);
        self.lock().insert(
            cache_key,
            CachedAnswer {
                outcomes: outcomes.clone(),
                prefetched: false,
            },
        );
        Ok(outcomes)
    }

    /// Whether the answer of `op` from the state of key `key` is cached.
    pub(super) fn is_cached(&self, op: OpId, key: &[u8]) -> bool {
        self.lock().contains_key(&(op, key.to_vec()))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, FastMap<(OpId, Vec<u8>), CachedAnswer>> {
        // A poisoned lock only means another thread panicked; the map itself is intact.
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn evaluate(
        &self,
        task: &Task,
        op_id: OpId,
        state: &AttachmentState,
    ) -> Result<Outcomes, SearchError> {
        let op = &task.operators[op_id];
        let (args, trigger_args) = task.call_arguments(op);
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state,
            is_heuristic: false,
        };
        let outcomes =
            crate::outcomes::gather(self.attachment, &call, &self.weights[op_id], false)?;
        for alternative in outcomes.iter().filter(|a| a.feasible) {
            if alternative.values.iter().any(|v| !v.is_finite()) {
                return Err(SearchError::NonFiniteAnswer {
                    attachment: self.attachment.name().to_owned(),
                    action: op.display_name(),
                    values: alternative.values.clone(),
                });
            }
            if alternative.values.len() != self.arity {
                return Err(SearchError::BadAnswer {
                    attachment: self.attachment.name().to_owned(),
                    action: op.display_name(),
                    got: alternative.values.len(),
                    expected: self.arity,
                });
            }
        }
        Ok(Arc::from(outcomes))
    }

    /// Fill the cache for `ops` from `state`, on several threads.
    pub(super) fn prefetch(
        &self,
        task: &Task,
        ops: &[OpId],
        state: &AttachmentState,
        key: &[u8],
        threads: usize,
        stats: &mut Stats,
    ) -> Result<(), SearchError> {
        let missing: Vec<OpId> = {
            let cache = self.lock();
            ops.iter()
                .copied()
                .filter(|&op| !cache.contains_key(&(op, key.to_vec())))
                .collect()
        };
        if missing.len() < 2 {
            return Ok(());
        }
        // The first two calls run here. A plugin may answer every operator of a state from
        // one computation (the belief plugins search once per start belief), so the first
        // call can be slow and the rest instant; when the second call is quicker than
        // starting a thread, the rest run here too. Only the schedule changes, never an
        // answer or a count.
        let mut done = Vec::with_capacity(missing.len());
        for &op in missing.iter().take(2) {
            let clock = Instant::now();
            done.push((op, self.evaluate(task, op, state)?));
            if done.len() == 2 && clock.elapsed() < WORTH_A_THREAD {
                for &op in &missing[2..] {
                    done.push((op, self.evaluate(task, op, state)?));
                }
            }
        }
        let rest = &missing[done.len()..];
        let chunk = rest.len().div_ceil(threads.max(1)).max(1);
        let mut results: Vec<Result<Vec<(OpId, Outcomes)>, SearchError>> = vec![Ok(done)];
        results.extend(std::thread::scope(|s| {
            let handles: Vec<_> = rest
                .chunks(chunk)
                .map(|part| {
                    s.spawn(move || {
                        part.iter()
                            .map(|&op| Ok((op, self.evaluate(task, op, state)?)))
                            .collect::<Result<Vec<_>, SearchError>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(SearchError::Attachment(AttachmentError {
                            attachment: self.attachment.name().to_owned(),
                            call: "evaluate".to_owned(),
                            message: "panicked".to_owned(),
                        }))
                    })
                })
                .collect::<Vec<_>>()
        }));
        let mut cache = self.lock();
        for r in results {
            for (op, outcomes) in r? {
                count_call(stats, &outcomes);
                cache.insert(
                    (op, key.to_vec()),
                    CachedAnswer {
                        outcomes,
                        prefetched: true,
                    },
                );
            }
        }
        Ok(())
    }
}

/// Count one attachment call (a cache miss) and its feasible alternatives.
fn count_call(stats: &mut Stats, outcomes: &[Alternative]) {
    stats.attachment_calls += 1;
    let feasible = outcomes.iter().filter(|a| a.feasible).count();
    stats.alternatives += feasible as u64;
    stats.max_alternatives = stats.max_alternatives.max(feasible as u64);
    if stats.alternatives_per_call.len() <= feasible {
        stats.alternatives_per_call.resize(feasible + 1, 0);
    }
    stats.alternatives_per_call[feasible] += 1;
}

/// A plugin call quicker than this is not worth a thread of its own (spawning and joining
/// one costs tens of microseconds).
const WORTH_A_THREAD: Duration = Duration::from_micros(200);
