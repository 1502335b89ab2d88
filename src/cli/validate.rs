//! `stopgo validate SCENARIO [--omega W] [--amplitude A] [--json] [--max-error E]`: drives the
//! scenario's leader with `v* + A sin ωt`, simulates long enough for the onset transient to
//! die, measures every vehicle's speed amplitude and phase by the DFT bin over the last whole
//! periods, and prints them beside `|T_i(jω)|`, `arg T_i(jω)` and `Π|T_j|` with the relative
//! errors. The work is in `stopgo_analysis::validate`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use serde_json::Value;
use stopgo_analysis::{
    analyze_vehicles, linearise_population, most_unfavourable_omega, scenario_omegas, validate,
    Validation, ValidationEnd, ValidationSettings,
};

use super::shared::{self, load, CANCEL};
use super::CliError;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo validate scenarios/paper-het-delay-3.json                  # at the most unfavourable ω\n  \
    stopgo validate scenarios/paper-het-delay-3.json --omega 0.2 --amplitude 0.005\n  \
    stopgo validate scenarios/paper-het-delay-3.json --max-error 1e-4 # exit 1 above it\n\n\
    The default ω is the frequency that limits n* (stopgo analyze), or, without a CAV or an \
    amplifying HDV, the grid frequency where the whole platoon's gain Π|T_j| peaks. \
    The run lasts --periods forcing periods (default 40); the last quarter is measured and \
    the quarter before it checks that the transient has died. The scenario's own leader \
    perturbations, disturbances and duration are not used; its dt, method and vehicles are.\n\n\
    Exit status: 0 done, 1 failed (or an error above --max-error), 2 bad input.")]
pub struct ValidateArgs {
    /// Scenario file (JSON, format 1) on an open road.
    #[arg(required_unless_present = "measured", conflicts_with = "measured")]
    pub scenario: Option<PathBuf>,
    /// A measured platoon instead of a scenario: each follower's speed amplification in the
    /// band its leader excites, beside the one its calibrated law (--fit) predicts.
    #[arg(long, value_name = "DATA", requires = "fit")]
    pub measured: Option<PathBuf>,
    /// The calibration of the measured followers (`stopgo calibrate --out`).
    #[arg(long, value_name = "FIT.json", requires = "measured")]
    pub fit: Option<PathBuf>,
    /// With --measured: the band, Hz (default: an octave either side of the leader's peak).
    #[arg(long, value_name = "LO:HI", requires = "measured")]
    pub band: Option<String>,
    /// Forcing frequency in rad/s (default: the most unfavourable one, see below).
    #[arg(long, value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub omega: Option<f64>,
    /// Leader's speed amplitude A in m/s.
    #[arg(
        long,
        value_name = "M_PER_S",
        default_value_t = 0.01,
        allow_negative_numbers = true
    )]
    pub amplitude: f64,
    /// Forcing periods to simulate (at least 8); the last quarter is measured.
    #[arg(long, value_name = "N", default_value_t = ValidationSettings::DEFAULT_PERIODS, value_parser = super::flags::count_u32, allow_negative_numbers = true)]
    pub periods: u32,
    /// Exit with status 1 when any amplitude relative error (ratio or cumulative) exceeds E,
    /// or when a vehicle could not be measured.
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    pub max_error: Option<f64>,
    /// Print JSON to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Seed for every sampled parameter (overrides the scenario's).
    #[arg(long, value_name = "N", value_parser = super::flags::whole_u64, allow_negative_numbers = true)]
    pub seed: Option<u64>,
}

