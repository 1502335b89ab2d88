//! `stopgo metrics TRAJECTORY [--ttc-threshold S] [--ring-reference M_PER_S] [--json]`: the
//! safety and wave metrics of any trajectory file, a CSV (docs/format.md §5) or SUMO's FCD XML,
//! simulated or measured. All the work is in `stopgo_trajectory::trajectory_metrics`; this
//! module maps arguments and errors.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use stopgo_trajectory::{
    check_delimiter, trajectory_metrics, AmplitudeSpec, ColumnMap, CsvOptions, FcdOptions,
    TrajectoryError, TrajectoryFormat, TrajectoryMetricsConfig, VehicleLengths,
    SUMO_DEFAULT_LENGTH_M,
};

use super::error::{CliError, Context};

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo run scenarios/platoon-brake.json --csv brake.csv && stopgo metrics brake.csv\n  \
    stopgo metrics brake.csv --ttc-threshold 4 --json              # TET/TIT with TTC* = 4 s\n  \
    stopgo metrics measured.csv --delimiter ';' --spacing-min 7     # a `;`-separated file\n  \
    stopgo metrics ring.csv --ring-reference 1                      # a ring: the dip's amplitude\n  \
    stopgo metrics platoon.fcd.xml --vtypes platoon.rou.xml         # SUMO FCD, lengths by vType\n  \
    stopgo metrics sumo.csv --delimiter ';' --columns t=timestep_time,vehicle=vehicle_id,x=vehicle_pos,v=vehicle_speed\n\n\
    Exit status: 0 done, 1 failed (I/O), 2 bad input.")]
pub struct MetricsArgs {
    /// Trajectory file: a CSV (docs/format.md §5) with columns t,vehicle,x,v (other names with
    /// --columns; SUMO's xml2csv names are found without), `length` optional, `spacing`/`gap`
    /// used when present (rings), else spacing from x of the previous id (numbers ascending,
    /// names such as veh0 in name order), or of the id in a `predecessor` column when there
    /// is one (a run with cut-ins: vehicles may come and go); or SUMO's FCD XML (one lane,
    /// each vehicle follows the one ahead by `pos`).
    pub trajectory: PathBuf,
    /// The file's format: by default from its extension (.xml, .fcd.xml: fcd; .csv: csv),
    /// else from its first character (`<`: fcd).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// CSV columns with other names than stopgo's, as ROLE=COLUMN pairs: roles t, vehicle,
    /// x, v, length, spacing, gap, predecessor; e.g. `t=time,vehicle=id,x=pos,v=speed`.
    #[arg(long, value_name = "ROLE=COLUMN,...", value_parser = parse_columns)]
    pub columns: Option<ColumnMap>,
    /// Length in metres of a vehicle without one: a CSV without a `length` cell, an FCD
    /// vehicle whose type has no length in --vtypes (default SUMO's 5 m).
    #[arg(long, value_name = "M", default_value_t = SUMO_DEFAULT_LENGTH_M, value_parser = super::flags::length_m, allow_negative_numbers = true)]
    pub length_m: f64,
    /// With an FCD file: a SUMO route or additional file whose <vType id length> give the
    /// lengths of the vehicles of each type (the FCD's `type`, else <vehicle id type> there).
    #[arg(long, value_name = "FILE")]
    pub vtypes: Option<PathBuf>,
    /// TTC threshold TTC* in seconds for TET and TIT.
    #[arg(long, value_name = "S", default_value_t = 3.0, value_parser = super::flags::positive_s, allow_negative_numbers = true)]
    pub ttc_threshold: f64,
    /// Print JSON to stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Lower spacing bound Δx⁻ in metres (paper eq. 35): time below it counts as a violation.
    #[arg(long, value_name = "M", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub spacing_min: Option<f64>,
    /// Upper spacing bound Δx⁺ in metres.
    #[arg(long, value_name = "M", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub spacing_max: Option<f64>,
    /// Forcing frequency ω in rad/s of a sine on the leader: speed amplitudes become the DFT
    /// bin at ω over the last whole periods of the file (else half the peak-to-peak speed).
    #[arg(long, value_name = "RAD_PER_S", value_parser = super::flags::omega_rad_s, allow_negative_numbers = true)]
    pub omega: Option<f64>,
    /// With --omega: periods in the DFT window (default: the last quarter of the whole periods).
    #[arg(long, value_name = "N", requires = "omega", value_parser = super::flags::count_u32, allow_negative_numbers = true)]
    pub periods: Option<u32>,
    /// Without --omega: measure the peak-to-peak speed from this time on, in seconds
    /// (default: the first time in the file).
    #[arg(long, value_name = "S", conflicts_with = "omega", value_parser = super::flags::time_s, allow_negative_numbers = true)]
    pub amplitude_start: Option<f64>,
    /// On a ring (the file's first vehicle has a spacing: it follows the last), the speed
    /// amplitude amplifications are relative to, in m/s. `stopgo run` uses half |accel| ×
    /// duration of the ring's first disturbance (the dip it alone imposes); give that to agree
    /// with it (Sugiyama's ring: 0.5 × 2 m/s² × 1 s = 1). Without it a ring's amplifications
    /// and string stability are unknown: a ring has no leader to compare against. Refused on
    /// an open road, whose leader is the reference.
    #[arg(long, value_name = "M_PER_S", value_parser = parse_reference, allow_negative_numbers = true)]
    pub ring_reference: Option<f64>,
    /// Field delimiter of the file: one ASCII character such as `;` or `|`, or `tab` (or
    /// `\t`) for a tab. Quoted fields may hold it. Not the quote, a line break, a letter, a
    /// digit, `.`, `+` or `-`.
    #[arg(long, value_name = "C", default_value = ",", value_parser = parse_delimiter)]
    pub delimiter: u8,
}

