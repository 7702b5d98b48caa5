//! Scoped-thread parallel map with a result independent of the thread count.

/// The number of threads [`crate::Roadmap::build`] uses: what the machine offers.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// Fewest items worth a thread of their own (spawning one costs tens of microseconds).
const MIN_ITEMS_PER_THREAD: usize = 512;

/// `items.iter().map(f).collect()` over up to `threads` scoped threads, in contiguous
/// chunks joined in order, so the result does not depend on the thread count. Scoped
/// threads, not a pool: the roadmap is built inside plugins that may be unloaded, and no
/// thread may outlive the call.
pub(crate) fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.min(items.len() / MIN_ITEMS_PER_THREAD).max(1);
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|scope| {
        let workers: Vec<_> = items
            .chunks(chunk)
            .skip(1)
            .map(|part| scope.spawn(move || part.iter().map(f).collect::<Vec<R>>()))
            .collect();
        let mut out: Vec<R> = Vec::with_capacity(items.len());
        out.extend(items[..chunk].iter().map(f));
        for worker in workers {
            match worker.join() {
                Ok(part) => out.extend(part),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        out
    })
}
