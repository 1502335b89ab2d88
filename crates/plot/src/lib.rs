//! stopgo-plot: the pictures stopgo draws, as SVG or PNG bytes.
//!
//! Each kind reads its input into a small struct (checked, and thinned to what a picture can
//! show), then draws it with plotters on an SVG backend; a PNG is that SVG rasterised, its
//! text in the embedded font, so a picture looks the same on every machine. The crate knows
//! the files it reads (trajectory CSV, scenario, sweep CSV, the gain search's JSON) but not
//! the command line: settings come in as plain values, errors go out as [`PlotError`], and
//! writing the bytes to a file is the caller's.
//!
//! The kinds, one file each:
//! - [`trajectory`]: time–space diagram of a trajectory CSV, coloured by speed;
//! - [`heatmap`]: speed, vehicle × time;
//! - [`gain`]: `|T_i(jω)|`, `|T_A|` and their product for a scenario;
//! - [`nstar`]: `n_stable(ω)`, `n_safe(ω)` of several scenarios;
//! - [`optimize`]: n* over the gain grid of a gain search;
//! - [`sweep`]: line charts of a sweep CSV.
//!
//! What they share, one concept a file: [`output`] (canvas, scale, [`Picture`], [`render`]),
//! [`font`], [`colour`], [`axes`], [`legend`], [`ranges`]; and the two inputs several kinds
//! read, [`run_csv`] and [`scenario_analysis`].
//!
//! ```
//! use stopgo_plot::sweep::{SweepChart, SweepOptions, Table};
//! use stopgo_plot::{render, Canvas, Format, DEFAULT_DPI};
//!
//! let table = Table::parse("tau_s,max_amplification\n0.2,1.1\n0.4,1.6\n0.6,2.4\n").unwrap();
//! let options = SweepOptions {
//!     x: "tau_s".into(),
//!     y: "max_amplification".into(),
//!     group: None,
//!     log_x: false,
//!     log_y: false,
//!     title: None,
//!     x_label: None,
//!     y_label: None,
//! };
//! let chart = SweepChart::from_table(&table, "sweep.csv", &options).unwrap();
//! let canvas = Canvas::new(Format::Svg, (600, 400), DEFAULT_DPI, (1000, 650));
//! let svg = render(&chart, &canvas).unwrap();
//! assert!(String::from_utf8(svg).unwrap().starts_with("<svg"));
//! ```

pub mod axes;
pub mod colour;
pub mod error;
pub mod font;
pub mod gain;
pub mod heatmap;
pub mod legend;
pub mod nstar;
pub mod optimize;
pub mod output;
pub mod ranges;
pub mod run_csv;
pub mod scenario_analysis;
pub mod sweep;
pub mod trajectory;

pub use error::{PlotError, ScaleEnd, SweepColumn};
pub use output::{
    render, Canvas, Format, Picture, Scale, DEFAULT_DPI, MAX_DPI, MAX_SIDE_PX, MIN_DPI, MIN_SIDE_PX,
};
