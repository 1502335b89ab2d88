//! `stopgo plot KIND INPUT --out FILE.svg|FILE.png` (docs/format.md §4): one sub-command per kind
//! of picture. SVG or PNG by the name's extension (any other is refused). The pictures are in
//! `stopgo_plot`; this module maps arguments to their options and writes the file. A new
//! picture is a variant of [`PlotKind`], its arguments and one arm in [`draw`].

use std::path::PathBuf;

use clap::{Args, Subcommand};

use stopgo_plot::gain::{GainPlot, Labels};
use stopgo_plot::heatmap::{HeatmapOptions, SpeedHeatmap};
use stopgo_plot::nstar::NstarFigure;
use stopgo_plot::optimize::GainHeatmaps;
use stopgo_plot::run_csv::TimeWindow;
use stopgo_plot::sweep::{SweepChart, SweepOptions};
use stopgo_plot::trajectory::{TrajectoryDiagram, TrajectoryOptions};
use stopgo_plot::{Format, DEFAULT_DPI};

use super::shared::PictureFile;
use super::CliError;

#[derive(Debug, Args)]
#[command(arg_required_else_help = true)]
pub struct PlotArgs {
    #[command(subcommand)]
    pub kind: PlotKind,
}

#[derive(Debug, Subcommand)]
pub enum PlotKind {
    /// Time–space diagram of a trajectory CSV: position against time, each vehicle a line
    /// coloured by speed (on a ring, positions wrap modulo the ring length).
    Trajectory(TrajectoryArgs),
    /// Speed heatmap of a trajectory CSV: vehicle against time.
    Heatmap(HeatmapArgs),
    /// Frequency response of a scenario: |T_i(jω)| per HDV, |T_A|, their product, ω_c.
    Gain(GainArgs),
    /// n_stable(ω) and n_safe(ω) of one or more scenarios (the paper's Fig. 3).
    Nstar(NstarArgs),
    /// n* over the gain grid of `stopgo optimize --json` (the paper's Fig. 2).
    Optimize(OptimizeArgs),
    /// Line chart of a sweep CSV: one column against another, one line per group.
    Sweep(SweepArgs),
}

/// Where the picture goes.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Output picture, in the format of its extension (any case): .svg or .png; any other
    /// name is refused.
    #[arg(long, short, value_name = "FILE.svg|.png")]
    pub out: PathBuf,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Title (default: the kind of picture, and the scenario's name where the input has one).
    #[arg(long)]
    pub title: Option<String>,
    /// Width in pixels at 100 dpi. Text and lines grow with the picture (by the smaller of
    /// its width and height ratios to the default size).
    #[arg(long, value_name = "PX", value_parser = super::flags::count_u32, allow_negative_numbers = true)]
    pub width: Option<u32>,
    /// Height in pixels at 100 dpi.
    #[arg(long, value_name = "PX", value_parser = super::flags::count_u32, allow_negative_numbers = true)]
    pub height: Option<u32>,
    /// Resolution: the picture is --width × --height at 100 dpi, so --dpi 300 gives a PNG
    /// three times as many pixels wide and high, the same picture. An SVG's size (its width,
    /// height, text and line widths in px) grows alike.
    #[arg(long, value_name = "DPI", default_value_t = DEFAULT_DPI, value_parser = super::flags::count_u32, allow_negative_numbers = true)]
    pub dpi: u32,
}

impl OutputArgs {
    fn spec(&self, default: (u32, u32)) -> Result<PictureFile, CliError> {
        PictureFile::scaled(
            "--out",
            self.out.clone(),
            self.force,
            (
                self.width.unwrap_or(default.0),
                self.height.unwrap_or(default.1),
            ),
            self.dpi,
            default,
        )
    }
}

/// Axis labels instead of the picture's own.
#[derive(Debug, Args)]
pub struct AxisLabelArgs {
    /// Label of the x axis (default: the quantity and its unit).
    #[arg(long, value_name = "TEXT")]
    pub xlabel: Option<String>,
    /// Label of the y axis (default: the quantity and its unit; for sweep columns see
    /// docs/pictures.md).
    #[arg(long, value_name = "TEXT")]
    pub ylabel: Option<String>,
}

impl AxisLabelArgs {
    fn with_title(&self, title: &Option<String>) -> Labels {
        Labels {
            title: title.clone(),
            x: self.xlabel.clone(),
            y: self.ylabel.clone(),
        }
    }
}

/// Which part of a run and which colour scale.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Draw from this time on, in seconds.
    #[arg(long, value_name = "S", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// Draw up to this time, in seconds.
    #[arg(long, value_name = "S", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Speed at the bottom of the colour scale, m/s (default: the slowest in the window).
    #[arg(long, value_name = "M_PER_S", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub speed_min: Option<f64>,
    /// Speed at the top of the colour scale, m/s (default: the fastest in the window).
    #[arg(long, value_name = "M_PER_S", value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub speed_max: Option<f64>,
    /// Colour levels of the speed scale.
    #[arg(long, value_name = "N", default_value_t = 12, value_parser = clap::value_parser!(u16).range(2..=256), allow_negative_numbers = true)]
    pub levels: u16,
}

#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// Trajectory CSV (docs/format.md §5; needs t, vehicle, x, v; kind and spacing are used if
    /// present).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub labels: AxisLabelArgs,
    #[command(flatten)]
    pub run: RunArgs,
    /// Ring length in metres (default: from vehicle 0's spacing when the file is a ring).
    #[arg(long, value_name = "M", value_parser = super::flags::length_m, allow_negative_numbers = true)]
    pub ring_length: Option<f64>,
    /// Draw positions as they are, without wrapping them on a ring.
    #[arg(long, conflicts_with = "ring_length")]
    pub no_wrap: bool,
    /// Most vehicle lines drawn (every k-th vehicle beyond it; CAVs always).
    #[arg(long, value_name = "N", default_value_t = 100, value_parser = super::flags::count_usize, allow_negative_numbers = true)]
    pub max_vehicles: usize,
}

