//! The metrics of a whole trajectory file: what `stopgo metrics` computes and prints.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::amplitude_accumulator::AmplitudeAccumulator;
use crate::amplitude_config::AmplitudeConfig;
use crate::amplitude_report::{AmplitudeKind, AmplitudeReport};
use crate::dft_window::DftWindow;
use crate::error::MetricsError;
use crate::fcd_reader::{FcdOptions, FcdReader};
use crate::safety_accumulator::SafetyAccumulator;
use crate::safety_config::SafetyConfig;
use crate::safety_report::SafetyReport;
use crate::step_source::StepSource;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_format::TrajectoryFormat;
use crate::trajectory_reader::{last_time_s_delimited, CsvOptions, LaneVehicles, TrajectoryReader};

/// How to measure the speed amplitudes of a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AmplitudeSpec {
    /// The leader was forced by a sine of frequency ω: DFT over the last `periods` whole
    /// periods ending at the file's last time (that sample excluded, as in the reference
    /// data); `None`: the last quarter of the whole periods in the file
    /// ([`DftWindow::last_quarter`]).
    Sine {
        /// ω, rad/s.
        omega_rad_s: f64,
        /// Number of periods in the window.
        periods: Option<u32>,
    },
    /// Half the peak-to-peak speed from `start_s` (`None`: the first time in the file).
    PeakToPeak {
        /// Start of the measurement, s.
        start_s: Option<f64>,
    },
}

/// Settings of [`trajectory_metrics`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryMetricsConfig {
    /// TTC*, s.
    pub ttc_threshold_s: f64,
    /// Δx⁻, m.
    pub spacing_min_m: Option<f64>,
    /// Δx⁺, m.
    pub spacing_max_m: Option<f64>,
    /// The amplitude measure.
    pub amplitude: AmplitudeSpec,
    /// The file's format; `None`: from its first bytes ([`TrajectoryFormat::from_content`]).
    pub format: Option<TrajectoryFormat>,
    /// How to read a CSV: delimiter, column names, default length.
    pub csv: CsvOptions,
    /// How to find lengths in an FCD file.
    pub fcd: FcdOptions,
    /// On a ring (the file's first vehicle has a spacing: it follows the last), the amplitude
    /// amplifications are relative to, m/s: the dip the disturbance alone imposes,
    /// [`ring_reference_mps`](crate::ring_reference_mps), as in the run's summary. `None`: a
    /// ring's amplifications and verdict are unknown. Refused on an open road, whose
    /// reference is its leader.
    pub ring_reference_mps: Option<f64>,
}

impl Default for TrajectoryMetricsConfig {
    /// TTC* = 3 s (SPEC §3's default), no bounds, peak to peak over the whole file, commas.
    fn default() -> Self {
        Self {
            ttc_threshold_s: 3.0,
            spacing_min_m: None,
            spacing_max_m: None,
            amplitude: AmplitudeSpec::PeakToPeak { start_s: None },
            format: None,
            csv: CsvOptions::default(),
            fcd: FcdOptions::default(),
            ring_reference_mps: None,
        }
    }
}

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

/// The JSON of `stopgo metrics --json`: exactly these keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// TTC*, s.
    pub ttc_threshold_s: f64,
    /// Platoon TET, s.
    pub tet_s: f64,
    /// Platoon TIT, s².
    pub tit_s2: f64,
    /// Smallest TTC, s (`null`: nobody ever closed in).
    pub min_ttc_s: Option<f64>,
    /// Smallest gap, m.
    pub min_gap_m: Option<f64>,
    /// Whether any gap reached 0.
    pub collided: bool,
    /// Whether the file is a ring (its first vehicle has a spacing).
    pub ring: bool,
    /// Largest amplification, as the run's summary has it: of a follower over the leader on
    /// an open road; of any vehicle over the ring's reference amplitude on a ring (`null`
    /// there without one).
    pub max_amplification: Option<f64>,
    /// The vehicle (its id in the file) with it.
    pub max_amplification_vehicle: Option<u64>,
    /// No amplification above 1 + 10⁻³ (`null` when there is none to judge).
    pub string_stable: Option<bool>,
    /// Per vehicle, in platoon order (ascending id for numbers).
    pub vehicles: Vec<VehicleSummary>,
}

