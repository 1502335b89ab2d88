//! `stopgo run --live`: the log's topics served to a Foxglove WebSocket client on the
//! loopback while the run simulates, paced at a multiple of real time.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use base64::prelude::{Engine as _, BASE64_STANDARD};
use serde_json::{json, Value};
use stopgo_sinks::mcap::schema::ChannelSpec;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

use super::common::{decode_protobuf, stopgo, write_json_str};

/// Three vehicles behind a sine leader, `duration_s` long.
fn scenario(dir: &Path, duration_s: f64) -> String {
    let value = json!({
        "format": 1, "name": "live", "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 1.0, "omega_rad_s": 0.6}]},
        "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm",
            "alpha_per_s": 0.5, "beta_per_s": 0.2, "tau_s": 0.3}}],
        "time": {"dt_s": 0.05, "duration_s": duration_s}
    });
    write_json_str(dir, "live.json", &value)
}

/// `stopgo ARGS` with stderr read line by line on a thread of its own.
fn spawn(args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run stopgo");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// The `ws://…` address the binary prints on stderr.
fn announced_url(lines: &mpsc::Receiver<String>) -> String {
    let deadline = Instant::now() + Duration::from_secs(30);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        let Ok(line) = lines.recv_timeout(left) else {
            break;
        };
        if let Some(rest) = line.strip_prefix("stopgo: live view on ") {
            return rest.split_whitespace().next().unwrap().to_string();
        }
    }
    panic!("no live view address on stderr");
}

/// Waits for the process to end by itself, within `limit`.
fn exits_within(child: &mut Child, limit: Duration) -> ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("stopgo --live still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A message of channel `spec`, decoded with the channel's own schema, as JSON.
fn decode(spec: &ChannelSpec, bytes: &[u8]) -> Value {
    decode_protobuf(&spec.schema_data, spec.schema_name, bytes)
}

fn connect(url: &str) -> WebSocket<MaybeTlsStream<TcpStream>> {
    let mut request = url.into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (socket, response) = tungstenite::connect(request).expect("connect to the live view");
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.sdk.v1"
    );
    if let MaybeTlsStream::Plain(s) = socket.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    socket
}

/// The next JSON (text) message with this `op`, skipping others.
fn next_op(socket: &mut WebSocket<MaybeTlsStream<TcpStream>>, op: &str) -> Value {
    loop {
        match socket.read().expect("a message from the server") {
            Message::Text(text) => {
                let v: Value = serde_json::from_str(text.as_str()).unwrap();
                if v["op"] == op {
                    return v;
                }
            }
            Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("expected {op}, got {other:?}"),
        }
    }
}

