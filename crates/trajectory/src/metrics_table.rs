//! The readable report of `stopgo metrics`: a heading, an aligned table with units, the
//! verdicts.

use std::fmt::Write as _;

use stopgo_metrics::AmplitudeKind;

use crate::trajectory_format::TrajectoryFormat;
use crate::trajectory_metrics::TrajectoryMetrics;

impl TrajectoryMetrics {
    /// A readable report: a heading, an aligned table with units, the verdicts.
    pub fn table(&self) -> String {
        let s = &self.safety;
        let a = &self.amplitude;
        let id = |i: usize| match &self.vehicle_names {
            Some(names) => names.get(i).cloned().unwrap_or_else(|| i.to_string()),
            None => self
                .vehicle_ids
                .get(i)
                .map_or_else(|| i.to_string(), u64::to_string),
        };
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} vehicles, {} steps, t = {} .. {} s, sampling interval {} s; spacing {}",
            self.vehicle_ids.len(),
            self.steps,
            num(self.t_start_s),
            num(self.t_end_s),
            num(self.sample_interval_s),
            match (self.format, self.spacing_from_file) {
                (TrajectoryFormat::Fcd, _) =>
                    "from positions (SUMO FCD, one lane: each vehicle follows the one ahead by pos)",
                (_, true) => "from the file's spacing column where filled, else from positions",
                (_, false) => "from positions (open road, ordered by id)",
            }
        );
        let _ = writeln!(
            out,
            "road: {}",
            if self.ring {
                "ring (the first vehicle has a spacing: it follows the last)"
            } else {
                "open (the first vehicle leads)"
            }
        );
        let bound =
            |b: Option<f64>| b.map_or_else(|| "none".to_owned(), |v| format!("{} m", num(v)));
        let _ = writeln!(
            out,
            "TTC* = {} s; spacing bounds: min {}, max {}",
            num(s.ttc_threshold_s),
            bound(s.spacing_min_m),
            bound(s.spacing_max_m)
        );
        let reference = match (self.ring, self.ring_reference_mps) {
            (false, _) => format!("vehicle {}", id(a.reference_vehicle)),
            (true, Some(r)) => format!("the ring's reference amplitude {} m/s", num(r)),
            (true, None) => "nothing (a ring has no leader: see --ring-reference)".to_owned(),
        };
        let _ = match (a.method, a.omega_rad_s, a.window_end_s) {
            (AmplitudeKind::Dft, Some(w), Some(end)) => writeln!(
                out,
                "speed amplitude: DFT at omega = {} rad/s over [{}, {}) s ({} samples); amplification over {}",
                num(w),
                num(a.window_start_s),
                num(end),
                a.samples,
                reference
            ),
            _ => writeln!(
                out,
                "speed amplitude: half peak-to-peak from t = {} s ({} samples); amplification over {}",
                num(a.window_start_s),
                a.samples,
                reference
            ),
        };
        out.push('\n');
        let header = [
            "vehicle",
            "TET [s]",
            "TIT [s^2]",
            "min TTC [s]",
            "min gap [m]",
            "max DRAC [m/s^2]",
            "outside bounds [s]",
            "amplitude [m/s]",
            "amplification",
        ];
        let mut rows: Vec<[String; 9]> = s
            .vehicles
            .iter()
            .zip(&a.vehicles)
            .enumerate()
            .map(|(i, (v, amp))| {
                [
                    id(i),
                    num(v.tet_s),
                    num(v.tit_s2),
                    opt(v.min_ttc_s),
                    opt(v.min_gap_m),
                    opt(v.drac_max_mps2),
                    num(v.spacing_violations_s),
                    opt(amp.speed_amplitude_mps),
                    opt(amp.amplification),
                ]
            })
            .collect();
        rows.push([
            "platoon".to_owned(),
            num(s.tet_s),
            num(s.tit_s2),
            opt(s.min_ttc_s),
            opt(s.min_gap_m),
            opt(s.drac_max_mps2),
            num(s.spacing_violations_s),
            String::new(),
            opt(a.string_stability.max_amplification),
        ]);
        let mut widths = header.map(str::len);
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let line = |cells: &[&str]| -> String {
            let joined: Vec<String> = cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            joined.join("  ")
        };
        let _ = writeln!(out, "{}", line(&header));
        for (k, row) in rows.iter().enumerate() {
            if k + 1 == rows.len() {
                let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
                let _ = writeln!(out, "{}", rule.join("  "));
            }
            let cells: Vec<&str> = row.iter().map(String::as_str).collect();
            let _ = writeln!(out, "{}", line(&cells));
        }
        out.push('\n');
        let _ = match s.first_collision {
            Some(c) => writeln!(
                out,
                "collided: yes (first: vehicle {} at t = {} s)",
                id(c.vehicle),
                num(c.t_s)
            ),
            None => writeln!(out, "collided: no"),
        };
        let st = &a.string_stability;
        let _ = match (st.string_stable, st.max_amplification, st.worst_vehicle) {
            (Some(stable), Some(max), Some(worst)) => writeln!(
                out,
                "string stable: {} (max amplification {} at vehicle {}; stable means every vehicle <= 1 + {})",
                if stable { "yes" } else { "no" },
                num(max),
                id(worst),
                num(st.tolerance)
            ),
            _ if self.ring && a.vehicles.iter().all(|v| v.amplification.is_none()) => writeln!(
                out,
                "string stable: unknown (a ring has no leader: give --ring-reference, half |accel| x duration of its disturbance, as `run` does)"
            ),
            _ => writeln!(out, "string stable: unknown (no amplitude to compare against)"),
        };
        out
    }
}

/// Six significant digits, fixed notation in the usual range.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs();
    if !(1e-4..1e7).contains(&mag) {
        return format!("{x:.5e}");
    }
    let decimals = (5 - mag.log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_owned(), num)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formatting() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(1256.6370614359173), "1256.64");
        assert_eq!(num(0.0015720294978756651), "0.00157203");
        assert_eq!(num(-3.25), "-3.25");
        assert_eq!(num(1e-7), "1.00000e-7");
        assert_eq!(num(12.0), "12");
    }
}
