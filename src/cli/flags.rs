//! Flags shared by several commands: the numbers (checked as flags, so a bad one is named as
//! the flag, never blamed on the scenario file) and the output file's kind by its extension.
//!
//! Every numeric flag takes these parsers with `allow_negative_numbers`: `--dt -0.1` is then a
//! bad value of `--dt`, not an unknown argument `-0`.

use std::path::Path;

use super::CliError;

fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("must be a number, got '{s}'"))
}

/// A time step in seconds: finite and > 0.
pub fn step_s(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("must be a step > 0 s, got {v}")),
    }
}

/// A duration or threshold in seconds: finite and > 0.
pub fn positive_s(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("must be a time > 0 s, got {v}")),
    }
}

/// A time in seconds: finite and ≥ 0.
pub fn time_s(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && v >= 0.0 => Ok(v),
        v => Err(format!("must be a time ≥ 0 s, got {v}")),
    }
}

/// Any finite number (a speed scale end, a spacing bound: the sign is the user's to choose).
pub fn finite(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() => Ok(v),
        v => Err(format!("must be a finite number, got {v}")),
    }
}

/// A length in metres: finite and > 0.
pub fn length_m(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("must be a length > 0 m, got {v}")),
    }
}

/// An angular frequency in rad/s: finite and > 0.
pub fn omega_rad_s(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("must be a frequency > 0 rad/s, got {v}")),
    }
}

/// `--live [ADDR]`: `HOST:PORT` (an IP address or `localhost`; IPv6 in brackets) or `PORT`
/// alone, on the loopback. Port 0 asks for a free port.
pub fn live_addr(s: &str) -> Result<std::net::SocketAddr, String> {
    use std::net::{Ipv4Addr, SocketAddr};
    let s = s.trim();
    let bad = || {
        format!(
            "must be HOST:PORT or PORT (e.g. 127.0.0.1:8765, 0.0.0.0:9000, [::1]:8765, 8765), \
             got '{s}'"
        )
    };
    if s.bytes().all(|b| b.is_ascii_digit()) {
        let port = s.parse::<u16>().map_err(|_| bad())?;
        return Ok(SocketAddr::from((Ipv4Addr::LOCALHOST, port)));
    }
    if let Some(port) = s.strip_prefix("localhost:") {
        let port = port.parse::<u16>().map_err(|_| bad())?;
        return Ok(SocketAddr::from((Ipv4Addr::LOCALHOST, port)));
    }
    s.parse::<SocketAddr>().map_err(|_| bad())
}

/// The slowest `--speed`: a million times slower than real time. Below it a step's wall time
/// soon exceeds what a clock can hold, and nobody watches that long.
pub const SPEED_MIN: f64 = 1e-6;

/// `--speed X|max`: simulated seconds per wall-clock second, finite and ≥ [`SPEED_MIN`];
/// `max` (infinity) does not pace.
pub fn speed(s: &str) -> Result<f64, String> {
    if s.trim().eq_ignore_ascii_case("max") {
        return Ok(f64::INFINITY);
    }
    match number(s) {
        Ok(v) if v.is_finite() && v >= SPEED_MIN => Ok(v),
        _ => Err(format!(
            "must be a multiple of real time from {SPEED_MIN:e} (1 is real time) or 'max', \
             got '{s}'"
        )),
    }
}

/// The longest `--linger`, about 32 years: longer is a slip (leave the flag out to stay until
/// Ctrl-C), and the clock could not add it.
pub const LINGER_MAX_S: f64 = 1e9;

/// `--linger S`: a time from 0 to [`LINGER_MAX_S`] seconds.
pub fn linger_s(s: &str) -> Result<f64, String> {
    match number(s)? {
        v if v.is_finite() && (0.0..=LINGER_MAX_S).contains(&v) => Ok(v),
        v => Err(format!(
            "must be a time from 0 to {LINGER_MAX_S:e} s (leave --linger out to stay until \
             Ctrl-C), got {v:e}"
        )),
    }
}

