//! stopgo-model: the car-following models of stopgo (docs/model.md §1–4) — the optimal-velocity
//! function, human driver models with perception–reaction delay, CAV controllers, their
//! parameters and how they are sampled, equilibria (also on a ring) and the linearisation of
//! every model into the gains (k1, k2, k3, λ2, τ, ka) that the frequency-domain analysis uses.
//! It knows nothing of files or of the integrator.
//!
//! A model is a small function of what the vehicle sees ([`Observation`], already delayed by
//! the runner as [`InputDelays`] says) on a `Copy` per-vehicle parameter struct, behind one
//! trait, [`CarFollowing`]: the acceleration, the input delays, the equilibrium spacing and the
//! linearisation ([`SplitDelayGains`]) are required; whether it reads the predecessor's
//! acceleration, how many vehicles ahead it reads, its steady states and a vectorised form of
//! the acceleration have defaults. One file per model:
//!
//! | kind | model | file | source |
//! |---|---|---|---|
//! | HDV | `ovm` | [`hdv::ovm`] | Bando et al. 1995, 1998 (paper eq. 8) |
//! | HDV | `fvdm` | [`hdv::fvdm`] | Jiang, Wu & Zhu 2001 (paper eq. 9) |
//! | HDV | `idm` | [`hdv::idm`] | Treiber, Hennecke & Helbing 2000 (SUMO's form) |
//! | HDV | `linear` | [`hdv::linear`] | the paper's eq. 14 |
//! | CAV | `linear` | [`cav::linear`] | the paper's eq. 17/18 (−k2, decision C1) |
//! | CAV | `acc` | [`cav::acc`] | the paper's eq. 1–3 |
//! | CAV | `cacc` | [`cav::cacc`] | the paper's eq. 4 |
//! | CAV | `cacc_multi` | [`cav::cacc_multi`] | the paper's eq. 5 |
//!
//! Each kind lists its models once; the list makes the per-vehicle enums [`HdvModel`] and
//! [`CavController`] (`Copy`, each method forwarding to the variant's [`CarFollowing`] impl),
//! the scenario enums [`HdvModelSpec`] and [`CavControllerSpec`] (serde, tagged by `"type"`)
//! and the runs [`HdvRun`] and [`CavRun`] (consecutive vehicles of one model in one `Vec`,
//! which a hot loop visits with a [`RunVisitor`] compiled once per model, with no dispatch per
//! vehicle).
//!
//! Also: [`OptimalVelocity`] (V, V', V'', V⁻¹; eq. 41 by default), [`AccelBounds`] (eq. 2),
//! [`ParamSpec`]/[`TauSpec`] (parameter values of docs/format.md §3), [`sampling`] (the
//! deterministic population recipe), [`ring_equilibrium`] (Σ h_i*(v) = L), [`LinearGains`] and
//! [`SplitDelayGains`] (linearisations). Each model file states its equation, units, source,
//! which inputs are delayed, its equilibria, its linearisation and its sampling order.
//!
//! ```
//! use stopgo_model::{
//!     population_rng, CarFollowing, FvdmSpec, HdvModelSpec, ModelSpec, Observation,
//!     OptimalVelocity, ParamSpec, SampleContext, TauSpec,
//! };
//!
//! // The paper's mean driver: α = 0.04, β = 0.185, τ = 1/(25 α) = 1 s, h* = 30.125 m at 45 mph.
//! let spec = FvdmSpec {
//!     alpha_per_s: ParamSpec::Number(0.04),
//!     beta_per_s: ParamSpec::Number(0.185),
//!     tau_s: TauSpec::COverAlpha { c_over_alpha: 0.04 },
//!     spacing_m: Some(ParamSpec::Number(30.125)),
//! };
//! let ctx = SampleContext {
//!     ov: OptimalVelocity::default(),
//!     v_star_mps: 20.1168,
//!     length_m: 5.0,
//!     first_leader_length_m: 5.0,
//! };
//! let drivers = spec.sample(1, &mut population_rng(0), &ctx)?;
//! let d = drivers[0];
//! assert!((d.tau_s - 1.0).abs() < 1e-12);
//! assert_eq!(d.input_delays().own_s, d.input_delays().predecessor_s); // τ on every input
//!
//! // In equilibrium the driver neither accelerates nor brakes (decision A1's shift).
//! let seen = Observation::new(30.125, 5.0, 20.1168, 0.0, 0.0);
//! assert!(d.accel_mps2(&ctx.ov, seen).abs() < 1e-12);
//! assert!((d.equilibrium_spacing_m(&ctx.ov, 20.1168)? - 30.125).abs() < 1e-9);
//!
//! // Linearised (decision B1): k1 = α V'(h*), k2 = α, k3 = β, λ2 = 0, τ on every input.
//! let g = d.linearise(&ctx.ov, 20.1168)?.single_delay()?;
//! assert!((g.k1 - 0.04 * ctx.ov.dv_dh(30.125)).abs() < 1e-12);
//!
//! // The same driver from the scenario's form, through the enums the list makes.
//! let json = r#"{"type": "fvdm", "alpha_per_s": 0.04, "beta_per_s": 0.185,
//!                "tau_s": {"c_over_alpha": 0.04}, "spacing_m": 30.125}"#;
//! let spec: HdvModelSpec = serde_json::from_str(json)?;
//! let m = spec.sample(1, &mut population_rng(0), &ctx)?[0];
//! assert_eq!((m.name(), m.tau_s()), ("fvdm", 1.0));
//! assert_eq!(m.accel_mps2(&ctx.ov, seen), d.accel_mps2(&ctx.ov, seen));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Adding a model
//!
//! Copy the file of the closest model — `hdv/fvdm.rs` for a human driver, `cav/linear.rs` for a
//! controller — and rewrite its doc (equation, units, source, delayed inputs, equilibria,
//! linearisation, sampling order), its parameter struct with its `impl CarFollowing` and its
//! scenario struct with its `impl ModelSpec`. Then add one line to the list at the end of
//! `hdv/mod.rs` (or `cav/mod.rs`), e.g. `Gipps("gipps", gipps, GippsParams, GippsSpec),`: the
//! enums' variant, the scenario's `"type"`, the file, the two types. The line declares the
//! module and re-exports the types; the enums, the scenario format and its schema, the
//! platoon's loops (stopgo-sim) and the analysis take the model from there, and the test of
//! every model's linearisation (`tests/linearisation.rs`) fails until it has a case for the
//! new one.

pub mod accel_bounds;
pub mod car_following;
pub mod cav;
pub mod decimal;
pub mod equilibrium;
pub mod error;
pub mod hdv;
pub mod linear_gains;
pub mod observation;
pub mod ov;
pub mod param_spec;
pub mod road;
pub mod root_finding;
pub mod sampling;
pub mod split_delay_gains;

pub use accel_bounds::AccelBounds;
pub use car_following::{CarFollowing, ModelSpec, RunVisitor};
pub use cav::models::*;
pub use equilibrium::{ring_equilibrium, RingEquilibrium, SpacingCurve, SteadyStates};
pub use error::{Location, ModelError, ParamError, ParamProblem, RingError};
pub use hdv::models::*;
pub use linear_gains::LinearGains;
pub use observation::{InputDelays, Observation};
pub use ov::OptimalVelocity;
pub use param_spec::{LognormalSpec, NormalSpec, ParamSpec, Rule, TauSpec, UniformSpec};
pub use rand_chacha::ChaCha8Rng;
pub use road::{ring_predecessor, Road};
pub use sampling::{population_rng, SampleContext};
pub use split_delay_gains::SplitDelayGains;
