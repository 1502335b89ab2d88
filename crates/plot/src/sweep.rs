//! Line charts of a sweep CSV (one row a run): one column against another, one line per value of a
//! grouping column. Every row is a marker; the line joins the mean at each x, so repeated
//! runs (seeds) show their spread around it. `true`/`false` cells count as 1/0, empty cells
//! are missing: a row without x is left out; a row with x but without y (a run that collided
//! has no amplification) is a cross on the bottom edge, and the line breaks there, since a
//! mean over the runs that have a value would claim one that does not exist.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{axis_label, tick_label, tick_labels, value_label, y_label_area_px};
use crate::colour::{series_colour, series_dash};
use crate::error::{PlotError, SweepColumn};
use crate::font::{CAPTION_FONT, DESC_FONT, TICK_FONT};
use crate::legend::quietest_corner;
use crate::output::{Picture, Scale};
use crate::ranges::{finite_range, padded_range, split_at_gaps};

/// What to draw.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub x: String,
    pub y: String,
    pub group: Option<String>,
    pub log_x: bool,
    pub log_y: bool,
    pub title: Option<String>,
    /// Axis labels instead of the columns' (see [`axis_label`]).
    pub x_label: Option<String>,
    pub y_label: Option<String>,
}

/// One line: its rows' points and the mean at each x.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSeries {
    /// `group = value`, or empty without a group.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Mean y at each x, NaN where a row at that x has no y (the line breaks there).
    pub means: Vec<(f64, f64)>,
    /// x of the rows without a y.
    pub missing: Vec<f64>,
}

/// The chart, ready to draw.
#[derive(Debug, Clone)]
pub struct SweepChart {
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<SweepSeries>,
    pub log_x: bool,
    pub log_y: bool,
    pub title: String,
    /// Rows without an x or a y (or ≤ 0 on a log axis): not drawn as a point.
    pub skipped_rows: usize,
}

/// A parsed CSV: header and cells.
#[derive(Debug, Clone)]
pub struct Table {
    pub header: Vec<String>,
    /// (line number, cells).
    pub rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or("empty file (expected a header line)")?;
        let header = header.strip_prefix('\u{feff}').unwrap_or(header);
        let header: Vec<String> = split_csv_line(header)
            .into_iter()
            .map(|c| c.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (line, text) in lines {
            let cells = split_csv_line(text);
            if cells.len() != header.len() {
                return Err(format!(
                    "line {line}: {} fields, but the header has {}",
                    cells.len(),
                    header.len()
                ));
            }
            rows.push((line, cells));
        }
        Ok(Table { header, rows })
    }

