//! The MCAP log, read back with readers we did not write: the `mcap` crate's (every test), the
//! official Python reader (when installed), and the trajectory CSV of the same frames.
//!
//! The frames are synthetic, with closed forms: vehicle i moves at
//! `v_i(t) = V + A_i sin(ωt − iφ)`, so `x_i(t) = x_i(0) + V t − (A_i/ω) cos(ωt − iφ)` and
//! `a_i(t) = A_i ω cos(ωt − iφ)`, on an open road or a ring.

use std::collections::BTreeMap;
use std::io::Cursor;

use mcap::{MessageStream, Summary};
use prost_reflect::{
    DescriptorPool, DynamicMessage, Kind, MessageDescriptor, ReflectMessage, SerializeOptions,
    Value as ReflectValue,
};
use serde_json::Value;
use stopgo_sim::observer::{EndReason, Frame, Observer, RunEnd, RunEvent, RunInfo, VehicleKind};
use stopgo_sinks::csv::CsvSink;
use stopgo_sinks::inspect::{inspect_bytes, InspectError};
use stopgo_sinks::mcap::schema;
use stopgo_sinks::mcap::{ColorBy, LogCompression, McapOptions, McapSink};

const SCENARIO_TEXT: &str = r#"{"format": 1, "name": "synthetic", "seed": 42}"#;

/// A platoon in closed form, sampled on a grid.
struct Synthetic {
    kinds: Vec<VehicleKind>,
    lengths_m: Vec<f64>,
    ring_length_m: Option<f64>,
    dt_s: f64,
    record_every: u64,
    frames: Vec<Sampled>,
}

#[derive(Clone)]
struct Sampled {
    step: u64,
    t_s: f64,
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    spacing: Vec<f64>,
    gap: Vec<f64>,
}

impl Synthetic {
    /// `n` vehicles, 30 m apart, speed 20 + A_i sin(0.5 t − i), A_i = 1.3^i m/s: gaps stay
    /// above 18 m, TTC dips below 15 s and spacings leave [27, 33] m now and then.
    fn new(n: usize, ring_length_m: Option<f64>, steps: u64, record_every: u64) -> Self {
        let (v0, omega, phi, dt) = (20.0, 0.5, 1.0, 0.1);
        let kinds: Vec<VehicleKind> = (0..n)
            .map(|i| match (i, ring_length_m) {
                (0, None) => VehicleKind::Leader,
                (i, _) if i % 3 == 1 => VehicleKind::Cav,
                _ => VehicleKind::Hdv,
            })
            .collect();
        let lengths_m: Vec<f64> = (0..n).map(|i| 4.5 + 0.25 * (i % 3) as f64).collect();
        let amp = |i: usize| 1.3f64.powi(i as i32);
        let mut frames = Vec::new();
        for step in (0..=steps).step_by(record_every as usize) {
            let t = step as f64 * dt;
            let phase = |i: usize| omega * t - phi * i as f64;
            let x: Vec<f64> = (0..n)
                .map(|i| 1000.0 - 30.0 * i as f64 + v0 * t - amp(i) / omega * phase(i).cos())
                .collect();
            let v: Vec<f64> = (0..n).map(|i| v0 + amp(i) * phase(i).sin()).collect();
            let a: Vec<f64> = (0..n).map(|i| amp(i) * omega * phase(i).cos()).collect();
            let mut spacing = vec![f64::NAN; n];
            let mut gap = vec![f64::NAN; n];
            for i in 0..n {
                let p = match (i, ring_length_m) {
                    (0, None) => continue,
                    (0, Some(_)) => n - 1,
                    _ => i - 1,
                };
                let h = x[p] - x[i];
                spacing[i] = match ring_length_m {
                    Some(l) => h.rem_euclid(l),
                    None => h,
                };
                gap[i] = spacing[i] - lengths_m[p];
            }
            frames.push(Sampled {
                step,
                t_s: t,
                x,
                v,
                a,
                spacing,
                gap,
            });
        }
        Self {
            kinds,
            lengths_m,
            ring_length_m,
            dt_s: dt,
            record_every,
            frames,
        }
    }

    fn info(&self) -> RunInfo<'_> {
        RunInfo {
            scenario_name: "synthetic",
            seed: 42,
            dt_s: self.dt_s,
            steps: self.frames.last().map_or(0, |f| f.step),
            record_every: self.record_every,
            kinds: &self.kinds,
            lengths_m: &self.lengths_m,
            ring_length_m: self.ring_length_m,
        }
    }

    fn frame(s: &Sampled) -> Frame<'_> {
        Frame {
            step: s.step,
            t_s: s.t_s,
            x_m: &s.x,
            v_mps: &s.v,
            a_mps2: &s.a,
            spacing_m: &s.spacing,
            gap_m: &s.gap,
            predecessor: &[],
        }
    }

    /// Runs the frames through `observer` (events injected before the frame of their step).
    fn drive<O: Observer>(&self, observer: &mut O, events: &[(u64, RunEvent)], end: EndReason) {
        observer.start(&self.info()).unwrap();
        let mut last = (0, 0.0);
        for s in &self.frames {
            for (_, e) in events.iter().filter(|(step, _)| *step == s.step) {
                observer.event(e).unwrap();
            }
            observer.record(&Self::frame(s)).unwrap();
            last = (s.step, s.t_s);
        }
        observer
            .finish(&RunEnd {
                reason: end,
                steps: last.0,
                t_end_s: last.1,
                wall_s: 0.25,
            })
            .unwrap();
    }

    /// TTC by docs/model.md §6 from the frame itself: NaN where undefined.
    fn ttc(&self, s: &Sampled, i: usize) -> f64 {
        let n = s.v.len();
        let p = match (i, self.ring_length_m) {
            (0, None) => return f64::NAN,
            (0, Some(_)) => n - 1,
            _ => i - 1,
        };
        let (gap, closing) = (s.gap[i], s.v[i] - s.v[p]);
        if gap <= 0.0 {
            0.0
        } else if closing > 0.0 {
            gap / closing
        } else {
            f64::NAN
        }
    }
}

fn options() -> McapOptions {
    McapOptions {
        scenario_text: SCENARIO_TEXT.into(),
        scenario_file: Some("scenarios/synthetic.json".into()),
        stopgo_version: "9.9.9-test".into(),
        ttc_threshold_s: 15.0,
        spacing_min_m: Some(27.0),
        spacing_max_m: Some(33.0),
        scene_min_interval_s: 0.0,
        // Small chunks so that the logs have several.
        chunk_size_bytes: 64 << 10,
        ..McapOptions::default()
    }
}

fn write_log(
    synthetic: &Synthetic,
    options: McapOptions,
    events: &[(u64, RunEvent)],
    end: EndReason,
) -> Vec<u8> {
    let mut sink = McapSink::create(Cursor::new(Vec::new()), options).unwrap();
    synthetic.drive(&mut sink, events, end);
    sink.into_inner().unwrap().into_inner()
}

struct Read {
    log_time: u64,
    publish_time: u64,
    sequence: u32,
    json: Value,
}

