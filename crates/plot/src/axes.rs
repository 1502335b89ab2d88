//! Axes: tick values as a reader writes them, the width a y axis needs, and axis labels read
//! from SI names (`min_gap_m` → `min gap (m)`).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::{DESC_FONT, TICK_FONT};
use crate::output::Scale;

/// A tick value as a reader writes it: `2`, `2.5`, `0.001`, `1e-7` (never `2.` or
/// `2.4999999`).
pub fn tick_label(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        let s = format!("{v:.6e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    // Six significant digits absorb the rounding of tick arithmetic.
    let decimals = if a == 0.0 {
        0
    } else {
        (5 - a.log10().floor() as i32).clamp(0, 10) as usize
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Width a y axis needs for its tick labels and its rotated description, px: the widest of
/// the labels given, measured in the font they are drawn in.
pub fn y_label_area_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: &[String],
    s: Scale,
) -> u32 {
    let style = s.font(TICK_FONT);
    let widest = labels
        .iter()
        .map(|l| area.estimate_text_size(l, &style).map_or(0, |(w, _)| w))
        .max()
        .unwrap_or(0);
    // Tick marks, a gap, the rotated description and a margin.
    widest + s.px(1.7 * DESC_FONT + 12.0)
}

/// Labels of about `n` round ticks (1, 2 or 5 × 10^k apart) over `[lo, hi]`, for sizing an
/// axis; a log axis gets its decades.
pub fn tick_labels(lo: f64, hi: f64, log: bool) -> Vec<String> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || (log && lo <= 0.0) {
        return vec![tick_label(lo), tick_label(hi)];
    }
    if log {
        let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
        return (a..=b.max(a)).map(|k| tick_label(10f64.powi(k))).collect();
    }
    let raw = (hi - lo) / 10.0;
    let decade = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&st| st >= raw)
        .unwrap_or(10.0 * decade);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last.max(first))
        .take(100)
        .map(|k| tick_label(k as f64 * step))
        .collect()
}

/// The symbol of a parameter name without its unit suffix (`tau` → τ), when it has one.
fn symbol_of(stem: &str) -> Option<&'static str> {
    Some(match stem {
        "tau" => "τ",
        "alpha" => "α",
        "beta" => "β",
        "omega" => "ω",
        "eta" => "η",
        "lambda2" => "λ2",
        "lambda3" => "λ3",
        "tet" => "TET",
        "tit" => "TIT",
        "min_ttc" => "min TTC",
        "ttc_threshold" => "TTC threshold",
        "drac" => "DRAC",
        _ => return None,
    })
}

/// Names of measures without a unit (ratios and counts): labelled `(–)`.
fn is_dimensionless(stem: &str) -> bool {
    stem.contains("amplification") || stem.contains("n_star") || stem.ends_with("ratio")
}

/// A column or JSON pointer as an axis label (docs/pictures.md): the last segment's unit
/// suffix becomes the unit (`_s` → s, `_mps` → m/s, …), its stem a symbol (`tau` → τ) or
/// words (`min_gap` → min gap), and a pointer says what it belongs to:
/// `/vehicles/1/model/tau_s` → `τ of vehicle group 1 (s)`,
/// `/leader/perturbation/0/omega_rad_s` → `ω of leader perturbation 0 (rad/s)`,
/// `max_amplification` → `max amplification (–)`.
pub fn axis_label(name: &str) -> String {
    let segments: Vec<&str> = name.split('/').filter(|s| !s.is_empty()).collect();
    let Some(&last) = segments.last() else {
        return name.to_string();
    };
    let (stem, unit) = split_unit(last);
    let what = symbol_of(stem).map_or_else(|| stem.replace('_', " "), str::to_string);
    let owner = match segments.as_slice() {
        ["vehicles", g, _, ..] => format!(" of vehicle group {g}"),
        ["leader", "perturbation", k, _, ..] => format!(" of leader perturbation {k}"),
        ["leader", _, ..] => " of the leader".to_string(),
        _ => String::new(),
    };
    match unit {
        Some(u) => format!("{what}{owner} ({u})"),
        None if is_dimensionless(stem) => format!("{what}{owner} (–)"),
        None => format!("{what}{owner}"),
    }
}

