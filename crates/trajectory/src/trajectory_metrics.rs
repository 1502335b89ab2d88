//! The metrics of a whole trajectory file: what `stopgo metrics` computes and prints.

use std::fs::File;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::Path;

use stopgo_metrics::{
    AmplitudeConfig, AmplitudeReport, DftWindow, MetricSet, MetricSetConfig, MetricsError, Road,
    SafetyConfig, SafetyReport,
};

use crate::fcd_reader::FcdReader;
use crate::last_time::last_time_s_delimited;
use crate::metrics_config::{AmplitudeSpec, TrajectoryMetricsConfig};
use crate::step_source::StepSource;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_format::TrajectoryFormat;
use crate::trajectory_reader::{LaneVehicles, TrajectoryReader};

/// Everything measured on a trajectory file. Vehicle `i` of the reports is
/// `vehicle_ids[i]` of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryMetrics {
    /// Vehicle ids of the file in platoon order: ascending numbers; for names (a CSV of
    /// names, any FCD) their numbers by first appearance.
    pub vehicle_ids: Vec<u64>,
    /// The file's ids when they are names (`veh0`), in platoon order.
    pub vehicle_names: Option<Vec<String>>,
    /// The format read.
    pub format: TrajectoryFormat,
    /// Things about the file a user should know, one sentence each (stopgo prints them to
    /// stderr): e.g. ids that seem numbered back to front.
    pub warnings: Vec<String>,
    /// Time steps read.
    pub steps: u64,
    /// First time in the file, s.
    pub t_start_s: f64,
    /// Last time in the file, s.
    pub t_end_s: f64,
    /// Δt inferred from the file.
    pub sample_interval_s: f64,
    /// Whether the file has a `spacing` column (used where filled; else from positions).
    pub spacing_from_file: bool,
    /// Whether the file is a ring: its first vehicle has a spacing at the first time (it
    /// follows the last), where an open road's leader has none.
    pub ring: bool,
    /// The ring's reference amplitude used, m/s ([`TrajectoryMetricsConfig::ring_reference_mps`]).
    pub ring_reference_mps: Option<f64>,
    /// Safety metrics.
    pub safety: SafetyReport,
    /// Amplitudes.
    pub amplitude: AmplitudeReport,
}

/// Reads a trajectory file and measures it (see [`trajectory_metrics`]).
pub fn trajectory_metrics_file(
    path: &Path,
    config: &TrajectoryMetricsConfig,
) -> Result<TrajectoryMetrics, TrajectoryError> {
    let file = File::open(path)?;
    trajectory_metrics(BufReader::with_capacity(1 << 16, file), config)
}

/// Reads a trajectory file, a CSV ([`TrajectoryReader`]) or SUMO FCD ([`FcdReader`]), and
/// feeds every step to a [`MetricSet`]: the one the run's summary builds.
///
/// For a sine the DFT window ends at the last time of the file, which the streaming pass
/// needs before it gets there: a CSV's is read from the end of the input first (hence
/// `Seek`); if that last line is unreadable, the full pass reports why. An FCD file is read
/// twice then (its end is the end of the first pass).
pub fn trajectory_metrics<R: BufRead + Seek>(
    mut input: R,
    config: &TrajectoryMetricsConfig,
) -> Result<TrajectoryMetrics, TrajectoryError> {
    SafetyConfig {
        ttc_threshold_s: config.ttc_threshold_s,
        sample_interval_s: 1.0,
        spacing_min_m: config.spacing_min_m,
        spacing_max_m: config.spacing_max_m,
    }
    .validate()?;
    let format = match config.format {
        Some(format) => format,
        None => TrajectoryFormat::from_content(input.fill_buf()?),
    };
    let end_s = match (config.amplitude, format) {
        (AmplitudeSpec::Sine { .. }, TrajectoryFormat::Csv) => {
            let time_column =
                TrajectoryReader::with_options(&mut input, &config.csv)?.time_column();
            last_time_s_delimited(&mut input, time_column, config.csv.delimiter)?
        }
        _ => None,
    };
    input.seek(SeekFrom::Start(0))?;
    // A lane that changes (a `predecessor` column): its vehicles are read first, so the
    // accumulators have a slot for each from the first step on (see `LaneVehicles`).
    let lane = match format {
        TrajectoryFormat::Csv => {
            let lane = TrajectoryReader::with_options(&mut input, &config.csv)?.lane_vehicles()?;
            input.seek(SeekFrom::Start(0))?;
            lane
        }
        TrajectoryFormat::Fcd => None,
    };
    let metrics = one_pass(&mut input, config, format, end_s, lane.clone())?;
    if matches!(config.amplitude, AmplitudeSpec::Sine { .. }) && end_s != Some(metrics.t_end_s) {
        // The tail read and the full read disagree on the end (odd bytes after the last
        // row, or an FCD file): the full read is the truth, so measure again with its end.
        input.seek(SeekFrom::Start(0))?;
        return one_pass(&mut input, config, format, Some(metrics.t_end_s), lane);
    }
    Ok(metrics)
}

