//! A leader–follower pair file: `t, x_follower, v_follower, x_leader, v_leader,
//! leader_length` (other columns ignored), one follower per file. The follower's name is the
//! file's stem.

use std::path::Path;

use super::{check_gaps, Table};
use crate::error::CalibrateError;
use crate::record::FollowerRecord;

/// The follower of the pair file at `path`, lengths and speeds multiplied by `unit_m`.
pub fn read(path: &Path, unit_m: f64) -> Result<Vec<FollowerRecord>, CalibrateError> {
    let table = Table::read(path)?;
    let (t0, dt) = table.time_grid()?;
    let scaled = |name: &str| -> Result<Vec<f64>, CalibrateError> {
        Ok(table.column(name)?.iter().map(|x| x * unit_m).collect())
    };
    let (xf, vf, xl, vl) = (
        scaled("x_follower")?,
        scaled("v_follower")?,
        scaled("x_leader")?,
        scaled("v_leader")?,
    );
    let length = if table.has("leader_length") {
        scaled("leader_length")?
    } else {
        vec![0.0; xf.len()]
    };
    let leader_length_m = length.first().copied().unwrap_or(0.0);
    if let Some(k) = length.iter().position(|&l| l != leader_length_m) {
        return Err(CalibrateError::file(
            &table.file,
            table.line(k),
            "column `leader_length` changes: the file must hold one leader",
        ));
    }
    let spacing: Vec<f64> = xl.iter().zip(&xf).map(|(a, b)| a - b).collect();
    check_gaps(
        &table,
        "x_leader − x_follower − leader_length",
        spacing.iter().map(|s| s - leader_length_m),
    )?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| table.file.clone());
    Ok(vec![FollowerRecord {
        source: table.file.clone(),
        vehicle: stem.clone(),
        leader: format!("{stem}:leader"),
        t0_s: t0,
        dt_s: dt,
        leader_x_m: xl,
        leader_v_mps: vl,
        leader_length_m,
        spacing_m: spacing,
        speed_mps: vf,
    }])
}
