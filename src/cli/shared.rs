//! What the commands share, so that no command imports another: the interrupt flag, stdout,
//! `--threads`, the scenario as the frequency-domain commands load it, the `--omega` grid,
//! and a picture written to its file.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use stopgo_analysis::scenario_omegas;
use stopgo_freq::check_omegas;
use stopgo_plot::{
    render, Canvas, Format, Picture, PlotError, DEFAULT_DPI, MAX_DPI, MAX_SIDE_PX, MIN_DPI,
    MIN_SIDE_PX,
};
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};

use super::error::{CliError, Context};
use crate::output::PendingFile;

/// Set by Ctrl-C / SIGTERM: long work checks it and finishes its outputs (a run stops at the
/// next step, a sweep starts no new run, and so on). One command runs per process.
pub static CANCEL: AtomicBool = AtomicBool::new(false);

/// Ctrl-C and SIGTERM set [`CANCEL`].
pub fn install_interrupt_handler() {
    // A second handler cannot be installed in the same process: ignoring that is right.
    let _ = ctrlc::set_handler(|| CANCEL.store(true, std::sync::atomic::Ordering::SeqCst));
}

/// Writes `text` to stdout. A reader that leaves early (`stopgo run x.json | head`) is no
/// failure: the rest is dropped quietly; any other write error is a failed run.
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).failed_in("cannot write to stdout")
        }
        _ => Ok(()),
    }
}

/// `--threads`, checked.
pub fn threads(threads: Option<usize>) -> Result<Option<usize>, CliError> {
    match threads {
        Some(0) => Err(CliError::BadInput("--threads must be at least 1".into())),
        t => Ok(t),
    }
}

/// The scenario loaded, checked and sampled, as every frequency-domain command needs it.
pub fn load(path: &Path, seed: Option<u64>) -> Result<Prepared, CliError> {
    let loaded = LoadedScenario::from_file(path)?;
    let overrides = Overrides {
        seed,
        ..Overrides::default()
    };
    Ok(Prepared::new(loaded, &overrides)?)
}

/// The frequency grid: the `--omega` values when given, else the scenario's.
pub fn grid(loaded: &LoadedScenario, omega: &[f64]) -> Result<Vec<f64>, CliError> {
    if omega.is_empty() {
        return Ok(scenario_omegas(loaded)?);
    }
    check_omegas(omega).bad_input_in("--omega")?;
    Ok(omega.to_vec())
}

/// A picture's file: checked (size, format, target) before any work is done, written whole
/// or not at all.
pub struct PictureFile {
    pending: PendingFile,
    pub canvas: Canvas,
}

impl PictureFile {
    /// A picture of `width × height` px at 100 dpi, its text and lines at their default size.
    pub fn new(
        flag: &str,
        path: PathBuf,
        force: bool,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self, CliError> {
        let size = (width_px, height_px);
        Self::scaled(flag, path, force, size, DEFAULT_DPI, size)
    }

    /// A picture of `size` px at 100 dpi, drawn at `dpi` (the file has `size × dpi / 100`
    /// pixels), with text and lines grown in proportion to `size / default`.
    pub fn scaled(
        flag: &str,
        path: PathBuf,
        force: bool,
        size: (u32, u32),
        dpi: u32,
        default: (u32, u32),
    ) -> Result<Self, CliError> {
        let (width_px, height_px) = size;
        for (name, side) in [("--width", width_px), ("--height", height_px)] {
            if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&side) {
                return Err(CliError::BadInput(format!(
                    "{name} {side}: must be between {MIN_SIDE_PX} and {MAX_SIDE_PX} px"
                )));
            }
        }
        if !(MIN_DPI..=MAX_DPI).contains(&dpi) {
            return Err(CliError::BadInput(format!(
                "--dpi {dpi}: must be between {MIN_DPI} and {MAX_DPI}"
            )));
        }
        let format =
            super::flags::by_extension(flag, &path, &[("svg", Format::Svg), ("png", Format::Png)])?;
        let out = PictureFile {
            pending: PendingFile::create(&path, force)?,
            canvas: Canvas::new(format, size, dpi, default),
        };
        let (w, h) = out.canvas.canvas_px();
        if w.max(h) > MAX_SIDE_PX {
            return Err(CliError::BadInput(format!(
                "--width {width_px} --height {height_px} at --dpi {dpi} is {w} × {h} px: \
                 a side may be at most {MAX_SIDE_PX} px"
            )));
        }
        Ok(out)
    }

    /// Draws the picture and writes it (a failed drawing leaves nothing behind).
    pub fn save<P: Picture>(self, picture: &P) -> Result<(), CliError> {
        let bytes = match render(picture, &self.canvas) {
            Err(e @ PlotError::Png(_)) => {
                return Err(CliError::FailedIn {
                    what: self.pending.target().display().to_string(),
                    source: Box::new(e),
                })
            }
            r => r?,
        };
        self.pending.write_and_commit(&bytes)
    }
}