/// A legend entry for one value of a column: `ω = 0.2 rad/s`, `seed = 3`.
pub fn value_label(name: &str, value: &str) -> String {
    let last = name.rsplit('/').find(|s| !s.is_empty()).unwrap_or(name);
    let (stem, unit) = split_unit(last);
    let what = symbol_of(stem).map_or_else(|| stem.replace('_', " "), str::to_string);
    match unit {
        Some(u) => format!("{what} = {value} {u}"),
        None => format!("{what} = {value}"),
    }
}

/// A name's stem and the unit of its SI suffix: `min_gap_m` → (`min_gap`, m).
fn split_unit(name: &str) -> (&str, Option<&'static str>) {
    let lower = name.to_ascii_lowercase();
    for (suffix, unit) in SUFFIXES {
        if lower.ends_with(suffix) && lower.len() > suffix.len() {
            return (&name[..name.len() - suffix.len()], Some(unit));
        }
    }
    (name, None)
}

/// Unit suffixes, longest first: `_s2` before `_s`, `_mps2` before `_mps`.
const SUFFIXES: [(&str, &str); 11] = [
    ("_rad_s", "rad/s"),
    ("_per_s", "1/s"),
    ("_per_m", "1/m"),
    ("_mps2", "m/s²"),
    ("_mps", "m/s"),
    ("_s2", "s²"),
    ("_s", "s"),
    ("_m", "m"),
    ("_km", "km"),
    ("_hz", "Hz"),
    ("_ms", "ms"),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_of(name: &str) -> Option<&'static str> {
        split_unit(name).1
    }

    #[test]
    fn units_come_from_the_suffix() {
        assert_eq!(unit_of("tit_s2"), Some("s²"));
        assert_eq!(unit_of("tet_s"), Some("s"));
        assert_eq!(unit_of("min_gap_m"), Some("m"));
        assert_eq!(unit_of("/leader/perturbation/0/omega_rad_s"), Some("rad/s"));
        assert_eq!(unit_of("/vehicles/1/model/alpha_per_s"), Some("1/s"));
        assert_eq!(unit_of("max_amplification"), None);
        // A suffix alone is a name, not a unit.
        assert_eq!(unit_of("_s"), None);
    }

    #[test]
    fn axis_labels_are_symbols_owners_and_units() {
        assert_eq!(
            axis_label("/vehicles/1/model/tau_s"),
            "τ of vehicle group 1 (s)"
        );
        assert_eq!(
            axis_label("/leader/perturbation/0/omega_rad_s"),
            "ω of leader perturbation 0 (rad/s)"
        );
        assert_eq!(
            axis_label("/vehicles/0/controller/lambda3_m"),
            "λ3 of vehicle group 0 (m)"
        );
        assert_eq!(
            axis_label("/vehicles/1/model/alpha_per_s"),
            "α of vehicle group 1 (1/s)"
        );
        assert_eq!(axis_label("max_amplification"), "max amplification (–)");
        assert_eq!(axis_label("min_gap_m"), "min gap (m)");
        assert_eq!(axis_label("tit_s2"), "TIT (s²)");
        assert_eq!(axis_label("min_ttc_s"), "min TTC (s)");
        assert_eq!(axis_label("/vehicles/1/count"), "count of vehicle group 1");
        assert_eq!(axis_label("/seed"), "seed");
        assert_eq!(axis_label("string_stable"), "string stable");
        assert_eq!(
            value_label("/leader/perturbation/0/omega_rad_s", "0.2"),
            "ω = 0.2 rad/s"
        );
        assert_eq!(value_label("/seed", "3"), "seed = 3");
    }

    #[test]
    fn tick_labels_read_like_numbers() {
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(2.4999999999), "2.5");
        assert_eq!(tick_label(-0.0), "0");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.001), "0.001");
        assert_eq!(tick_label(1200.0), "1200");
        assert_eq!(tick_label(1e-7), "1e-7");
        assert_eq!(tick_label(-3.25e9), "-3.25e9");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
    }

    #[test]
    fn tick_labels_for_sizing() {
        // A step of 1, 2 or 5 × 10^k giving at most about ten ticks.
        assert_eq!(
            tick_labels(-1.37, 11.2, false),
            ["0", "2", "4", "6", "8", "10"]
        );
        assert_eq!(tick_labels(19.8, 20.25, false).len(), 10);
        assert_eq!(
            tick_labels(7.7e-4, 1300.0, true),
            ["0.001", "0.01", "0.1", "1", "10", "100", "1000"]
        );
    }
}
