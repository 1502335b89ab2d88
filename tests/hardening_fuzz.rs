//! Fuzzing of every parser a user feeds: scenario text and values, the leader trace
//! CSV, the trajectory CSV and the sweep file, through the libraries (fast; a few cases also go
//! through the binary in `cli/corpus.rs`).
//!
//! Each property draws 256 cases from a SplitMix64 stream with a fixed seed (so a failure
//! replays exactly) and, for every case, asserts:
//! - no panic (each case runs under `catch_unwind`, and the failing input is printed);
//! - a refusal is an error value that names the file (and, for a syntax error, a line);
//! - no hang: each case within [`CASE_TIME`], the whole property within [`PROPERTY_TIME`]
//!   (a watchdog thread, so a hang fails the test instead of stalling CI);
//! - no allocation beyond what the input justifies: a counting global allocator measures the
//!   peak of live bytes during the case, held under [`CASE_PEAK_BYTES`] plus 16 × the input.
//!   The generators' legitimate sizes are small (≤ 1000 vehicles, short runs), so only an
//!   absurd number (a count of 10^12, a grid of 10^12 frequencies) could break it — and those
//!   must be refused before anything is allocated.
//!
//! No dependency beyond the package's own: the generators are plain functions of the stream
//! (proptest is not a dev-dependency of the root package).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Cursor;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{json, Map, Value};
use std::sync::atomic::AtomicBool;
use stopgo_trajectory::{
    trajectory_metrics, AmplitudeSpec, TrajectoryMetricsConfig, TrajectoryReader,
};

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::{EndReason, Observer};
use stopgo_sim::summary::SummaryObserver;
use stopgo_sinks::csv::CsvSink;
use stopgo_sweep::SweepFile;

// ---------------------------------------------------------------------------------------------
// Measuring allocations: per thread, so parallel tests do not disturb each other.

struct Counting;

thread_local! {
    // Const-initialised cells without destructors: using them allocates nothing.
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn note(delta: isize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now);
            }
        });
    });
}

// SAFETY: every call is forwarded to the system allocator unchanged; only counters move.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        note(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            note(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Peak of live bytes allocated by this thread while `f` runs, above what was live before.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let out = f();
    let peak = PEAK.with(Cell::get) - base;
    (out, peak.max(0) as usize)
}

// ---------------------------------------------------------------------------------------------
// The case runner.

const CASES: u64 = 256;

