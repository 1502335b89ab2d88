//! What a CAV measures (`vehicles[].perception`): its gap to the predecessor, the relative
//! speed and its own speed, each with seeded white Gaussian noise, at an update rate, held
//! between updates (zero-order hold), optionally through a constant-velocity Kalman filter.
//!
//! Updates fall at the instants `k / rate_hz`, taken at the first step boundary at or after
//! each (one per step at most, so a rate above 1/dt runs at 1/dt). At an update the sensor
//! reads the true values the law would have read there (at the CAV's input delays), adds
//! `N(0, sd²)` to each, and the law reads the result (or the filter's estimate) at every
//! evaluation until the next update: every stage of a step sees the same values, and the
//! models are untouched (the platoon's loops hand a perceiving CAV's law the held values in
//! place of the gathered ones).
//!
//! The Kalman filter tracks `[gap, relative speed]` with the constant-velocity model over the
//! time `h` since its last update, `F = [[1, h], [0, 1]]`, process noise a white acceleration
//! of the predecessor relative to the CAV held over the interval (sd `accel_sd_mps2`:
//! `Q = σ² [[h⁴/4, h³/2], [h³/2, h²]]`), both components measured (`R = diag(σ_g², σ_r²)`);
//! it predicts and corrects once per update and starts from the first measurement
//! (`P = R`). The own speed is passed through (a wheel-speed sensor's noise, held).
//!
//! Streams: the CAV of id `i` has its own Xoshiro256++ generator, seeded with the first 32
//! bytes of `ChaCha8Rng::seed_from_u64(seed ^ SALT)` on stream `i`, and draws three standard normals
//! per update (gap, relative speed, speed, in that order, whatever the sds): the values
//! depend on the seed and the vehicle only, not on the thread count or the stages.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Mixed into the run's seed so that the sensors are not the population's generator, the
/// drivers' noise or the V2V channels.
const SALT: u64 = 0x7065_7263_6570_7421;

/// What filters a CAV's gap and relative-speed measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PerceptionFilter {
    /// The law reads the held measurements.
    #[default]
    None,
    /// A constant-velocity Kalman filter of `[gap, relative speed]`, run at each update.
    Kalman {
        /// The sd of the predecessor's acceleration relative to the CAV the filter assumes,
        /// m/s² (> 0): larger trusts the measurements more.
        accel_sd_mps2: f64,
    },
}

/// A CAV group's sensors (`vehicles[].perception`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perception {
    /// Measurements per second (> 0); held between updates. Above 1/dt it runs at 1/dt.
    pub rate_hz: f64,
    /// Sd of the gap measurement's noise, m (≥ 0; default 0).
    pub gap_sd_m: f64,
    /// Sd of the relative-speed measurement's noise, m/s (≥ 0; default 0).
    pub relative_speed_sd_mps: f64,
    /// Sd of the own-speed measurement's noise, m/s (≥ 0; default 0).
    pub speed_sd_mps: f64,
    /// `"none"` (default) or `{"kalman": {"accel_sd_mps2": σ}}`; the filter needs both the
    /// gap's and the relative speed's sd > 0.
    pub filter: PerceptionFilter,
}

/// What a perceiving CAV's law reads in this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Seen {
    /// Front to front: the gap plus the predecessor's length, with the gap's noise.
    pub spacing_m: f64,
    pub gap_m: f64,
    pub dv_mps: f64,
    pub speed_mps: f64,
}

/// The constant-velocity Kalman filter of `[gap, relative speed]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CvKalman {
    accel_var: f64,
    r: [f64; 2],
    /// The estimate and its covariance `[[p00, p01], [p01, p11]]`; None before the first
    /// measurement.
    state: Option<([f64; 2], [f64; 3])>,
    /// The last correction's gain `[[k00, k01], [k10, k11]]`.
    gain: [f64; 4],
}

impl CvKalman {
    /// A filter assuming a relative acceleration of sd `accel_sd_mps2`, with measurement
    /// noise sds `gap_sd_m` and `dv_sd_mps`.
    pub fn new(accel_sd_mps2: f64, gap_sd_m: f64, dv_sd_mps: f64) -> Self {
        CvKalman {
            accel_var: accel_sd_mps2 * accel_sd_mps2,
            r: [gap_sd_m * gap_sd_m, dv_sd_mps * dv_sd_mps],
            state: None,
            gain: [0.0; 4],
        }
    }

