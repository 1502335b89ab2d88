//! stopgo-calibrate: car-following models fitted to measured trajectories, one per following
//! vehicle.
//!
//! Each follower is simulated from its measured initial gap and speed, driven by its measured
//! leader ([`follower`]), with the model's own code (stopgo-model) on stopgo's integrator
//! (stopgo-dde), a reaction delay anywhere between samples included. The fit minimises the
//! spacing NRMSE (or speed, or both: [`Objective`]) over the model's free parameters
//! ([`Space`]) by several seeded differential-evolution searches and a Nelder–Mead polish
//! ([`fit`]), then reports a 95 % interval per parameter and which parameters the data do not
//! pin ([`interval`]). Records come from stopgo's trajectory files ([`input`]) or from the
//! measured layouts of [`layouts`]; [`report`] turns the fits into JSON, a table or a
//! scenario. The result depends on the seed only, not on the number of threads.
//!
//! ```
//! use stopgo_calibrate::{fit_follower, FitSettings, FollowerRecord, ModelKind, Space};
//! use stopgo_calibrate::follower::simulated_track;
//!
//! // A leader that slows from 15 to 12 m/s and back; its follower is a linear driver.
//! let (dt, n) = (0.1, 600);
//! let v: Vec<f64> = (0..n).map(|k| 13.5 + 1.5 * (0.1 * k as f64 * dt).cos()).collect();
//! let mut x = vec![40.0];
//! for k in 1..n { x.push(x[k - 1] + 0.5 * (v[k - 1] + v[k]) * dt); }
//! let mut record = FollowerRecord {
//!     source: "doc".into(), vehicle: "1".into(), leader: "0".into(),
//!     t0_s: 0.0, dt_s: dt, leader_x_m: x, leader_v_mps: v.clone(), leader_length_m: 5.0,
//!     spacing_m: vec![30.25; n], speed_mps: vec![15.0; n],
//! };
//! let truth = [0.1, 0.0, 0.5, 1.2, 12.25, 0.4]; // k1, k2, k3, λ2, λ3, τ
//! let driver = ModelKind::Linear.driver(&truth, 5.0);
//! let (spacing, speed) = simulated_track(&driver, &record, 1).unwrap();
//! (record.spacing_m, record.speed_mps) = (spacing, speed);
//!
//! let space = Space::new(ModelKind::Linear, &[], &[])?;
//! let mut settings = FitSettings::new(space);
//! settings.starts = 1;
//! let fit = fit_follower(&record, &settings, 0);
//! assert!(fit.errors.spacing_rmse_m < 1e-3);
//! assert!((fit.value("lambda2_s").unwrap() - 1.2).abs() < 1e-2);
//! # Ok::<(), stopgo_calibrate::CalibrateError>(())
//! ```

pub mod data_file;
pub mod differential_evolution;
pub mod error;
pub mod fit;
pub mod follower;
pub mod input;
pub mod interval;
pub mod layouts;
pub mod measured_string_stability;
pub mod model_params;
pub mod nelder_mead;
pub mod objective;
pub mod record;
pub mod report;
pub mod space;

pub use data_file::{read_records, ReadOptions};
pub use error::CalibrateError;
pub use fit::{fit_all, fit_follower, test_errors, FitSettings, FollowerFit};
pub use layouts::Layout;
pub use model_params::{Driver, ModelKind, ParamDef};
pub use objective::{Errors, Objective};
pub use record::FollowerRecord;
pub use report::Calibration;
pub use space::{parse_bounds, parse_fix, Space};
