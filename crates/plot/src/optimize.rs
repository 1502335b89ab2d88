//! The paper's Fig. 2: n* over the gain grid of `stopgo optimize --json`, as three heatmaps
//! through the best point — k1×k2 at the best k3, k1×k3 at the best k2, k2×k3 at the best k1.
//! Infeasible triples (eq. 39–40, n* = −2) are grey, −1 (the CAV alone amplifies) dark; the
//! best point is marked.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Deserialize;

use crate::axes::tick_label;
use crate::colour::ColorMap;
use crate::font::CAPTION_FONT;
use crate::output::{Picture, Scale};
use crate::PlotError;

/// The fields of the `optimize --json` document the picture needs.
#[derive(Debug, Clone, Deserialize)]
pub struct OptimizeDoc {
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    pub k3: Vec<f64>,
    /// `[i1][i2][i3]`.
    pub n_star: Vec<Vec<Vec<i32>>>,
    #[serde(default)]
    pub best: Option<BestPoint>,
    /// The scenario's name (for the title).
    #[serde(default)]
    pub scenario: Option<String>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
pub struct BestPoint {
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub n_star: i32,
}

/// Infeasible gains (eq. 39–40 fail).
pub const INFEASIBLE: i32 = -2;
/// The CAV amplifies by itself (`S_0 > 0`).
pub const CAV_UNSTABLE: i32 = -1;

const INFEASIBLE_COLOUR: RGBColor = RGBColor(200, 200, 200);
const CAV_UNSTABLE_COLOUR: RGBColor = RGBColor(60, 60, 60);

/// One panel: n* over two gains with the third fixed.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Axis names (k1, k2 or k3) and values.
    pub x_name: &'static str,
    pub y_name: &'static str,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// The fixed gain and its value.
    pub fixed_name: &'static str,
    pub fixed_value: f64,
    /// `n[ix][iy]`.
    pub n: Vec<Vec<i32>>,
    /// Where the best point is, as grid indices.
    pub best: Option<(usize, usize)>,
}

/// Three panels and the colour scale.
#[derive(Debug, Clone)]
pub struct GainHeatmaps {
    pub panels: Vec<Panel>,
    /// Largest n* on the grid (at least 0).
    pub n_max: i32,
    pub title: String,
}

impl GainHeatmaps {
    pub fn from_file(path: &Path, title: Option<String>) -> Result<Self, PlotError> {
        let file = path.display().to_string();
        if !path.is_file() {
            return Err(PlotError::NoSuchFile { file });
        }
        let text = std::fs::read_to_string(path).map_err(|source| PlotError::Read {
            file: file.clone(),
            source,
        })?;
        let doc: OptimizeDoc = serde_json::from_str(&text).map_err(|e| PlotError::Input {
            file: file.clone(),
            message: format!("not an `stopgo optimize --json` document: {e}"),
        })?;
        Self::from_doc(&doc, &file, title)
    }

    pub fn from_doc(
        doc: &OptimizeDoc,
        file: &str,
        title: Option<String>,
    ) -> Result<Self, PlotError> {
        let bad = |message: String| PlotError::Input {
            file: file.to_string(),
            message,
        };
        let (n1, n2, n3) = (doc.k1.len(), doc.k2.len(), doc.k3.len());
        for (name, axis) in [("k1", &doc.k1), ("k2", &doc.k2), ("k3", &doc.k3)] {
            if axis.is_empty() {
                return Err(bad(format!("`{name}` is empty")));
            }
            if axis.iter().any(|v| !v.is_finite()) || axis.windows(2).any(|w| w[1] <= w[0]) {
                return Err(bad(format!("`{name}` must be finite and increasing")));
            }
        }
        if doc.n_star.len() != n1
            || doc
                .n_star
                .iter()
                .any(|a| a.len() != n2 || a.iter().any(|b| b.len() != n3))
        {
            return Err(bad(format!(
                "`n_star` must be {n1} × {n2} × {n3} (k1 × k2 × k3), indexed [i1][i2][i3]"
            )));
        }
        let cube = &doc.n_star;
        let index = match doc.best {
            Some(b) => [
                nearest(&doc.k1, b.k1),
                nearest(&doc.k2, b.k2),
                nearest(&doc.k3, b.k3),
            ],
            None => largest(cube),
        };
        let [b1, b2, b3] = index;
        let best_known = doc.best.is_some();
        let panels = vec![
            Panel {
                x_name: "k1",
                y_name: "k2",
                x: doc.k1.clone(),
                y: doc.k2.clone(),
                fixed_name: "k3",
                fixed_value: doc.k3[b3],
                n: (0..n1)
                    .map(|i| (0..n2).map(|j| cube[i][j][b3]).collect())
                    .collect(),
                best: best_known.then_some((b1, b2)),
            },
            Panel {
                x_name: "k1",
                y_name: "k3",
                x: doc.k1.clone(),
                y: doc.k3.clone(),
                fixed_name: "k2",
                fixed_value: doc.k2[b2],
                n: (0..n1)
                    .map(|i| (0..n3).map(|k| cube[i][b2][k]).collect())
                    .collect(),
                best: best_known.then_some((b1, b3)),
            },
            Panel {
                x_name: "k2",
                y_name: "k3",
                x: doc.k2.clone(),
                y: doc.k3.clone(),
                fixed_name: "k1",
                fixed_value: doc.k1[b1],
                n: (0..n2)
                    .map(|j| (0..n3).map(|k| cube[b1][j][k]).collect())
                    .collect(),
                best: best_known.then_some((b2, b3)),
            },
        ];
        let n_max = cube
            .iter()
            .flatten()
            .flatten()
            .copied()
            .max()
            .unwrap_or(0)
            .max(0);
        let title = title.unwrap_or_else(|| {
            // The scenario's name when the document has it, else its file.
            let name = doc.scenario.clone().unwrap_or_else(|| {
                Path::new(file)
                    .file_name()
                    .map_or_else(|| file.to_string(), |n| n.to_string_lossy().into_owned())
            });
            match doc.best {
                Some(b) => format!(
                    "Gain search n* — {name}: best (k1, k2, k3) = ({}, {}, {}), n* = {}",
                    short(b.k1),
                    short(b.k2),
                    short(b.k3),
                    b.n_star
                ),
                None => format!("Gain search n* — {name}: no feasible gains"),
            }
        });
        Ok(GainHeatmaps {
            panels,
            n_max,
            title,
        })
    }

