//! Readers of measured layouts that are not stopgo's trajectory format: a wide platoon table
//! (`t, v1..vN, s2..sN`), leader–follower pair files, and a ring table (`t, x1, v1, s1, …`).
//! Each turns a file into [`FollowerRecord`]s; [`Layout::detect`] tells them apart by their
//! header.

pub mod pairs;
pub mod ring;
pub mod wide_platoon;

use std::path::Path;

use crate::error::CalibrateError;
use crate::record::uniform_interval;

/// Metres per foot.
pub const FOOT_M: f64 = 0.3048;

/// The layout of a measured file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// stopgo's trajectory CSV (or `--columns`), or a SUMO FCD file.
    Trajectory,
    /// `t, v1..vN, s2..sN`: the leader's and every follower's speed, every net gap.
    WidePlatoon,
    /// `t, x_follower, v_follower, x_leader, v_leader, leader_length, …`: one pair per file.
    Pairs,
    /// `t, x1, v1, s1, …, xN, vN, sN`: a closed ring, vehicle 1 following vehicle N.
    Ring,
}

impl Layout {
    /// The names `--layout` takes.
    pub const NAMES: &'static [&'static str] = &["trajectory", "wide-platoon", "pairs", "ring"];

    /// The layout of a `--layout` value.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "trajectory" => Some(Layout::Trajectory),
            "wide-platoon" => Some(Layout::WidePlatoon),
            "pairs" => Some(Layout::Pairs),
            "ring" => Some(Layout::Ring),
            _ => None,
        }
    }

    /// The layout a file's header shows: the measured tables by their column names, anything
    /// else (stopgo's CSV, SUMO's files) for the trajectory readers.
    pub fn detect(header: &str) -> Self {
        let cols: Vec<String> = header
            .split(',')
            .map(|c| c.trim().trim_matches('"').to_ascii_lowercase())
            .collect();
        let has = |name: &str| cols.iter().any(|c| c == name);
        if has("x_follower") && has("x_leader") && has("v_follower") && has("v_leader") {
            Layout::Pairs
        } else if has("t") && has("x1") && has("v1") && has("s1") {
            Layout::Ring
        } else if has("t") && has("v1") && has("v2") && has("s2") && !has("vehicle") {
            Layout::WidePlatoon
        } else {
            Layout::Trajectory
        }
    }
}

/// A numeric table: its column names and, per column, its values with the line of each row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    pub file: String,
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
    pub lines: Vec<u64>,
}

impl Table {
    /// Reads `path`: a header, then numbers. A cell that is empty, not a number or not finite
    /// is an error naming its line and column, except that rows whose cells are all filled up
    /// to some empty ones at the very end of the file are cut (a series one sample short).
    pub fn read(path: &Path) -> Result<Self, CalibrateError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CalibrateError::Io {
            file: file.clone(),
            source,
        })?;
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(CalibrateError::file(&file, 0, "the file is empty"));
        };
        let names: Vec<String> = header
            .split(',')
            .map(|c| c.trim().trim_matches('"').to_ascii_lowercase())
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        let mut line_numbers = Vec::new();
        let rows: Vec<(usize, &str)> = lines.collect();
        let last = rows.len();
        for (r, (index, row)) in rows.into_iter().enumerate() {
            let line = index as u64 + 1;
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(CalibrateError::file(
                    &file,
                    line,
                    format!("{} cells where the header has {}", cells.len(), names.len()),
                ));
            }
            if cells.iter().any(|c| c.is_empty()) && r + 1 == last {
                break;
            }
            for (c, cell) in cells.iter().enumerate() {
                let value: f64 = cell.parse().map_err(|_| {
                    CalibrateError::file(
                        &file,
                        line,
                        format!("column `{}`: `{cell}` is not a number", names[c]),
                    )
                })?;
                if !value.is_finite() {
                    return Err(CalibrateError::file(
                        &file,
                        line,
                        format!("column `{}`: {value} is not finite", names[c]),
                    ));
                }
                columns[c].push(value);
            }
            line_numbers.push(line);
        }
        Ok(Table {
            file,
            names,
            columns,
            lines: line_numbers,
        })
    }

    /// The column `name`, or the error that it is missing.
    pub fn column(&self, name: &str) -> Result<&[f64], CalibrateError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| {
                CalibrateError::file(&self.file, 1, format!("no column `{name}` in the header"))
            })
    }

    /// Whether it has the column `name`.
    pub fn has(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// The time column's start and uniform interval.
    pub fn time_grid(&self) -> Result<(f64, f64), CalibrateError> {
        let t = self.column("t")?;
        let dt = uniform_interval(&self.file, t, &self.lines)?;
        Ok((t[0], dt))
    }

    /// The line of row `k`.
    pub fn line(&self, k: usize) -> u64 {
        self.lines.get(k).copied().unwrap_or(0)
    }
}

/// The gaps that are not > 0: the first one's error, naming the line.
pub(crate) fn check_gaps(
    table: &Table,
    column: &str,
    gaps: impl Iterator<Item = f64>,
) -> Result<(), CalibrateError> {
    for (k, g) in gaps.enumerate() {
        if g <= 0.0 {
            return Err(CalibrateError::file(
                &table.file,
                table.line(k),
                format!("column `{column}`: gap {g} m ≤ 0"),
            ));
        }
    }
    Ok(())
}
