//! The time–space diagram: each vehicle's position against time, the line coloured by its
//! speed — the picture of a stop-and-go wave (a red band running backwards through the
//! platoon). On a ring positions wrap modulo the ring length; CAVs get a black outline.
//!
//! A file can hold far more samples than a picture has pixels, so steps are thinned while the
//! file streams: every `stride`-th is kept, the stride chosen from the file's length (read
//! from its last row) to keep at most `time_samples` — two or three pixels a sample — and
//! doubled if twice that many pile up anyway. At most `max_vehicles` lines are drawn (every
//! k-th vehicle, CAVs always). The colour scale runs from the 1st to the 99th
//! percentile of the drawn samples' speeds (faster and slower ones take the end colours), so
//! that a leader's swing or a start-up transient does not paint the platoon in one colour;
//! `--speed-min`/`--speed-max` fix it.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{tick_label, tick_labels, y_label_area_px};
use crate::colour::{ColorMap, Levels};
use crate::font::{CAPTION_FONT, DESC_FONT, TICK_FONT};
use crate::legend::{colour_bar_width_px, draw_colour_bar};
use crate::output::{Picture, Scale};
use crate::ranges::{colour_range, finite_range, padded_range, robust_range, SPEED_PERCENTILE};
use crate::run_csv::{is_cav, ring_length_from, RunCsv, TimeWindow};
use crate::PlotError;

/// How the diagram is made.
#[derive(Debug, Clone)]
pub struct TrajectoryOptions {
    /// Ring length, m; `None` infers it from vehicle 0's spacing (a ring) or draws an open road.
    pub ring_length_m: Option<f64>,
    /// Draw positions as they are, even on a ring.
    pub no_wrap: bool,
    pub window: TimeWindow,
    /// Most vehicle lines drawn.
    pub max_vehicles: usize,
    /// Samples kept per line, at least (between this and twice it).
    pub time_samples: usize,
    /// Fixed colour range, m/s (else the data's).
    pub speed_min_mps: Option<f64>,
    pub speed_max_mps: Option<f64>,
    /// Colour levels.
    pub levels: usize,
    pub title: Option<String>,
    pub x_label: Option<String>,
    pub y_label: Option<String>,
}

/// The thinned diagram, ready to draw.
#[derive(Debug, Clone)]
pub struct TrajectoryDiagram {
    /// Kept times, s.
    pub t_s: Vec<f64>,
    pub lines: Vec<VehicleLine>,
    /// Ring length when positions wrap, m.
    pub ring_length_m: Option<f64>,
    pub levels: Levels,
    /// The colour bar's label (says where its range comes from).
    pub speed_label: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
}

/// One vehicle's kept samples.
#[derive(Debug, Clone)]
pub struct VehicleLine {
    pub cav: bool,
    pub x_m: Vec<f64>,
    pub v_mps: Vec<f64>,
}

/// One drawn piece of a line: a run of segments of one colour level.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub level: usize,
    /// (t, position) points, s and m.
    pub points: Vec<(f64, f64)>,
}

