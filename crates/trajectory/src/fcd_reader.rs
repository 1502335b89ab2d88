//! Streaming reader of SUMO's FCD XML (`--fcd-output`): one lane, vehicles ordered by
//! position at every step.

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::BufRead;

use quick_xml::events::{BytesStart, Event};

use crate::sampling::check_interval;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_step::TrajectoryStep;
use crate::vehicle_lengths::{xml_error, LineCount, VehicleLengths, SUMO_DEFAULT_LENGTH_M};
use stopgo_metrics::Sample;

/// How vehicle lengths are found for an FCD file.
#[derive(Debug, Clone, PartialEq)]
pub struct FcdOptions {
    /// Lengths by type (a SUMO route or additional file), if given.
    pub lengths: VehicleLengths,
    /// The length of a vehicle whose type has none, m (SUMO's 5 m unless told).
    pub default_length_m: f64,
}

impl Default for FcdOptions {
    fn default() -> Self {
        Self {
            lengths: VehicleLengths::default(),
            default_length_m: SUMO_DEFAULT_LENGTH_M,
        }
    }
}

/// One `<vehicle>` of a timestep.
#[derive(Debug, Clone, Copy)]
struct FcdVehicle {
    line: u64,
    number: u64,
    pos_m: f64,
    speed_mps: f64,
}

/// Reads `<fcd-export><timestep time><vehicle id pos speed lane type/>…` one timestep at a
/// time, in O(vehicles) memory.
///
/// - Vehicle ids are names: each gets a number by first appearance, kept for the whole file.
/// - The vehicles of the first timestep that has any are the platoon, ordered front to back
///   by `pos` (the distance of the front bumper along the lane): every later timestep must
///   hold exactly them. Empty timesteps before it (SUMO writes them before the first
///   departure) are skipped.
/// - One lane: every vehicle must stay on the lane of the first one (`lane` attribute).
/// - At every timestep each vehicle follows the one just ahead of it by `pos` (an overtaking
///   changes who follows whom); spacing and gap come from positions and the leader's length.
/// - Lengths: the FCD's `type` of the vehicle, else its `<vehicle type>` in the lengths file,
///   names a `<vType length>` there; else the default.
/// - Sampling must be uniform, as for a CSV.
pub struct FcdReader<R> {
    xml: quick_xml::Reader<R>,
    buf: Vec<u8>,
    lines: LineCount,
    options: FcdOptions,
    number_of: HashMap<String, u64>,
    names: Vec<String>,
    // The platoon slot of each number (usize::MAX: not in the platoon).
    slot_of: Vec<usize>,
    lane: Option<String>,
    rows: Vec<FcdVehicle>,
    // The timestep read ahead: its time and lines, and its vehicles.
    pending: Option<(f64, u64, u64)>,
    pending_rows: Vec<FcdVehicle>,
    order: Vec<usize>,
    ids: Vec<u64>,
    x_m: Vec<f64>,
    speed_mps: Vec<f64>,
    length_m: Vec<f64>,
    spacing_m: Vec<f64>,
    gap_m: Vec<f64>,
    seen: Vec<u64>,
    steps: u64,
    interval_s: Option<f64>,
    finished: bool,
}

impl<R: BufRead> FcdReader<R> {
    /// A reader of `input`, lengths as `options` say.
    pub fn new(input: R, options: FcdOptions) -> Self {
        let mut xml = quick_xml::Reader::from_reader(input);
        xml.config_mut().trim_text(false);
        Self {
            xml,
            buf: Vec::new(),
            lines: LineCount::default(),
            options,
            number_of: HashMap::new(),
            names: Vec::new(),
            slot_of: Vec::new(),
            lane: None,
            rows: Vec::new(),
            pending: None,
            pending_rows: Vec::new(),
            order: Vec::new(),
            ids: Vec::new(),
            x_m: Vec::new(),
            speed_mps: Vec::new(),
            length_m: Vec::new(),
            spacing_m: Vec::new(),
            gap_m: Vec::new(),
            seen: Vec::new(),
            steps: 0,
            interval_s: None,
            finished: false,
        }
    }

    /// Vehicle numbers (by first appearance) in platoon order: front to back at the first
    /// step.
    pub fn vehicle_ids(&self) -> &[u64] {
        &self.ids
    }

