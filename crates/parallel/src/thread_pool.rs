//! The worker pool of a batch of independent runs (a sweep, a seed ensemble).

/// A rayon pool of `threads` workers (None or 0: one per core) named `name-0`, `name-1`, …,
/// and its size.
pub fn thread_pool(
    threads: Option<usize>,
    name: &'static str,
) -> Result<(rayon::ThreadPool, usize), rayon::ThreadPoolBuildError> {
    let threads = threads_or_cores(threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(move |i| format!("{name}-{i}"))
        .build()?;
    Ok((pool, threads))
}

/// `threads`, or one per core when None or 0.
pub fn threads_or_cores(threads: Option<usize>) -> usize {
    match threads {
        Some(n) if n > 0 => n,
        _ => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
}
