//! Line charts of a sweep CSV (SPEC §4): one column against another, one line per value of a
//! grouping column. Every row is a marker; the line joins the mean at each x, so repeated
//! runs (seeds) show their spread around it. `true`/`false` cells count as 1/0, empty cells
//! are missing and their rows left out.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::common::{
    file_name, finite_range, font, label_with_unit, padded_range, quietest_corner, series_colour,
    CliError, Picture,
};

/// What to draw.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub x: String,
    pub y: String,
    pub group: Option<String>,
    pub log_x: bool,
    pub log_y: bool,
    pub title: Option<String>,
}

/// One line: its rows' points and the mean at each x.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSeries {
    /// `group = value`, or empty without a group.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub means: Vec<(f64, f64)>,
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
    /// Rows left out for a missing x or y.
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
pub fn cell_value(cell: &str) -> Result<Option<f64>, ()> {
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
    pub fn from_file(path: &Path, options: &SweepOptions) -> Result<Self, CliError> {
        let file = path.display().to_string();
        if !path.is_file() {
            return Err(CliError::BadInput(format!("{file}: no such file")));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::Failed(format!("{file}: cannot read: {e}")))?;
        let table = Table::parse(&text).map_err(|e| CliError::BadInput(format!("{file}: {e}")))?;
        Self::from_table(&table, &file, options)
    }

    pub fn from_table(table: &Table, file: &str, options: &SweepOptions) -> Result<Self, CliError> {
        let bad = |m: String| CliError::BadInput(format!("{file}: {m}"));
        let xi = table
            .column(&options.x)
            .map_err(|e| bad(format!("--x: {e}")))?;
        let yi = table
            .column(&options.y)
            .map_err(|e| bad(format!("--y: {e}")))?;
        let gi = match &options.group {
            Some(g) => Some(table.column(g).map_err(|e| bad(format!("--group: {e}")))?),
            None => None,
        };
        // Group key: numeric groups sort by value, others by text.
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
            let (Some(x), Some(y)) = (x, y) else {
                skipped_rows += 1;
                continue;
            };
            if (options.log_x && x <= 0.0) || (options.log_y && y <= 0.0) {
                skipped_rows += 1;
                continue;
            }
            let key = match gi {
                Some(g) => GroupKey::of(cells[g].trim()),
                None => GroupKey::Text(String::new()),
            };
            groups.entry(key).or_default().push((x, y));
        }
        if groups.is_empty() {
            return Err(bad(format!(
                "no row has both `{}` and `{}` ({skipped_rows} rows without one)",
                table.header[xi], table.header[yi]
            )));
        }
        let series = groups
            .into_iter()
            .map(|(key, mut points)| {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                let means = means_by_x(&points);
                // A pointer's last segment names the axis well enough in a legend.
                let label = match gi {
                    Some(g) => format!("{} = {}", last_segment(&table.header[g]), key.text()),
                    None => String::new(),
                };
                SweepSeries {
                    label,
                    points,
                    means,
                }
            })
            .collect();
        let (x_label, y_label) = (
            label_with_unit(&table.header[xi]),
            label_with_unit(&table.header[yi]),
        );
        let title = options.title.clone().unwrap_or_else(|| {
            format!(
                "{} against {} — {}",
                table.header[yi],
                table.header[xi],
                file_name(Path::new(file))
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

/// `omega_rad_s` of `/leader/perturbation/0/omega_rad_s`; a plain name as it is.
pub fn last_segment(name: &str) -> &str {
    name.rsplit('/').find(|s| !s.is_empty()).unwrap_or(name)
}

/// Mean y at each distinct x of points sorted by x.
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), CliError> {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let (x_lo, x_hi) = finite_range(all().map(|p| p.0)).unwrap_or((0.0, 1.0));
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
            (false, false) => self.draw_on(root, x0..x1, y0..y1, corner),
            (true, false) => self.draw_on(root, (x0..x1).log_scale(), y0..y1, corner),
            (false, true) => self.draw_on(root, x0..x1, (y0..y1).log_scale(), corner),
            (true, true) => self.draw_on(root, (x0..x1).log_scale(), (y0..y1).log_scale(), corner),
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
        x: X,
        y: Y,
        corner: SeriesLabelPosition,
    ) -> Result<(), CliError>
    where
        DB: DrawingBackend,
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
        Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(14))
            .axis_desc_style(font(16))
            .draw()?;
        for (i, s) in self.series.iter().enumerate() {
            let colour = series_colour(i);
            let line = chart.draw_series(LineSeries::new(
                s.means.iter().copied(),
                colour.stroke_width(2),
            ))?;
            if !s.label.is_empty() {
                line.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(corner)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(font(14))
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
        };
        let c = SweepChart::from_table(&t, "s.csv", &o).unwrap();
        assert_eq!(c.skipped_rows, 1);
        // Numeric groups by value: 2 before 10.
        assert_eq!(c.series[0].label, "g = 2");
        assert_eq!(c.series[1].means, vec![(1.0, 3.0), (3.0, 6.0)]);
        assert_eq!(c.series[1].points.len(), 3);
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
            Err(CliError::BadInput(_))
        ));
    }
}
