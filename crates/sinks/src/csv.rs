//! The trajectory CSV of docs/format.md §5: `t,vehicle,kind,x,v,a,spacing,gap`, one row per vehicle
//! per recorded step, numbers as the shortest text that reads back to the same f64.
//!
//! The rows are on the hot path of `run --csv`, where csv's writer (a record per row, a
//! quoting scan and a copy per field) costs as much again as formatting the numbers, so rows
//! are built as bytes. What could ever need quoting goes through csv's writer: the header, and
//! the one text field, `kind`, once per kind at the start. Numbers (digits, `.`, `-`, `e`)
//! and ids cannot need it.
//!
//! A run with cut-ins or cut-outs (its frames name each vehicle's predecessor) has a ninth
//! column, `predecessor` (docs/format.md §7; empty for the leader), and rows only for the vehicles
//! in the lane at that step. The header waits for the first frame, which tells which.

use std::io::Write;

use stopgo_sim::observer::{Frame, Observer, ObserverError, RunEnd, RunInfo, VehicleKind};

/// Writes frames as CSV rows to any writer (the CLI gives it a temporary file).
pub struct CsvSink<W: Write> {
    out: W,
    kinds: Vec<VehicleKind>,
    // The `kind` cell of each kind of the run, as csv's writer writes it.
    kind_cells: Vec<(VehicleKind, Vec<u8>)>,
    line: Vec<u8>,
    floats: zmij::Buffer,
    /// The header is still to be written (at the first frame, or at the end).
    header_pending: bool,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            kinds: Vec::new(),
            kind_cells: Vec::new(),
            line: Vec::with_capacity(256),
            floats: zmij::Buffer::new(),
            header_pending: false,
        }
    }

    /// The writer back (flushed).
    pub fn into_inner(mut self) -> Result<W, ObserverError> {
        self.out.flush()?;
        Ok(self.out)
    }

    fn number(&mut self, x: f64) {
        // NaN marks "not defined" (the open-road leader's spacing): an empty cell.
        if x.is_finite() {
            self.line
                .extend_from_slice(self.floats.format_finite(x).as_bytes());
        }
    }
}

/// `fields` as one CSV line with its newline, as csv's writer writes it: a field is quoted
/// (RFC 4180) when it holds a comma, a quote or a line break.
fn csv_line(fields: &[&str]) -> Vec<u8> {
    let mut bytes = Vec::new();
    {
        // `flexible`: the one error left to csv's writer is I/O, which a Vec never gives
        // (as `write!` to a String).
        let mut writer = csv::WriterBuilder::new()
            .flexible(true)
            .from_writer(&mut bytes);
        let _ = writer.write_record(fields);
        let _ = writer.flush();
    }
    bytes
}

/// `text` as one field, as csv's writer writes it (the line without its newline).
fn csv_cell(text: &str) -> Vec<u8> {
    let mut cell = csv_line(&[text]);
    cell.pop();
    cell
}

impl<W: Write> CsvSink<W> {
    fn write_header(&mut self, predecessor: bool) -> Result<(), ObserverError> {
        self.header_pending = false;
        let header = ["t", "vehicle", "kind", "x", "v", "a", "spacing", "gap"];
        let line = if predecessor {
            csv_line(&[&header[..], &["predecessor"]].concat())
        } else {
            csv_line(&header)
        };
        self.out.write_all(&line)?;
        Ok(())
    }
}

impl<W: Write + Send> Observer for CsvSink<W> {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        self.kinds = info.kinds.to_vec();
        self.kind_cells.clear();
        for &kind in info.kinds {
            if !self.kind_cells.iter().any(|(k, _)| *k == kind) {
                self.kind_cells.push((kind, csv_cell(kind.as_str())));
            }
        }
        self.header_pending = true;
        Ok(())
    }

    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let lane_changes = !f.predecessor.is_empty();
        if self.header_pending {
            self.write_header(lane_changes)?;
        }
        for i in 0..f.x_m.len() {
            // Not in the lane at this step (before its cut-in, after its cut-out).
            if lane_changes && f.x_m[i].is_nan() {
                continue;
            }
            self.line.clear();
            self.number(f.t_s);
            self.line.push(b',');
            self.line
                .extend_from_slice(itoa::Buffer::new().format(i).as_bytes());
            self.line.push(b',');
            let kind = self.kinds[i];
            if let Some((_, cell)) = self.kind_cells.iter().find(|(k, _)| *k == kind) {
                self.line.extend_from_slice(cell);
            }
            for x in [
                f.x_m[i],
                f.v_mps[i],
                f.a_mps2[i],
                f.spacing_m[i],
                f.gap_m[i],
            ] {
                self.line.push(b',');
                self.number(x);
            }
            if lane_changes {
                self.line.push(b',');
                if let Some(p) = f.predecessor[i] {
                    self.line
                        .extend_from_slice(itoa::Buffer::new().format(p).as_bytes());
                }
            }
            self.line.push(b'\n');
            self.out.write_all(&self.line)?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), ObserverError> {
        self.out.flush()?;
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd) -> Result<(), ObserverError> {
        if self.header_pending {
            self.write_header(false)?;
        }
        self.out.flush()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_quoted_by_csv_rules() {
        assert_eq!(csv_cell("hdv"), b"hdv");
        assert_eq!(csv_cell("a,b"), b"\"a,b\"");
        assert_eq!(csv_cell("say \"hi\""), b"\"say \"\"hi\"\"\"");
        assert_eq!(csv_cell("two\nlines"), b"\"two\nlines\"");
        assert_eq!(csv_line(&["t", "x y", ""]), b"t,x y,\n");
    }

    #[test]
    fn rows_read_back_exactly() {
        let kinds = [VehicleKind::Leader, VehicleKind::Cav];
        let lengths = [5.0, 5.0];
        let info = RunInfo {
            scenario_name: "t",
            seed: 0,
            dt_s: 0.1,
            steps: 1,
            record_every: 1,
            kinds: &kinds,
            lengths_m: &lengths,
            ring_length_m: None,
        };
        let mut sink = CsvSink::new(Vec::new());
        sink.start(&info).unwrap();
        let x = [0.1 + 0.2, -27.513014786122742];
        let v = [20.1168, 1e-300];
        let a = [0.0, -1.5];
        let spacing = [f64::NAN, x[0] - x[1]];
        let gap = [f64::NAN, spacing[1] - 5.0];
        let frame = Frame {
            step: 0,
            t_s: 0.30000000000000004,
            x_m: &x,
            v_mps: &v,
            a_mps2: &a,
            spacing_m: &spacing,
            gap_m: &gap,
            predecessor: &[],
        };
        sink.record(&frame).unwrap();
        let text = String::from_utf8(sink.into_inner().unwrap()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,vehicle,kind,x,v,a,spacing,gap"));
        let row0: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row0[1..3], ["0", "leader"]);
        assert_eq!(row0[6..], ["", ""]);
        let row1: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .enumerate()
            .filter(|(i, _)| *i != 2)
            .map(|(_, s)| s.parse().unwrap())
            .collect();
        assert_eq!(
            row1,
            vec![
                0.30000000000000004,
                1.0,
                x[1],
                v[1],
                a[1],
                spacing[1],
                gap[1]
            ]
        );
    }
}
