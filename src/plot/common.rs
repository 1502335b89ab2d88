//! What every picture shares: the embedded font, writing the file (SVG or PNG, whole or not
//! at all, through the same [`PendingFile`] as every output), colour maps with discrete levels, the colour bar, axis ranges and the
//! units read from SI column names.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::PendingFile;

/// Family name the embedded font is registered under; SVG viewers use their own sans-serif.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans cut to Latin, Greek and the few math signs the labels use (45 KB instead of
/// 760 KB): plotters measures text with it and the PNG rasteriser draws text with it.
/// Licence (Bitstream Vera, DejaVu changes public domain) beside it in `font/LICENSE`.
static FONT_BYTES: &[u8] = include_bytes!("font/DejaVuSans-subset.ttf");

/// Why a picture could not be made: bad input (the user's to fix) or a failed drawing or
/// write, as for every command.
pub use crate::cli::CliError;

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for CliError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        CliError::Failed(format!("drawing failed: {e}"))
    }
}

/// How big text, lines and margins are drawn: sizes written for the default picture at
/// 100 dpi, times `dpi / 100`, times how much larger than its default the picture is (the
/// smaller of the two side ratios, so a wide picture does not get tall text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale(pub f64);

impl Scale {
    /// Scale of a `width × height` picture (at 100 dpi) whose kind's default is `default`.
    pub fn of(width_px: u32, height_px: u32, default: (u32, u32), dpi: u32) -> Scale {
        let size = (f64::from(width_px) / f64::from(default.0.max(1)))
            .min(f64::from(height_px) / f64::from(default.1.max(1)))
            // Below half size labels would be unreadable; they collide a little instead.
            .max(0.5);
        Scale(size * f64::from(dpi) / 100.0)
    }

    /// A length in pixels, at least 1.
    pub fn px(&self, base: f64) -> u32 {
        (base * self.0).round().max(1.0) as u32
    }

    /// A signed length in pixels (legend offsets).
    pub fn ipx(&self, base: f64) -> i32 {
        (base * self.0).round() as i32
    }

    /// Text style of base size `size` (pixels at scale 1).
    pub fn font(&self, size: f64) -> TextStyle<'static> {
        (FONT, size * self.0).into_font().into()
    }

    /// Line style of base width `width`.
    pub fn stroke(&self, colour: RGBColor, width: f64) -> ShapeStyle {
        colour.stroke_width(self.px(width))
    }
}

fn register_font() -> Result<(), CliError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(CliError::Failed("the embedded font cannot be read".into()))
    }
}

/// File format of the picture, from the output name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

impl Format {
    /// `.svg` or `.png` (any case); any other name is bad input naming `flag` (SPEC §7).
    pub fn of(flag: &str, path: &Path) -> Result<Format, CliError> {
        crate::cli::flags::by_extension(flag, path, &[("svg", Format::Svg), ("png", Format::Png)])
    }
}

/// Where and how big.
pub struct OutputSpec {
    /// The file being written, whole or not at all.
    pending: PendingFile,
    format: Format,
    /// Size at 100 dpi.
    pub width_px: u32,
    pub height_px: u32,
    pub dpi: u32,
    /// Size of text and lines (see [`Scale`]).
    pub scale: Scale,
}

/// Smallest and largest picture side, px: below, labels collide; above, a PNG is a memory hog.
pub const MIN_SIDE_PX: u32 = 200;
pub const MAX_SIDE_PX: u32 = 8000;
/// Default resolution: `--width`/`--height` are pixels at this dpi.
pub const DEFAULT_DPI: u32 = 100;
pub const MIN_DPI: u32 = 25;
pub const MAX_DPI: u32 = 1200;

