//! The embedded font: plotters measures text with it, the PNG rasteriser draws text with it,
//! and no picture depends on the fonts of the machine that draws it. Also the base text sizes.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::PlotError;

/// Family name the embedded font is registered under; SVG viewers use their own sans-serif.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans cut to Latin, Greek and the few math signs the labels use (45 KB instead of
/// 760 KB). Licence (Bitstream Vera, DejaVu changes public domain) beside it in
/// `font/LICENSE`.
pub(crate) static FONT_BYTES: &[u8] = include_bytes!("font/DejaVuSans-subset.ttf");

/// Base sizes of text: captions, axis descriptions, tick labels (px at scale 1).
pub const CAPTION_FONT: f64 = 20.0;
pub const DESC_FONT: f64 = 16.0;
pub const TICK_FONT: f64 = 14.0;

/// Registers the embedded font with plotters, once per process.
pub(crate) fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}
