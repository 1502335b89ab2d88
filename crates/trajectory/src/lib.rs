//! stopgo-trajectory: trajectory files, simulated or measured, read into numbers.
//!
//! It reads the files a platoon's motion is written in, streaming and with every check a
//! measurement needs (uniform sampling, one row per vehicle per step, lines named in errors):
//!
//! - stopgo's trajectory CSV and any other CSV, with a [`ColumnMap`] for other column names
//!   (SUMO's `xml2csv` names are found without one), another delimiter, lengths in a column
//!   or a default: [`TrajectoryReader`], configured by [`CsvOptions`];
//! - a run with lane changes, whose `predecessor` column names the vehicle each one follows:
//!   the same reader, its vehicles known up front ([`LaneVehicles`]);
//! - SUMO's floating car data, ordered by position on one lane, lengths from a route file's
//!   vTypes ([`VehicleLengths`]): [`FcdReader`];
//! - the format from a file's name or first bytes: [`TrajectoryFormat`].
//!
//! Both readers give one [`TrajectoryStep`] at a time ([`StepSource`]): times, ids,
//! positions, lengths, and the speeds, spacings and gaps stopgo-metrics takes. On top:
//!
//! - [`read_trajectories`]: a whole file as one [`VehicleSeries`] per vehicle (t, x, v,
//!   length, the id of the vehicle followed at each sample), for fitting models to data;
//! - [`trajectory_metrics`]: a file's safety and wave metrics, fed through stopgo-metrics'
//!   [`MetricSet`](stopgo_metrics::MetricSet) as a run's summary is (behind `stopgo metrics`),
//!   with its JSON ([`MetricsSummary`]) and table.
//!
//! ```
//! use std::io::Cursor;
//! use stopgo_trajectory::{read_trajectories, ColumnMap, CsvOptions, ReadOptions};
//!
//! // Two vehicles in a measured file with its own column names, 0.5 s apart.
//! let text = "time;id;pos;speed\n0;7;30;10\n0;8;10;9\n0.5;7;35;10\n0.5;8;14.5;9\n";
//! let options = ReadOptions {
//!     csv: CsvOptions {
//!         delimiter: b';',
//!         columns: ColumnMap::parse("t=time,vehicle=id,x=pos,v=speed")?,
//!         ..CsvOptions::default()
//!     },
//!     ..ReadOptions::default()
//! };
//! let file = read_trajectories(Cursor::new(text), &options)?;
//! assert_eq!(file.sample_interval_s, 0.5);
//! let follower = &file.vehicles[1];
//! assert_eq!((follower.id, follower.length_m), (8, 5.0));
//! assert_eq!(follower.x_m, [10.0, 14.5]);
//! assert_eq!(follower.predecessor, [Some(7), Some(7)]);
//! # Ok::<(), stopgo_trajectory::TrajectoryError>(())
//! ```

mod column_map;
mod fcd_reader;
mod last_time;
mod metrics_config;
mod metrics_summary;
mod metrics_table;
mod sampling;
mod series;
mod step_source;
mod trajectory_error;
mod trajectory_format;
mod trajectory_metrics;
mod trajectory_reader;
mod trajectory_step;
mod vehicle_lengths;

pub use column_map::{ColumnMap, ROLE_NAMES};
pub use fcd_reader::{FcdOptions, FcdReader};
pub use last_time::{last_time_s, last_time_s_delimited};
pub use metrics_config::{AmplitudeSpec, TrajectoryMetricsConfig};
pub use metrics_summary::{MetricsSummary, VehicleSummary};
pub use sampling::SAMPLING_TOLERANCE;
pub use series::{
    read_trajectories, read_trajectories_file, ReadOptions, Trajectories, VehicleSeries,
};
pub use step_source::StepSource;
pub use trajectory_error::TrajectoryError;
pub use trajectory_format::TrajectoryFormat;
pub use trajectory_metrics::{trajectory_metrics, trajectory_metrics_file, TrajectoryMetrics};
pub use trajectory_reader::{
    check_delimiter, clean_cell, CsvOptions, LaneVehicles, TrajectoryReader, DEFAULT_DELIMITER,
    DEFAULT_LENGTH_M,
};
pub use trajectory_step::TrajectoryStep;
pub use vehicle_lengths::{VehicleLengths, SUMO_DEFAULT_LENGTH_M};
