//! Which column of a trajectory CSV plays which role: stopgo's names, SUMO's, or the user's.

use crate::trajectory_error::TrajectoryError;

/// The columns a trajectory CSV reader looks for, in [`ROLE_NAMES`] order.
pub(crate) const ROLE_COUNT: usize = 8;

/// stopgo's own column names (docs/format.md §5, §7), one per role: time, vehicle id, position,
/// speed, length, spacing, gap, the id of the vehicle followed.
pub const ROLE_NAMES: [&str; ROLE_COUNT] = [
    "t",
    "vehicle",
    "x",
    "v",
    "length",
    "spacing",
    "gap",
    "predecessor",
];

/// The names SUMO's `xml2csv.py` gives the FCD attributes, tried for a role whose own name is
/// not in the header (and that no map names): a SUMO CSV reads without `--columns`.
pub(crate) const SUMO_NAMES: [Option<&str>; ROLE_COUNT] = [
    Some("timestep_time"),
    Some("vehicle_id"),
    Some("vehicle_pos"),
    Some("vehicle_speed"),
    None,
    None,
    None,
    None,
];

/// The file's column name for some roles, from `--columns t=time,vehicle=id,x=pos,v=speed`:
/// each key is one of stopgo's names ([`ROLE_NAMES`]), each value the column of the file
/// that holds it. Roles left out keep their own name (or SUMO's).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnMap {
    names: [Option<String>; ROLE_COUNT],
}

impl ColumnMap {
    /// Parses `ROLE=COLUMN` pairs separated by commas; names are case-insensitive, padding
    /// around them is dropped.
    pub fn parse(text: &str) -> Result<Self, TrajectoryError> {
        let mut map = Self::default();
        let bad = |reason: String| TrajectoryError::BadColumnMap {
            text: text.to_owned(),
            reason,
        };
        for pair in text.split(',') {
            let (role, column) = pair
                .split_once('=')
                .ok_or_else(|| bad(format!("`{}` is not ROLE=COLUMN", pair.trim())))?;
            let (role, column) = (role.trim().to_ascii_lowercase(), column.trim());
            let index = ROLE_NAMES.iter().position(|r| *r == role).ok_or_else(|| {
                bad(format!(
                    "`{role}` is not a role (one of {})",
                    ROLE_NAMES.join(", ")
                ))
            })?;
            if column.is_empty() {
                return Err(bad(format!("no column named for `{role}`")));
            }
            if map.names[index]
                .replace(column.to_ascii_lowercase())
                .is_some()
            {
                return Err(bad(format!("`{role}` is mapped twice")));
            }
        }
        Ok(map)
    }

    /// The column name given for role `index`, lowercase.
    pub(crate) fn mapped(&self, index: usize) -> Option<&str> {
        self.names.get(index).and_then(Option::as_deref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_map_roles_and_mistakes_are_named() {
        let map = ColumnMap::parse("t=Time, vehicle = id,x=pos,V=speed").unwrap();
        assert_eq!(map.mapped(0), Some("time"));
        assert_eq!(map.mapped(1), Some("id"));
        assert_eq!(map.mapped(2), Some("pos"));
        assert_eq!(map.mapped(3), Some("speed"));
        assert_eq!(map.mapped(4), None);
        for (text, reason) in [
            ("t", "`t` is not ROLE=COLUMN"),
            ("time=t", "`time` is not a role"),
            ("t=", "no column named for `t`"),
            ("t=a,t=b", "`t` is mapped twice"),
        ] {
            let e = ColumnMap::parse(text).unwrap_err().to_string();
            assert!(e.contains(reason), "{text}: {e}");
        }
    }
}