/// Cases per property: 256, or `STOPGO_FUZZ_CASES` for a longer search on a workstation
/// (`STOPGO_FUZZ_SEED` shifts the streams to explore new inputs).
fn cases() -> u64 {
    std::env::var("STOPGO_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(CASES)
}

fn seed_shift() -> u64 {
    std::env::var("STOPGO_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}
/// Slowest a single case may be (debug build, opt-level 1); far above any case's time, so
/// only a hang reaches it.
const CASE_TIME: Duration = Duration::from_secs(3);
/// Slowest a whole property may be before the watchdog calls it a hang.
const PROPERTY_TIME: Duration = Duration::from_secs(120);
/// Peak live bytes a case may allocate besides 16 × its input.
const CASE_PEAK_BYTES: usize = 48 << 20;

/// Deterministic stream (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Runs `cases` cases of `check` on inputs from `generate`, on a watched thread. `check`
/// returns `Err` for a property violation; a panic is one too. Inputs are `(text, size)`.
fn property<G, C>(name: &'static str, seed: u64, generate: G, check: C)
where
    G: Fn(&mut Rng, u64) -> Vec<u8> + Send + 'static,
    C: Fn(&[u8]) -> Result<&'static str, String> + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name(format!("fuzz-{name}"))
        .stack_size(16 << 20)
        .spawn(move || {
            let mut rng = Rng(seed ^ seed_shift().wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let cases = cases();
            let last_input =
                Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-{name}-last-input"));
            let mut failures = Vec::new();
            let mut slowest = Duration::ZERO;
            let mut heaviest = 0usize;
            let mut tally: std::collections::BTreeMap<&'static str, u64> = Default::default();
            for case in 0..cases {
                let input = generate(&mut rng, case);
                // An abort (not a panic) kills the process before any report: leave the input.
                let _ = std::fs::write(&last_input, &input);
                let started = Instant::now();
                let (outcome, peak) = peak_during(|| {
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(&input)))
                });
                let took = started.elapsed();
                slowest = slowest.max(took);
                heaviest = heaviest.max(peak);
                let problem = match outcome {
                    Err(_) => Some("panicked".to_string()),
                    Ok(Err(m)) => Some(m),
                    Ok(Ok(_)) if took > CASE_TIME => Some(format!("took {took:?}")),
                    Ok(Ok(_)) if peak > CASE_PEAK_BYTES + 16 * input.len() => Some(format!(
                        "allocated a peak of {peak} bytes for an input of {} bytes",
                        input.len()
                    )),
                    Ok(Ok(outcome)) => {
                        *tally.entry(outcome).or_default() += 1;
                        None
                    }
                };
                if let Some(p) = problem {
                    failures.push(format!("case {case}: {p}\ninput: {}", shown(&input)));
                    if failures.len() >= 3 {
                        break;
                    }
                }
            }
            let _ = tx.send((failures, slowest, heaviest, tally));
        })
        .expect("spawn the fuzz thread");
    let budget = PROPERTY_TIME * (cases().div_ceil(CASES)).max(1) as u32;
    match rx.recv_timeout(budget) {
        Ok((failures, slowest, heaviest, tally)) => {
            eprintln!(
                "{name}: {} cases {tally:?}, slowest {slowest:?}, largest peak {heaviest} bytes",
                cases()
            );
            assert!(failures.is_empty(), "{name}:\n{}", failures.join("\n\n"));
        }
        Err(_) => panic!("{name}: no answer within {budget:?}: a case hangs"),
    }
}

fn pick_clone<T: Clone>(rng: &mut Rng, items: &[T]) -> T {
    rng.pick(items).clone()
}

fn shown(input: &[u8]) -> String {
    let text = String::from_utf8_lossy(input);
    if text.len() > 1500 {
        let cut = (0..=1500)
            .rev()
            .find(|&i| text.is_char_boundary(i))
            .unwrap_or(0);
        format!("{:?}… ({} bytes)", &text[..cut], input.len())
    } else {
        format!("{text:?}")
    }
}

// ---------------------------------------------------------------------------------------------
// Generators.

/// Numbers that break careless code: zeros, signs, extremes, integer limits, the float
/// boundary, exact and off-by-one powers, and ordinary values that keep a case valid. No
/// mid-size count (10^5..10^9): those are legitimate requests that really allocate.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "1",
    "-1",
    "2",
    "3",
    "0.5",
    "0.05",
    "1e-300",
    "5e-324",
    "1e300",
    "1.7976931348623157e308",
    "-1.7976931348623157e308",
    "1e308",
    "1000000000000",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "9007199254740993",
    "4294967296",
    "100",
    "1000",
    "600",
    "20.1168",
    "30.125",
    "-5",
    "1e12",
    "2.5",
    "0.0001",
    "1e-9",
    "1E2",
    "-1e-300",
];

const STRINGS: &[&str] = &[
    "",
    "rk4",
    "euler",
    "heun",
    "ring",
    "open",
    "hdv",
    "cav",
    "fvdm",
    "ovm",
    "idm",
    "linear",
    "acc",
    "cacc",
    "cacc_multi",
    "sine",
    "brake",
    "step",
    "trace",
    "stop",
    "continue",
    "equilibrium",
    "NaN",
    "Infinity",
    "-Infinity",
    "\u{feff}",
    "/dev/zero",
    "/dev/null",
    "/",
    ".",
    "..",
    "leader.csv",
    "missing.csv",
    "\u{0}",
    "ü→∞",
    "normal",
    "uniform",
    "lognormal",
];

const KEYS: &[&str] = &[
    "format",
    "name",
    "seed",
    "road",
    "type",
    "length_m",
    "optimal_velocity",
    "v_max_mps",
    "c_per_m",
    "h_c_m",
    "offset",
    "equilibrium_speed_mps",
    "leader",
    "perturbation",
    "amplitude_mps",
    "omega_rad_s",
    "start_s",
    "end_s",
    "decel_mps2",
    "duration_s",
    "recover_mps2",
    "delta_mps",
    "csv",
    "disturbances",
    "vehicle",
    "accel_mps2",
    "vehicles",
    "count",
    "model",
    "controller",
    "accel_bounds_mps2",
    "comm_delay_s",
    "alpha_per_s",
    "beta_per_s",
    "tau_s",
    "spacing_m",
    "c_over_alpha",
    "normal",
    "mean",
    "sd",
    "min",
    "max",
    "uniform",
    "lognormal",
    "mu",
    "sigma",
    "v0_mps",
    "time_headway_s",
    "a_mps2",
    "b_mps2",
    "s0_m",
    "delta",
    "k1",
    "k2",
    "k3",
    "lambda2_s",
    "lambda3_m",
    "kv",
    "kp",
    "lambda1",
    "ka",
    "predecessors",
    "initial",
    "position_noise_m",
    "on_collision",
    "time",
    "dt_s",
    "method",
    "record_every",
    "safety",
    "ttc_threshold_s",
    "spacing_min_m",
    "spacing_max_m",
    "analysis",
    "eta",
    "geomspace",
    "scenario",
    "axes",
    "pointer",
    "values",
    "range",
    "linspace",
    "combine",
    "frequency_domain",
    "penetration",
    "group",
    "placement",
    "description",
    "typo",
];

fn number(rng: &mut Rng) -> Value {
    if rng.chance(20) {
        // A random finite double, any magnitude.
        let x = f64::from_bits(rng.next());
        if x.is_finite() {
            return json!(x);
        }
    }
    let text = *rng.pick(NUMBERS);
    serde_json::from_str(text).unwrap_or(Value::Null)
}

/// Any JSON value, at most `depth` levels deep.
fn any_value(rng: &mut Rng, depth: u32) -> Value {
    let kinds = if depth == 0 { 5 } else { 8 };
    match rng.below(kinds) {
        0 => Value::Null,
        1 => Value::Bool(rng.chance(50)),
        2 | 3 => number(rng),
        4 => {
            if rng.chance(5) {
                Value::String("x".repeat(50_000))
            } else {
                Value::String(rng.pick(STRINGS).to_string())
            }
        }
        5 | 6 => {
            let mut m = Map::new();
            for _ in 0..rng.below(5) {
                m.insert(rng.pick(KEYS).to_string(), any_value(rng, depth - 1));
            }
            Value::Object(m)
        }
        _ => Value::Array(
            (0..rng.below(5))
                .map(|_| any_value(rng, depth - 1))
                .collect(),
        ),
    }
}

/// Every place in `v`, as paths of keys and indices.
fn places(v: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                here.push(Step::Key(k.clone()));
                places(child, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                here.push(Step::Index(i));
                places(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn at_ref<'a>(v: &'a Value, path: &[Step]) -> Option<&'a Value> {
    let mut cur = v;
    for s in path {
        cur = match s {
            Step::Key(k) => cur.get(k.as_str())?,
            Step::Index(i) => cur.get(*i)?,
        };
    }
    Some(cur)
}

fn at_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match s {
            Step::Key(k) => cur.get_mut(k.as_str())?,
            Step::Index(i) => cur.get_mut(*i)?,
        };
    }
    Some(cur)
}

