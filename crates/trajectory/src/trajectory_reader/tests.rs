//! The CSV reader's tests: formats, errors and their lines, delimiters, names.

use super::*;
use std::io::{self, Cursor};

/// t, ids, speeds, spacings, gaps of one step.
type Step = (f64, Vec<u64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn read_all(text: &str) -> Result<Vec<Step>, TrajectoryError> {
    read_with(Cursor::new(text.as_bytes().to_vec()), b',')
}

fn read_with<R: Read>(input: R, delimiter: u8) -> Result<Vec<Step>, TrajectoryError> {
    let mut r = TrajectoryReader::with_delimiter(input, delimiter)?;
    let mut out = Vec::new();
    while let Some(s) = r.next_step()? {
        out.push((
            s.t_s,
            s.vehicle_ids.to_vec(),
            s.sample.speed_mps.to_vec(),
            s.sample.spacing_m.to_vec(),
            s.sample.gap_m.to_vec(),
        ));
    }
    Ok(out)
}

fn line_of(text: &str) -> Option<u64> {
    read_all(text).err().and_then(|e| e.line())
}

#[test]
fn minimal_file_computes_spacing_and_gap_from_x() {
    // Lengths 4 and 6: gap of vehicle 7 = (100 − 80) − 4 = 16; of 9 = (80 − 55) − 6 = 19.
    let text = "x,v,vehicle,t,length,extra\n\
                100,20,3,0,4,a\n 80,21,7,0,6,b\r\n55,19,9,0,5,c\n\n\
                102,20,3,0.1,4,a\n82.1,21,7,0.1,6,b\n56.9,19,9,0.1,5,c\n";
    let steps = read_all(text).unwrap();
    assert_eq!(steps.len(), 2);
    let (t, ids, v, h, g) = &steps[0];
    assert_eq!((*t, ids.as_slice()), (0.0, &[3u64, 7, 9][..]));
    assert_eq!(v, &[20.0, 21.0, 19.0]);
    assert!(h[0].is_nan() && g[0].is_nan());
    assert_eq!((h[1], h[2]), (20.0, 25.0));
    assert_eq!((g[1], g[2]), (16.0, 19.0));
    assert_eq!(steps[1].3[1], 102.0 - 82.1);
}

#[test]
fn stopgo_format_with_ring_spacing_and_quotes_and_any_row_order() {
    // A ring file: vehicle 0 has a spacing (it follows vehicle 1); gap empty for vehicle 1
    // at t=0 so it comes from spacing − length of vehicle 0 (default 5).
    let text = "\u{feff}\"t\",\"vehicle\",kind,\"x\",v,a,spacing,gap\n\
                0,1,hdv,10,5,0,30,\n0,0,hdv,40,5,0,200,195\n\
                0.5,0,hdv,42.5,5,0,200,195\n0.5,1,hdv,12.5,5,0,30,25\n";
    let steps = read_all(text).unwrap();
    let (_, ids, _, h, g) = &steps[0];
    assert_eq!(ids, &[0, 1]);
    assert_eq!((h[0], g[0]), (200.0, 195.0));
    assert_eq!((h[1], g[1]), (30.0, 25.0));
    // Open-road stopgo output: vehicle 0's cells empty.
    let text = "t,vehicle,kind,x,v,a,spacing,gap\n0,0,leader,100,20,0,,\n0,1,hdv,70,20,0,30,25\n\
                1,0,leader,120,20,0,,\n1,1,hdv,90,20,0,30,25\n";
    let steps = read_all(text).unwrap();
    assert!(steps[1].3[0].is_nan() && steps[1].4[0].is_nan());
    assert_eq!(steps[1].4[1], 25.0);
    // Spacing and gap columns present but empty for the follower: from x, 100 − 72 = 28,
    // gap 28 − 5 = 23.
    let text = "t,vehicle,x,v,spacing,gap\n0,0,100,20,,\n0,1,72,20,,\n1,0,120,20,,\n1,1,92,20,,\n";
    let steps = read_all(text).unwrap();
    assert_eq!((steps[0].3[1], steps[0].4[1]), (28.0, 23.0));
    assert!(steps[0].3[0].is_nan());
}

#[test]
fn errors_name_the_line() {
    let ok_head = "t,vehicle,x,v\n";
    assert!(matches!(read_all(""), Err(TrajectoryError::Empty)));
    assert!(matches!(
        read_all("t,vehicle,x\n0,0,1\n"),
        Err(TrajectoryError::MissingColumn { column: "v" })
    ));
    assert!(matches!(
        read_all("t,vehicle,x,v,x\n"),
        Err(TrajectoryError::DuplicateColumn { column }) if column == "x"
    ));
    assert!(matches!(read_all(ok_head), Err(TrajectoryError::NoRows)));
    // Line 3: non-numeric speed.
    let e = read_all("t,vehicle,x,v\n0,0,1,2\n0,1,0,abc\n").unwrap_err();
    assert!(
        matches!(&e, TrajectoryError::NonNumeric { line: 3, column: "v", text } if text == "abc"),
        "{e}"
    );
    assert_eq!(line_of("t,vehicle,x,v\n0,0,1,2\n0,1,0,\n"), Some(3));
    assert_eq!(line_of("t,vehicle,x,v\n0,0,1,NaN\n"), Some(2));
    // Too few fields.
    assert!(matches!(
        read_all("t,vehicle,x,v\n0,0,1\n"),
        Err(TrajectoryError::MissingField {
            line: 2,
            column: "v"
        })
    ));
    assert!(matches!(
        read_all("t,vehicle,x,v\n0,0,1,2\n0,a,1,2\n"),
        Err(TrajectoryError::BadVehicleId { line: 3, .. })
    ));
    assert!(matches!(
        read_all("t,vehicle,x,v\n0,-1,1,2\n"),
        Err(TrajectoryError::BadVehicleId { line: 2, .. })
    ));
    // Time going back at line 6.
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n1,1,1,1\n0.5,0,3,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::UnsortedTime { line: 6, .. })
    ));
    // Vehicle 1 missing at t = 1 (lines 4-4).
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n2,0,3,1\n2,1,2,1\n";
    let e = read_all(text).unwrap_err();
    assert!(
        matches!(&e, TrajectoryError::MissingVehicle { first_line: 4, last_line: 4, vehicle, t_s } if *t_s == 1.0 && vehicle == "1"),
        "{e}"
    );
    // Missing at the last step too.
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,1,2,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::MissingVehicle { vehicle, .. }) if vehicle == "0"
    ));
    // A newcomer at line 6, a duplicate at line 3 (first step) and line 6 (later step).
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,0,2,1\n1,1,1,1\n1,2,0,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::UnexpectedVehicle {
            line: 6,
            vehicle,
            ..
        }) if vehicle == "2"
    ));
    let text = "t,vehicle,x,v\n0,0,1,1\n0,0,0,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::DuplicateVehicle {
            line: 3,
            vehicle,
            ..
        }) if vehicle == "0"
    ));
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n1,1,2,1\n1,1,1,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::DuplicateVehicle {
            line: 5,
            vehicle,
            ..
        }) if vehicle == "1"
    ));
    // Interval 0.1 then 0.2 at line 4.
    let text = "t,vehicle,x,v\n0,0,1,1\n0.1,0,2,1\n0.3,0,3,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::NonUniformSampling { line: 4, .. })
    ));
    // Not UTF-8 at line 2 (a used cell), and in the header.
    let mut r = TrajectoryReader::new(Cursor::new(
        b"t,vehicle,x,v,note\n\xff,0,1,1,\xfe\n".to_vec(),
    ))
    .unwrap();
    assert!(matches!(
        r.next_step(),
        Err(TrajectoryError::NonNumeric {
            line: 2,
            column: "t",
            ..
        })
    ));
    // Bytes that are not UTF-8 in an ignored column are no concern.
    let mut r = TrajectoryReader::new(Cursor::new(
        b"t,vehicle,x,v,note\n0,0,1,1,\xfe\n1,0,2,1,\xfe\n".to_vec(),
    ))
    .unwrap();
    assert!(r.next_step().unwrap().is_some());
    assert!(matches!(
        TrajectoryReader::new(Cursor::new(b"t,\xffvehicle\n".to_vec())),
        Err(TrajectoryError::NotText { line: 1 })
    ));
}

