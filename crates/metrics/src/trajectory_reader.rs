//! Streaming reader of trajectory CSV files (SPEC §5), simulated or measured.

use std::collections::HashMap;
use std::io::{self, Read, Seek, SeekFrom};

use csv::ByteRecord;

use crate::column_map::{ColumnMap, ROLE_COUNT, ROLE_NAMES, SUMO_NAMES};
use crate::sample::Sample;
use crate::trajectory_error::TrajectoryError;
use stopgo_model::ring_predecessor;

mod lane_order;
pub use lane_order::LaneVehicles;

/// Length of a vehicle when the file has no `length` column (or an empty cell), m.
pub const DEFAULT_LENGTH_M: f64 = 5.0;

/// Relative tolerance on each sampling interval: looser than the rounding of printed times
/// (1e-12 relative even at t ~ 10⁵ s with Δt = 0.01 s), far tighter than any real jitter.
pub const SAMPLING_TOLERANCE: f64 = 1e-6;

/// The field delimiter of a trajectory CSV unless one is given.
pub const DEFAULT_DELIMITER: u8 = b',';

/// Reads a trajectory CSV one time step at a time, in O(vehicles) memory.
///
/// **Format.** A header line, then one row per vehicle per time step. Fields are separated by
/// commas, or by the delimiter given to [`with_delimiter`](Self::with_delimiter), and read
/// as the `csv` crate reads them: a field may be quoted (RFC 4180), and then hold the
/// delimiter, doubled quotes and line breaks. Columns are found by name (case-insensitive, in
/// any order; other columns such as `kind` or `a` are ignored): `t` (s), `vehicle` (an id),
/// `x` (m), `v` (m/s) are required; `length` (m, default [`CsvOptions::default_length_m`]),
/// `spacing` and `gap` (m) are optional. A [`ColumnMap`] gives other names; without one,
/// SUMO's `xml2csv` names (`timestep_time`, `vehicle_id`, `vehicle_pos`, `vehicle_speed`)
/// stand in for missing ones. Ids are non-negative integers, or names (`veh0`) when the first
/// row's is not a number. Cells may be padded with spaces; blank lines are
/// skipped; `\r\n` endings are fine. Line numbers in errors count the file's lines (a line
/// break inside quotes starts a line); a row's is the line it starts on.
///
/// **Steps.** Rows with the same `t` form one step. Time must increase from step to step;
/// within a step, rows may come in any vehicle order. The vehicles of the first step are the
/// platoon: every later step must hold exactly them, once each. Vehicles are ordered by id
/// (names by name, digit runs compared as numbers: `veh2` before `veh10`), and vehicle `i`
/// (in that order) follows vehicle `i − 1`. With a `predecessor` column (SPEC §7: a run
/// with cut-ins or cut-outs) the lane may change instead: each row names the vehicle it
/// follows (empty for the leader), vehicles may come and go, and spacings and gaps are to the
/// named vehicle (see `lane_order`).
///
/// **Spacing and gap.** A non-empty `spacing` cell (stopgo's own output, rings included) is
/// used as it is; otherwise the spacing is `x_{i−1} − x_i`, and the first vehicle has none
/// (an open road: SPEC §5 leaves vehicle 0's cells empty there). So the first vehicle
/// follows the last (a ring) exactly when its spacing cell is filled. A non-empty `gap` cell
/// is used as it is, else `gap = spacing − length_{i−1}` (the last vehicle's length for the
/// first vehicle on a ring).
///
/// **Sampling.** The interval Δt is the difference of the first two times; every later
/// interval must match it to [`SAMPLING_TOLERANCE`] (relative), else the file is refused:
/// TET and TIT weigh every sample by one Δt and the DFT needs a uniform grid, so a file with
/// dropped frames would give numbers that look right and are not. Resample it first.
pub struct TrajectoryReader<R> {
    csv: csv::Reader<Watched<R>>,
    // One record, reused for every row: no allocation per row.
    record: ByteRecord,
    delimiter: u8,
    columns: Columns,
    default_length_m: f64,
    time_cache: TimeCache,
    id_table: IdTable,
    // Platoon slot of each name's number (names only: numbers are found by binary search).
    slot_of_name: Vec<usize>,
    ids: Vec<u64>,
    x_m: Vec<f64>,
    speed_mps: Vec<f64>,
    length_m: Vec<f64>,
    spacing_cell_m: Vec<f64>,
    gap_cell_m: Vec<f64>,
    spacing_m: Vec<f64>,
    gap_m: Vec<f64>,
    // Step number (from 1) at which each vehicle was last seen: duplicate and missing checks
    // without clearing anything between steps.
    seen: Vec<u64>,
    // With a `predecessor` column: the id each vehicle's row names (and its line), and the
    // slot it resolves to; empty without the column.
    predecessor_cell: Vec<Option<(u64, u64)>>,
    predecessor: Vec<Option<usize>>,
    // The vehicles a lane file holds, known before the first step (see `LaneVehicles`).
    seeded: bool,
    pending: Option<Row>,
    steps: u64,
    interval_s: Option<f64>,
    finished: bool,
}

/// One time step of the file, borrowed from the reader until the next call.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryStep<'a> {
    /// Time of the step, s.
    pub t_s: f64,
    /// Lines of the file the step came from.
    pub first_line: u64,
    /// See `first_line`.
    pub last_line: u64,
    /// Vehicle ids, ascending: index `i` of every slice is vehicle `vehicle_ids[i]`.
    pub vehicle_ids: &'a [u64],
    /// Positions, m.
    pub position_m: &'a [f64],
    /// Lengths, m.
    pub length_m: &'a [f64],
    /// Speeds, spacings and gaps, as the accumulators take them.
    pub sample: Sample<'a>,
    /// With a `predecessor` column: the index (into these slices) of the vehicle each one
    /// follows, `None` for the leader and for vehicles not in the file at this step (whose
    /// values are NaN). Empty without the column: vehicle `i` follows `i − 1`.
    pub predecessor: &'a [Option<usize>],
    /// Δt, known from the end of the first step on (`None` only for a one-step file).
    pub sample_interval_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    T = 0,
    Vehicle = 1,
    X = 2,
    V = 3,
    Length = 4,
    Spacing = 5,
    Gap = 6,
    Predecessor = 7,
}