    /// Colour of a count.
    pub fn colour(&self, n: i32) -> RGBColor {
        match n {
            INFEASIBLE => INFEASIBLE_COLOUR,
            n if n < 0 => CAV_UNSTABLE_COLOUR,
            n => ColorMap::COUNT.at(if self.n_max > 0 {
                f64::from(n) / f64::from(self.n_max)
            } else {
                0.0
            }),
        }
    }
}

/// Index of the grid value nearest `v`.
pub fn nearest(axis: &[f64], v: f64) -> usize {
    let mut best = 0;
    for (i, a) in axis.iter().enumerate() {
        if (a - v).abs() < (axis[best] - v).abs() {
            best = i;
        }
    }
    best
}

fn largest(cube: &[Vec<Vec<i32>>]) -> [usize; 3] {
    let mut best = ([0, 0, 0], i32::MIN);
    for (i, a) in cube.iter().enumerate() {
        for (j, b) in a.iter().enumerate() {
            for (k, &n) in b.iter().enumerate() {
                if n > best.1 {
                    best = ([i, j, k], n);
                }
            }
        }
    }
    best.0
}

/// Cell edges around grid values: midpoints inside, half a step beyond the ends.
pub fn cell_edges(values: &[f64]) -> Vec<f64> {
    match values {
        [] => Vec::new(),
        [v] => {
            let half = 0.5 * v.abs().max(1.0) * 0.1;
            vec![v - half, v + half]
        }
        _ => {
            let n = values.len();
            let mut edges = Vec::with_capacity(n + 1);
            edges.push(values[0] - 0.5 * (values[1] - values[0]));
            edges.extend(values.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            edges.push(values[n - 1] + 0.5 * (values[n - 1] - values[n - 2]));
            edges
        }
    }
}

fn short(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn unit(gain: &str) -> &'static str {
    // The spacing gain multiplies metres, the others m/s.
    if gain == "k1" {
        "1/s²"
    } else {
        "1/s"
    }
}

/// Width of the legend column, px at scale 1.
const LEGEND_WIDTH_PX: f64 = 130.0;

impl Picture for GainHeatmaps {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let body = root.titled(&self.title, s.font(CAPTION_FONT))?;
        let (w, _) = body.dim_in_pixel();
        let (panels_area, legend_area) =
            body.split_horizontally(w.saturating_sub(s.px(LEGEND_WIDTH_PX)));
        let areas = panels_area.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(&areas) {
            self.draw_panel(panel, area, s)?;
        }
        self.draw_legend(&legend_area, s)
    }
}

