//! The live view gets the very messages the MCAP file gets: same channels, same bytes, same
//! log times, in the same order per channel.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use mcap::MessageStream;
use serde_json::{json, Value};
use stopgo_sim::observer::{EndReason, Frame, Observer, RunEnd, RunInfo, VehicleKind};
use stopgo_sinks::live::LiveServer;
use stopgo_sinks::mcap::{schema, McapOptions, McapSink};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Socket = WebSocket<MaybeTlsStream<TcpStream>>;

/// A probe's log time: no frame of the run has it.
const PROBE_NS: u64 = u64::MAX;

fn next_json(socket: &mut Socket, op: &str) -> Value {
    loop {
        if let Message::Text(text) = socket.read().unwrap() {
            let v: Value = serde_json::from_str(text.as_str()).unwrap();
            if v["op"] == op {
                return v;
            }
        }
    }
}

/// `(subscription id, log time, bytes)` of a MessageData frame.
fn message_data(data: &[u8]) -> (u32, u64, Vec<u8>) {
    assert_eq!(data[0], 1, "MessageData opcode");
    let sub = u32::from_le_bytes(data[1..5].try_into().unwrap());
    let ns = u64::from_le_bytes(data[5..13].try_into().unwrap());
    (sub, ns, data[13..].to_vec())
}

#[test]
fn the_live_view_gets_the_files_messages_byte_for_byte() {
    let live = LiveServer::start(SocketAddr::from(([127, 0, 0, 1], 0)), "stopgo-test").unwrap();
    assert_ne!(live.local_addr().port(), 0);
    let mut request = live.url().into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut socket, _) = tungstenite::connect(request).unwrap();
    if let MaybeTlsStream::Plain(s) = socket.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    let advertise = next_json(&mut socket, "advertise");
    let specs = schema::channels();
    // Subscription id = slot + 1.
    let mut subscriptions = Vec::new();
    for c in advertise["channels"].as_array().unwrap() {
        let slot = specs.iter().position(|s| c["topic"] == s.topic).unwrap();
        subscriptions.push(json!({"id": slot + 1, "channelId": c["id"]}));
    }
    assert_eq!(subscriptions.len(), specs.len());
    socket
        .send(Message::text(
            json!({"op": "subscribe", "subscriptions": subscriptions}).to_string(),
        ))
        .unwrap();
    // The subscription has taken once a probe comes back.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        assert!(Instant::now() < deadline, "the subscription never took");
        live.publish(0, PROBE_NS, b"{}");
        if let Ok(Message::Binary(data)) = socket.read() {
            if message_data(&data).1 == PROBE_NS {
                break;
            }
        }
    }

    let options = McapOptions {
        scenario_text: "{}".into(),
        scene_min_interval_s: 0.0,
        ttc_threshold_s: 10.0,
        ..McapOptions::default()
    };
    let mut sink =
        McapSink::create_with_live(Some(Cursor::new(Vec::new())), Some(live.clone()), options)
            .unwrap();
    let kinds = [VehicleKind::Leader, VehicleKind::Hdv, VehicleKind::Cav];
    let steps = 20;
    sink.start(&RunInfo {
        scenario_name: "three",
        seed: 7,
        dt_s: 0.1,
        steps,
        record_every: 1,
        kinds: &kinds,
        lengths_m: &[5.0; 3],
        ring_length_m: None,
    })
    .unwrap();
    for step in 0..=steps {
        let t = step as f64 * 0.1;
        // The follower closes in on the CAV ahead: TTC events as well as frames.
        let x = [100.0 + 20.0 * t, 70.0 + 20.0 * t, 50.0 + 22.0 * t];
        let spacing = [f64::NAN, x[0] - x[1], x[1] - x[2]];
        let gap = [f64::NAN, spacing[1] - 5.0, spacing[2] - 5.0];
        sink.record(&Frame {
            step,
            t_s: t,
            x_m: &x,
            v_mps: &[20.0, 20.0, 22.0],
            a_mps2: &[0.0; 3],
            spacing_m: &spacing,
            gap_m: &gap,
            predecessor: &[],
        })
        .unwrap();
    }
    sink.finish(&RunEnd {
        reason: EndReason::Completed,
        steps,
        t_end_s: 2.0,
        wall_s: 0.0,
    })
    .unwrap();
    let bytes = sink.into_inner().unwrap().into_inner();

    let mut in_file: BTreeMap<u32, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for m in MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let slot = specs
            .iter()
            .position(|s| s.topic == m.channel.topic)
            .unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, specs[slot].schema_name);
        assert_eq!(&schema.data[..], &specs[slot].schema_data[..]);
        in_file
            .entry(slot as u32 + 1)
            .or_default()
            .push((m.log_time, m.data.to_vec()));
    }
    let expected: usize = in_file.values().map(Vec::len).sum();
    assert_eq!(in_file.len(), specs.len(), "every channel has messages");

    let mut live_got: BTreeMap<u32, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    let mut got = 0;
    while got < expected {
        let Message::Binary(data) = socket.read().unwrap() else {
            continue;
        };
        let (sub, ns, data) = message_data(&data);
        if ns == PROBE_NS {
            continue;
        }
        live_got.entry(sub).or_default().push((ns, data));
        got += 1;
    }
    assert_eq!(live_got, in_file);
    live.stop();
    // Stopped: publishing is a no-op.
    live.publish(0, 0, b"{}");
}

#[test]
fn a_late_client_gets_the_latest_message_of_each_channel_but_events() {
    let live = LiveServer::start(SocketAddr::from(([127, 0, 0, 1], 0)), "stopgo-test").unwrap();
    let specs = schema::channels();
    let state = specs
        .iter()
        .position(|s| s.topic == "/platoon/state")
        .unwrap();
    let events = specs.iter().position(|s| s.topic == "/events").unwrap();
    // Before anyone connects: two states and an event.
    live.publish(state, 1_000, br#"{"t":1e-6}"#);
    live.publish(state, 2_000, br#"{"t":2e-6}"#);
    live.publish(events, 2_000, br#"{"message":"old news"}"#);

    let mut request = live.url().into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut socket, _) = tungstenite::connect(request).unwrap();
    if let MaybeTlsStream::Plain(s) = socket.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    let advertise = next_json(&mut socket, "advertise");
    let id = |topic: &str| {
        advertise["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap()["id"]
            .clone()
    };
    socket
        .send(Message::text(
            // Events first: by the time the state's replay arrives, both have taken.
            json!({"op": "subscribe", "subscriptions": [
                {"id": 2, "channelId": id("/events")},
                {"id": 1, "channelId": id("/platoon/state")},
            ]})
            .to_string(),
        ))
        .unwrap();
    let next = |socket: &mut Socket| loop {
        if let Message::Binary(data) = socket.read().unwrap() {
            return message_data(&data);
        }
    };
    // The latest state, not the first one, and no event.
    assert_eq!(next(&mut socket), (1, 2_000, br#"{"t":2e-6}"#.to_vec()));
    // Then what is new: the old event was not replayed before it.
    let deadline = Instant::now() + Duration::from_secs(10);
    let fresh = loop {
        assert!(Instant::now() < deadline, "no fresh event");
        live.publish(events, 3_000, br#"{"message":"new"}"#);
        let got = next(&mut socket);
        if got.0 == 2 {
            break got;
        }
        assert_eq!(
            got.1, 2_000,
            "only the replayed state comes on subscription 1"
        );
    };
    assert_eq!(fresh, (2, 3_000, br#"{"message":"new"}"#.to_vec()));
    live.stop();
}
