//! stopgo-sim: the simulation core — the vehicles of a run ([`population`]), the leader's
//! prescribed motion ([`leader`]), the platoon as a delay-differential system ([`platoon`]),
//! what stands between a vehicle's law and what it does ([`imperfections`]: the drivers'
//! noise, the CACCs' V2V links, the CAVs' sensors), cut-ins and cut-outs ([`lane_event`]),
//! the loop that integrates it step by step ([`simulation`]), and the
//! [`observer::Observer`] trait through which the loop tells the world what happens. The run's [`summary`] is one such observer;
//! [`background::Background`] runs any observer on a thread of its own.
//!
//! It knows nothing of scenario files, MCAP, CSV, progress bars or the command line: the
//! scenario crate builds a [`Population`] from a file, and sinks implement [`Observer`] from
//! crates that depend on this one.
//!
//! # Example: two delayed FVDM drivers on a ring, built by hand
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use stopgo_dde::Method;
//! use stopgo_model::{FvdmParams, HdvModel, OptimalVelocity};
//! use stopgo_sim::{Driver, OnCollision, Population, RunSettings, Simulation, Vehicle, VehicleKind};
//!
//! let ov = OptimalVelocity::default();
//! let driver = Driver::Hdv(HdvModel::Fvdm(FvdmParams {
//!     alpha_per_s: 0.5, beta_per_s: 0.2, tau_s: 0.3, shift_mps: 0.0,
//! }));
//! let vehicle = Vehicle {
//!     kind: VehicleKind::Hdv, length_m: 5.0, driver,
//!     accel_min_mps2: f64::NEG_INFINITY, accel_max_mps2: f64::INFINITY, group: Some(0),
//!     actuator_lag_s: 0.0, noise: None, v2v: None, perception: None,
//! };
//! let population = Population {
//!     vehicles: vec![vehicle; 2],
//!     ov,
//!     v_star_mps: ov.v(30.0),
//!     ring_length_m: Some(60.0),
//!     spacings_m: vec![30.0, 30.0],
//!     x0_m: vec![0.0, -30.0],
//! };
//! let settings = RunSettings {
//!     method: Method::Rk4, dt_s: 0.1, steps: 100, record_every: 1,
//!     on_collision: OnCollision::Stop, scenario_name: "two".into(), seed: 0,
//! };
//! let mut sim = Simulation::new(&population, None, Vec::new(), settings)?;
//! let end = sim.run(&mut [], &AtomicBool::new(false))?;
//! assert_eq!(end.steps, 100);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod background;
pub mod imperfections;
pub mod lane_event;
pub mod leader;
pub mod observer;
pub mod platoon;
pub mod population;
pub mod simulation;
pub mod summary;

/// The imperfections' modules under their former names.
pub use imperfections::{noise as driver_noise, perception, v2v};

pub use imperfections::noise::{DriverNoise, OuNoise};
pub use imperfections::perception::{Perception, PerceptionFilter};
pub use imperfections::v2v::{LossModel, V2vLink};
pub use imperfections::Imperfections;
pub use lane_event::{LaneChange, LaneEvent, LaneEventError};
pub use leader::{Leader, Perturbation, Trace};
pub use observer::{Cadence, Observer, ObserverError, VehicleKind};
pub use platoon::Override;
pub use population::{Driver, Population, Vehicle};
pub use simulation::{OnCollision, RunError, RunSettings, Simulation, StepEvent, StepReport};
pub use summary::{Summary, SummaryObserver, SummarySetup};
