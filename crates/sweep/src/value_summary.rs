//! The per-value summary of a sweep: for every axis and every value it takes, the runs with
//! that value — how many, how many collided (with the Wilson 95 % interval), the share judged
//! string stable, and the spread of the wave amplification and of the least gap. The summary
//! is read from the sweep's CSV alone, so it is the same for a merged sweep as for one run
//! whole.
//!
//! CSV (`stopgo sweep --by-value FILE.csv`):
//!
//! ```text
//! axis,value,runs,collided,collided_wilson95_lo,collided_wilson95_hi,string_stable_share,
//! amplification_min,amplification_median,amplification_max,min_gap_min_m,min_gap_p5_m,min_gap_median_m
//! ```
//!
//! Quantiles interpolate linearly between order statistics (the ensemble's definition);
//! empty cells where no run of the value has the metric.

use std::fmt::Write as _;

use csv::{ByteRecord, ReaderBuilder};
use stopgo_ensemble::wilson95;

/// One axis value's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueSummary {
    pub axis: String,
    pub value: String,
    pub runs: usize,
    pub collided: usize,
    pub collided_wilson95: [f64; 2],
    /// Among the runs that have a verdict.
    pub string_stable_share: Option<f64>,
    /// min, median, max.
    pub amplification: Option<[f64; 3]>,
    /// min, 5th percentile, median, m.
    pub min_gap_m: Option<[f64; 3]>,
}

/// The CSV header of the summary, with its newline.
pub const HEADER: &str = "axis,value,runs,collided,collided_wilson95_lo,collided_wilson95_hi,\
string_stable_share,amplification_min,amplification_median,amplification_max,min_gap_min_m,\
min_gap_p5_m,min_gap_median_m\n";

fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    match sorted.get(lo + 1) {
        Some(&next) => sorted[lo] + (h - lo as f64) * (next - sorted[lo]),
        None => sorted[lo],
    }
}

fn three(mut x: Vec<f64>, p: [f64; 3]) -> Option<[f64; 3]> {
    if x.is_empty() {
        return None;
    }
    x.sort_by(f64::total_cmp);
    Some(p.map(|p| quantile(&x, p)))
}

/// The summaries of a sweep CSV's text (header first; the axis columns are those between
/// `run` and `collided`), axis by axis, values in order of first appearance.
pub fn value_summaries(text: &str) -> Result<Vec<ValueSummary>, String> {
    let mut reader = ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = reader
        .byte_headers()
        .map_err(|e| format!("not a sweep CSV: {e}"))?
        .clone();
    let col = |name: &str| header.iter().position(|h| h == name.as_bytes());
    let (Some(collided), Some(stable), Some(amp), Some(gap)) = (
        col("collided"),
        col("string_stable"),
        col("max_amplification"),
        col("min_gap_m"),
    ) else {
        return Err("not a sweep CSV: its header lacks the metric columns".into());
    };
    let axes: Vec<(usize, String)> = (1..collided)
        .map(|i| (i, String::from_utf8_lossy(&header[i]).into_owned()))
        .collect();
    let mut rows: Vec<ByteRecord> = Vec::new();
    for r in reader.byte_records() {
        rows.push(r.map_err(|e| format!("not a sweep CSV: {e}"))?);
    }
    let num = |r: &ByteRecord, i: usize| -> Option<f64> {
        std::str::from_utf8(r.get(i)?).ok()?.parse().ok()
    };
    let mut out = Vec::new();
    for (i, name) in axes {
        let mut values: Vec<Vec<u8>> = Vec::new();
        for r in &rows {
            let v = r.get(i).unwrap_or_default();
            if !values.iter().any(|x| x == v) {
                values.push(v.to_vec());
            }
        }
        for v in values {
            let these: Vec<&ByteRecord> = rows
                .iter()
                .filter(|r| r.get(i).unwrap_or_default() == v.as_slice())
                .collect();
            let runs = these.len();
            let n_collided = these
                .iter()
                .filter(|r| r.get(collided) == Some(b"true".as_slice()))
                .count();
            let verdicts: Vec<bool> = these
                .iter()
                .filter_map(|r| match r.get(stable) {
                    Some(b"true") => Some(true),
                    Some(b"false") => Some(false),
                    _ => None,
                })
                .collect();
            out.push(ValueSummary {
                axis: name.clone(),
                value: String::from_utf8_lossy(&v).into_owned(),
                runs,
                collided: n_collided,
                collided_wilson95: wilson95(n_collided, runs).unwrap_or([0.0, 1.0]),
                string_stable_share: (!verdicts.is_empty()).then(|| {
                    verdicts.iter().filter(|&&s| s).count() as f64 / verdicts.len() as f64
                }),
                amplification: three(
                    these.iter().filter_map(|r| num(r, amp)).collect(),
                    [0.0, 0.5, 1.0],
                ),
                min_gap_m: three(
                    these.iter().filter_map(|r| num(r, gap)).collect(),
                    [0.0, 0.05, 0.5],
                ),
            });
        }
    }
    Ok(out)
}

fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), |x| format!("{x:?}"))
}

/// The summaries as CSV, header first.
pub fn to_csv(s: &[ValueSummary]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut out = HEADER.to_string();
    for v in s {
        let a = v.amplification.map(|a| a.map(Some)).unwrap_or([None; 3]);
        let g = v.min_gap_m.map(|a| a.map(Some)).unwrap_or([None; 3]);
        let record = [
            v.axis.clone(),
            v.value.clone(),
            v.runs.to_string(),
            v.collided.to_string(),
            format!("{:?}", v.collided_wilson95[0]),
            format!("{:?}", v.collided_wilson95[1]),
            cell(v.string_stable_share),
            cell(a[0]),
            cell(a[1]),
            cell(a[2]),
            cell(g[0]),
            cell(g[1]),
            cell(g[2]),
        ];
        let _ = w.write_record(record);
    }
    let _ = w.flush();
    out.push_str(&String::from_utf8_lossy(
        &w.into_inner().unwrap_or_default(),
    ));
    out
}

/// The summaries as a table for the terminal.
pub fn table(s: &[ValueSummary]) -> String {
    let mut t = String::new();
    let f = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    let mut last = "";
    for v in s {
        if v.axis != last {
            let _ = writeln!(
                t,
                "{}\n  {:>14} {:>5} {:>8} {:>16} {:>7} {:>20} {:>22}",
                v.axis,
                "value",
                "runs",
                "collided",
                "Wilson 95 %",
                "stable",
                "amp min/med/max",
                "gap m min/p5/med"
            );
            last = &v.axis;
        }
        let a = v.amplification.map(|a| a.map(Some)).unwrap_or([None; 3]);
        let g = v.min_gap_m.map(|a| a.map(Some)).unwrap_or([None; 3]);
        let wilson = format!(
            "[{:.3}, {:.3}]",
            v.collided_wilson95[0], v.collided_wilson95[1]
        );
        let amp = format!("{}/{}/{}", f(a[0]), f(a[1]), f(a[2]));
        let gap = format!("{}/{}/{}", f(g[0]), f(g[1]), f(g[2]));
        let _ = writeln!(
            t,
            "  {:>14} {:>5} {:>8} {wilson:>16} {:>7} {amp:>20} {gap:>22}",
            v.value,
            v.runs,
            v.collided,
            f(v.string_stable_share),
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_value_summarises_its_runs() {
        let text = "run,/seed,penetration,collided,tet_s,tit_s2,min_ttc_s,min_gap_m,max_amplification,string_stable,end,t_end_s\n\
            0,1,0,true,0,0,,-0.5,2.0,false,collision,10\n\
            1,1,0.5,false,0,0,,3.0,0.5,true,completed,100\n\
            2,2,0,false,0,0,,4.0,1.5,false,completed,100\n\
            3,2,0.5,false,0,0,,6.0,0.25,true,completed,100\n";
        let s = value_summaries(text).unwrap();
        assert_eq!(s.len(), 4);
        assert_eq!((s[0].axis.as_str(), s[0].value.as_str()), ("/seed", "1"));
        assert_eq!((s[0].runs, s[0].collided), (2, 1));
        assert_eq!(s[0].collided_wilson95, wilson95(1, 2).unwrap());
        assert_eq!(s[0].string_stable_share, Some(0.5));
        assert_eq!(s[0].amplification, Some([0.5, 1.25, 2.0]));
        let p0 = &s[2];
        assert_eq!((p0.axis.as_str(), p0.value.as_str()), ("penetration", "0"));
        assert_eq!(p0.string_stable_share, Some(0.0));
        // Gaps −0.5 and 4: the 5th percentile 5 % of the way.
        assert_eq!(p0.min_gap_m, Some([-0.5, -0.5 + 0.05 * 4.5, 1.75]));
        assert_eq!(s[3].collided, 0);
        let csv = to_csv(&s);
        assert!(csv.starts_with(HEADER));
        assert_eq!(csv.lines().count(), 5);
        assert!(table(&s).contains("penetration"));
        assert!(value_summaries("a,b\n1,2\n").is_err());
    }
}