impl OutputSpec {
    /// Checks the size and the target before any work is done (see
    /// [`PendingFile::create`]: the same rules as every other output file). At 100 dpi, with
    /// text and lines at the size of a picture of this size; see [`OutputSpec::scaled`].
    pub fn new(
        flag: &str,
        path: PathBuf,
        force: bool,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self, CliError> {
        Self::scaled(
            flag,
            path,
            force,
            (width_px, height_px),
            DEFAULT_DPI,
            (width_px, height_px),
        )
    }

    /// A picture of `size` px at 100 dpi, drawn at `dpi` (the file has `size × dpi / 100`
    /// pixels), with text and lines grown in proportion to `size / default` (see [`Scale`]).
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
        let out = OutputSpec {
            format: Format::of(flag, &path)?,
            pending: PendingFile::create(&path, force)?,
            width_px,
            height_px,
            dpi,
            scale: Scale::of(width_px, height_px, default, dpi),
        };
        let (w, h) = out.canvas_px();
        if w.max(h) > MAX_SIDE_PX {
            return Err(CliError::BadInput(format!(
                "--width {width_px} --height {height_px} at --dpi {dpi} is {w} × {h} px: \
                 a side may be at most {MAX_SIDE_PX} px"
            )));
        }
        Ok(out)
    }

    pub fn format(&self) -> Format {
        self.format
    }

    /// Pixels of the drawing: the size times `dpi / 100`.
    pub fn canvas_px(&self) -> (u32, u32) {
        let f = |side: u32| (u64::from(side) * u64::from(self.dpi) / 100) as u32;
        (f(self.width_px), f(self.height_px))
    }
}

/// A picture that can be drawn on any plotters backend, its text and lines at `scale`.
pub trait Picture {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scale: Scale,
    ) -> Result<(), CliError>;
}

/// Draws the picture and writes it whole or not at all (a failed drawing leaves nothing
/// behind). A PNG is the SVG rasterised with anti-aliasing, its text in the embedded font.
pub fn save<P: Picture>(picture: &P, out: OutputSpec) -> Result<(), CliError> {
    register_font()?;
    let svg = svg_text(picture, out.canvas_px(), out.scale)?;
    let bytes = match out.format {
        Format::Svg => svg.into_bytes(),
        Format::Png => rasterise(&svg, out.canvas_px()).map_err(|e| {
            CliError::Failed(format!(
                "{}: cannot make the PNG: {e}",
                out.pending.target().display()
            ))
        })?,
    };
    out.pending.write_and_commit(&bytes)
}

fn svg_text<P: Picture>(picture: &P, size: (u32, u32), scale: Scale) -> Result<String, CliError> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE)?;
        picture.draw(&root, scale)?;
        root.present()?;
    }
    // Opacity 1 is SVG's default: dropping it makes dense pictures a tenth smaller.
    Ok(text.replace(" opacity=\"1\"", ""))
}

/// An SVG as PNG bytes of `size` pixels; `sans-serif` is the embedded font.
pub fn rasterise(svg: &str, size: (u32, u32)) -> Result<Vec<u8>, String> {
    use resvg::{tiny_skia, usvg};
    let mut options = usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_font_data(FONT_BYTES.to_vec());
    let family = fonts
        .faces()
        .next()
        .and_then(|f| f.families.first())
        .map(|(name, _)| name.clone())
        .ok_or("the embedded font cannot be read")?;
    fonts.set_sans_serif_family(family);
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| e.to_string())?;
    let mut pixmap = tiny_skia::Pixmap::new(size.0, size.1).ok_or("the picture has no pixels")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| e.to_string())
}

/// A colour map: colours at positions 0..=1, linear in between.
#[derive(Debug, Clone, Copy)]
pub struct ColorMap {
    anchors: &'static [(f64, (u8, u8, u8))],
}

