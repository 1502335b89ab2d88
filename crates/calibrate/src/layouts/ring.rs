//! A ring table: `t, x1, v1, s1, …, xN, vN, sN`, positions unwrapped along the ring (m,
//! increasing through laps), speeds, and gaps to the car ahead; vehicle n follows n − 1 and
//! vehicle 1 follows vehicle N.
//!
//! The leader's length is what the file's own gap implies, `x_{n−1} − x_n − s_n`, constant per
//! pair. Where two consecutive cars' unwrapped positions sit on both sides of the ring's seam
//! the difference is negative by one circumference C: the leader's position is then taken a
//! lap ahead, which needs `--ring-length-m C` (the file does not say C).

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use std::path::Path;

use super::Table;
use crate::error::CalibrateError;
use crate::record::FollowerRecord;

/// The drivers of the ring table at `path`, lengths and speeds multiplied by `unit_m`; the
/// circumference, when given, is in metres.
pub fn read(
    path: &Path,
    unit_m: f64,
    ring_length_m: Option<f64>,
) -> Result<Vec<FollowerRecord>, CalibrateError> {
    let table = Table::read(path)?;
    let (t0, dt) = table.time_grid()?;
    let mut n = 0;
    while table.has(&format!("x{}", n + 1)) {
        n += 1;
    }
    if n < 2 {
        return Err(CalibrateError::file(
            &table.file,
            1,
            "a ring needs x1, v1, s1 and x2, v2, s2 at least",
        ));
    }
    let scaled = |name: String| -> Result<Vec<f64>, CalibrateError> {
        Ok(table.column(&name)?.iter().map(|x| x * unit_m).collect())
    };
    let mut xs = Vec::with_capacity(n);
    let mut vs = Vec::with_capacity(n);
    let mut ss = Vec::with_capacity(n);
    for i in 1..=n {
        xs.push(scaled(format!("x{i}"))?);
        vs.push(scaled(format!("v{i}"))?);
        ss.push(scaled(format!("s{i}"))?);
    }
    let mut records = Vec::with_capacity(n);
    for i in 0..n {
        let ahead = if i == 0 { n - 1 } else { i - 1 };
        let leader_length_m = xs[ahead][0] - xs[i][0] - ss[i][0];
        let mut leader_x = xs[ahead].clone();
        for (k, x) in leader_x.iter_mut().enumerate() {
            if *x - xs[i][k] - leader_length_m <= 0.0 {
                let Some(c) = ring_length_m else {
                    return Err(CalibrateError::file(
                        &table.file,
                        table.line(k),
                        format!(
                            "vehicle {}: its leader {} is behind it on the unwrapped positions (gap {:.3} m ≤ 0): the positions cross the ring's seam; give the circumference with --ring-length-m",
                            i + 1,
                            ahead + 1,
                            *x - xs[i][k] - leader_length_m
                        ),
                    ));
                };
                *x += c;
                if *x - xs[i][k] - leader_length_m <= 0.0 {
                    return Err(CalibrateError::file(
                        &table.file,
                        table.line(k),
                        format!("vehicle {}: gap ≤ 0 even a lap of {c} m ahead", i + 1),
                    ));
                }
            }
        }
        let spacing: Vec<f64> = leader_x.iter().zip(&xs[i]).map(|(a, b)| a - b).collect();
        records.push(FollowerRecord {
            source: table.file.clone(),
            vehicle: (i + 1).to_string(),
            leader: (ahead + 1).to_string(),
            t0_s: t0,
            dt_s: dt,
            leader_x_m: leader_x,
            leader_v_mps: vs[ahead].clone(),
            leader_length_m,
            spacing_m: spacing,
            speed_mps: vs[i].clone(),
        });
    }
    Ok(records)
}