    /// Predicts over `h_s` and corrects with the measurement `z = [gap, dv]`; the estimate.
    pub fn update(&mut self, h_s: f64, z: [f64; 2]) -> [f64; 2] {
        let Some((x, p)) = self.state else {
            self.state = Some((z, [self.r[0], 0.0, self.r[1]]));
            self.gain = [1.0, 0.0, 0.0, 1.0];
            return z;
        };
        let (h, q) = (h_s, self.accel_var);
        // Predict: x⁻ = F x, P⁻ = F P Fᵀ + Q.
        let xp = [x[0] + h * x[1], x[1]];
        let (h2, h3, h4) = (h * h, h * h * h, h * h * h * h);
        let pp = [
            p[0] + 2.0 * h * p[1] + h2 * p[2] + q * h4 / 4.0,
            p[1] + h * p[2] + q * h3 / 2.0,
            p[2] + q * h2,
        ];
        // Correct: S = P⁻ + R, K = P⁻ S⁻¹, P = (I − K) P⁻.
        let (s00, s01, s11) = (pp[0] + self.r[0], pp[1], pp[2] + self.r[1]);
        let det = s00 * s11 - s01 * s01;
        let (i00, i01, i11) = (s11 / det, -s01 / det, s00 / det);
        let k = [
            pp[0] * i00 + pp[1] * i01,
            pp[0] * i01 + pp[1] * i11,
            pp[1] * i00 + pp[2] * i01,
            pp[1] * i01 + pp[2] * i11,
        ];
        let e = [z[0] - xp[0], z[1] - xp[1]];
        let xn = [
            xp[0] + k[0] * e[0] + k[1] * e[1],
            xp[1] + k[2] * e[0] + k[3] * e[1],
        ];
        let pn = [
            (1.0 - k[0]) * pp[0] - k[1] * pp[1],
            (1.0 - k[0]) * pp[1] - k[1] * pp[2],
            -k[2] * pp[1] + (1.0 - k[3]) * pp[2],
        ];
        self.state = Some((xn, pn));
        self.gain = k;
        xn
    }

    /// Forgets the estimate: the next measurement starts the filter again.
    pub fn restart(&mut self) {
        self.state = None;
    }

    /// The last correction's gain, row by row.
    pub fn gain(&self) -> [f64; 4] {
        self.gain
    }

    /// The covariance after the last correction, `[p00, p01, p11]`.
    pub fn covariance(&self) -> Option<[f64; 3]> {
        self.state.map(|(_, p)| p)
    }
}

/// One CAV's sensors.
#[derive(Debug, Clone)]
struct Sensor {
    follower: usize,
    rate_hz: f64,
    sd: [f64; 3],
    /// Update instants are `k / rate_hz`; the next k.
    next_update: u64,
    last_update_s: f64,
    rng: Xoshiro256PlusPlus,
    kalman: Option<CvKalman>,
    /// The filter starts afresh at the first update at or after this time (its target
    /// changed at a lane event: the law sees the new one from then on), s.
    restart_at_s: f64,
}

/// One perceiving CAV, as the caller describes it.
#[derive(Debug, Clone, Copy)]
pub struct Perceiving {
    /// Its slot in the lane.
    pub vehicle: usize,
    /// Its id (its stream's key).
    pub id: usize,
    pub perception: Perception,
    /// How old its predecessor data are, s.
    pub predecessor_delay_s: f64,
}

impl Sensor {
    fn start(p: &Perceiving, offset: usize, seed: u64) -> Self {
        let mut seeder = ChaCha8Rng::seed_from_u64(seed ^ SALT);
        seeder.set_stream(p.id as u64);
        let q = p.perception;
        Sensor {
            follower: p.vehicle - offset,
            rate_hz: q.rate_hz,
            sd: [q.gap_sd_m, q.relative_speed_sd_mps, q.speed_sd_mps],
            next_update: 0,
            last_update_s: 0.0,
            rng: Xoshiro256PlusPlus::from_rng(&mut seeder),
            kalman: match q.filter {
                PerceptionFilter::None => None,
                PerceptionFilter::Kalman { accel_sd_mps2 } => Some(CvKalman::new(
                    accel_sd_mps2,
                    q.gap_sd_m,
                    q.relative_speed_sd_mps,
                )),
            },
            restart_at_s: f64::INFINITY,
        }
    }
}

