//! stopgo-model: the car-following models of stopgo (MODEL.md §1–4) — the optimal-velocity
//! function, human driver models with perception–reaction delay, CAV controllers, their
//! parameters and how they are sampled, equilibria (also on a ring) and the linearisation of
//! every model into the gains (k1, k2, k3, λ2, τ, ka) that the frequency-domain analysis uses.
//! It knows nothing of files or of the integrator.
//!
//! A model is a small function of what the vehicle sees ([`Observation`], already delayed by
//! the runner as [`InputDelays`] says), on a `Copy` per-vehicle parameter struct:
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
//! Also: [`OptimalVelocity`] (V, V', V'', V⁻¹; eq. 41 by default), [`AccelBounds`] (eq. 2),
//! [`ParamSpec`]/[`TauSpec`] (parameter values of SPEC §3), [`sampling`] (the deterministic
//! population recipe), [`ring_equilibrium`] (Σ h_i*(v) = L), [`LinearGains`] and
//! [`SplitDelayGains`] (linearisations). Each model file states its equation, units, source,
//! which inputs are delayed, its equilibria, its linearisation and its sampling order.
//!
//! ```
//! use stopgo_model::{
//!     population_rng, FvdmSpec, Observation, OptimalVelocity, ParamSpec, SampleContext, TauSpec,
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
//!
//! // In equilibrium the driver neither accelerates nor brakes (decision A1's shift).
//! let seen = Observation::new(30.125, 5.0, 20.1168, 0.0, 0.0);
//! assert!(d.accel_mps2(&ctx.ov, seen).abs() < 1e-12);
//!
//! // Linearised (decision B1): k1 = α V'(h*), k2 = α, k3 = β, λ2 = 0.
//! let g = d.linearise(&ctx.ov, 20.1168)?;
//! assert!((g.k1 - 0.04 * ctx.ov.dv_dh(30.125)).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod accel_bounds;
pub mod cav;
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
pub use cav::{
    AccParams, AccSpec, CaccMultiParams, CaccMultiSpec, CaccParams, CaccSpec, CavController,
    CavControllerSpec, LinearCavParams, LinearCavSpec,
};
pub use equilibrium::{ring_equilibrium, RingEquilibrium, SpacingCurve, SteadyStates};
pub use error::{Location, ModelError, ParamError, ParamProblem, RingError};
pub use hdv::{
    FvdmParams, FvdmSpec, HdvModel, HdvModelSpec, IdmParams, IdmSpec, LinearHdvParams,
    LinearHdvSpec, OvmParams, OvmSpec,
};
pub use linear_gains::LinearGains;
pub use observation::{InputDelays, Observation};
pub use ov::OptimalVelocity;
pub use param_spec::{LognormalSpec, NormalSpec, ParamSpec, Rule, TauSpec, UniformSpec};
pub use rand_chacha::ChaCha8Rng;
pub use road::{ring_predecessor, Road};
pub use sampling::{population_rng, SampleContext};
pub use split_delay_gains::SplitDelayGains;
