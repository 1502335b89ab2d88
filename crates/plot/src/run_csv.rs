//! A trajectory CSV (as `stopgo run --csv` writes it) as the time–space diagram and the
//! heatmap read it: the metrics crate's streaming reader for the numbers, plus the two things
//! it does not give — each vehicle's `kind` (CAVs are drawn apart) and the ring length
//! (positions wrap on a ring).

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use stopgo_trajectory::{clean_cell, last_time_s, TrajectoryReader, TrajectoryStep};

use crate::PlotError;

/// An open trajectory file.
pub struct RunCsv {
    reader: TrajectoryReader<BufReader<File>>,
    /// Time of the file's last row, s, when it reads as one.
    last_t_s: Option<f64>,
    /// `kind` of each vehicle id in the first time step (empty without a `kind` column).
    pub kinds: HashMap<u64, String>,
    /// The file, for messages.
    pub file: String,
}

/// Steps a picture asks for: between `from_s` and `to_s`, both included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeWindow {
    pub from_s: f64,
    pub to_s: f64,
}

impl TimeWindow {
    pub fn new(from_s: Option<f64>, to_s: Option<f64>) -> Result<Self, PlotError> {
        let from_s = from_s.unwrap_or(f64::NEG_INFINITY);
        let to_s = to_s.unwrap_or(f64::INFINITY);
        if from_s.is_nan() || to_s.is_nan() || from_s >= to_s {
            return Err(PlotError::Window { from_s, to_s });
        }
        Ok(TimeWindow { from_s, to_s })
    }

    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s <= self.to_s
    }
}

impl RunCsv {
    pub fn open(path: &Path) -> Result<Self, PlotError> {
        let file = path.display().to_string();
        if !path.is_file() {
            return Err(PlotError::NoSuchFile { file });
        }
        let read_error = |source| PlotError::Read {
            file: file.clone(),
            source,
        };
        let open = || File::open(path).map(BufReader::new).map_err(read_error);
        let kinds = read_kinds(open()?).map_err(read_error)?;
        let reader = TrajectoryReader::new(open()?).map_err(|e| PlotError::trajectory(&file, e))?;
        let last_t_s = File::open(path)
            .ok()
            .and_then(|mut f| last_time_s(&mut f, reader.time_column()).ok().flatten());
        Ok(RunCsv {
            reader,
            last_t_s,
            kinds,
            file,
        })
    }

    /// How many steps of the window the file holds, from its first two steps and its last
    /// row (`None` before the second step, or when the last row has no readable time): lets
    /// a picture pick its sampling stride before it has read the whole file.
    fn steps_in_window(
        last_t_s: Option<f64>,
        window: TimeWindow,
        step: &TrajectoryStep<'_>,
    ) -> Option<usize> {
        let dt = step.sample_interval_s.filter(|dt| *dt > 0.0)?;
        let end = last_t_s?.min(window.to_s);
        let start = window.from_s.max(step.t_s - dt);
        (end >= start).then(|| ((end - start) / dt).round() as usize + 1)
    }

