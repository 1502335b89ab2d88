//! The follower simulated from its measured initial gap and speed, driven by its measured
//! leader, through stopgo's integrator (stopgo-dde) and the model's own
//! [`CarFollowing::accel_mps2`].
//!
//! The leader is an input, not a state: between samples its speed is linear and its position
//! the integral of that speed, corrected by a constant per interval so that it passes through
//! every measured position (a measured speed and a measured position never integrate to each
//! other exactly). Before the first sample both continue at the first speed. The follower's
//! own delayed state comes from the integrator's history interpolant, so a delay off the time
//! grid is read as it is.

use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past, StepOutcome};
use stopgo_model::{CarFollowing, Observation, OptimalVelocity};

use crate::model_params::Driver;
use crate::record::FollowerRecord;

/// The measured leader as a function of time.
#[derive(Debug, Clone, Copy)]
pub struct LeaderTrack<'a> {
    t0_s: f64,
    dt_s: f64,
    x_m: &'a [f64],
    v_mps: &'a [f64],
}

impl<'a> LeaderTrack<'a> {
    /// The leader of `record`.
    pub fn new(record: &'a FollowerRecord) -> Self {
        Self {
            t0_s: record.t0_s,
            dt_s: record.dt_s,
            x_m: &record.leader_x_m,
            v_mps: &record.leader_v_mps,
        }
    }

    /// Position, speed and acceleration at `t_s`, m, m/s, m/s².
    #[inline]
    pub fn at(&self, t_s: f64) -> (f64, f64, f64) {
        let n = self.x_m.len();
        let u = (t_s - self.t0_s) / self.dt_s;
        if u <= 0.0 || n < 2 {
            let v = self.v_mps[0];
            return (self.x_m[0] + v * (t_s - self.t0_s), v, 0.0);
        }
        let k = (u as usize).min(n - 2);
        let theta = t_s - (self.t0_s + k as f64 * self.dt_s);
        let (v0, v1) = (self.v_mps[k], self.v_mps[k + 1]);
        let slope = (v1 - v0) / self.dt_s;
        let correction = (self.x_m[k + 1] - self.x_m[k]) / self.dt_s - 0.5 * (v0 + v1);
        let x = self.x_m[k] + (v0 + correction) * theta + 0.5 * slope * theta * theta;
        (x, v0 + slope * theta, slope)
    }
}

/// The follower's system: state `[x, v]`, one lag (its own inputs' age).
struct FollowerSystem<'a, M> {
    model: M,
    ov: OptimalVelocity,
    leader: LeaderTrack<'a>,
    leader_length_m: f64,
    delays_s: [f64; 1],
    leader_delay_s: f64,
}

impl<M: CarFollowing> DelaySystem for FollowerSystem<'_, M> {
    type Event = ();

    fn dim(&self) -> usize {
        2
    }

    fn delays_s(&self) -> &[f64] {
        &self.delays_s
    }

    #[inline]
    fn rhs(&mut self, t_s: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let [x, v] = past.lag(0).values::<2>(0);
        let (xl, vl, al) = self.leader.at(t_s - self.leader_delay_s);
        let obs = Observation::new(xl - x, self.leader_length_m, v, vl - v, al);
        let a = self.model.accel_mps2(&self.ov, obs);
        dy[0] = y[1];
        // At standstill a vehicle does not reverse (as the simulation core treats it).
        dy[1] = if y[1] <= 0.0 { a.max(0.0) } else { a };
    }
}

/// How a simulation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimEnd {
    /// Every sample was simulated.
    Complete,
    /// The follower hit its leader (gap ≤ 0) or its state stopped being finite at sample `k`.
    Failed { sample: usize },
}

/// Simulates the follower of `record` driven by `driver`, `substeps` integration steps per
/// sample, calling `sample(k, spacing_m, speed_mps)` at every sample k (k = 0 is the measured
/// start). Stops early when `sample` returns false.
pub fn simulate(
    driver: &Driver,
    record: &FollowerRecord,
    substeps: usize,
    sample: &mut dyn FnMut(usize, f64, f64) -> bool,
) -> SimEnd {
    match *driver {
        Driver::Idm(p) => run(p, OptimalVelocity::default(), record, substeps, sample),
        Driver::Fvdm(p, ov) => run(p, ov, record, substeps, sample),
        Driver::Ovm(p, ov) => run(p, ov, record, substeps, sample),
        Driver::Linear(p) => run(p, OptimalVelocity::default(), record, substeps, sample),
        Driver::CavLinear(p) => run(p, OptimalVelocity::default(), record, substeps, sample),
    }
}

fn run<M: CarFollowing>(
    model: M,
    ov: OptimalVelocity,
    record: &FollowerRecord,
    substeps: usize,
    sample: &mut dyn FnMut(usize, f64, f64) -> bool,
) -> SimEnd {
    let substeps = substeps.max(1);
    let delays = model.input_delays();
    let leader = LeaderTrack::new(record);
    let mut system = FollowerSystem {
        model,
        ov,
        leader,
        leader_length_m: record.leader_length_m,
        delays_s: [delays.own_s],
        leader_delay_s: delays.predecessor_s,
    };
    let (t0, x0, v0) = (
        record.t0_s,
        record.leader_x_m[0] - record.spacing_m[0],
        record.speed_mps[0],
    );
    // Before the record the follower keeps its first speed.
    let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = x0 + v0 * (t - t0);
        y[1] = v0;
        dy[0] = v0;
        dy[1] = 0.0;
    });
    let config = Config {
        method: Method::Rk4,
        dt_s: record.dt_s / substeps as f64,
        t0_s: t0,
    };
    let Ok(mut integrator) = Integrator::new(&system, &history, config) else {
        return SimEnd::Failed { sample: 0 };
    };
    if !sample(0, record.spacing_m[0], v0) {
        return SimEnd::Complete;
    }
    for k in 1..record.len() {
        for _ in 0..substeps {
            if let StepOutcome::NonFinite { .. } = integrator.step(&mut system) {
                return SimEnd::Failed { sample: k };
            }
        }
        let y = integrator.state();
        let spacing = record.leader_x_m[k] - y[0];
        if spacing - record.leader_length_m <= 0.0 {
            return SimEnd::Failed { sample: k };
        }
        if !sample(k, spacing, y[1]) {
            return SimEnd::Complete;
        }
    }
    SimEnd::Complete
}

/// The simulated spacing and speed at every sample, or `None` after a collision.
pub fn simulated_track(
    driver: &Driver,
    record: &FollowerRecord,
    substeps: usize,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut spacing = Vec::with_capacity(record.len());
    let mut speed = Vec::with_capacity(record.len());
    let end = simulate(driver, record, substeps, &mut |_, s, v| {
        spacing.push(s);
        speed.push(v);
        true
    });
    (end == SimEnd::Complete).then_some((spacing, speed))
}