/// Every message by topic, with the `mcap` crate's linear reader, each decoded with the
/// schema its channel has in the file (the `FileDescriptorSet`), into JSON with the proto
/// field names, defaults included, enums by name, timestamps as RFC 3339 text. Panics on a message the schema does
/// not accept or on a field it does not know.
fn messages(bytes: &[u8]) -> BTreeMap<String, Vec<Read>> {
    let mut out: BTreeMap<String, Vec<Read>> = BTreeMap::new();
    let mut pools: BTreeMap<u16, MessageDescriptor> = BTreeMap::new();
    // Every chunk's CRC checked too.
    for m in MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
        .unwrap()
    {
        let m = m.unwrap();
        let desc = pools.entry(m.channel.id).or_insert_with(|| {
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            assert_eq!(schema.encoding, "protobuf", "{}", m.channel.topic);
            assert_eq!(
                m.channel.message_encoding, "protobuf",
                "{}",
                m.channel.topic
            );
            let pool = DescriptorPool::decode(&schema.data[..]).expect("a FileDescriptorSet");
            pool.get_message_by_name(&schema.name)
                .unwrap_or_else(|| panic!("{} is not in its own schema", schema.name))
        });
        let json = decode_message(desc, &m.data, &m.channel.topic);
        out.entry(m.channel.topic.clone()).or_default().push(Read {
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            json,
        });
    }
    out
}

/// Fails on any field, at any depth, that the schema does not declare.
fn assert_no_unknown_fields(m: &DynamicMessage, topic: &str) {
    assert_eq!(
        m.unknown_fields().count(),
        0,
        "{topic}: unknown fields in {}",
        m.descriptor().full_name()
    );
    for (_, value) in m.fields() {
        let nested: Vec<&DynamicMessage> = match value {
            ReflectValue::Message(inner) => vec![inner],
            ReflectValue::List(items) => items.iter().filter_map(|v| v.as_message()).collect(),
            _ => Vec::new(),
        };
        for inner in nested {
            assert_no_unknown_fields(inner, topic);
        }
    }
}

fn decode_message(desc: &MessageDescriptor, data: &[u8], topic: &str) -> Value {
    let msg = DynamicMessage::decode(desc.clone(), data)
        .unwrap_or_else(|e| panic!("{topic}: the schema rejects a message: {e}"));
    assert_no_unknown_fields(&msg, topic);
    let options = SerializeOptions::new()
        .use_proto_field_name(true)
        .skip_default_fields(false);
    msg.serialize_with_options(serde_json::value::Serializer, &options)
        .unwrap()
}

/// The vehicle an `/events` text is about: the first `vehicle N` in it.
fn vehicle_in(text: &str) -> u64 {
    let at = text
        .find("vehicle ")
        .unwrap_or_else(|| panic!("no vehicle in {text}"))
        + 8;
    let digits: String = text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().unwrap()
}

/// A `google.protobuf.Timestamp` in its JSON form (`1970-01-01T00:00:10.5Z`), in ns since
/// 1970 (runs shorter than a month).
fn timestamp_ns(v: &Value) -> u64 {
    let text = v.as_str().unwrap_or_else(|| panic!("timestamp {v}"));
    let rest = text
        .strip_prefix("1970-01-")
        .unwrap_or_else(|| panic!("{text}"));
    let day: u64 = rest[..2].parse().unwrap();
    let clock = rest[3..].strip_suffix('Z').unwrap();
    let mut parts = clock.split(':');
    let h: u64 = parts.next().unwrap().parse().unwrap();
    let m: u64 = parts.next().unwrap().parse().unwrap();
    let sec = parts.next().unwrap();
    let (whole, frac) = sec.split_once('.').unwrap_or((sec, ""));
    let frac_ns: u64 = format!("{frac:0<9}").parse().unwrap();
    (((day - 1) * 24 + h) * 60 + m) * 60_000_000_000
        + whole.parse::<u64>().unwrap() * 1_000_000_000
        + frac_ns
}

