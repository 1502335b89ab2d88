//! Vehicle lengths from a SUMO route or additional file: `<vType id length>` and the type of
//! each `<vehicle id type>` (or `<trip>`).

use std::collections::HashMap;
use std::io::BufRead;

use quick_xml::events::{BytesStart, Event};

use crate::trajectory_error::TrajectoryError;

/// SUMO's default vehicle length (vClass `passenger`, `DEFAULT_VEHTYPE`), m: what a vehicle
/// of an unknown type, or a type without `length`, is taken to be.
pub const SUMO_DEFAULT_LENGTH_M: f64 = 5.0;

/// Lengths by vehicle type, and vehicle types by vehicle id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleLengths {
    type_length_m: HashMap<String, f64>,
    vehicle_type: HashMap<String, String>,
}

impl VehicleLengths {
    /// Reads every `<vType>` with a `length` and every `<vehicle>`/`<trip>` with a `type`,
    /// wherever they are nested (route files, additional files, `<vTypeDistribution>`).
    pub fn from_sumo_xml<R: BufRead>(input: R) -> Result<Self, TrajectoryError> {
        let mut xml = quick_xml::Reader::from_reader(input);
        let mut lines = LineCount::default();
        let mut buf = Vec::new();
        let mut out = Self::default();
        loop {
            let event = xml
                .read_event_into(&mut buf)
                .map_err(|e| xml_error(&lines, &e))?;
            let line = lines.line();
            lines.count(&event);
            match &event {
                Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                    b"vType" => {
                        let id = text_attribute(e, b"id", line)?;
                        if let (Some(id), Some(length)) = (id, text_attribute(e, b"length", line)?)
                        {
                            let length_m = length
                                .parse::<f64>()
                                .ok()
                                .filter(|l| l.is_finite() && *l > 0.0)
                                .ok_or_else(|| TrajectoryError::BadAttribute {
                                    line,
                                    attribute: "length",
                                    text: length.clone(),
                                    expected: "a positive length in m",
                                })?;
                            out.type_length_m.insert(id, length_m);
                        }
                    }
                    b"vehicle" | b"trip" => {
                        if let (Some(id), Some(kind)) = (
                            text_attribute(e, b"id", line)?,
                            text_attribute(e, b"type", line)?,
                        ) {
                            out.vehicle_type.insert(id, kind);
                        }
                    }
                    _ => {}
                },
                Event::Eof => break,
                _ => {}
            }
            buf.clear();
        }
        Ok(out)
    }

    /// The length of vehicle `id`, whose type the FCD may give (`fcd_type`), else this file;
    /// `default_m` when neither names a type with a length.
    pub fn length_m(&self, id: &str, fcd_type: Option<&str>, default_m: f64) -> f64 {
        fcd_type
            .or_else(|| self.vehicle_type.get(id).map(String::as_str))
            .and_then(|t| self.type_length_m.get(t))
            .copied()
            .unwrap_or(default_m)
    }

    /// Vehicle types with a length.
    pub fn types(&self) -> usize {
        self.type_length_m.len()
    }
}

/// Lines seen so far: the `\n`s in every event read (whitespace between tags is text).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct LineCount {
    newlines: u64,
}

impl LineCount {
    /// The line the next event starts on, from 1.
    pub(crate) fn line(&self) -> u64 {
        self.newlines + 1
    }

    pub(crate) fn count(&mut self, event: &Event<'_>) {
        let bytes: &[u8] = match event {
            Event::Start(e) | Event::Empty(e) => e.as_ref(),
            Event::Text(e) => e.as_ref(),
            Event::CData(e) => e.as_ref(),
            Event::Comment(e) => e.as_ref(),
            Event::Decl(e) => e.as_ref(),
            Event::PI(e) => e.as_ref(),
            Event::DocType(e) => e.as_ref(),
            _ => &[],
        };
        self.newlines += bytes.iter().filter(|&&b| b == b'\n').count() as u64;
    }
}

pub(crate) fn xml_error(lines: &LineCount, e: &quick_xml::Error) -> TrajectoryError {
    match e {
        quick_xml::Error::Io(io) => {
            TrajectoryError::Io(std::io::Error::new(io.kind(), io.to_string()))
        }
        other => TrajectoryError::Xml {
            line: lines.line(),
            message: other.to_string(),
        },
    }
}

/// An attribute's text, unescaped (`None` when absent).
pub(crate) fn text_attribute(
    e: &BytesStart<'_>,
    name: &[u8],
    line: u64,
) -> Result<Option<String>, TrajectoryError> {
    for attr in e.attributes() {
        let attr = attr.map_err(|err| TrajectoryError::Xml {
            line,
            message: err.to_string(),
        })?;
        if attr.key.as_ref() == name {
            let value = attr.unescape_value().map_err(|err| TrajectoryError::Xml {
                line,
                message: err.to_string(),
            })?;
            return Ok(Some(value.into_owned()));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_give_lengths_and_vehicles_their_types() {
        let xml = r#"<routes>
            <vType id="car" length="4.5"/>
            <vTypeDistribution id="mix"><vType id="truck" length="12"/></vTypeDistribution>
            <vType id="bare"/>
            <vehicle id="veh0" type="truck" depart="0"/>
            <trip id="t1" type="car" depart="0"/>
            <vehicle id="veh1" depart="0"/>
        </routes>"#;
        let l = VehicleLengths::from_sumo_xml(xml.as_bytes()).unwrap();
        assert_eq!(l.types(), 2);
        assert_eq!(l.length_m("veh0", None, 5.0), 12.0);
        assert_eq!(l.length_m("t1", None, 5.0), 4.5);
        // The FCD's own type wins; unknown types and vehicles fall back.
        assert_eq!(l.length_m("veh0", Some("car"), 5.0), 4.5);
        assert_eq!(l.length_m("veh1", None, 7.0), 7.0);
        assert_eq!(l.length_m("veh0", Some("bare"), 6.0), 6.0);
        let e = VehicleLengths::from_sumo_xml(&b"<r>\n<vType id=\"a\" length=\"-1\"/></r>"[..])
            .unwrap_err();
        assert!(e.to_string().starts_with("line 2: "), "{e}");
        let e = VehicleLengths::from_sumo_xml(&b"<r>\n\n<vType id=\"a\" </r>"[..]).unwrap_err();
        assert!(matches!(e, TrajectoryError::Xml { .. }), "{e}");
    }
}
