//! The open-road leader (vehicle 0): its speed is `v* + Σ perturbations` (or a measured trace
//! plus perturbations), and its position is the *exact* integral of that speed, never a
//! numerical one, so the followers see the leader the scenario describes.

/// One change of the leader's speed (docs/format.md §3 `leader.perturbation`).
#[derive(Debug, Clone, PartialEq)]
pub enum Perturbation {
    /// `A sin(ω (t − start))` for `start ≤ t < end` (0 outside): it starts smoothly at `start`.
    Sine {
        amplitude_mps: f64,
        omega_rad_s: f64,
        start_s: f64,
        end_s: Option<f64>,
    },
    /// Brake at `decel_mps2` for `duration_s` from `start_s`, then accelerate at `recover_mps2`
    /// back to the speed the leader had before (a trapezoidal dip of depth `decel · duration`).
    Brake {
        decel_mps2: f64,
        start_s: f64,
        duration_s: f64,
        recover_mps2: f64,
    },
    /// A jump of `delta_mps` at `start_s`, kept afterwards.
    Step { delta_mps: f64, start_s: f64 },
}

/// A measured speed trace: piecewise-linear speed through `(t, v)` points, held after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    t_s: Vec<f64>,
    v_mps: Vec<f64>,
    /// Distance covered from `t_s[0]` to each point (trapezoids: exact for linear pieces).
    x_m: Vec<f64>,
}

/// Why a trace is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    #[error("a trace needs at least two points")]
    TooShort,
    #[error("trace starts at t = {0} s, after t = 0: the leader's speed at the start is unknown")]
    StartsLate(f64),
    #[error("trace time must increase strictly (point {index}: t = {t_s} s)")]
    NotIncreasing { index: usize, t_s: f64 },
    #[error("trace point {index} is not a finite number")]
    NonFinite { index: usize },
    #[error("trace speed at point {index} is negative ({v_mps} m/s)")]
    NegativeSpeed { index: usize, v_mps: f64 },
    #[error("the distance the trace covers overflows at point {index}: its times or speeds are too large")]
    Overflow { index: usize },
}

impl Trace {
    /// A trace through the points; it must cover t = 0.
    pub fn new(t_s: Vec<f64>, v_mps: Vec<f64>) -> Result<Self, TraceError> {
        if t_s.len() < 2 || t_s.len() != v_mps.len() {
            return Err(TraceError::TooShort);
        }
        for (index, (&t, &v)) in t_s.iter().zip(&v_mps).enumerate() {
            if !(t.is_finite() && v.is_finite()) {
                return Err(TraceError::NonFinite { index });
            }
            if v < 0.0 {
                return Err(TraceError::NegativeSpeed { index, v_mps: v });
            }
            if index > 0 && t <= t_s[index - 1] {
                return Err(TraceError::NotIncreasing { index, t_s: t });
            }
        }
        if t_s[0] > 0.0 {
            return Err(TraceError::StartsLate(t_s[0]));
        }
        let mut x_m = Vec::with_capacity(t_s.len());
        x_m.push(0.0);
        for i in 1..t_s.len() {
            let dx = 0.5 * (v_mps[i] + v_mps[i - 1]) * (t_s[i] - t_s[i - 1]);
            let x = x_m[i - 1] + dx;
            // Finite inputs can still overflow (t from -1e308 to 1e308): the leader's
            // position would be infinite.
            if !x.is_finite() {
                return Err(TraceError::Overflow { index: i });
            }
            x_m.push(x);
        }
        Ok(Trace { t_s, v_mps, x_m })
    }

    /// Distance from the trace's first point, speed and acceleration at `t` (t ≥ first point).
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let last = self.t_s.len() - 1;
        if t >= self.t_s[last] {
            let v = self.v_mps[last];
            return (self.x_m[last] + v * (t - self.t_s[last]), v, 0.0);
        }
        // Index of the segment [t_i, t_{i+1}) holding t.
        let i = self.t_s.partition_point(|&ti| ti <= t).saturating_sub(1);
        let dt = t - self.t_s[i];
        let slope = (self.v_mps[i + 1] - self.v_mps[i]) / (self.t_s[i + 1] - self.t_s[i]);
        let v = self.v_mps[i] + slope * dt;
        (
            self.x_m[i] + self.v_mps[i] * dt + 0.5 * slope * dt * dt,
            v,
            slope,
        )
    }
}

