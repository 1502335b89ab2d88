//! A whole trajectory file in memory, one series per vehicle: what a fit to measured data
//! reads, where the metrics stream.

use std::fs::File;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::Path;

use crate::fcd_reader::{FcdOptions, FcdReader};
use crate::step_source::StepSource;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_format::TrajectoryFormat;
use crate::trajectory_reader::{CsvOptions, TrajectoryReader};

/// How to read a trajectory file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    /// The file's format; `None`: from its first bytes ([`TrajectoryFormat::from_content`]).
    pub format: Option<TrajectoryFormat>,
    /// How to read a CSV: delimiter, column names, default length.
    pub csv: CsvOptions,
    /// How to find lengths in an FCD file.
    pub fcd: FcdOptions,
}

/// One vehicle's samples, in time order, at the steps where the file holds it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VehicleSeries {
    /// The vehicle's id in the file (for names: its number by first appearance).
    pub id: u64,
    /// The file's id when ids are names (`veh0`).
    pub name: Option<String>,
    /// Length, m (the file's, else the default).
    pub length_m: f64,
    /// Times, s.
    pub t_s: Vec<f64>,
    /// Front-bumper positions, m.
    pub x_m: Vec<f64>,
    /// Speeds, m/s.
    pub v_mps: Vec<f64>,
    /// At each sample, the id of the vehicle this one follows; `None` for a leader.
    pub predecessor: Vec<Option<u64>>,
}

/// A trajectory file read whole.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectories {
    /// The format read.
    pub format: TrajectoryFormat,
    /// Δt of the file, s.
    pub sample_interval_s: f64,
    /// Time steps read.
    pub steps: u64,
    /// One series per vehicle, in platoon order (as [`TrajectoryReader::vehicle_ids`]).
    pub vehicles: Vec<VehicleSeries>,
}

/// Reads a trajectory file whole (see [`read_trajectories`]).
pub fn read_trajectories_file(
    path: &Path,
    options: &ReadOptions,
) -> Result<Trajectories, TrajectoryError> {
    let file = File::open(path)?;
    read_trajectories(BufReader::with_capacity(1 << 16, file), options)
}

/// Reads a trajectory CSV (stopgo's, SUMO's `xml2csv`, or any with a [`ColumnMap`](crate::ColumnMap))
/// or SUMO FCD into one [`VehicleSeries`] per vehicle, with the readers' checks (uniform
/// sampling, one row per vehicle per step).
///
/// Who follows whom: a CSV's `predecessor` column where there is one; else vehicle `i`
/// follows `i − 1` in id order, and the first vehicle follows the last when its spacing
/// cell is filled (a ring); in FCD, the vehicle just ahead by position at that step.
pub fn read_trajectories<R: BufRead + Seek>(
    mut input: R,
    options: &ReadOptions,
) -> Result<Trajectories, TrajectoryError> {
    let format = match options.format {
        Some(format) => format,
        None => TrajectoryFormat::from_content(input.fill_buf()?),
    };
    match format {
        TrajectoryFormat::Csv => {
            // A lane that changes: its vehicles are read first (see `LaneVehicles`).
            let lane = TrajectoryReader::with_options(&mut input, &options.csv)?.lane_vehicles()?;
            input.seek(SeekFrom::Start(0))?;
            let mut reader = TrajectoryReader::with_options(input, &options.csv)?;
            if let Some(lane) = lane {
                reader.seed_lane(lane);
            }
            collect(reader, format)
        }
        TrajectoryFormat::Fcd => collect(FcdReader::new(input, options.fcd.clone()), format),
    }
}

