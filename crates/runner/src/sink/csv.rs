//! The trajectory CSV of SPEC §5: `t,vehicle,kind,x,v,a,spacing,gap`, one row per vehicle per
//! recorded step, numbers as the shortest text that reads back to the same f64. Rows go
//! through csv's writer, which quotes a field that needs it (none of today's do).

use std::io::Write;

use csv::ByteRecord;

use crate::observer::{Frame, Observer, ObserverError, RunEnd, RunInfo, VehicleKind};

/// Writes frames as CSV rows to any writer (the CLI gives it a temporary file).
pub struct CsvSink<W: Write> {
    out: csv::Writer<W>,
    kinds: Vec<VehicleKind>,
    // One record, reused for every row: no allocation per row.
    record: ByteRecord,
    floats: zmij::Buffer,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out: csv::WriterBuilder::new()
                .buffer_capacity(1 << 16)
                .from_writer(out),
            kinds: Vec::new(),
            record: ByteRecord::with_capacity(256, 8),
            floats: zmij::Buffer::new(),
        }
    }

    /// The writer back (flushed).
    pub fn into_inner(self) -> Result<W, ObserverError> {
        self.out
            .into_inner()
            .map_err(|e| ObserverError(e.error().to_string()))
    }

    fn number(&mut self, x: f64) {
        // NaN marks "not defined" (the open-road leader's spacing): an empty cell.
        if x.is_finite() {
            self.record
                .push_field(self.floats.format_finite(x).as_bytes());
        } else {
            self.record.push_field(b"");
        }
    }
}

fn write_error(e: csv::Error) -> ObserverError {
    ObserverError(e.to_string())
}

impl<W: Write + Send> Observer for CsvSink<W> {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        self.kinds = info.kinds.to_vec();
        self.out
            .write_record(["t", "vehicle", "kind", "x", "v", "a", "spacing", "gap"])
            .map_err(write_error)
    }

    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        for i in 0..f.x_m.len() {
            self.record.clear();
            self.number(f.t_s);
            self.record
                .push_field(itoa::Buffer::new().format(i).as_bytes());
            self.record.push_field(self.kinds[i].as_str().as_bytes());
            for x in [
                f.x_m[i],
                f.v_mps[i],
                f.a_mps2[i],
                f.spacing_m[i],
                f.gap_m[i],
            ] {
                self.number(x);
            }
            self.out
                .write_byte_record(&self.record)
                .map_err(write_error)?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), ObserverError> {
        self.out.flush()?;
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd) -> Result<(), ObserverError> {
        self.out.flush()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
