//! The explicit Runge–Kutta methods the integrator offers.

/// Fixed-step explicit method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Forward Euler: one right-hand-side evaluation per step, order 1.
    Euler,
    /// Heun's method (explicit trapezoid, RK2): two evaluations, order 2.
    Heun,
    /// Classical Runge–Kutta: four evaluations, order 4.
    Rk4,
}

impl Method {
    /// Right-hand-side evaluations per step (without the extra one that a lag shorter than
    /// the step costs, see [`Integrator`](crate::Integrator)).
    pub fn stages(self) -> usize {
        match self {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
        }
    }

    /// Order of accuracy on smooth problems.
    pub fn order(self) -> u32 {
        match self {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
        }
    }

    /// The distinct stage times as fractions of the step (each gets its own lag weights).
    pub(crate) fn stage_fractions(self) -> &'static [f64] {
        match self {
            Method::Euler => &[0.0],
            Method::Heun => &[0.0, 1.0],
            Method::Rk4 => &[0.0, 0.5, 1.0],
        }
    }
}
