//! The paper's Fig. 3: how many HDVs behind one CAV stay string stable, `n_stable(ω)`, and
//! within the spacing budget η, `n_safe(ω)`, frequency by frequency — one colour per scenario,
//! `n_stable` solid, `n_safe` dashed, each scenario's ω̄ dotted. The scenario's n* is the
//! smallest of both below its ω̄.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::y_label_area_px;
use crate::colour::{series_colour, series_dash};
use crate::font::{CAPTION_FONT, DESC_FONT, TICK_FONT};
use crate::gain::Labels;
use crate::output::{Picture, Scale};
use crate::ranges::finite_range;
use crate::scenario_analysis::ScenarioAnalysis;
use crate::PlotError;

/// One scenario's curves.
#[derive(Debug, Clone)]
pub struct NstarCurves {
    /// Legend name: the scenario's `name` (with its file when two share a name).
    pub name: String,
    pub omega_rad_s: Vec<f64>,
    pub n_stable: Vec<i32>,
    pub n_safe: Vec<i32>,
    pub omega_bar_rad_s: f64,
    pub n_star: i32,
    /// HDVs counted behind the CAV (the most either count can reach).
    pub chain_hdvs: usize,
    pub eta: f64,
}

/// The figure.
#[derive(Debug, Clone)]
pub struct NstarFigure {
    pub scenarios: Vec<NstarCurves>,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
}

impl NstarCurves {
    pub fn from_analysis(s: &ScenarioAnalysis) -> Result<Self, PlotError> {
        let a = &s.analysis;
        let (Some(n_stable), Some(n_safe), Some(n_star)) = (&a.n_stable, &a.n_safe, a.n_star)
        else {
            return Err(PlotError::Input {
                file: s.file.clone(),
                message: format!(
                    "scenario `{}` has no CAV: n_stable and n_safe count the HDVs behind the first CAV",
                    s.name
                ),
            });
        };
        Ok(NstarCurves {
            name: s.name.clone(),
            omega_rad_s: a.omega_rad_s.clone(),
            n_stable: n_stable.clone(),
            n_safe: n_safe.clone(),
            omega_bar_rad_s: a.omega_bar_rad_s,
            n_star,
            chain_hdvs: a.chain_hdvs.len(),
            eta: a.eta,
        })
    }
}

impl NstarFigure {
    pub fn from_files(paths: &[PathBuf], labels: &Labels) -> Result<Self, PlotError> {
        if paths.is_empty() {
            return Err(PlotError::NoScenario);
        }
        let mut scenarios = Vec::with_capacity(paths.len());
        let mut files = Vec::with_capacity(paths.len());
        for p in paths {
            let s = ScenarioAnalysis::from_file(p)?;
            scenarios.push(NstarCurves::from_analysis(&s)?);
            files.push(s.file);
        }
        // Two scenarios of one name would share a legend entry: tell them apart by file.
        let names: Vec<String> = scenarios.iter().map(|s| s.name.clone()).collect();
        for (s, file) in scenarios.iter_mut().zip(&files) {
            if names.iter().filter(|n| **n == s.name).count() > 1 {
                let short = Path::new(file)
                    .file_name()
                    .map_or(file.clone(), |f| f.to_string_lossy().into_owned());
                s.name = format!("{} ({short})", s.name);
            }
        }
        let title = labels.title.clone().unwrap_or_else(|| {
            "HDVs one CAV keeps stable and safe: n_stable(ω), n_safe(ω)".to_string()
        });
        Ok(NstarFigure {
            scenarios,
            title,
            x_label: labels
                .x
                .clone()
                .unwrap_or_else(|| "frequency ω (rad/s)".into()),
            y_label: labels
                .y
                .clone()
                .unwrap_or_else(|| "HDVs behind the CAV, n".into()),
        })
    }
}

