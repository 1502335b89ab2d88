//! One row of a trajectory CSV: its cells cleaned and parsed into numbers.

use std::io;

use csv::ByteRecord;

use super::columns::{Columns, Role};
use super::vehicle_ids::IdTable;
use crate::column_map::ROLE_NAMES;
use crate::trajectory_error::TrajectoryError;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub(crate) line: u64,
    pub(crate) t_s: f64,
    pub(crate) vehicle: u64,
    pub(crate) x_m: f64,
    pub(crate) v_mps: f64,
    pub(crate) length_m: f64,
    pub(crate) spacing_m: f64,
    pub(crate) gap_m: f64,
    // The id in the `predecessor` cell (None: empty, the leader, or no such column).
    pub(crate) predecessor: Option<u64>,
}

// Every vehicle of a step shares one time cell: parse it once per step, not once per row.
#[derive(Debug, Default)]
pub(crate) struct TimeCache {
    pub(crate) text: Vec<u8>,
    pub(crate) value: f64,
}

/// A cell as the reader reads it, once csv has split and unquoted it: trimmed, and unquoted
/// when quotes were left around it (a quoted field padded with spaces).
pub fn clean_cell(cell: &str) -> &str {
    let cell = cell.trim();
    cell.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .map_or(cell, str::trim)
}

/// The byte version of [`clean_cell`]: only the cells used need be valid UTF-8.
pub(crate) fn clean_bytes(cell: &[u8]) -> &[u8] {
    let cell = cell.trim_ascii();
    match cell {
        [b'"', inner @ .., b'"'] => inner.trim_ascii(),
        _ => cell,
    }
}

/// A whitespace-only line (csv itself skips empty ones).
pub(crate) fn is_blank(record: &ByteRecord, delimiter: u8) -> bool {
    (record.len() == 1 || delimiter.is_ascii_whitespace())
        && record.iter().all(|f| f.trim_ascii().is_empty())
}

pub(crate) fn read_error(e: csv::Error) -> TrajectoryError {
    // Byte records with `flexible`: csv's reader fails on I/O alone.
    match e.into_kind() {
        csv::ErrorKind::Io(e) => TrajectoryError::Io(e),
        other => TrajectoryError::Io(io::Error::other(format!("{other:?}"))),
    }
}

pub(crate) fn parse_number(
    cell: &[u8],
    line: u64,
    column: &'static str,
) -> Result<f64, TrajectoryError> {
    match std::str::from_utf8(cell).map(str::parse::<f64>) {
        Ok(Ok(value)) if value.is_finite() => Ok(value),
        _ => Err(TrajectoryError::NonNumeric {
            line,
            column,
            text: String::from_utf8_lossy(cell).into_owned(),
        }),
    }
}

pub(crate) fn parse_optional(
    cell: &[u8],
    line: u64,
    column: &'static str,
    empty: f64,
) -> Result<f64, TrajectoryError> {
    if cell.is_empty() {
        Ok(empty)
    } else {
        parse_number(cell, line, column)
    }
}

pub(crate) fn parse_vehicle(cell: &[u8], line: u64) -> Result<u64, TrajectoryError> {
    let text = std::str::from_utf8(cell).unwrap_or("");
    if let Ok(id) = text.parse::<u64>() {
        return Ok(id);
    }
    // Measured data sometimes writes ids as floats ("12.0").
    match text.parse::<f64>() {
        Ok(id) if id >= 0.0 && id.fract() == 0.0 && id < 9.007_199_254_740_992e15 => Ok(id as u64),
        _ => Err(TrajectoryError::BadVehicleId {
            line,
            text: String::from_utf8_lossy(cell).into_owned(),
        }),
    }
}

pub(crate) fn parse_row(
    record: &ByteRecord,
    line: u64,
    columns: &Columns,
    cache: &mut TimeCache,
    ids: &mut IdTable,
    default_length_m: f64,
) -> Result<Row, TrajectoryError> {
    let cell = |role: Role| -> Result<&[u8], TrajectoryError> {
        columns.index[role as usize]
            .and_then(|i| record.get(i))
            .map(clean_bytes)
            .ok_or(TrajectoryError::MissingField {
                line,
                column: ROLE_NAMES[role as usize],
            })
    };
    let t_cell = cell(Role::T)?;
    if t_cell != cache.text || cache.text.is_empty() {
        cache.value = parse_number(t_cell, line, "t")?;
        cache.text.clear();
        cache.text.extend_from_slice(t_cell);
    }
    let optional = |role: Role, empty: f64| -> Result<f64, TrajectoryError> {
        if columns.has(role) {
            parse_optional(cell(role)?, line, ROLE_NAMES[role as usize], empty)
        } else {
            Ok(empty)
        }
    };
    Ok(Row {
        line,
        t_s: cache.value,
        vehicle: ids.id(cell(Role::Vehicle)?, line)?,
        x_m: parse_number(cell(Role::X)?, line, "x")?,
        v_mps: parse_number(cell(Role::V)?, line, "v")?,
        length_m: optional(Role::Length, default_length_m)?,
        spacing_m: optional(Role::Spacing, f64::NAN)?,
        gap_m: optional(Role::Gap, f64::NAN)?,
        predecessor: match columns.has(Role::Predecessor) {
            true => match cell(Role::Predecessor)? {
                [] => None,
                id => Some(ids.id(id, line)?),
            },
            false => None,
        },
    })
}