fn amplitude_config(
    spec: AmplitudeSpec,
    t_start_s: f64,
    end_s: Option<f64>,
    dt: f64,
) -> Result<AmplitudeConfig, MetricsError> {
    match spec {
        AmplitudeSpec::Sine {
            omega_rad_s,
            periods,
        } => {
            // Without a known end (only on a first pass that will be redone), any valid
            // window: its result is discarded.
            let end_s = end_s.unwrap_or(t_start_s + 1e9);
            let window = match periods {
                Some(n) => DftWindow::last_periods(omega_rad_s, end_s, n)?,
                None => DftWindow::last_quarter(omega_rad_s, t_start_s, end_s)?,
            };
            if window.start_s < t_start_s - 0.5 * dt {
                return Err(MetricsError::Window {
                    start_s: window.start_s,
                    end_s: window.end_s,
                    reason: "starts before the first sample of the file",
                });
            }
            Ok(AmplitudeConfig::dft(window, dt))
        }
        AmplitudeSpec::PeakToPeak { start_s } => Ok(AmplitudeConfig::peak_to_peak(
            start_s.unwrap_or(t_start_s),
            dt,
        )),
    }
}

fn one_pass<R: BufRead>(
    input: R,
    config: &TrajectoryMetricsConfig,
    format: TrajectoryFormat,
    end_s: Option<f64>,
    lane: Option<LaneVehicles>,
) -> Result<TrajectoryMetrics, TrajectoryError> {
    match format {
        TrajectoryFormat::Csv => {
            let mut reader = TrajectoryReader::with_options(input, &config.csv)?;
            if let Some(lane) = lane {
                reader.seed_lane(lane);
            }
            measure(reader, config, format, end_s)
        }
        TrajectoryFormat::Fcd => measure(
            FcdReader::new(input, config.fcd.clone()),
            config,
            format,
            end_s,
        ),
    }
}

