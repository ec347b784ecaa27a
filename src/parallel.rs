//! Work shared among the machine's cores: the indices `0..count` split in contiguous runs,
//! one run per core (the first on the calling thread), with scoped threads. The results come
//! back in index order and do not depend on how many cores there were, so that a caller that
//! sums them in that order gets the same numbers on any machine.

/// `work(i)` for every `i` in `0..count`, in order.
pub fn map_on_cores<R: Send>(count: usize, work: impl Fn(usize) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(count.max(1));
    if threads <= 1 {
        return (0..count).map(work).collect();
    }
    let run = count.div_ceil(threads);
    let work = &work;
    let runs = move |start: usize| {
        (start..(start + run).min(count))
            .map(work)
            .collect::<Vec<R>>()
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = (run..count)
            .step_by(run)
            .map(|start| scope.spawn(move || runs(start)))
            .collect();
        let mut out = runs(0);
        for handle in handles {
            match handle.join() {
                Ok(results) => out.extend(results),
                // A panic in a worker is a bug: carry it on in the caller.
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_index_is_mapped_once_in_order() {
        for count in [0, 1, 2, 3, 7, 30] {
            let out = map_on_cores(count, |i| i * i);
            assert_eq!(out, (0..count).map(|i| i * i).collect::<Vec<_>>());
        }
    }
}
