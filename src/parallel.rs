//! Work shared among the machine's cores, by rayon: the results come back in index order and
//! do not depend on how many cores there were or how rayon split the work, so that a caller
//! that sums them in that order gets the same numbers on any machine.

use rayon::prelude::*;

/// `work(i)` for every `i` in `0..count`, in order.
pub fn map_on_cores<R: Send>(count: usize, work: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
    (0..count).into_par_iter().map(work).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_index_is_mapped_once_in_order() {
        for count in [0, 1, 2, 3, 7, 30, 1000] {
            let out = map_on_cores(count, |i| i * i);
            assert_eq!(out, (0..count).map(|i| i * i).collect::<Vec<_>>());
        }
    }
}
