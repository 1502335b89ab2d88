//! The memory a run will take, estimated before anything per vehicle is allocated, and what
//! the system has free: a count or a delay that cannot fit is bad input, not an abort.

/// Memory a vehicle takes besides its delay history, bytes: population, platoon, integrator
/// stages, metric accumulators, and the recording (the frames in flight to the summary's and
/// the MCAP log's threads, the log's per-frame JSON): the peak resident memory per vehicle
/// of a run writing every output, its history and the program itself subtracted, rounded
/// up (docs/performance.md has the figures; `cli::faults::the_memory_estimate_bounds_…`
/// checks it against a real run). The CSV and the
/// log stream to disk: a longer run needs no more memory.
pub const BYTES_PER_VEHICLE: u128 = 3584;

/// The memory estimate of a run of `vehicles` vehicles (the open road's leader included)
/// whose delay history takes `history_bytes`, bytes.
pub fn run_bytes(vehicles: usize, history_bytes: u128) -> u128 {
    history_bytes.saturating_add((vehicles as u128).saturating_mul(BYTES_PER_VEHICLE))
}

/// Where the system does not say how much memory is free, the most a run may ask for (the
/// integrator's own ceiling on its history).
const MEMORY_CEILING_BYTES: u128 = 1 << 40;

/// `Ok` when `need_bytes` fits in the available memory, else the available amount, as text.
pub fn memory_fits(need_bytes: u128) -> Result<(), String> {
    let avail = available_memory_bytes().map_or(MEMORY_CEILING_BYTES, u128::from);
    if need_bytes > avail {
        Err(human_bytes(avail))
    } else {
        Ok(())
    }
}

/// `MemAvailable` of /proc/meminfo, when the system has one.
fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

pub fn human_bytes(b: u128) -> String {
    let b = b as f64;
    if b >= 1e15 {
        format!("{b:.1e} bytes")
    } else if b >= 1e12 {
        format!("{:.1} TB", b / 1e12)
    } else if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}
