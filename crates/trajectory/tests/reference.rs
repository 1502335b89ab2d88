//! The oracle's trajectory `reference/td_hdv_het_delay_w0.2.json` written as a CSV with
//! only t,vehicle,x,v: `stopgo metrics` must give back the stored amplitudes (to 1e-9
//! relative) and the minimum gaps computed directly from the positions.

use std::io::Cursor;

use stopgo_trajectory::{trajectory_metrics, AmplitudeSpec, TrajectoryMetricsConfig};

// The oracle's loader is stopgo-metrics' own (its reference test).
#[path = "../../metrics/tests/common/reference_trajectory.rs"]
mod reference_trajectory;
use reference_trajectory::{reference, stored, trajectory};

/// The same numbers through the CSV path (`stopgo metrics` on a file with only t,vehicle,x,v),
/// with the default window (the last quarter of the 40 periods), plus the minimum gaps
/// computed directly from the positions (length 5 m).
#[test]
fn csv_path_gives_the_same_amplitudes_and_the_direct_minimum_gaps() {
    let r = reference();
    let tr = trajectory(&r);
    let mut csv = String::from("t,vehicle,x,v\n");
    for (k, t) in tr.t.iter().enumerate() {
        for i in 0..tr.speed.len() {
            csv.push_str(&format!(
                "{t},{i},{},{}\n",
                tr.position[i][k], tr.speed[i][k]
            ));
        }
    }
    let omega = r["omega"].as_f64().expect("omega");
    let config = TrajectoryMetricsConfig {
        amplitude: AmplitudeSpec::Sine {
            omega_rad_s: omega,
            periods: None,
        },
        ..TrajectoryMetricsConfig::default()
    };
    let m = trajectory_metrics(Cursor::new(csv.into_bytes()), &config).expect("metrics");
    assert_eq!(m.steps, 801);
    assert_eq!(m.amplitude.samples, 200);
    let (amp, _) = stored(&r, 0.1);
    for (i, v) in m.amplitude.vehicles.iter().enumerate() {
        let got = v.speed_amplitude_mps.expect("amplitude");
        assert!(
            (got - amp[i]).abs() / amp[i] < 1e-9,
            "vehicle {i}: {got} vs {}",
            amp[i]
        );
    }
    for i in 1..tr.speed.len() {
        let direct = (0..tr.t.len())
            .map(|k| tr.position[i - 1][k] - tr.position[i][k] - 5.0)
            .fold(f64::INFINITY, f64::min);
        let got = m.safety.vehicles[i].min_gap_m.expect("gap");
        assert!(
            (got - direct).abs() < 1e-12,
            "vehicle {i}: {got} vs {direct}"
        );
    }
    assert_eq!(m.safety.vehicles[0].min_gap_m, None);
    assert!(!m.safety.collided);
}
