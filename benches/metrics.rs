//! Streaming cost of the accumulators, as the runner feeds them: 10⁷ vehicle-samples
//! (1000 vehicles × 10⁴ recorded steps, and a paper-sized platoon of 20 × 5·10⁵) through the
//! safety accumulator and the DFT amplitude accumulator (window = the whole run, the worst
//! case: a runner's window is only the last quarter). Throughput is in vehicle-samples.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::fmt::Write as _;
use std::hint::black_box;
use std::io::Cursor;
use stopgo_metrics::{
    AmplitudeAccumulator, AmplitudeConfig, DftWindow, SafetyAccumulator, SafetyConfig, Sample,
};
use stopgo_trajectory::{trajectory_metrics, AmplitudeSpec, TrajectoryMetricsConfig};

const SAMPLES: usize = 10_000_000;
const DT_S: f64 = 0.05;
const OMEGA_RAD_S: f64 = 0.2;

/// One recorded step of a platoon.
struct Frame {
    speed_mps: Vec<f64>,
    spacing_m: Vec<f64>,
    gap_m: Vec<f64>,
}

#[derive(Clone, Copy)]
enum Traffic {
    /// A stop-and-go wave: speeds oscillate with a phase lag along the platoon, gaps open and
    /// close, TTC is defined for about half the samples and rarely below TTC*.
    Wave,
    /// The branchy worst case: every follower closes at ~1 m/s on a ~2 m gap, so every
    /// sample is exposed and every TTC and DRAC is divided out.
    Congested,
}

fn frame(n: usize, t: f64, traffic: Traffic) -> Frame {
    let mut f = Frame {
        speed_mps: vec![0.0; n],
        spacing_m: vec![0.0; n],
        gap_m: vec![0.0; n],
    };
    for i in 0..n {
        let phase = OMEGA_RAD_S * t - 0.3 * i as f64;
        let (v, h) = match traffic {
            Traffic::Wave => (20.0 + 2.0 * phase.sin(), 30.0 + 8.0 * phase.cos()),
            Traffic::Congested => (
                10.0 + i as f64 + 0.01 * phase.sin(),
                7.0 + 0.5 * phase.cos(),
            ),
        };
        f.speed_mps[i] = v;
        f.spacing_m[i] = if i == 0 { f64::NAN } else { h };
        f.gap_m[i] = f.spacing_m[i] - 5.0;
    }
    f
}

// Precomputed distinct steps, so the bench measures the accumulators and not sin().
fn frames(n: usize, traffic: Traffic) -> Vec<Frame> {
    (0..64).map(|k| frame(n, k as f64 * 1.7, traffic)).collect()
}