/// One to four structure-aware mutations of a valid document.
fn mutate(rng: &mut Rng, mut doc: Value) -> Value {
    for _ in 0..1 + rng.below(4) {
        let mut all = Vec::new();
        places(&doc, &mut Vec::new(), &mut all);
        // Half the time a number becomes another number: the type stays right, so the case
        // gets past the parser to the checks of values.
        if rng.chance(50) {
            let numbers: Vec<&Vec<Step>> = all
                .iter()
                .filter(|p| at_ref(&doc, p).is_some_and(Value::is_number))
                .collect();
            if !numbers.is_empty() {
                let path = (*rng.pick(&numbers)).clone();
                let replacement = number(rng);
                if let Some(node) = at_mut(&mut doc, &path) {
                    *node = replacement;
                }
                continue;
            }
        }
        let path = rng.pick(&all).clone();
        let Some(node) = at_mut(&mut doc, &path) else {
            continue;
        };
        match rng.below(7) {
            // Replace with anything (most often a scalar of the same place).
            0..=2 => *node = any_value(rng, 2),
            3 => {
                if let Value::Object(m) = node {
                    let keys: Vec<String> = m.keys().cloned().collect();
                    if !keys.is_empty() {
                        let k = rng.pick(&keys).clone();
                        m.remove(&k);
                    }
                }
            }
            4 => {
                if let Value::Object(m) = node {
                    m.insert(rng.pick(KEYS).to_string(), any_value(rng, 1));
                }
            }
            5 => {
                if let Value::Array(a) = node {
                    // Longer lists: per-vehicle lists of the wrong length, many perturbations.
                    let copies = *rng.pick(&[2usize, 3, 50]);
                    let orig = a.clone();
                    for _ in 1..copies {
                        a.extend(orig.iter().cloned());
                    }
                } else {
                    *node = number(rng);
                }
            }
            _ => {
                // Deep nesting around a value.
                let mut v = node.take();
                for _ in 0..rng.below(200) {
                    v = if rng.chance(50) {
                        json!([v])
                    } else {
                        json!({ "type": v })
                    };
                }
                *node = v;
            }
        }
    }
    doc
}

