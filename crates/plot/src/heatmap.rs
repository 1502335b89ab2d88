//! Speed as a heatmap, vehicle against time: a wave is a diagonal band running down the
//! platoon (vehicle 0, the front, is at the top).
//!
//! Cells are means: time bins of `stride` steps (the stride chosen from the file's length to
//! give at most `time_bins` bins, and doubled, merging neighbouring bins, if twice that many
//! pile up anyway), and when there are more vehicles than rows, rows of neighbouring vehicles. Along a row, cells of one colour level
//! are drawn as one rectangle, which keeps vector output small.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{tick_label, y_label_area_px};
use crate::colour::{ColorMap, Levels};
use crate::font::{CAPTION_FONT, DESC_FONT, TICK_FONT};
use crate::legend::{colour_bar_width_px, draw_colour_bar};
use crate::output::{Picture, Scale};
use crate::ranges::{colour_range, robust_range, SPEED_PERCENTILE};
use crate::run_csv::{RunCsv, TimeWindow};
use crate::trajectory::speed_scale_label;
use crate::PlotError;

/// How the heatmap is made.
#[derive(Debug, Clone)]
pub struct HeatmapOptions {
    pub window: TimeWindow,
    /// Time bins wanted, at least (between this and twice it).
    pub time_bins: usize,
    /// Most rows; more vehicles are averaged in groups.
    pub max_rows: usize,
    pub speed_min_mps: Option<f64>,
    pub speed_max_mps: Option<f64>,
    pub levels: usize,
    pub title: Option<String>,
    pub x_label: Option<String>,
    pub y_label: Option<String>,
}

/// One time bin: mean speed of each row over its steps.
#[derive(Debug, Clone)]
pub struct TimeBin {
    /// First and last time in the bin, s.
    pub t_first_s: f64,
    pub t_last_s: f64,
    pub steps: usize,
    /// Sum over the bin's steps of each row's mean speed, m/s.
    pub speed_sum_mps: Vec<f64>,
}

impl TimeBin {
    pub fn mean_mps(&self, row: usize) -> f64 {
        self.speed_sum_mps[row] / self.steps as f64
    }
}

/// The binned heatmap, ready to draw.
#[derive(Debug, Clone)]
pub struct SpeedHeatmap {
    pub bins: Vec<TimeBin>,
    /// Sampling interval of the file, s (a bin covers `[t_first, t_last + dt)`).
    pub dt_s: f64,
    /// For each row, its vehicles as positions in the file's order: `[first, end)`.
    pub rows: Vec<(usize, usize)>,
    pub vehicle_ids: Vec<u64>,
    pub levels: Levels,
    pub speed_label: String,
    pub title: String,
    pub x_label: Option<String>,
    pub y_label: Option<String>,
}

impl SpeedHeatmap {
    pub fn from_file(path: &Path, options: &HeatmapOptions) -> Result<Self, PlotError> {
        let mut run = RunCsv::open(path)?;
        let target = options.time_bins.max(2);
        let mut stride = 1usize;
        let mut bins: Vec<TimeBin> = Vec::new();
        let mut rows: Vec<(usize, usize)> = Vec::new();
        let mut vehicle_ids: Vec<u64> = Vec::new();
        let mut dt_s = f64::NAN;
        let mut offered = 0usize;
        run.for_each_step(options.window, |step, steps_in_window| {
            // The file's length is known from the second step: bins of the stride that gives
            // at most `target` of them; merging below stays as the guard.
            if let (1, Some(n)) = (offered, steps_in_window) {
                stride = stride.max(n.div_ceil(target));
            }
            offered += 1;
            if rows.is_empty() {
                vehicle_ids = step.vehicle_ids.to_vec();
                rows = group_rows(vehicle_ids.len(), options.max_rows.max(1));
            }
            if let Some(dt) = step.sample_interval_s {
                dt_s = dt;
            }
            let row_means: Vec<f64> = rows
                .iter()
                .map(|&(a, b)| step.sample.speed_mps[a..b].iter().sum::<f64>() / (b - a) as f64)
                .collect();
            // The range of the cells drawn, so the bar matches what is seen.
            match bins.last_mut() {
                Some(bin) if bin.steps < stride => {
                    bin.steps += 1;
                    bin.t_last_s = step.t_s;
                    for (s, m) in bin.speed_sum_mps.iter_mut().zip(&row_means) {
                        *s += m;
                    }
                }
                _ => {
                    bins.push(TimeBin {
                        t_first_s: step.t_s,
                        t_last_s: step.t_s,
                        steps: 1,
                        speed_sum_mps: row_means,
                    });
                    if bins.len() > 2 * target {
                        bins = merge_pairs(std::mem::take(&mut bins));
                        stride *= 2;
                    }
                }
            }
            Ok(())
        })?;
        // The range of the cells drawn, so the bar matches what is seen.
        let mut cells: Vec<f64> = bins
            .iter()
            .flat_map(|bin| (0..rows.len()).map(|r| bin.mean_mps(r)))
            .collect();
        let speed_range = robust_range(&mut cells, SPEED_PERCENTILE);
        if !dt_s.is_finite() {
            dt_s = 1.0;
        }
        let (lo, hi) = colour_range(speed_range, options.speed_min_mps, options.speed_max_mps)?;
        let title = options.title.clone().unwrap_or_else(|| {
            let mut t = "Speed heatmap".to_string();
            if rows.len() < vehicle_ids.len() {
                t.push_str(&format!(
                    " ({} vehicles in {} rows)",
                    vehicle_ids.len(),
                    rows.len()
                ));
            }
            t
        });
        Ok(SpeedHeatmap {
            bins,
            dt_s,
            rows,
            vehicle_ids,
            levels: Levels::new(lo, hi, options.levels, ColorMap::SPEED),
            speed_label: speed_scale_label(options.speed_min_mps, options.speed_max_mps),
            title,
            x_label: options.x_label.clone(),
            y_label: options.y_label.clone(),
        })
    }