impl TrajectoryDiagram {
    /// Reads and thins a trajectory CSV.
    pub fn from_file(path: &Path, options: &TrajectoryOptions) -> Result<Self, PlotError> {
        let mut run = RunCsv::open(path)?;
        // Taken out: the step callback cannot borrow `run` while it streams.
        let kinds = std::mem::take(&mut run.kinds);
        if let Some(l) = options.ring_length_m {
            if !(l.is_finite() && l > 0.0) {
                return Err(PlotError::RingLength { length_m: l });
            }
        }
        let target = options.time_samples.max(2);
        let mut stride = 1usize;
        let mut offered = 0usize;
        let mut t_s: Vec<f64> = Vec::new();
        let mut lines: Vec<VehicleLine> = Vec::new();
        let mut picks: Vec<usize> = Vec::new();
        let mut vehicle_stride = 1usize;
        let mut vehicle_count = 0usize;
        let mut inferred_ring: Option<f64> = None;
        // The last step is drawn even when thinning skips it, so every line reaches the end.
        let mut last: Option<(f64, Vec<(f64, f64)>)> = None;
        let max_vehicles = options.max_vehicles.max(1);
        run.for_each_step(options.window, |step, steps_in_window| {
            // Once the file's length is known (second step), sample at the stride that gives
            // at most `target` samples; doubling below stays as the guard.
            if let (1, Some(n)) = (offered, steps_in_window) {
                stride = stride.max(n.div_ceil(target));
            }
            if lines.is_empty() {
                vehicle_count = step.vehicle_ids.len();
                inferred_ring = ring_length_from(step);
                vehicle_stride = vehicle_count.div_ceil(max_vehicles).max(1);
                for (i, &id) in step.vehicle_ids.iter().enumerate() {
                    let cav = is_cav(&kinds, id);
                    if i % vehicle_stride == 0 || cav {
                        picks.push(i);
                        lines.push(VehicleLine {
                            cav,
                            x_m: Vec::new(),
                            v_mps: Vec::new(),
                        });
                    }
                }
            }
            let sample: Vec<(f64, f64)> = picks
                .iter()
                .map(|&i| (step.position_m[i], step.sample.speed_mps[i]))
                .collect();
            if offered.is_multiple_of(stride) {
                t_s.push(step.t_s);
                for (line, &(x, v)) in lines.iter_mut().zip(&sample) {
                    line.x_m.push(x);
                    line.v_mps.push(v);
                }
                if t_s.len() >= 2 * target {
                    keep_even(&mut t_s);
                    for line in &mut lines {
                        keep_even(&mut line.x_m);
                        keep_even(&mut line.v_mps);
                    }
                    stride *= 2;
                }
                last = None;
            } else {
                last = Some((step.t_s, sample));
            }
            offered += 1;
            Ok(())
        })?;
        if let Some((t, sample)) = last {
            t_s.push(t);
            for (line, &(x, v)) in lines.iter_mut().zip(&sample) {
                line.x_m.push(x);
                line.v_mps.push(v);
            }
        }
        let ring_length_m = if options.no_wrap {
            None
        } else {
            options.ring_length_m.or(inferred_ring)
        };
        let mut speeds: Vec<f64> = lines.iter().flat_map(|l| l.v_mps.iter().copied()).collect();
        let robust = robust_range(&mut speeds, SPEED_PERCENTILE);
        let (lo, hi) = colour_range(robust, options.speed_min_mps, options.speed_max_mps)?;
        let speed_label = speed_scale_label(options.speed_min_mps, options.speed_max_mps);
        let title = options.title.clone().unwrap_or_else(|| {
            let mut t = "Time–space diagram".to_string();
            if vehicle_stride > 1 {
                t.push_str(&format!(
                    " (1 in {vehicle_stride} of {vehicle_count} vehicles drawn)"
                ));
            }
            t
        });
        let y_label = options
            .y_label
            .clone()
            .unwrap_or_else(|| match ring_length_m {
                Some(l) => format!("position on the ring, x mod {} m (m)", trim_number(l)),
                None => "position x (m)".to_string(),
            });
        Ok(TrajectoryDiagram {
            t_s,
            lines,
            ring_length_m,
            levels: Levels::new(lo, hi, options.levels, ColorMap::SPEED),
            speed_label,
            title,
            x_label: options
                .x_label
                .clone()
                .unwrap_or_else(|| "time t (s)".to_string()),
            y_label,
        })
    }

    /// The pieces of one line: split where the colour level changes and where the position
    /// wraps on a ring (with the crossing time interpolated, so lines meet the edges).
    pub fn pieces(&self, line: &VehicleLine) -> Vec<Piece> {
        let mut pieces: Vec<Piece> = Vec::new();
        let n = line.x_m.len().min(self.t_s.len());
        let place = |x: f64| match self.ring_length_m {
            Some(l) => x.rem_euclid(l),
            None => x,
        };
        // Whether the last piece ends where the next segment starts.
        let mut joined = false;
        for k in 0..n.saturating_sub(1) {
            let (t0, t1) = (self.t_s[k], self.t_s[k + 1]);
            let (x0, x1) = (line.x_m[k], line.x_m[k + 1]);
            let level = self.levels.index(0.5 * (line.v_mps[k] + line.v_mps[k + 1]));
            let push =
                |pieces: &mut Vec<Piece>, joined: &mut bool, a: (f64, f64), b: (f64, f64)| {
                    match pieces.last_mut() {
                        Some(p) if *joined && p.level == level => p.points.push(b),
                        _ => pieces.push(Piece {
                            level,
                            points: vec![a, b],
                        }),
                    }
                    *joined = true;
                };
            match self.ring_length_m {
                None => push(&mut pieces, &mut joined, (t0, x0), (t1, x1)),
                Some(l) => {
                    let (lap0, lap1) = ((x0 / l).floor(), (x1 / l).floor());
                    let (y0, y1) = (place(x0), place(x1));
                    if lap1 == lap0 + 1.0 && x1 > x0 {
                        // One forward crossing of the seam at x = lap1·L.
                        let seam = lap1 * l;
                        let tc = t0 + (seam - x0) / (x1 - x0) * (t1 - t0);
                        push(&mut pieces, &mut joined, (t0, y0), (tc, l));
                        joined = false;
                        push(&mut pieces, &mut joined, (tc, 0.0), (t1, y1));
                    } else if lap1 != lap0 || (y1 - y0).abs() > 0.5 * l {
                        // Backwards over the seam, several laps in one sample, or a file whose
                        // positions already wrap: break the line rather than draw across.
                        joined = false;
                    } else {
                        push(&mut pieces, &mut joined, (t0, y0), (t1, y1));
                    }
                }
            }
        }
        pieces
    }

