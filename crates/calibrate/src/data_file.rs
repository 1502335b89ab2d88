//! A data file of any supported layout, read into follower records.

use std::path::Path;

use crate::error::CalibrateError;
use crate::input::{read_trajectory, TrajectoryOptions};
use crate::layouts::{pairs, ring, wide_platoon, Layout, FOOT_M};
use crate::record::FollowerRecord;

/// How data files are read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// The layout, or `None` to detect it from the header.
    pub layout: Option<Layout>,
    /// The file's lengths are in feet (and speeds in ft/s): converted to SI.
    pub feet: bool,
    /// A ring's circumference, m.
    pub ring_length_m: Option<f64>,
    /// For stopgo's own trajectory files.
    pub trajectory: TrajectoryOptions,
}

/// The followers of `path`, each checked for a fit.
pub fn read_records(
    path: &Path,
    options: &ReadOptions,
) -> Result<Vec<FollowerRecord>, CalibrateError> {
    let file = path.display().to_string();
    let layout = match options.layout {
        Some(l) => l,
        None => {
            let text = std::fs::read(path).map_err(|source| CalibrateError::Io {
                file: file.clone(),
                source,
            })?;
            let head = String::from_utf8_lossy(&text[..text.len().min(4096)]).into_owned();
            let first = head.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            Layout::detect(first)
        }
    };
    let unit = if options.feet { FOOT_M } else { 1.0 };
    let records = match layout {
        Layout::Trajectory => {
            let mut r = read_trajectory(path, &options.trajectory)?;
            if options.feet {
                for rec in &mut r {
                    for v in rec
                        .leader_x_m
                        .iter_mut()
                        .chain(&mut rec.leader_v_mps)
                        .chain(&mut rec.spacing_m)
                        .chain(&mut rec.speed_mps)
                    {
                        *v *= FOOT_M;
                    }
                    rec.leader_length_m *= FOOT_M;
                }
            }
            r
        }
        Layout::WidePlatoon => wide_platoon::read(path, unit)?,
        Layout::Pairs => pairs::read(path, unit)?,
        Layout::Ring => ring::read(path, unit, options.ring_length_m)?,
    };
    for r in &records {
        r.check()?;
    }
    Ok(records)
}
