//! A progress bar on stderr for long work, shown only on a terminal and only once the work has
//! taken longer than a second (short runs stay silent).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// Progress of `total` units of work.
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    shown: bool,
}

impl Progress {
    /// A bar for `total` units labelled `what` ("steps", "runs"); inert when `quiet` or when
    /// stderr is not a terminal.
    pub fn new(total: u64, what: &str, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
            let template = format!(
                "{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {what} ({{rate}} {what}/s, ETA {{eta}})"
            );
            if let Ok(style) = ProgressStyle::with_template(&template) {
                // indicatif's own `per_sec` writes four decimals (`1234.5678/s`).
                bar.set_style(style.with_key(
                    "rate",
                    |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = w.write_str(&rate_text(state.per_sec()));
                    },
                ));
            }
            bar
        });
        Progress {
            bar,
            start: Instant::now(),
            shown: false,
        }
    }

    /// Work done so far.
    pub fn set(&mut self, done: u64) {
        if let Some(bar) = &self.bar {
            if !self.shown && self.start.elapsed() > Duration::from_secs(1) {
                bar.set_draw_target(ProgressDrawTarget::stderr());
                self.shown = true;
            }
            bar.set_position(done);
        }
    }

    /// Removes the bar.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// A rate with three significant digits, thousands as `k`, millions as `M`: `0.512`, `12.3`,
/// `512`, `12.3k`, `1.20M`. A bar is read at a glance, and the fourth digit of a rate that
/// changes every redraw is noise.
fn rate_text(per_s: f64) -> String {
    if !per_s.is_finite() || per_s <= 0.0 {
        return "0".to_owned();
    }
    let (value, suffix) = [(1e9, "G"), (1e6, "M"), (1e3, "k")]
        .into_iter()
        .find(|(scale, _)| per_s >= *scale * 0.9995)
        .map_or((per_s, ""), |(scale, suffix)| (per_s / scale, suffix));
    // Digits after the point for three significant ones (rounding may reach the next decade).
    let decimals = match value {
        v if v >= 99.95 => 0,
        v if v >= 9.995 => 1,
        v if v >= 0.9995 => 2,
        _ => 3,
    };
    format!("{value:.decimals$}{suffix}")
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::rate_text;

    #[test]
    fn rates_have_three_significant_digits() {
        assert_eq!(rate_text(0.51234), "0.512");
        assert_eq!(rate_text(1.0), "1.00");
        assert_eq!(rate_text(12.3456), "12.3");
        assert_eq!(rate_text(512.3456), "512");
        assert_eq!(rate_text(1234.5678), "1.23k");
        assert_eq!(rate_text(12_345.678), "12.3k");
        assert_eq!(rate_text(999_999.0), "1.00M");
        assert_eq!(rate_text(1_200_000.0), "1.20M");
        assert_eq!(rate_text(3.4e9), "3.40G");
        assert_eq!(rate_text(9.9996), "10.0");
        assert_eq!(rate_text(0.0), "0");
        assert_eq!(rate_text(f64::NAN), "0");
    }
}