impl Picture for NstarFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let omegas = || {
            self.scenarios
                .iter()
                .flat_map(|s| s.omega_rad_s.iter().copied())
        };
        let (w_lo, w_hi) = finite_range(omegas().filter(|&w| w > 0.0)).unwrap_or((1e-3, 2.0));
        let counts = || {
            self.scenarios
                .iter()
                .flat_map(|s| s.n_stable.iter().chain(&s.n_safe).copied())
        };
        let n_lo = counts().min().unwrap_or(0).min(0);
        let n_hi = counts().max().unwrap_or(1).max(1);
        let span = f64::from(n_hi - n_lo);
        let (y_lo, y_hi) = (
            f64::from(n_lo) - 0.04 * span - 0.5,
            f64::from(n_hi) + 0.12 * span + 0.5,
        );
        let ticks = [n_lo.to_string(), n_hi.to_string()];
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, s.font(CAPTION_FONT))
            .margin(s.px(12.0))
            .x_label_area_size(s.px(45.0))
            .y_label_area_size(y_label_area_px(root, &ticks, s))
            .build_cartesian_2d((w_lo..w_hi).log_scale(), y_lo..y_hi)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215).stroke_width(s.px(1.0)))
            .axis_style(BLACK.stroke_width(s.px(1.0)))
            .x_label_formatter(&|v: &f64| crate::axes::tick_label(*v))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .y_label_formatter(&|y: &f64| {
                if (y - y.round()).abs() < 1e-9 {
                    format!("{y:.0}")
                } else {
                    String::new()
                }
            })
            .label_style(s.font(TICK_FONT))
            .axis_desc_style(s.font(DESC_FONT))
            .draw()?;
        let sc = s;
        let (len, short) = (s.ipx(24.0), s.ipx(9.0));
        let line = sc.px(2.0);
        for (i, s) in self.scenarios.iter().enumerate() {
            let colour = series_colour(i);
            let style = colour.stroke_width(line);
            // Past 20 scenarios colours repeat: n_stable is then dotted, told apart by shape.
            let (solid_dash, solid_gap) =
                series_dash(i).map_or((0, 0), |(d, g)| (sc.px(d), sc.px(g)));
            let points = |n: &[i32]| -> Vec<(f64, f64)> {
                s.omega_rad_s
                    .iter()
                    .zip(n)
                    .filter(|(w, _)| **w > 0.0)
                    .map(|(&w, &n)| (w, f64::from(n)))
                    .collect()
            };
            let stable = if solid_dash == 0 {
                chart.draw_series(LineSeries::new(points(&s.n_stable), style))?
            } else {
                chart.draw_series(DashedLineSeries::new(
                    points(&s.n_stable),
                    solid_dash,
                    solid_gap,
                    style,
                ))?
            };
            stable
                .label(format!(
                    "{}: n_stable (n* = {} of {} HDVs)",
                    s.name, s.n_star, s.chain_hdvs
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], style));
            chart
                .draw_series(DashedLineSeries::new(
                    points(&s.n_safe),
                    sc.px(7.0),
                    sc.px(4.0),
                    style,
                ))?
                .label(format!("{}: n_safe (η = {})", s.name, s.eta))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + short, y)], style));
            let wb = s.omega_bar_rad_s;
            if wb > w_lo && wb < w_hi {
                chart.draw_series(DashedLineSeries::new(
                    [(wb, y_lo), (wb, y_hi)],
                    sc.px(2.0),
                    sc.px(4.0),
                    sc.stroke(colour, 1.0),
                ))?;
            }
        }
        chart
            .configure_series_labels()
            .legend_area_size(sc.px(30.0))
            .margin(sc.px(10.0))
            // The low-frequency corner is empty: every count saturates there.
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(sc.font(TICK_FONT))
            .draw()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference's homogeneous population with delay (fig3_recommended.json,
    /// `homo_delay`): 60 mean FVDM drivers behind the CAV (0, 1, 0.5). The curves the figure
    /// draws must be the oracle's n_stable(ω) and n_safe(ω) at every one of its 500 points.
    #[test]
    fn curves_are_the_oracle_fig3_counts() {
        let r = stopgo_testdata::reference("fig3_recommended.json");
        let s = &r["scenarios"]["homo_delay"];
        let scenario = r#"{"format": 1, "name": "homo-delay", "equilibrium_speed_mps": 20.1168,
          "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5,
             "lambda2_s": 1.125, "lambda3_m": 7.0}},
            {"type": "hdv", "count": 60, "model": {"type": "fvdm", "alpha_per_s": 0.04,
             "beta_per_s": 0.185, "tau_s": 1.0, "spacing_m": 30.125}}],
          "time": {"dt_s": 0.05, "duration_s": 10},
          "analysis": {"eta": 2.0, "omega_rad_s": {"geomspace": [0.001, 2.0, 500]}}}"#;
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("homo.json");
        std::fs::write(&path, scenario).unwrap();
        let fig = NstarFigure::from_files(&[path], &Labels::default()).unwrap();
        let c = &fig.scenarios[0];
        let want = |key: &str| -> Vec<i32> {
            s[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_i64().unwrap() as i32)
                .collect()
        };
        assert_eq!(c.n_stable, want("n_stable"));
        assert_eq!(c.n_safe, want("n_se"));
        assert_eq!(c.n_star, s["scalar"]["n_star"].as_i64().unwrap() as i32);
        assert!((c.omega_bar_rad_s - s["omega_bar"].as_f64().unwrap()).abs() < 1e-9);
        let omega: Vec<f64> = r["omega"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(c.omega_rad_s.len(), omega.len());
        assert!(c
            .omega_rad_s
            .iter()
            .zip(&omega)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * b));
        assert_eq!(c.chain_hdvs, 60);
    }
}
