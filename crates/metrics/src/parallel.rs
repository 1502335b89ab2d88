//! When the accumulators split a sample between threads.
//!
//! Every vehicle's metrics are updated from its own values alone, so a split changes nothing
//! of the result: only how many cores share the work. The threshold is stopgo-parallel's, the
//! one every split pass uses: below it `stopgo run` gives the summary a thread of its own
//! instead.

/// Platoons at least this large have each sample observed in parallel chunks on rayon's pool.
pub const PARALLEL_VEHICLES: usize = stopgo_parallel::PARALLEL_FROM;

/// Vehicles per parallel chunk: 4096 safety states are 256 kB, well within a core's L2.
pub(crate) const VEHICLE_CHUNK: usize = 1 << 12;

/// `f(states_chunk, values_chunk)` over matching chunks of one state and one value per
/// vehicle, in parallel for a large platoon.
pub(crate) fn for_vehicle_chunks<T: Send>(
    states: &mut [T],
    values: &[f64],
    f: impl Fn(&mut [T], &[f64]) + Sync,
) {
    use rayon::prelude::*;
    let values = &values[..states.len()];
    if states.len() < PARALLEL_VEHICLES {
        f(states, values);
        return;
    }
    states
        .par_chunks_mut(VEHICLE_CHUNK)
        .zip(values.par_chunks(VEHICLE_CHUNK))
        .for_each(|(s, v)| f(s, v));
}