impl Sensor {
    fn due(&self, t_s: f64, eps_s: f64) -> bool {
        self.next_update as f64 / self.rate_hz <= t_s + eps_s
    }
}

/// Every perceiving CAV of a run.
#[derive(Debug, Clone)]
pub struct Sensors {
    /// Per follower (state order): whether it perceives, and what its law reads.
    perceiving: Vec<bool>,
    seen: Vec<Seen>,
    sensors: Vec<Sensor>,
    offset: usize,
    dt_s: f64,
    steps: u64,
    /// An update falls on the current boundary: the next evaluation measures.
    sample_due: bool,
}

impl Sensors {
    /// `followers` followers, the first being vehicle `offset`; `perceiving` lists
    /// `(vehicle, its sensors)`.
    pub fn new(
        followers: usize,
        offset: usize,
        perceiving: &[(usize, Perception)],
        seed: u64,
        dt_s: f64,
    ) -> Self {
        let keyed: Vec<Perceiving> = perceiving
            .iter()
            .map(|&(vehicle, perception)| Perceiving {
                vehicle,
                id: vehicle,
                perception,
                predecessor_delay_s: 0.0,
            })
            .collect();
        Self::keyed(followers, offset, &keyed, seed, dt_s)
    }

    /// As [`Sensors::new`], each stream keyed by the vehicle's id.
    pub fn keyed(
        followers: usize,
        offset: usize,
        perceiving: &[Perceiving],
        seed: u64,
        dt_s: f64,
    ) -> Self {
        let mut is = vec![false; followers];
        let sensors = perceiving
            .iter()
            .map(|p| {
                is[p.vehicle - offset] = true;
                Sensor::start(p, offset, seed)
            })
            .collect();
        Sensors {
            perceiving: is,
            seen: vec![Seen::default(); followers],
            sensors,
            offset,
            dt_s,
            steps: 0,
            sample_due: true,
        }
    }

    /// As if `steps` steps had been taken (a part created at a lane event).
    pub(crate) fn at_step(mut self, steps: u64) -> Self {
        self.steps = steps;
        self
    }

    /// The sensors after a lane event (`perceiving`: the perceiving CAVs of the new lane, by
    /// slot): a kept sensor keeps its stream, hold and filter (which restarts once the law
    /// sees the new predecessor, if that changed); an entering CAV's sensors, keyed by its
    /// id, measure at the event.
    pub(crate) fn relane(
        &mut self,
        lane: &super::Relane<'_>,
        perceiving: &[Perceiving],
        seed: u64,
    ) {
        let followers = lane.from.len();
        let t = self.steps as f64 * self.dt_s;
        let eps = 1e-9 * self.dt_s;
        let mut old: Vec<Option<Sensor>> = Vec::new();
        for s in self.sensors.drain(..) {
            if old.len() <= s.follower {
                old.resize_with(s.follower + 1, || None);
            }
            let f = s.follower;
            old[f] = Some(s);
        }
        let mut seen = vec![Seen::default(); followers];
        let mut is = vec![false; followers];
        for p in perceiving {
            let k = p.vehicle - self.offset;
            let kept = lane.from[k].and_then(|o| old.get_mut(o).and_then(Option::take));
            let s = match kept {
                Some(mut s) => {
                    seen[k] = self.seen[s.follower];
                    s.follower = k;
                    if lane.new_predecessor[k] {
                        s.restart_at_s = lane.t_s + p.predecessor_delay_s;
                    }
                    s
                }
                None => {
                    let mut s = Sensor::start(p, self.offset, seed);
                    // Its first update at the event: the last instant at or before it.
                    s.next_update = ((t + eps) * s.rate_hz).floor() as u64;
                    s.last_update_s = t;
                    s
                }
            };
            is[k] = true;
            self.sensors.push(s);
        }
        self.seen = seen;
        self.perceiving = is;
        self.sample_due = self.sensors.iter().any(|s| s.due(t, eps));
    }

    pub fn is_empty(&self) -> bool {
        self.sensors.is_empty()
    }

    /// Per follower: whether its law reads [`Sensors::seen`] instead of the true values.
    pub fn perceiving(&self) -> &[bool] {
        &self.perceiving
    }

