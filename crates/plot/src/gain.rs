//! Frequency response of a scenario's platoon: `|T_i(jω)|` of every HDV, `|T_A(jω)|` of every
//! CAV and the cumulative product `Π|T|` from the leader to the last vehicle, on log–log
//! axes. A wave at ω grows through follower i where `|T_i| > 1`; each HDV's exact critical
//! frequency ω_c (where its `|T_i|` falls back to 1) is marked on the line `|T| = 1`, and
//! ω̄ = max ω_c, the edge of the band the n* counts look at, is a vertical line.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{tick_label, tick_labels, y_label_area_px};
use crate::colour::{series_colour, ColorMap};
use crate::font::{CAPTION_FONT, DESC_FONT, TICK_FONT};
use crate::output::{Picture, Scale};
use crate::ranges::finite_range;
use crate::scenario_analysis::ScenarioAnalysis;
use crate::PlotError;

/// One vehicle's `|T(jω)|`.
#[derive(Debug, Clone)]
pub struct GainCurve {
    pub vehicle: usize,
    pub abs_t: Vec<f64>,
    /// Exact critical frequency, rad/s (HDVs; 0 when string stable everywhere).
    pub omega_critical_rad_s: Option<f64>,
}

/// The picture's data.
#[derive(Debug, Clone)]
pub struct GainPlot {
    pub omega_rad_s: Vec<f64>,
    pub hdv: Vec<GainCurve>,
    pub cav: Vec<GainCurve>,
    /// `Π|T_j|` over every follower, in platoon order.
    pub product: Vec<f64>,
    /// Vehicle number of the last follower (the product reaches it).
    pub last_vehicle: usize,
    pub first_vehicle: usize,
    pub omega_bar_rad_s: f64,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
}

impl GainPlot {
    pub fn from_file(path: &Path, labels: &Labels) -> Result<Self, PlotError> {
        let s = ScenarioAnalysis::from_file(path)?;
        Ok(Self::from_analysis(&s, labels))
    }

    pub fn from_analysis(s: &ScenarioAnalysis, labels: &Labels) -> GainPlot {
        let a = &s.analysis;
        let hdv: Vec<GainCurve> = a
            .hdv
            .iter()
            .map(|h| GainCurve {
                vehicle: h.vehicle,
                abs_t: h.abs_t.clone(),
                omega_critical_rad_s: Some(h.omega_critical_rad_s),
            })
            .collect();
        let cav: Vec<GainCurve> = a
            .cav
            .iter()
            .map(|c| GainCurve {
                vehicle: c.vehicle,
                abs_t: c.abs_t.clone(),
                omega_critical_rad_s: None,
            })
            .collect();
        let mut product = vec![1.0; a.omega_rad_s.len()];
        for curve in hdv.iter().chain(&cav) {
            for (p, t) in product.iter_mut().zip(&curve.abs_t) {
                *p *= t;
            }
        }
        let vehicles = || hdv.iter().chain(&cav).map(|c| c.vehicle);
        let last_vehicle = vehicles().max().unwrap_or(0);
        let first_vehicle = vehicles().min().unwrap_or(0);
        let title = labels
            .title
            .clone()
            .unwrap_or_else(|| format!("Frequency response |T(jω)| — {}", s.name));
        GainPlot {
            omega_rad_s: a.omega_rad_s.clone(),
            hdv,
            cav,
            product,
            last_vehicle,
            first_vehicle,
            omega_bar_rad_s: a.omega_bar_rad_s,
            title,
            x_label: labels
                .x
                .clone()
                .unwrap_or_else(|| "frequency ω (rad/s)".into()),
            y_label: labels
                .y
                .clone()
                .unwrap_or_else(|| "magnitude |T(jω)| (–)".into()),
        }
    }

    /// Colour of the i-th HDV of `n`: dark (front) to light green (back).
    fn hdv_colour(i: usize, n: usize) -> RGBColor {
        let f = if n > 1 {
            i as f64 / (n - 1) as f64
        } else {
            0.0
        };
        ColorMap::COUNT.at(0.1 + 0.65 * f)
    }
}

/// Smallest magnitude shown: a curve below it leaves the chart through its bottom edge.
const FLOOR: f64 = 1e-3;

/// An empty series, to carry a legend entry for a curve drawn in pieces.
fn no_points() -> std::iter::Empty<PathElement<(f64, f64)>> {
    std::iter::empty()
}

