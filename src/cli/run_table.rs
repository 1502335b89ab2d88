//! The short table `stopgo run` prints on a terminal: the headline numbers, the worst vehicles
//! and the files written. Scripts and pipes get the summary JSON instead (`--json`, or any
//! stdout that is not a terminal).

use std::fmt::Write;
use std::path::Path;

use stopgo_sim::observer::VehicleKind;
use stopgo_sim::summary::{Summary, VehicleSummary};

/// Vehicles listed under "worst vehicles".
pub const WORST_SHOWN: usize = 5;

fn kind(k: VehicleKind) -> &'static str {
    match k {
        VehicleKind::Leader => "leader",
        VehicleKind::Hdv => "hdv",
        VehicleKind::Cav => "cav",
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "—".to_string(),
    }
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// The followers ordered worst first: the smallest gap, then the smallest TTC, then the
/// largest amplification. A vehicle without a gap (never measured) comes last.
fn worst_first(vehicles: &[VehicleSummary]) -> Vec<&VehicleSummary> {
    let key = |v: Option<f64>, sign: f64| v.map_or(f64::INFINITY, |x| sign * x);
    let mut order: Vec<&VehicleSummary> = vehicles
        .iter()
        .filter(|v| v.kind != VehicleKind::Leader)
        .collect();
    order.sort_by(|a, b| {
        key(a.min_gap_m, 1.0)
            .total_cmp(&key(b.min_gap_m, 1.0))
            .then(key(a.min_ttc_s, 1.0).total_cmp(&key(b.min_ttc_s, 1.0)))
            .then(key(a.amplification, -1.0).total_cmp(&key(b.amplification, -1.0)))
            .then(a.vehicle.cmp(&b.vehicle))
    });
    order
}

