//! `stopgo plot`: the pictures. Each kind reads its input into a small struct (checked, and
//! thinned to what a picture can show), then draws it with plotters on an SVG or PNG backend.
//!
//! - [`trajectory`]: time–space diagram of a trajectory CSV, coloured by speed;
//! - [`heatmap`]: speed, vehicle × time;
//! - [`gain`]: `|T_i(jω)|`, `|T_A|` and their product for a scenario;
//! - [`nstar`]: `n_stable(ω)`, `n_safe(ω)` of several scenarios (the paper's Fig. 3);
//! - [`optimize`]: n* over the gain grid of `stopgo optimize --json` (the paper's Fig. 2);
//! - [`sweep`]: line charts of a sweep CSV.

pub mod common;
pub mod gain;
pub mod heatmap;
pub mod nstar;
pub mod optimize;
pub mod run_csv;
pub mod scenario_analysis;
pub mod sweep;
pub mod trajectory;
