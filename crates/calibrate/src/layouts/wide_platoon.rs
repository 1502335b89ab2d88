//! A wide platoon table: `t, v1..vN, s2..sN`, the speeds of the leader (1) and its followers
//! in order, and each follower's net gap to the car ahead (rear bumper to front bumper, m).
//!
//! The table has no positions: the leader's is the integral of its speed (trapezoids) and
//! each follower's the car ahead's minus its gap, a frame without vehicle lengths (every
//! length 0, so a spacing is the net gap).

use std::path::Path;

use super::{check_gaps, Table};
use crate::error::CalibrateError;
use crate::record::FollowerRecord;

/// The followers of the table at `path`, lengths and speeds multiplied by `unit_m`.
pub fn read(path: &Path, unit_m: f64) -> Result<Vec<FollowerRecord>, CalibrateError> {
    let table = Table::read(path)?;
    let (t0, dt) = table.time_grid()?;
    let mut n = 1;
    while table.has(&format!("v{}", n + 1)) {
        n += 1;
    }
    if n < 2 {
        return Err(CalibrateError::file(
            &table.file,
            1,
            "no follower: a wide platoon table needs v1 and v2, s2",
        ));
    }
    let scaled = |name: &str| -> Result<Vec<f64>, CalibrateError> {
        Ok(table.column(name)?.iter().map(|x| x * unit_m).collect())
    };
    let mut x_ahead: Vec<f64> = {
        let v1 = scaled("v1")?;
        let mut x = Vec::with_capacity(v1.len());
        let mut pos = 0.0;
        for k in 0..v1.len() {
            if k > 0 {
                pos += 0.5 * (v1[k - 1] + v1[k]) * dt;
            }
            x.push(pos);
        }
        x
    };
    let mut v_ahead = scaled("v1")?;
    let mut records = Vec::new();
    for i in 2..=n {
        let s_name = format!("s{i}");
        let v = scaled(&format!("v{i}"))?;
        let s = scaled(&s_name)?;
        check_gaps(&table, &s_name, s.iter().copied())?;
        let x: Vec<f64> = x_ahead.iter().zip(&s).map(|(xa, g)| xa - g).collect();
        records.push(FollowerRecord {
            source: table.file.clone(),
            vehicle: i.to_string(),
            leader: (i - 1).to_string(),
            t0_s: t0,
            dt_s: dt,
            leader_x_m: x_ahead,
            leader_v_mps: v_ahead,
            leader_length_m: 0.0,
            spacing_m: s,
            speed_mps: v.clone(),
        });
        x_ahead = x;
        v_ahead = v;
    }
    Ok(records)
}