/// Byte-level damage: flips, insertions, deletions, truncation, duplicated slices, a BOM.
fn damage(rng: &mut Rng, mut bytes: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + rng.below(6) {
        let len = bytes.len();
        match rng.below(7) {
            0 if len > 0 => {
                let i = rng.below(len);
                bytes[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(len + 1);
                let tokens: &[&[u8]] = &[
                    b"{",
                    b"}",
                    b"[",
                    b"]",
                    b",",
                    b":",
                    b"\"",
                    b"\\",
                    b"NaN",
                    b"-",
                    b"1e999",
                    b"\xef\xbb\xbf",
                    b"\xff",
                    b"\n",
                    b"\r",
                    b"\0",
                    b"null",
                    b"\"t\"",
                ];
                let t = rng.pick(tokens);
                bytes.splice(i..i, t.iter().copied());
            }
            2 if len > 0 => {
                let i = rng.below(len);
                let j = (i + 1 + rng.below(16)).min(len);
                bytes.drain(i..j);
            }
            3 => bytes.truncate(rng.below(len + 1)),
            4 if len > 0 => {
                let i = rng.below(len);
                let j = (i + 1 + rng.below(64)).min(len);
                let slice = bytes[i..j].to_vec();
                bytes.splice(j..j, slice);
            }
            5 => {
                let mut with_bom = b"\xef\xbb\xbf".to_vec();
                with_bom.extend_from_slice(&bytes);
                bytes = with_bom;
            }
            _ => {
                let i = rng.below(len + 1);
                let junk: Vec<u8> = (0..rng.below(32)).map(|_| rng.next() as u8).collect();
                bytes.splice(i..i, junk);
            }
        }
    }
    bytes
}

fn random_bytes(rng: &mut Rng) -> Vec<u8> {
    (0..rng.below(512)).map(|_| rng.next() as u8).collect()
}

// ---------------------------------------------------------------------------------------------
// Valid documents to start from: every road, model, controller, perturbation and form of a
// parameter value.

fn seed_scenarios() -> Vec<Value> {
    let time = json!({"dt_s": 0.1, "duration_s": 20.0, "method": "rk4", "record_every": 1});
    vec![
        json!({"format": 1, "name": "open-fvdm", "seed": 3, "equilibrium_speed_mps": 20.1168,
            "leader": {"length_m": 5.0, "perturbation": [
                {"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.2, "start_s": 0.0, "end_s": null},
                {"type": "brake", "decel_mps2": 3.0, "start_s": 5.0, "duration_s": 1.0, "recover_mps2": 1.0},
                {"type": "step", "delta_mps": -1.0, "start_s": 10.0}]},
            "disturbances": [{"vehicle": 2, "accel_mps2": -1.0, "start_s": 1.0, "duration_s": 1.0}],
            "vehicles": [
                {"type": "cav", "count": 1, "length_m": 5.0, "controller": {"type": "linear",
                  "k1": 0.0, "k2": 1.0, "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7.0},
                 "accel_bounds_mps2": [-5.0, 3.0]},
                {"type": "hdv", "count": 3, "length_m": 5.0, "model": {"type": "fvdm",
                  "alpha_per_s": {"normal": {"mean": 0.4, "sd": 0.04, "min": 0.1}},
                  "beta_per_s": [0.18, 0.19, 0.2],
                  "tau_s": {"c_over_alpha": 0.04},
                  "spacing_m": {"uniform": {"min": 28.0, "max": 32.0}}}}],
            "on_collision": "continue", "time": time,
            "safety": {"ttc_threshold_s": 3.0, "spacing_min_m": 7.0, "spacing_max_m": 60.0},
            "analysis": {"eta": 2.0, "omega_rad_s": {"geomspace": [0.001, 2.0, 50]}}}),
        json!({"format": 1, "name": "ring", "road": {"type": "ring", "length_m": 230.0},
            "initial": {"type": "equilibrium", "position_noise_m": 0.1},
            "vehicles": [
                {"type": "cav", "count": 1, "controller": {"type": "acc", "kv": 0.5, "kp": 0.2,
                  "lambda1": 0.3, "lambda2_s": 1.0, "lambda3_m": 7.0}, "comm_delay_s": 0.1},
                {"type": "hdv", "count": 8, "model": {"type": "ovm",
                  "alpha_per_s": {"lognormal": {"mu": -0.7, "sigma": 0.1}}, "tau_s": 0.3}}],
            "time": {"dt_s": 0.2, "duration_s": 10.0, "method": "heun"},
            "analysis": {"omega_rad_s": [0.1, 0.2, 0.5]}}),
        json!({"format": 1, "name": "idm-cacc", "equilibrium_speed_mps": 15.0,
            "vehicles": [
                {"type": "cav", "count": 2, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.2,
                  "lambda1": 0.3, "lambda2_s": 1.0, "lambda3_m": 7.0, "ka": 0.5}},
                {"type": "cav", "count": 1, "controller": {"type": "cacc_multi", "kv": 0.5,
                  "kp": 0.2, "lambda1": 0.3, "lambda2_s": 1.0, "lambda3_m": 7.0, "ka": 0.5,
                  "predecessors": 2}},
                {"type": "hdv", "count": 4, "model": {"type": "idm", "v0_mps": 30.0,
                  "time_headway_s": 1.2, "a_mps2": 1.0, "b_mps2": 1.5, "s0_m": 2.0,
                  "delta": 4.0, "tau_s": {"uniform": {"min": 0.2, "max": 0.6}}}},
                {"type": "hdv", "count": 2, "model": {"type": "linear", "k1": 0.1, "k2": 0.4,
                  "k3": 0.2, "lambda2_s": 0.0, "tau_s": 0.5, "spacing_m": 30.0}}],
            "time": {"dt_s": 0.05, "duration_s": 5.0, "method": "euler"}}),
        json!({"format": 1, "name": "trace", "equilibrium_speed_mps": 20.0,
            "leader": {"perturbation": [{"type": "trace", "csv": "leader.csv"},
                                        {"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.3}]},
            "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm",
                "alpha_per_s": 0.5, "beta_per_s": 0.2, "tau_s": 0.4}}],
            "time": {"dt_s": 0.1, "duration_s": 20.0}}),
    ]
}

const TRACE: &str = "t,v\n-1,20\n0,20\n5,18\n10,15.5\n20,20\n";

/// A folder with the trace the `trace` seed reads (`leader.csv`).
fn trace_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("leader.csv"), TRACE).expect("write trace");
    dir
}

