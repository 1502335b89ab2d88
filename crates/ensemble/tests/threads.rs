//! The ensemble is the same for any thread count, and its rows are the single runs'.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_ensemble::{analyze_seeds, run_ensemble, EnsembleError, EnsembleOptions, SeedRange};
use stopgo_scenario::{LoadedScenario, Overrides, Prepared};

/// A CAV and six sampled drivers behind a strong sine, 120 s.
const TEXT: &str = r#"{"format": 1, "name": "threads", "equilibrium_speed_mps": 20.1168,
  "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 1.0, "omega_rad_s": 0.22}]},
  "vehicles": [
    {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
    {"type": "hdv", "count": 6, "model": {"type": "fvdm",
     "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}},
     "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}},
     "tau_s": {"c_over_alpha": 0.04}, "spacing_m": {"normal": {"mean": 30.125, "sd": 3.0}}}}],
  "time": {"dt_s": 0.1, "duration_s": 120}}"#;

fn loaded() -> LoadedScenario {
    LoadedScenario::from_text(TEXT, "threads.json", Path::new(".")).unwrap()
}

#[test]
fn one_and_two_threads_give_the_same_bytes() {
    let seeds: SeedRange = "0:24".parse().unwrap();
    let json = |threads| {
        let options = EnsembleOptions {
            threads: Some(threads),
            ..EnsembleOptions::default()
        };
        run_ensemble(
            &loaded(),
            seeds,
            &options,
            &AtomicBool::new(false),
            &mut |_, _| {},
        )
        .unwrap()
        .summary
        .to_json_pretty()
        .unwrap()
    };
    let one = json(1);
    assert_eq!(one, json(2));
    let analysis = |threads| {
        let never = AtomicBool::new(false);
        analyze_seeds(
            &loaded(),
            seeds,
            &[0.1, 0.2, 0.3],
            Some(threads),
            &never,
            &mut |_, _| {},
        )
        .unwrap()
        .to_json_pretty()
        .unwrap()
    };
    assert_eq!(analysis(1), analysis(2));
}

#[test]
fn rows_are_the_single_runs_and_progress_counts_in_order() {
    let seeds: SeedRange = "5:13".parse().unwrap();
    let mut told = Vec::new();
    let never = AtomicBool::new(false);
    let options = EnsembleOptions::default();
    let run = run_ensemble(&loaded(), seeds, &options, &never, &mut |d, t| {
        told.push((d, t))
    })
    .unwrap();
    assert_eq!(told, (1..=8).map(|d| (d, 8)).collect::<Vec<_>>());
    for row in &run.summary.runs {
        let o = Overrides {
            seed: Some(row.seed),
            ..Overrides::default()
        };
        let p = Prepared::new(loaded(), &o).unwrap();
        let mut summary = p.summary_observer().unwrap();
        p.simulation()
            .unwrap()
            .run(&mut [&mut summary], &never)
            .unwrap();
        let s = summary.into_summary().unwrap();
        assert_eq!(
            (
                row.collided,
                row.min_gap_m,
                row.tet_s,
                row.max_amplification
            ),
            (s.collided, s.min_gap_m, s.tet_s, s.max_amplification),
            "seed {}",
            row.seed
        );
    }
    let k = run.summary.runs.iter().filter(|r| r.collided).count();
    assert_eq!(run.summary.collided_runs, k);
}

#[test]
fn a_set_cancel_flag_is_an_interruption() {
    let seeds: SeedRange = "0:4".parse().unwrap();
    let cancel = AtomicBool::new(true);
    let e = run_ensemble(
        &loaded(),
        seeds,
        &EnsembleOptions::default(),
        &cancel,
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(matches!(
        e,
        EnsembleError::Interrupted { done: 0, total: 4 }
    ));
    assert!(!e.is_bad_input());
}