pub fn run(args: ValidateArgs) -> Result<(), CliError> {
    if let Some(e) = args.max_error {
        if !(e.is_finite() && e >= 0.0) {
            return Err(CliError::BadInput(format!(
                "--max-error must be a number ≥ 0, got {e}"
            )));
        }
    }
    if let (Some(data), Some(fit)) = (&args.measured, &args.fit) {
        return super::calibrate::validate_measured(data, fit, args.band.as_deref(), args.json);
    }
    let Some(scenario) = &args.scenario else {
        return Err(CliError::BadInput(
            "a SCENARIO or --measured DATA is needed".into(),
        ));
    };
    let prepared = load(scenario, args.seed)?;
    let loaded = &prepared.loaded;
    let pop = &prepared.population;
    let (omega, why) = match args.omega {
        Some(w) => (w, "given"),
        None => {
            let vehicles = linearise_population(loaded, pop)?;
            let omegas = scenario_omegas(loaded)?;
            let a = analyze_vehicles(loaded, &vehicles, &omegas)?;
            let why = if a.omega_limit_rad_s.is_some() {
                "the frequency limiting n*"
            } else {
                "the peak of the platoon's gain Π|T_j| on the grid"
            };
            (most_unfavourable_omega(&a), why)
        }
    };
    let settings = ValidationSettings {
        omega_rad_s: omega,
        amplitude_mps: args.amplitude,
        periods: args.periods,
    };
    let steps = f64::from(args.periods) * std::f64::consts::TAU / omega / loaded.scenario.time.dt_s;
    if steps > 1e6 && omega.is_finite() {
        // Slow forcing on a fine grid: say why it takes a while.
        eprintln!(
            "stopgo validate: ω = {omega} rad/s, {} periods at dt = {} s: {steps:.3e} steps",
            args.periods, loaded.scenario.time.dt_s
        );
    }
    shared::install_interrupt_handler();
    let v = validate(loaded, pop, &settings, &CANCEL)?;
    if CANCEL.load(Ordering::Relaxed) {
        return Err(CliError::Failed("interrupted: no validation".into()));
    }
    let worst = v.max_amplitude_error();
    // A locally unstable vehicle has no steady state to compare: never a pass.
    let verdict = args.max_error.map(|e| {
        (
            e,
            v.locally_unstable.is_empty() && worst.is_some_and(|w| w <= e),
        )
    });
    let text = if args.json {
        let mut doc = serde_json::to_value(&v)?;
        if let Value::Object(map) = &mut doc {
            map.insert("omega_choice".into(), Value::from(why));
            map.insert(
                "max_amplitude_rel_error".into(),
                serde_json::to_value(worst)?,
            );
            if let Some((e, passed)) = verdict {
                map.insert("max_error".into(), Value::from(e));
                map.insert("passed".into(), Value::from(passed));
            }
        }
        serde_json::to_string_pretty(&doc)? + "\n"
    } else {
        table(&v, why, verdict)
    };
    shared::write_stdout(&text)?;
    match verdict {
        Some((e, false)) => Err(CliError::Failed(match worst {
            _ if !v.locally_unstable.is_empty() => format!(
                "vehicle(s) {:?} locally unstable: no steady state, --max-error {e:e} not met",
                v.locally_unstable
            ),
            Some(w) => {
                format!("largest amplitude relative error {w:.3e} is above --max-error {e:e}")
            }
            None => format!(
                "some vehicle could not be measured (see the table): --max-error {e:e} not met"
            ),
        })),
        _ => Ok(()),
    }
}

fn kind_name(kind: stopgo_freq::VehicleKind) -> &'static str {
    match kind {
        stopgo_freq::VehicleKind::Hdv => "hdv",
        stopgo_freq::VehicleKind::Cav => "cav",
    }
}

fn sci(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), |x| format!("{x:+.2e}"))
}

fn fix(x: Option<f64>, d: usize) -> String {
    x.map_or_else(|| "—".into(), |x| format!("{x:.d$}"))
}

/// The vehicle where `f` is largest in magnitude.
fn argmax(
    v: &Validation,
    f: impl Fn(&stopgo_analysis::VehicleValidation) -> Option<f64>,
) -> Option<usize> {
    v.vehicles
        .iter()
        .filter_map(|r| f(r).map(|x| (r.vehicle, x.abs())))
        .fold(None, |b: Option<(usize, f64)>, (i, x)| match b {
            Some((_, y)) if y >= x => b,
            _ => Some((i, x)),
        })
        .map(|(i, _)| i)
}