/// Hands its bytes over one at a time: every row straddles csv's buffer refills.
struct Trickle(Cursor<Vec<u8>>);

impl Read for Trickle {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = buf.len().min(1);
        self.0.read(&mut buf[..n])
    }
}

/// The line of the error reading `text`, with all its bytes at once and one by one.
fn lines_of(text: &str) -> (Option<u64>, Option<u64>) {
    let bytes = text.as_bytes().to_vec();
    let whole = read_with(Cursor::new(bytes.clone()), b',');
    let trickled = read_with(Trickle(Cursor::new(bytes)), b',');
    (
        whole.err().and_then(|e| e.line()),
        trickled.err().and_then(|e| e.line()),
    )
}

#[test]
fn quoted_fields_hold_delimiters_quotes_and_line_breaks() {
    // Line 3 holds a comma in `kind` and a quoted `x`; the note of line 4 runs on to
    // line 5; line 6 is the one with a bad speed.
    let text = "t,\"vehicle\",kind,x,v,note\n\
                0,0,leader,100,20,\"say \"\"hi\"\"\"\n\
                0,1,\"hdv, red\",\"70.5\",21,\n\
                1,0,leader,120,20,\"two\n\
                lines\"\n\
                1,1,hdv,90,fast,\n";
    let e = read_all(text).unwrap_err();
    assert!(
        matches!(&e, TrajectoryError::NonNumeric { line: 6, column: "v", text } if text == "fast"),
        "{e}"
    );
    let steps = read_all(&text.replace("fast", "21")).unwrap();
    assert_eq!(steps.len(), 2);
    assert_eq!(steps[0].2, [20.0, 21.0]);
    assert_eq!(steps[0].3[1], 100.0 - 70.5);
    assert_eq!(steps[1].3[1], 120.0 - 90.0);
    // A delimiter inside a quoted used cell is part of it: not a number.
    let e = read_all("t,vehicle,x,v\n0,0,\"1,5\",2\n").unwrap_err();
    assert!(
        matches!(&e, TrajectoryError::NonNumeric { line: 2, column: "x", text } if text == "1,5"),
        "{e}"
    );
}

