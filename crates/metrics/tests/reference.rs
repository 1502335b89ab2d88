//! The oracle's trajectory `reference/td_hdv_het_delay_w0.2.json`: its stored
//! amplitudes must come back from our DFT.
//!
//! What is stored: a run of 40 periods (T_end = 40·2π/0.2 s) at step h = P/320, measured on
//! the last 10 periods `[T_end − 10P, T_end)` of the full 320-samples-per-period grid
//! (M = 3200). The stored `trajectory` is that run downsampled by 16: 20 samples per period,
//! 801 samples from 0 to T_end, leader amplitude A = 0.1. Its window holds M = 200 samples.
//! With 20 samples per period only harmonics 19, 21, … of ω alias onto the ω bin, and they
//! are negligible here, so the downsampled window reproduces the full-resolution amplitudes
//! of `results[A = 0.1].amp` (equal to `convergence.runs["320"].amp`) to rounding: we compare
//! at 1e-9 relative and measure ~1e-15.

use stopgo_metrics::{AmplitudeAccumulator, AmplitudeConfig, DftWindow};

#[path = "common/reference_trajectory.rs"]
mod reference_trajectory;
use reference_trajectory::{reference, stored, trajectory};

#[test]
fn dft_of_the_downsampled_trajectory_gives_the_stored_amplitudes() {
    let r = reference();
    let tr = trajectory(&r);
    let omega = r["omega"].as_f64().expect("omega");
    let t_end = r["T_end"].as_f64().expect("T_end");
    let n_meas = r["n_meas_periods"].as_u64().expect("n_meas") as u32;
    let dt = tr.t[1] - tr.t[0];
    let n = tr.speed.len();
    assert_eq!(n, 7);
    // The grid: 20 samples per period.
    assert!((2.0 * std::f64::consts::PI / omega / dt - 20.0).abs() < 1e-12);

    let window = DftWindow::last_periods(omega, t_end, n_meas).expect("window");
    let mut acc =
        AmplitudeAccumulator::new(AmplitudeConfig::dft(window, dt), n).expect("accumulator");
    let mut speeds = vec![0.0; n];
    for (k, &t) in tr.t.iter().enumerate() {
        for (s, v) in speeds.iter_mut().zip(&tr.speed) {
            *s = v[k];
        }
        acc.observe(t, &speeds).expect("observe");
    }
    let report = acc.finish();
    // [T_end − 10P, T_end) on 20 samples per period: samples 600..799.
    assert_eq!(report.samples, 200);
    assert_eq!(report.first_sample_s, Some(tr.t[600]));
    assert_eq!(report.last_sample_s, Some(tr.t[799]));

    let leader = report.vehicles[0]
        .speed_amplitude_mps
        .expect("leader amplitude");
    let (amp, phase) = stored(&r, (leader * 1e6).round() / 1e6);
    let mut worst_amp = 0.0f64;
    let mut worst_phase = 0.0f64;
    for (i, v) in report.vehicles.iter().enumerate() {
        let got = v.speed_amplitude_mps.expect("amplitude");
        let rel = (got - amp[i]).abs() / amp[i];
        worst_amp = worst_amp.max(rel);
        assert!(
            rel < 1e-9,
            "vehicle {i}: {got} vs stored {} (rel {rel:e})",
            amp[i]
        );
        // The leader's phase is 0 by construction (u0 = A sin ωt).
        let dphi = (v.phase_rad.expect("phase") - phase[i]).abs();
        worst_phase = worst_phase.max(dphi);
        assert!(dphi < 1e-9, "vehicle {i}: phase off by {dphi:e}");
        let ratio = got / leader;
        assert!((v.amplification.expect("amplification") - ratio).abs() < 1e-15);
        // And the ratio is the stored one.
        if i > 0 {
            let stored_ratio = amp[i] / amp[0];
            assert!((v.amplification.unwrap_or(0.0) - stored_ratio).abs() / stored_ratio < 1e-9);
        }
    }
    eprintln!(
        "worst relative amplitude error {worst_amp:e}, worst phase error {worst_phase:e} rad"
    );
    // Every HDV here amplifies (|T_i| ≈ 1.27–1.66): not string stable.
    assert_eq!(report.string_stability.string_stable, Some(false));
    assert_eq!(report.string_stability.first_amplifying_vehicle, Some(1));
    assert_eq!(report.string_stability.worst_vehicle, Some(6));
}
