//! The frequency domain checked against a measured platoon: the speed amplification between
//! each follower and its leader *measured* in the band the leader excites (the ratio of their
//! speed spectra), beside the one *predicted* by the follower's calibrated law, `|T(jω)|` of
//! its linearisation (stopgo-freq) weighted by the leader's spectrum over the same band.

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use stopgo_model::{CarFollowing, OptimalVelocity};

use crate::model_params::Driver;
use crate::record::FollowerRecord;

/// One follower's measured and predicted amplification.
#[derive(Debug, Clone, PartialEq)]
pub struct Amplification {
    pub vehicle: String,
    pub leader: String,
    pub measured: f64,
    pub predicted: f64,
}

/// The band a leader excites, Hz: an octave either side of the peak of its speed spectrum,
/// searched between four cycles per record and `max_hz`.
pub fn excited_band_hz(leader_v_mps: &[f64], dt_s: f64, max_hz: f64) -> (f64, f64) {
    let spectrum = power_spectrum(leader_v_mps, dt_s);
    let df = 1.0 / (leader_v_mps.len() as f64 * dt_s);
    let (mut best, mut best_p) = (4.0 * df, -1.0);
    for (k, &p) in spectrum.iter().enumerate() {
        let f = k as f64 * df;
        if (4.0 * df..=max_hz).contains(&f) && p > best_p {
            best = f;
            best_p = p;
        }
    }
    (best / 2.0, best * 2.0)
}

/// `|X(f_k)|²` of the demeaned, Hann-windowed series at `f_k = k / (n dt)`, k = 0 … n/2.
pub fn power_spectrum(x: &[f64], dt_s: f64) -> Vec<f64> {
    let _ = dt_s;
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| {
            let h = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
            h * (x[i] - mean)
        })
        .collect();
    (0..=n / 2)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            let step = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            // Rotating phasor: one complex multiply per sample instead of a sin and a cos.
            let (c, s) = (step.cos(), step.sin());
            let (mut pr, mut pi) = (1.0, 0.0);
            for &wi in &w {
                re += wi * pr;
                im -= wi * pi;
                let npr = pr * c - pi * s;
                pi = pr * s + pi * c;
                pr = npr;
            }
            re * re + im * im
        })
        .collect()
}

/// The gains of `driver` about the record's mean speed, for the transfer function.
pub fn gains(driver: &Driver, v_star_mps: f64) -> Option<stopgo_model::LinearGains> {
    let ov = OptimalVelocity::default();
    let split = match *driver {
        Driver::Idm(p) => p.linearise(&ov, v_star_mps),
        Driver::Fvdm(p, ov) => p.linearise(&ov, v_star_mps),
        Driver::Ovm(p, ov) => p.linearise(&ov, v_star_mps),
        Driver::Linear(p) => p.linearise(&ov, v_star_mps),
        Driver::CavLinear(p) => p.linearise(&ov, v_star_mps),
    }
    .ok()?;
    split.single_delay().ok()
}

/// Measured and predicted amplification of `record`'s follower in `band_hz`.
pub fn amplification(
    record: &FollowerRecord,
    driver: &Driver,
    band_hz: (f64, f64),
) -> Option<Amplification> {
    let n = record.len();
    let df = 1.0 / (n as f64 * record.dt_s);
    let lead = power_spectrum(&record.leader_v_mps, record.dt_s);
    let own = power_spectrum(&record.speed_mps, record.dt_s);
    let v_star = record.speed_mps.iter().sum::<f64>() / n as f64;
    let g = gains(driver, v_star)?;
    let (mut pl, mut pf, mut pt) = (0.0, 0.0, 0.0);
    for k in 1..lead.len() {
        let f = k as f64 * df;
        if !(band_hz.0..=band_hz.1).contains(&f) {
            continue;
        }
        let t = stopgo_freq::abs_t(&g, 2.0 * std::f64::consts::PI * f);
        pl += lead[k];
        pf += own[k];
        pt += t * t * lead[k];
    }
    (pl > 0.0).then(|| Amplification {
        vehicle: record.vehicle.clone(),
        leader: record.leader.clone(),
        measured: (pf / pl).sqrt(),
        predicted: (pt / pl).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_has_its_power_at_its_frequency() {
        let dt = 0.1;
        let x: Vec<f64> = (0..2000)
            .map(|i| 3.0 + (2.0 * std::f64::consts::PI * 0.05 * i as f64 * dt).sin())
            .collect();
        let p = power_spectrum(&x, dt);
        let peak = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        assert_eq!(peak, 10); // 0.05 Hz · 200 s
        let (lo, hi) = excited_band_hz(&x, dt, 0.5);
        assert!((lo - 0.025).abs() < 1e-12 && (hi - 0.1).abs() < 1e-12);
    }
}
