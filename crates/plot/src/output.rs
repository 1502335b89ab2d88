//! Where a picture is drawn and what comes out: its format, its size and resolution, the
//! [`Scale`] of its text and lines, the [`Picture`] trait every kind implements, and
//! [`render`], which draws one into the bytes of an SVG or PNG file. Writing the file (whole
//! or not at all) is the caller's.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::{register_font, FONT, FONT_BYTES};
use crate::PlotError;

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

/// File format of the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

/// Smallest and largest picture side, px: below, labels collide; above, a PNG is a memory hog.
pub const MIN_SIDE_PX: u32 = 200;
pub const MAX_SIDE_PX: u32 = 8000;
/// Default resolution: a picture's size is given in pixels at this dpi.
pub const DEFAULT_DPI: u32 = 100;
pub const MIN_DPI: u32 = 25;
pub const MAX_DPI: u32 = 1200;

/// How big and in what format a picture is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Canvas {
    pub format: Format,
    /// Size at 100 dpi.
    pub width_px: u32,
    pub height_px: u32,
    pub dpi: u32,
    /// Size of text and lines (see [`Scale`]).
    pub scale: Scale,
}

impl Canvas {
    /// A picture of `size` px at 100 dpi, drawn at `dpi` (the file has `size × dpi / 100`
    /// pixels), with text and lines grown in proportion to `size / default` (see [`Scale`]).
    pub fn new(format: Format, size: (u32, u32), dpi: u32, default: (u32, u32)) -> Canvas {
        let (width_px, height_px) = size;
        Canvas {
            format,
            width_px,
            height_px,
            dpi,
            scale: Scale::of(width_px, height_px, default, dpi),
        }
    }

    /// Pixels of the drawing: the size times `dpi / 100`.
    pub fn canvas_px(&self) -> (u32, u32) {
        let f = |side: u32| (u64::from(side) * u64::from(self.dpi) / 100) as u32;
        (f(self.width_px), f(self.height_px))
    }

    /// Whether the sides, the resolution and the drawing's pixels are within the limits.
    pub fn check(&self) -> Result<(), PlotError> {
        let (w, h) = self.canvas_px();
        let sides = [self.width_px, self.height_px];
        if sides
            .iter()
            .all(|s| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(s))
            && (MIN_DPI..=MAX_DPI).contains(&self.dpi)
            && w.max(h) <= MAX_SIDE_PX
        {
            Ok(())
        } else {
            Err(PlotError::Size {
                width_px: self.width_px,
                height_px: self.height_px,
                dpi: self.dpi,
            })
        }
    }
}

/// A picture that can be drawn on any plotters backend, its text and lines at `scale`.
pub trait Picture {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scale: Scale,
    ) -> Result<(), PlotError>;
}

/// Draws the picture into the bytes of its file. A PNG is the SVG rasterised with
/// anti-aliasing, its text in the embedded font.
pub fn render<P: Picture>(picture: &P, canvas: &Canvas) -> Result<Vec<u8>, PlotError> {
    canvas.check()?;
    register_font()?;
    let svg = svg_text(picture, canvas.canvas_px(), canvas.scale)?;
    match canvas.format {
        Format::Svg => Ok(svg.into_bytes()),
        Format::Png => rasterise(&svg, canvas.canvas_px()).map_err(PlotError::Png),
    }
}

fn svg_text<P: Picture>(picture: &P, size: (u32, u32), scale: Scale) -> Result<String, PlotError> {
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
fn rasterise(svg: &str, size: (u32, u32)) -> Result<Vec<u8>, String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_follows_size_and_dpi() {
        assert_eq!(Scale::of(1000, 650, (1000, 650), 100), Scale(1.0));
        assert_eq!(Scale::of(1000, 650, (1000, 650), 200), Scale(2.0));
        // The smaller ratio: a wide picture keeps its text height.
        assert_eq!(Scale::of(3000, 650, (1000, 650), 100), Scale(1.0));
        assert_eq!(Scale::of(3000, 1950, (1000, 650), 100), Scale(3.0));
        assert_eq!(Scale::of(200, 200, (1000, 650), 100), Scale(0.5));
    }
}
