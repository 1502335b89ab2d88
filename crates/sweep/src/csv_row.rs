//! The sweep CSV (SPEC §4): the header and one row per run.
//!
//! ```text
//! run,<one column per axis, headed by its pointer or "penetration">,
//! collided,tet_s,tit_s2,min_ttc_s,min_gap_m,max_amplification,string_stable,
//! [n_star,]end,t_end_s[,penetration_cavs]
//! ```
//!
//! `n_star` only with `"frequency_domain": true`; `end` is how the run ended (`completed`,
//! `collision` with `on_collision: stop`, `non_finite` when the state blew up — the metrics
//! are then those of the steps before); `t_end_s` where it ended; `penetration_cavs` (with a
//! penetration axis) how many HDVs became CAVs. Numbers are the shortest text that reads back
//! to the same f64, integers plain, booleans `true`/`false`, a missing value an empty cell;
//! axis values that are strings, lists or objects are written as text or compact JSON,
//! quoted (RFC 4180) when they hold a comma, a quote or a line break. Nothing in a row depends
//! on the thread count, the shard or the wall clock.

use serde_json::Value;

use super::sweep_file::SweepFile;
use stopgo_sim::summary::Summary;

/// The metric columns every sweep has, in order.
pub const METRIC_COLUMNS: [&str; 7] = [
    "collided",
    "tet_s",
    "tit_s2",
    "min_ttc_s",
    "min_gap_m",
    "max_amplification",
    "string_stable",
];

/// The header line of `sweep`'s CSV, with its newline.
pub fn header(sweep: &SweepFile) -> String {
    let mut line = String::from("run");
    for a in &sweep.axes {
        line.push(',');
        push_text(&mut line, a.header());
    }
    for c in METRIC_COLUMNS {
        line.push(',');
        line.push_str(c);
    }
    if sweep.frequency_domain {
        line.push_str(",n_star");
    }
    line.push_str(",end,t_end_s");
    if sweep.penetration_axis().is_some() {
        line.push_str(",penetration_cavs");
    }
    line.push('\n');
    line
}

/// `run,<axis values>,` — the start of run `run`'s row (resume checks it).
pub fn row_prefix(sweep: &SweepFile, run: usize) -> String {
    let mut line = itoa::Buffer::new().format(run).to_string();
    for v in sweep.values(run) {
        line.push(',');
        push_value(&mut line, &v);
    }
    line.push(',');
    line
}

/// Run `run`'s row, with its newline: its summary, and `n_star` and the number of CAVs the
/// penetration axis added when the sweep has those columns.
pub fn row(
    sweep: &SweepFile,
    run: usize,
    summary: &Summary,
    n_star: Option<i32>,
    penetration_cavs: Option<usize>,
) -> String {
    let mut line = row_prefix(sweep, run);
    line.push_str(bool_text(summary.collided));
    line.push(',');
    push_f64(&mut line, Some(summary.tet_s));
    line.push(',');
    push_f64(&mut line, Some(summary.tit_s2));
    line.push(',');
    push_f64(&mut line, summary.min_ttc_s);
    line.push(',');
    push_f64(&mut line, summary.min_gap_m);
    line.push(',');
    push_f64(&mut line, summary.max_amplification);
    line.push(',');
    if let Some(b) = summary.string_stable {
        line.push_str(bool_text(b));
    }
    if sweep.frequency_domain {
        line.push(',');
        if let Some(n) = n_star {
            line.push_str(itoa::Buffer::new().format(n));
        }
    }
    line.push(',');
    line.push_str(summary.end);
    line.push(',');
    push_f64(&mut line, Some(summary.t_end_s));
    if sweep.penetration_axis().is_some() {
        line.push(',');
        if let Some(n) = penetration_cavs {
            line.push_str(itoa::Buffer::new().format(n));
        }
    }
    line.push('\n');
    line
}

/// The run number a row starts with.
pub fn run_of(line: &str) -> Option<usize> {
    line.split(',').next()?.parse().ok()
}

fn bool_text(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

/// A number in full precision; NaN and infinities (a blown-up run) are empty cells.
fn push_f64(line: &mut String, x: Option<f64>) {
    if let Some(x) = x.filter(|x| x.is_finite()) {
        line.push_str(zmij::Buffer::new().format_finite(x));
    }
}

/// An axis value as a cell.
fn push_value(line: &mut String, v: &Value) {
    match v {
        Value::Null => {}
        Value::Bool(b) => line.push_str(bool_text(*b)),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                line.push_str(itoa::Buffer::new().format(i));
            } else if let Some(u) = n.as_u64() {
                line.push_str(itoa::Buffer::new().format(u));
            } else {
                push_f64(line, n.as_f64());
            }
        }
        Value::String(s) => push_text(line, s),
        Value::Array(_) | Value::Object(_) => push_text(line, &v.to_string()),
    }
}

/// Text as a cell, quoted when it holds a comma, a quote or a line break.
fn push_text(line: &mut String, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        line.push('"');
        line.push_str(&s.replace('"', "\"\""));
        line.push('"');
    } else {
        line.push_str(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn cell(v: Value) -> String {
        let mut s = String::new();
        push_value(&mut s, &v);
        s
    }

    #[test]
    fn numbers_read_back_exactly() {
        for x in [0.1, 1.0 / 3.0, 1e-300, 20.1168, -2.5e7, 0.0] {
            let text = cell(json!(x));
            assert_eq!(text.parse::<f64>().unwrap(), x, "{text}");
        }
        assert_eq!(cell(json!(3)), "3");
        assert_eq!(cell(json!(u64::MAX)), u64::MAX.to_string());
        assert_eq!(cell(json!(0.5)), "0.5");
        assert_eq!(cell(Value::Null), "");
        assert_eq!(cell(json!(true)), "true");
    }

    #[test]
    fn text_with_commas_or_quotes_is_quoted() {
        assert_eq!(cell(json!("rk4")), "rk4");
        assert_eq!(cell(json!("a,b")), "\"a,b\"");
        assert_eq!(
            cell(json!({"k": "x\"y"})),
            "\"{\"\"k\"\":\"\"x\\\"\"y\"\"}\""
        );
        assert_eq!(cell(json!([1, 2])), "\"[1,2]\"");
    }

    #[test]
    fn non_finite_metrics_are_empty() {
        let mut s = String::new();
        push_f64(&mut s, Some(f64::NAN));
        push_f64(&mut s, Some(f64::INFINITY));
        push_f64(&mut s, None);
        assert_eq!(s, "");
    }
}