// ---------------------------------------------------------------------------------------------
// What a parse must give.

/// Parses and prepares scenario text as `stopgo run` does (and builds its summary observer);
/// an error must name the file, and a syntax error must carry its line.
fn check_scenario(text: &[u8], dir: &Path) -> Result<&'static str, String> {
    // `from_file` refuses bytes that are not UTF-8 with a message; here the text is lossy.
    let text = String::from_utf8_lossy(text);
    let loaded = match LoadedScenario::from_text(&text, "fuzz.json", dir) {
        Ok(l) => l,
        Err(e) => {
            let shown = e.to_string();
            if !shown.starts_with("fuzz.json: ") || e.message.is_empty() {
                return Err(format!("unclear refusal: {shown:?}"));
            }
            if let Some((line, _)) = e.line_col {
                if line == 0 {
                    return Err(format!("syntax error without a line: {shown:?}"));
                }
            }
            return Ok("refused when parsed");
        }
    };
    match Prepared::new(loaded, &Overrides::default()) {
        Ok(p) => {
            let summary = p
                .summary_observer()
                .map_err(|e| format!("summary refused a prepared run: {e}"))?;
            simulate_briefly(p, summary)
        }
        Err(e) => {
            let shown = e.to_string();
            // Past the parser, every refusal is about a field: it must name it.
            if shown.starts_with("fuzz.json: ") && !e.message.is_empty() && !e.path.is_empty() {
                Ok("refused when prepared")
            } else {
                Err(format!("unclear refusal: {shown:?}"))
            }
        }
    }
}

/// Most steps a fuzz case simulates, and the largest delay history it sets up (a long delay
/// at a tiny step is a legitimate request for a lot of memory, not a fuzz finding).
const FUZZ_STEPS: u64 = 300;
const FUZZ_HISTORY_BYTES: u128 = 8 << 20;

/// Runs the first [`FUZZ_STEPS`] steps of a prepared case with the summary and the CSV
/// sink: the loop, the models and the observers meet the odd values too.
fn simulate_briefly(mut p: Prepared, mut summary: SummaryObserver) -> Result<&'static str, String> {
    let max_delay_s = p.population.max_delay_s();
    let history = stopgo_dde::history_bytes(1, max_delay_s, p.settings.dt_s)
        .saturating_mul(2 * p.population.len() as u128);
    if history > FUZZ_HISTORY_BYTES {
        return Ok("prepared (long history: not run)");
    }
    p.settings.steps = p.settings.steps.min(FUZZ_STEPS);
    let mut sim = match p.simulation() {
        Ok(sim) => sim,
        Err(e) if !e.to_string().is_empty() => {
            eprintln!("integrator refused a prepared case: {e}");
            return Ok("prepared, integrator refused");
        }
        Err(_) => return Err("an empty integrator error".into()),
    };
    let mut csv = CsvSink::new(LineCount(0));
    let end = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut summary, &mut csv];
        sim.run(&mut observers, &AtomicBool::new(false))
            .map_err(|e| format!("a run into memory failed: {e}"))?
    };
    let rows = csv.into_inner().map_err(|e| e.to_string())?.0;
    let summary = summary.into_summary().ok_or("no summary after a run")?;
    serde_json::to_string(&summary).map_err(|e| format!("summary JSON: {e}"))?;
    // The CSV holds t = 0 and every recorded step after it, each with every vehicle; a step
    // whose state is not finite is counted, not recorded.
    let recorded = match end.reason {
        EndReason::NonFinite { .. } => end.steps.saturating_sub(1),
        _ => end.steps,
    };
    let frames = 1 + recorded / p.settings.record_every;
    if rows != 1 + frames * p.population.len() as u64 {
        return Err(format!(
            "{rows} CSV lines for {frames} frames of {} vehicles",
            p.population.len()
        ));
    }
    Ok(match end.reason {
        EndReason::Completed => "ran",
        EndReason::Collision => "ran to a collision",
        EndReason::NonFinite { .. } => "ran to a blow-up",
        EndReason::Interrupted => "interrupted?",
        EndReason::OutputFailed { .. } => "an output failed?",
    })
}

/// Counts the lines written to it (a CSV kept in memory would dwarf what is measured).
struct LineCount(u64);