    /// Per follower, what it reads in this step.
    pub fn seen(&self) -> &[Seen] {
        &self.seen
    }

    /// Whether the current evaluation must measure first (an update falls on this boundary).
    pub fn sample_due(&self) -> bool {
        self.sample_due
    }

    /// The updates due at this boundary, through `truth(vehicle) -> (gap, relative speed,
    /// speed)`, the values the law would read.
    pub fn record(&mut self, mut truth: impl FnMut(usize) -> Seen) {
        if !self.sample_due {
            return;
        }
        self.sample_due = false;
        let t = self.steps as f64 * self.dt_s;
        let eps = 1e-9 * self.dt_s;
        for s in &mut self.sensors {
            if !s.due(t, eps) {
                continue;
            }
            while s.due(t, eps) {
                s.next_update += 1;
            }
            let true_seen = truth(s.follower + self.offset);
            let mut z = [0.0; 3];
            for (z, sd) in z.iter_mut().zip(s.sd) {
                let n: f64 = s.rng.sample(StandardNormal);
                *z = sd * n;
            }
            let measured = [
                true_seen.gap_m + z[0],
                true_seen.dv_mps + z[1],
                true_seen.speed_mps + z[2],
            ];
            if t >= s.restart_at_s - eps {
                s.restart_at_s = f64::INFINITY;
                if let Some(k) = &mut s.kalman {
                    k.restart();
                }
            }
            let (spacing_m, [gap_m, dv_mps]) = match &mut s.kalman {
                Some(k) => {
                    let [g, dv] = k.update(t - s.last_update_s, [measured[0], measured[1]]);
                    (g + (true_seen.spacing_m - true_seen.gap_m), [g, dv])
                }
                // The spacing from its own sum, so that an exact sensor reads its bits.
                None => (true_seen.spacing_m + z[0], [measured[0], measured[1]]),
            };
            s.last_update_s = t;
            self.seen[s.follower] = Seen {
                spacing_m,
                gap_m,
                dv_mps,
                speed_mps: measured[2],
            };
        }
    }