fn f64_or_nan(v: &Value) -> f64 {
    if v.is_null() {
        f64::NAN
    } else {
        v.as_f64().unwrap()
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

#[test]
fn open_road_log_reads_back_exactly() {
    let syn = Synthetic::new(6, None, 200, 1);
    let bytes = write_log(&syn, options(), &[], EndReason::Completed);
    let by_topic = messages(&bytes);
    assert_section_crcs(&bytes);

    // Schemas and encodings, from the summary.
    let summary = Summary::read(&bytes).unwrap().expect("a summary section");
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                s.name.clone(),
                s.encoding.clone(),
                c.message_encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    let expected = [
        ("/events", "foxglove.Log"),
        ("/metrics", "stopgo.Metrics"),
        ("/platoon/state", "stopgo.PlatoonState"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/tf", "foxglove.FrameTransform"),
    ];
    assert_eq!(topics.len(), expected.len());
    for ((topic, name, enc, msg_enc), (want_topic, want_name)) in topics.iter().zip(expected) {
        assert_eq!((topic.as_str(), name.as_str()), (want_topic, want_name));
        assert_eq!((enc.as_str(), msg_enc.as_str()), ("protobuf", "protobuf"));
    }

    // Statistics, chunk and message indexes, zstd.
    let stats = summary.stats.as_ref().unwrap();
    let n_frames = syn.frames.len() as u64;
    assert_eq!(n_frames, 201);
    let count = |topic: &str| by_topic.get(topic).map_or(0, |v| v.len() as u64);
    assert_eq!(count("/platoon/state"), n_frames);
    assert_eq!(count("/metrics"), n_frames);
    assert_eq!(count("/scene"), n_frames);
    assert_eq!(count("/tf"), n_frames);
    let total: u64 = by_topic.values().map(|v| v.len() as u64).sum();
    assert_eq!(stats.message_count, total);
    for c in summary.channels.values() {
        assert_eq!(
            stats.channel_message_counts.get(&c.id).copied(),
            Some(count(&c.topic))
        );
    }
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, ns(200.0 * 0.1));
    assert!(
        summary.chunk_indexes.len() > 1,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    for chunk in &summary.chunk_indexes {
        assert_eq!(chunk.compression, "zstd");
        // Every chunk holds messages, each indexed by channel.
        assert!(!chunk.message_index_offsets.is_empty());
        assert!(chunk.message_index_length > 0);
    }
    assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());

    // Every state value as it went in, bit for bit; TTC by definition; times in ns.
    let states = &by_topic["/platoon/state"];
    for (k, (read, s)) in states.iter().zip(&syn.frames).enumerate() {
        assert_eq!(read.log_time, ns(s.t_s));
        assert_eq!(read.publish_time, ns(s.t_s));
        assert_eq!(read.sequence as usize, k);
        assert_eq!(read.json["t"].as_f64().unwrap().to_bits(), s.t_s.to_bits());
        let vehicles = read.json["vehicles"].as_array().unwrap();
        assert_eq!(vehicles.len(), 6);
        for (i, veh) in vehicles.iter().enumerate() {
            assert_eq!(veh["id"], i);
            assert_eq!(veh["kind"], syn.kinds[i].as_str());
            let pairs = [
                ("x", s.x[i]),
                ("v", s.v[i]),
                ("a", s.a[i]),
                ("spacing", s.spacing[i]),
                ("gap", s.gap[i]),
                ("ttc", syn.ttc(s, i)),
            ];
            for (key, want) in pairs {
                let got = f64_or_nan(&veh[key]);
                assert!(
                    same(got, want),
                    "t {} vehicle {i} {key}: {got} vs {want}",
                    s.t_s
                );
            }
        }
        // The open-road leader follows nobody.
        assert!(vehicles[0]["spacing"].is_null() && vehicles[0]["gap"].is_null());
        assert!(vehicles[0]["ttc"].is_null());
    }
    // TTC is sometimes defined (closing) and sometimes not, so both branches were checked.
    let defined = states
        .iter()
        .flat_map(|r| r.json["vehicles"].as_array().unwrap().clone())
        .filter(|v| !v["ttc"].is_null())
        .count();
    assert!(defined > 100 && defined < 5 * 201, "{defined} defined TTCs");

    // The scene: the road and the platoon, one cube per vehicle whose centre is half a length
    // behind x (written to the millimetre: the exact values are in the state).
    for (read, s) in by_topic["/scene"].iter().zip(&syn.frames) {
        assert_eq!(read.log_time, ns(s.t_s));
        let entities = read.json["entities"].as_array().unwrap();
        assert_eq!(entities.len(), 2);
        assert_eq!(entities[0]["id"], "road");
        assert_eq!(entities[1]["id"], "platoon");
        for e in entities {
            assert_eq!(e["frame_id"], "world");
            assert_eq!(e["lifetime"], "0s");
            assert_eq!(e["frame_locked"], false);
        }
        let cubes = entities[1]["cubes"].as_array().unwrap();
        assert_eq!(cubes.len(), 6);
        for (i, cube) in cubes.iter().enumerate() {
            let x = cube["pose"]["position"]["x"].as_f64().unwrap();
            assert!((x - (s.x[i] - 0.5 * syn.lengths_m[i])).abs() <= 5e-4 + 1e-9);
            assert_eq!(cube["size"]["x"], syn.lengths_m[i]);
            assert_eq!(cube["size"]["y"], 1.8);
            assert_eq!(cube["size"]["z"], 1.5);
        }
        assert!(entities[0]["cubes"].as_array().unwrap().is_empty());
    }
    // The followed frame sits between the first and the last vehicle.
    for (read, s) in by_topic["/tf"].iter().zip(&syn.frames) {
        assert_eq!(read.json["child_frame_id"], "platoon");
        assert_eq!(read.json["translation"]["x"], 0.5 * (s.x[0] + s.x[5]));
    }

    // Metadata and attachment.
    assert_eq!(summary.metadata_indexes.len(), 2);
    let meta: BTreeMap<String, BTreeMap<String, String>> = summary
        .metadata_indexes
        .iter()
        .map(|idx| {
            let m = mcap::read::metadata(&bytes, idx).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    let scenario = &meta["scenario"];
    assert_eq!(scenario["json"], SCENARIO_TEXT);
    assert_eq!(scenario["seed"], "42");
    assert_eq!(scenario["name"], "synthetic");
    assert_eq!(scenario["stopgo_version"], "9.9.9-test");
    assert_eq!(scenario["file"], "scenarios/synthetic.json");
    let run_end = &meta["run_end"];
    assert_eq!(run_end["reason"], "completed");
    assert_eq!(run_end["interrupted"], "false");
    assert_eq!(run_end["steps"], "200");
    assert_eq!(run_end["frames"], "201");
    assert_eq!(summary.attachment_indexes.len(), 1);
    let attachment = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(attachment.name, "scenario.json");
    assert_eq!(attachment.media_type, "application/json");
    assert_eq!(&attachment.data[..], SCENARIO_TEXT.as_bytes());
}

/// The CRC-32s the file carries of its data section (magic through the last record before
/// the data end) and of its summary (through the footer's offsets), checked by hand.
fn assert_section_crcs(bytes: &[u8]) {
    let n = bytes.len();
    let le64 = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let le32 = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    // The footer: opcode, length, summary start, summary offset start, CRC; then the magic.
    let footer = n - 8 - (1 + 8 + 8 + 8 + 4);
    assert_eq!(bytes[footer], mcap::records::op::FOOTER);
    let summary_start = le64(footer + 9);
    assert!(summary_start > 0);
    assert_eq!(le32(n - 12), crc32fast::hash(&bytes[summary_start..n - 12]));
    // The data end record sits just before the summary.
    let data_end = summary_start - (1 + 8 + 4);
    assert_eq!(bytes[data_end], mcap::records::op::DATA_END);
    assert_eq!(le32(data_end + 9), crc32fast::hash(&bytes[..data_end]));
}

/// Chunks are compressed on a pool of threads and written in order: the file is the same
/// byte for byte on any number of them, and on the writer's thread alone; lz4 and
/// uncompressed chunks hold the same messages.
#[test]
fn chunks_compressed_anywhere_give_the_same_file() {
    let syn = Synthetic::new(6, None, 300, 1);
    let with = |compression, threads| {
        write_log(
            &syn,
            McapOptions {
                compression,
                compression_threads: threads,
                // Many chunks, so that every worker has several in turn.
                chunk_size_bytes: 16 << 10,
                ..options()
            },
            &[],
            EndReason::Completed,
        )
    };
    let zstd = with(LogCompression::Zstd, 2);
    let summary = Summary::read(&zstd).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() > 10,
        "{}",
        summary.chunk_indexes.len()
    );
    assert_section_crcs(&zstd);
    for threads in [0, 1, 3] {
        assert!(
            with(LogCompression::Zstd, threads) == zstd,
            "{threads} threads"
        );
    }
    let decoded = |bytes: &[u8]| -> Vec<(String, u64, u32, Value)> {
        messages(bytes)
            .into_iter()
            .flat_map(|(topic, reads)| {
                reads
                    .into_iter()
                    .map(move |r| (topic.clone(), r.log_time, r.sequence, r.json))
            })
            .collect()
    };
    let want = decoded(&zstd);
    assert_eq!(want.len() as u64, summary.stats.unwrap().message_count);
    for (compression, name) in [(LogCompression::Lz4, "lz4"), (LogCompression::None, "")] {
        for threads in [0, 2] {
            let bytes = with(compression, threads);
            assert_section_crcs(&bytes);
            let s = Summary::read(&bytes).unwrap().unwrap();
            assert!(s.chunk_indexes.iter().all(|c| c.compression == name));
            assert_eq!(s.chunk_indexes.len(), summary.chunk_indexes.len());
            assert!(decoded(&bytes) == want, "{name:?} on {threads} threads");
        }
    }
}

/// The same frames through the CSV sink and the MCAP sink give the same numbers, to the bit,
/// on an open road and on a ring.
#[test]
fn state_equals_the_csv_of_the_same_run() {
    for ring in [None, Some(150.0)] {
        state_equals_the_csv(ring);
    }
}

fn state_equals_the_csv(ring: Option<f64>) {
    let syn = Synthetic::new(5, ring, 120, 3);
    let bytes = write_log(&syn, options(), &[], EndReason::Completed);
    let mut csv = CsvSink::new(Vec::new());
    syn.drive(&mut csv, &[], EndReason::Completed);
    let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
    let mut rows = text.lines();
    assert_eq!(rows.next(), Some("t,vehicle,kind,x,v,a,spacing,gap"));
    let states = &messages(&bytes)["/platoon/state"];
    assert_eq!(states.len(), 41);
    let cell = |s: &str| {
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse::<f64>().unwrap()
        }
    };
    let mut compared = 0;
    for read in states {
        for veh in read.json["vehicles"].as_array().unwrap() {
            let row: Vec<&str> = rows.next().unwrap().split(',').collect();
            assert!(same(cell(row[0]), read.json["t"].as_f64().unwrap()));
            assert_eq!(row[1], veh["id"].to_string());
            assert_eq!(row[2], veh["kind"].as_str().unwrap());
            for (col, key) in [(3, "x"), (4, "v"), (5, "a"), (6, "spacing"), (7, "gap")] {
                assert!(same(cell(row[col]), f64_or_nan(&veh[key])), "{key} {row:?}");
                compared += 1;
            }
        }
    }
    assert_eq!(rows.next(), None);
    assert_eq!(compared, 41 * 5 * 5);
}

/// On a ring of circumference L every cube is on the circle of radius L/2π at the angle of
/// its centre's arc length, yawed along the tangent (a unit quaternion about z).
#[test]
fn ring_scene_is_a_circle() {
    let length_m = 400.0;
    let syn = Synthetic::new(10, Some(length_m), 50, 1);
    let bytes = write_log(&syn, options(), &[], EndReason::Completed);
    let by_topic = messages(&bytes);
    let radius_m = length_m / std::f64::consts::TAU;
    let scenes = &by_topic["/scene"];
    assert_eq!(scenes.len(), 51);
    for (read, s) in scenes.iter().zip(&syn.frames) {
        let cubes = read.json["entities"][1]["cubes"].as_array().unwrap();
        assert_eq!(cubes.len(), 10);
        for (i, cube) in cubes.iter().enumerate() {
            let p = &cube["pose"]["position"];
            let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
            let arc = (s.x[i] - 0.5 * syn.lengths_m[i]).rem_euclid(length_m);
            let theta = std::f64::consts::TAU * arc / length_m;
            // Positions to the millimetre, the quaternion to 1e-6.
            assert!((x - radius_m * theta.cos()).abs() <= 5e-4 + 1e-9);
            assert!((y - radius_m * theta.sin()).abs() <= 5e-4 + 1e-9);
            let q = &cube["pose"]["orientation"];
            let (qz, qw) = (q["z"].as_f64().unwrap(), q["w"].as_f64().unwrap());
            assert_eq!((q["x"].as_f64(), q["y"].as_f64()), (Some(0.0), Some(0.0)));
            assert!((qz * qz + qw * qw - 1.0).abs() < 3e-6);
            // The cube's +x axis, rotated by yaw 2·atan2(qz, qw), is the tangent (−sin θ, cos θ).
            let yaw = 2.0 * qz.atan2(qw);
            assert!(
                (yaw.cos() + theta.sin()).abs() < 1e-5 && (yaw.sin() - theta.cos()).abs() < 1e-5
            );
        }
    }
    // The ring's vehicle 0 follows the last one: its spacing and TTC are defined.
    let first = &by_topic["/platoon/state"][0].json["vehicles"][0];
    assert!(same(
        first["spacing"].as_f64().unwrap(),
        syn.frames[0].spacing[0]
    ));
    assert_eq!(first["kind"], "hdv");
}

/// Events: the onset of each episode, by the definitions, once per vehicle and episode.
#[test]
fn events_are_episode_onsets() {
    let syn = Synthetic::new(6, None, 300, 1);
    let collision = |t_s| RunEvent::Collision {
        t_s,
        follower: 4,
        leader: 3,
        gap_m: -0.25,
    };
    // Reported twice while the vehicles overlap (gaps here are all positive, so the second
    // report comes before any frame could end the episode): logged once.
    let injected = [(100, collision(10.0)), (100, collision(10.0))];
    let bytes = write_log(&syn, options(), &injected, EndReason::Completed);
    let events = &messages(&bytes)["/events"];

    // Expected onsets, from the definitions, over the frames.
    let (thr, lo, hi) = (15.0, 27.0, 33.0);
    let mut want: Vec<(String, u64, u64)> = Vec::new();
    let mut prev = [[false; 3]; 6];
    let names = [
        "ttc_below_threshold",
        "spacing_below_min",
        "spacing_above_max",
    ];
    for s in &syn.frames {
        if s.step == 100 {
            want.push(("collision".into(), 4, ns(10.0)));
        }
        for (i, was) in prev.iter_mut().enumerate() {
            let now = [syn.ttc(s, i) <= thr, s.spacing[i] < lo, s.spacing[i] > hi];
            for k in 0..3 {
                if now[k] && !was[k] {
                    want.push((names[k].into(), i as u64, ns(s.t_s)));
                }
            }
            *was = now;
        }
    }
    let got: Vec<(String, u64, u64)> = events
        .iter()
        .filter(|e| e.json["name"] != "run")
        .map(|e| {
            (
                e.json["name"].as_str().unwrap().to_string(),
                vehicle_in(e.json["message"].as_str().unwrap()),
                e.log_time,
            )
        })
        .collect();
    assert!(want.iter().filter(|w| w.0 == "ttc_below_threshold").count() >= 3);
    assert!(want.iter().filter(|w| w.0 == "spacing_below_min").count() >= 3);
    assert!(want.iter().filter(|w| w.0 == "spacing_above_max").count() >= 3);
    let mut sorted_want = want.clone();
    sorted_want.sort();
    let mut sorted_got = got.clone();
    sorted_got.sort();
    assert_eq!(sorted_got, sorted_want);
    // Foxglove's fields, with the time in the message and the levels of foxglove.LogLevel.
    for e in events {
        assert_eq!(timestamp_ns(&e.json["timestamp"]), e.log_time);
        let level = e.json["level"].as_str().unwrap();
        match e.json["name"].as_str().unwrap() {
            "collision" => assert_eq!(level, "ERROR"),
            "run" => assert_eq!(level, "INFO"),
            _ => assert_eq!(level, "WARNING"),
        }
        assert!(!e.json["message"].as_str().unwrap().is_empty());
        assert_eq!(
            (e.json["file"].as_str(), e.json["line"].as_u64()),
            (Some(""), Some(0))
        );
        // The vehicle first, with the value: `t = 10.000 s: vehicle 4 (hdv) collided …`.
        if e.json["name"] != "run" {
            let text = e.json["message"].as_str().unwrap();
            assert!(
                text.starts_with("t = ") && text.contains(": vehicle "),
                "{text}"
            );
        }
    }
    // A start and an end of run.
    assert_eq!(events.iter().filter(|e| e.json["name"] == "run").count(), 2);
}

/// `/metrics` against the definitions (docs/model.md §6), computed here from the frames.
#[test]
fn metrics_follow_the_definitions() {
    let syn = Synthetic::new(6, None, 600, 2);
    let bytes = write_log(&syn, options(), &[], EndReason::Completed);
    let metrics = &messages(&bytes)["/metrics"];
    assert_eq!(metrics.len(), syn.frames.len());
    let (thr, dt) = (15.0, 0.2);
    let (mut tet, mut tit, mut min_ttc) = (0.0, 0.0, f64::INFINITY);
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    for (read, s) in metrics.iter().zip(&syn.frames) {
        for i in 0..6 {
            let ttc = syn.ttc(s, i);
            if ttc <= thr {
                tet += dt;
                tit += (thr - ttc) * dt;
            }
            if ttc < min_ttc {
                min_ttc = ttc;
            }
            lo[i] = lo[i].min(s.v[i]);
            hi[i] = hi[i].max(s.v[i]);
        }
        let m = &read.json;
        let close = |got: f64, want: f64| (got - want).abs() <= 1e-9 * want.abs().max(1.0);
        assert!(
            close(m["tet_s"].as_f64().unwrap(), tet),
            "{} vs {tet}",
            m["tet_s"]
        );
        assert!(close(m["tit_s2"].as_f64().unwrap(), tit));
        if min_ttc.is_finite() {
            assert_eq!(m["min_ttc_s"].as_f64().unwrap(), min_ttc);
        } else {
            assert!(m["min_ttc_s"].is_null());
        }
        assert_eq!(m["collided"], false);
        let half = |i: usize| 0.5 * (hi[i] - lo[i]);
        let (worst, who) = (1..6)
            .map(|i| (half(i) / half(0), i))
            .fold((f64::NEG_INFINITY, 0), |b, c| if c.0 > b.0 { c } else { b });
        if half(0) > 0.0 {
            assert!(close(m["worst_amplification"].as_f64().unwrap(), worst));
            assert_eq!(m["worst_amplification_vehicle"].as_u64(), Some(who as u64));
        } else {
            assert!(m["worst_amplification"].is_null());
        }
    }
    // Amplitudes grow 1.3× per vehicle, so after 60 s (4.8 periods) the last vehicle is the
    // worst, 1.3^5 ≈ 3.713 times the leader up to the sampling of the peaks: a sample is at
    // most ωΔt/2 = 0.05 rad from a peak, so each half range is within a factor
    // cos 0.05 ≈ 1 − 0.00125 of its amplitude, and the ratio within ±0.125 % (±0.0047).
    let last = &metrics.last().unwrap().json;
    assert_eq!(last["worst_amplification_vehicle"], 5);
    let ratio = last["worst_amplification"].as_f64().unwrap();
    assert!((ratio - 1.3f64.powi(5)).abs() < 0.0047, "{ratio}");
    assert!(tet > 0.0);
}

/// A run stopped from outside (what the CLI does on Ctrl-C): the log is whole, holds what was
/// simulated, and says it was interrupted.
#[test]
fn interrupted_run_reads_back_and_says_so() {
    let mut syn = Synthetic::new(4, None, 300, 1);
    syn.frames.truncate(137);
    let bytes = write_log(&syn, options(), &[], EndReason::Interrupted);
    let summary = inspect_bytes(&bytes).unwrap();
    assert!(summary.indexed);
    let end = summary.run_end.as_ref().unwrap();
    assert_eq!(end.reason, "interrupted");
    assert!(end.interrupted);
    assert_eq!(end.frames, Some(137));
    assert_eq!(end.steps, Some(136));
    assert_eq!(summary.topic("/platoon/state").unwrap().messages, 137);
    assert_eq!(summary.end_ns, Some(ns(13.6)));
    // The mcap crate reads it too, to the last frame.
    assert_eq!(messages(&bytes)["/platoon/state"].len(), 137);
    let last_event = summary.events.last().unwrap();
    assert_eq!(last_event.name, "run");
    assert!(
        last_event.message.contains("interrupted"),
        "{}",
        last_event.message
    );
}

/// A collision stop, a non-finite state and a failed output end the log properly too, marked
/// by their reason.
#[test]
fn collision_and_failure_endings_are_marked() {
    let syn = Synthetic::new(3, None, 20, 1);
    for (reason, name) in [
        (EndReason::Collision, "collision"),
        (
            EndReason::NonFinite {
                t_s: 2.0,
                vehicle: 1,
            },
            "non_finite",
        ),
        (
            EndReason::OutputFailed {
                message: "No space left on device".into(),
            },
            "output_failed",
        ),
        (EndReason::Completed, "completed"),
    ] {
        let bytes = write_log(&syn, options(), &[], reason);
        let end = inspect_bytes(&bytes).unwrap().run_end.unwrap();
        assert_eq!(end.reason, name);
        assert_eq!(end.interrupted, name != "completed");
    }
}

/// A writer whose bytes stay reachable after the sink that owns it is gone.
#[derive(Clone, Default)]
struct SharedCursor(std::sync::Arc<std::sync::Mutex<Cursor<Vec<u8>>>>);

impl std::io::Write for SharedCursor {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for SharedCursor {
    fn seek(&mut self, p: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.lock().unwrap().seek(p)
    }
}

/// A sink dropped without `finish` (the run's code returned early) still leaves a whole file.
#[test]
fn dropped_sink_closes_the_log_as_aborted() {
    let syn = Synthetic::new(3, None, 30, 1);
    let shared = SharedCursor::default();
    let mut sink = McapSink::create(shared.clone(), options()).unwrap();
    sink.start(&syn.info()).unwrap();
    for s in &syn.frames[..10] {
        sink.record(&Synthetic::frame(s)).unwrap();
    }
    drop(sink);
    let bytes = shared.0.lock().unwrap().get_ref().clone();
    let summary = inspect_bytes(&bytes).unwrap();
    let end = summary.run_end.clone().unwrap();
    assert_eq!((end.reason.as_str(), end.interrupted), ("aborted", true));
    assert_eq!(summary.topic("/platoon/state").unwrap().messages, 10);
}

#[test]
fn inspect_reports_what_was_written() {
    let syn = Synthetic::new(6, None, 100, 1);
    let injected = [(
        50,
        RunEvent::Collision {
            t_s: 5.0,
            follower: 2,
            leader: 1,
            gap_m: -0.1,
        },
    )];
    let bytes = write_log(&syn, options(), &injected, EndReason::Collision);
    let s = inspect_bytes(&bytes).unwrap();
    let sc = s.scenario.as_ref().unwrap();
    assert_eq!(sc.name.as_deref(), Some("synthetic"));
    assert_eq!(sc.seed, Some(42));
    assert_eq!(sc.stopgo_version.as_deref(), Some("9.9.9-test"));
    assert_eq!(s.compression, vec!["zstd".to_string()]);
    assert_eq!(s.start_ns, Some(0));
    assert_eq!(s.end_ns, Some(ns(10.0)));
    assert!((s.duration_s.unwrap() - 10.0).abs() < 1e-12);
    let by_topic = messages(&bytes);
    for t in &s.topics {
        assert_eq!(t.messages, by_topic[&t.topic].len() as u64, "{}", t.topic);
        assert_eq!(t.message_encoding, "protobuf");
    }
    assert_eq!(s.topics.len(), 5);
    assert_eq!(
        s.messages,
        by_topic.values().map(|v| v.len() as u64).sum::<u64>()
    );
    assert_eq!(s.events.len(), by_topic["/events"].len());
    let collision = s.events.iter().find(|e| e.name == "collision").unwrap();
    assert_eq!(
        (collision.vehicle, collision.t_s, collision.level),
        (Some(2), 5.0, 4)
    );
    assert_eq!(s.attachments.len(), 1);
    assert_eq!(s.attachments[0].bytes, SCENARIO_TEXT.len() as u64);
    assert_eq!(
        s.metadata,
        vec!["scenario".to_string(), "run_end".to_string()]
    );
    assert!(s.library.starts_with("stopgo 9.9.9-test"));
    // The JSON form carries the same.
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["scenario"]["seed"], 42);
    assert_eq!(json["run_end"]["reason"], "collision");
}

/// A log without a summary section (another writer's) is scanned from start to end.
#[test]
fn inspect_scans_a_log_without_summary() {
    let mut out = Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new()
            .emit_summary_records(false)
            .emit_summary_offsets(false)
            .emit_statistics(false)
            .create(&mut out)
            .unwrap();
        let schema = w.add_schema("foxglove.Log", "protobuf", b"").unwrap();
        let events = w
            .add_channel(schema, "/events", "protobuf", &BTreeMap::new())
            .unwrap();
        let other = w
            .add_channel(0, "/other", "json", &BTreeMap::new())
            .unwrap();
        for (k, channel) in [events, other, other, events, other]
            .into_iter()
            .enumerate()
        {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: k as u32,
                log_time: 1_000_000_000 * (k as u64 + 1),
                publish_time: 0,
            };
            // Without a timestamp: its time is the log time.
            let data = prost::Message::encode_to_vec(&foxglove::messages::Log {
                level: 3,
                name: "x".into(),
                message: format!("m{k}"),
                ..Default::default()
            });
            w.write_to_known_channel(&header, &data).unwrap();
        }
        let mut meta = BTreeMap::new();
        meta.insert("name".to_string(), "foreign".to_string());
        meta.insert("seed".to_string(), "5".to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: "scenario".into(),
            metadata: meta,
        })
        .unwrap();
        w.finish().unwrap();
    }
    let bytes = out.into_inner();
    let s = inspect_bytes(&bytes).unwrap();
    assert!(!s.indexed);
    assert_eq!(s.messages, 5);
    let counts: Vec<(&str, u64)> = s
        .topics
        .iter()
        .map(|t| (t.topic.as_str(), t.messages))
        .collect();
    assert_eq!(counts, vec![("/events", 2), ("/other", 3)]);
    assert_eq!(
        (s.start_ns, s.end_ns),
        (Some(1_000_000_000), Some(5_000_000_000))
    );
    // Events take their time from log_time when the message has no timestamp.
    let times: Vec<f64> = s.events.iter().map(|e| e.t_s).collect();
    assert_eq!(times, vec![1.0, 4.0]);
    assert_eq!(s.scenario.unwrap().seed, Some(5));
    assert!(s.run_end.is_none());
}

