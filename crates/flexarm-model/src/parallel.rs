//! Spreading independent computations (grid points of a map or a schedule)
//! over the machine's cores with scoped threads.

use std::sync::atomic::{AtomicUsize, Ordering};

/// `f` applied to every item, in order, on up to all available cores; the
/// first error (in item order) is returned. Items are dealt one at a time to
/// whichever worker is free, so uneven costs (slow and quick runs) balance.
pub fn try_map<I: Sync, O: Send, E: Send>(
    items: &[I],
    f: impl Fn(&I) -> Result<O, E> + Sync,
) -> Result<Vec<O>, E> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len().max(1));
    let next = AtomicUsize::new(0);
    let (f, next) = (&f, &next);
    let mut indexed: Vec<(usize, Result<O, E>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(i) else { break done };
                        done.push((i, f(item)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a worker thread panicked"))
            .collect()
    });
    indexed.sort_by_key(|(i, _)| *i);
    indexed.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn keeps_order_and_reports_the_first_error() {
        let items: Vec<u32> = (0..1000).collect();
        let squares = super::try_map(&items, |x| Ok::<_, ()>(x * x)).unwrap();
        assert_eq!(squares, items.iter().map(|x| x * x).collect::<Vec<_>>());
        let err = super::try_map(&items, |&x| if x % 300 == 299 { Err(x) } else { Ok(x) });
        assert_eq!(err, Err(299));
        assert_eq!(super::try_map(&[] as &[u32], |x| Ok::<_, ()>(*x)), Ok(vec![]));
    }
}
