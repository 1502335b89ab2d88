//! One run of the design — a candidate on a disturbance with one seed — as a CSV row, and
//! back. The rows are the design's data: the table, the JSON and the answer are computed
//! from them alone, so a merged or resumed design says what the unsharded one says. Numbers
//! are written in Rust's shortest round-trip form, so reading a row back gives the same bits.

use crate::candidate::Candidate;

/// The CSV header, with its newline.
pub const HEADER: &str = "run,candidate,k1,k2,k3,penetration,disturbance,seed,collided,\
min_gap_m,max_drac_mps2,tet_s,late_amplification,end,t_end_s,vehicle_steps\n";

/// What one run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    pub run: usize,
    pub candidate: usize,
    pub disturbance: usize,
    pub seed: u64,
    pub collided: bool,
    pub min_gap_m: Option<f64>,
    pub max_drac_mps2: Option<f64>,
    pub tet_s: f64,
    pub late_amplification: Option<f64>,
    /// `completed`, `collision` or `non_finite`.
    pub end: String,
    pub t_end_s: f64,
    pub vehicle_steps: u64,
}

fn num(x: Option<f64>) -> String {
    x.map_or(String::new(), |x| format!("{x:?}"))
}

/// `run,candidate,k1,k2,k3,penetration,disturbance,seed,` — what identifies a row.
pub fn row_prefix(run: usize, c: &Candidate, disturbance: &str, seed: u64) -> String {
    format!(
        "{run},{},{:?},{:?},{:?},{},{disturbance},{seed},",
        c.id,
        c.k1,
        c.k2,
        c.k3,
        num(c.penetration)
    )
}

impl RunRow {
    /// The row with its newline.
    pub fn to_line(&self, c: &Candidate, disturbance: &str) -> String {
        format!(
            "{}{},{},{},{:?},{},{},{:?},{}\n",
            row_prefix(self.run, c, disturbance, self.seed),
            self.collided,
            num(self.min_gap_m),
            num(self.max_drac_mps2),
            self.tet_s,
            num(self.late_amplification),
            self.end,
            self.t_end_s,
            self.vehicle_steps
        )
    }

    /// Reads a row written by [`to_line`](Self::to_line) for the design whose disturbance
    /// names are `names` (the identifying prefix is checked by the caller).
    pub fn parse(line: &str, names: &[String]) -> Result<RunRow, String> {
        let f: Vec<&str> = line.trim_end_matches('\n').split(',').collect();
        if f.len() != 16 {
            return Err(format!("{} fields, a design row has 16", f.len()));
        }
        let int = |i: usize| {
            f[i].parse::<u64>()
                .map_err(|_| format!("field {i}: `{}`", f[i]))
        };
        let real = |i: usize| {
            f[i].parse::<f64>()
                .map_err(|_| format!("field {i}: `{}`", f[i]))
        };
        let opt = |i: usize| {
            if f[i].is_empty() {
                Ok(None)
            } else {
                real(i).map(Some)
            }
        };
        let disturbance = names
            .iter()
            .position(|n| n == f[6])
            .ok_or_else(|| format!("disturbance `{}` is not in the battery", f[6]))?;
        Ok(RunRow {
            run: int(0)? as usize,
            candidate: int(1)? as usize,
            disturbance,
            seed: int(7)?,
            collided: match f[8] {
                "true" => true,
                "false" => false,
                o => return Err(format!("collided: `{o}`")),
            },
            min_gap_m: opt(9)?,
            max_drac_mps2: opt(10)?,
            tet_s: real(11)?,
            late_amplification: opt(12)?,
            end: f[13].to_string(),
            t_end_s: real(14)?,
            vehicle_steps: int(15)?,
        })
    }
}