impl ColorMap {
    /// ColorBrewer RdYlBu: red slow, yellow middle, blue fast — the traffic convention of red
    /// for congestion, and readable with the common colour-vision deficiencies.
    pub const SPEED: ColorMap = ColorMap {
        anchors: &[
            (0.0, (165, 0, 38)),
            (0.125, (215, 48, 39)),
            (0.25, (244, 109, 67)),
            (0.375, (253, 174, 97)),
            (0.5, (254, 224, 144)),
            (0.625, (171, 217, 233)),
            (0.75, (116, 173, 209)),
            (0.875, (69, 117, 180)),
            (1.0, (49, 54, 149)),
        ],
    };

    /// Viridis (perceptually uniform, dark low, yellow high) for counts such as n*.
    pub const COUNT: ColorMap = ColorMap {
        anchors: &[
            (0.0, (68, 1, 84)),
            (0.125, (71, 44, 122)),
            (0.25, (59, 81, 139)),
            (0.375, (44, 113, 142)),
            (0.5, (33, 144, 141)),
            (0.625, (39, 173, 129)),
            (0.75, (92, 200, 99)),
            (0.875, (170, 220, 50)),
            (1.0, (253, 231, 37)),
        ],
    };

    /// Colour at `f` (clamped to 0..=1; NaN gives the low end).
    pub fn at(&self, f: f64) -> RGBColor {
        let f = if f.is_nan() { 0.0 } else { f.clamp(0.0, 1.0) };
        let a = self.anchors;
        let k = a
            .iter()
            .position(|&(p, _)| p >= f)
            .unwrap_or(a.len() - 1)
            .max(1);
        let ((p0, c0), (p1, c1)) = (a[k - 1], a[k]);
        let w = if p1 > p0 { (f - p0) / (p1 - p0) } else { 0.0 };
        let mix = |x: u8, y: u8| (f64::from(x) + w * (f64::from(y) - f64::from(x))).round() as u8;
        RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
    }
}

/// Equal-width colour levels over a value range. Discrete levels keep vector pictures small
/// (neighbouring cells or segments of one level merge) and read like contour bands.
#[derive(Debug, Clone, Copy)]
pub struct Levels {
    pub min: f64,
    pub max: f64,
    pub count: usize,
    pub map: ColorMap,
}

impl Levels {
    /// Levels over `[min, max]`; a degenerate range is widened by ±0.5 so every value has one.
    pub fn new(min: f64, max: f64, count: usize, map: ColorMap) -> Levels {
        let (min, max) = if max - min > 1e-9 * (1.0 + min.abs()) {
            (min, max)
        } else {
            (min - 0.5, max + 0.5)
        };
        Levels {
            min,
            max,
            count: count.max(1),
            map,
        }
    }

    /// Level of a value (clamped into range).
    pub fn index(&self, value: f64) -> usize {
        let f = (value - self.min) / (self.max - self.min);
        if f.is_nan() {
            return 0;
        }
        ((f * self.count as f64).floor().max(0.0) as usize).min(self.count - 1)
    }

    /// Colour of a level: the map at the middle of its band.
    pub fn colour(&self, level: usize) -> RGBColor {
        self.map.at((level as f64 + 0.5) / self.count as f64)
    }

    /// Value range of a level.
    pub fn bounds(&self, level: usize) -> (f64, f64) {
        let w = (self.max - self.min) / self.count as f64;
        (
            self.min + w * level as f64,
            self.min + w * (level + 1) as f64,
        )
    }
}

/// Width of the bar itself and the margin right of it, px at scale 1.
const COLOUR_BAR_PX: f64 = 40.0;

/// Width of the colour bar area at the right of a picture, px: its tick labels, measured,
/// its rotated label and the bar.
pub fn colour_bar_width_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    levels: &Levels,
    s: Scale,
) -> u32 {
    bar_label_area_px(area, levels, s) + s.px(COLOUR_BAR_PX)
}

fn bar_label_area_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    levels: &Levels,
    s: Scale,
) -> u32 {
    y_label_area_px(area, &tick_labels(levels.min, levels.max, false), s)
}

