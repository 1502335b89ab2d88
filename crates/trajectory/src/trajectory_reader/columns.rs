//! Which field of a row holds which role: found once, from the header.

use csv::ByteRecord;

use super::rows::clean_cell;
use crate::column_map::{ColumnMap, ROLE_COUNT, ROLE_NAMES, SUMO_NAMES};
use crate::trajectory_error::TrajectoryError;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    T = 0,
    Vehicle = 1,
    X = 2,
    V = 3,
    Length = 4,
    Spacing = 5,
    Gap = 6,
    Predecessor = 7,
}

pub(crate) const ROLES: [Role; ROLE_COUNT] = [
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
pub(crate) struct Columns {
    pub(crate) index: [Option<usize>; ROLE_COUNT],
}

impl Columns {
    /// Each role's column: the name `map` gives it, else stopgo's own name, else SUMO's
    /// (`xml2csv.py`), in that order of preference.
    pub(crate) fn from_header(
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

    pub(crate) fn has(&self, role: Role) -> bool {
        self.index[role as usize].is_some()
    }
}