#[test]
fn a_client_receives_the_advertised_topics_and_their_messages() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), 4.0);
    let log = dir.path().join("live.mcap");
    let log_text = log.to_str().unwrap();
    // 2 s of wall clock at twice real time, then 1 s more for the last frame; the log too.
    let (mut child, lines) = spawn(&[
        "run",
        &file,
        "--live",
        "127.0.0.1:0",
        "--speed",
        "2",
        "--linger",
        "1",
        "--quiet",
        "--out",
        log_text,
    ]);
    let url = announced_url(&lines);
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let mut socket = connect(&url);

    let info = next_op(&mut socket, "serverInfo");
    assert_eq!(info["name"], "stopgo");
    let advertise = next_op(&mut socket, "advertise");
    let channels = advertise["channels"].as_array().unwrap();
    let by_topic: BTreeMap<&str, &Value> = channels
        .iter()
        .map(|c| (c["topic"].as_str().unwrap(), c))
        .collect();
    // Every channel of the log, with the log's schema.
    let specs = stopgo_sinks::mcap::schema::channels();
    assert_eq!(by_topic.len(), specs.len());
    for spec in &specs {
        let c = by_topic
            .get(spec.topic)
            .unwrap_or_else(|| panic!("{} not advertised", spec.topic));
        assert_eq!(c["schemaName"], spec.schema_name, "{}", spec.topic);
        assert_eq!(c["schemaEncoding"], spec.schema_encoding, "{}", spec.topic);
        assert_eq!(c["encoding"], spec.message_encoding, "{}", spec.topic);
        // A protobuf schema (a FileDescriptorSet) travels base64-encoded in the JSON advert.
        let advertised = BASE64_STANDARD
            .decode(c["schema"].as_str().unwrap())
            .expect("base64");
        assert_eq!(advertised, spec.schema_data, "{}", spec.topic);
    }
    for topic in ["/platoon/state", "/scene", "/tf", "/events", "/metrics"] {
        assert!(by_topic.contains_key(topic), "{topic}");
    }

    let id = |topic: &str| by_topic[topic]["id"].as_u64().unwrap();
    socket
        .send(Message::text(
            json!({"op": "subscribe", "subscriptions": [
                {"id": 1, "channelId": id("/platoon/state")},
                {"id": 2, "channelId": id("/events")},
            ]})
            .to_string(),
        ))
        .unwrap();

    // Messages: opcode 1, subscription id (u32 LE), log time (u64 LE), the message.
    let mut states: Vec<(u64, Value)> = Vec::new();
    let mut events: Vec<Value> = Vec::new();
    let mut run_over = false;
    while !run_over {
        let data = match socket.read() {
            Ok(Message::Binary(data)) => data,
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => continue,
        };
        assert_eq!(data[0], 1, "MessageData opcode");
        let sub = u32::from_le_bytes(data[1..5].try_into().unwrap());
        let log_time = u64::from_le_bytes(data[5..13].try_into().unwrap());
        match sub {
            1 => states.push((log_time, decode(&specs[0], &data[13..]))),
            2 => {
                let message = decode(&specs[3], &data[13..]);
                run_over = message["message"]
                    .as_str()
                    .is_some_and(|m| m.starts_with("run completed"));
                events.push(message);
            }
            other => panic!("subscription {other}"),
        }
    }
    assert!(run_over, "no end-of-run event; events: {events:?}");
    assert!(states.len() >= 5, "{} states", states.len());
    for (log_time, state) in &states {
        assert_eq!(state["vehicles"].as_array().unwrap().len(), 3);
        let t = state["t"].as_f64().unwrap();
        assert_eq!(*log_time, (t * 1e9).round() as u64);
    }
    assert!(states.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
    // The last frame: t = 4 s, every step recorded.
    assert_eq!(states.last().unwrap().1["t"].as_f64().unwrap(), 4.0);

    let status = exits_within(&mut child, Duration::from_secs(20));
    assert!(status.success(), "{status:?}");
    // The log beside the view is whole: every recorded step, 4 s / 0.05 s + 1.
    let inspect = super::common::json_of(&stopgo(&["inspect", log_text, "--json"]));
    let state = inspect["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["topic"] == "/platoon/state")
        .unwrap();
    assert_eq!(state["messages"], 81);
}

#[test]
fn a_client_that_connects_after_the_run_sees_the_last_frame() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), 2.0);
    let (mut child, lines) = spawn(&[
        "run", &file, "--live", "0", "--speed", "max", "--linger", "3",
    ]);
    let url = announced_url(&lines);
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let left = deadline
            .checked_duration_since(Instant::now())
            .expect("no 'run over' on stderr");
        if lines
            .recv_timeout(left)
            .unwrap()
            .starts_with("stopgo: run over")
        {
            break;
        }
    }
    let mut socket = connect(&url);
    let advertise = next_op(&mut socket, "advertise");
    let state = advertise["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == "/platoon/state")
        .unwrap()["id"]
        .clone();
    socket
        .send(Message::text(
            json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": state}]})
                .to_string(),
        ))
        .unwrap();
    let data = loop {
        if let Message::Binary(data) = socket.read().expect("the last frame") {
            break data;
        }
    };
    assert_eq!(u32::from_le_bytes(data[1..5].try_into().unwrap()), 7);
    let message = decode(&stopgo_sinks::mcap::schema::channels()[0], &data[13..]);
    assert_eq!(message["t"].as_f64(), Some(2.0));
    assert_eq!(message["vehicles"].as_array().unwrap().len(), 3);
    assert!(exits_within(&mut child, Duration::from_secs(20)).success());
}

#[test]
fn pacing_holds_real_time_and_max_does_not_pace() {
    let dir = tempfile::tempdir().unwrap();
    let short = scenario(dir.path(), 2.0);
    let start = Instant::now();
    let (mut child, _lines) = spawn(&[
        "run", &short, "--live", "0", "--speed", "1", "--linger", "0", "--quiet",
    ]);
    assert!(exits_within(&mut child, Duration::from_secs(30)).success());
    let paced = start.elapsed();
    assert!(
        paced >= Duration::from_secs(2),
        "2 s at real time took {paced:?}"
    );

    // 600 s simulated: paced it would take ten minutes.
    let long_dir = tempfile::tempdir().unwrap();
    let long = scenario(long_dir.path(), 600.0);
    let start = Instant::now();
    let (mut child, _lines) = spawn(&[
        "run", &long, "--live", "0", "--speed", "max", "--linger", "0", "--quiet",
    ]);
    assert!(exits_within(&mut child, Duration::from_secs(120)).success());
    let unpaced = start.elapsed();
    assert!(
        unpaced < Duration::from_secs(60),
        "600 s at max took {unpaced:?}"
    );
}

