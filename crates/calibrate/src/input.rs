//! stopgo's own trajectory files (its CSV, a CSV through a column map, SUMO's FCD) read into
//! follower records through the trajectory readers. Every use of those readers is in this
//! module.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

pub use stopgo_trajectory::ColumnMap;
use stopgo_trajectory::{
    CsvOptions, FcdOptions, FcdReader, TrajectoryError, TrajectoryFormat, TrajectoryReader,
    TrajectoryStep,
};

use crate::error::CalibrateError;
use crate::record::{uniform_interval, FollowerRecord};

/// How a trajectory file is read: its column names and the length of a vehicle without one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrajectoryOptions {
    /// Column names other than stopgo's.
    pub columns: Option<ColumnMap>,
    /// Length of a vehicle the file gives none for, m (the readers' default if `None`).
    pub length_m: Option<f64>,
}

/// Parses a `--columns` value (`ROLE=COLUMN,...`).
pub fn parse_columns(text: &str) -> Result<ColumnMap, CalibrateError> {
    ColumnMap::parse(text).map_err(|e| CalibrateError::flag("--columns", e.to_string()))
}

/// Per vehicle, what the steps give.
#[derive(Default, Clone)]
struct Series {
    x: Vec<f64>,
    v: Vec<f64>,
    spacing: Vec<f64>,
    length: f64,
}

/// The followers of a trajectory file (every vehicle with a predecessor in the file).
pub fn read_trajectory(
    path: &Path,
    options: &TrajectoryOptions,
) -> Result<Vec<FollowerRecord>, CalibrateError> {
    let file = path.display().to_string();
    let open = || {
        File::open(path).map_err(|source| CalibrateError::Io {
            file: file.clone(),
            source,
        })
    };
    let mut head = [0u8; 64];
    let n = std::io::Read::read(&mut open()?, &mut head).map_err(|source| CalibrateError::Io {
        file: file.clone(),
        source,
    })?;
    let format = TrajectoryFormat::from_path(path)
        .unwrap_or_else(|| TrajectoryFormat::from_content(&head[..n]));
    let bad = |e: TrajectoryError| match e {
        TrajectoryError::Io(source) => CalibrateError::Io {
            file: file.clone(),
            source,
        },
        other => CalibrateError::file(&file, other.line().unwrap_or(0), strip_line(&other)),
    };
    let input = BufReader::with_capacity(1 << 16, open()?);
    let mut collected = Collected::default();
    match format {
        TrajectoryFormat::Csv => {
            let mut csv_options = CsvOptions::default();
            if let Some(c) = &options.columns {
                csv_options.columns = c.clone();
            }
            if let Some(l) = options.length_m {
                csv_options.default_length_m = l;
            }
            let mut reader = TrajectoryReader::with_options(input, &csv_options).map_err(bad)?;
            while let Some(step) = reader.next_step().map_err(bad)? {
                collected.push(&file, &step)?;
            }
            collected.names = reader.vehicle_names();
        }
        TrajectoryFormat::Fcd => {
            let mut fcd_options = FcdOptions::default();
            if let Some(l) = options.length_m {
                fcd_options.default_length_m = l;
            }
            let mut reader = FcdReader::new(input, fcd_options);
            while let Some(step) = reader.next_step().map_err(bad)? {
                collected.push(&file, &step)?;
            }
            collected.names = Some(reader.vehicle_names());
        }
    }
    collected.records(&file)
}

/// The message of a reader's error without the line it already gives apart.
fn strip_line(e: &TrajectoryError) -> String {
    e.to_string()
}

#[derive(Default)]
struct Collected {
    ids: Vec<u64>,
    names: Option<Vec<String>>,
    times: Vec<f64>,
    lines: Vec<u64>,
    series: Vec<Series>,
    /// Per vehicle, the index of the vehicle it follows (fixed for the whole file).
    leader: Vec<Option<usize>>,
}

impl Collected {
    fn push(&mut self, file: &str, step: &TrajectoryStep<'_>) -> Result<(), CalibrateError> {
        let n = step.vehicle_ids.len();
        if self.series.is_empty() {
            self.ids = step.vehicle_ids.to_vec();
            self.series = vec![Series::default(); n];
            self.leader = (0..n)
                .map(|i| {
                    if step.predecessor.is_empty() {
                        step.sample.spacing_m[i].is_finite().then(|| {
                            if i == 0 {
                                n - 1
                            } else {
                                i - 1
                            }
                        })
                    } else {
                        step.predecessor[i]
                    }
                })
                .collect();
            for (s, &l) in self.series.iter_mut().zip(step.length_m) {
                s.length = l;
            }
        }
        if step.vehicle_ids != self.ids.as_slice() {
            return Err(CalibrateError::file(
                file,
                step.first_line,
                "the vehicles change: a fit needs the same vehicles throughout",
            ));
        }
        for i in 0..n {
            let leader = if step.predecessor.is_empty() {
                self.leader[i]
            } else {
                step.predecessor[i]
            };
            if leader != self.leader[i] {
                return Err(CalibrateError::file(
                    file,
                    step.first_line,
                    "a vehicle changes the vehicle it follows: a fit needs one leader per follower",
                ));
            }
            let s = &mut self.series[i];
            s.x.push(step.position_m[i]);
            s.v.push(step.sample.speed_mps[i]);
            s.spacing.push(step.sample.spacing_m[i]);
        }
        self.times.push(step.t_s);
        self.lines.push(step.first_line);
        Ok(())
    }

    fn records(self, file: &str) -> Result<Vec<FollowerRecord>, CalibrateError> {
        let dt = uniform_interval(file, &self.times, &self.lines)?;
        let name = |i: usize| match &self.names {
            Some(names) => names
                .get(i)
                .cloned()
                .unwrap_or_else(|| self.ids[i].to_string()),
            None => self.ids[i].to_string(),
        };
        let mut records = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let Some(j) = self.leader[i] else { continue };
            let lead = &self.series[j];
            for (k, sp) in s.spacing.iter().enumerate() {
                if !sp.is_finite() {
                    return Err(CalibrateError::file(
                        file,
                        self.lines[k],
                        format!("vehicle {}: no spacing to its leader", name(i)),
                    ));
                }
            }
            records.push(FollowerRecord {
                source: file.to_string(),
                vehicle: name(i),
                leader: name(j),
                t0_s: self.times[0],
                dt_s: dt,
                // The leader in the follower's frame (a ring's wrap is in the spacing).
                leader_x_m: s.x.iter().zip(&s.spacing).map(|(x, sp)| x + sp).collect(),
                leader_v_mps: lead.v.clone(),
                leader_length_m: lead.length,
                spacing_m: s.spacing.clone(),
                speed_mps: s.v.clone(),
            });
        }
        if records.is_empty() {
            return Err(CalibrateError::file(
                file,
                0,
                "no vehicle follows another: nothing to fit",
            ));
        }
        Ok(records)
    }
}