/// A vertical colour bar of the levels with its axis label, in `area`.
pub fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    levels: &Levels,
    label: &str,
    top_margin_px: u32,
    bottom_margin_px: u32,
    s: Scale,
) -> Result<(), CliError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(top_margin_px)
        .margin_bottom(bottom_margin_px)
        .margin_right(s.px(10.0))
        .y_label_area_size(bar_label_area_px(area, levels, s))
        .build_cartesian_2d(0.0..1.0, levels.min..levels.max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&|v: &f64| tick_label(*v))
        .y_label_style(s.font(13.0))
        .axis_desc_style(s.font(14.0))
        .draw()?;
    chart.draw_series((0..levels.count).map(|i| {
        let (lo, hi) = levels.bounds(i);
        Rectangle::new([(0.0, lo), (1.0, hi)], levels.colour(i).filled())
    }))?;
    Ok(())
}

/// A tick value as a reader writes it: `2`, `2.5`, `0.001`, `1e-7` (never `2.` or
/// `2.4999999`).
pub fn tick_label(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        let s = format!("{v:.6e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    // Six significant digits absorb the rounding of tick arithmetic.
    let decimals = if a == 0.0 {
        0
    } else {
        (5 - a.log10().floor() as i32).clamp(0, 10) as usize
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Width a y axis needs for its tick labels and its rotated description, px: the widest of
/// the labels given, measured in the font they are drawn in.
pub fn y_label_area_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: &[String],
    s: Scale,
) -> u32 {
    let style = s.font(TICK_FONT);
    let widest = labels
        .iter()
        .map(|l| area.estimate_text_size(l, &style).map_or(0, |(w, _)| w))
        .max()
        .unwrap_or(0);
    // Tick marks, a gap, the rotated description and a margin.
    widest + s.px(1.7 * DESC_FONT + 12.0)
}

/// Labels of about `n` round ticks (1, 2 or 5 × 10^k apart) over `[lo, hi]`, for sizing an
/// axis; a log axis gets its decades.
pub fn tick_labels(lo: f64, hi: f64, log: bool) -> Vec<String> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || (log && lo <= 0.0) {
        return vec![tick_label(lo), tick_label(hi)];
    }
    if log {
        let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
        return (a..=b.max(a)).map(|k| tick_label(10f64.powi(k))).collect();
    }
    let raw = (hi - lo) / 10.0;
    let decade = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&st| st >= raw)
        .unwrap_or(10.0 * decade);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last.max(first))
        .take(100)
        .map(|k| tick_label(k as f64 * step))
        .collect()
}

/// Base sizes of text: captions, axis descriptions, tick labels (px at scale 1).
pub const CAPTION_FONT: f64 = 20.0;
pub const DESC_FONT: f64 = 16.0;
pub const TICK_FONT: f64 = 14.0;

/// The symbol of a parameter name without its unit suffix (`tau` → τ), when it has one.
fn symbol_of(stem: &str) -> Option<&'static str> {
    Some(match stem {
        "tau" => "τ",
        "alpha" => "α",
        "beta" => "β",
        "omega" => "ω",
        "eta" => "η",
        "lambda2" => "λ2",
        "lambda3" => "λ3",
        "tet" => "TET",
        "tit" => "TIT",
        "min_ttc" => "min TTC",
        "ttc_threshold" => "TTC threshold",
        "drac" => "DRAC",
        _ => return None,
    })
}

/// Names of measures without a unit (ratios and counts): labelled `(–)`.
fn is_dimensionless(stem: &str) -> bool {
    stem.contains("amplification") || stem.contains("n_star") || stem.ends_with("ratio")
}