#[test]
fn bad_live_flags_are_bad_input_and_a_busy_port_a_failed_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), 1.0);
    for (args, needle) in [
        (vec!["--live", "nohost"], "HOST:PORT or PORT"),
        (vec!["--live", "127.0.0.1:99999"], "HOST:PORT or PORT"),
        (vec!["--live", "0", "--speed", "0"], "--speed"),
        (vec!["--live", "0", "--speed", "1e-300"], "--speed"),
        (
            vec!["--live", "0", "--speed", "max", "--linger", "1e20"],
            "--linger",
        ),
        (vec!["--live", "0", "--speed", "fast"], "'max'"),
        (vec!["--speed", "2"], "--live"),
        (vec!["--linger", "2"], "--live"),
    ] {
        let mut all = vec!["run", &file];
        all.extend(&args);
        let out = stopgo(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = stopgo(&["run", &file, "--live", &port, "--linger", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot listen on 127.0.0.1:"), "{err}");
}

/// Sends `signal` (e.g. "INT") to the process.
fn signal(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
}

/// Waits for the "run over" line (or the process's exit, which closes stderr).
fn run_over(lines: &mpsc::Receiver<String>) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(line) if line.starts_with("stopgo: run over") => return,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    panic!("no 'run over' on stderr");
}

/// Slack on top of the linger: the server's grace for its clients
/// (`stopgo_sinks::live::STOP_GRACE`) twice (the stop and the runtime's shutdown), and
/// process start and exit on a loaded machine.
const EXIT_SLACK: Duration = Duration::from_secs(15);

#[test]
fn an_idle_socket_does_not_keep_the_process_alive_after_the_linger() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), 2.0);
    let out = dir.path().join("a.mcap");
    let (mut child, lines) = spawn(&[
        "run",
        &file,
        "--live",
        "0",
        "--speed",
        "max",
        "--linger",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let url = announced_url(&lines);
    // A TCP connection that never says a word: no WebSocket handshake at all.
    let idle = TcpStream::connect(url.trim_start_matches("ws://")).unwrap();
    run_over(&lines);
    let start = Instant::now();
    assert!(exits_within(&mut child, Duration::from_secs(1) + EXIT_SLACK).success());
    let took = start.elapsed();
    drop(idle);
    assert!(out.is_file(), "the MCAP log is written");
    eprintln!("exit {took:?} after the run with an idle socket open (linger 1 s)");
}

#[test]
fn a_subscriber_that_never_reads_does_not_keep_the_process_alive() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough that the unread messages fill every buffer between server and client.
    let file = scenario(dir.path(), 300.0);
    let (mut child, lines) = spawn(&[
        "run", &file, "--live", "0", "--speed", "max", "--linger", "0",
    ]);
    let url = announced_url(&lines);
    let mut socket = connect(&url);
    let advertise = next_op(&mut socket, "advertise");
    let subscriptions: Vec<Value> = advertise["channels"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, c)| json!({"id": i, "channelId": c["id"]}))
        .collect();
    socket
        .send(Message::text(
            json!({"op": "subscribe", "subscriptions": subscriptions}).to_string(),
        ))
        .unwrap();
    // From here on the client never reads; the run (a few seconds) and the stop end anyway.
    assert!(exits_within(&mut child, Duration::from_secs(45) + EXIT_SLACK).success());
    drop(socket);
}

#[test]
fn a_signal_ends_the_linger_even_with_an_idle_socket_open() {
    for sig in ["INT", "TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let file = scenario(dir.path(), 1.0);
        // No --linger: the view stays until a signal.
        let (mut child, lines) = spawn(&["run", &file, "--live", "0", "--speed", "max"]);
        let url = announced_url(&lines);
        let idle = TcpStream::connect(url.trim_start_matches("ws://")).unwrap();
        run_over(&lines);
        std::thread::sleep(Duration::from_millis(300));
        assert!(
            child.try_wait().unwrap().is_none(),
            "lingers until a signal"
        );
        signal(&child, sig);
        let status = exits_within(&mut child, EXIT_SLACK);
        // After the run a signal only ends the view: the run itself succeeded.
        assert!(status.success(), "SIG{sig}: {status:?}");
        drop(idle);
    }
}
