//! The trajectory CSV of SPEC §5: `t,vehicle,kind,x,v,a,spacing,gap`, one row per vehicle per
//! recorded step, numbers as the shortest text that reads back to the same f64.

use std::io::Write;

use stopgo_sim::observer::{Frame, Observer, ObserverError, RunEnd, RunInfo, VehicleKind};

/// Writes frames as CSV rows to any writer (the CLI gives it a temporary file).
pub struct CsvSink<W: Write> {
    out: W,
    kinds: Vec<VehicleKind>,
    line: Vec<u8>,
    floats: zmij::Buffer,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            kinds: Vec::new(),
            line: Vec::with_capacity(256),
            floats: zmij::Buffer::new(),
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

impl<W: Write + Send> Observer for CsvSink<W> {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        self.kinds = info.kinds.to_vec();
        self.out.write_all(b"t,vehicle,kind,x,v,a,spacing,gap\n")?;
        Ok(())
    }

    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        for i in 0..f.x_m.len() {
            self.line.clear();
            self.number(f.t_s);
            self.line.push(b',');
            self.line
                .extend_from_slice(itoa::Buffer::new().format(i).as_bytes());
            self.line.push(b',');
            self.line
                .extend_from_slice(self.kinds[i].as_str().as_bytes());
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