    /// Moves to the next step boundary; whether an update falls on it.
    pub fn advance(&mut self) -> bool {
        self.steps += 1;
        let t = self.steps as f64 * self.dt_s;
        let eps = 1e-9 * self.dt_s;
        self.sample_due = self.sensors.iter().any(|s| s.due(t, eps));
        self.sample_due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(p: Perception, dt_s: f64) -> Sensors {
        Sensors::new(3, 1, &[(2, p)], 7, dt_s)
    }

    #[test]
    fn measurement_noise_has_its_mean_and_variance() {
        // n = 4·10⁵ updates: the sample mean's sd is σ/√n = σ·1.6·10⁻³ and the variance's
        // relative sd √(2/n) = 2.2·10⁻³; the bounds are about five of those.
        let p = Perception {
            rate_hz: 10.0,
            gap_sd_m: 0.3,
            relative_speed_sd_mps: 0.1,
            speed_sd_mps: 0.05,
            filter: PerceptionFilter::None,
        };
        let mut s = one(p, 0.1);
        let truth = Seen {
            spacing_m: 17.0,
            gap_m: 12.0,
            dv_mps: -1.0,
            speed_mps: 20.0,
        };
        let n = 400_000;
        let (mut sum, mut sq) = ([0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            s.record(|_| truth);
            let seen = s.seen()[1];
            let e = [
                seen.gap_m - truth.gap_m,
                seen.dv_mps - truth.dv_mps,
                seen.speed_mps - truth.speed_mps,
            ];
            for k in 0..3 {
                sum[k] += e[k];
                sq[k] += e[k] * e[k];
            }
            s.advance();
        }
        for (k, sd) in [0.3, 0.1, 0.05].into_iter().enumerate() {
            let mean = sum[k] / n as f64;
            let var = sq[k] / n as f64 - mean * mean;
            assert!(
                mean.abs() < 5.0 * sd / (n as f64).sqrt(),
                "{k}: mean {mean}"
            );
            assert!(
                (var / (sd * sd) - 1.0).abs() < 0.011,
                "{k}: variance {var} vs {}",
                sd * sd
            );
        }
    }

    #[test]
    fn the_law_sees_values_change_only_at_update_times() {
        // 4 Hz at dt = 0.1 s: the instants k/4 s fall at the first boundaries at or after
        // them: t = 0, 0.3, 0.5, 0.8, 1.0, … (0.25 → 0.3, 0.75 → 0.8).
        let p = Perception {
            rate_hz: 4.0,
            gap_sd_m: 0.0,
            relative_speed_sd_mps: 0.0,
            speed_sd_mps: 0.0,
            filter: PerceptionFilter::None,
        };
        let mut s = one(p, 0.1);
        let mut changes = Vec::new();
        let mut last = f64::NAN;
        for step in 0..21u32 {
            let t = f64::from(step) * 0.1;
            // The truth moves every step; several evaluations per step see one value.
            for _stage in 0..4 {
                s.record(|_| Seen {
                    spacing_m: t,
                    gap_m: t,
                    dv_mps: 0.0,
                    speed_mps: 0.0,
                });
            }
            let g = s.seen()[1].gap_m;
            if g != last {
                changes.push(step);
                last = g;
            }
            s.advance();
        }
        assert_eq!(changes, vec![0, 3, 5, 8, 10, 13, 15, 18, 20]);
    }

    /// Kalata's (1984) steady state of the α–β filter for a white acceleration held over the
    /// period h (position measured only): tracking index Λ = σ_a h² / σ_g.
    fn kalata(accel_sd: f64, gap_sd: f64, h: f64) -> (f64, f64) {
        let l = accel_sd * h * h / gap_sd;
        let r = (4.0 + l - (8.0 * l + l * l).sqrt()) / 4.0;
        let alpha = 1.0 - r * r;
        let beta = 2.0 * (2.0 - alpha) - 4.0 * (1.0 - alpha).sqrt();
        (alpha, beta)
    }

    #[test]
    fn the_gain_converges_to_kalatas_alpha_beta_steady_state() {
        // Relative speed all but unmeasured (sd 10⁶ m/s): the filter is the α–β tracker, its
        // gain [α, β/h] and covariance [[α, β/h], [β/h, β(α − β/2)/((1 − α)h²)]]·σ_g².
        for (accel_sd, gap_sd, h) in [(0.5, 0.2, 0.1), (2.0, 0.5, 0.05), (0.1, 1.0, 0.1)] {
            let mut k = CvKalman::new(accel_sd, gap_sd, 1e6);
            for _ in 0..20_000 {
                k.update(h, [0.0, 0.0]);
            }
            let (alpha, beta) = kalata(accel_sd, gap_sd, h);
            let g = k.gain();
            assert!((g[0] - alpha).abs() < 1e-6 * alpha, "α {} vs {alpha}", g[0]);
            assert!(
                (g[2] - beta / h).abs() < 1e-6 * beta / h,
                "β/h {} vs {}",
                g[2],
                beta / h
            );
            let p = k.covariance().unwrap();
            let var = gap_sd * gap_sd;
            let want = [
                alpha * var,
                beta / h * var,
                beta * (alpha - beta / 2.0) / ((1.0 - alpha) * h * h) * var,
            ];
            for (got, want) in p.iter().zip(want) {
                assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
            }
        }
    }

    /// Standard normals for the truth's simulation, not the sensors' streams.
    fn normals(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        move || rng.sample(StandardNormal)
    }

    #[test]
    fn the_filters_error_variance_is_its_covariance() {
        // Truth: the filter's own model (a relative acceleration held over each period, sd
        // σ_a) with both components measured. Over 2·10⁵ updates the error variances'
        // relative sd is about √(2/n)·√(1 + 2Σρ²) with correlated errors: a few 10⁻³; the
        // bound is 3 %.
        let (accel_sd, gap_sd, dv_sd, h) = (0.8, 0.3, 0.15, 0.1);
        let mut k = CvKalman::new(accel_sd, gap_sd, dv_sd);
        let mut z = normals(3);
        let (mut g, mut r) = (20.0, 0.0);
        let n = 200_000;
        let (mut e00, mut e11, mut e01) = (0.0, 0.0, 0.0);
        let mut p = [0.0; 3];
        for step in 0..n + 1000 {
            let a = accel_sd * z();
            g += h * r + a * h * h / 2.0;
            r += a * h;
            let est = k.update(h, [g + gap_sd * z(), r + dv_sd * z()]);
            if step >= 1000 {
                let e = [est[0] - g, est[1] - r];
                e00 += e[0] * e[0];
                e11 += e[1] * e[1];
                e01 += e[0] * e[1];
                p = k.covariance().unwrap();
            }
        }
        let nf = n as f64;
        assert!(
            (e00 / nf / p[0] - 1.0).abs() < 0.03,
            "{} vs {}",
            e00 / nf,
            p[0]
        );
        assert!(
            (e11 / nf / p[2] - 1.0).abs() < 0.03,
            "{} vs {}",
            e11 / nf,
            p[2]
        );
        assert!((e01 / nf - p[1]).abs() < 0.03 * (p[0] * p[2]).sqrt());
    }

    #[test]
    fn on_a_constant_relative_speed_the_error_variance_solves_the_lyapunov_equation() {
        // Truth without acceleration: the steady filter's error e_k = (I − K)F e_{k−1} + K v_k
        // has the covariance X = A X Aᵀ + K R Kᵀ, A = (I − K)F, solved here by iteration with
        // the filter's converged gain; the measured variances match it.
        let (accel_sd, gap_sd, dv_sd, h) = (0.5, 0.4, 0.2, 0.05);
        let mut k = CvKalman::new(accel_sd, gap_sd, dv_sd);
        for _ in 0..5000 {
            k.update(h, [0.0, 0.0]);
        }
        let kg = k.gain();
        let a = [
            1.0 - kg[0],
            h * (1.0 - kg[0]) - kg[1],
            -kg[2],
            -h * kg[2] + 1.0 - kg[3],
        ];
        let (rg, rr) = (gap_sd * gap_sd, dv_sd * dv_sd);
        let krk = [
            kg[0] * kg[0] * rg + kg[1] * kg[1] * rr,
            kg[0] * kg[2] * rg + kg[1] * kg[3] * rr,
            kg[2] * kg[2] * rg + kg[3] * kg[3] * rr,
        ];
        let mut x = [0.0f64; 3];
        for _ in 0..100_000 {
            let (x00, x01, x11) = (x[0], x[1], x[2]);
            let ax = [
                a[0] * x00 + a[1] * x01,
                a[0] * x01 + a[1] * x11,
                a[2] * x00 + a[3] * x01,
                a[2] * x01 + a[3] * x11,
            ];
            x = [
                ax[0] * a[0] + ax[1] * a[1] + krk[0],
                ax[0] * a[2] + ax[1] * a[3] + krk[1],
                ax[2] * a[2] + ax[3] * a[3] + krk[2],
            ];
        }
        let mut z = normals(5);
        let (mut g, r) = (15.0, -0.7);
        let n = 200_000;
        let (mut e00, mut e11) = (0.0, 0.0);
        for step in 0..n + 2000 {
            g += h * r;
            let est = k.update(h, [g + gap_sd * z(), r + dv_sd * z()]);
            if step >= 2000 {
                e00 += (est[0] - g).powi(2);
                e11 += (est[1] - r).powi(2);
            }
        }
        let nf = n as f64;
        assert!(
            (e00 / nf / x[0] - 1.0).abs() < 0.03,
            "{} vs {}",
            e00 / nf,
            x[0]
        );
        assert!(
            (e11 / nf / x[2] - 1.0).abs() < 0.03,
            "{} vs {}",
            e11 / nf,
            x[2]
        );
        // Without the truth's acceleration the filter does better than it assumes.
        let p = k.covariance().unwrap();
        assert!(x[0] < p[0] && x[2] < p[2]);
    }

    #[test]
    fn streams_depend_on_the_seed_and_the_vehicle() {
        let p = Perception {
            rate_hz: 10.0,
            gap_sd_m: 1.0,
            relative_speed_sd_mps: 1.0,
            speed_sd_mps: 1.0,
            filter: PerceptionFilter::None,
        };
        let draw = |seed: u64, vehicle: usize| {
            let mut s = Sensors::new(4, 1, &[(vehicle, p)], seed, 0.1);
            s.record(|_| Seen::default());
            s.seen()[vehicle - 1]
        };
        assert_eq!(draw(3, 2), draw(3, 2));
        assert_ne!(draw(3, 2), draw(4, 2));
        assert_ne!(draw(3, 2), draw(3, 3));
    }
}