const ROLES: [Role; ROLE_COUNT] = [
    Role::T,
    Role::Vehicle,
    Role::X,
    Role::V,
    Role::Length,
    Role::Spacing,
    Role::Gap,
    Role::Predecessor,
];

/// Position of each role's field in a row.
#[derive(Debug, Clone, Copy)]
struct Columns {
    index: [Option<usize>; ROLE_COUNT],
}

impl Columns {
    /// Each role's column: the name `map` gives it, else stopgo's own name, else SUMO's
    /// (`xml2csv.py`), in that order of preference.
    fn from_header(
        header: &ByteRecord,
        line: u64,
        map: &ColumnMap,
    ) -> Result<Self, TrajectoryError> {
        let mut names = Vec::with_capacity(header.len());
        for (i, field) in header.iter().enumerate() {
            let text = std::str::from_utf8(field).map_err(|_| TrajectoryError::NotText { line })?;
            let text = if i == 0 {
                text.strip_prefix('\u{feff}').unwrap_or(text)
            } else {
                text
            };
            names.push(clean_cell(text).to_ascii_lowercase());
        }
        let find = |name: &str| -> Result<Option<usize>, usize> {
            let mut hits = names.iter().enumerate().filter(|(_, n)| *n == name);
            match (hits.next(), hits.next()) {
                (Some((i, _)), None) => Ok(Some(i)),
                (None, _) => Ok(None),
                (Some(_), Some(_)) => Err(0),
            }
        };
        let mut index = [None; ROLE_COUNT];
        for role in ROLES {
            let r = role as usize;
            let candidates: Vec<&str> = match map.mapped(r) {
                Some(name) => vec![name],
                None => std::iter::once(ROLE_NAMES[r])
                    .chain(SUMO_NAMES[r])
                    .collect(),
            };
            for name in candidates {
                match find(name) {
                    Ok(Some(i)) => {
                        index[r] = Some(i);
                        break;
                    }
                    Ok(None) => {}
                    Err(_) => {
                        return Err(TrajectoryError::DuplicateColumn {
                            column: name.to_owned(),
                        })
                    }
                }
            }
            let required = matches!(role, Role::T | Role::Vehicle | Role::X | Role::V);
            if index[r].is_none() && (required || map.mapped(r).is_some()) {
                return Err(match map.mapped(r) {
                    Some(name) => TrajectoryError::MissingMappedColumn {
                        column: name.to_owned(),
                        role: ROLE_NAMES[r],
                    },
                    None => TrajectoryError::MissingColumn {
                        column: ROLE_NAMES[r],
                    },
                });
            }
        }
        Ok(Self { index })
    }

    fn has(&self, role: Role) -> bool {
        self.index[role as usize].is_some()
    }
}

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

/// Vehicle ids as the file writes them: all numbers, or all names (`veh0`, `car_12`). Names
/// get numbers by first appearance; a platoon of names is ordered by name, digit runs
/// compared as numbers (`veh2` before `veh10`).
#[derive(Debug, Default, Clone)]
struct IdTable {
    names: Option<bool>,
    number_of: HashMap<Box<[u8]>, u64>,
    texts: Vec<String>,
}

impl IdTable {
    /// The number of an id cell. The first row decides: a number there makes every id a
    /// number, anything else makes every id a name.
    fn id(&mut self, cell: &[u8], line: u64) -> Result<u64, TrajectoryError> {
        let names = *self.names.get_or_insert_with(|| {
            !cell.is_empty() && std::str::from_utf8(cell).is_ok_and(|t| t.parse::<f64>().is_err())
        });
        if !names || cell.is_empty() {
            return parse_vehicle(cell, line);
        }
        if let Some(&n) = self.number_of.get(cell) {
            return Ok(n);
        }
        let text = std::str::from_utf8(cell).map_err(|_| TrajectoryError::NotText { line })?;
        let n = self.texts.len() as u64;
        self.texts.push(text.to_owned());
        self.number_of.insert(cell.into(), n);
        Ok(n)
    }

    fn uses_names(&self) -> bool {
        self.names == Some(true)
    }

    fn text(&self, id: u64) -> &str {
        usize::try_from(id)
            .ok()
            .and_then(|i| self.texts.get(i))
            .map_or("", String::as_str)
    }
}

