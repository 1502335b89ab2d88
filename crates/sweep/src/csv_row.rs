//! The sweep CSV (docs/format.md §4): the header and one row per run.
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

use csv::ByteRecord;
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
    let mut record = ByteRecord::new();
    record.push_field(b"run");
    for a in &sweep.axes {
        record.push_field(a.header().as_bytes());
    }
    for c in METRIC_COLUMNS {
        record.push_field(c.as_bytes());
    }
    if sweep.frequency_domain {
        record.push_field(b"n_star");
    }
    record.push_field(b"end");
    record.push_field(b"t_end_s");
    if sweep.penetration_axis().is_some() {
        record.push_field(b"penetration_cavs");
    }
    csv_line(&record)
}

/// `run,<axis values>,` — the start of run `run`'s row (resume checks it).
pub fn row_prefix(sweep: &SweepFile, run: usize) -> String {
    let mut record = prefix_record(sweep, run);
    // An empty last field: the line ends with the delimiter that the metrics follow.
    record.push_field(b"");
    let mut line = csv_line(&record);
    line.pop();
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
    let mut record = prefix_record(sweep, run);
    record.push_field(bool_text(summary.collided).as_bytes());
    push_f64(&mut record, Some(summary.tet_s));
    push_f64(&mut record, Some(summary.tit_s2));
    push_f64(&mut record, summary.min_ttc_s);
    push_f64(&mut record, summary.min_gap_m);
    push_f64(&mut record, summary.max_amplification);
    record.push_field(summary.string_stable.map_or("", bool_text).as_bytes());
    if sweep.frequency_domain {
        push_integer(&mut record, n_star);
    }
    record.push_field(summary.end.as_bytes());
    push_f64(&mut record, Some(summary.t_end_s));
    if sweep.penetration_axis().is_some() {
        push_integer(&mut record, penetration_cavs);
    }
    csv_line(&record)
}

/// The run number a row starts with.
pub fn run_of(line: &str) -> Option<usize> {
    line.split(',').next()?.parse().ok()
}

/// The run number and the axis values of run `run`.
fn prefix_record(sweep: &SweepFile, run: usize) -> ByteRecord {
    let mut record = ByteRecord::new();
    record.push_field(itoa::Buffer::new().format(run).as_bytes());
    for v in sweep.values(run) {
        push_value(&mut record, &v);
    }
    record
}

/// `record` as one CSV line with its newline, as csv's writer writes it: a field is quoted
/// (RFC 4180) when it holds a comma, a quote or a line break.
fn csv_line(record: &ByteRecord) -> String {
    let mut bytes = Vec::with_capacity(2 * record.as_slice().len() + 3 * record.len() + 2);
    {
        // `flexible`: the one error left to csv's writer is I/O, which a Vec never gives
        // (as `write!` to a String).
        let mut writer = csv::WriterBuilder::new()
            .flexible(true)
            .from_writer(&mut bytes);
        let _ = writer.write_byte_record(record);
        let _ = writer.flush();
    }
    // Every field is text (numbers, names, axis values): the line is too.
    String::from_utf8_lossy(&bytes).into_owned()
}

fn bool_text(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

/// A number in full precision; NaN and infinities (a blown-up run) are empty cells.
fn push_f64(record: &mut ByteRecord, x: Option<f64>) {
    match x.filter(|x| x.is_finite()) {
        Some(x) => record.push_field(zmij::Buffer::new().format_finite(x).as_bytes()),
        None => record.push_field(b""),
    }
}

/// An integer, or an empty cell.
fn push_integer<I: itoa::Integer>(record: &mut ByteRecord, n: Option<I>) {
    match n {
        Some(n) => record.push_field(itoa::Buffer::new().format(n).as_bytes()),
        None => record.push_field(b""),
    }
}

/// An axis value as a cell: text as it is (csv quotes it if need be), lists and objects as
/// compact JSON.
fn push_value(record: &mut ByteRecord, v: &Value) {
    match v {
        Value::Null => record.push_field(b""),
        Value::Bool(b) => record.push_field(bool_text(*b).as_bytes()),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                push_integer(record, Some(i));
            } else if let Some(u) = n.as_u64() {
                push_integer(record, Some(u));
            } else {
                push_f64(record, n.as_f64());
            }
        }
        Value::String(s) => record.push_field(s.as_bytes()),
        Value::Array(_) | Value::Object(_) => record.push_field(v.to_string().as_bytes()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// `v` as the cell of a row: the text csv writes between two delimiters.
    fn cell(v: Value) -> String {
        let mut record = ByteRecord::new();
        record.push_field(b"0");
        push_value(&mut record, &v);
        record.push_field(b"1");
        let line = csv_line(&record);
        line.strip_prefix("0,")
            .and_then(|l| l.strip_suffix(",1\n"))
            .unwrap_or_else(|| panic!("{line:?}"))
            .to_string()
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
    fn text_with_line_breaks_is_quoted() {
        assert_eq!(cell(json!("a\nb")), "\"a\nb\"");
        assert_eq!(cell(json!("a\rb")), "\"a\rb\"");
        assert_eq!(cell(json!("semi;colon")), "semi;colon");
    }

    #[test]
    fn non_finite_metrics_are_empty() {
        let mut record = ByteRecord::new();
        push_f64(&mut record, Some(f64::NAN));
        push_f64(&mut record, Some(f64::INFINITY));
        push_f64(&mut record, None);
        assert_eq!(csv_line(&record), ",,\n");
    }
}
