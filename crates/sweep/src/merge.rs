//! `stopgo sweep --merge`: the shards' CSVs joined into the CSV of the whole sweep.
//!
//! Every shard file must have the same header and end with a whole row; every run must appear
//! once. The runs must be 0, 1, …, without a gap; given the sweep file too, the header must be
//! its header and the runs exactly 0..its run count (without it, missing runs after the last
//! one present cannot be seen). The result is the header and the rows in run order: byte for
//! byte the file the unsharded sweep writes.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::csv_row;
use super::error::SweepError;
use super::sweep_file::SweepFile;

/// Joins shard texts, each named by its label (a file name), into one CSV. `expected` is the
/// sweep's header and number of runs, when known.
pub fn merge_texts(
    inputs: &[(String, String)],
    expected: Option<(&str, usize)>,
) -> Result<String, SweepError> {
    let fail = |m: String| SweepError::Merge(m);
    let Some((first_name, first)) = inputs.first() else {
        return Err(fail("--merge needs the shard files to join".into()));
    };
    let header = first
        .split_inclusive('\n')
        .next()
        .filter(|h| h.ends_with('\n'))
        .ok_or_else(|| fail(format!("{first_name}: no header line")))?;
    if let Some((h, _)) = expected {
        if h != header {
            return Err(fail(format!(
                "{first_name}: its header `{}` is not this sweep's `{}`",
                header.trim_end(),
                h.trim_end()
            )));
        }
    }
    let mut rows: BTreeMap<usize, (&str, &str)> = BTreeMap::new();
    for (name, text) in inputs {
        let mut lines = text.split_inclusive('\n');
        if lines.next() != Some(header) {
            return Err(fail(format!(
                "{name}: its header differs from {first_name}'s: shards of another sweep?"
            )));
        }
        for (j, line) in lines.enumerate() {
            if !line.ends_with('\n') {
                return Err(fail(format!(
                    "{name}: row {} is cut short: an interrupted shard (finish it with --resume)",
                    j + 1
                )));
            }
            let run = csv_row::run_of(line).ok_or_else(|| {
                fail(format!(
                    "{name}: row {} does not start with a run number",
                    j + 1
                ))
            })?;
            if let Some((other, _)) = rows.insert(run, (name.as_str(), line)) {
                return Err(fail(format!("run {run} is in both {other} and {name}")));
            }
        }
    }
    let total = match expected {
        Some((_, n)) => n,
        None => rows.keys().next_back().map_or(0, |&r| r + 1),
    };
    if let Some((&beyond, (name, _))) = rows.range(total..).next() {
        return Err(fail(format!(
            "{name}: run {beyond} is not in this sweep ({total} runs)"
        )));
    }
    let missing: Vec<usize> = (0..total).filter(|r| !rows.contains_key(r)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|r| r.to_string()).collect();
        return Err(fail(format!(
            "{} of {total} runs are missing: {}{} — a shard file not given, or not finished",
            missing.len(),
            shown.join(", "),
            if missing.len() > 10 { ", …" } else { "" }
        )));
    }
    let mut out = String::with_capacity(inputs.iter().map(|(_, t)| t.len()).sum());
    out.push_str(header);
    for (_, line) in rows.values() {
        out.push_str(line);
    }
    Ok(out)
}

/// Reads the shard files and joins them (see [`merge_texts`]); `sweep` checks the header and
/// the run count.
pub fn merge_files(paths: &[PathBuf], sweep: Option<&SweepFile>) -> Result<String, SweepError> {
    let inputs = paths
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|e| SweepError::Merge(format!("{}: cannot read: {e}", p.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let header = sweep.map(csv_row::header);
    let expected = match (&header, sweep) {
        (Some(h), Some(s)) => Some((h.as_str(), s.run_count())),
        _ => None,
    };
    merge_texts(&inputs, expected)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(rows: &[usize]) -> String {
        let mut s = String::from("run,x\n");
        for r in rows {
            s.push_str(&format!("{r},{}\n", r * 10));
        }
        s
    }

    fn named(texts: &[String]) -> Vec<(String, String)> {
        texts
            .iter()
            .enumerate()
            .map(|(i, t)| (format!("s{i}.csv"), t.clone()))
            .collect()
    }

    #[test]
    fn joins_in_run_order() {
        let shards = [shard(&[0, 3, 6]), shard(&[2, 5]), shard(&[1, 4])];
        let all = merge_texts(&named(&shards), Some(("run,x\n", 7))).unwrap();
        assert_eq!(all, shard(&[0, 1, 2, 3, 4, 5, 6]));
    }

    #[test]
    fn refuses_gaps_duplicates_cut_rows_and_other_headers() {
        let gap = merge_texts(&named(&[shard(&[0, 2]), shard(&[3])]), None).unwrap_err();
        assert!(gap.to_string().contains("missing: 1"), "{gap}");
        // Without the sweep, a missing tail is invisible; with it, it is not.
        assert!(merge_texts(&named(&[shard(&[0, 1])]), None).is_ok());
        let tail = merge_texts(&named(&[shard(&[0, 1])]), Some(("run,x\n", 3))).unwrap_err();
        assert!(tail.to_string().contains("missing: 2"), "{tail}");
        let dup = merge_texts(&named(&[shard(&[0, 1]), shard(&[1])]), None).unwrap_err();
        assert!(dup.to_string().contains("run 1 is in both"), "{dup}");
        let cut = format!("{}2,2", shard(&[0, 1]));
        assert!(merge_texts(&named(&[cut]), None).is_err());
        let other = "run,y\n1,1\n".to_string();
        assert!(merge_texts(&named(&[shard(&[0]), other]), None).is_err());
        assert!(merge_texts(&named(&[shard(&[0, 1, 5])]), Some(("run,x\n", 3))).is_err());
    }
}