#[test]
fn semicolons_and_tabs_read_as_commas_do() {
    let text = "t,vehicle,kind,x,v,a,spacing,gap\n0,0,leader,100,20,0,,\n\
                0,1,hdv,70,20,0,30,25\n1,0,leader,120,20,0,,\n1,1,hdv,91,19,0,29,24\n";
    let commas = read_all(text).unwrap();
    assert_eq!(commas[1].4[1], 24.0);
    for delimiter in [b';', b'\t', b'|', b' '] {
        let other = text.replace(',', &char::from(delimiter).to_string());
        let steps = read_with(Cursor::new(other.into_bytes()), delimiter).unwrap();
        assert_eq!(format!("{steps:?}"), format!("{commas:?}"), "{delimiter}");
    }
    // A comma is an ordinary character in a ';' file; a ',' file read with ';' has one
    // column.
    let semi = "t;vehicle;kind;x;v\n0;0;a,b;100;20\n1;0;a,b;101;20\n";
    assert_eq!(read_with(Cursor::new(semi), b';').unwrap().len(), 2);
    assert!(matches!(
        read_with(Cursor::new(text), b';'),
        Err(TrajectoryError::MissingColumn { column: "t" })
    ));
}

#[test]
fn line_numbers_count_blank_lines_crlf_and_a_missing_last_newline() {
    // Header on line 1, an empty line, a row on line 3, a line of spaces, an empty line,
    // the bad row on line 6, with or without a newline after it.
    for end in ["", "\n", "\r\n"] {
        let text = format!("t,vehicle,x,v\r\n\r\n0,0,1,1\r\n   \r\n\n0,1,0,x{end}");
        assert_eq!(lines_of(&text), (Some(6), Some(6)), "{text:?}");
    }
    // Blank lines before the header.
    assert_eq!(
        lines_of("\n \n\nt,vehicle,x,v\n0,0,1,z\n"),
        (Some(5), Some(5))
    );
    // A last row after an empty line and no newline, and one line earlier with one:
    // the same byte and newline counts, told apart by how the file ends.
    assert_eq!(
        lines_of("t,vehicle,x,v\n0,0,1,1\n\n0,1,0,z"),
        (Some(4), Some(4))
    );
    assert_eq!(
        lines_of("t,vehicle,x,v\n0,0,1,1\n0,1,0,z\n"),
        (Some(3), Some(3))
    );
    // A quoted line break in the header and another in a row.
    let text = "t,vehicle,x,v,\"a\nnote\"\n0,0,1,1,\"b\n\nc\"\n\n0,1,0,z,\n";
    assert_eq!(lines_of(text), (Some(7), Some(7)));
    // A vehicle missing from the step on lines 5-7 (a blank line between).
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,2,1,1\n";
    let e = read_all(text).unwrap_err();
    assert!(
        matches!(e, TrajectoryError::UnexpectedVehicle { line: 7, .. }),
        "{e}"
    );
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,0,1,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::DuplicateVehicle { line: 7, .. })
    ));
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n1,0,1,1";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::DuplicateVehicle { line: 7, .. })
    ));
    let text = "t,vehicle,x,v\n0,0,1,1\n0,1,0,1\n\n1,0,2,1\n\n\n2,0,2,1\n2,1,2,1\n";
    assert!(matches!(
        read_all(text),
        Err(TrajectoryError::MissingVehicle {
            first_line: 5,
            last_line: 5,
            vehicle,
            ..
        }) if vehicle == "1"
    ));
}