    /// Calls `each` with every step in the window, in time order; the file must have at least
    /// one step there.
    pub fn for_each_step(
        &mut self,
        window: TimeWindow,
        mut each: impl FnMut(&TrajectoryStep<'_>, Option<usize>) -> Result<(), PlotError>,
    ) -> Result<(), PlotError> {
        let mut any = false;
        let mut last_t_s = f64::NAN;
        loop {
            let step = match self.reader.next_step() {
                Ok(Some(step)) => step,
                Ok(None) => break,
                Err(e) => return Err(PlotError::trajectory(&self.file, e)),
            };
            last_t_s = step.t_s;
            if step.t_s > window.to_s {
                break;
            }
            if window.contains(step.t_s) {
                any = true;
                let steps = Self::steps_in_window(self.last_t_s, window, &step);
                each(&step, steps)?;
            }
        }
        if !any {
            let file = self.file.clone();
            return Err(if last_t_s.is_nan() {
                PlotError::Input {
                    file,
                    message: "no data rows after the header".into(),
                }
            } else {
                PlotError::EmptyWindow {
                    file,
                    from_s: window.from_s,
                    to_s: window.to_s,
                }
            });
        }
        Ok(())
    }
}

/// Whether vehicle `id` is a CAV by the file's `kind` column.
pub fn is_cav(kinds: &HashMap<u64, String>, id: u64) -> bool {
    kinds
        .get(&id)
        .is_some_and(|k| k.eq_ignore_ascii_case("cav"))
}

/// The ring length from one step of a ring file, or `None` on an open road.
///
/// On a ring vehicle 0 follows the last one, N − 1, across the seam: with positions that keep
/// counting (stopgo writes them so), `spacing_0 = x_{N−1} + L − x_0`, so
/// `L = spacing_0 − x_{N−1} + x_0`. Vehicle 0 has a spacing exactly on a ring (the file leaves
/// it empty on an open road).
pub fn ring_length_from(step: &TrajectoryStep<'_>) -> Option<f64> {
    let spacing0 = *step.sample.spacing_m.first()?;
    let (x0, xl) = (*step.position_m.first()?, *step.position_m.last()?);
    let length_m = spacing0 - xl + x0;
    (spacing0.is_finite() && length_m.is_finite() && length_m > 0.0).then_some(length_m)
}

/// `vehicle → kind` from the rows of the first time step (the kind of a vehicle does not
/// change). Anything the numeric reader would refuse is left to it: this only looks for text.
fn read_kinds(mut input: impl BufRead) -> std::io::Result<HashMap<u64, String>> {
    let mut kinds = HashMap::new();
    let mut line = String::new();
    let header = loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(kinds);
        }
        if !line.trim().is_empty() {
            break line.clone();
        }
    };
    let header = header.strip_prefix('\u{feff}').unwrap_or(&header);
    let position = |name: &str| {
        header
            .split(',')
            .position(|c| clean_cell(c).eq_ignore_ascii_case(name))
    };
    let (Some(t_col), Some(id_col), Some(kind_col)) =
        (position("t"), position("vehicle"), position("kind"))
    else {
        return Ok(kinds);
    };
    let mut first_t: Option<String> = None;
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            break;
        }
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(clean_cell).collect();
        let (Some(t), Some(id), Some(kind)) =
            (cells.get(t_col), cells.get(id_col), cells.get(kind_col))
        else {
            break;
        };
        match &first_t {
            None => first_t = Some((*t).to_string()),
            Some(first) if first != t => break,
            Some(_) => {}
        }
        if let Ok(id) = id.parse::<u64>() {
            kinds.insert(id, (*kind).to_string());
        }
    }
    Ok(kinds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn kinds_of_the_first_step() {
        let text =
            "t,vehicle,kind,x,v\n0,0,leader,10,1\n0,1,\"cav\",5,1\n0,2,hdv,0,1\n1,0,oops,11,1\n";
        let kinds = read_kinds(Cursor::new(text)).unwrap();
        assert_eq!(kinds.len(), 3);
        assert_eq!(kinds[&1], "cav");
        assert_eq!(kinds[&0], "leader");
        assert!(read_kinds(Cursor::new("t,vehicle,x,v\n0,0,1,1\n"))
            .unwrap()
            .is_empty());
    }

    #[test]
    fn ring_length_closes_the_ring() {
        // Three vehicles on a 100 m ring at 0, −30, −65 (unwrapped): vehicle 0 follows
        // vehicle 2 across the seam, spacing_0 = −65 + 100 − 0 = 35.
        let text = "t,vehicle,x,v,spacing\n0,0,0,1,35\n0,1,-30,1,30\n0,2,-65,1,35\n\
                    1,0,1,1,35\n1,1,-29,1,30\n1,2,-64,1,35\n";
        let mut r = TrajectoryReader::new(Cursor::new(text.as_bytes().to_vec())).unwrap();
        let step = r.next_step().unwrap().unwrap();
        assert_eq!(ring_length_from(&step), Some(100.0));
        // An open road: vehicle 0 has no spacing.
        let text = "t,vehicle,x,v,spacing\n0,0,0,1,\n0,1,-30,1,30\n";
        let mut r = TrajectoryReader::new(Cursor::new(text.as_bytes().to_vec())).unwrap();
        let step = r.next_step().unwrap().unwrap();
        assert_eq!(ring_length_from(&step), None);
    }

    #[test]
    fn window_must_be_ordered() {
        assert!(TimeWindow::new(Some(5.0), Some(1.0)).is_err());
        let w = TimeWindow::new(Some(1.0), None).unwrap();
        assert!(w.contains(1.0) && w.contains(1e9) && !w.contains(0.5));
    }
}
