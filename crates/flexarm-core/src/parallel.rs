//! Spreading independent computations (grid points of a map or a schedule)
//! over the machine's cores with scoped threads.

/// `f` applied to every item, in order, on up to all available cores; the
/// first error (in item order) is returned.
pub fn try_map<I: Sync, O: Send, E: Send>(
    items: &[I],
    f: impl Fn(&I) -> Result<O, E> + Sync,
) -> Result<Vec<O>, E> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len().max(1));
    let chunk = items.len().div_ceil(workers).max(1);
    let f = &f;
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(f).collect::<Result<Vec<O>, E>>()))
            .collect();
        let mut out = Vec::with_capacity(items.len());
        for h in handles {
            out.extend(h.join().expect("a worker thread panicked")?);
        }
        Ok(out)
    })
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