/// A whole number ≥ 0 (a seed).
pub fn whole_u64(s: &str) -> Result<u64, String> {
    s.trim()
        .parse::<u64>()
        .map_err(|_| format!("must be a whole number from 0 to {}, got '{s}'", u64::MAX))
}

/// A count ≥ 1 (threads, periods, pixels, every K-th step).
fn count(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("must be a whole number ≥ 1, got '{s}'")),
    }
}

/// [`count`] as u64.
pub fn count_u64(s: &str) -> Result<u64, String> {
    count(s)
}

/// [`count`] as usize.
pub fn count_usize(s: &str) -> Result<usize, String> {
    let n = count(s)?;
    usize::try_from(n).map_err(|_| format!("must be at most {}, got {n}", usize::MAX))
}

/// [`count`] as u32.
pub fn count_u32(s: &str) -> Result<u32, String> {
    let n = count(s)?;
    u32::try_from(n).map_err(|_| format!("must be at most {}, got {n}", u32::MAX))
}

/// A value refused by one of these parsers (or clap's ranges), as `--dt must be a step > 0 s,
/// got -0.1`; `None` for any other usage error, which clap prints itself.
pub fn value_error(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    use std::error::Error;
    if e.kind() != ErrorKind::ValueValidation {
        return None;
    }
    let flag = match e.get(ContextKind::InvalidArg)? {
        ContextValue::String(s) => s.split_whitespace().next()?.to_string(),
        _ => return None,
    };
    let why = e.source()?.to_string();
    Some(format!("{flag} {why}"))
}

/// The kind of an output file, chosen by its extension (case-insensitive, docs/format.md §7). A
/// file without an accepted extension is bad input naming the flag, the file and the choices.
pub fn by_extension<K: Copy>(
    flag: &str,
    path: &Path,
    accepted: &[(&str, K)],
) -> Result<K, CliError> {
    let ext = path.extension().and_then(|e| e.to_str());
    if let Some(ext) = ext {
        for (name, kind) in accepted {
            if ext.eq_ignore_ascii_case(name) {
                return Ok(*kind);
            }
        }
    }
    let choices: Vec<String> = accepted.iter().map(|(n, _)| format!(".{n}")).collect();
    let what = match ext {
        Some(e) => format!("has the extension .{e}"),
        None => "has no extension".to_string(),
    };
    Err(CliError::BadInput(format!(
        "{flag} {}: {what}; the format follows the extension, one of {}",
        path.display(),
        choices.join(", ")
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_must_be_positive_and_finite() {
        assert_eq!(step_s("0.05"), Ok(0.05));
        assert_eq!(
            step_s("-0.1").unwrap_err(),
            "must be a step > 0 s, got -0.1"
        );
        assert!(step_s("0").is_err());
        assert!(step_s("inf").is_err());
        assert!(step_s("NaN").is_err());
        assert!(step_s("fast").unwrap_err().contains("'fast'"));
    }

    #[test]
    fn counts_refuse_zero_and_negatives() {
        assert_eq!(count_usize("4"), Ok(4));
        assert!(count_usize("0").is_err());
        assert!(count_usize("-2").unwrap_err().contains("'-2'"));
        assert!(count_u32("4294967296").is_err());
        assert!(whole_u64("-1").is_err());
        assert_eq!(whole_u64("0"), Ok(0));
    }

    #[test]
    fn extension_is_case_insensitive_and_named_when_refused() {
        let kinds = [("mcap", 1), ("csv", 2)];
        assert_eq!(
            by_extension("--out", Path::new("a/B.MCAP"), &kinds).unwrap(),
            1
        );
        assert_eq!(
            by_extension("--out", Path::new("b.Csv"), &kinds).unwrap(),
            2
        );
        let e = by_extension("--out", Path::new("run.txt"), &kinds)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("--out run.txt") && e.contains(".mcap, .csv"),
            "{e}"
        );
        let e = by_extension("--out", Path::new("run"), &kinds)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("no extension"), "{e}");
    }
}