    /// The FCD ids in platoon order.
    pub fn vehicle_names(&self) -> Vec<String> {
        self.ids.iter().map(|&n| self.name(n).to_owned()).collect()
    }

    /// Steps returned so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    fn name(&self, number: u64) -> &str {
        usize::try_from(number)
            .ok()
            .and_then(|i| self.names.get(i))
            .map_or("", String::as_str)
    }

    /// The platoon slots front to back by `pos` at the last timestep read: each follows the
    /// one before it in this list.
    pub fn front_to_back(&self) -> &[usize] {
        &self.order
    }

    /// The next timestep with vehicles, `None` at the end of the file.
    pub fn next_step(&mut self) -> Result<Option<TrajectoryStep<'_>>, TrajectoryError> {
        // One timestep is read ahead, so that Δt is known with the first (as for a CSV).
        if self.pending.is_none() && !self.finished {
            self.pending = self.read_nonempty()?;
            std::mem::swap(&mut self.rows, &mut self.pending_rows);
        }
        let Some((t_s, first_line, last_line)) = self.pending.take() else {
            self.finished = true;
            return if self.steps == 0 {
                Err(TrajectoryError::NoVehicles)
            } else {
                Ok(None)
            };
        };
        std::mem::swap(&mut self.rows, &mut self.pending_rows);
        if self.steps == 0 {
            self.define_platoon();
        } else {
            self.place(t_s, first_line, last_line)?;
        }
        if !self.finished {
            self.pending = self.read_nonempty()?;
            std::mem::swap(&mut self.rows, &mut self.pending_rows);
            match self.pending {
                Some((next_t_s, next_line, _)) => {
                    check_interval(&mut self.interval_s, t_s, next_t_s, next_line)?
                }
                None => self.finished = true,
            }
        }
        self.derive_spacing_and_gap();
        self.steps += 1;
        Ok(Some(TrajectoryStep {
            t_s,
            first_line,
            last_line,
            vehicle_ids: &self.ids,
            position_m: &self.x_m,
            length_m: &self.length_m,
            sample: Sample {
                speed_mps: &self.speed_mps,
                spacing_m: &self.spacing_m,
                gap_m: &self.gap_m,
            },
            sample_interval_s: self.interval_s,
            predecessor: &[],
        }))
    }

    /// The next timestep into `self.rows`, skipping empty ones before the first vehicle.
    fn read_nonempty(&mut self) -> Result<Option<(f64, u64, u64)>, TrajectoryError> {
        loop {
            match self.read_timestep()? {
                Some(_) if self.rows.is_empty() && self.ids.is_empty() => {}
                other => return Ok(other),
            }
        }
    }

    /// Reads up to the end of the next `<timestep>` into `self.rows`: its time and lines, or
    /// `None` at the end of the document.
    fn read_timestep(&mut self) -> Result<Option<(f64, u64, u64)>, TrajectoryError> {
        // The event borrows the buffer while `vehicle` needs `self`: lend the buffer out.
        let mut buf = std::mem::take(&mut self.buf);
        let result = self.read_timestep_into(&mut buf);
        self.buf = buf;
        result
    }

    fn read_timestep_into(
        &mut self,
        buf: &mut Vec<u8>,
    ) -> Result<Option<(f64, u64, u64)>, TrajectoryError> {
        self.rows.clear();
        let mut current: Option<(f64, u64)> = None;
        loop {
            buf.clear();
            let event = self
                .xml
                .read_event_into(buf)
                .map_err(|e| xml_error(&self.lines, &e))?;
            let line = self.lines.line();
            self.lines.count(&event);
            let time = |e: &BytesStart<'_>| {
                number_attribute(e, b"time", "time", line)?.ok_or(
                    TrajectoryError::MissingAttribute {
                        line,
                        element: "timestep",
                        attribute: "time",
                    },
                )
            };
            match event {
                // An empty element is a whole timestep, without vehicles.
                Event::Empty(e) if e.name().as_ref() == b"timestep" && current.is_none() => {
                    return Ok(Some((time(&e)?, line, line)));
                }
                Event::Start(e) if e.name().as_ref() == b"timestep" && current.is_none() => {
                    current = Some((time(&e)?, line));
                }
                Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"vehicle" => {
                    let Some((t_s, _)) = current else {
                        return Err(TrajectoryError::Xml {
                            line,
                            message: "a <vehicle> outside a <timestep>".into(),
                        });
                    };
                    let row = self.vehicle(&e, line, t_s)?;
                    self.rows.push(row);
                }
                Event::End(e) if e.name().as_ref() == b"timestep" => {
                    if let Some((t_s, first)) = current {
                        return Ok(Some((t_s, first, line)));
                    }
                }
                Event::Eof => {
                    return match current {
                        Some(_) => Err(TrajectoryError::Xml {
                            line,
                            message: "the file ends inside a <timestep>".into(),
                        }),
                        None => Ok(None),
                    }
                }
                _ => {}
            }
        }
    }

    fn vehicle(
        &mut self,
        e: &BytesStart<'_>,
        line: u64,
        t_s: f64,
    ) -> Result<FcdVehicle, TrajectoryError> {
        let missing = |attribute| TrajectoryError::MissingAttribute {
            line,
            element: "vehicle",
            attribute,
        };
        // Attribute values are borrowed from the read buffer; only a new vehicle's id, the
        // first lane and errors allocate (FCD files have millions of vehicle rows).
        let (mut id, mut lane, mut kind, mut pos, mut speed) = (None, None, None, None, None);
        for attr in e.attributes().with_checks(false) {
            let attr = attr.map_err(|err| TrajectoryError::Xml {
                line,
                message: err.to_string(),
            })?;
            match attr.key.as_ref() {
                b"id" => id = Some(attr.value),
                b"lane" => lane = Some(attr.value),
                b"type" => kind = Some(attr.value),
                b"pos" => pos = Some(parse_number(&attr.value, "pos", line)?),
                b"speed" => speed = Some(parse_number(&attr.value, "speed", line)?),
                _ => {}
            }
        }
        let id_raw = id.ok_or_else(|| missing("id"))?;
        let id = text_of(&id_raw, line)?;
        let pos_m = pos.ok_or_else(|| missing("pos"))?;
        let speed_mps = speed.ok_or_else(|| missing("speed"))?;
        if let Some(lane) = lane {
            let lane = text_of(&lane, line)?;
            match &self.lane {
                None => self.lane = Some(lane.into_owned()),
                Some(first) if **first != *lane => {
                    return Err(TrajectoryError::SeveralLanes {
                        line,
                        vehicle: id.into_owned(),
                        lane: lane.into_owned(),
                        first_lane: first.clone(),
                        t_s,
                    })
                }
                Some(_) => {}
            }
        }
        let number = match self.number_of.get(id.as_ref()) {
            Some(&n) => n,
            None => {
                let n = self.names.len() as u64;
                if self.ids.is_empty() {
                    let kind = kind.as_deref().map(|k| text_of(k, line)).transpose()?;
                    let length = self.options.lengths.length_m(
                        &id,
                        kind.as_deref(),
                        self.options.default_length_m,
                    );
                    self.length_m.push(length);
                } else {
                    return Err(TrajectoryError::UnexpectedVehicle {
                        line,
                        vehicle: id.into_owned(),
                        t_s,
                    });
                }
                self.names.push(id.to_string());
                self.number_of.insert(id.into_owned(), n);
                n
            }
        };
        Ok(FcdVehicle {
            line,
            number,
            pos_m,
            speed_mps,
        })
    }

    fn define_platoon(&mut self) {
        // Front to back; of two at one position, the first in the file leads.
        let mut rows = self.rows.clone();
        rows.sort_by(|a, b| b.pos_m.total_cmp(&a.pos_m));
        // `length_m` was filled by number (first appearance): put it in platoon order.
        let by_number = std::mem::take(&mut self.length_m);
        self.slot_of = vec![usize::MAX; self.names.len()];
        let n = rows.len();
        self.ids = Vec::with_capacity(n);
        for (slot, row) in rows.iter().enumerate() {
            let k = usize::try_from(row.number).unwrap_or(usize::MAX);
            if let Some(s) = self.slot_of.get_mut(k) {
                *s = slot;
            }
            self.ids.push(row.number);
            self.length_m
                .push(by_number.get(k).copied().unwrap_or(SUMO_DEFAULT_LENGTH_M));
        }
        self.x_m = rows.iter().map(|r| r.pos_m).collect();
        self.speed_mps = rows.iter().map(|r| r.speed_mps).collect();
        self.spacing_m = vec![f64::NAN; n];
        self.gap_m = vec![f64::NAN; n];
        self.seen = vec![1; n];
        self.order = (0..n).collect();
    }

    fn place(&mut self, t_s: f64, first_line: u64, last_line: u64) -> Result<(), TrajectoryError> {
        let stamp = self.steps + 1;
        for row in &self.rows {
            let slot = usize::try_from(row.number)
                .ok()
                .and_then(|k| self.slot_of.get(k).copied())
                .filter(|&s| s != usize::MAX)
                .ok_or_else(|| TrajectoryError::UnexpectedVehicle {
                    line: row.line,
                    vehicle: self.name(row.number).to_owned(),
                    t_s,
                })?;
            if self.seen[slot] == stamp {
                return Err(TrajectoryError::DuplicateVehicle {
                    line: row.line,
                    vehicle: self.name(row.number).to_owned(),
                    t_s,
                });
            }
            self.seen[slot] = stamp;
            self.x_m[slot] = row.pos_m;
            self.speed_mps[slot] = row.speed_mps;
        }
        if self.rows.len() != self.ids.len() {
            let missing = self.seen.iter().position(|&s| s != stamp).unwrap_or(0);
            return Err(TrajectoryError::MissingVehicle {
                first_line,
                last_line,
                vehicle: self
                    .name(self.ids.get(missing).copied().unwrap_or(0))
                    .to_owned(),
                t_s,
            });
        }
        Ok(())
    }

    fn derive_spacing_and_gap(&mut self) {
        let x = &self.x_m;
        // Nearly sorted from the step before: insertion sort is linear then.
        for i in 1..self.order.len() {
            let mut j = i;
            while j > 0 && x[self.order[j - 1]] < x[self.order[j]] {
                self.order.swap(j - 1, j);
                j -= 1;
            }
        }
        if let Some(&front) = self.order.first() {
            self.spacing_m[front] = f64::NAN;
            self.gap_m[front] = f64::NAN;
        }
        for pair in self.order.windows(2) {
            let (ahead, me) = (pair[0], pair[1]);
            let spacing = x[ahead] - x[me];
            self.spacing_m[me] = spacing;
            self.gap_m[me] = spacing - self.length_m[ahead];
        }
    }
}

