//! What every picture shares: the embedded font, writing the file (SVG or PNG, whole or not
//! at all, through the same [`PendingFile`] as every output), colour maps with discrete levels, the colour bar, axis ranges and the
//! units read from SI column names.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::PendingFile;

/// Family name the embedded font is registered under; SVG viewers use their own sans-serif.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans cut to Latin, Greek and the few math signs the labels use (45 KB instead of
/// 760 KB): the PNG backend rasterises text with it, and both backends measure text with it.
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

/// Text style of the given size in pixels.
pub fn font(size_px: u32) -> TextStyle<'static> {
    (FONT, size_px).into_font().into()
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
    pub width_px: u32,
    pub height_px: u32,
}

/// Smallest and largest picture side, px: below, labels collide; above, a PNG is a memory hog.
pub const MIN_SIDE_PX: u32 = 200;
pub const MAX_SIDE_PX: u32 = 8000;

impl OutputSpec {
    /// Checks the size and the target before any work is done (see
    /// [`PendingFile::create`]: the same rules as every other output file).
    pub fn new(
        flag: &str,
        path: PathBuf,
        force: bool,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self, CliError> {
        for (name, side) in [("--width", width_px), ("--height", height_px)] {
            if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&side) {
                return Err(CliError::BadInput(format!(
                    "{name} {side}: must be between {MIN_SIDE_PX} and {MAX_SIDE_PX} px"
                )));
            }
        }
        Ok(OutputSpec {
            format: Format::of(flag, &path)?,
            pending: PendingFile::create(&path, force)?,
            width_px,
            height_px,
        })
    }

    pub fn format(&self) -> Format {
        self.format
    }
}

/// A picture that can be drawn on any plotters backend.
pub trait Picture {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), CliError>;
}

/// Draws the picture and writes it whole or not at all (a failed drawing leaves nothing
/// behind).
pub fn save<P: Picture>(picture: &P, out: OutputSpec) -> Result<(), CliError> {
    register_font()?;
    let (width, height) = (out.width_px, out.height_px);
    let bytes = match out.format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
                root.fill(&WHITE)?;
                picture.draw(&root)?;
                root.present()?;
            }
            // Opacity 1 is SVG's default: dropping it makes dense pictures a tenth smaller.
            text.replace(" opacity=\"1\"", "").into_bytes()
        }
        Format::Png => {
            let mut rgb = vec![0u8; width as usize * height as usize * 3];
            {
                let root =
                    BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
                root.fill(&WHITE)?;
                picture.draw(&root)?;
                root.present()?;
            }
            let mut png = Vec::new();
            image::codecs::png::PngEncoder::new(&mut png)
                .write_image(&rgb, width, height, image::ColorType::Rgb8)
                .map_err(|e| {
                    CliError::Failed(format!(
                        "{}: cannot encode the PNG: {e}",
                        out.pending.target().display()
                    ))
                })?;
            png
        }
    };
    out.pending.write_and_commit(&bytes)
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

/// Width of the colour bar area at the right of a picture, px.
pub const COLOUR_BAR_WIDTH_PX: u32 = 110;

/// A vertical colour bar of the levels with its axis label, in `area`.
pub fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    levels: &Levels,
    label: &str,
    top_margin_px: u32,
    bottom_margin_px: u32,
) -> Result<(), CliError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(top_margin_px)
        .margin_bottom(bottom_margin_px)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, levels.min..levels.max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    chart.draw_series((0..levels.count).map(|i| {
        let (lo, hi) = levels.bounds(i);
        Rectangle::new([(0.0, lo), (1.0, hi)], levels.colour(i).filled())
    }))?;
    Ok(())
}

/// The unit of an SI-suffixed name (`tet_s` → s, `min_gap_m` → m), for axis labels.
pub fn unit_of(name: &str) -> Option<&'static str> {
    // Longest suffixes first: `_s2` before `_s`, `_mps2` before `_mps`.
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
    let lower = name.to_ascii_lowercase();
    SUFFIXES
        .iter()
        .find(|(suffix, _)| lower.ends_with(suffix))
        .map(|&(_, unit)| unit)
}

/// `name (unit)` when the name carries an SI suffix, else the name.
pub fn label_with_unit(name: &str) -> String {
    match unit_of(name) {
        Some(unit) => format!("{name} ({unit})"),
        None => name.to_string(),
    }
}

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

/// The file name for titles.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Distinct line colours for series (Tableau 10: distinguishable, print well).
pub fn series_colour(i: usize) -> RGBColor {
    const TABLEAU: [(u8, u8, u8); 10] = [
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
    ];
    let (r, g, b) = TABLEAU[i % TABLEAU.len()];
    RGBColor(r, g, b)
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

    #[test]
    fn units_come_from_the_suffix() {
        assert_eq!(unit_of("tit_s2"), Some("s²"));
        assert_eq!(unit_of("tet_s"), Some("s"));
        assert_eq!(unit_of("min_gap_m"), Some("m"));
        assert_eq!(unit_of("/leader/perturbation/0/omega_rad_s"), Some("rad/s"));
        assert_eq!(unit_of("/vehicles/1/model/alpha_per_s"), Some("1/s"));
        assert_eq!(unit_of("max_amplification"), None);
        assert_eq!(label_with_unit("min_ttc_s"), "min_ttc_s (s)");
        assert_eq!(label_with_unit("/seed"), "/seed");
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
