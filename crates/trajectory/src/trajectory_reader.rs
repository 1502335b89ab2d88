//! Streaming reader of trajectory CSV files (docs/format.md §5), simulated or measured.

use std::io::Read;

use csv::ByteRecord;
use stopgo_metrics::Sample;
use stopgo_model::ring_predecessor;

use crate::column_map::ROLE_COUNT;
use crate::sampling::check_interval;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_step::TrajectoryStep;

mod columns;
mod csv_options;
mod lane_order;
mod rows;
mod vehicle_ids;
mod watched;

use columns::{Columns, Role};
pub use csv_options::{check_delimiter, CsvOptions, DEFAULT_DELIMITER, DEFAULT_LENGTH_M};
pub use lane_order::LaneVehicles;
pub(crate) use rows::clean_bytes;
pub use rows::clean_cell;
use rows::{is_blank, parse_row, read_error, Row, TimeCache};
use vehicle_ids::{natural_cmp, IdTable};
use watched::Watched;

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
/// (in that order) follows vehicle `i − 1`. With a `predecessor` column (docs/format.md §7: a run
/// with cut-ins or cut-outs) the lane may change instead: each row names the vehicle it
/// follows (empty for the leader), vehicles may come and go, and spacings and gaps are to the
/// named vehicle (see `lane_order`).
///
/// **Spacing and gap.** A non-empty `spacing` cell (stopgo's own output, rings included) is
/// used as it is; otherwise the spacing is `x_{i−1} − x_i`, and the first vehicle has none
/// (an open road: docs/format.md §5 leaves vehicle 0's cells empty there). So the first vehicle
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

#[cfg(test)]
mod tests;