/// An attribute's raw value as text, unescaped only when it holds a reference (`&amp;`).
fn text_of(raw: &[u8], line: u64) -> Result<Cow<'_, str>, TrajectoryError> {
    let text = std::str::from_utf8(raw).map_err(|_| TrajectoryError::NotText { line })?;
    if !text.contains('&') {
        return Ok(Cow::Borrowed(text));
    }
    quick_xml::escape::unescape(text)
        .map(|t| Cow::Owned(t.into_owned()))
        .map_err(|err| TrajectoryError::Xml {
            line,
            message: err.to_string(),
        })
}

fn parse_number(raw: &[u8], attribute: &'static str, line: u64) -> Result<f64, TrajectoryError> {
    std::str::from_utf8(raw)
        .ok()
        .and_then(|t| t.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .ok_or_else(|| TrajectoryError::BadAttribute {
            line,
            attribute,
            text: String::from_utf8_lossy(raw).into_owned(),
            expected: "a finite number",
        })
}

fn number_attribute(
    e: &BytesStart<'_>,
    name: &[u8],
    attribute: &'static str,
    line: u64,
) -> Result<Option<f64>, TrajectoryError> {
    for attr in e.attributes() {
        let attr = attr.map_err(|err| TrajectoryError::Xml {
            line,
            message: err.to_string(),
        })?;
        if attr.key.as_ref() == name {
            return parse_number(&attr.value, attribute, line).map(Some);
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vehicle as (id, pos, speed); a timestep as (time, vehicles).
    type Vehicle<'a> = (&'a str, f64, f64);
    /// Spacings and gaps of one step.
    type Spacings = (Vec<f64>, Vec<f64>);

    fn fcd(steps: &[(f64, &[Vehicle<'_>])]) -> String {
        let mut text = String::from("<fcd-export>\n");
        for (t, vehicles) in steps {
            text.push_str(&format!("  <timestep time=\"{t}\">\n"));
            for (id, pos, speed) in *vehicles {
                text.push_str(&format!(
                    "    <vehicle id=\"{id}\" pos=\"{pos}\" speed=\"{speed}\" lane=\"e_0\"/>\n"
                ));
            }
            text.push_str("  </timestep>\n");
        }
        text.push_str("</fcd-export>\n");
        text
    }

    fn read(text: &str) -> Result<Vec<Spacings>, TrajectoryError> {
        let mut r = FcdReader::new(text.as_bytes(), FcdOptions::default());
        let mut out = Vec::new();
        while let Some(step) = r.next_step()? {
            out.push((step.sample.spacing_m.to_vec(), step.sample.gap_m.to_vec()));
        }
        Ok(out)
    }

    #[test]
    fn each_vehicle_follows_the_one_ahead_by_position_even_after_an_overtaking() {
        // c overtakes b between t = 0 and t = 1.
        let text = fcd(&[
            (
                0.0,
                &[("a", 100.0, 10.0), ("c", 50.0, 20.0), ("b", 70.0, 10.0)],
            ),
            (
                1.0,
                &[("a", 110.0, 10.0), ("b", 80.0, 10.0), ("c", 90.0, 20.0)],
            ),
        ]);
        let steps = read(&text).unwrap();
        // Slots: a, b, c (front to back at t = 0).
        assert!(steps[0].0[0].is_nan());
        assert_eq!(&steps[0].0[1..], [30.0, 20.0]);
        assert_eq!(&steps[0].1[1..], [25.0, 15.0]);
        // At t = 1: c follows a (20 m), b follows c (10 m).
        assert_eq!(&steps[1].0[1..], [10.0, 20.0]);
        let mut r = FcdReader::new(text.as_bytes(), FcdOptions::default());
        r.next_step().unwrap();
        assert_eq!(r.vehicle_names(), ["a", "b", "c"]);
        // Numbers by first appearance: a 0, c 1, b 2.
        assert_eq!(r.vehicle_ids(), [0, 2, 1]);
    }

    #[test]
    fn vehicles_must_stay_the_same_and_sampling_uniform() {
        let text = fcd(&[
            (0.0, &[("a", 100.0, 10.0), ("b", 70.0, 10.0)]),
            (1.0, &[("a", 110.0, 10.0)]),
        ]);
        let e = read(&text).unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::MissingVehicle { vehicle, first_line: 6, .. } if vehicle == "b"),
            "{e}"
        );
        let text = fcd(&[
            (0.0, &[("a", 100.0, 10.0)]),
            (1.0, &[("a", 110.0, 10.0), ("z", 70.0, 10.0)]),
        ]);
        let e = read(&text).unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::UnexpectedVehicle { vehicle, line: 7, .. } if vehicle == "z"),
            "{e}"
        );
        let text = fcd(&[
            (0.0, &[("a", 100.0, 10.0)]),
            (1.0, &[("a", 110.0, 10.0)]),
            (3.0, &[("a", 130.0, 10.0)]),
        ]);
        assert!(matches!(
            read(&text),
            Err(TrajectoryError::NonUniformSampling { line: 8, .. })
        ));
        let text = fcd(&[(0.0, &[("a", 100.0, 10.0)]), (1.0, &[("a", 110.0, 10.0)])])
            .replace("speed=\"10\"", "speed=\"fast\"");
        let e = read(&text).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 3: attribute `speed`: `fast` is not a finite number"),
            "{e}"
        );
        assert!(matches!(
            read("<fcd-export><timestep time=\"0\"/></fcd-export>"),
            Err(TrajectoryError::NoVehicles)
        ));
        assert!(matches!(
            read("<fcd-export>\n<timestep time=\"0\">\n<vehicle id=\"a\" pos=\"1\" speed=\"1\"/>"),
            Err(TrajectoryError::Xml { line: 3, .. })
        ));
    }
}