fn run(frames: &[Frame], steps: usize, safety_on: bool, dft_on: bool) {
    let n = frames[0].speed_mps.len();
    let config = SafetyConfig::new(3.0, DT_S)
        .and_then(|c| c.with_spacing_bounds(Some(7.0), Some(60.0)))
        .expect("valid config");
    let mut safety = SafetyAccumulator::new(config, n).expect("valid");
    let window = DftWindow::new(OMEGA_RAD_S, 0.0, steps as f64 * DT_S).expect("valid window");
    let mut waves =
        AmplitudeAccumulator::new(AmplitudeConfig::dft(window, DT_S), n).expect("valid");
    for k in 0..steps {
        let f = &frames[k % frames.len()];
        let t = k as f64 * DT_S;
        if safety_on {
            let sample = Sample {
                speed_mps: &f.speed_mps,
                spacing_m: &f.spacing_m,
                gap_m: &f.gap_m,
            };
            safety.observe(t, &sample).expect("lengths match");
        }
        if dft_on {
            waves.observe(t, &f.speed_mps).expect("lengths match");
        }
    }
    black_box((safety.finish(), waves.finish()));
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("metrics");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    group.sample_size(10);
    for n in [1000usize, 20] {
        let steps = SAMPLES / n;
        let wave = frames(n, Traffic::Wave);
        group.bench_function(format!("safety+dft {n} vehicles x {steps} steps"), |b| {
            b.iter(|| run(&wave, steps, true, true))
        });
        group.bench_function(format!("safety {n} vehicles"), |b| {
            b.iter(|| run(&wave, steps, true, false))
        });
        let congested = frames(n, Traffic::Congested);
        group.bench_function(format!("safety {n} vehicles, congested"), |b| {
            b.iter(|| run(&congested, steps, true, false))
        });
        group.bench_function(format!("dft {n} vehicles"), |b| {
            b.iter(|| run(&wave, steps, false, true))
        });
    }
    group.finish();

    // The CSV path of `stopgo metrics`: 10⁶ rows in stopgo's own format (20 vehicles ×
    // 5·10⁴ steps, full-precision numbers), read, checked and measured (DFT at ω).
    let (n, steps) = (20usize, 50_000usize);
    let wave = frames(n, Traffic::Wave);
    let mut csv = String::from("t,vehicle,kind,x,v,a,spacing,gap\n");
    for k in 0..steps {
        let f = &wave[k % wave.len()];
        let t = k as f64 * DT_S;
        let mut x = 10_000.0 + 20.0 * t;
        for i in 0..n {
            if i > 0 {
                x -= f.spacing_m[i];
            }
            let (h, g) = if i == 0 {
                (String::new(), String::new())
            } else {
                (f.spacing_m[i].to_string(), f.gap_m[i].to_string())
            };
            let kind = if i == 0 { "leader" } else { "hdv" };
            let _ = writeln!(
                csv,
                "{t},{i},{kind},{x},{},0.0123456789,{h},{g}",
                f.speed_mps[i]
            );
        }
    }
    let bytes = csv.into_bytes();
    let mut group = c.benchmark_group("reader");
    group.throughput(Throughput::Elements((n * steps) as u64));
    group.sample_size(10);
    let config = TrajectoryMetricsConfig {
        amplitude: AmplitudeSpec::Sine {
            omega_rad_s: OMEGA_RAD_S,
            periods: None,
        },
        ..TrajectoryMetricsConfig::default()
    };
    group.bench_function(
        format!("csv {} MB, 10^6 rows", bytes.len() / 1_000_000),
        |b| {
            b.iter(|| {
                black_box(trajectory_metrics(Cursor::new(&bytes), &config).expect("valid file"))
            })
        },
    );

    // The same trajectory as SUMO's FCD XML (default attributes, 6 decimals), one pass
    // (peak to peak: a sine would read an FCD file twice).
    let mut fcd = String::from("<fcd-export>\n");
    for k in 0..steps {
        let f = &wave[k % wave.len()];
        let t = k as f64 * DT_S;
        let _ = writeln!(fcd, "    <timestep time=\"{t:.2}\">");
        let mut x = 10_000.0 + 20.0 * t;
        for i in 0..n {
            if i > 0 {
                x -= f.spacing_m[i];
            }
            let _ = writeln!(
                fcd,
                "        <vehicle id=\"veh{i}\" x=\"{x:.6}\" y=\"-1.600000\" angle=\"90.000000\" \
                 type=\"car\" speed=\"{:.6}\" pos=\"{x:.6}\" lane=\"road_0\" slope=\"0.000000\"/>",
                f.speed_mps[i]
            );
        }
        fcd.push_str("    </timestep>\n");
    }
    fcd.push_str("</fcd-export>\n");
    let fcd = fcd.into_bytes();
    let one_pass = TrajectoryMetricsConfig::default();
    group.bench_function(
        format!("fcd {} MB, 10^6 vehicles", fcd.len() / 1_000_000),
        |b| {
            b.iter(|| {
                black_box(trajectory_metrics(Cursor::new(&fcd), &one_pass).expect("valid file"))
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