/// The order of names: text, with each run of ASCII digits compared as a number.
pub(crate) fn natural_cmp(a: &str, b: &str) -> std::cmp::Ordering {
    fn chunks(s: &str) -> impl Iterator<Item = (bool, &str)> {
        let mut rest = s;
        std::iter::from_fn(move || {
            let first = rest.chars().next()?;
            let digits = first.is_ascii_digit();
            let end = rest
                .find(|c: char| c.is_ascii_digit() != digits)
                .unwrap_or(rest.len());
            let (chunk, tail) = rest.split_at(end);
            rest = tail;
            Some((digits, chunk))
        })
    }
    let mut left = chunks(a);
    let mut right = chunks(b);
    loop {
        match (left.next(), right.next()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return std::cmp::Ordering::Less,
            (Some(_), None) => return std::cmp::Ordering::Greater,
            (Some((true, x)), Some((true, y))) => {
                let (x, y) = (x.trim_start_matches('0'), y.trim_start_matches('0'));
                let order = x.len().cmp(&y.len()).then_with(|| x.cmp(y));
                if order.is_ne() {
                    return order;
                }
            }
            (Some((_, x)), Some((_, y))) => {
                if x != y {
                    return x.cmp(y);
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Row {
    line: u64,
    t_s: f64,
    vehicle: u64,
    x_m: f64,
    v_mps: f64,
    length_m: f64,
    spacing_m: f64,
    gap_m: f64,
    // The id in the `predecessor` cell (None: empty, the leader, or no such column).
    predecessor: Option<u64>,
}

// Every vehicle of a step shares one time cell: parse it once per step, not once per row.
#[derive(Debug, Default)]
struct TimeCache {
    text: Vec<u8>,
    value: f64,
}

/// The input as csv reads it, watched for its end. csv's positions count the `\n`s it has
/// read, and cannot tell a last row that ends with one from a row that ends the file without
/// one: knowing the input's length and last byte can.
struct Watched<R> {
    inner: R,
    bytes: u64,
    last: u8,
    ended: bool,
}

impl<R: Read> Read for Watched<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        match buf.get(..n).and_then(<[u8]>::last) {
            Some(&b) => {
                self.bytes += n as u64;
                self.last = b;
            }
            None => self.ended |= !buf.is_empty(),
        }
        Ok(n)
    }
}

impl<R> Watched<R> {
    /// Whether a record that csv ended at byte `end` ended with a `\n`.
    fn newline_before(&self, end: u64) -> bool {
        !(self.ended && end == self.bytes && self.last != b'\n')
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

/// A cell as the reader reads it, once csv has split and unquoted it: trimmed, and unquoted
/// when quotes were left around it (a quoted field padded with spaces).
pub fn clean_cell(cell: &str) -> &str {
    let cell = cell.trim();
    cell.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .map_or(cell, str::trim)
}

/// The byte version of [`clean_cell`]: only the cells used need be valid UTF-8.
fn clean_bytes(cell: &[u8]) -> &[u8] {
    let cell = cell.trim_ascii();
    match cell {
        [b'"', inner @ .., b'"'] => inner.trim_ascii(),
        _ => cell,
    }
}

/// A whitespace-only line (csv itself skips empty ones).
fn is_blank(record: &ByteRecord, delimiter: u8) -> bool {
    (record.len() == 1 || delimiter.is_ascii_whitespace())
        && record.iter().all(|f| f.trim_ascii().is_empty())
}

fn read_error(e: csv::Error) -> TrajectoryError {
    // Byte records with `flexible`: csv's reader fails on I/O alone.
    match e.into_kind() {
        csv::ErrorKind::Io(e) => TrajectoryError::Io(e),
        other => TrajectoryError::Io(io::Error::other(format!("{other:?}"))),
    }
}

fn parse_number(cell: &[u8], line: u64, column: &'static str) -> Result<f64, TrajectoryError> {
    match std::str::from_utf8(cell).map(str::parse::<f64>) {
        Ok(Ok(value)) if value.is_finite() => Ok(value),
        _ => Err(TrajectoryError::NonNumeric {
            line,
            column,
            text: String::from_utf8_lossy(cell).into_owned(),
        }),
    }
}

fn parse_optional(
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

fn parse_vehicle(cell: &[u8], line: u64) -> Result<u64, TrajectoryError> {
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

fn parse_row(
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

impl<R: Read> TrajectoryReader<R> {
    /// Reads the header of a comma-separated file.
    pub fn new(input: R) -> Result<Self, TrajectoryError> {
        Self::with_delimiter(input, DEFAULT_DELIMITER)
    }

    /// Reads the header of a file whose fields are separated by `delimiter` (`b';'`,
    /// `b'\t'`, …: see [`check_delimiter`]).
    pub fn with_delimiter(input: R, delimiter: u8) -> Result<Self, TrajectoryError> {
        Self::with_options(
            input,
            &CsvOptions {
                delimiter,
                ..CsvOptions::default()
            },
        )
    }

    /// Reads the header of a file as `options` describe it.
    pub fn with_options(input: R, options: &CsvOptions) -> Result<Self, TrajectoryError> {
        let delimiter = options.delimiter;
        let csv = csv::ReaderBuilder::new()
            .delimiter(check_delimiter(delimiter)?)
            // The header is read as a row: its line, blank lines before it and a BOM are
            // handled here.
            .has_headers(false)
            // A short row is reported with the column it lacks, not as csv's length error.
            .flexible(true)
            // Only `\n` ends a row (a `\r` before it is trimmed with the cell): csv's line
            // count then advances past each row as it is read (see `first_line`).
            .terminator(csv::Terminator::Any(b'\n'))
            .buffer_capacity(1 << 16)
            .from_reader(Watched {
                inner: input,
                bytes: 0,
                last: b'\n',
                ended: false,
            });
        let mut reader = Self {
            csv,
            record: ByteRecord::new(),
            delimiter,
            columns: Columns {
                index: [None; ROLE_COUNT],
            },
            default_length_m: options.default_length_m,
            time_cache: TimeCache::default(),
            id_table: IdTable::default(),
            slot_of_name: Vec::new(),
            ids: Vec::new(),
            x_m: Vec::new(),
            speed_mps: Vec::new(),
            length_m: Vec::new(),
            spacing_cell_m: Vec::new(),
            gap_cell_m: Vec::new(),
            spacing_m: Vec::new(),
            gap_m: Vec::new(),
            seen: Vec::new(),
            predecessor_cell: Vec::new(),
            predecessor: Vec::new(),
            seeded: false,
            pending: None,
            steps: 0,
            interval_s: None,
            finished: false,
        };
        let line = reader.next_record()?.ok_or(TrajectoryError::Empty)?;
        reader.columns = Columns::from_header(&reader.record, line, &options.columns)?;
        Ok(reader)
    }

    /// Vehicle ids in platoon order (empty before the first step): ascending numbers, or,
    /// for a file of names, the names' numbers by first appearance in name order.
    pub fn vehicle_ids(&self) -> &[u64] {
        &self.ids
    }

    /// The file's ids in platoon order when they are names (`veh0`), `None` for numbers.
    pub fn vehicle_names(&self) -> Option<Vec<String>> {
        self.id_table.uses_names().then(|| {
            self.ids
                .iter()
                .map(|&id| self.id_table.text(id).to_owned())
                .collect()
        })
    }

    /// Whether the file has a `spacing` column (its non-empty cells are used; empty ones
    /// come from positions).
    pub fn has_spacing_column(&self) -> bool {
        self.columns.has(Role::Spacing)
    }

    /// Position of the `t` column in a row (from 0).
    pub fn time_column(&self) -> usize {
        self.columns.index[Role::T as usize].unwrap_or(0)
    }

    /// The field delimiter.
    pub fn delimiter(&self) -> u8 {
        self.delimiter
    }

    /// Steps returned so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Reads the next row that is not blank into `self.record`: the line it starts on, or
    /// `None` at the end of the file.
    fn next_record(&mut self) -> Result<Option<u64>, TrajectoryError> {
        loop {
            let before = self.csv.position().line();
            if !self
                .csv
                .read_byte_record(&mut self.record)
                .map_err(read_error)?
            {
                return Ok(None);
            }
            let line = self.first_line(before);
            if !is_blank(&self.record, self.delimiter) {
                return Ok(Some(line));
            }
        }
    }

    /// The line `self.record` starts on, from csv's line count before it was read. That count
    /// stops after the previous row's `\n`, before any empty line csv skipped; after the
    /// read it stands past this row's `\n`. So count back from there: the row's own line
    /// breaks (inside quotes), and the `\n` that ends it unless the file ended first.
    fn first_line(&self, before: u64) -> u64 {
        let end = self.csv.position();
        let newline = u64::from(self.csv.get_ref().newline_before(end.byte()));
        let after = end.line();
        if after.saturating_sub(before) == newline {
            // One line, nothing skipped before it: the common case, without a scan.
            return before;
        }
        let inside = self
            .record
            .as_slice()
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        after.saturating_sub(inside as u64 + newline)
    }

    fn read_row(&mut self) -> Result<Option<Row>, TrajectoryError> {
        match self.next_record()? {
            Some(line) => parse_row(
                &self.record,
                line,
                &self.columns,
                &mut self.time_cache,
                &mut self.id_table,
                self.default_length_m,
            )
            .map(Some),
            None => Ok(None),
        }
    }

    /// The next time step, `None` at the end of the file.
    pub fn next_step(&mut self) -> Result<Option<TrajectoryStep<'_>>, TrajectoryError> {
        if self.finished {
            return Ok(None);
        }
        let first = match self.pending.take() {
            Some(row) => row,
            None => match self.read_row()? {
                Some(row) => row,
                None => {
                    self.finished = true;
                    return if self.steps == 0 {
                        Err(TrajectoryError::NoRows)
                    } else {
                        Ok(None)
                    };
                }
            },
        };
        if self.has_predecessor_column() {
            return self.next_lane_step(first).map(Some);
        }
        let t_s = first.t_s;
        let stamp = self.steps + 1;
        let mut last_line = first.line;
        // The first step defines the platoon; later ones are placed into it.
        let mut first_rows = Vec::new();
        let mut placed = 0usize;
        let mut cursor = 0usize;
        let defining = self.steps == 0;
        if defining {
            first_rows.push(first);
        } else {
            self.place(&first, stamp, &mut cursor)?;
            placed += 1;
        }
        loop {
            match self.read_row()? {
                None => {
                    self.finished = true;
                    break;
                }
                Some(row) if row.t_s == t_s => {
                    last_line = row.line;
                    if defining {
                        first_rows.push(row);
                    } else {
                        self.place(&row, stamp, &mut cursor)?;
                        placed += 1;
                    }
                }
                Some(row) => {
                    self.check_next_time(&row, t_s)?;
                    self.pending = Some(row);
                    break;
                }
            }
        }
        if defining {
            self.define_platoon(first_rows)?;
        } else if placed != self.ids.len() {
            let missing = self.seen.iter().position(|&s| s != stamp).unwrap_or(0);
            return Err(TrajectoryError::MissingVehicle {
                first_line: first.line,
                last_line,
                vehicle: self.shown(self.ids.get(missing).copied().unwrap_or(0)),
                t_s,
            });
        }
        self.derive_spacing_and_gap();
        self.steps += 1;
        Ok(Some(self.step(t_s, first.line, last_line)))
    }

    /// The step just read, borrowed from the reader's slots.
    fn step(&self, t_s: f64, first_line: u64, last_line: u64) -> TrajectoryStep<'_> {
        TrajectoryStep {
            t_s,
            first_line,
            last_line,
            vehicle_ids: &self.ids,
            position_m: &self.x_m,
            length_m: &self.length_m,
            sample: Sample {
                speed_mps: &self.speed_mps,
                spacing_m: &self.spacing_m,
                gap_m: &self.gap_m,
            },
            sample_interval_s: self.interval_s,
            // Empty without the column (vehicle i follows i − 1).
            predecessor: &self.predecessor,
        }
    }

    fn check_next_time(&mut self, row: &Row, t_s: f64) -> Result<(), TrajectoryError> {
        check_interval(&mut self.interval_s, t_s, row.t_s, row.line)
    }

    fn define_platoon(&mut self, mut rows: Vec<Row>) -> Result<(), TrajectoryError> {
        // Stable sort: of two rows with one id, the later line is the duplicate.
        if self.id_table.uses_names() {
            let table = &self.id_table;
            rows.sort_by(|a, b| natural_cmp(table.text(a.vehicle), table.text(b.vehicle)));
        } else {
            rows.sort_by_key(|r| r.vehicle);
        }
        if let Some(pair) = rows.windows(2).find(|p| p[0].vehicle == p[1].vehicle) {
            let dup = if pair[0].line > pair[1].line {
                pair[0]
            } else {
                pair[1]
            };
            return Err(TrajectoryError::DuplicateVehicle {
                line: dup.line,
                vehicle: self.shown(dup.vehicle),
                t_s: dup.t_s,
            });
        }
        let n = rows.len();
        if self.id_table.uses_names() {
            self.slot_of_name = vec![usize::MAX; self.id_table.texts.len()];
            for (slot, row) in rows.iter().enumerate() {
                if let Some(s) = usize::try_from(row.vehicle)
                    .ok()
                    .and_then(|k| self.slot_of_name.get_mut(k))
                {
                    *s = slot;
                }
            }
        }
        self.ids = rows.iter().map(|r| r.vehicle).collect();
        self.x_m = rows.iter().map(|r| r.x_m).collect();
        self.speed_mps = rows.iter().map(|r| r.v_mps).collect();
        self.length_m = rows.iter().map(|r| r.length_m).collect();
        self.spacing_cell_m = rows.iter().map(|r| r.spacing_m).collect();
        self.gap_cell_m = rows.iter().map(|r| r.gap_m).collect();
        self.spacing_m = vec![f64::NAN; n];
        self.gap_m = vec![f64::NAN; n];
        self.seen = vec![1; n];
        Ok(())
    }

    fn place(&mut self, row: &Row, stamp: u64, cursor: &mut usize) -> Result<(), TrajectoryError> {
        // Rows usually come in id order: try the slot after the last one first.
        let unexpected = || TrajectoryError::UnexpectedVehicle {
            line: row.line,
            vehicle: self.shown(row.vehicle),
            t_s: row.t_s,
        };
        let i = if self.ids.get(*cursor) == Some(&row.vehicle) {
            *cursor
        } else if self.id_table.uses_names() {
            usize::try_from(row.vehicle)
                .ok()
                .and_then(|k| self.slot_of_name.get(k).copied())
                .filter(|&slot| slot != usize::MAX)
                .ok_or_else(unexpected)?
        } else {
            self.ids
                .binary_search(&row.vehicle)
                .map_err(|_| unexpected())?
        };
        self.fill_slot(i, row, stamp)?;
        *cursor = i + 1;
        Ok(())
    }

    /// Puts `row` into slot `i` at step `stamp`; a second row for the slot is a duplicate.
    fn fill_slot(&mut self, i: usize, row: &Row, stamp: u64) -> Result<(), TrajectoryError> {
        if self.seen[i] == stamp {
            return Err(TrajectoryError::DuplicateVehicle {
                line: row.line,
                vehicle: self.shown(row.vehicle),
                t_s: row.t_s,
            });
        }
        self.seen[i] = stamp;
        self.x_m[i] = row.x_m;
        self.speed_mps[i] = row.v_mps;
        self.length_m[i] = row.length_m;
        self.spacing_cell_m[i] = row.spacing_m;
        self.gap_cell_m[i] = row.gap_m;
        Ok(())
    }

    /// An id as the file writes it.
    fn shown(&self, id: u64) -> String {
        if self.id_table.uses_names() {
            self.id_table.text(id).to_owned()
        } else {
            id.to_string()
        }
    }

    fn derive_spacing_and_gap(&mut self) {
        let n = self.ids.len();
        for i in 0..n {
            let pred = ring_predecessor(i, n);
            let cell = self.spacing_cell_m[i];
            let spacing = if !cell.is_nan() {
                cell
            } else if i == 0 {
                f64::NAN
            } else {
                self.x_m[i - 1] - self.x_m[i]
            };
            let gap_cell = self.gap_cell_m[i];
            self.spacing_m[i] = spacing;
            self.gap_m[i] = if gap_cell.is_nan() {
                spacing - self.length_m[pred]
            } else {
                gap_cell
            };
        }
    }
}

/// Checks that `t_s` (on `line`) comes after `previous_t_s` by the sampling interval: the
/// first difference sets it (`interval_s`), every later one must match it to
/// [`SAMPLING_TOLERANCE`].
pub(crate) fn check_interval(
    interval_s: &mut Option<f64>,
    previous_t_s: f64,
    t_s: f64,
    line: u64,
) -> Result<(), TrajectoryError> {
    if t_s < previous_t_s {
        return Err(TrajectoryError::UnsortedTime {
            line,
            t_s,
            previous_t_s,
        });
    }
    let interval = t_s - previous_t_s;
    match *interval_s {
        None => *interval_s = Some(interval),
        Some(expected_s) => {
            if (interval - expected_s).abs() > SAMPLING_TOLERANCE * expected_s {
                return Err(TrajectoryError::NonUniformSampling {
                    line,
                    t_s,
                    interval_s: interval,
                    expected_s,
                });
            }
        }
    }
    Ok(())
}

/// The time of a comma-separated trajectory CSV's last non-blank line: see
/// [`last_time_s_delimited`].
pub fn last_time_s<R: Read + Seek>(input: &mut R, time_column: usize) -> io::Result<Option<f64>> {
    last_time_s_delimited(input, time_column, DEFAULT_DELIMITER)
}

/// The time of a trajectory CSV's last non-blank line, read from the end of the input without
/// parsing the rest (the file can be hundreds of megabytes): what a reader needs to know the
/// run's length before reading it. `time_column` is the index of `t`
/// ([`TrajectoryReader::time_column`]), `delimiter` the file's. `None` when that line has no
/// finite number there (the full read then reports why). The input is left at an unspecified
/// position.
pub fn last_time_s_delimited<R: Read + Seek>(
    input: &mut R,
    time_column: usize,
    delimiter: u8,
) -> io::Result<Option<f64>> {
    let len = input.seek(SeekFrom::End(0))?;
    let mut window = 4096u64;
    loop {
        let start = len.saturating_sub(window);
        input.seek(SeekFrom::Start(start))?;
        let mut bytes = Vec::new();
        input.by_ref().take(len - start).read_to_end(&mut bytes)?;
        let mut lines = bytes.split(|&b| b == b'\n');
        if start > 0 {
            // Probably cut: only lines wholly inside the chunk count.
            lines.next();
        }
        if let Some(last) = lines.rfind(|l| !l.trim_ascii().is_empty()) {
            return Ok(time_of_row(last, time_column, delimiter));
        }
        if start == 0 {
            return Ok(None);
        }
        window = window.saturating_mul(8);
    }
}

/// The time cell of one row, split and unquoted as [`TrajectoryReader`] does.
fn time_of_row(row: &[u8], time_column: usize, delimiter: u8) -> Option<f64> {
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .from_reader(row);
    let mut record = ByteRecord::new();
    if !reader.read_byte_record(&mut record).ok()? {
        return None;
    }
    let cell = clean_bytes(record.get(time_column)?);
    std::str::from_utf8(cell)
        .ok()?
        .parse::<f64>()
        .ok()
        .filter(|t| t.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// t, ids, speeds, spacings, gaps of one step.
    type Step = (f64, Vec<u64>, Vec<f64>, Vec<f64>, Vec<f64>);

    fn read_all(text: &str) -> Result<Vec<Step>, TrajectoryError> {
        read_with(Cursor::new(text.as_bytes().to_vec()), b',')
    }

    fn read_with<R: Read>(input: R, delimiter: u8) -> Result<Vec<Step>, TrajectoryError> {
        let mut r = TrajectoryReader::with_delimiter(input, delimiter)?;
        let mut out = Vec::new();
        while let Some(s) = r.next_step()? {
            out.push((
                s.t_s,
                s.vehicle_ids.to_vec(),
                s.sample.speed_mps.to_vec(),
                s.sample.spacing_m.to_vec(),
                s.sample.gap_m.to_vec(),
            ));
        }
        Ok(out)
    }

    fn line_of(text: &str) -> Option<u64> {
        read_all(text).err().and_then(|e| e.line())
    }

    #[test]
    fn minimal_file_computes_spacing_and_gap_from_x() {
        // Lengths 4 and 6: gap of vehicle 7 = (100 − 80) − 4 = 16; of 9 = (80 − 55) − 6 = 19.
        let text = "x,v,vehicle,t,length,extra\n\
                    100,20,3,0,4,a\n 80 ,21,7,0,6,b\r\n55,19,9,0,5,c\n\n\
                    102,20,3,0.1,4,a\n82.1,21,7,0.1,6,b\n56.9,19,9,0.1,5,c\n";
        let steps = read_all(text).unwrap();
        assert_eq!(steps.len(), 2);
        let (t, ids, v, h, g) = &steps[0];
        assert_eq!((*t, ids.as_slice()), (0.0, &[3u64, 7, 9][..]));
        assert_eq!(v, &[20.0, 21.0, 19.0]);
        assert!(h[0].is_nan() && g[0].is_nan());
        assert_eq!((h[1], h[2]), (20.0, 25.0));
        assert_eq!((g[1], g[2]), (16.0, 19.0));
        assert_eq!(steps[1].3[1], 102.0 - 82.1);
    }

    #[test]
    fn stopgo_format_with_ring_spacing_and_quotes_and_any_row_order() {
        // A ring file: vehicle 0 has a spacing (it follows vehicle 1); gap empty for vehicle 1
        // at t=0 so it comes from spacing − length of vehicle 0 (default 5).
        let text = "\u{feff}\"t\",\"vehicle\",kind,\"x\",v,a,spacing,gap\n\
                    0,1,hdv,10,5,0,30,\n0,0,hdv,40,5,0,200,195\n\
                    0.5,0,hdv,42.5,5,0,200,195\n0.5,1,hdv,12.5,5,0,30,25\n";
        let steps = read_all(text).unwrap();
        let (_, ids, _, h, g) = &steps[0];
        assert_eq!(ids, &[0, 1]);
        assert_eq!((h[0], g[0]), (200.0, 195.0));
        assert_eq!((h[1], g[1]), (30.0, 25.0));
        // Open-road stopgo output: vehicle 0's cells empty.
        let text =
            "t,vehicle,kind,x,v,a,spacing,gap\n0,0,leader,100,20,0,,\n0,1,hdv,70,20,0,30,25\n\
                    1,0,leader,120,20,0,,\n1,1,hdv,90,20,0,30,25\n";
        let steps = read_all(text).unwrap();
        assert!(steps[1].3[0].is_nan() && steps[1].4[0].is_nan());
        assert_eq!(steps[1].4[1], 25.0);
        // Spacing and gap columns present but empty for the follower: from x, 100 − 72 = 28,
        // gap 28 − 5 = 23.
        let text =
            "t,vehicle,x,v,spacing,gap\n0,0,100,20,,\n0,1,72,20,,\n1,0,120,20,,\n1,1,92,20,,\n";
        let steps = read_all(text).unwrap();
        assert_eq!((steps[0].3[1], steps[0].4[1]), (28.0, 23.0));
        assert!(steps[0].3[0].is_nan());
    }

    #[test]
    fn errors_name_the_line() {
        let ok_head = "t,vehicle,x,v\n";
        assert!(matches!(read_all(""), Err(TrajectoryError::Empty)));
        assert!(matches!(
            read_all("t,vehicle,x\n0,0,1\n"),
            Err(TrajectoryError::MissingColumn { column: "v" })
        ));
        assert!(matches!(
            read_all("t,vehicle,x,v,x\n"),
            Err(TrajectoryError::DuplicateColumn { column }) if column == "x"
        ));
        assert!(matches!(read_all(ok_head), Err(TrajectoryError::NoRows)));
        // Line 3: non-numeric speed.
        let e = read_all("t,vehicle,x,v\n0,0,1,2\n0,1,0,abc\n").unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::NonNumeric { line: 3, column: "v", text } if text == "abc"),
            "{e}"
        );
        assert_eq!(line_of("t,vehicle,x,v\n0,0,1,2\n0,1,0,\n"), Some(3));
        assert_eq!(line_of("t,vehicle,x,v\n0,0,1,NaN\n"), Some(2));
        // Too few fields.
        assert!(matches!(
            read_all("t,vehicle,x,v\n0,0,1\n"),
            Err(TrajectoryError::MissingField {
                line: 2,
                column: "v"
            })
        ));
        assert!(matches!(
            read_all("t,vehicle,x,v\n0,0,1,2\n0,a,1,2\n"),
            Err(TrajectoryError::BadVehicleId { line: 3, .. })
        ));
        assert!(matches!(
            read_all("t,vehicle,x,v\n0,-1,1,2\n"),
            Err(TrajectoryError::BadVehicleId { line: 2, .. })
        ));
        // Time going back at line 6.
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n1,1,1,1\n0.5,0,3,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::UnsortedTime { line: 6, .. })
        ));
        // Vehicle 1 missing at t = 1 (lines 4-4).
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n2,0,3,1\n2,1,2,1\n";
        let e = read_all(text).unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::MissingVehicle { first_line: 4, last_line: 4, vehicle, t_s } if *t_s == 1.0 && vehicle == "1"),
            "{e}"
        );
        // Missing at the last step too.
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,1,2,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::MissingVehicle { vehicle, .. }) if vehicle == "0"
        ));
        // A newcomer at line 6, a duplicate at line 3 (first step) and line 6 (later step).
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n1,1,1,1\n1,2,0,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::UnexpectedVehicle {
                line: 6,
                vehicle,
                ..
            }) if vehicle == "2"
        ));
        let text = "t,vehicle,x,v\n0,0,1,1\n0,0,0,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::DuplicateVehicle {
                line: 3,
                vehicle,
                ..
            }) if vehicle == "0"
        ));
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,1,2,1\n1,1,1,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::DuplicateVehicle {
                line: 5,
                vehicle,
                ..
            }) if vehicle == "1"
        ));
        // Interval 0.1 then 0.2 at line 4.
        let text = "t,vehicle,x,v\n0,0,1,1\n0.1,0,2,1\n0.3,0,3,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::NonUniformSampling { line: 4, .. })
        ));
        // Not UTF-8 at line 2 (a used cell), and in the header.
        let mut r = TrajectoryReader::new(Cursor::new(
            b"t,vehicle,x,v,note\n\xff,0,1,1,\xfe\n".to_vec(),
        ))
        .unwrap();
        assert!(matches!(
            r.next_step(),
            Err(TrajectoryError::NonNumeric {
                line: 2,
                column: "t",
                ..
            })
        ));
        // Bytes that are not UTF-8 in an ignored column are no concern.
        let mut r = TrajectoryReader::new(Cursor::new(
            b"t,vehicle,x,v,note\n0,0,1,1,\xfe\n1,0,2,1,\xfe\n".to_vec(),
        ))
        .unwrap();
        assert!(r.next_step().unwrap().is_some());
        assert!(matches!(
            TrajectoryReader::new(Cursor::new(b"t,\xffvehicle\n".to_vec())),
            Err(TrajectoryError::NotText { line: 1 })
        ));
    }

    /// Hands its bytes over one at a time: every row straddles csv's buffer refills.
    struct Trickle(Cursor<Vec<u8>>);

    impl Read for Trickle {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            let n = buf.len().min(1);
            self.0.read(&mut buf[..n])
        }
    }

    /// The line of the error reading `text`, with all its bytes at once and one by one.
    fn lines_of(text: &str) -> (Option<u64>, Option<u64>) {
        let bytes = text.as_bytes().to_vec();
        let whole = read_with(Cursor::new(bytes.clone()), b',');
        let trickled = read_with(Trickle(Cursor::new(bytes)), b',');
        (
            whole.err().and_then(|e| e.line()),
            trickled.err().and_then(|e| e.line()),
        )
    }

    #[test]
    fn quoted_fields_hold_delimiters_quotes_and_line_breaks() {
        // Line 3 holds a comma in `kind` and a quoted `x`; the note of line 4 runs on to
        // line 5; line 6 is the one with a bad speed.
        let text = "t,\"vehicle\",kind,x,v,note\n\
                    0,0,leader,100,20,\"say \"\"hi\"\"\"\n\
                    0,1,\"hdv, red\",\"70.5\",21,\n\
                    1,0,leader,120,20,\"two\n\
                    lines\"\n\
                    1,1,hdv,90,fast,\n";
        let e = read_all(text).unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::NonNumeric { line: 6, column: "v", text } if text == "fast"),
            "{e}"
        );
        let steps = read_all(&text.replace("fast", "21")).unwrap();
        assert_eq!(steps.len(), 2);
        assert_eq!(steps[0].2, [20.0, 21.0]);
        assert_eq!(steps[0].3[1], 100.0 - 70.5);
        assert_eq!(steps[1].3[1], 120.0 - 90.0);
        // A delimiter inside a quoted used cell is part of it: not a number.
        let e = read_all("t,vehicle,x,v\n0,0,\"1,5\",2\n").unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::NonNumeric { line: 2, column: "x", text } if text == "1,5"),
            "{e}"
        );
    }

    #[test]
    fn semicolons_and_tabs_read_as_commas_do() {
        let text = "t,vehicle,kind,x,v,a,spacing,gap\n0,0,leader,100,20,0,,\n\
                    0,1,hdv,70,20,0,30,25\n1,0,leader,120,20,0,,\n1,1,hdv,91,19,0,29,24\n";
        let commas = read_all(text).unwrap();
        assert_eq!(commas[1].4[1], 24.0);
        for delimiter in [b';', b'\t', b'|', b' '] {
            let other = text.replace(',', &char::from(delimiter).to_string());
            let steps = read_with(Cursor::new(other.into_bytes()), delimiter).unwrap();
            assert_eq!(format!("{steps:?}"), format!("{commas:?}"), "{delimiter}");
        }
        // A comma is an ordinary character in a ';' file; a ',' file read with ';' has one
        // column.
        let semi = "t;vehicle;kind;x;v\n0;0;a,b;100;20\n1;0;a,b;101;20\n";
        assert_eq!(read_with(Cursor::new(semi), b';').unwrap().len(), 2);
        assert!(matches!(
            read_with(Cursor::new(text), b';'),
            Err(TrajectoryError::MissingColumn { column: "t" })
        ));
    }

    #[test]
    fn line_numbers_count_blank_lines_crlf_and_a_missing_last_newline() {
        // Header on line 1, an empty line, a row on line 3, a line of spaces, an empty line,
        // the bad row on line 6, with or without a newline after it.
        for end in ["", "\n", "\r\n"] {
            let text = format!("t,vehicle,x,v\r\n\r\n0,0,1,1\r\n   \r\n\n0,1,0,x{end}");
            assert_eq!(lines_of(&text), (Some(6), Some(6)), "{text:?}");
        }
        // Blank lines before the header.
        assert_eq!(
            lines_of("\n \n\nt,vehicle,x,v\n0,0,1,z\n"),
            (Some(5), Some(5))
        );
        // A last row after an empty line and no newline, and one line earlier with one:
        // the same byte and newline counts, told apart by how the file ends.
        assert_eq!(
            lines_of("t,vehicle,x,v\n0,0,1,1\n\n0,1,0,z"),
            (Some(4), Some(4))
        );
        assert_eq!(
            lines_of("t,vehicle,x,v\n0,0,1,1\n0,1,0,z\n"),
            (Some(3), Some(3))
        );
        // A quoted line break in the header and another in a row.
        let text = "t,vehicle,x,v,\"a\nnote\"\n0,0,1,1,\"b\n\nc\"\n\n0,1,0,z,\n";
        assert_eq!(lines_of(text), (Some(7), Some(7)));
        // A vehicle missing from the step on lines 5-7 (a blank line between).
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,2,1,1\n";
        let e = read_all(text).unwrap_err();
        assert!(
            matches!(e, TrajectoryError::UnexpectedVehicle { line: 7, .. }),
            "{e}"
        );
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,0,1,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::DuplicateVehicle { line: 7, .. })
        ));
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,0,1,1";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::DuplicateVehicle { line: 7, .. })
        ));
        let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n\n2,0,2,1\n2,1,2,1\n";
        assert!(matches!(
            read_all(text),
            Err(TrajectoryError::MissingVehicle {
                first_line: 5,
                last_line: 5,
                vehicle,
                ..
            }) if vehicle == "1"
        ));
    }

    #[test]
    fn delimiters_that_cannot_separate_fields_are_refused() {
        for ok in [b',', b';', b'\t', b'|', b' ', b':', b'/'] {
            assert_eq!(check_delimiter(ok).unwrap(), ok);
        }
        for bad in [
            b'"', b'\n', b'\r', b'a', b'E', b'7', b'.', b'-', b'+', 0, 0x1b, 0x7f, 0xe9,
        ] {
            assert!(
                matches!(check_delimiter(bad), Err(TrajectoryError::BadDelimiter { delimiter, .. }) if delimiter == bad),
                "{bad}"
            );
        }
        let e = TrajectoryReader::with_delimiter(Cursor::new(b"t\"vehicle\"x\"v\n"), b'"')
            .err()
            .unwrap();
        assert_eq!(
            e.to_string(),
            "delimiter `\"` cannot separate fields: it is the quote character"
        );
        assert!(e.is_bad_input() && e.line().is_none());
        let e = check_delimiter(b'\n').unwrap_err();
        assert_eq!(
            e.to_string(),
            "delimiter `\\n` cannot separate fields: it ends lines"
        );
    }

    #[test]
    fn printed_times_with_rounding_are_uniform() {
        // 0.1 k printed by accumulation: 0.30000000000000004 and friends.
        let mut text = String::from("t,vehicle,x,v\n");
        let mut t = 0.0f64;
        for _ in 0..1000 {
            text.push_str(&format!("{t},0,{t},1\n"));
            t += 0.1;
        }
        assert_eq!(read_all(&text).unwrap().len(), 1000);
    }

    #[test]
    fn tail_time() {
        let text = "t,vehicle,x,v\n0,0,1,1\n0.5,0,2,1\n\n";
        let mut c = Cursor::new(text.as_bytes().to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(0.5));
        // Longer than the first chunk.
        let mut long = String::from("t,vehicle,x,v\n");
        for k in 0..2000 {
            long.push_str(&format!("{k},0,{k},1\n"));
        }
        let mut c = Cursor::new(long.into_bytes());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(1999.0));
        let mut c = Cursor::new(b"t,vehicle,x,v\n".to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), None);
        // Blank lines at the end, another time column, a quoted cell.
        let mut c = Cursor::new(b"x,t\n1,0.5\n\n\n".to_vec());
        assert_eq!(last_time_s(&mut c, 1).unwrap(), Some(0.5));
        let mut c = Cursor::new(b"t,x\n\" 2.5 \",1\n".to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(2.5));
        // Another delimiter, quotes holding it, CRLF.
        let mut c = Cursor::new(b"x;note;t\r\n1;\"a;b\";0.5\r\n".to_vec());
        assert_eq!(last_time_s_delimited(&mut c, 2, b';').unwrap(), Some(0.5));
        assert_eq!(last_time_s(&mut c, 2).unwrap(), None);
        let mut c = Cursor::new(b"x\tt\n1\t7\n".to_vec());
        assert_eq!(last_time_s_delimited(&mut c, 1, b'\t').unwrap(), Some(7.0));
    }
}

