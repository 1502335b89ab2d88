//! stopgo-parallel: the one rule for when a pass over many items (vehicles, state components)
//! is split between rayon's threads. Below the threshold a pass is a few microseconds of
//! serial arithmetic, less than handing it to another thread costs; from it on, every pass of
//! the integrator, the simulation loop, the summary's accumulators and the ring equilibrium's
//! sums is cut into fixed chunks, each computed as it would be alone, so that the result does
//! not depend on the number of threads.
//!
//! The crates that split passes share this threshold so that they agree on what is large:
//! `stopgo run` gives the summary a thread of its own exactly when its accumulators would not
//! split their work.
//!
//! Batches of independent runs (a sweep, a seed ensemble) share two more pieces:
//! [`thread_pool`] (`thread_pool.rs`), their worker pool, and [`run_in_order`]
//! (`ordered_runs.rs`), which runs jobs on it and hands their results back in job order, so
//! that what a batch writes does not depend on the thread count either.
//!
//! ```
//! use stopgo_parallel::{is_large, PARALLEL_FROM};
//!
//! assert!(!is_large(1000));
//! assert!(is_large(PARALLEL_FROM));
//! ```

pub mod ordered_runs;
pub mod thread_pool;

pub use ordered_runs::run_in_order;
pub use thread_pool::thread_pool;

/// Passes over at least this many items are split between threads.
pub const PARALLEL_FROM: usize = 1 << 15;

/// Whether a pass over `items` items is split between threads.
#[inline]
pub fn is_large(items: usize) -> bool {
    items >= PARALLEL_FROM
}