/// One vehicle of [`MetricsSummary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleSummary {
    /// The id in the file (for names: its number by first appearance).
    pub vehicle: u64,
    /// The file's id when ids are names (`veh0`); absent for numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// TET, s.
    pub tet_s: f64,
    /// TIT, s².
    pub tit_s2: f64,
    /// Smallest TTC, s.
    pub min_ttc_s: Option<f64>,
    /// Smallest gap, m (`null` for a vehicle without a predecessor).
    pub min_gap_m: Option<f64>,
    /// Largest DRAC, m/s².
    pub drac_max_mps2: Option<f64>,
    /// Time outside the spacing bounds, s.
    pub spacing_violations_s: f64,
    /// Speed amplitude, m/s.
    pub speed_amplitude_mps: Option<f64>,
    /// Over the first vehicle's (open road) or the ring's reference amplitude.
    pub amplification: Option<f64>,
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
/// feeds every step to a [`SafetyAccumulator`] and an [`AmplitudeAccumulator`]: the same code
/// the runner uses.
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
    let mut accumulators: Option<(SafetyAccumulator, AmplitudeAccumulator)> = None;
    let (mut t_start_s, mut t_end_s, mut dt) = (0.0, 0.0, 0.0);
    let mut ring = false;
    let mut backwards: Option<(usize, f64, f64)> = None;
    while let Some(step) = reader.next_step()? {
        if accumulators.is_none() {
            // Δt is known once the first row of the second step has been read.
            let interval = step
                .sample_interval_s
                .ok_or(TrajectoryError::SingleStep { t_s: step.t_s })?;
            let n = step.vehicle_ids.len();
            t_start_s = step.t_s;
            dt = interval;
            // The reader fills the first vehicle's spacing only from a spacing cell, which
            // SPEC §5 leaves empty for an open road's leader.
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
            accumulators = Some((
                SafetyAccumulator::new(safety, n)?,
                AmplitudeAccumulator::new(amplitude, n)?,
            ));
        }
        if let Some((safety, amplitude)) = accumulators.as_mut() {
            if lane {
                safety.observe_following(step.t_s, &step.sample, step.predecessor)?;
            } else {
                safety.observe(step.t_s, &step.sample)?;
            }
            amplitude.observe(step.t_s, step.sample.speed_mps)?;
        }
        t_end_s = step.t_s;
    }
    let steps = reader.steps();
    let vehicle_ids = reader.vehicle_ids().to_vec();
    let vehicle_names = reader.vehicle_names();
    // next_step fails on an empty file, so at least one step was read; one step only is
    // refused above.
    let (safety, amplitude) = accumulators.ok_or(TrajectoryError::NoRows)?;
    let mut amplitude = amplitude.finish();
    if ring {
        amplitude.relative_to_ring(config.ring_reference_mps);
    }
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
        safety: safety.finish(),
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

impl TrajectoryMetrics {
    /// The `--json` summary.
    pub fn summary(&self) -> MetricsSummary {
        let vehicles = self
            .safety
            .vehicles
            .iter()
            .zip(&self.amplitude.vehicles)
            .zip(&self.vehicle_ids)
            .enumerate()
            .map(|(i, ((s, a), &vehicle))| VehicleSummary {
                vehicle,
                name: self
                    .vehicle_names
                    .as_ref()
                    .and_then(|names| names.get(i).cloned()),
                tet_s: s.tet_s,
                tit_s2: s.tit_s2,
                min_ttc_s: s.min_ttc_s,
                min_gap_m: s.min_gap_m,
                drac_max_mps2: s.drac_max_mps2,
                spacing_violations_s: s.spacing_violations_s,
                speed_amplitude_mps: a.speed_amplitude_mps,
                amplification: a.amplification,
            })
            .collect();
        let st = &self.amplitude.string_stability;
        MetricsSummary {
            ttc_threshold_s: self.safety.ttc_threshold_s,
            tet_s: self.safety.tet_s,
            tit_s2: self.safety.tit_s2,
            min_ttc_s: self.safety.min_ttc_s,
            min_gap_m: self.safety.min_gap_m,
            collided: self.safety.collided,
            ring: self.ring,
            max_amplification: st.max_amplification,
            max_amplification_vehicle: st
                .worst_vehicle
                .and_then(|i| self.vehicle_ids.get(i).copied()),
            string_stable: st.string_stable,
            vehicles,
        }
    }

