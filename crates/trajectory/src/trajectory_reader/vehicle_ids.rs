//! Vehicle ids as a file writes them, numbers or names, and the order of names.

use std::collections::HashMap;

use super::rows::parse_vehicle;
use crate::trajectory_error::TrajectoryError;

/// Vehicle ids as the file writes them: all numbers, or all names (`veh0`, `car_12`). Names
/// get numbers by first appearance; a platoon of names is ordered by name, digit runs
/// compared as numbers (`veh2` before `veh10`).
#[derive(Debug, Default, Clone)]
pub(crate) struct IdTable {
    names: Option<bool>,
    number_of: HashMap<Box<[u8]>, u64>,
    pub(crate) texts: Vec<String>,
}

impl IdTable {
    /// The number of an id cell. The first row decides: a number there makes every id a
    /// number, anything else makes every id a name.
    pub(crate) fn id(&mut self, cell: &[u8], line: u64) -> Result<u64, TrajectoryError> {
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

    pub(crate) fn uses_names(&self) -> bool {
        self.names == Some(true)
    }

    pub(crate) fn text(&self, id: u64) -> &str {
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