/// Title and axis labels given on the command line (`None`: the picture's own).
#[derive(Debug, Clone, Default)]
pub struct Labels {
    pub title: Option<String>,
    pub x: Option<String>,
    pub y: Option<String>,
}

/// The pieces of a log–log curve at or above `floor`: a piece ends where the curve crosses
/// the floor (interpolated in log–log coordinates), so nothing is drawn below the axis.
pub fn pieces_above(points: &[(f64, f64)], floor: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let ok = |p: (f64, f64)| p.0 > 0.0 && p.1 >= floor && p.1.is_finite();
    let crossing = |a: (f64, f64), b: (f64, f64)| {
        // y is below the floor (or 0) at one end: place the floor along log y.
        let (la, lb, lf) = (a.1.max(1e-300).ln(), b.1.max(1e-300).ln(), floor.ln());
        let f = ((lf - la) / (lb - la)).clamp(0.0, 1.0);
        ((a.0.ln() + f * (b.0.ln() - a.0.ln())).exp(), floor)
    };
    for k in 0..points.len() {
        let p = points[k];
        let prev = k.checked_sub(1).map(|j| points[j]);
        match (ok(p), prev) {
            (true, Some(q)) if !ok(q) && q.0 > 0.0 && q.1.is_finite() => {
                current.push(crossing(q, p));
                current.push(p);
            }
            (true, _) => current.push(p),
            (false, Some(q)) if ok(q) => {
                if p.0 > 0.0 && p.1.is_finite() {
                    current.push(crossing(q, p));
                }
                out.push(std::mem::take(&mut current));
            }
            (false, _) => {}
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out.retain(|piece| piece.len() >= 2);
    out
}

impl Picture for GainPlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let w = &self.omega_rad_s;
        let (w_lo, w_hi) =
            finite_range(w.iter().copied().filter(|&x| x > 0.0)).unwrap_or((1e-3, 2.0));
        let curves = || {
            self.hdv
                .iter()
                .chain(&self.cav)
                .map(|c| &c.abs_t)
                .chain(std::iter::once(&self.product))
        };
        let all =
            finite_range(curves().flatten().copied().filter(|&x| x > 0.0)).unwrap_or((0.1, 1.0));
        let y_hi = (all.1 * 1.3).max(1.5);
        let y_lo = (all.0 / 1.3).clamp(FLOOR, 0.5);
        let pieces = |abs_t: &[f64]| {
            let points: Vec<(f64, f64)> = w.iter().copied().zip(abs_t.iter().copied()).collect();
            pieces_above(&points, y_lo)
        };
        let ticks = tick_labels(y_lo, y_hi, true);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, s.font(CAPTION_FONT))
            .margin(s.px(12.0))
            .x_label_area_size(s.px(45.0))
            .y_label_area_size(y_label_area_px(root, &ticks, s))
            .build_cartesian_2d((w_lo..w_hi).log_scale(), (y_lo..y_hi).log_scale())?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215).stroke_width(s.px(1.0)))
            .axis_style(BLACK.stroke_width(s.px(1.0)))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v: &f64| tick_label(*v))
            .y_label_formatter(&|v: &f64| tick_label(*v))
            .label_style(s.font(TICK_FONT))
            .axis_desc_style(s.font(DESC_FONT))
            .draw()?;
        let len = s.ipx(20.0);
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                [(w_lo, 1.0), (w_hi, 1.0)],
                s.px(6.0),
                s.px(4.0),
                s.stroke(grey, 1.0),
            ))?
            .label("|T| = 1")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + len, y)], s.stroke(grey, 1.0))
            });
        let n = self.hdv.len();
        let labelled: Vec<usize> = if n <= 6 {
            (0..n).collect()
        } else {
            vec![0, n - 1]
        };
        for (i, c) in self.hdv.iter().enumerate() {
            let colour = Self::hdv_colour(i, n);
            let style = s.stroke(colour, if n > 20 { 1.0 } else { 2.0 });
            for piece in pieces(&c.abs_t) {
                chart.draw_series(LineSeries::new(piece, style))?;
            }
            if labelled.contains(&i) {
                let series = chart.draw_series(no_points())?;
                let label = match c.omega_critical_rad_s {
                    Some(wc) if wc > 0.0 => {
                        format!("HDV {}: |T_i|, ω_c = {:.4} rad/s", c.vehicle, wc)
                    }
                    _ => format!("HDV {}: |T_i| (stable at every ω)", c.vehicle),
                };
                series.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + len, y)], s.stroke(colour, 2.0))
                });
            }
        }
        // ω_c of each HDV: where its |T_i| comes back down through 1.
        let marks: Vec<(f64, f64)> = self
            .hdv
            .iter()
            .filter_map(|c| c.omega_critical_rad_s)
            .filter(|&wc| wc >= w_lo && wc <= w_hi && wc > 0.0)
            .map(|wc| (wc, 1.0))
            .collect();
        if !marks.is_empty() {
            chart
                .draw_series(
                    marks
                        .iter()
                        .map(|&p| Circle::new(p, s.px(4.0), s.stroke(BLACK, 1.0))),
                )?
                .label("ω_c of each HDV")
                .legend(move |(x, y)| {
                    Circle::new((x + len / 2, y), s.px(4.0), s.stroke(BLACK, 1.0))
                });
        }
        for (j, c) in self.cav.iter().enumerate() {
            for piece in pieces(&c.abs_t) {
                chart.draw_series(LineSeries::new(piece, s.stroke(BLACK, 3.0)))?;
            }
            if j == 0 {
                let series = chart.draw_series(no_points())?;
                let label = if self.cav.len() == 1 {
                    format!("CAV {}: |T_A|", c.vehicle)
                } else {
                    format!("CAVs: |T_A| ({} of them)", self.cav.len())
                };
                series.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + len, y)], s.stroke(BLACK, 3.0))
                });
            }
        }
        let red = series_colour(3);
        if n + self.cav.len() > 1 {
            for piece in pieces(&self.product) {
                chart.draw_series(LineSeries::new(piece, s.stroke(red, 3.0)))?;
            }
            {
                chart
                    .draw_series(no_points())?
                    .label(format!(
                        "Π|T|: vehicle {} to {} (leader → last)",
                        self.first_vehicle, self.last_vehicle
                    ))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + len, y)], s.stroke(red, 3.0))
                    });
            }
        }
        let wb = self.omega_bar_rad_s;
        if wb > w_lo && wb < w_hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(wb, y_lo), (wb, y_hi)],
                    s.px(8.0),
                    s.px(5.0),
                    s.stroke(BLACK, 1.0),
                ))?
                .label(format!("max ω_c = {wb:.4} rad/s (ω̄)"))
                .legend(move |(x, y)| {
                    let (h, dx) = (s.ipx(7.0), len / 2);
                    PathElement::new(vec![(x + dx, y - h), (x + dx, y + h)], s.stroke(BLACK, 1.0))
                });
        }
        chart
            .configure_series_labels()
            .legend_area_size(s.px(30.0))
            .margin(s.px(10.0))
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(s.font(TICK_FONT))
            .draw()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_stop_at_the_floor_instead_of_running_along_it() {
        // Down through the floor 0.01 between ω = 1 and 100 (log y from 1 to 10⁻⁴: the floor
        // at half way, ω = 10), then back up through it between 1000 and 10⁴.
        let p = [
            (1.0, 1.0),
            (100.0, 1e-4),
            (1000.0, 1e-5),
            (10000.0, 1.0),
            (100000.0, 2.0),
        ];
        let pieces = pieces_above(&p, 0.01);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0][0], (1.0, 1.0));
        let (x, y) = pieces[0][1];
        assert!((x - 10.0).abs() < 1e-9 && y == 0.01, "{x} {y}");
        // log y from 10⁻⁵ to 1 between 10³ and 10⁴: 0.01 is 3/5 of the way, ω = 10^(3.6).
        let (x, y) = pieces[1][0];
        assert!(
            (x - 10f64.powf(3.6)).abs() < 1e-6 * x && y == 0.01,
            "{x} {y}"
        );
        assert_eq!(&pieces[1][1..], &[(10000.0, 1.0), (100000.0, 2.0)]);
        // Nothing below the floor survives.
        assert!(pieces.iter().flatten().all(|&(_, y)| y >= 0.01));
        assert_eq!(pieces_above(&[(1.0, 2.0), (2.0, 3.0)], 0.01).len(), 1);
        assert!(pieces_above(&[(1.0, 1e-9), (2.0, 1e-9)], 0.01).is_empty());
    }
}