#[derive(Debug, Args)]
pub struct HeatmapArgs {
    /// Trajectory CSV (docs/format.md §5; needs t, vehicle, x, v).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub labels: AxisLabelArgs,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, Args)]
pub struct GainArgs {
    /// Scenario file (docs/format.md §3); the frequencies are its `analysis.omega_rad_s`.
    pub scenario: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub labels: AxisLabelArgs,
}

#[derive(Debug, Args)]
pub struct NstarArgs {
    /// Scenario files (docs/format.md §3), each with a CAV; the legend uses their names.
    #[arg(required = true, num_args = 1..)]
    pub scenarios: Vec<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub labels: AxisLabelArgs,
}

#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Output of `stopgo optimize --json`.
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Sweep CSV (output of `stopgo sweep`).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub labels: AxisLabelArgs,
    /// Column on the x axis: its whole name, or the end of an axis pointer (`tau_s`).
    #[arg(long, value_name = "COL")]
    pub x: String,
    /// Column on the y axis (`true`/`false` count as 1/0; a row with an empty cell is a cross
    /// on the bottom edge, and the line breaks there).
    #[arg(long, value_name = "COL")]
    pub y: String,
    /// One line per value of this column.
    #[arg(long, value_name = "COL")]
    pub group: Option<String>,
    /// Logarithmic x axis (rows with x ≤ 0 are skipped).
    #[arg(long)]
    pub log_x: bool,
    /// Logarithmic y axis (rows with y ≤ 0 are skipped).
    #[arg(long)]
    pub log_y: bool,
}

/// Plot width left of the colour bar and margins, px of the drawing.
fn plot_width_px(spec: &PictureFile) -> usize {
    let s = spec.canvas.scale;
    spec.canvas
        .canvas_px()
        .0
        .saturating_sub(s.px(230.0))
        .max(50) as usize
}

/// Pixels per time sample: two in a PNG; three in an SVG, where every sample is text in the
/// file and a line that changes colour is a new element.
fn px_per_sample(spec: &PictureFile) -> usize {
    match spec.canvas.format {
        Format::Png => 2,
        Format::Svg => 3,
    }
}

fn plot_height_px(spec: &PictureFile) -> usize {
    let s = spec.canvas.scale;
    spec.canvas
        .canvas_px()
        .1
        .saturating_sub(s.px(120.0))
        .max(50) as usize
}

pub fn run(args: PlotArgs) -> Result<(), CliError> {
    draw(args.kind)
}

fn draw(kind: PlotKind) -> Result<(), CliError> {
    match kind {
        PlotKind::Trajectory(a) => {
            let spec = a.output.spec((1100, 650))?;
            let options = TrajectoryOptions {
                ring_length_m: a.ring_length,
                no_wrap: a.no_wrap,
                window: TimeWindow::new(a.run.from, a.run.to)?,
                max_vehicles: a.max_vehicles,
                time_samples: plot_width_px(&spec) / px_per_sample(&spec),
                speed_min_mps: a.run.speed_min,
                speed_max_mps: a.run.speed_max,
                levels: usize::from(a.run.levels),
                title: a.output.title.clone(),
                x_label: a.labels.xlabel.clone(),
                y_label: a.labels.ylabel.clone(),
            };
            let picture = TrajectoryDiagram::from_file(&a.input, &options)?;
            spec.save(&picture)
        }
        PlotKind::Heatmap(a) => {
            let spec = a.output.spec((1100, 650))?;
            let options = HeatmapOptions {
                window: TimeWindow::new(a.run.from, a.run.to)?,
                time_bins: plot_width_px(&spec) / px_per_sample(&spec),
                max_rows: plot_height_px(&spec) / 2,
                speed_min_mps: a.run.speed_min,
                speed_max_mps: a.run.speed_max,
                levels: usize::from(a.run.levels),
                title: a.output.title.clone(),
                x_label: a.labels.xlabel.clone(),
                y_label: a.labels.ylabel.clone(),
            };
            let picture = SpeedHeatmap::from_file(&a.input, &options)?;
            spec.save(&picture)
        }
        PlotKind::Gain(a) => {
            let spec = a.output.spec((1000, 650))?;
            let picture = GainPlot::from_file(&a.scenario, &a.labels.with_title(&a.output.title))?;
            spec.save(&picture)
        }
        PlotKind::Nstar(a) => {
            let spec = a.output.spec((1000, 650))?;
            let picture =
                NstarFigure::from_files(&a.scenarios, &a.labels.with_title(&a.output.title))?;
            spec.save(&picture)
        }
        PlotKind::Optimize(a) => {
            let spec = a.output.spec((1500, 540))?;
            let picture = GainHeatmaps::from_file(&a.input, a.output.title.clone())?;
            spec.save(&picture)
        }
        PlotKind::Sweep(a) => {
            let spec = a.output.spec((1000, 650))?;
            let options = SweepOptions {
                x: a.x,
                y: a.y,
                group: a.group,
                log_x: a.log_x,
                log_y: a.log_y,
                title: a.output.title.clone(),
                x_label: a.labels.xlabel,
                y_label: a.labels.ylabel,
            };
            let picture = SweepChart::from_file(&a.input, &options)?;
            if picture.skipped_rows > 0 {
                eprintln!(
                    "stopgo plot: {} rows without a point (an empty cell in --x or --y, or ≤ 0 on a log axis); those with an x are crosses on the bottom edge",
                    picture.skipped_rows
                );
            }
            spec.save(&picture)
        }
    }
}