fn collect<S: StepSource>(
    mut reader: S,
    format: TrajectoryFormat,
) -> Result<Trajectories, TrajectoryError> {
    let mut vehicles: Vec<VehicleSeries> = Vec::new();
    let mut interval_s = None;
    let mut followed: Vec<Option<usize>> = Vec::new();
    let mut ring = false;
    while let Some(step) = reader.next_step()? {
        if vehicles.is_empty() {
            ring = step.sample.spacing_m.first().is_some_and(|s| !s.is_nan());
        }
        interval_s = interval_s.or(step.sample_interval_s);
        let n = step.vehicle_ids.len();
        vehicles.resize_with(n, VehicleSeries::default);
        for (i, v) in vehicles.iter_mut().enumerate() {
            v.id = step.vehicle_ids[i];
            let x_m = step.position_m[i];
            if x_m.is_nan() {
                // Not in the file at this step (a lane it has not entered or has left).
                continue;
            }
            if v.t_s.is_empty() {
                v.length_m = step.length_m[i];
            }
            v.t_s.push(step.t_s);
            v.x_m.push(x_m);
            v.v_mps.push(step.sample.speed_mps[i]);
        }
        followed.clear();
        followed.extend_from_slice(step.predecessor);
        let present: Vec<bool> = step.position_m.iter().map(|x| !x.is_nan()).collect();
        // The step borrows the reader: ask it about the order once the step is done.
        if followed.is_empty() {
            followed.resize(n, None);
            match reader.front_to_back() {
                Some(order) => {
                    for pair in order.windows(2) {
                        followed[pair[1]] = Some(pair[0]);
                    }
                }
                None => {
                    for (i, f) in followed.iter_mut().enumerate().skip(1) {
                        *f = Some(i - 1);
                    }
                    if ring && n > 1 {
                        followed[0] = Some(n - 1);
                    }
                }
            }
        }
        let ids = reader.vehicle_ids();
        for (i, v) in vehicles.iter_mut().enumerate() {
            if present[i] {
                v.predecessor
                    .push(followed[i].and_then(|j| ids.get(j).copied()));
            }
        }
    }
    let steps = reader.steps();
    let sample_interval_s = interval_s.ok_or(TrajectoryError::SingleStep {
        t_s: vehicles
            .first()
            .and_then(|v| v.t_s.first().copied())
            .unwrap_or(0.0),
    })?;
    if let Some(names) = reader.vehicle_names() {
        for (v, name) in vehicles.iter_mut().zip(names) {
            v.name = Some(name);
        }
    }
    Ok(Trajectories {
        format,
        sample_interval_s,
        steps,
        vehicles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn read(text: &str) -> Result<Trajectories, TrajectoryError> {
        read_trajectories(
            Cursor::new(text.as_bytes().to_vec()),
            &ReadOptions::default(),
        )
    }

    /// An open road of two in id order: vehicle 1 follows 0, whose own predecessor is none.
    #[test]
    fn a_csv_becomes_one_series_per_vehicle() {
        let text = "t,vehicle,x,v,length\n0,1,0,9,4\n0,0,20,10,5\n0.5,0,25,10,5\n0.5,1,4.5,9,4\n";
        let t = read(text).unwrap();
        assert_eq!((t.steps, t.sample_interval_s), (2, 0.5));
        let [a, b] = &t.vehicles[..] else {
            panic!("two vehicles: {t:?}")
        };
        assert_eq!((a.id, a.length_m, b.id, b.length_m), (0, 5.0, 1, 4.0));
        assert_eq!(a.t_s, [0.0, 0.5]);
        assert_eq!(a.x_m, [20.0, 25.0]);
        assert_eq!(b.v_mps, [9.0, 9.0]);
        assert_eq!(a.predecessor, [None, None]);
        assert_eq!(b.predecessor, [Some(0), Some(0)]);
    }

    /// A ring (the first vehicle's spacing is filled) closes on itself; names are kept.
    #[test]
    fn a_ring_and_names() {
        let text =
            "t,vehicle,x,v,spacing\n0,car1,10,5,90\n0,car2,0,5,10\n1,car1,15,5,90\n1,car2,5,5,10\n";
        let t = read(text).unwrap();
        let names: Vec<_> = t.vehicles.iter().map(|v| v.name.clone().unwrap()).collect();
        assert_eq!(names, ["car1", "car2"]);
        assert_eq!(t.vehicles[0].predecessor, [Some(1), Some(1)]);
        assert_eq!(t.vehicles[1].predecessor, [Some(0), Some(0)]);
    }

    /// A lane file: vehicle 2 cuts in between 0 and 1 at t = 1 and is absent before.
    #[test]
    fn a_predecessor_column_is_followed() {
        let text = "t,vehicle,x,v,predecessor\n\
                    0,0,40,10,\n0,1,0,10,0\n\
                    1,0,50,10,\n1,1,10,10,2\n1,2,30,10,0\n";
        let t = read(text).unwrap();
        let by_id = |id: u64| t.vehicles.iter().find(|v| v.id == id).unwrap();
        assert_eq!(by_id(1).predecessor, [Some(0), Some(2)]);
        assert_eq!(by_id(2).t_s, [1.0]);
        assert_eq!(by_id(2).predecessor, [Some(0)]);
    }

    /// In FCD each vehicle follows the one ahead by position: an overtaking swaps them.
    #[test]
    fn fcd_follows_by_position() {
        let xml = r#"<fcd-export>
<timestep time="0"><vehicle id="a" pos="20" speed="10" lane="l"/><vehicle id="b" pos="10" speed="12" lane="l"/></timestep>
<timestep time="1"><vehicle id="a" pos="30" speed="10" lane="l"/><vehicle id="b" pos="32" speed="12" lane="l"/></timestep>
</fcd-export>"#;
        let t = read(xml).unwrap();
        assert_eq!(t.format, TrajectoryFormat::Fcd);
        let a = &t.vehicles[0];
        assert_eq!(a.name.as_deref(), Some("a"));
        assert_eq!(a.predecessor, [None, Some(1)]);
        assert_eq!(t.vehicles[1].predecessor, [Some(0), None]);
        assert_eq!(t.vehicles[1].length_m, 5.0);
    }

    #[test]
    fn one_step_is_refused() {
        assert!(matches!(
            read("t,vehicle,x,v\n3,0,1,1\n"),
            Err(TrajectoryError::SingleStep { t_s }) if t_s == 3.0
        ));
    }
}
