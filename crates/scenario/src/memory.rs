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

/// The least of what the machine has free and what this process may still take: its
/// address-space limit (`ulimit -v`) less what it has mapped already, and its cgroup's memory
/// limit less what the group uses. An allocation past any of them aborts the process, which
/// can then clean up nothing.
fn available_memory_bytes() -> Option<u64> {
    [
        mem_available_bytes(),
        address_space_left_bytes(),
        cgroup_left_bytes(),
    ]
    .into_iter()
    .flatten()
    .min()
}

/// `MemAvailable` of /proc/meminfo, when the system has one.
fn mem_available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    kib_field(&text, "MemAvailable:")
}

/// A `NAME: N kB` line's value in bytes.
fn kib_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// The soft address-space limit (/proc/self/limits) less the process's mapped size
/// (`VmSize` of /proc/self/status); None when unlimited or unknown.
fn address_space_left_bytes() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let limit = address_space_limit(&limits)?;
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let mapped = kib_field(&status, "VmSize:").unwrap_or(0);
    Some(limit.saturating_sub(mapped))
}

/// The soft limit of the "Max address space" row of a /proc/PID/limits text, in bytes.
fn address_space_limit(limits: &str) -> Option<u64> {
    let row = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    row.trim_start_matches("Max address space")
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The process's cgroup (v2: `memory.max` less `memory.current`; v1: `memory.limit_in_bytes`
/// less `memory.usage_in_bytes`); None without a limit.
fn cgroup_left_bytes() -> Option<u64> {
    let membership = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    for line in membership.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let (dir, max, current) = if controllers.is_empty() {
            (
                format!("/sys/fs/cgroup{path}"),
                "memory.max",
                "memory.current",
            )
        } else if controllers.split(',').any(|c| c == "memory") {
            (
                format!("/sys/fs/cgroup/memory{path}"),
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            )
        } else {
            continue;
        };
        let read = |name: &str| -> Option<u64> {
            std::fs::read_to_string(format!("{dir}/{name}"))
                .ok()?
                .trim()
                .parse()
                .ok()
        };
        // "max" (v2) does not parse: no limit.
        if let Some(limit) = read(max) {
            return Some(limit.saturating_sub(read(current).unwrap_or(0)));
        }
    }
    None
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_address_space_row_gives_its_soft_limit_or_none_when_unlimited() {
        let limited = "Limit                     Soft Limit           Hard Limit           Units\n\
                       Max address space         2048000000           unlimited            bytes\n";
        assert_eq!(address_space_limit(limited), Some(2_048_000_000));
        let unlimited =
            "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(address_space_limit(unlimited), None);
    }

    #[test]
    fn this_process_has_a_finite_estimate_of_what_it_may_take() {
        // Linux has /proc/meminfo; the estimate is then at most what it says is free.
        if let Some(free) = mem_available_bytes() {
            let avail = available_memory_bytes().unwrap();
            assert!(avail <= free && avail > 0);
        }
    }
}
