//! Why a trajectory CSV was refused. Line numbers count from 1 (the header is line 1).

use stopgo_metrics::MetricsError;

/// A trajectory file that cannot be read, with the line (row) at fault.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The input could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// A field delimiter that cannot separate the fields of a trajectory CSV.
    #[error("delimiter `{}` cannot separate fields: {reason}", shown(.delimiter))]
    BadDelimiter { delimiter: u8, reason: &'static str },
    /// Not even a header line.
    #[error("line 1: empty file (expected a header with columns t,vehicle,x,v)")]
    Empty,
    /// A line that is not UTF-8 text.
    #[error("line {line}: not UTF-8 text")]
    NotText { line: u64 },
    /// A required column is not in the header.
    #[error("line 1: missing column `{column}` (the header needs t, vehicle, x and v; --columns maps other names)")]
    MissingColumn { column: &'static str },
    /// A column named by a column map is not in the header.
    #[error("line 1: missing column `{column}` (given for `{role}` by the column map)")]
    MissingMappedColumn { column: String, role: &'static str },
    /// A column the reader uses appears twice in the header.
    #[error("line 1: column `{column}` appears twice")]
    DuplicateColumn { column: String },
    /// A column map that cannot be read.
    #[error("column map `{text}`: {reason} (write ROLE=COLUMN pairs such as t=time,vehicle=id,x=pos,v=speed)")]
    BadColumnMap { text: String, reason: String },
    /// A row that stops before a column the reader needs.
    #[error("line {line}: no value for column `{column}` (the row has too few fields)")]
    MissingField { line: u64, column: &'static str },
    /// A cell that is not a finite number.
    #[error("line {line}: column `{column}`: `{text}` is not a finite number")]
    NonNumeric {
        line: u64,
        column: &'static str,
        text: String,
    },
    /// A vehicle cell that is not a non-negative integer.
    #[error(
        "line {line}: column `vehicle`: `{text}` is not a vehicle id (a non-negative integer)"
    )]
    BadVehicleId { line: u64, text: String },
    /// Time going backwards.
    #[error(
        "line {line}: t = {t_s} s comes after t = {previous_t_s} s (rows must be sorted by time)"
    )]
    UnsortedTime {
        line: u64,
        t_s: f64,
        previous_t_s: f64,
    },
    /// A vehicle of the first time step absent from a later one.
    #[error("{}: vehicle {vehicle} is missing at t = {t_s} s", line_range(.first_line, .last_line))]
    MissingVehicle {
        first_line: u64,
        last_line: u64,
        vehicle: String,
        t_s: f64,
    },
    /// A vehicle that was not in the first time step.
    #[error("line {line}: vehicle {vehicle} at t = {t_s} s is not in the first time step")]
    UnexpectedVehicle {
        line: u64,
        vehicle: String,
        t_s: f64,
    },
    /// A `predecessor` cell naming a vehicle that has no row at that time (or the vehicle
    /// itself).
    #[error(
        "line {line}: vehicle {vehicle} follows vehicle {predecessor} at t = {t_s} s, which has \
         no row at that time"
    )]
    AbsentPredecessor {
        line: u64,
        vehicle: String,
        predecessor: String,
        t_s: f64,
    },
    /// Two rows for one vehicle at one time.
    #[error("line {line}: vehicle {vehicle} appears twice at t = {t_s} s")]
    DuplicateVehicle {
        line: u64,
        vehicle: String,
        t_s: f64,
    },
    /// Sampling that is not uniform (relative tolerance 1e-6 on each interval).
    #[error(
        "line {line}: t = {t_s} s is {interval_s} s after the previous time, but the sampling \
         interval is {expected_s} s (sampling must be uniform)"
    )]
    NonUniformSampling {
        line: u64,
        t_s: f64,
        interval_s: f64,
        expected_s: f64,
    },
    /// A header and no data.
    #[error("no data rows after the header")]
    NoRows,
    /// One time step only: no sampling interval.
    #[error("only one time step (t = {t_s} s): the sampling interval cannot be inferred")]
    SingleStep { t_s: f64 },
    /// The settings do not fit the data (e.g. ω above the Nyquist frequency of the sampling).
    #[error(
        "a ring reference amplitude was given, but this is an open road (its first vehicle has no spacing): amplification there is over the leader"
    )]
    RingReferenceOnOpenRoad,

    /// XML that cannot be read (an FCD or a vehicle-type file).
    #[error("line {line}: not valid XML: {message}")]
    Xml { line: u64, message: String },
    /// An element without an attribute the reader needs.
    #[error("line {line}: <{element}> has no `{attribute}` attribute")]
    MissingAttribute {
        line: u64,
        element: &'static str,
        attribute: &'static str,
    },
    /// An attribute whose value is not what it must be.
    #[error("line {line}: attribute `{attribute}`: `{text}` is not {expected}")]
    BadAttribute {
        line: u64,
        attribute: &'static str,
        text: String,
        expected: &'static str,
    },
    /// A vehicle on another lane than the first vehicle's.
    #[error(
        "line {line}: vehicle {vehicle} is on lane {lane} at t = {t_s} s, but the platoon is on lane {first_lane}: stopgo metrics reads one lane (filter the FCD to it first)"
    )]
    SeveralLanes {
        line: u64,
        vehicle: String,
        lane: String,
        first_lane: String,
        t_s: f64,
    },
    /// An FCD file without a vehicle.
    #[error("no <timestep> with a <vehicle> in the file")]
    NoVehicles,

    #[error(transparent)]
    Metrics(#[from] MetricsError),
}

impl TrajectoryError {
    /// The line at fault, when there is one (the first line of the range for a missing vehicle).
    pub fn line(&self) -> Option<u64> {
        match self {
            Self::Empty
            | Self::MissingColumn { .. }
            | Self::MissingMappedColumn { .. }
            | Self::DuplicateColumn { .. } => Some(1),
            Self::NotText { line }
            | Self::MissingField { line, .. }
            | Self::NonNumeric { line, .. }
            | Self::BadVehicleId { line, .. }
            | Self::UnsortedTime { line, .. }
            | Self::UnexpectedVehicle { line, .. }
            | Self::AbsentPredecessor { line, .. }
            | Self::DuplicateVehicle { line, .. }
            | Self::NonUniformSampling { line, .. }
            | Self::Xml { line, .. }
            | Self::MissingAttribute { line, .. }
            | Self::BadAttribute { line, .. }
            | Self::SeveralLanes { line, .. } => Some(*line),
            Self::MissingVehicle { first_line, .. } => Some(*first_line),
            Self::Io(_)
            | Self::BadDelimiter { .. }
            | Self::BadColumnMap { .. }
            | Self::NoRows
            | Self::NoVehicles
            | Self::SingleStep { .. }
            | Self::RingReferenceOnOpenRoad
            | Self::Metrics(_) => None,
        }
    }

    /// Whether the fault is the input's content (bad input) rather than reading it (I/O).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::Io(_))
    }
}

/// A byte as a user types it: printable characters as they are, others escaped (`\n`, `\x1b`).
fn shown(byte: &u8) -> String {
    if byte.is_ascii_graphic() || *byte == b' ' {
        char::from(*byte).to_string()
    } else {
        byte.escape_ascii().to_string()
    }
}

/// "line 4" or "lines 4-9".
fn line_range(first: &u64, last: &u64) -> String {
    if first == last {
        format!("line {first}")
    } else {
        format!("lines {first}-{last}")
    }
}