/// Cut anywhere, the log is refused as truncated; a foreign file as not MCAP; damaged bytes
/// give an error or a reading, never a crash.
#[test]
fn truncated_foreign_and_damaged_files() {
    let syn = Synthetic::new(4, None, 60, 1);
    let bytes = write_log(&syn, options(), &[], EndReason::Completed);
    for cut in [
        0,
        1,
        8,
        9,
        100,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 1,
    ] {
        match inspect_bytes(&bytes[..cut]) {
            Err(InspectError::Truncated { bytes: b }) => assert_eq!(b, cut as u64),
            Err(InspectError::NotMcap) => assert!(cut < 8, "cut {cut}"),
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    for foreign in [
        &b""[..],
        b"t,vehicle,kind,x,v,a,spacing,gap\n",
        SCENARIO_TEXT.as_bytes(),
    ] {
        assert!(matches!(inspect_bytes(foreign), Err(InspectError::NotMcap)));
    }
    // Flip one byte at a time across the file: whatever comes out, no panic escapes.
    let step = (bytes.len() / 400).max(1);
    let mut errors = 0;
    for pos in (8..bytes.len() - 8).step_by(step) {
        let mut damaged = bytes.clone();
        damaged[pos] ^= 0x5a;
        if inspect_bytes(&damaged).is_err() {
            errors += 1;
        }
    }
    assert!(errors > 0);
}

/// The message `name` of a channel's schema data.
fn descriptor_of(spec: &schema::ChannelSpec) -> MessageDescriptor {
    let pool = DescriptorPool::decode(spec.schema_data.as_slice())
        .unwrap_or_else(|e| panic!("{}: not a FileDescriptorSet: {e}", spec.topic));
    pool.get_message_by_name(spec.schema_name)
        .unwrap_or_else(|| panic!("{}: {} not in its schema", spec.topic, spec.schema_name))
}

/// Every schema is a `FileDescriptorSet` that holds its message; Foxglove's are Foxglove's
/// (the fields of its published schemas), stopgo's have presence exactly where a value can be
/// undefined.
#[test]
fn schemas_are_protobuf_descriptor_sets() {
    let channels = schema::channels();
    let topics: Vec<&str> = channels.iter().map(|c| c.topic).collect();
    assert_eq!(
        topics,
        ["/platoon/state", "/scene", "/tf", "/events", "/metrics"]
    );
    for spec in &channels {
        assert_eq!(
            (spec.schema_encoding, spec.message_encoding),
            ("protobuf", "protobuf")
        );
        descriptor_of(spec);
    }
    let find = |topic: &str| descriptor_of(channels.iter().find(|c| c.topic == topic).unwrap());
    let names = |d: &MessageDescriptor| -> Vec<String> {
        d.fields().map(|f| f.name().to_string()).collect()
    };
    let scene = find("/scene");
    assert_eq!(scene.full_name(), "foxglove.SceneUpdate");
    assert_eq!(names(&scene), ["deletions", "entities"]);
    let entity = scene.get_field_by_name("entities").unwrap();
    let Kind::Message(entity) = entity.kind() else {
        panic!("entities")
    };
    for field in ["timestamp", "frame_id", "id", "lifetime", "cubes", "lines"] {
        assert!(
            entity.get_field_by_name(field).is_some(),
            "SceneEntity.{field}"
        );
    }
    assert_eq!(
        names(&find("/events")),
        ["timestamp", "level", "message", "name", "file", "line"]
    );
    assert_eq!(
        names(&find("/tf")),
        [
            "timestamp",
            "parent_frame_id",
            "child_frame_id",
            "translation",
            "rotation"
        ]
    );
    let state = find("/platoon/state");
    assert_eq!(state.full_name(), "stopgo.PlatoonState");
    assert_eq!(names(&state), ["t", "vehicles"]);
    let vehicles = state.get_field_by_name("vehicles").unwrap();
    assert!(vehicles.is_list());
    let Kind::Message(vehicle) = vehicles.kind() else {
        panic!("vehicles")
    };
    assert_eq!(
        names(&vehicle),
        [
            "id",
            "kind",
            "x",
            "v",
            "a",
            "spacing",
            "gap",
            "ttc",
            "predecessor"
        ]
    );
    let optional = |d: &MessageDescriptor| -> Vec<String> {
        d.fields()
            .filter(|f| f.field_descriptor_proto().proto3_optional())
            .map(|f| f.name().to_string())
            .collect()
    };
    assert_eq!(optional(&vehicle), ["spacing", "gap", "ttc", "predecessor"]);
    let Kind::Enum(kind) = vehicle.get_field_by_name("kind").unwrap().kind() else {
        panic!("kind")
    };
    let kinds: Vec<String> = kind.values().map(|v| v.name().to_string()).collect();
    assert_eq!(kinds, ["leader", "hdv", "cav"]);
    let metrics = find("/metrics");
    assert_eq!(metrics.full_name(), "stopgo.Metrics");
    assert_eq!(
        optional(&metrics),
        [
            "min_ttc_s",
            "min_gap_m",
            "max_speed_amplitude_mps",
            "worst_amplification",
            "worst_amplification_vehicle"
        ]
    );
}

/// Every value of a decoded message, at any depth, is not NaN (undefined is absent).
fn assert_no_nan(value: &Value, path: &str) {
    match value {
        Value::String(s) => assert!(s != "NaN" && !s.contains("Infinity"), "{path}: {s}"),
        Value::Array(items) => {
            for (k, v) in items.iter().enumerate() {
                assert_no_nan(v, &format!("{path}[{k}]"));
            }
        }
        Value::Object(fields) => {
            for (k, v) in fields {
                assert_no_nan(v, &format!("{path}.{k}"));
            }
        }
        _ => {}
    }
}

/// Every message of every channel, of a ring log and of an open-road log with a collision and
/// TTC events, decodes with the schema stored in the file, with no field the schema does not
/// know (see [`messages`]), and no NaN standing for an undefined value.
#[test]
fn every_schema_accepts_every_message() {
    for ring in [None, Some(500.0)] {
        let syn = Synthetic::new(5, ring, 40, 1);
        let injected = [(
            7,
            RunEvent::Collision {
                t_s: 0.7,
                follower: 1,
                leader: 0,
                gap_m: 0.0,
            },
        )];
        for color_by in [ColorBy::Kind, ColorBy::Speed] {
            let bytes = write_log(
                &syn,
                McapOptions {
                    color_by,
                    ..options()
                },
                &injected,
                EndReason::Completed,
            );
            let by_topic = messages(&bytes);
            for spec in schema::channels() {
                let list = &by_topic[spec.topic];
                assert!(!list.is_empty(), "{}", spec.topic);
                for read in list {
                    assert_no_nan(&read.json, spec.topic);
                }
            }
            let names: Vec<&str> = by_topic["/events"]
                .iter()
                .map(|e| e.json["name"].as_str().unwrap())
                .collect();
            assert!(names.contains(&"collision") && names.contains(&"ttc_below_threshold"));
            let leader = &by_topic["/platoon/state"][0].json["vehicles"][0];
            let undefined = ["spacing", "gap", "ttc"].map(|k| leader.get(k).is_none());
            match ring {
                // The open road's leader follows nobody: no spacing, gap or TTC at all.
                None => assert_eq!(undefined, [true; 3]),
                Some(_) => assert!(!undefined[0] && !undefined[1]),
            }
        }
    }
}

/// Scenes are thinned to `scene_min_interval_s`, the state never; the last frame always gets
/// its scene so the replay ends where the run did.
#[test]
fn scene_rate_is_limited_but_state_is_not() {
    let syn = Synthetic::new(3, None, 95, 1);
    let bytes = write_log(
        &syn,
        McapOptions {
            scene_min_interval_s: 1.0,
            ..options()
        },
        &[],
        EndReason::Completed,
    );
    let by_topic = messages(&bytes);
    assert_eq!(by_topic["/platoon/state"].len(), 96);
    let times: Vec<u64> = by_topic["/scene"].iter().map(|r| r.log_time).collect();
    let mut want: Vec<u64> = (0..=9).map(|k| ns(k as f64 * 10.0 * 0.1)).collect();
    want.push(ns(9.5));
    assert_eq!(times, want);
    assert_eq!(by_topic["/tf"].len(), want.len());
}

#[test]
fn misuse_is_an_error_not_a_panic() {
    let syn = Synthetic::new(3, None, 5, 1);
    // Bad options.
    for bad in [
        McapOptions {
            ttc_threshold_s: f64::NAN,
            ..options()
        },
        McapOptions {
            spacing_min_m: Some(40.0),
            spacing_max_m: Some(30.0),
            ..options()
        },
        McapOptions {
            queue_frames: 0,
            ..options()
        },
        McapOptions {
            speed_range_mps: Some((5.0, 5.0)),
            ..options()
        },
    ] {
        assert!(McapSink::create(Cursor::new(Vec::new()), bad).is_err());
    }
    let mut sink = McapSink::create(Cursor::new(Vec::new()), options()).unwrap();
    // Before start.
    assert!(sink.record(&Synthetic::frame(&syn.frames[0])).is_err());
    // A run whose lengths do not match its kinds.
    let mut info = syn.info();
    let short = [5.0];
    info.lengths_m = &short;
    assert!(sink.start(&info).is_err());
    sink.start(&syn.info()).unwrap();
    assert!(sink.start(&syn.info()).is_err());
    // A frame with a missing vehicle.
    let s = &syn.frames[0];
    let frame = Frame {
        x_m: &s.x[..2],
        ..Synthetic::frame(s)
    };
    assert!(sink.record(&frame).is_err());
    sink.record(&Synthetic::frame(s)).unwrap();
    let end = RunEnd {
        reason: EndReason::Completed,
        steps: 0,
        t_end_s: 0.0,
        wall_s: 0.0,
    };
    sink.finish(&end).unwrap();
    // Finish twice is harmless; recording after finish is an error.
    sink.finish(&end).unwrap();
    assert!(sink.record(&Synthetic::frame(s)).is_err());
    let bytes = sink.into_inner().unwrap().into_inner();
    assert_eq!(
        inspect_bytes(&bytes)
            .unwrap()
            .topic("/platoon/state")
            .unwrap()
            .messages,
        1
    );
}

/// A full disk: the writer's error comes back from the sink, and finish after it is safe.
#[test]
fn write_errors_reach_the_caller() {
    /// A file on a disk with `room` bytes left.
    struct Full {
        file: Cursor<Vec<u8>>,
        room: u64,
    }
    impl std::io::Write for Full {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            if self.file.position() + b.len() as u64 > self.room {
                return Err(std::io::Error::other("disk full"));
            }
            self.file.write(b)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl std::io::Seek for Full {
        fn seek(&mut self, p: std::io::SeekFrom) -> std::io::Result<u64> {
            self.file.seek(p)
        }
    }
    let syn = Synthetic::new(50, None, 400, 1);
    // Room for the header and schemas, not for the run.
    let disk = Full {
        file: Cursor::new(Vec::new()),
        room: 64 << 10,
    };
    let mut sink = McapSink::create(
        disk,
        McapOptions {
            queue_frames: 1,
            ..options()
        },
    )
    .unwrap();
    sink.start(&syn.info()).unwrap();
    let mut failed = None;
    for s in &syn.frames {
        if let Err(e) = sink.record(&Synthetic::frame(s)) {
            failed = Some(e.to_string());
            break;
        }
    }
    let end = RunEnd {
        reason: EndReason::Completed,
        steps: 0,
        t_end_s: 0.0,
        wall_s: 0.0,
    };
    let finished = sink.finish(&end);
    let message = failed
        .or(finished.err().map(|e| e.to_string()))
        .expect("an error");
    assert!(message.contains("disk full"), "{message}");
    assert!(sink.finish(&end).is_err());
}

/// `tools/foxglove-layout.json` (the layout users import) refers only to topics, fields and
/// frames the log has: every Plot path resolves against the topic's schema to a number, the Log
/// panel reads a `foxglove.Log` topic, the 3D panel a `foxglove.SceneUpdate` topic and follows
/// the frame of `/tf`, and every panel of the layout tree is configured.
#[test]
fn foxglove_layout_matches_the_log() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tools/foxglove-layout.json"
    );
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let channels = schema::channels();
    let schema_of = |topic: &str| {
        channels
            .iter()
            .find(|c| c.topic == topic)
            .map(|c| (c.schema_name, descriptor_of(c)))
            .unwrap_or_else(|| panic!("the layout names {topic}, which the log does not have"))
    };
    // A message path such as `/platoon/state.vehicles[:]{id==3}.v`, field by field, in the
    // schema of the topic.
    let resolve = |path: &str| {
        let (topic, fields) = path.split_at(path.find('.').unwrap());
        let mut node = schema_of(topic).1;
        let segments: Vec<&str> = fields[1..].split('.').collect();
        for (k, segment) in segments.iter().enumerate() {
            let name = segment.split(['[', '{']).next().unwrap();
            let field = node
                .get_field_by_name(name)
                .unwrap_or_else(|| panic!("{path}: no field {name} in {}", node.full_name()));
            assert_eq!(segment.contains('['), field.is_list(), "{path}: {name}");
            if k + 1 == segments.len() {
                assert!(
                    matches!(field.kind(), Kind::Double | Kind::Uint32) && !field.is_list(),
                    "{path}: {name} is not a number"
                );
                break;
            }
            let Kind::Message(inner) = field.kind() else {
                panic!("{path}: {name} is not a message")
            };
            node = inner;
            if let Some(filter) = segment.split('{').nth(1) {
                let key = filter.split("==").next().unwrap();
                let key_field = node
                    .get_field_by_name(key)
                    .unwrap_or_else(|| panic!("{path}: filter on {key}"));
                assert!(
                    matches!(key_field.kind(), Kind::Uint32),
                    "{path}: filter on {key}"
                );
            }
        }
    };
    let mut kinds = Vec::new();
    for (id, config) in layout["configById"].as_object().unwrap() {
        let kind = id.split('!').next().unwrap();
        kinds.push(kind.to_string());
        match kind {
            "Plot" => {
                let paths = config["paths"].as_array().unwrap();
                assert!(paths.len() >= 3);
                for p in paths {
                    resolve(p["value"].as_str().unwrap());
                }
            }
            "RosOut" => assert_eq!(
                schema_of(config["topicToRender"].as_str().unwrap()).0,
                "foxglove.Log"
            ),
            "RawMessages" => {
                schema_of(config["topicPath"].as_str().unwrap());
            }
            "3D" => {
                for topic in config["topics"].as_object().unwrap().keys() {
                    assert_eq!(schema_of(topic).0, "foxglove.SceneUpdate");
                }
                assert_eq!(config["followTf"], schema::PLATOON_FRAME);
            }
            other => panic!("unexpected panel {other}"),
        }
    }
    kinds.sort();
    assert_eq!(kinds, ["3D", "Plot", "Plot", "RawMessages", "RosOut"]);
    fn leaves<'a>(node: &'a Value, out: &mut Vec<&'a str>) {
        match node {
            Value::String(id) => out.push(id),
            _ => {
                leaves(&node["first"], out);
                leaves(&node["second"], out);
            }
        }
    }
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    ids.sort();
    let mut configured: Vec<&str> = layout["configById"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    configured.sort();
    assert_eq!(ids, configured);
    // The speed plot draws one vehicle's speed with the filter of the issue.
    assert!(layout
        .to_string()
        .contains("/platoon/state.vehicles[:]{id==3}.v"));
}

/// The official Python reader (`pip install mcap mcap-protobuf-support`) decodes every
/// message of a ring log and of an open-road log with a collision: summary, counts per topic,
/// metadata, attachment and the values. Skipped, with a note, where Python or the packages
/// are missing.
#[test]
fn python_mcap_reader_decodes_every_message() {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import mcap.reader, mcap_protobuf.decoder"])
        .output();
    if !matches!(&probe, Ok(o) if o.status.success()) {
        eprintln!(
            "note: python3 with the `mcap` and `mcap-protobuf-support` packages is not \
             available; skipping the Python reader check"
        );
        return;
    }
    let script = r#"
import json, sys
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    counts = {}
    first = None
    names = []
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert schema.encoding == "protobuf" and channel.message_encoding == "protobuf"
        assert decoded.DESCRIPTOR.full_name == schema.name
        if channel.topic == "/platoon/state" and first is None:
            first = [
                {"x": v.x, "v": v.v, "kind": v.kind,
                 "has_spacing": v.HasField("spacing"), "has_ttc": v.HasField("ttc")}
                for v in decoded.vehicles
            ]
        if channel.topic == "/events":
            names.append(decoded.name)
        if channel.topic == "/scene":
            assert len(decoded.entities) == 2
    meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    att = [(a.name, a.media_type, a.data.decode()) for a in reader.iter_attachments()]
    print(json.dumps({
        "counts": counts,
        "stats_total": summary.statistics.message_count,
        "chunks": len(summary.chunk_indexes),
        "compression": sorted({c.compression for c in summary.chunk_indexes}),
        "meta": meta,
        "attachments": att,
        "first": first,
        "names": names,
    }))
"#;
    let collision = [(
        20,
        RunEvent::Collision {
            t_s: 2.0,
            follower: 2,
            leader: 1,
            gap_m: 0.0,
        },
    )];
    for (label, ring, events) in [
        ("open", None, &collision[..]),
        ("ring", Some(120.0), &[][..]),
    ] {
        let syn = Synthetic::new(4, ring, 50, 1);
        let bytes = write_log(&syn, options(), events, EndReason::Interrupted);
        let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("mcap_sink_python_{label}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        let out = std::process::Command::new("python3")
            .args(["-c", script, path.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{label}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let got: Value = serde_json::from_slice(&out.stdout).unwrap();
        let mine = messages(&bytes);
        assert_eq!(got["counts"].as_object().unwrap().len(), 5, "{label}");
        for (topic, list) in &mine {
            assert_eq!(got["counts"][topic], list.len(), "{label} {topic}");
        }
        assert_eq!(
            got["stats_total"],
            mine.values().map(|v| v.len()).sum::<usize>()
        );
        assert_eq!(got["compression"], serde_json::json!(["zstd"]));
        assert!(got["chunks"].as_u64().unwrap() >= 1);
        assert_eq!(got["meta"]["scenario"]["seed"], "42");
        assert_eq!(got["meta"]["run_end"]["interrupted"], "true");
        assert_eq!(
            got["attachments"][0],
            serde_json::json!(["scenario.json", "application/json", SCENARIO_TEXT])
        );
        // Python reads the same doubles (its json writes the shortest text that round-trips).
        let first = got["first"].as_array().unwrap();
        assert_eq!(first.len(), 4);
        for (i, veh) in first.iter().enumerate() {
            assert!(
                same(veh["x"].as_f64().unwrap(), syn.frames[0].x[i]),
                "{label} x {i}"
            );
            assert!(
                same(veh["v"].as_f64().unwrap(), syn.frames[0].v[i]),
                "{label} v {i}"
            );
            assert_eq!(veh["has_spacing"], !syn.frames[0].spacing[i].is_nan());
            assert_eq!(veh["has_ttc"], !syn.ttc(&syn.frames[0], i).is_nan());
        }
        let names = got["names"].as_array().unwrap();
        assert_eq!(names.first(), Some(&Value::from("run")));
        if ring.is_none() {
            assert!(names.contains(&Value::from("collision")), "{label}");
        }
        let _ = std::fs::remove_file(&path);
    }
}
