//! Frequency response of a scenario's platoon: `|T_i(jω)|` of every HDV, `|T_A(jω)|` of every
//! CAV and the cumulative product `Π|T|` from the leader to the last vehicle, on log–log
//! axes. A wave at ω grows through follower i where `|T_i| > 1`; each HDV's exact critical
//! frequency ω_c (where its `|T_i|` falls back to 1) is marked on the line `|T| = 1`, and
//! ω̄ = max ω_c, the edge of the band the n* counts look at, is a vertical line.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::common::{file_name, finite_range, font, series_colour, CliError, ColorMap, Picture};
use super::scenario_analysis::ScenarioAnalysis;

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
}

impl GainPlot {
    pub fn from_file(path: &Path, title: Option<String>) -> Result<Self, CliError> {
        let s = ScenarioAnalysis::from_file(path)?;
        Ok(Self::from_analysis(&s, title))
    }

    pub fn from_analysis(s: &ScenarioAnalysis, title: Option<String>) -> GainPlot {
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
        let title = title.unwrap_or_else(|| {
            format!(
                "Frequency response |T(jω)| — {} ({})",
                s.name,
                file_name(Path::new(&s.file))
            )
        });
        GainPlot {
            omega_rad_s: a.omega_rad_s.clone(),
            hdv,
            cav,
            product,
            last_vehicle,
            first_vehicle,
            omega_bar_rad_s: a.omega_bar_rad_s,
            title,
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

/// Smallest magnitude shown: below, curves run along the bottom of the chart.
const FLOOR: f64 = 1e-3;

impl Picture for GainPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), CliError> {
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
        let clamp = move |y: f64| y.clamp(y_lo, y_hi);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((w_lo..w_hi).log_scale(), (y_lo..y_hi).log_scale())?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc("frequency ω (rad/s)")
            .y_desc("magnitude |T(jω)|")
            .label_style(font(14))
            .axis_desc_style(font(16))
            .draw()?;
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                [(w_lo, 1.0), (w_hi, 1.0)],
                6,
                4,
                grey.stroke_width(1),
            ))?
            .label("|T| = 1")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1))
            });
        let n = self.hdv.len();
        let labelled: Vec<usize> = if n <= 6 {
            (0..n).collect()
        } else {
            vec![0, n - 1]
        };
        for (i, c) in self.hdv.iter().enumerate() {
            let colour = Self::hdv_colour(i, n);
            let series = chart.draw_series(LineSeries::new(
                w.iter().zip(&c.abs_t).map(|(&x, &y)| (x, clamp(y))),
                colour.stroke_width(if n > 20 { 1 } else { 2 }),
            ))?;
            if labelled.contains(&i) {
                let label = match c.omega_critical_rad_s {
                    Some(wc) if wc > 0.0 => {
                        format!("HDV {}: |T_i|, ω_c = {:.4} rad/s", c.vehicle, wc)
                    }
                    _ => format!("HDV {}: |T_i| (stable at every ω)", c.vehicle),
                };
                series.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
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
                        .map(|&p| Circle::new(p, 4, BLACK.stroke_width(1))),
                )?
                .label("ω_c of each HDV")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.stroke_width(1)));
        }
        for (j, c) in self.cav.iter().enumerate() {
            let series = chart.draw_series(LineSeries::new(
                w.iter().zip(&c.abs_t).map(|(&x, &y)| (x, clamp(y))),
                BLACK.stroke_width(3),
            ))?;
            if j == 0 {
                let label = if self.cav.len() == 1 {
                    format!("CAV {}: |T_A|", c.vehicle)
                } else {
                    format!("CAVs: |T_A| ({} of them)", self.cav.len())
                };
                series.label(label).legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3))
                });
            }
        }
        let red = series_colour(3);
        if n + self.cav.len() > 1 {
            chart
                .draw_series(LineSeries::new(
                    w.iter().zip(&self.product).map(|(&x, &y)| (x, clamp(y))),
                    red.stroke_width(3),
                ))?
                .label(format!(
                    "Π|T|: vehicle {} to {} (leader → last)",
                    self.first_vehicle, self.last_vehicle
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(3))
                });
        }
        let wb = self.omega_bar_rad_s;
        if wb > w_lo && wb < w_hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(wb, y_lo), (wb, y_hi)],
                    8,
                    5,
                    BLACK.stroke_width(1),
                ))?
                .label(format!("max ω_c = {wb:.4} rad/s (ω̄)"))
                .legend(|(x, y)| {
                    PathElement::new(
                        vec![(x + 10, y - 7), (x + 10, y + 7)],
                        BLACK.stroke_width(1),
                    )
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(font(14))
            .draw()?;
        Ok(())
    }
}