fn measure<S: StepSource>(
    mut reader: S,
    config: &TrajectoryMetricsConfig,
    format: TrajectoryFormat,
    end_s: Option<f64>,
) -> Result<TrajectoryMetrics, TrajectoryError> {
    let spacing_from_file = reader.has_spacing_column();
    let lane = reader.has_predecessor_column();
    // With a predecessor column the order by id says nothing of who follows whom.
    let by_id = reader.ordered_by_id() && !lane;
    let mut metrics: Option<MetricSet> = None;
    let (mut t_start_s, mut t_end_s, mut dt) = (0.0, 0.0, 0.0);
    let mut ring = false;
    let mut backwards: Option<(usize, f64, f64)> = None;
    while let Some(step) = reader.next_step()? {
        if metrics.is_none() {
            // Δt is known once the first row of the second step has been read.
            let interval = step
                .sample_interval_s
                .ok_or(TrajectoryError::SingleStep { t_s: step.t_s })?;
            let n = step.vehicle_ids.len();
            t_start_s = step.t_s;
            dt = interval;
            // The reader fills the first vehicle's spacing only from a spacing cell, which
            // docs/format.md §5 leaves empty for an open road's leader.
            ring = step.sample.spacing_m.first().is_some_and(|s| !s.is_nan());
            if config.ring_reference_mps.is_some() && !ring {
                return Err(TrajectoryError::RingReferenceOnOpenRoad);
            }
            if by_id && !ring {
                backwards = back_to_front(step.sample.spacing_m).map(|(i, s)| (i, s, step.t_s));
            }
            let safety = SafetyConfig::new(config.ttc_threshold_s, dt)?
                .with_spacing_bounds(config.spacing_min_m, config.spacing_max_m)?;
            let amplitude = amplitude_config(config.amplitude, t_start_s, end_s, dt)?;
            let road = if ring {
                Road::Ring {
                    reference_mps: config.ring_reference_mps,
                }
            } else {
                Road::Open
            };
            let set = MetricSetConfig::safety(safety)
                .with_amplitude(amplitude)
                .on(road);
            metrics = Some(MetricSet::new(set, n)?);
        }
        if let Some(metrics) = metrics.as_mut() {
            // Without a predecessor column the step's list is empty: i follows i − 1.
            metrics.observe(step.t_s, &step.sample, step.predecessor)?;
        }
        t_end_s = step.t_s;
    }
    let steps = reader.steps();
    let vehicle_ids = reader.vehicle_ids().to_vec();
    let vehicle_names = reader.vehicle_names();
    // next_step fails on an empty file, so at least one step was read; one step only is
    // refused above.
    let report = metrics.ok_or(TrajectoryError::NoRows)?.finish();
    // The set was given an amplitude measure.
    let amplitude = report.amplitude.ok_or(TrajectoryError::NoRows)?;
    let shown = |i: usize| match &vehicle_names {
        Some(names) => names.get(i).cloned().unwrap_or_default(),
        None => vehicle_ids.get(i).map_or_else(String::new, u64::to_string),
    };
    let mut warnings = Vec::new();
    if let Some((i, spacing_m, t_s)) = backwards {
        warnings.push(format!(
            "vehicle ids seem numbered back to front: at t = {t_s} s vehicle {} is {} m ahead \
             of vehicle {}, which it should follow (vehicle i follows i − 1 in id order), so \
             its spacing is negative and it counts as collided; number the ids from the \
             front, or give SUMO's FCD, which is ordered by position",
            shown(i),
            -spacing_m,
            shown(i - 1),
        ));
    }
    Ok(TrajectoryMetrics {
        vehicle_ids,
        vehicle_names,
        format,
        warnings,
        steps,
        t_start_s,
        t_end_s,
        sample_interval_s: dt,
        spacing_from_file,
        ring,
        ring_reference_mps: config.ring_reference_mps,
        safety: report.safety,
        amplitude,
    })
}

