//! Legends: the colour bar beside a map of levels, and the corner a series legend takes.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{tick_label, tick_labels, y_label_area_px};
use crate::colour::Levels;
use crate::output::Scale;
use crate::PlotError;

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
) -> Result<(), PlotError> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