/// A column or JSON pointer as an axis label (docs/pictures.md): the last segment's unit
/// suffix becomes the unit (`_s` → s, `_mps` → m/s, …), its stem a symbol (`tau` → τ) or
/// words (`min_gap` → min gap), and a pointer says what it belongs to:
/// `/vehicles/1/model/tau_s` → `τ of vehicle group 1 (s)`,
/// `/leader/perturbation/0/omega_rad_s` → `ω of leader perturbation 0 (rad/s)`,
/// `max_amplification` → `max amplification (–)`.
pub fn axis_label(name: &str) -> String {
    let segments: Vec<&str> = name.split('/').filter(|s| !s.is_empty()).collect();
    let Some(&last) = segments.last() else {
        return name.to_string();
    };
    let (stem, unit) = split_unit(last);
    let what = symbol_of(stem).map_or_else(|| stem.replace('_', " "), str::to_string);
    let owner = match segments.as_slice() {
        ["vehicles", g, _, ..] => format!(" of vehicle group {g}"),
        ["leader", "perturbation", k, _, ..] => format!(" of leader perturbation {k}"),
        ["leader", _, ..] => " of the leader".to_string(),
        _ => String::new(),
    };
    match unit {
        Some(u) => format!("{what}{owner} ({u})"),
        None if is_dimensionless(stem) => format!("{what}{owner} (–)"),
        None => format!("{what}{owner}"),
    }
}

/// A legend entry for one value of a column: `ω = 0.2 rad/s`, `seed = 3`.
pub fn value_label(name: &str, value: &str) -> String {
    let last = name.rsplit('/').find(|s| !s.is_empty()).unwrap_or(name);
    let (stem, unit) = split_unit(last);
    let what = symbol_of(stem).map_or_else(|| stem.replace('_', " "), str::to_string);
    match unit {
        Some(u) => format!("{what} = {value} {u}"),
        None => format!("{what} = {value}"),
    }
}

/// A name's stem and the unit of its SI suffix: `min_gap_m` → (`min_gap`, m).
fn split_unit(name: &str) -> (&str, Option<&'static str>) {
    let lower = name.to_ascii_lowercase();
    for (suffix, unit) in SUFFIXES {
        if lower.ends_with(suffix) && lower.len() > suffix.len() {
            return (&name[..name.len() - suffix.len()], Some(unit));
        }
    }
    (name, None)
}

/// Unit suffixes, longest first: `_s2` before `_s`, `_mps2` before `_mps`.
const SUFFIXES: [(&str, &str); 11] = [
    ("_rad_s", "rad/s"),
    ("_per_s", "1/s"),
    ("_per_m", "1/m"),
    ("_mps2", "m/s²"),
    ("_mps", "m/s"),
    ("_s2", "s²"),
    ("_s", "s"),
    ("_m", "m"),
    ("_km", "km"),
    ("_hz", "Hz"),
    ("_ms", "ms"),
];

/// The `p`-th and `100 − p`-th percentiles of the finite values (nearest rank), or `None`
/// without any.
pub fn robust_range(values: &mut Vec<f64>, p: f64) -> Option<(f64, f64)> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let last = values.len() - 1;
    let rank = |q: f64| values[((q / 100.0 * last as f64).round() as usize).min(last)];
    Some((rank(p), rank(100.0 - p)))
}

/// Percentile at each end of the default speed colour scale: a few extreme samples (a
/// leader's swing, a start-up transient) must not flatten the rest into one colour.
pub const SPEED_PERCENTILE: f64 = 1.0;

/// A linear axis range around the data, with `pad` of the span on each side; a flat or empty
/// range becomes a unit range around its value.
pub fn padded_range(min: f64, max: f64, pad: f64) -> (f64, f64) {
    if !(min.is_finite() && max.is_finite()) || min > max {
        return (0.0, 1.0);
    }
    let span = max - min;
    if span <= 1e-12 * (1.0 + min.abs().max(max.abs())) {
        let half = 0.5 * (1.0_f64).max(min.abs() * 0.1);
        return (min - half, max + half);
    }
    (min - pad * span, max + pad * span)
}