/// The first follower whose spacing is negative at the first step (it is ahead of the
/// vehicle it follows by id), with that spacing: ids numbered from the back give this for
/// every follower.
fn back_to_front(spacing_m: &[f64]) -> Option<(usize, f64)> {
    spacing_m
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, s)| **s < 0.0)
        .map(|(i, s)| (i, *s))
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::io::Cursor;

    fn metrics(
        text: &str,
        config: &TrajectoryMetricsConfig,
    ) -> Result<TrajectoryMetrics, TrajectoryError> {
        trajectory_metrics(Cursor::new(text.as_bytes().to_vec()), config)
    }

    /// A ring of two written by stopgo: each follows the other. Vehicle 0 (v = 12) follows
    /// vehicle 1 (v = 10) with a 6 m gap: closing 2 m/s, TTC 3 s, exposed at TTC* = 3 s
    /// with TTC* − TTC = 0; vehicle 1 opens. Two samples of 0.5 s: TET 1 s, TIT 0.
    #[test]
    fn ring_file_uses_its_spacing_columns() {
        let text = "t,vehicle,kind,x,v,a,spacing,gap\n\
                    0,0,hdv,10,12,0,11,6\n0,1,hdv,0,10,0,10,5\n\
                    0.5,0,hdv,16,12,0,11,6\n0.5,1,hdv,5,10,0,10,5\n";
        let m = metrics(text, &TrajectoryMetricsConfig::default()).unwrap();
        assert!(m.spacing_from_file);
        assert_eq!(m.safety.vehicles[0].min_ttc_s, Some(3.0));
        assert_eq!(m.safety.vehicles[0].tet_s, 1.0);
        assert_eq!(m.safety.vehicles[0].tit_s2, 0.0);
        assert_eq!(m.safety.vehicles[1].min_ttc_s, None);
        assert_eq!(m.safety.vehicles[1].min_gap_m, Some(5.0));
        let table = m.table();
        assert!(table.contains("collided: no"), "{table}");
    }

    /// A ring of two whose vehicles swing by 0.5 and 1.5 m/s (half peak to peak): over a
    /// reference of 1 m/s, amplifications 0.5 and 1.5, the first vehicle (no leader on a
    /// ring) counting too; without a reference, unknown; on an open road, refused.
    #[test]
    fn ring_amplification_is_over_the_reference() {
        let text = "t,vehicle,x,v,spacing,gap\n\
                    0,0,50,10,50,45\n0,1,0,10,50,45\n\
                    1,0,60,9,50,45\n1,1,10,7,50,45\n\
                    2,0,70,10,50,45\n2,1,20,10,50,45\n";
        let with = |r| TrajectoryMetricsConfig {
            ring_reference_mps: r,
            ..TrajectoryMetricsConfig::default()
        };
        let m = metrics(text, &with(Some(1.0))).unwrap();
        assert!(m.ring);
        let s = m.summary();
        assert_eq!(s.vehicles[0].metrics.amplification, Some(0.5));
        assert_eq!(s.vehicles[1].metrics.amplification, Some(1.5));
        assert_eq!(
            (
                s.string_stable,
                s.max_amplification,
                s.max_amplification_vehicle
            ),
            (Some(false), Some(1.5), Some(1))
        );
        let m = metrics(&text.replace("0,1,0,10", "0,1,0,11"), &with(Some(2.0))).unwrap();
        assert_eq!(m.summary().string_stable, Some(true));
        let s = metrics(text, &with(None)).unwrap().summary();
        assert!(s.ring);
        assert_eq!((s.string_stable, s.max_amplification), (None, None));
        assert!(s.vehicles.iter().all(|v| v.metrics.amplification.is_none()));
        let table = metrics(text, &with(None)).unwrap().table();
        assert!(table.contains("a ring has no leader"), "{table}");
        let open = "t,vehicle,x,v\n0,0,50,10\n0,1,0,10\n1,0,60,9\n1,1,10,7\n";
        assert!(matches!(
            metrics(open, &with(Some(1.0))),
            Err(TrajectoryError::RingReferenceOnOpenRoad)
        ));
        let s = metrics(open, &with(None)).unwrap().summary();
        assert!(!s.ring);
        assert_eq!(s.max_amplification_vehicle, Some(1));
        assert_eq!(s.string_stable, Some(false));
    }

    #[test]
    fn refusals() {
        let one_step = "t,vehicle,x,v\n0,0,10,1\n0,1,0,1\n";
        let cfg = TrajectoryMetricsConfig::default();
        assert!(matches!(
            metrics(one_step, &cfg),
            Err(TrajectoryError::SingleStep { .. })
        ));
        // 3 samples of 1 s cannot hold 5 periods of 2π s.
        let short = "t,vehicle,x,v\n0,0,10,1\n1,0,11,1\n2,0,12,1\n";
        let sine = |periods| TrajectoryMetricsConfig {
            amplitude: AmplitudeSpec::Sine {
                omega_rad_s: 1.0,
                periods,
            },
            ..TrajectoryMetricsConfig::default()
        };
        assert!(matches!(
            metrics(short, &sine(Some(5))),
            Err(TrajectoryError::Metrics(MetricsError::Window { .. }))
        ));
        assert!(matches!(
            metrics(short, &sine(None)),
            Err(TrajectoryError::Metrics(MetricsError::Window { .. }))
        ));
        // ω Δt = 4 > π.
        let bad = TrajectoryMetricsConfig {
            amplitude: AmplitudeSpec::Sine {
                omega_rad_s: 4.0,
                periods: Some(1),
            },
            ..TrajectoryMetricsConfig::default()
        };
        assert!(matches!(
            metrics(short, &bad),
            Err(TrajectoryError::Metrics(MetricsError::Nyquist { .. }))
        ));
        let negative = TrajectoryMetricsConfig {
            ttc_threshold_s: -1.0,
            ..TrajectoryMetricsConfig::default()
        };
        assert!(matches!(
            metrics(short, &negative),
            Err(TrajectoryError::Metrics(MetricsError::Negative { .. }))
        ));
    }
}