/// The leader's motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Leader {
    /// Equilibrium speed v*: the motion before t = 0, and the base speed without a trace.
    pub v_star_mps: f64,
    pub length_m: f64,
    pub perturbations: Vec<Perturbation>,
    pub trace: Option<Trace>,
}

/// Position relative to `x(0)`, speed and acceleration at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderState {
    pub x_m: f64,
    pub v_mps: f64,
    pub a_mps2: f64,
}

impl Leader {
    /// The leader at time `t_s`; before t = 0 it is in equilibrium motion (the history).
    pub fn state(&self, t_s: f64) -> LeaderState {
        if t_s < 0.0 {
            return LeaderState {
                x_m: self.v_star_mps * t_s,
                v_mps: self.v_star_mps,
                a_mps2: 0.0,
            };
        }
        let (mut x, mut v, mut a) = match &self.trace {
            Some(trace) => {
                let (x0, _, _) = trace.at(0.0);
                let (x, v, a) = trace.at(t_s);
                (x - x0, v, a)
            }
            None => (self.v_star_mps * t_s, self.v_star_mps, 0.0),
        };
        for p in &self.perturbations {
            let (dx, dv, da) = p.delta(t_s);
            x += dx;
            v += dv;
            a += da;
        }
        LeaderState {
            x_m: x,
            v_mps: v,
            a_mps2: a,
        }
    }

    /// The single sine perturbation's frequency, if the leader has exactly one sine (the
    /// frequency at which wave amplification is measured, docs/format.md §5).
    pub fn sine(&self) -> Option<(f64, f64, f64, Option<f64>)> {
        let mut sines = self.perturbations.iter().filter_map(|p| match *p {
            Perturbation::Sine {
                amplitude_mps,
                omega_rad_s,
                start_s,
                end_s,
            } => Some((amplitude_mps, omega_rad_s, start_s, end_s)),
            _ => None,
        });
        match (sines.next(), sines.next()) {
            (Some(s), None) => Some(s),
            _ => None,
        }
    }

    /// Earliest time any perturbation starts (where "after the disturbance" begins).
    pub fn first_start_s(&self) -> Option<f64> {
        self.perturbations
            .iter()
            .map(Perturbation::start_s)
            .fold(None, |m, s| Some(m.map_or(s, |m: f64| m.min(s))))
    }
}

impl Perturbation {
    /// When it begins.
    pub fn start_s(&self) -> f64 {
        match *self {
            Perturbation::Sine { start_s, .. }
            | Perturbation::Brake { start_s, .. }
            | Perturbation::Step { start_s, .. } => start_s,
        }
    }