    /// A readable report: a heading, an aligned table with units, the verdicts.
    pub fn table(&self) -> String {
        let s = &self.safety;
        let a = &self.amplitude;
        let id = |i: usize| match &self.vehicle_names {
            Some(names) => names.get(i).cloned().unwrap_or_else(|| i.to_string()),
            None => self
                .vehicle_ids
                .get(i)
                .map_or_else(|| i.to_string(), u64::to_string),
        };
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} vehicles, {} steps, t = {} .. {} s, sampling interval {} s; spacing {}",
            self.vehicle_ids.len(),
            self.steps,
            num(self.t_start_s),
            num(self.t_end_s),
            num(self.sample_interval_s),
            match (self.format, self.spacing_from_file) {
                (TrajectoryFormat::Fcd, _) =>
                    "from positions (SUMO FCD, one lane: each vehicle follows the one ahead by pos)",
                (_, true) => "from the file's spacing column where filled, else from positions",
                (_, false) => "from positions (open road, ordered by id)",
            }
        );
        let _ = writeln!(
            out,
            "road: {}",
            if self.ring {
                "ring (the first vehicle has a spacing: it follows the last)"
            } else {
                "open (the first vehicle leads)"
            }
        );
        let bound =
            |b: Option<f64>| b.map_or_else(|| "none".to_owned(), |v| format!("{} m", num(v)));
        let _ = writeln!(
            out,
            "TTC* = {} s; spacing bounds: min {}, max {}",
            num(s.ttc_threshold_s),
            bound(s.spacing_min_m),
            bound(s.spacing_max_m)
        );
        let reference = match (self.ring, self.ring_reference_mps) {
            (false, _) => format!("vehicle {}", id(a.reference_vehicle)),
            (true, Some(r)) => format!("the ring's reference amplitude {} m/s", num(r)),
            (true, None) => "nothing (a ring has no leader: see --ring-reference)".to_owned(),
        };
        let _ = match (a.method, a.omega_rad_s, a.window_end_s) {
            (AmplitudeKind::Dft, Some(w), Some(end)) => writeln!(
                out,
                "speed amplitude: DFT at omega = {} rad/s over [{}, {}) s ({} samples); amplification over {}",
                num(w),
                num(a.window_start_s),
                num(end),
                a.samples,
                reference
            ),
            _ => writeln!(
                out,
                "speed amplitude: half peak-to-peak from t = {} s ({} samples); amplification over {}",
                num(a.window_start_s),
                a.samples,
                reference
            ),
        };
        out.push('\n');
        let header = [
            "vehicle",
            "TET [s]",
            "TIT [s^2]",
            "min TTC [s]",
            "min gap [m]",
            "max DRAC [m/s^2]",
            "outside bounds [s]",
            "amplitude [m/s]",
            "amplification",
        ];
        let mut rows: Vec<[String; 9]> = s
            .vehicles
            .iter()
            .zip(&a.vehicles)
            .enumerate()
            .map(|(i, (v, amp))| {
                [
                    id(i),
                    num(v.tet_s),
                    num(v.tit_s2),
                    opt(v.min_ttc_s),
                    opt(v.min_gap_m),
                    opt(v.drac_max_mps2),
                    num(v.spacing_violations_s),
                    opt(amp.speed_amplitude_mps),
                    opt(amp.amplification),
                ]
            })
            .collect();
        rows.push([
            "platoon".to_owned(),
            num(s.tet_s),
            num(s.tit_s2),
            opt(s.min_ttc_s),
            opt(s.min_gap_m),
            opt(s.drac_max_mps2),
            num(s.spacing_violations_s),
            String::new(),
            opt(a.string_stability.max_amplification),
        ]);
        let mut widths = header.map(str::len);
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let line = |cells: &[&str]| -> String {
            let joined: Vec<String> = cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            joined.join("  ")
        };
        let _ = writeln!(out, "{}", line(&header));
        for (k, row) in rows.iter().enumerate() {
            if k + 1 == rows.len() {
                let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
                let _ = writeln!(out, "{}", rule.join("  "));
            }
            let cells: Vec<&str> = row.iter().map(String::as_str).collect();
            let _ = writeln!(out, "{}", line(&cells));
        }
        out.push('\n');
        let _ = match s.first_collision {
            Some(c) => writeln!(
                out,
                "collided: yes (first: vehicle {} at t = {} s)",
                id(c.vehicle),
                num(c.t_s)
            ),
            None => writeln!(out, "collided: no"),
        };
        let st = &a.string_stability;
        let _ = match (st.string_stable, st.max_amplification, st.worst_vehicle) {
            (Some(stable), Some(max), Some(worst)) => writeln!(
                out,
                "string stable: {} (max amplification {} at vehicle {}; stable means every vehicle <= 1 + {})",
                if stable { "yes" } else { "no" },
                num(max),
                id(worst),
                num(st.tolerance)
            ),
            _ if self.ring && a.vehicles.iter().all(|v| v.amplification.is_none()) => writeln!(
                out,
                "string stable: unknown (a ring has no leader: give --ring-reference, half |accel| x duration of its disturbance, as `run` does)"
            ),
            _ => writeln!(out, "string stable: unknown (no amplitude to compare against)"),
        };
        out
    }
}

/// Six significant digits, fixed notation in the usual range.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs();
    if !(1e-4..1e7).contains(&mag) {
        return format!("{x:.5e}");
    }
    let decimals = (5 - mag.log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_owned(), num)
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
        assert_eq!(s.vehicles[0].amplification, Some(0.5));
        assert_eq!(s.vehicles[1].amplification, Some(1.5));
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
        assert!(s.vehicles.iter().all(|v| v.amplification.is_none()));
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

    #[test]
    fn number_formatting() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(1256.6370614359173), "1256.64");
        assert_eq!(num(0.0015720294978756651), "0.00157203");
        assert_eq!(num(-3.25), "-3.25");
        assert_eq!(num(1e-7), "1.00000e-7");
        assert_eq!(num(12.0), "12");
    }
}