/// The table for `summary`; `files` are (what, path) of the outputs written.
pub fn format_table(summary: &Summary, files: &[(&str, &Path)]) -> String {
    let mut t = String::new();
    let s = summary;
    let _ = writeln!(
        t,
        "{} (seed {}): {} steps of {} s, {} s simulated, {}",
        s.scenario, s.seed, s.steps, s.dt_s, s.t_end_s, s.end
    );
    let collided = match s.collisions.first() {
        Some(c) => format!(
            "yes: vehicle {} hit vehicle {} at t = {} s",
            c.follower, c.leader, c.t_s
        ),
        None => yes_no(s.collided).to_string(),
    };
    let min_gap_at = worst_first(&s.vehicles)
        .first()
        .filter(|v| v.min_gap_m.is_some())
        .map(|v| format!(" (vehicle {})", v.vehicle))
        .unwrap_or_default();
    let amplification = s
        .vehicles
        .iter()
        .filter_map(|v| v.amplification.map(|a| (a, v.vehicle)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let rows = [
        ("collided", collided),
        ("min gap", format!("{} m{min_gap_at}", opt(s.min_gap_m, 2))),
        (
            "TET",
            format!("{:.2} s (TTC below {} s)", s.tet_s, s.ttc_threshold_s),
        ),
        ("TIT", format!("{:.2} s²", s.tit_s2)),
        (
            "min TTC",
            match s.min_ttc_s {
                Some(x) => format!("{x:.2} s"),
                None => "— (nobody closed in)".to_string(),
            },
        ),
        (
            "max amplification",
            match amplification {
                Some((a, v)) => format!("{a:.3} at vehicle {v} ({})", s.amplitude_method),
                None => "—".to_string(),
            },
        ),
        (
            "string stable",
            s.string_stable.map_or("—", yes_no).to_string(),
        ),
    ];
    for (name, value) in rows {
        let _ = writeln!(t, "  {name:<18} {value}");
    }
    let worst = worst_first(&s.vehicles);
    if !worst.is_empty() {
        let _ = writeln!(t, "worst vehicles (smallest gap first):");
        let _ = writeln!(
            t,
            "  {:>7}  {:<4}  {:>9}  {:>9}  {:>7}  {:>13}",
            "vehicle", "kind", "min gap m", "min TTC s", "TET s", "amplification"
        );
        for v in worst.iter().take(WORST_SHOWN) {
            let _ = writeln!(
                t,
                "  {:>7}  {:<4}  {:>9}  {:>9}  {:>7.2}  {:>13}",
                v.vehicle,
                kind(v.kind),
                opt(v.min_gap_m, 2),
                opt(v.min_ttc_s, 2),
                v.tet_s,
                opt(v.amplification, 3)
            );
        }
        if worst.len() > WORST_SHOWN {
            let _ = writeln!(t, "  … {} more", worst.len() - WORST_SHOWN);
        }
    }
    if files.is_empty() {
        let _ = writeln!(t, "no files written (--csv, --out, --summary)");
    } else {
        let _ = writeln!(t, "files written:");
        for (what, path) in files {
            let _ = writeln!(t, "  {what:<15} {}", path.display());
        }
    }
    let _ = writeln!(t, "(the whole summary: --json)");
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;
    use stopgo_scenario::format::LoadedScenario;
    use stopgo_scenario::prepare::{Overrides, Prepared};
    use stopgo_sim::observer::Observer;

    /// The summary of a shipped scenario, simulated for `duration_s`.
    fn summary_of(file: &str, text: &str, duration_s: f64) -> Summary {
        let loaded =
            LoadedScenario::from_text(text, file, Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap();
        let overrides = Overrides {
            duration_s: Some(duration_s),
            ..Overrides::default()
        };
        let prepared = Prepared::new(loaded, &overrides).unwrap();
        let mut summary = prepared.summary_observer().unwrap();
        let mut sim = prepared.simulation().unwrap();
        {
            let mut observers: Vec<&mut dyn Observer> = vec![&mut summary];
            sim.run(&mut observers, &AtomicBool::new(false)).unwrap();
        }
        summary.into_summary().unwrap()
    }

    #[test]
    fn the_table_has_the_headline_numbers_the_worst_vehicles_and_the_files() {
        let s = summary_of(
            "ring-sugiyama.json",
            include_str!("../../scenarios/ring-sugiyama.json"),
            120.0,
        );
        let csv = Path::new("ring.csv");
        let table = format_table(&s, &[("trajectory CSV", csv)]);
        assert!(table.lines().count() < 25, "{table}");
        assert!(
            table.starts_with(&format!("{} (seed {})", s.scenario, s.seed)),
            "{table}"
        );
        let line = |name: &str| {
            table
                .lines()
                .find(|l| l.trim_start().starts_with(name))
                .unwrap_or_else(|| panic!("no {name} in {table}"))
                .to_string()
        };
        assert!(line("min gap").contains(&format!("{:.2} m", s.min_gap_m.unwrap())));
        assert!(line("TET").contains(&format!("{:.2} s", s.tet_s)));
        assert!(line("TIT").contains(&format!("{:.2} s²", s.tit_s2)));
        assert!(line("collided").ends_with(yes_no(s.collided)) || s.collided);
        // The largest amplification and its vehicle, found here independently of the table.
        let (a, v) = s
            .vehicles
            .iter()
            .filter_map(|v| v.amplification.map(|a| (a, v.vehicle)))
            .fold((f64::NEG_INFINITY, 0), |m, x| if x.0 > m.0 { x } else { m });
        assert!(
            line("max amplification").contains(&format!("{a:.3} at vehicle {v}")),
            "{table}"
        );
        let stable = s.string_stable.map_or("—", yes_no);
        assert!(line("string stable").ends_with(stable), "{table}");
        // The first worst vehicle has the smallest gap of all followers.
        let smallest = s
            .vehicles
            .iter()
            .filter(|v| v.kind != VehicleKind::Leader)
            .filter_map(|v| v.min_gap_m.map(|g| (g, v.vehicle)))
            .fold((f64::INFINITY, 0), |m, x| if x.0 < m.0 { x } else { m });
        let header = table
            .lines()
            .position(|l| l.contains("min gap m"))
            .expect("worst table");
        let first = table.lines().nth(header + 1).expect("a row");
        assert_eq!(
            first.split_whitespace().next(),
            Some(smallest.1.to_string().as_str()),
            "{table}"
        );
        assert!(first.contains(&format!("{:.2}", smallest.0)), "{table}");
        let rows = table.lines().skip(header + 1).take_while(|l| {
            l.split_whitespace()
                .next()
                .is_some_and(|w| w.parse::<usize>().is_ok())
        });
        assert_eq!(rows.count(), WORST_SHOWN.min(s.vehicles.len()));
        assert!(line("trajectory CSV").ends_with("ring.csv"), "{table}");
    }

    #[test]
    fn a_collision_is_named_in_the_table() {
        let s = summary_of(
            "platoon-brake.json",
            include_str!("../../scenarios/platoon-brake.json"),
            60.0,
        );
        let table = format_table(&s, &[]);
        match s.collisions.first() {
            Some(c) => assert!(table.contains(&format!(
                "vehicle {} hit vehicle {} at t = {} s",
                c.follower, c.leader, c.t_s
            ))),
            None => assert!(table.contains("collided           no"), "{table}"),
        }
        assert!(table.contains("no files written"), "{table}");
    }
}