    /// Added distance since t = 0, added speed and added acceleration at `t ≥ 0`.
    fn delta(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Perturbation::Sine {
                amplitude_mps: amp,
                omega_rad_s: w,
                start_s,
                end_s,
            } => {
                if t < start_s {
                    return (0.0, 0.0, 0.0);
                }
                let end = end_s.unwrap_or(f64::INFINITY);
                let tau = t.min(end) - start_s;
                let dx = amp / w * (1.0 - (w * tau).cos());
                if t >= end {
                    (dx, 0.0, 0.0)
                } else {
                    let (s, c) = (w * tau).sin_cos();
                    (dx, amp * s, amp * w * c)
                }
            }
            Perturbation::Brake {
                decel_mps2: d,
                start_s,
                duration_s,
                recover_mps2: r,
            } => {
                if t < start_s {
                    return (0.0, 0.0, 0.0);
                }
                let depth = d * duration_s;
                let t1 = start_s + duration_s;
                let t2 = t1 + depth / r;
                if t < t1 {
                    let s = t - start_s;
                    (-0.5 * d * s * s, -d * s, -d)
                } else {
                    let x1 = -0.5 * depth * duration_s;
                    if t < t2 {
                        let s = t - t1;
                        (x1 - depth * s + 0.5 * r * s * s, -depth + r * s, r)
                    } else {
                        // Area of the recovery triangle: depth² / (2r).
                        (x1 - 0.5 * depth * depth / r, 0.0, 0.0)
                    }
                }
            }
            Perturbation::Step { delta_mps, start_s } => {
                if t < start_s {
                    (0.0, 0.0, 0.0)
                } else {
                    (delta_mps * (t - start_s), delta_mps, 0.0)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leader(p: Vec<Perturbation>) -> Leader {
        Leader {
            v_star_mps: 20.0,
            length_m: 5.0,
            perturbations: p,
            trace: None,
        }
    }

    /// The position must be the integral of the speed: check against a fine trapezoid sum.
    fn check_integral(l: &Leader, t_end: f64) {
        let n = 200_000;
        let h = t_end / n as f64;
        let mut x = 0.0;
        for k in 0..n {
            let (a, b) = (
                l.state(k as f64 * h).v_mps,
                l.state((k + 1) as f64 * h).v_mps,
            );
            x += 0.5 * (a + b) * h;
        }
        let exact = l.state(t_end).x_m;
        assert!(
            (x - exact).abs() < 1e-6,
            "quadrature {x} vs closed form {exact}"
        );
    }

    #[test]
    fn positions_integrate_speeds() {
        // Ends after two whole periods, where its speed is back to 0 (a trapezoid sum would
        // smear a jump over one cell).
        let sine = Perturbation::Sine {
            amplitude_mps: 1.0,
            omega_rad_s: 0.5,
            start_s: 5.0,
            end_s: Some(5.0 + 2.0 * std::f64::consts::TAU / 0.5),
        };
        let brake = Perturbation::Brake {
            decel_mps2: 3.0,
            start_s: 10.0,
            duration_s: 2.0,
            recover_mps2: 1.0,
        };
        let step = Perturbation::Step {
            delta_mps: -2.0,
            start_s: 30.0,
        };
        check_integral(&leader(vec![sine.clone()]), 60.0);
        check_integral(&leader(vec![brake.clone()]), 60.0);
        check_integral(&leader(vec![sine, brake]), 60.0);
        // A step jumps, which a trapezoid sum smears over one cell: check it in closed form.
        let l = leader(vec![step]);
        assert_eq!(l.state(40.0).x_m, 800.0 - 2.0 * 10.0);
    }

    #[test]
    fn brake_is_a_trapezoid() {
        // 3 m/s² for 2 s: 6 m/s down at t = 12, back up at 1 m/s² by t = 18.
        let l = leader(vec![Perturbation::Brake {
            decel_mps2: 3.0,
            start_s: 10.0,
            duration_s: 2.0,
            recover_mps2: 1.0,
        }]);
        assert_eq!(l.state(12.0).v_mps, 14.0);
        assert_eq!(l.state(15.0).v_mps, 17.0);
        assert_eq!(l.state(18.0).v_mps, 20.0);
        assert_eq!(l.state(19.0).v_mps, 20.0);
        // Lost distance: 0.5·6·2 + 0.5·6·6 = 24 m.
        assert!((l.state(30.0).x_m - (600.0 - 24.0)).abs() < 1e-12);
    }

    #[test]
    fn trace_is_piecewise_linear_and_exactly_integrated() {
        let trace = Trace::new(vec![-1.0, 0.0, 10.0, 20.0], vec![20.0, 20.0, 10.0, 10.0]).unwrap();
        let l = Leader {
            trace: Some(trace),
            ..leader(vec![])
        };
        assert_eq!(l.state(5.0).v_mps, 15.0);
        assert_eq!(l.state(5.0).a_mps2, -1.0);
        // 0..10 s: average 15 m/s → 150 m; then 10 m/s.
        assert!((l.state(10.0).x_m - 150.0).abs() < 1e-12);
        assert!((l.state(25.0).x_m - 300.0).abs() < 1e-12);
        check_integral(&l, 25.0);
        assert_eq!(
            Trace::new(vec![1.0, 2.0], vec![1.0, 1.0]),
            Err(TraceError::StartsLate(1.0))
        );
        assert!(matches!(
            Trace::new(vec![0.0, 0.0], vec![1.0, 1.0]),
            Err(TraceError::NotIncreasing { index: 1, .. })
        ));
    }

    #[test]
    fn history_is_equilibrium_motion() {
        let l = leader(vec![Perturbation::Step {
            delta_mps: 1.0,
            start_s: 0.0,
        }]);
        assert_eq!(
            l.state(-2.0),
            LeaderState {
                x_m: -40.0,
                v_mps: 20.0,
                a_mps2: 0.0
            }
        );
    }
}