/// The speed range of a colour scale: the data's, or what `--speed-min`/`--speed-max` fix.
pub fn colour_range(
    data: Option<(f64, f64)>,
    min_mps: Option<f64>,
    max_mps: Option<f64>,
) -> Result<(f64, f64), CliError> {
    for (name, v) in [("--speed-min", min_mps), ("--speed-max", max_mps)] {
        if let Some(v) = v.filter(|v| !v.is_finite()) {
            return Err(CliError::BadInput(format!(
                "{name} {v}: must be a finite speed in m/s"
            )));
        }
    }
    let (lo, hi) = data.unwrap_or((0.0, 1.0));
    let (lo, hi) = (min_mps.unwrap_or(lo), max_mps.unwrap_or(hi));
    if lo > hi {
        return Err(CliError::BadInput(format!(
            "speed range {lo}..{hi} m/s: --speed-min must not exceed --speed-max"
        )));
    }
    Ok((lo, hi))
}

/// The smallest and largest finite values.
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The corner of the chart where a legend hides the fewest of these points, given as
/// fractions of the axes (0 at the left/bottom, 1 at the right/top). A legend covers about
/// the outer 45 % × 35 % of its corner; ties go to the upper right.
pub fn quietest_corner(points: impl IntoIterator<Item = (f64, f64)>) -> SeriesLabelPosition {
    let mut hidden = [0usize; 4];
    for (x, y) in points {
        let (right, left, top, bottom) = (x > 0.55, x < 0.45, y > 0.65, y < 0.35);
        hidden[0] += usize::from(right && top);
        hidden[1] += usize::from(left && top);
        hidden[2] += usize::from(left && bottom);
        hidden[3] += usize::from(right && bottom);
    }
    let best = (0..4).min_by_key(|&i| hidden[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
    ][best]
        .clone()
}

/// Series colours: Tableau 20, its ten strong colours first, then their light partners —
/// twenty that stay apart in print.
const TAB20: [(u8, u8, u8); 20] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (174, 199, 232),
    (255, 187, 120),
    (152, 223, 138),
    (255, 152, 150),
    (197, 176, 213),
    (196, 156, 148),
    (247, 182, 210),
    (199, 199, 199),
    (219, 219, 141),
    (158, 218, 229),
];

/// Colour of the i-th series (repeating after 20, then with [`series_dash`]).
pub fn series_colour(i: usize) -> RGBColor {
    let (r, g, b) = TAB20[i % TAB20.len()];
    RGBColor(r, g, b)
}

/// Dash and gap (px at scale 1) of the i-th series: solid for the first 20, then dashed,
/// then dotted, so that series 21 is not series 1 again.
pub fn series_dash(i: usize) -> Option<(f64, f64)> {
    match (i / TAB20.len()) % 3 {
        0 => None,
        1 => Some((8.0, 4.0)),
        _ => Some((2.0, 3.0)),
    }
}