#[test]
fn delimiters_that_cannot_separate_fields_are_refused() {
    for ok in [b',', b';', b'\t', b'|', b' ', b':', b'/'] {
        assert_eq!(check_delimiter(ok).unwrap(), ok);
    }
    for bad in [
        b'"', b'\n', b'\r', b'a', b'E', b'7', b'.', b'-', b'+', 0, 0x1b, 0x7f, 0xe9,
    ] {
        assert!(
            matches!(check_delimiter(bad), Err(TrajectoryError::BadDelimiter { delimiter, .. }) if delimiter == bad),
            "{bad}"
        );
    }
    let e = TrajectoryReader::with_delimiter(Cursor::new(b"t\"vehicle\"x\"v\n"), b'"')
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "delimiter `\"` cannot separate fields: it is the quote character"
    );
    assert!(e.is_bad_input() && e.line().is_none());
    let e = check_delimiter(b'\n').unwrap_err();
    assert_eq!(
        e.to_string(),
        "delimiter `\\n` cannot separate fields: it ends lines"
    );
}

#[test]
fn printed_times_with_rounding_are_uniform() {
    // 0.1 k printed by accumulation: 0.30000000000000004 and friends.
    let mut text = String::from("t,vehicle,x,v\n");
    let mut t = 0.0f64;
    for _ in 0..1000 {
        text.push_str(&format!("{t},0,{t},1\n"));
        t += 0.1;
    }
    assert_eq!(read_all(&text).unwrap().len(), 1000);
}

#[test]
fn names_are_ordered_with_numbers_inside_compared_as_numbers() {
    use std::cmp::Ordering::*;
    assert_eq!(natural_cmp("veh2", "veh10"), Less);
    assert_eq!(natural_cmp("veh10", "veh9"), Greater);
    assert_eq!(natural_cmp("a", "a1"), Less);
    // Equal numbers: the whole text decides, so the order stays total.
    assert_eq!(natural_cmp("veh007", "veh7"), Less);
    assert_eq!(natural_cmp("car", "bus"), Greater);
    let text = "t,vehicle,x,v\n0,veh10,70,10\n0,veh2,100,10\n1,veh2,110,10\n1,veh10,80,10\n";
    let mut r = TrajectoryReader::new(Cursor::new(text)).unwrap();
    let step = r.next_step().unwrap().unwrap();
    assert_eq!(step.sample.spacing_m[1], 30.0);
    assert_eq!(r.vehicle_names().unwrap(), ["veh2", "veh10"]);
    // Numbers by first appearance.
    assert_eq!(r.vehicle_ids(), [1, 0]);
    assert!(r.next_step().unwrap().is_some());
    // A name among numbers, and an unknown name later.
    let e = TrajectoryReader::new(Cursor::new("t,vehicle,x,v\n0,1,1,1\n0,b,1,1\n"))
        .unwrap()
        .next_step()
        .unwrap_err();
    assert!(
        matches!(e, TrajectoryError::BadVehicleId { line: 3, .. }),
        "{e}"
    );
    let text = "t,vehicle,x,v\n0,a,1,1\n1,b,1,1\n";
    let mut r = TrajectoryReader::new(Cursor::new(text)).unwrap();
    r.next_step().unwrap();
    let e = r.next_step().map(|_| ()).unwrap_err();
    assert!(
        matches!(&e, TrajectoryError::UnexpectedVehicle { vehicle, line: 3, .. } if vehicle == "b"),
        "{e}"
    );
}
