//! How a trajectory CSV is read: its delimiter, its column names, the length of a vehicle
//! without one.

use crate::column_map::ColumnMap;
use crate::trajectory_error::TrajectoryError;

/// Length of a vehicle when the file has no `length` column (or an empty cell), m.
pub const DEFAULT_LENGTH_M: f64 = 5.0;

/// The field delimiter of a trajectory CSV unless one is given.
pub const DEFAULT_DELIMITER: u8 = b',';

/// How a reader reads a file: its delimiter, its column names, the length of a vehicle
/// without one.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// The field delimiter ([`check_delimiter`]).
    pub delimiter: u8,
    /// Column names other than stopgo's.
    pub columns: ColumnMap,
    /// Length of a vehicle when the file has no `length` column or an empty cell, m.
    pub default_length_m: f64,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            delimiter: DEFAULT_DELIMITER,
            columns: ColumnMap::default(),
            default_length_m: DEFAULT_LENGTH_M,
        }
    }
}

/// `delimiter` if it can separate the fields of a trajectory CSV: one ASCII character (tab
/// and space included) that is neither the quote, nor a line break or another control
/// character, nor a character of numbers and column names (letters, digits, `.`, `+`, `-`).
pub fn check_delimiter(delimiter: u8) -> Result<u8, TrajectoryError> {
    let reason = match delimiter {
        b'\t' | b' ' => return Ok(delimiter),
        b'"' => "it is the quote character",
        b'\n' | b'\r' => "it ends lines",
        d if !d.is_ascii() => "it is not an ASCII character",
        d if d.is_ascii_control() => "it is a control character (tab is the one allowed)",
        d if d.is_ascii_alphanumeric() || matches!(d, b'.' | b'+' | b'-') => {
            "numbers and column names are written with it"
        }
        _ => return Ok(delimiter),
    };
    Err(TrajectoryError::BadDelimiter { delimiter, reason })
}