    fn position_range(&self) -> (f64, f64) {
        match self.ring_length_m {
            Some(l) => (0.0, l),
            None => {
                let r = finite_range(self.lines.iter().flat_map(|l| l.x_m.iter().copied()));
                let (lo, hi) = r.unwrap_or((0.0, 1.0));
                padded_range(lo, hi, 0.02)
            }
        }
    }
}

/// The colour bar's label: where the ends of its range come from.
pub fn speed_scale_label(min_mps: Option<f64>, max_mps: Option<f64>) -> String {
    match (min_mps, max_mps) {
        (Some(_), Some(_)) => "speed v (m/s)".to_string(),
        (None, None) => "speed v (m/s), 1st–99th percentile".to_string(),
        (Some(_), None) => "speed v (m/s), top: 99th percentile".to_string(),
        (None, Some(_)) => "speed v (m/s), bottom: 1st percentile".to_string(),
    }
}

/// Keeps the elements at even positions (every other one, from the first).
pub fn keep_even<T: Copy>(v: &mut Vec<T>) {
    let mut i = 0;
    v.retain(|_| {
        let keep = i % 2 == 0;
        i += 1;
        keep
    });
}

impl Picture for TrajectoryDiagram {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let (w, _) = root.dim_in_pixel();
        let (main, bar) =
            root.split_horizontally(w.saturating_sub(colour_bar_width_px(root, &self.levels, s)));
        let (t_lo, t_hi) = match (self.t_s.first(), self.t_s.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            (Some(&a), _) => (a - 0.5, a + 0.5),
            _ => (0.0, 1.0),
        };
        let (y_lo, y_hi) = self.position_range();
        let ticks = tick_labels(y_lo, y_hi, false);
        let x_area = s.px(45.0);
        let margin = s.px(12.0);
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, s.font(CAPTION_FONT))
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_label_area_px(&main, &ticks, s))
            .build_cartesian_2d(t_lo..t_hi, y_lo..y_hi)?;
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
        let width = if self.lines.len() <= 40 { 2.0 } else { 1.0 };
        let mut cav_labelled = false;
        for line in &self.lines {
            let pieces = self.pieces(line);
            if line.cav {
                // Outline first: the coloured line on top keeps its speed colour.
                let outline = BLACK.stroke_width(s.px(width + 3.0));
                for (j, p) in pieces.iter().enumerate() {
                    let series =
                        chart.draw_series(LineSeries::new(p.points.iter().copied(), outline))?;
                    if !cav_labelled && j == 0 {
                        cav_labelled = true;
                        let (len, legend) = (s.ipx(20.0), BLACK.stroke_width(s.px(4.0)));
                        series.label("CAV (black outline)").legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + len, y)], legend)
                        });
                    }
                }
            }
            for p in pieces {
                let colour = self.levels.colour(p.level);
                chart.draw_series(LineSeries::new(p.points, s.stroke(colour, width)))?;
            }
        }
        if cav_labelled {
            chart
                .configure_series_labels()
                .legend_area_size(s.px(30.0))
                .margin(s.px(10.0))
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(s.font(TICK_FONT))
                .draw()?;
        }
        // Level with the chart: below the caption, above the x labels.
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

/// A length for a label: no trailing zeros.
pub fn trim_number(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