fn table(v: &Validation, why: &str, verdict: Option<(f64, bool)>) -> String {
    let mut s = String::new();
    let period = std::f64::consts::TAU / v.omega_rad_s;
    let _ = writeln!(
        s,
        "{}: leader v* + A sin ωt, A = {} m/s, ω = {:.6} rad/s (period {:.3} s; {why})",
        v.scenario, v.amplitude_mps, v.omega_rad_s, period
    );
    let _ = writeln!(
        s,
        "time domain: {}, dt = {} s, {} periods = {:.1} s; amplitude and phase from the DFT bin at ω over [{:.1}, {:.1}) s ({:.0} periods, {} samples)",
        v.method, v.dt_s, v.periods, v.duration_s, v.window_start_s, v.window_end_s, v.window_periods, v.samples
    );
    let _ = writeln!(
        s,
        "leader: measured amplitude {} m/s",
        fix(v.leader_amplitude_mps, 9)
    );
    let _ = writeln!(s);
    // Three groups of three columns; each group is 37, 32 and 37 characters wide.
    let _ = writeln!(
        s,
        "{:14}{:^37}  {:^32}  {:^37}",
        "",
        "speed amplitude ratio A_i / A_(i-1)",
        "phase of v_i after v_(i-1), rad",
        "cumulative ratio A_i / A_0"
    );
    let _ = writeln!(
        s,
        "{:14}{}  {}  {}",
        "",
        "─".repeat(37),
        "─".repeat(32),
        "─".repeat(37)
    );
    let _ = writeln!(
        s,
        "{:>7} {:<4}  {:>12} {:>12} {:>11}  {:>10} {:>10} {:>10}  {:>12} {:>12} {:>11}",
        "vehicle",
        "kind",
        "measured",
        "|T_i(jω)|",
        "rel. error",
        "measured",
        "arg T_i",
        "error",
        "measured",
        "Π |T_j|",
        "rel. error"
    );
    for r in &v.vehicles {
        let kind = kind_name(r.kind);
        let _ = writeln!(
            s,
            "{:>7} {:<4}  {:>12} {:>12.9} {:>11}  {:>10} {:>10.6} {:>10}  {:>12} {:>12.9} {:>11}",
            r.vehicle,
            kind,
            fix(r.ratio, 9),
            r.abs_t,
            sci(r.ratio_rel_error),
            fix(r.phase_rad, 6),
            r.arg_t_rad,
            sci(r.phase_error_rad),
            fix(r.cumulative, 9),
            r.cumulative_predicted,
            sci(r.cumulative_rel_error)
        );
    }
    let _ = writeln!(s, "\n{:14}{:^37}", "", "spacing amplitude x_(i-1) − x_i, m");
    let _ = writeln!(s, "{:14}{}", "", "─".repeat(37));
    let _ = writeln!(
        s,
        "{:>7} {:<4}  {:>12} {:>12} {:>11}",
        "vehicle", "kind", "measured", "predicted", "rel. error"
    );
    for r in &v.vehicles {
        let _ = writeln!(
            s,
            "{:>7} {:<4}  {:>12} {:>12.9} {:>11}",
            r.vehicle,
            kind_name(r.kind),
            fix(r.spacing_amplitude_m, 9),
            r.spacing_predicted_m,
            sci(r.spacing_rel_error)
        );
    }
    let _ = writeln!(
        s,
        "predicted: (A/ω) |Π_(j<i) T_j| |1 − T_i| (docs/model.md §5b); largest |relative error| {}{}",
        v.max_spacing_rel_error
            .map_or_else(|| "—".into(), |x| format!("{x:.2e}")),
        argmax(v, |r| r.spacing_rel_error).map_or_else(String::new, |i| format!(" (vehicle {i})"))
    );
    let _ = writeln!(s);
    let at = |i: Option<usize>| i.map_or_else(String::new, |i| format!(" (vehicle {i})"));
    let e = |x: Option<f64>| x.map_or_else(|| "—".into(), |x| format!("{x:.2e}"));
    let _ = writeln!(
        s,
        "largest |relative error|: ratio {}{}, cumulative {}{}; largest |phase error| {} rad{}",
        e(v.max_abs_ratio_rel_error),
        at(argmax(v, |r| r.ratio_rel_error)),
        e(v.max_abs_cumulative_rel_error),
        at(argmax(v, |r| r.cumulative_rel_error)),
        e(v.max_abs_phase_error_rad),
        at(argmax(v, |r| r.phase_error_rad)),
    );
    match v.settling_rel_change {
        _ if !v.locally_unstable.is_empty() => {
            let _ = writeln!(
                s,
                "NOT SETTLED: vehicle(s) {:?} locally unstable (own loop, docs/model.md §5b; see `stopgo analyze`): \
                 their transient grows without bound, so no amplitude here is a steady state and |T| predicts nothing",
                v.locally_unstable
            );
        }
        Some(c) => {
            // What is left of the onset transient (and the rounding floor of positions ~1e4 m)
            // only matters if it is not small next to the errors it would blur.
            let negligible = c < 1e-9 || v.max_amplitude_error().is_some_and(|e| c < 0.1 * e);
            let _ = writeln!(
                s,
                "settling: amplitudes differ by at most {c:.2e} (relative) from the {:.0} periods before the window{}",
                v.window_periods,
                if negligible {
                    ": the transient is gone"
                } else {
                    ": comparable to the errors (transient left, or A too small for the rounding of positions); try more --periods or a larger --amplitude"
                }
            );
        }
        None => {
            let _ = writeln!(s, "settling: not measured (the run ended early)");
        }
    }
    let _ = writeln!(
        s,
        "linearity: the theory predicts at most {:.4} m/s (A = {} m/s); nonlinear errors grow as A², halve A to see them fall 4×",
        v.predicted_max_amplitude_mps, v.amplitude_mps
    );
    if let ValidationEnd::Collision {
        t_s,
        follower,
        leader,
    } = v.end
    {
        let _ = writeln!(
            s,
            "COLLISION at t = {t_s:.2} s: vehicle {follower} hit vehicle {leader}; the wave outgrew the linear regime (— : not measured). Try a smaller --amplitude."
        );
    }
    if let Some((limit, passed)) = verdict {
        let worst = v.max_amplitude_error();
        let _ = writeln!(
            s,
            "--max-error {limit:e}: {} (largest amplitude error {})",
            if passed { "PASS" } else { "FAIL" },
            e(worst)
        );
    }
    // Centred group titles leave trailing blanks.
    s.lines().map(str::trim_end).collect::<Vec<_>>().join("\n") + "\n"
}