impl GainHeatmaps {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        p: &Panel,
        area: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let xe = cell_edges(&p.x);
        let ye = cell_edges(&p.y);
        let (Some(&x0), Some(&x1), Some(&y0), Some(&y1)) =
            (xe.first(), xe.last(), ye.first(), ye.last())
        else {
            return Ok(());
        };
        let caption = format!(
            "{} × {} at {} = {}",
            p.x_name,
            p.y_name,
            p.fixed_name,
            short(p.fixed_value)
        );
        let mut chart = ChartBuilder::on(area)
            .caption(caption, s.font(16.0))
            .margin(s.px(10.0))
            .x_label_area_size(s.px(45.0))
            .y_label_area_size(s.px(60.0))
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(format!("{} ({})", p.x_name, unit(p.x_name)))
            .y_desc(format!("{} ({})", p.y_name, unit(p.y_name)))
            .axis_style(BLACK.stroke_width(s.px(1.0)))
            .x_label_formatter(&|v: &f64| tick_label(*v))
            .y_label_formatter(&|v: &f64| tick_label(*v))
            .label_style(s.font(13.0))
            .axis_desc_style(s.font(15.0))
            .x_labels(6)
            .y_labels(6)
            .draw()?;
        // Vertical runs of one count become one rectangle.
        let mut cells = Vec::new();
        for (i, column) in p.n.iter().enumerate() {
            let mut j = 0;
            while j < column.len() {
                let mut end = j + 1;
                while end < column.len() && column[end] == column[j] {
                    end += 1;
                }
                cells.push(Rectangle::new(
                    [(xe[i], ye[j]), (xe[i + 1], ye[end])],
                    self.colour(column[j]).filled(),
                ));
                j = end;
            }
        }
        chart.draw_series(cells)?;
        if let Some((i, j)) = p.best {
            let at = (p.x[i], p.y[j]);
            chart.draw_series([
                Circle::new(at, s.px(7.0), WHITE.stroke_width(s.px(3.0))),
                Circle::new(at, s.px(7.0), BLACK.stroke_width(s.px(1.0))),
            ])?;
        }
        Ok(())
    }

    /// A bar of the counts, one box each: infeasible, −1, then 0..n_max.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let lo = f64::from(INFEASIBLE) - 0.5;
        let hi = f64::from(self.n_max) + 0.5;
        let n_max = self.n_max;
        // Ticks at the special counts, then about fifteen of 0..=n_max, and n_max itself.
        let step = (f64::from(n_max + 1) / 15.0).ceil().max(1.0) as i32;
        let shown = move |n: i32| n < 0 || n % step == 0 || n == n_max;
        let mut chart = ChartBuilder::on(area)
            .margin_top(s.px(40.0))
            .margin_bottom(s.px(55.0))
            .margin_right(s.px(10.0))
            .y_label_area_size(s.px(85.0))
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        // One tick per count (a span of n_max + 3 with as many labels gives a step of 1);
        // the formatter keeps the special counts and about fifteen others.
        let label = move |y: &f64| {
            let n = y.round() as i32;
            if (y - y.round()).abs() > 1e-6 || !shown(n) {
                return String::new();
            }
            match n {
                INFEASIBLE => "infeasible".to_string(),
                CAV_UNSTABLE => "−1 (CAV)".to_string(),
                n => n.to_string(),
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("n* (HDVs kept stable and safe)")
            .y_label_formatter(&label)
            .y_labels((n_max + 3) as usize)
            .label_style(s.font(13.0))
            .axis_desc_style(s.font(14.0))
            .draw()?;
        chart.draw_series((INFEASIBLE..=n_max).map(|n| {
            let y = f64::from(n);
            Rectangle::new([(0.0, y - 0.5), (1.0, y + 0.5)], self.colour(n).filled())
        }))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> OptimizeDoc {
        // n* = i1 + 2 i2 + 3 i3 except one infeasible corner.
        let mut n_star = vec![vec![vec![0; 4]; 3]; 2];
        for (i, a) in n_star.iter_mut().enumerate() {
            for (j, b) in a.iter_mut().enumerate() {
                for (k, c) in b.iter_mut().enumerate() {
                    *c = (i + 2 * j + 3 * k) as i32;
                }
            }
        }
        n_star[0][0][0] = INFEASIBLE;
        OptimizeDoc {
            k1: vec![0.0, 0.1],
            k2: vec![0.5, 1.0, 1.5],
            k3: vec![0.1, 0.2, 0.3, 0.4],
            n_star,
            best: Some(BestPoint {
                k1: 0.1,
                k2: 1.5,
                k3: 0.4,
                n_star: 14,
            }),
            scenario: None,
        }
    }

    #[test]
    fn panels_are_slices_through_the_best_point() {
        let h = GainHeatmaps::from_doc(&doc(), "opt.json", None).unwrap();
        assert_eq!(h.n_max, 1 + 4 + 9);
        let p = &h.panels[0]; // k1 × k2 at k3 = 0.4 (index 3)
        assert_eq!((p.fixed_name, p.fixed_value), ("k3", 0.4));
        assert_eq!(p.n[1][2], 1 + 4 + 9);
        assert_eq!(p.n[0][1], 2 + 9);
        assert_eq!(p.best, Some((1, 2)));
        let p = &h.panels[2]; // k2 × k3 at k1 = 0.1
        assert_eq!(p.n[0][0], 1);
        assert_eq!(p.best, Some((2, 3)));
        assert_eq!(h.colour(INFEASIBLE), INFEASIBLE_COLOUR);
        assert_eq!(h.colour(14), ColorMap::COUNT.at(1.0));
    }

    #[test]
    fn wrong_shapes_are_refused() {
        let mut d = doc();
        d.n_star[1].pop();
        assert!(matches!(
            GainHeatmaps::from_doc(&d, "x", None),
            Err(PlotError::Input { .. })
        ));
        let mut d = doc();
        d.k2 = vec![1.0, 0.5, 2.0];
        assert!(matches!(
            GainHeatmaps::from_doc(&d, "x", None),
            Err(PlotError::Input { .. })
        ));
    }

    #[test]
    fn edges_are_midpoints() {
        assert_eq!(cell_edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(nearest(&[0.0, 0.5, 1.0], 0.49), 1);
    }
}