/// `--format`'s values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// A trajectory CSV.
    Csv,
    /// SUMO's FCD XML.
    Fcd,
}

fn parse_columns(text: &str) -> Result<ColumnMap, String> {
    ColumnMap::parse(text).map_err(|e| e.to_string())
}

/// The lengths file of `--vtypes`.
fn read_vtypes(path: &std::path::Path) -> Result<VehicleLengths, CliError> {
    let file = path.display().to_string();
    let input = File::open(path).bad_input_in(format!("{file}: cannot open"))?;
    if input.metadata().is_ok_and(|m| !m.is_file()) {
        return Err(CliError::BadInput(format!(
            "{file}: is not a regular file (--vtypes needs a SUMO route or additional file)"
        )));
    }
    VehicleLengths::from_sumo_xml(BufReader::new(input))
        .map_err(|e: TrajectoryError| CliError::trajectory(&file, e))
}

/// `--ring-reference`'s value: a positive finite speed.
fn parse_reference(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "`{text}` is not a positive speed in m/s (e.g. 1 for a 2 m/s² dip held 1 s)"
        )),
    }
}

/// `--delimiter`'s value as a byte: one ASCII character, or a tab written `tab` or `\t`.
fn parse_delimiter(text: &str) -> Result<u8, String> {
    let byte = if text.eq_ignore_ascii_case("tab") || text == "\\t" {
        b'\t'
    } else {
        let mut chars = text.chars();
        match (chars.next(), chars.next()) {
            (Some(c), None) if c.is_ascii() => c as u8,
            (Some(c), None) => {
                return Err(format!(
                    "`{c}` is not an ASCII character: give one such as `;`, or `tab`"
                ))
            }
            (None, _) => {
                return Err(
                    "an empty value is not one character: give one such as `;`, or `tab`".into(),
                )
            }
            _ => {
                return Err(format!(
                "`{}` is not one character: give one such as `;`, or `tab` (or `\\t`) for a tab",
                text.escape_default()
            ))
            }
        }
    };
    check_delimiter(byte).map_err(|e| e.to_string())
}

pub fn run(args: MetricsArgs) -> Result<(), CliError> {
    let file = args.trajectory.display().to_string();
    let format = match args.format {
        Some(FormatArg::Csv) => Some(TrajectoryFormat::Csv),
        Some(FormatArg::Fcd) => Some(TrajectoryFormat::Fcd),
        None => TrajectoryFormat::from_path(&args.trajectory),
    };
    let lengths = match &args.vtypes {
        Some(path) => {
            if format == Some(TrajectoryFormat::Csv) {
                return Err(CliError::BadInput(
                    "--vtypes gives the lengths of an FCD file; a CSV has a `length` column (or --length-m)".into(),
                ));
            }
            read_vtypes(path)?
        }
        None => VehicleLengths::default(),
    };
    let config = TrajectoryMetricsConfig {
        ttc_threshold_s: args.ttc_threshold,
        spacing_min_m: args.spacing_min,
        spacing_max_m: args.spacing_max,
        amplitude: match args.omega {
            Some(omega_rad_s) => AmplitudeSpec::Sine {
                omega_rad_s,
                periods: args.periods,
            },
            None => AmplitudeSpec::PeakToPeak {
                start_s: args.amplitude_start,
            },
        },
        format,
        csv: CsvOptions {
            delimiter: args.delimiter,
            columns: args.columns.unwrap_or_default(),
            default_length_m: args.length_m,
        },
        fcd: FcdOptions {
            lengths,
            default_length_m: args.length_m,
        },
        ring_reference_mps: args.ring_reference,
    };
    // A file that cannot be opened is bad input (exit 2); failing to read an open one is not.
    let input = File::open(&args.trajectory).bad_input_in(format!("{file}: cannot open"))?;
    if input.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(CliError::BadInput(format!(
            "{file}: is a directory, not a trajectory file"
        )));
    }
    // A device or a pipe could be endless (/dev/zero): the reader needs a file it can seek.
    if input.metadata().is_ok_and(|m| !m.is_file()) {
        return Err(CliError::BadInput(format!(
            "{file}: is not a regular file (a trajectory file may be read twice: to find its end, then streamed)"
        )));
    }
    let metrics = trajectory_metrics(BufReader::with_capacity(1 << 16, input), &config)
        .map_err(|e: TrajectoryError| CliError::trajectory(&file, e))?;
    for warning in &metrics.warnings {
        eprintln!("warning: {file}: {warning}");
    }
    let text = if args.json {
        let mut json = serde_json::to_string_pretty(&metrics.summary())?;
        json.push('\n');
        json
    } else {
        metrics.table()
    };
    super::shared::write_stdout(&text)
}