    /// The column called `name`: exactly, else the one column whose name ends in `/name`
    /// (so `--x tau_s` finds `/vehicles/1/model/tau_s`).
    pub fn column(&self, name: &str) -> Result<usize, String> {
        if let Some(i) = self.header.iter().position(|h| h == name) {
            return Ok(i);
        }
        let suffix = format!("/{}", name.trim_start_matches('/'));
        let matches: Vec<usize> = (0..self.header.len())
            .filter(|&i| self.header[i].ends_with(&suffix))
            .collect();
        match matches.as_slice() {
            [i] => Ok(*i),
            [] => Err(format!(
                "no column `{name}`; the columns are: {}",
                self.header.join(", ")
            )),
            _ => Err(format!(
                "`{name}` matches several columns ({}): give the whole name",
                matches
                    .iter()
                    .map(|&i| self.header[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

/// Fields of one CSV line; double quotes around a field protect commas, `""` is a quote.
pub fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if field.trim().is_empty() => {
                field.clear();
                quoted = true;
            }
            (',', false) => out.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    out.push(field);
    out
}

/// A cell as a number: `true`/`false` are 1/0, empty is missing.
fn cell_value(cell: &str) -> Result<Option<f64>, ()> {
    let cell = cell.trim();
    if cell.is_empty() || cell.eq_ignore_ascii_case("null") {
        return Ok(None);
    }
    if cell.eq_ignore_ascii_case("true") {
        return Ok(Some(1.0));
    }
    if cell.eq_ignore_ascii_case("false") {
        return Ok(Some(0.0));
    }
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        // An infinite value cannot be placed on an axis: missing, like an empty cell.
        Ok(_) => Ok(None),
        Err(_) => Err(()),
    }
}

impl SweepChart {
    pub fn from_file(path: &Path, options: &SweepOptions) -> Result<Self, PlotError> {
        let file = path.display().to_string();
        if !path.is_file() {
            return Err(PlotError::NoSuchFile { file });
        }
        let text = std::fs::read_to_string(path).map_err(|source| PlotError::Read {
            file: file.clone(),
            source,
        })?;
        let table = Table::parse(&text).map_err(|message| PlotError::Input {
            file: file.clone(),
            message,
        })?;
        Self::from_table(&table, &file, options)
    }

    pub fn from_table(
        table: &Table,
        file: &str,
        options: &SweepOptions,
    ) -> Result<Self, PlotError> {
        let bad = |message: String| PlotError::Input {
            file: file.to_string(),
            message,
        };
        let column = |name: &str, which: SweepColumn| {
            table.column(name).map_err(|message| PlotError::Column {
                file: file.to_string(),
                which,
                message,
            })
        };
        let xi = column(&options.x, SweepColumn::X)?;
        let yi = column(&options.y, SweepColumn::Y)?;
        let gi = match &options.group {
            Some(g) => Some(column(g, SweepColumn::Group)?),
            None => None,
        };
        // Group key: numeric groups sort by value, others by text.
        // Per group: (x, y) of each row with an x; y NaN when it has none.
        let mut groups: BTreeMap<GroupKey, Vec<(f64, f64)>> = BTreeMap::new();
        let mut skipped_rows = 0;
        for (line, cells) in &table.rows {
            let value = |i: usize| {
                cell_value(&cells[i]).map_err(|()| {
                    bad(format!(
                        "line {line}: column `{}`: `{}` is not a number",
                        table.header[i],
                        cells[i].trim()
                    ))
                })
            };
            let (x, y) = (value(xi)?, value(yi)?);
            let Some(x) = x.filter(|&x| !(options.log_x && x <= 0.0)) else {
                skipped_rows += 1;
                continue;
            };
            let y = match y.filter(|&y| !(options.log_y && y <= 0.0)) {
                Some(y) => y,
                None => {
                    skipped_rows += 1;
                    f64::NAN
                }
            };
            let key = match gi {
                Some(g) => GroupKey::of(cells[g].trim()),
                None => GroupKey::Text(String::new()),
            };
            groups.entry(key).or_default().push((x, y));
        }
        if !groups.values().flatten().any(|p| p.1.is_finite()) {
            return Err(bad(format!(
                "no row has both `{}` and `{}` ({skipped_rows} rows without one)",
                table.header[xi], table.header[yi]
            )));
        }
        let series = groups
            .into_iter()
            .map(|(key, mut rows)| {
                rows.sort_by(|a, b| a.0.total_cmp(&b.0));
                let means = means_by_x(&rows);
                let label = match gi {
                    Some(g) => value_label(&table.header[g], key.text()),
                    None => String::new(),
                };
                let (points, missing): (Vec<_>, Vec<_>) =
                    rows.iter().copied().partition(|p| p.1.is_finite());
                SweepSeries {
                    label,
                    points,
                    means,
                    missing: missing.into_iter().map(|p| p.0).collect(),
                }
            })
            .collect();
        let (x_label, y_label) = (
            options
                .x_label
                .clone()
                .unwrap_or_else(|| axis_label(&table.header[xi])),
            options
                .y_label
                .clone()
                .unwrap_or_else(|| axis_label(&table.header[yi])),
        );
        // The columns' names without their units: the axes carry those.
        let title = options.title.clone().unwrap_or_else(|| {
            let name = |c: &str| {
                let l = axis_label(c);
                match l.rfind(" (") {
                    Some(i) if l.ends_with(')') => l[..i].to_string(),
                    _ => l,
                }
            };
            let y = name(&table.header[yi]);
            let mut y = y.chars();
            let first = y.next().map(|c| c.to_uppercase().collect::<String>());
            format!(
                "{}{} against {}",
                first.unwrap_or_default(),
                y.as_str(),
                name(&table.header[xi])
            )
        });
        Ok(SweepChart {
            x_label,
            y_label,
            series,
            log_x: options.log_x,
            log_y: options.log_y,
            title,
            skipped_rows,
        })
    }
}

#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum GroupKey {
    // Numbers first, by value (total order on the bits of an f64 key made orderable).
    Number(OrderedF64, String),
    Text(String),
}

impl GroupKey {
    fn of(text: &str) -> GroupKey {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => GroupKey::Number(OrderedF64(v), text.to_string()),
            _ => GroupKey::Text(text.to_string()),
        }
    }

    fn text(&self) -> &str {
        match self {
            GroupKey::Number(_, t) | GroupKey::Text(t) => t,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct OrderedF64(f64);
impl Eq for OrderedF64 {}
impl PartialOrd for OrderedF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrderedF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Mean y at each distinct x of points sorted by x: NaN if any y there is NaN.
pub fn means_by_x(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for &(x, y) in points {
        match out.last_mut() {
            Some((lx, sum, n)) if *lx == x => {
                *sum += y;
                *n += 1;
            }
            _ => out.push((x, y, 1)),
        }
    }
    out.into_iter()
        .map(|(x, sum, n)| (x, sum / n as f64))
        .collect()
}

impl Picture for SweepChart {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), PlotError> {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        // The crosses of missing values are on the x axis too.
        let missing = self.series.iter().flat_map(|s| s.missing.iter().copied());
        let (x_lo, x_hi) = finite_range(all().map(|p| p.0).chain(missing)).unwrap_or((0.0, 1.0));
        let (y_lo, y_hi) = finite_range(all().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let (x0, x1) = if self.log_x {
            log_range(x_lo, x_hi)
        } else {
            padded_range(x_lo, x_hi, 0.03)
        };
        let (y0, y1) = if self.log_y {
            log_range(y_lo, y_hi)
        } else {
            padded_range(y_lo, y_hi, 0.05)
        };
        let fraction = |v: f64, lo: f64, hi: f64, log: bool| {
            if log {
                (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
            } else {
                (v - lo) / (hi - lo)
            }
        };
        let corner = quietest_corner(all().map(|&(x, y)| {
            (
                fraction(x, x0, x1, self.log_x),
                fraction(y, y0, y1, self.log_y),
            )
        }));
        match (self.log_x, self.log_y) {
            (false, false) => self.draw_on(root, s, x0..x1, (y0, y1), y0..y1, corner),
            (true, false) => self.draw_on(root, s, (x0..x1).log_scale(), (y0, y1), y0..y1, corner),
            (false, true) => self.draw_on(root, s, x0..x1, (y0, y1), (y0..y1).log_scale(), corner),
            (true, true) => self.draw_on(
                root,
                s,
                (x0..x1).log_scale(),
                (y0, y1),
                (y0..y1).log_scale(),
                corner,
            ),
        }
    }
}

/// A log axis range around positive data, a few per cent wider.
fn log_range(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let pad = (hi / lo).powf(0.03);
        (lo / pad, hi * pad)
    } else {
        (lo / 2.0, hi * 2.0)
    }
}

impl SweepChart {
    fn draw_on<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
        x: X,
        (y_bottom, y_top): (f64, f64),
        y: Y,
        corner: SeriesLabelPosition,
    ) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
        Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let ticks = tick_labels(y_bottom, y_top, self.log_y);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, s.font(CAPTION_FONT))
            .margin(s.px(12.0))
            .x_label_area_size(s.px(45.0))
            .y_label_area_size(y_label_area_px(root, &ticks, s))
            .build_cartesian_2d(x, y)?;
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
        let line_px = s.px(2.0);
        for (i, series) in self.series.iter().enumerate() {
            let colour = series_colour(i);
            let style = colour.stroke_width(line_px);
            let dash = series_dash(i).map(|(d, g)| (s.px(d), s.px(g)));
            // A mean between two gaps is its marker alone.
            for piece in split_at_gaps(&series.means)
                .into_iter()
                .filter(|p| p.len() > 1)
            {
                match dash {
                    None => chart.draw_series(LineSeries::new(piece, style))?,
                    Some((d, g)) => chart.draw_series(DashedLineSeries::new(piece, d, g, style))?,
                };
            }
            if !series.label.is_empty() {
                let len = s.ipx(20.0);
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
                    .label(series.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], style));
            }
            let r = s.px(3.0);
            chart.draw_series(
                series
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, r, colour.filled())),
            )?;
            let cross = s.px(4.0);
            chart.draw_series(
                series
                    .missing
                    .iter()
                    .map(|&x| Cross::new((x, y_bottom), cross, colour.stroke_width(s.px(1.5)))),
            )?;
        }
        if self.series.iter().any(|s| !s.missing.is_empty()) {
            // An empty series names the crosses in the legend.
            let grey = RGBColor(90, 90, 90).stroke_width(s.px(1.5));
            let cross = s.px(4.0);
            let step = s.ipx(10.0);
            chart
                .draw_series(std::iter::empty::<Cross<(f64, f64), u32>>())?
                .label("× on the bottom edge: no value (e.g. a collision)")
                .legend(move |(x, y)| Cross::new((x + step, y), cross, grey));
        }
        if self
            .series
            .iter()
            .any(|s| !s.label.is_empty() || !s.missing.is_empty())
        {
            chart
                .configure_series_labels()
                .legend_area_size(s.px(30.0))
                .margin(s.px(10.0))
                .position(corner)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(s.font(TICK_FONT))
                .draw()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_quotes() {
        assert_eq!(
            split_csv_line("a,\"b,c\",,\"d\"\"e\""),
            vec!["a", "b,c", "", "d\"e"]
        );
    }

    #[test]
    fn columns_by_name_or_pointer_end() {
        let t = Table::parse("run,/vehicles/1/model/tau_s,/seed,tet_s\n0,0.5,1,2\n").unwrap();
        assert_eq!(t.column("tet_s"), Ok(3));
        assert_eq!(t.column("tau_s"), Ok(1));
        assert_eq!(t.column("/seed"), Ok(2));
        assert_eq!(t.column("seed"), Ok(2));
        assert!(t.column("omega").unwrap_err().contains("the columns are"));
        assert!(Table::parse("a,b\n1\n").unwrap_err().starts_with("line 2"));
    }

    #[test]
    fn groups_means_and_missing_cells() {
        let text = "run,/a,/g,y,flag\n0,1,10,2,true\n1,1,10,4,false\n2,2,10,,true\n3,1,2,7,true\n4,3,10,6,false\n";
        let t = Table::parse(text).unwrap();
        let o = SweepOptions {
            x: "a".into(),
            y: "y".into(),
            group: Some("g".into()),
            log_x: false,
            log_y: false,
            title: None,
            x_label: None,
            y_label: None,
        };
        let c = SweepChart::from_table(&t, "s.csv", &o).unwrap();
        assert_eq!(c.skipped_rows, 1);
        // Numeric groups by value: 2 before 10.
        assert_eq!(c.series[0].label, "g = 2");
        // The row at x = 2 has no y: its mean is missing and the line breaks there.
        let means = &c.series[1].means;
        assert_eq!((means[0], means[2]), ((1.0, 3.0), (3.0, 6.0)));
        assert!(means[1].0 == 2.0 && means[1].1.is_nan());
        assert_eq!(c.series[1].points.len(), 3);
        assert_eq!(c.series[1].missing, vec![2.0]);
        assert_eq!(c.x_label, "a");
        assert_eq!(c.title, "Y against a");
        let o = SweepOptions {
            y: "flag".into(),
            group: None,
            ..o
        };
        let c = SweepChart::from_table(&t, "s.csv", &o).unwrap();
        assert_eq!(
            c.series[0].means,
            vec![(1.0, 2.0 / 3.0), (2.0, 1.0), (3.0, 0.0)]
        );
        let o = SweepOptions {
            y: "nope".into(),
            ..o
        };
        assert!(matches!(
            SweepChart::from_table(&t, "s.csv", &o),
            Err(PlotError::Column { .. })
        ));
    }
}
