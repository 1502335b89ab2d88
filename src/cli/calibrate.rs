//! `stopgo calibrate DATA... --model MODEL`: one car-following model fitted per following
//! vehicle of measured (or simulated) trajectories. The work is in `stopgo_calibrate`.

use std::path::PathBuf;

use stopgo_calibrate::input::{parse_columns, ColumnMap, TrajectoryOptions};
use stopgo_calibrate::{
    fit_all, parse_bounds, parse_fix, read_records, test_errors, CalibrateError, Calibration,
    FitSettings, FollowerRecord, Layout, ModelKind, Objective, ReadOptions, Space,
};

use super::CliError;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo calibrate run.csv --model idm                       # stopgo's own trajectory CSV\n  \
    stopgo calibrate platoon.csv --model linear --halves --json  # fit the first half, test the second\n  \
    stopgo calibrate pairs/*.csv --model idm --feet --test other/*.csv\n  \
    stopgo calibrate ring.csv --model fvdm --ring-length-m 260.4 --emit-scenario ring-drivers.json\n  \
    stopgo calibrate run.csv --model idm --fix delta=4 --bounds tau_s=0:1.5 --seed 7\n\n\
    Each follower is simulated from its measured initial gap and speed, driven by its measured \
    leader (speed linear between samples, position its integral through every measured point), \
    with the model's own reaction delay anywhere between samples. The fit minimises the spacing \
    NRMSE sqrt(mean((s_sim - s_obs)^2)) / sqrt(mean(s_obs^2)) unless --objective says otherwise, \
    by --starts seeded differential-evolution searches (best/1/bin, 15 members per free \
    parameter) and a Nelder-Mead polish, then gives a 95 % interval per parameter (first-order \
    block bootstrap over 20 s blocks) and names the parameters the data do not pin.\n\n\
    Layouts (detected from the header, or --layout): stopgo's trajectory CSV (or --columns; SUMO \
    FCD by .xml); a wide platoon table t,v1..vN,s2..sN (net gaps); pair files t,x_follower,\
    v_follower,x_leader,v_leader,leader_length; a ring table t,x1,v1,s1,... (vehicle 1 follows \
    the last). --feet converts lengths and speeds from feet.\n\n\
    Models and parameters (defaults of the search range; held ones in brackets):\n  \
    idm         v0_mps 5:45, time_headway_s 0.1:4, a_mps2 0.1:5, b_mps2 0.1:6, s0_m 0.1:10, [delta 4], tau_s 0:2\n  \
    fvdm        alpha_per_s 0.01:2, beta_per_s 0:2, tau_s 0:2, v_max_mps 1:40, h_c_m 1:60, [c_per_m 0.086], [offset 0.913]\n  \
    ovm         alpha_per_s 0.01:2, tau_s 0:2, v_max_mps 1:40, h_c_m 1:60, [c_per_m 0.086], [offset 0.913]\n  \
    linear      a = k1 (s - lambda2 v - lambda3) - k2 v + k3 dv, all inputs tau late: k1 0:1, [k2 0], k3 0:2, lambda2_s 0:4, lambda3_m 0:30, tau_s 0:2\n  \
    cav-linear  the same law with current own sensors and predecessor data comm_delay_s 0:2 old\n\
    A held parameter is freed by --bounds; --fix holds any.\n\n\
    Deterministic for a given --seed on any --threads.\n\n\
    Exit status: 0 done, 1 failed, 2 bad input (a file, line or flag named).")]
pub struct CalibrateArgs {
    /// Data files (every following vehicle of each is fitted).
    #[arg(required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// The model: idm, fvdm, ovm, linear or cav-linear.
    #[arg(long, value_name = "MODEL")]
    pub model: String,
    /// What is compared: spacing (default), speed, or mixed (the sum of both NRMSEs).
    #[arg(long, value_name = "spacing|speed|mixed", default_value = "spacing")]
    pub objective: String,
    /// Hold a parameter at a value (scenario field name), repeatable.
    #[arg(long, value_name = "NAME=VALUE", allow_negative_numbers = true)]
    pub fix: Vec<String>,
    /// Search a parameter in LO:HI (scenario field name), repeatable.
    #[arg(long, value_name = "NAME=LO:HI", allow_negative_numbers = true)]
    pub bounds: Vec<String>,
    /// Other records of the same vehicles (matched by vehicle name): out-of-sample errors.
    #[arg(long, value_name = "DATA", num_args = 1..)]
    pub test: Vec<PathBuf>,
    /// Fit the first half of every record and test on the second half.
    #[arg(long)]
    pub halves: bool,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write the JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the calibrated drivers as a scenario (each driver its own parameters).
    #[arg(long, value_name = "FILE")]
    pub emit_scenario: Option<PathBuf>,
    /// With --emit-scenario: the fitted population's distribution instead of each driver.
    #[arg(long)]
    pub population: bool,
    /// Seed of the searches.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = super::flags::whole_u64)]
    pub seed: u64,
    /// Worker threads (default: one per core); the result is the same for any number.
    #[arg(long, value_name = "N", value_parser = super::flags::count_usize)]
    pub threads: Option<usize>,
    /// Independent global searches per follower.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = super::flags::count_usize)]
    pub starts: usize,
    /// Integration steps per sample.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = super::flags::count_usize)]
    pub substeps: usize,
    /// Largest number of generations of each search.
    #[arg(long, value_name = "N", default_value_t = 1000, value_parser = super::flags::count_usize)]
    pub max_generations: usize,
    /// The data's layout (default: detected from the header).
    #[arg(long, value_name = "trajectory|wide-platoon|pairs|ring")]
    pub layout: Option<String>,
    /// Lengths in feet and speeds in ft/s (converted to SI).
    #[arg(long)]
    pub feet: bool,
    /// A ring's circumference, m (where unwrapped positions cross the ring's seam).
    #[arg(long, value_name = "M", value_parser = super::flags::length_m)]
    pub ring_length_m: Option<f64>,
    /// Trajectory CSV columns with other names, as ROLE=COLUMN pairs (as `stopgo metrics`).
    #[arg(long, value_name = "ROLE=COLUMN,...")]
    pub columns: Option<String>,
    /// Length of a vehicle a trajectory file gives none for, m.
    #[arg(long, value_name = "M", value_parser = super::flags::length_m)]
    pub length_m: Option<f64>,
}

fn cli_error(e: CalibrateError) -> CliError {
    if e.is_bad_input() {
        CliError::BadInput(e.to_string())
    } else {
        CliError::Failed(e.to_string())
    }
}

fn read_all(paths: &[PathBuf], options: &ReadOptions) -> Result<Vec<FollowerRecord>, CliError> {
    let mut records = Vec::new();
    for p in paths {
        if p.is_dir() {
            return Err(CliError::BadInput(format!(
                "{}: is a directory, not a data file",
                p.display()
            )));
        }
        records.extend(read_records(p, options).map_err(cli_error)?);
    }
    Ok(records)
}

pub fn run(args: CalibrateArgs) -> Result<(), CliError> {
    let model = ModelKind::parse(&args.model).map_err(cli_error)?;
    let objective = Objective::parse(&args.objective).ok_or_else(|| {
        CliError::BadInput(format!(
            "--objective: unknown objective `{}` (one of {})",
            args.objective,
            Objective::NAMES.join(", ")
        ))
    })?;
    let fixes = args
        .fix
        .iter()
        .map(|f| parse_fix(f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(cli_error)?;
    let bounds = args
        .bounds
        .iter()
        .map(|b| parse_bounds(b))
        .collect::<Result<Vec<_>, _>>()
        .map_err(cli_error)?;
    let space = Space::new(model, &fixes, &bounds).map_err(cli_error)?;
    let layout = match &args.layout {
        Some(name) => Some(Layout::parse(name).ok_or_else(|| {
            CliError::BadInput(format!(
                "--layout: unknown layout `{name}` (one of {})",
                Layout::NAMES.join(", ")
            ))
        })?),
        None => None,
    };
    let columns: Option<ColumnMap> = match &args.columns {
        Some(text) => Some(parse_columns(text).map_err(cli_error)?),
        None => None,
    };
    if args.population && args.emit_scenario.is_none() {
        return Err(CliError::BadInput(
            "--population shapes the scenario of --emit-scenario, which is not given".into(),
        ));
    }
    if args.halves && !args.test.is_empty() {
        return Err(CliError::BadInput(
            "--halves and --test both give the out-of-sample records: use one".into(),
        ));
    }
    let options = ReadOptions {
        layout,
        feet: args.feet,
        ring_length_m: args.ring_length_m,
        trajectory: TrajectoryOptions {
            columns,
            length_m: args.length_m,
        },
    };
    let mut records = read_all(&args.data, &options)?;
    let mut tests: Vec<Option<FollowerRecord>> = vec![None; records.len()];
    if args.halves {
        let mut firsts = Vec::with_capacity(records.len());
        for (r, t) in records.iter().zip(tests.iter_mut()) {
            let (a, b) = r.halves();
            for half in [&a, &b] {
                half.check().map_err(cli_error)?;
            }
            firsts.push(a);
            *t = Some(b);
        }
        records = firsts;
    } else if !args.test.is_empty() {
        let others = read_all(&args.test, &options)?;
        for (r, t) in records.iter().zip(tests.iter_mut()) {
            *t = others.iter().find(|o| o.vehicle == r.vehicle).cloned();
        }
    }
    let mut settings = FitSettings::new(space.clone());
    settings.objective = objective;
    settings.seed = args.seed;
    settings.starts = args.starts;
    settings.substeps = args.substeps;
    settings.de.max_generations = args.max_generations;
    let threads = super::shared::threads(args.threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the worker threads: {e}")))?;
    let fits = pool.install(|| fit_all(&records, &settings));
    let test_results = fits
        .iter()
        .zip(&tests)
        .map(|(f, t)| t.as_ref().map(|t| test_errors(f, &space, t, args.substeps)))
        .collect();
    let calibration = Calibration {
        model,
        objective,
        seed: args.seed,
        fits,
        tests: test_results,
    };
    let json = calibration.to_json();
    let mut text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot write JSON: {e}")))?;
    text.push('\n');
    if let Some(out) = &args.out {
        std::fs::write(out, &text)
            .map_err(|e| CliError::Failed(format!("{}: cannot write: {e}", out.display())))?;
    }
    if let Some(path) = &args.emit_scenario {
        let n = records.len().max(1) as f64;
        let v_star = records
            .iter()
            .map(|r| r.speed_mps.iter().sum::<f64>() / r.len().max(1) as f64)
            .sum::<f64>()
            / n;
        let data_length = records.iter().map(|r| r.leader_length_m).sum::<f64>() / n;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "calibrated".into());
        let scenario = calibration.to_scenario(&name, v_star, 5.0, data_length, args.population);
        let mut s = serde_json::to_string_pretty(&scenario)
            .map_err(|e| CliError::Failed(format!("cannot write JSON: {e}")))?;
        s.push('\n');
        std::fs::write(path, s)
            .map_err(|e| CliError::Failed(format!("{}: cannot write: {e}", path.display())))?;
    }
    if args.json {
        super::shared::write_stdout(&text)
    } else {
        super::shared::write_stdout(&calibration.table())
    }
}

/// `stopgo validate --measured DATA --fit FIT.json [--band LO:HI] [--json]`: each measured
/// follower's speed amplification in the band its leader excites beside the one its
/// calibrated law predicts.
pub fn validate_measured(
    data: &std::path::Path,
    fit: &std::path::Path,
    band: Option<&str>,
    json: bool,
) -> Result<(), CliError> {
    use stopgo_calibrate::measured_string_stability::{amplification, excited_band_hz};
    let band = match band {
        Some(text) => {
            let parsed = text.split_once(':').and_then(|(a, b)| {
                Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?))
            });
            match parsed {
                Some((lo, hi)) if lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi => {
                    Some((lo, hi))
                }
                _ => {
                    return Err(CliError::BadInput(format!(
                        "--band: `{text}` must be LO:HI in Hz with 0 < LO < HI"
                    )))
                }
            }
        }
        None => None,
    };
    let fit_name = fit.display().to_string();
    let text = std::fs::read_to_string(fit)
        .map_err(|e| CliError::BadInput(format!("{fit_name}: cannot open: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::BadInput(format!("{fit_name}: not JSON: {e}")))?;
    let model_name = value["model"].as_str().ok_or_else(|| {
        CliError::BadInput(format!("{fit_name}: no \"model\" (not a calibration)"))
    })?;
    let model = ModelKind::parse(model_name)
        .map_err(|_| CliError::BadInput(format!("{fit_name}: unknown model `{model_name}`")))?;
    let vehicles = value["vehicles"].as_array().ok_or_else(|| {
        CliError::BadInput(format!("{fit_name}: no \"vehicles\" (not a calibration)"))
    })?;
    let records = read_records(data, &ReadOptions::default()).map_err(cli_error)?;
    let mut rows = Vec::new();
    for r in &records {
        let Some(v) = vehicles
            .iter()
            .find(|v| v["vehicle"].as_str() == Some(&r.vehicle))
        else {
            continue;
        };
        let values: Option<Vec<f64>> = model
            .params()
            .iter()
            .map(|p| v["params"][p.name].as_f64())
            .collect();
        let values = values.ok_or_else(|| {
            CliError::BadInput(format!(
                "{fit_name}: vehicle {}: a parameter of {} is missing",
                r.vehicle,
                model.name()
            ))
        })?;
        let driver = model.driver(&values, r.leader_length_m);
        let b = band.unwrap_or_else(|| excited_band_hz(&r.leader_v_mps, r.dt_s, 0.5));
        let Some(a) = amplification(r, &driver, b) else {
            continue;
        };
        rows.push((a, b));
    }
    if rows.is_empty() {
        return Err(CliError::BadInput(format!(
            "{}: no follower matches a vehicle of {fit_name}, or its law has no linearisation",
            data.display()
        )));
    }
    if json {
        let out = serde_json::json!({
            "band_hz": band.map(|(a, b)| vec![a, b]),
            "vehicles": rows.iter().map(|(a, b)| serde_json::json!({
                "vehicle": a.vehicle, "leader": a.leader, "band_hz": [b.0, b.1],
                "measured_amplification": a.measured,
                "predicted_amplification": a.predicted,
                "string_unstable_measured": a.measured > 1.0,
                "string_unstable_predicted": a.predicted > 1.0,
            })).collect::<Vec<_>>(),
        });
        let mut s = serde_json::to_string_pretty(&out)
            .map_err(|e| CliError::Failed(format!("cannot write JSON: {e}")))?;
        s.push('\n');
        super::shared::write_stdout(&s)
    } else {
        let mut s = format!(
            "{:<10} {:<8} {:>16} {:>10} {:>10}  unstable (measured/predicted)\n",
            "vehicle", "leader", "band_hz", "measured", "predicted"
        );
        for (a, b) in &rows {
            s.push_str(&format!(
                "{:<10} {:<8} {:>7.4}-{:<8.4} {:>10.4} {:>10.4}  {}/{}\n",
                a.vehicle,
                a.leader,
                b.0,
                b.1,
                a.measured,
                a.predicted,
                a.measured > 1.0,
                a.predicted > 1.0
            ));
        }
        super::shared::write_stdout(&s)
    }
}