#[cfg(test)]
mod name_tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn names_are_ordered_with_numbers_inside_compared_as_numbers() {
        use std::cmp::Ordering::*;
        assert_eq!(natural_cmp("veh2", "veh10"), Less);
        assert_eq!(natural_cmp("veh10", "veh9"), Greater);
        assert_eq!(natural_cmp("a", "a1"), Less);
        // Equal numbers: the whole text decides, so the order stays total.
        assert_eq!(natural_cmp("veh007", "veh7"), Less);
        assert_eq!(natural_cmp("car", "bus"), Greater);
        let text = "t,vehicle,x,v\n0,veh10,70,10\n0,veh2,100,10\n1,veh2,110,10\n1,veh10,80,10\n";
        let mut r = TrajectoryReader::new(Cursor::new(text)).unwrap();
        let step = r.next_step().unwrap().unwrap();
        assert_eq!(step.sample.spacing_m[1], 30.0);
        assert_eq!(r.vehicle_names().unwrap(), ["veh2", "veh10"]);
        // Numbers by first appearance.
        assert_eq!(r.vehicle_ids(), [1, 0]);
        assert!(r.next_step().unwrap().is_some());
        // A name among numbers, and an unknown name later.
        let e = TrajectoryReader::new(Cursor::new("t,vehicle,x,v\n0,1,1,1\n0,b,1,1\n"))
            .unwrap()
            .next_step()
            .unwrap_err();
        assert!(
            matches!(e, TrajectoryError::BadVehicleId { line: 3, .. }),
            "{e}"
        );
        let text = "t,vehicle,x,v\n0,a,1,1\n1,b,1,1\n";
        let mut r = TrajectoryReader::new(Cursor::new(text)).unwrap();
        r.next_step().unwrap();
        let e = r.next_step().map(|_| ()).unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::UnexpectedVehicle { vehicle, line: 3, .. } if vehicle == "b"),
            "{e}"
        );
    }
}