/// Splits a line at missing values: each run of consecutive finite points is one piece.
pub fn split_at_gaps(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_hits_its_anchors_and_interpolates() {
        let m = ColorMap::SPEED;
        assert_eq!(m.at(0.0), RGBColor(165, 0, 38));
        assert_eq!(m.at(1.0), RGBColor(49, 54, 149));
        assert_eq!(m.at(0.5), RGBColor(254, 224, 144));
        // Half way between (0.5, 254,224,144) and (0.625, 171,217,233).
        assert_eq!(m.at(0.5625), RGBColor(213, 221, 189));
        assert_eq!(m.at(-3.0), m.at(0.0));
        assert_eq!(m.at(7.0), m.at(1.0));
        assert_eq!(m.at(f64::NAN), m.at(0.0));
    }

    #[test]
    fn levels_split_the_range_evenly_and_clamp() {
        let l = Levels::new(0.0, 10.0, 5, ColorMap::SPEED);
        assert_eq!(l.index(0.0), 0);
        assert_eq!(l.index(1.999), 0);
        assert_eq!(l.index(2.0), 1);
        assert_eq!(l.index(10.0), 4);
        assert_eq!(l.index(-1.0), 0);
        assert_eq!(l.index(99.0), 4);
        assert_eq!(l.bounds(3), (6.0, 8.0));
        // A flat range still has levels.
        let flat = Levels::new(3.0, 3.0, 4, ColorMap::SPEED);
        assert_eq!((flat.min, flat.max), (2.5, 3.5));
        assert_eq!(flat.index(3.0), 2);
    }

    fn unit_of(name: &str) -> Option<&'static str> {
        split_unit(name).1
    }

    #[test]
    fn units_come_from_the_suffix() {
        assert_eq!(unit_of("tit_s2"), Some("s²"));
        assert_eq!(unit_of("tet_s"), Some("s"));
        assert_eq!(unit_of("min_gap_m"), Some("m"));
        assert_eq!(unit_of("/leader/perturbation/0/omega_rad_s"), Some("rad/s"));
        assert_eq!(unit_of("/vehicles/1/model/alpha_per_s"), Some("1/s"));
        assert_eq!(unit_of("max_amplification"), None);
        // A suffix alone is a name, not a unit.
        assert_eq!(unit_of("_s"), None);
    }

    #[test]
    fn axis_labels_are_symbols_owners_and_units() {
        assert_eq!(
            axis_label("/vehicles/1/model/tau_s"),
            "τ of vehicle group 1 (s)"
        );
        assert_eq!(
            axis_label("/leader/perturbation/0/omega_rad_s"),
            "ω of leader perturbation 0 (rad/s)"
        );
        assert_eq!(
            axis_label("/vehicles/0/controller/lambda3_m"),
            "λ3 of vehicle group 0 (m)"
        );
        assert_eq!(
            axis_label("/vehicles/1/model/alpha_per_s"),
            "α of vehicle group 1 (1/s)"
        );
        assert_eq!(axis_label("max_amplification"), "max amplification (–)");
        assert_eq!(axis_label("min_gap_m"), "min gap (m)");
        assert_eq!(axis_label("tit_s2"), "TIT (s²)");
        assert_eq!(axis_label("min_ttc_s"), "min TTC (s)");
        assert_eq!(axis_label("/vehicles/1/count"), "count of vehicle group 1");
        assert_eq!(axis_label("/seed"), "seed");
        assert_eq!(axis_label("string_stable"), "string stable");
        assert_eq!(
            value_label("/leader/perturbation/0/omega_rad_s", "0.2"),
            "ω = 0.2 rad/s"
        );
        assert_eq!(value_label("/seed", "3"), "seed = 3");
    }

    #[test]
    fn tick_labels_read_like_numbers() {
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(2.4999999999), "2.5");
        assert_eq!(tick_label(-0.0), "0");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.001), "0.001");
        assert_eq!(tick_label(1200.0), "1200");
        assert_eq!(tick_label(1e-7), "1e-7");
        assert_eq!(tick_label(-3.25e9), "-3.25e9");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
    }

    #[test]
    fn tick_labels_for_sizing() {
        // A step of 1, 2 or 5 × 10^k giving at most about ten ticks.
        assert_eq!(
            tick_labels(-1.37, 11.2, false),
            ["0", "2", "4", "6", "8", "10"]
        );
        assert_eq!(tick_labels(19.8, 20.25, false).len(), 10);
        assert_eq!(
            tick_labels(7.7e-4, 1300.0, true),
            ["0.001", "0.01", "0.1", "1", "10", "100", "1000"]
        );
    }

    #[test]
    fn robust_range_drops_the_extremes() {
        // 98 samples at 20 m/s, one at 0 and one at 40: the 1st–99th percentiles are 20.
        let mut v = vec![20.0; 98];
        v.extend([0.0, 40.0, f64::NAN]);
        assert_eq!(robust_range(&mut v, 1.0), Some((20.0, 20.0)));
        let mut ramp: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(robust_range(&mut ramp, 1.0), Some((1.0, 99.0)));
        assert_eq!(robust_range(&mut vec![f64::NAN], 1.0), None);
    }

    #[test]
    fn palette_has_twenty_distinct_colours_then_dashes() {
        let colours: std::collections::HashSet<(u8, u8, u8)> = (0..20)
            .map(series_colour)
            .map(|c| (c.0, c.1, c.2))
            .collect();
        assert_eq!(colours.len(), 20);
        assert!(series_dash(19).is_none() && series_dash(20).is_some());
        assert_ne!(series_dash(20), series_dash(40));
    }

    #[test]
    fn lines_split_at_missing_points() {
        let nan = f64::NAN;
        let p = [
            (1.0, 1.0),
            (2.0, 2.0),
            (3.0, nan),
            (4.0, 4.0),
            (5.0, nan),
            (6.0, nan),
        ];
        assert_eq!(
            split_at_gaps(&p),
            vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(4.0, 4.0)]]
        );
        assert!(split_at_gaps(&[(1.0, nan)]).is_empty());
    }

    #[test]
    fn scale_follows_size_and_dpi() {
        assert_eq!(Scale::of(1000, 650, (1000, 650), 100), Scale(1.0));
        assert_eq!(Scale::of(1000, 650, (1000, 650), 200), Scale(2.0));
        // The smaller ratio: a wide picture keeps its text height.
        assert_eq!(Scale::of(3000, 650, (1000, 650), 100), Scale(1.0));
        assert_eq!(Scale::of(3000, 1950, (1000, 650), 100), Scale(3.0));
        assert_eq!(Scale::of(200, 200, (1000, 650), 100), Scale(0.5));
    }

    #[test]
    fn colour_range_from_data_or_flags() {
        assert_eq!(
            colour_range(Some((1.0, 8.0)), None, None).unwrap(),
            (1.0, 8.0)
        );
        assert_eq!(
            colour_range(Some((1.0, 8.0)), Some(0.0), None).unwrap(),
            (0.0, 8.0)
        );
        assert!(colour_range(Some((1.0, 8.0)), Some(9.0), None).is_err());
        assert!(colour_range(None, Some(f64::NAN), None).is_err());
    }

    #[test]
    fn ranges() {
        assert_eq!(padded_range(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(padded_range(5.0, 5.0, 0.1), (4.5, 5.5));
        assert_eq!(padded_range(f64::NAN, 1.0, 0.1), (0.0, 1.0));
        assert_eq!(
            finite_range([3.0, f64::NAN, -1.0, f64::INFINITY]),
            Some((-1.0, 3.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }

    #[test]
    fn legend_goes_where_the_data_is_not() {
        let rising = (0..20).map(|i| (i as f64 / 19.0, i as f64 / 19.0));
        assert!(matches!(
            quietest_corner(rising),
            SeriesLabelPosition::UpperLeft
        ));
        let falling = (0..20).map(|i| (i as f64 / 19.0, 1.0 - i as f64 / 19.0));
        assert!(matches!(
            quietest_corner(falling),
            SeriesLabelPosition::UpperRight
        ));
        let top = (0..20).map(|i| (i as f64 / 19.0, 0.9));
        assert!(matches!(
            quietest_corner(top),
            SeriesLabelPosition::LowerLeft
        ));
    }

    #[test]
    fn format_from_extension() {
        assert_eq!(
            Format::of("--out", Path::new("a/b.PNG")).ok(),
            Some(Format::Png)
        );
        assert_eq!(
            Format::of("--out", Path::new("b.SVG")).ok(),
            Some(Format::Svg)
        );
        assert!(Format::of("--out", Path::new("b")).is_err());
        assert!(Format::of("--out", Path::new("b.jpg")).is_err());
    }
}
