//! stopgo-dde: a fixed-step integrator for delay-differential systems whose components read
//! *their own past and a few other components' past* at constant delays — car-following, where
//! driver *i* reacts to its own and its leader's state τ_i ago. It knows nothing of traffic.
//!
//! - Methods: explicit Euler, Heun (RK2), classical RK4 ([`Method`]).
//! - History: a ring of grid points holding every component's value and derivative, sized from
//!   the longest delay (memory O(components × τmax/dt)); delayed values come from the cubic
//!   Hermite interpolant between grid points ([`HermiteWeights`]), whose weights are computed
//!   once per delay because the delays are constant.
//! - Delays need not be multiples of dt. τ = 0 reads the current stage state; 0 < τ < dt puts
//!   the delayed time inside the step: the last interval's cubic is extrapolated and the first
//!   stage is evaluated twice (see [`Integrator`]).
//! - Before t0 the solution is given by a function ([`InitialHistory`]); its left derivative at
//!   t0 is kept apart from the right-hand side's, so the kink at t0 costs no accuracy.
//! - [`Integrator::step`] reports what happened ([`StepOutcome`]: advanced, an event of the
//!   system, a non-finite state); [`Integrator::stats`] counts steps and evaluations.
//! - Reuse: every evaluation carries the exact time of its stage ([`Past::stage_key`]); RK4's
//!   middle stages share one, and so do a step's last stage and the next step's first. A lag
//!   that reads only stored data there ([`Past::settled`]) gives the same bits at both, so a
//!   system can keep what it computed from it (the traffic platoon halves its work that way).
//! - Many lags in one loop: [`Past::rows`] hands a range of lags out as a flat table
//!   ([`LagRows`]), whose [`LagRows::gather4`] reads four neighbouring components per lag with
//!   256-bit vectors where the CPU has AVX, bit for bit what the views give.
//! - Large systems (2^15 components and more) have their element-wise passes split between
//!   rayon's threads; the result does not depend on the number of threads.
//!
//! Measured orders (tests in `tests/`): RK4 is 4th order where delays sit on the grid and
//! on smooth solutions; where a delay is off the grid the solution's kinks (breaking points at
//! t0 + kτ) fall inside steps and the global order drops to 2.
//!
//! # Example: y'(t) = −y(t − 1), y = 1 for t ≤ 0
//!
//! ```
//! use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past, StepOutcome};
//!
//! struct NegDelay;
//! impl DelaySystem for NegDelay {
//!     type Event = ();
//!     fn dim(&self) -> usize { 1 }
//!     fn delays_s(&self) -> &[f64] { &[1.0] }
//!     fn rhs(&mut self, _t: f64, _y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
//!         dy[0] = -past.lag(0).value(0);
//!     }
//! }
//!
//! let history = FnHistory(|_t: f64, y: &mut [f64], dy: &mut [f64]| { y[0] = 1.0; dy[0] = 0.0; });
//! let config = Config { method: Method::Rk4, dt_s: 0.1, t0_s: 0.0 };
//! let mut system = NegDelay;
//! let mut integrator = Integrator::new(&system, &history, config)?;
//! for _ in 0..20 {
//!     assert!(matches!(integrator.step(&mut system), StepOutcome::Advanced { .. }));
//! }
//! // Exact: y(2) = −1/2.
//! assert!((integrator.state()[0] + 0.5).abs() < 1e-6);
//! assert_eq!(integrator.stats().rhs_evals, 80);
//! # Ok::<(), stopgo_dde::DdeError>(())
//! ```

mod error;
mod hermite;
mod history;
mod integrator;
mod lag_rows;
mod method;
mod remap;
mod system;

pub use error::DdeError;
pub use hermite::HermiteWeights;
pub use history::{LagView, Past, StageKey};
pub use integrator::{history_bytes, Config, Integrator, Stats, StepOutcome};
pub use lag_rows::{GatherOptions, LagRows};
pub use method::Method;
pub use remap::Source;
pub use system::{DelaySystem, FnHistory, InitialHistory};
