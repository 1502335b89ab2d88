//! Why a picture could not be made: input the user can fix, or a drawing that failed.

use stopgo_analysis::AnalysisError;
use stopgo_scenario::ScenarioError;
use stopgo_trajectory::TrajectoryError;

/// An end of the speed colour scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleEnd {
    Low,
    High,
}

impl std::fmt::Display for ScaleEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ScaleEnd::Low => "lowest",
            ScaleEnd::High => "highest",
        })
    }
}

/// An axis of a sweep chart, or its grouping, by the column it names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepColumn {
    X,
    Y,
    Group,
}

impl std::fmt::Display for SweepColumn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SweepColumn::X => "x column",
            SweepColumn::Y => "y column",
            SweepColumn::Group => "group column",
        })
    }
}

/// Why a picture could not be made. The settings' variants carry their values, so that a
/// front end can name them as its user wrote them.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input file is not there.
    #[error("{file}: no such file")]
    NoSuchFile { file: String },
    /// The input file is there but cannot be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The input does not hold what the picture draws.
    #[error("{file}: {message}")]
    Input { file: String, message: String },
    /// A trajectory file the reader refuses.
    #[error("{file}: {source}")]
    Trajectory {
        file: String,
        #[source]
        source: TrajectoryError,
    },
    /// A scenario file that does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A scenario whose frequency-domain prediction cannot be made.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A picture of several scenarios given none.
    #[error("nstar needs at least one scenario file")]
    NoScenario,
    /// A sweep column that is not in the file.
    #[error("{file}: {which}: {message}")]
    Column {
        file: String,
        which: SweepColumn,
        message: String,
    },
    /// A time window that ends before it starts.
    #[error("time window {from_s} s to {to_s} s: it must start before it ends")]
    Window { from_s: f64, to_s: f64 },
    /// A trajectory file without a step in the window.
    #[error("{file}: no time step between {from_s} s and {to_s} s")]
    EmptyWindow {
        file: String,
        from_s: f64,
        to_s: f64,
    },
    /// A ring length that is not a length.
    #[error("ring length {length_m}: must be a positive length in metres")]
    RingLength { length_m: f64 },
    /// An end of the speed scale that is not a speed.
    #[error("{end} speed of the colour scale {speed_mps}: must be a finite speed in m/s")]
    SpeedNotFinite { end: ScaleEnd, speed_mps: f64 },
    /// A speed scale whose low end is above its high end.
    #[error("speed range {lo_mps}..{hi_mps} m/s: the low end must not exceed the high end")]
    SpeedRange { lo_mps: f64, hi_mps: f64 },
    /// A canvas outside the sizes a picture can be drawn at (see [`crate::Canvas::check`]).
    #[error(
        "{width_px} × {height_px} px at {dpi} dpi: sides must be {} to {} px at {} to {} dpi, \
         and at most {} px drawn",
        crate::MIN_SIDE_PX,
        crate::MAX_SIDE_PX,
        crate::MIN_DPI,
        crate::MAX_DPI,
        crate::MAX_SIDE_PX
    )]
    Size {
        width_px: u32,
        height_px: u32,
        dpi: u32,
    },
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// The embedded font does not load.
    #[error("the embedded font cannot be read")]
    Font,
    /// The SVG could not be rasterised.
    #[error("cannot make the PNG: {0}")]
    Png(String),
}

impl PlotError {
    /// Whether the input (files or settings) is at fault rather than the drawing.
    pub fn is_bad_input(&self) -> bool {
        match self {
            PlotError::Read { .. }
            | PlotError::Drawing(_)
            | PlotError::Font
            | PlotError::Png(_) => false,
            PlotError::Trajectory { source, .. } => source.is_bad_input(),
            PlotError::Analysis(e) => e.is_bad_input(),
            _ => true,
        }
    }

    /// A trajectory reader's error in `file`: an I/O failure is a failed read.
    pub(crate) fn trajectory(file: &str, e: TrajectoryError) -> PlotError {
        match e {
            TrajectoryError::Io(source) => PlotError::Read {
                file: file.to_string(),
                source,
            },
            source => PlotError::Trajectory {
                file: file.to_string(),
                source,
            },
        }
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}