impl std::io::Write for LineCount {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0 += buf.iter().filter(|&&b| b == b'\n').count() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn scenario_text_from_arbitrary_bytes() {
    property(
        "scenario bytes",
        0x5EED_0001,
        |rng, case| {
            let seeds = seed_scenarios();
            match case % 3 {
                0 => random_bytes(rng),
                _ => {
                    let doc = pick_clone(rng, &seeds);
                    let text = if rng.chance(50) {
                        serde_json::to_vec_pretty(&doc)
                    } else {
                        serde_json::to_vec(&doc)
                    };
                    damage(rng, text.unwrap_or_default())
                }
            }
        },
        |bytes| {
            let dir = trace_dir();
            check_scenario(bytes, dir.path())
        },
    );
}

#[test]
fn scenario_values_from_structured_mutations() {
    property(
        "scenario values",
        0x5EED_0002,
        |rng, _| {
            let seeds = seed_scenarios();
            let doc = pick_clone(rng, &seeds);
            serde_json::to_vec(&mutate(rng, doc)).unwrap_or_default()
        },
        |bytes| {
            let dir = trace_dir();
            check_scenario(bytes, dir.path())
        },
    );
}

#[test]
fn scenario_from_arbitrary_json_values() {
    // A valid top level around an arbitrary value at one required field, and wholly arbitrary
    // documents.
    property(
        "arbitrary JSON",
        0x5EED_0003,
        |rng, case| {
            let doc = if case % 2 == 0 {
                any_value(rng, 4)
            } else {
                let mut doc = pick_clone(rng, &seed_scenarios());
                let key = *rng.pick(&["vehicles", "time", "leader", "road", "analysis", "safety"]);
                doc[key] = any_value(rng, 3);
                doc
            };
            serde_json::to_vec(&doc).unwrap_or_default()
        },
        |bytes| {
            let dir = trace_dir();
            check_scenario(bytes, dir.path())
        },
    );
}

#[test]
fn leader_trace_csv_from_arbitrary_bytes() {
    // The `trace` scenario with its leader.csv replaced by fuzzed text.
    let scenario = serde_json::to_string(&seed_scenarios()[3]).expect("scenario text");
    property(
        "trace csv",
        0x5EED_0004,
        |rng, case| match case % 3 {
            0 => random_bytes(rng),
            1 => damage(rng, TRACE.as_bytes().to_vec()),
            _ => {
                // Well-formed rows with extreme cells.
                let mut text = String::from(*rng.pick(&["t,v\n", "v,t\n", "\"t\",\"v\",x\n"]));
                let mut t = -1.0;
                for _ in 0..rng.below(20) {
                    t += 0.5;
                    let v = number(rng);
                    let tt = if rng.chance(20) {
                        number(rng).to_string()
                    } else {
                        t.to_string()
                    };
                    text.push_str(&format!("{tt},{v}\n"));
                }
                text.into_bytes()
            }
        },
        move |bytes| {
            let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
            std::fs::write(dir.path().join("leader.csv"), bytes).map_err(|e| e.to_string())?;
            let loaded = LoadedScenario::from_text(&scenario, "fuzz.json", dir.path())
                .map_err(|e| format!("the seed must parse: {e}"))?;
            match Prepared::new(loaded, &Overrides::default()) {
                Ok(p) => {
                    let summary = p.summary_observer().map_err(|e| e.to_string())?;
                    simulate_briefly(p, summary)
                }
                Err(e)
                    if e.path == "leader.perturbation[0].csv"
                        || e.path == "leader.perturbation" =>
                {
                    Ok("refused")
                }
                Err(e) => Err(format!("a bad trace must be named: {e}")),
            }
        },
    );
}

/// A valid trajectory CSV as `stopgo run --csv` writes it.
fn trajectory_text(rng: &mut Rng) -> String {
    let mut text = String::from("t,vehicle,kind,x,v,a,spacing,gap\n");
    let n = 1 + rng.below(4);
    for k in 0..1 + rng.below(30) {
        let t = k as f64 * 0.1;
        for i in 0..n {
            let x = 100.0 - 30.0 * i as f64 + 20.0 * t;
            let (kind, sp, gap) = if i == 0 {
                ("leader", String::new(), String::new())
            } else {
                ("hdv", "30".to_string(), "25".to_string())
            };
            text.push_str(&format!("{t},{i},{kind},{x},20,0,{sp},{gap}\n"));
        }
    }
    text
}

/// Replaces a few cells of a CSV with extreme text.
fn damage_cells(rng: &mut Rng, text: &str) -> String {
    let cells: &[&str] = &[
        "",
        "NaN",
        "inf",
        "-inf",
        "1e308",
        "-1e308",
        "\"",
        "\"\"",
        "18446744073709551616",
        "12.0",
        "-1",
        "1e-320",
        "  3  ",
        "\"5\"",
        "0x10",
        "１",
    ];
    let mut lines: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    for _ in 0..1 + rng.below(4) {
        let li = rng.below(lines.len());
        let row = &mut lines[li];
        let ci = rng.below(row.len());
        row[ci] = rng.pick(cells).to_string();
    }
    let mut out: String = lines.iter().map(|r| r.join(",") + "\n").collect();
    if rng.chance(10) {
        out.push_str(&"9,".repeat(20_000));
    }
    out
}

#[test]
fn trajectory_csv_from_arbitrary_bytes() {
    property(
        "trajectory csv",
        0x5EED_0005,
        |rng, case| match case % 3 {
            0 => random_bytes(rng),
            1 => {
                let t = trajectory_text(rng);
                damage(rng, t.into_bytes())
            }
            _ => {
                let t = trajectory_text(rng);
                damage_cells(rng, &t).into_bytes()
            }
        },
        |bytes| {
            // The reader alone, step by step.
            if let Ok(mut reader) = TrajectoryReader::new(Cursor::new(bytes)) {
                let mut steps = 0u64;
                while let Ok(Some(step)) = reader.next_step() {
                    steps += 1;
                    if step.vehicle_ids.len() != step.sample.speed_mps.len() {
                        return Err("a step's slices differ in length".into());
                    }
                    if steps > bytes.len() as u64 {
                        return Err("more steps than bytes: the reader loops".into());
                    }
                }
            }
            // And everything `stopgo metrics` computes, both amplitude measures.
            for amplitude in [
                AmplitudeSpec::PeakToPeak { start_s: None },
                AmplitudeSpec::Sine {
                    omega_rad_s: 0.2,
                    periods: None,
                },
            ] {
                let config = TrajectoryMetricsConfig {
                    amplitude,
                    ..TrajectoryMetricsConfig::default()
                };
                if let Err(e) = trajectory_metrics(Cursor::new(bytes), &config) {
                    if e.to_string().is_empty() {
                        return Err("an empty message".into());
                    }
                }
            }
            Ok("read")
        },
    );
}

fn seed_sweeps() -> Vec<Value> {
    let base = seed_scenarios()[0].clone();
    vec![
        json!({"format": 1, "description": "fuzz", "scenario": base,
            "axes": [{"pointer": "/vehicles/1/model/tau_s", "values": [0.5, 1.0]},
                     {"pointer": "/seed", "range": [0, 3]},
                     {"pointer": "/leader/perturbation/0/omega_rad_s", "linspace": [0.1, 0.5, 3]}],
            "combine": "product", "frequency_domain": false}),
        json!({"format": 1, "scenario": base,
            "axes": [{"penetration": {"values": [0, 0.5], "group": 1, "placement": "even",
                      "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}}},
                     {"pointer": "/seed", "values": [1, 2]}],
            "combine": "zip"}),
    ]
}

/// Parses a sweep file; an error must name the file.
fn check_sweep_text(bytes: &[u8]) -> Result<&'static str, String> {
    let text = String::from_utf8_lossy(bytes);
    match SweepFile::from_text(&text, "fuzz-sweep.json", Path::new(".")) {
        Ok(sweep) => {
            if sweep.run_count() == 0 {
                return Err("a sweep without runs".into());
            }
            Ok("parsed")
        }
        Err(e) => {
            let shown = e.to_string();
            if shown.starts_with("fuzz-sweep.json") {
                Ok("refused")
            } else {
                Err(format!("unclear refusal: {shown:?}"))
            }
        }
    }
}

#[test]
fn sweep_file_from_arbitrary_bytes_and_values() {
    property(
        "sweep file",
        0x5EED_0006,
        |rng, case| {
            let seeds = seed_sweeps();
            match case % 3 {
                0 => random_bytes(rng),
                1 => {
                    let doc = pick_clone(rng, &seeds);
                    damage(rng, serde_json::to_vec(&doc).unwrap_or_default())
                }
                _ => {
                    let doc = pick_clone(rng, &seeds);
                    serde_json::to_vec(&mutate(rng, doc)).unwrap_or_default()
                }
            }
        },
        check_sweep_text,
    );
}

#[test]
fn the_seeds_are_valid() {
    // The mutations start from valid documents: otherwise the fuzz would test only refusals.
    let dir = trace_dir();
    for doc in seed_scenarios() {
        let text = doc.to_string();
        let loaded = LoadedScenario::from_text(&text, "seed.json", dir.path())
            .unwrap_or_else(|e| panic!("{e}"));
        Prepared::new(loaded, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    }
    for doc in seed_sweeps() {
        SweepFile::from_text(&doc.to_string(), "seed-sweep.json", Path::new("."))
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let mut rng = Rng(1);
    let text = trajectory_text(&mut rng);
    trajectory_metrics(
        Cursor::new(text.as_bytes()),
        &TrajectoryMetricsConfig::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

/// A place as serde_path_to_error writes it: `vehicles[0].model`.
fn path_text(path: &[Step]) -> String {
    let mut out = String::new();
    for s in path {
        match s {
            Step::Key(k) if out.is_empty() => out.push_str(k),
            Step::Key(k) => {
                out.push('.');
                out.push_str(k);
            }
            Step::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Each object of `doc`: its path, the object, and `doc` with the object replaced by the list
/// of its values in order — what serde's derive would take as the struct.
fn objects_as_lists(doc: &Value) -> Vec<(String, Map<String, Value>, Value)> {
    let mut all = Vec::new();
    places(doc, &mut Vec::new(), &mut all);
    all.into_iter()
        .filter_map(|place| {
            let obj = at_ref(doc, &place)?.as_object()?.clone();
            let mut changed = doc.clone();
            *at_mut(&mut changed, &place)? = Value::Array(obj.values().cloned().collect());
            Some((path_text(&place), obj, changed))
        })
        .collect()
}

#[test]
fn a_list_of_fields_is_refused_wherever_an_object_is_expected() {
    // Every struct and tagged enum the seeds use (each road, model, controller, perturbation,
    // distribution): given as a list of its fields, refused naming its path.
    let dir = trace_dir();
    let mut tried = 0;
    for seed in seed_scenarios() {
        for (path, obj, doc) in objects_as_lists(&seed) {
            tried += 1;
            // A one-key distribution (`{"normal": {...}}`, `{"c_over_alpha": c}`) or
            // `{"geomspace": [...]}` stands where a list of numbers is also valid: its list is
            // another value of the field, refused (or not) for what it holds.
            let list_valid_here = obj.len() == 1
                && [
                    "normal",
                    "uniform",
                    "lognormal",
                    "c_over_alpha",
                    "geomspace",
                ]
                .iter()
                .any(|k| obj.contains_key(*k));
            match LoadedScenario::from_text(&doc.to_string(), "list.json", dir.path()) {
                Ok(_) if list_valid_here => {}
                Ok(_) => panic!("{path} given as a list was accepted:\n{doc}"),
                // The whole scenario has its own message (`top-level-list.json`).
                Err(e) if path.is_empty() => assert!(e.message.contains("got a list"), "{e}"),
                // serde's own error inside a tagged model names the model, not the field.
                Err(e) if list_valid_here => assert!(path.starts_with(&e.path), "{e}"),
                Err(e) => {
                    assert_eq!(e.path, path, "{e}");
                    assert_eq!(e.message, stopgo_scenario::list_for_object::MESSAGE, "{e}");
                }
            }
        }
    }
    for seed in seed_sweeps() {
        // The base scenario is checked as a scenario (above); here the sweep's own objects.
        for (path, _, doc) in objects_as_lists(&seed) {
            if path.starts_with("scenario") {
                continue;
            }
            tried += 1;
            match SweepFile::from_text(&doc.to_string(), "list-sweep.json", Path::new(".")) {
                Ok(_) => panic!("{path} given as a list was accepted:\n{doc}"),
                Err(e) => {
                    let shown = e.to_string();
                    let at = if path.is_empty() {
                        String::new()
                    } else {
                        format!("{path}: ")
                    };
                    let expected = format!(
                        "list-sweep.json: {at}{}",
                        stopgo_scenario::list_for_object::MESSAGE
                    );
                    assert_eq!(shown, expected);
                }
            }
        }
    }
    assert!(tried > 40, "only {tried} objects tried");
}

#[test]
fn the_allocation_meter_sees_a_large_allocation() {
    // The meter behind every "no allocation larger than the input justifies" check.
    let (v, peak) = peak_during(|| vec![1u8; 64 << 20]);
    assert_eq!(v.len(), 64 << 20);
    assert!(peak >= 64 << 20, "{peak}");
    let ((), peak) = peak_during(|| ());
    assert!(peak < 1024, "{peak}");
}

#[test]
fn sweep_axes_do_not_allocate_beyond_what_the_input_justifies() {
    let text = r#"{"format": 1, "scenario": {"format": 1},
        "axes": [{"pointer": "/seed", "range": [0, 10000000]},
                 {"pointer": "/a", "linspace": [0, 1, 10000000]},
                 {"pointer": "/b", "linspace": [0, 1, 10000000]}]}"#;
    let (result, peak) =
        peak_during(|| SweepFile::from_text(text, "big-sweep.json", Path::new(".")).is_ok());
    assert!(!result, "10^21 runs must be refused");
    assert!(
        peak < CASE_PEAK_BYTES,
        "a peak of {peak} bytes for {} bytes",
        text.len()
    );
    // An accepted sweep of the most runs allowed (10^7, one per value of each zipped axis)
    // costs no memory per value either: a run's values are computed when it asks for them.
    let text = r#"{"format": 1, "scenario": {"format": 1}, "combine": "zip",
        "axes": [{"pointer": "/seed", "range": [0, 10000000]},
                 {"pointer": "/a", "linspace": [0, 1, 10000000]}]}"#;
    let (sweep, peak) =
        peak_during(|| SweepFile::from_text(text, "big-sweep.json", Path::new(".")));
    let sweep = sweep.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sweep.run_count(), 10_000_000);
    let last: Vec<String> = sweep
        .values(9_999_999)
        .iter()
        .map(|v| v.to_string())
        .collect();
    assert_eq!(last, ["9999999", "1.0"]);
    assert!(
        peak < CASE_PEAK_BYTES,
        "a peak of {peak} bytes for an accepted sweep of {} bytes",
        text.len()
    );
}