    /// Rectangles to draw: `(t_from, t_to, row, level)`, one per run of equal levels in a row.
    pub fn runs(&self) -> Vec<(f64, f64, usize, usize)> {
        let mut out = Vec::new();
        for row in 0..self.rows.len() {
            let mut current: Option<(f64, f64, usize)> = None;
            for bin in &self.bins {
                let level = self.levels.index(bin.mean_mps(row));
                let (from, to) = (bin.t_first_s, bin.t_last_s + self.dt_s);
                current = match current {
                    Some((a, _, l)) if l == level => Some((a, to, l)),
                    Some((a, b, l)) => {
                        out.push((a, b, row, l));
                        Some((from, to, level))
                    }
                    None => Some((from, to, level)),
                };
            }
            if let Some((a, b, l)) = current {
                out.push((a, b, row, l));
            }
        }
        out
    }
}

/// Splits `n` vehicles into at most `max_rows` rows of neighbours, as equal as can be.
pub fn group_rows(n: usize, max_rows: usize) -> Vec<(usize, usize)> {
    let rows = n.min(max_rows).max(1);
    (0..rows)
        .map(|r| (r * n / rows, (r + 1) * n / rows))
        .filter(|(a, b)| b > a)
        .collect()
}

/// Merges neighbouring bins two by two (a last odd bin stays alone).
fn merge_pairs(bins: Vec<TimeBin>) -> Vec<TimeBin> {
    let mut out: Vec<TimeBin> = Vec::with_capacity(bins.len() / 2 + 1);
    for (i, bin) in bins.into_iter().enumerate() {
        if i % 2 == 1 {
            if let Some(prev) = out.last_mut() {
                prev.steps += bin.steps;
                prev.t_last_s = bin.t_last_s;
                for (s, b) in prev.speed_sum_mps.iter_mut().zip(&bin.speed_sum_mps) {
                    *s += b;
                }
                continue;
            }
        }
        out.push(bin);
    }
    out
}

impl Picture for SpeedHeatmap {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let (w, _) = root.dim_in_pixel();
        let (main, bar) =
            root.split_horizontally(w.saturating_sub(colour_bar_width_px(root, &self.levels, s)));
        let t_lo = self.bins.first().map_or(0.0, |b| b.t_first_s);
        let t_hi = self.bins.last().map_or(1.0, |b| b.t_last_s + self.dt_s);
        let n = self.vehicle_ids.len().max(1);
        // Rows are centred on their vehicle's position in the file, vehicle 0 on top.
        let y_top = -0.5;
        let y_bottom = n as f64 - 0.5;
        let ids = &self.vehicle_ids;
        let widest: Vec<String> = ids
            .iter()
            .max()
            .map(|m| m.to_string())
            .into_iter()
            .collect();
        let (margin, x_area) = (s.px(12.0), s.px(45.0));
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, s.font(CAPTION_FONT))
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_label_area_px(&main, &widest, s))
            .build_cartesian_2d(t_lo..t_hi, y_bottom..y_top)?;
        let contiguous = ids.iter().enumerate().all(|(i, &id)| id == i as u64);
        let label = |y: &f64| {
            let i = y.round();
            if (y - i).abs() > 1e-6 || i < 0.0 {
                return String::new();
            }
            match ids.get(i as usize) {
                Some(id) => id.to_string(),
                None => String::new(),
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .axis_style(BLACK.stroke_width(s.px(1.0)))
            .x_desc(self.x_label.as_deref().unwrap_or("time t (s)"))
            .y_desc(self.y_label.as_deref().unwrap_or(if contiguous {
                "vehicle"
            } else {
                "vehicle id (file order)"
            }))
            .x_label_formatter(&|v: &f64| tick_label(*v))
            .y_label_formatter(&label)
            .y_labels(n.min(20))
            .label_style(s.font(TICK_FONT))
            .axis_desc_style(s.font(DESC_FONT))
            .draw()?;
        let runs = self.runs();
        chart.draw_series(runs.iter().map(|&(a, b, row, level)| {
            let (first, end) = self.rows[row];
            Rectangle::new(
                [(a, first as f64 - 0.5), (b, end as f64 - 0.5)],
                self.levels.colour(level).filled(),
            )
        }))?;
        draw_colour_bar(
            &bar,
            &self.levels,
            &self.speed_label,
            s.px(45.0),
            margin + x_area,
            s,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_cover_every_vehicle_once() {
        assert_eq!(
            group_rows(5, 10),
            vec![(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
        );
        let rows = group_rows(1000, 240);
        assert_eq!(rows.len(), 240);
        assert_eq!(rows[0].0, 0);
        assert_eq!(rows[239].1, 1000);
        assert!(rows.windows(2).all(|w| w[0].1 == w[1].0));
    }

    #[test]
    fn merging_keeps_sums_and_times() {
        let bin = |t: f64, s: f64| TimeBin {
            t_first_s: t,
            t_last_s: t,
            steps: 1,
            speed_sum_mps: vec![s],
        };
        let merged = merge_pairs(vec![bin(0.0, 1.0), bin(1.0, 3.0), bin(2.0, 5.0)]);
        assert_eq!(merged.len(), 2);
        assert_eq!(
            (merged[0].t_first_s, merged[0].t_last_s, merged[0].steps),
            (0.0, 1.0, 2)
        );
        assert_eq!(merged[0].mean_mps(0), 2.0);
        assert_eq!(merged[1].mean_mps(0), 5.0);
    }
}
