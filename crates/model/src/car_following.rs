//! The interface every car-following model implements, and the list that turns the models of
//! one vehicle kind into that kind's enums.
//!
//! A model is a `Copy` struct of one vehicle's parameters with an `impl` [`CarFollowing`]: the
//! acceleration as a function of what the vehicle sees, how old each input is, the equilibrium
//! spacing and the gains about it. Four methods are required; the rest have defaults that
//! hold for most models. Its scenario form implements [`ModelSpec`] (its fields and how they
//! are drawn). Each kind lists its models once, one line each, at the end of `hdv/mod.rs` and
//! `cav/mod.rs`; the `models!` macro of this file turns the list into the models' module
//! declarations and re-exports, and into
//!
//! - the per-vehicle enum ([`crate::HdvModel`], [`crate::CavController`]), `Copy`, with one
//!   method per [`CarFollowing`] method that forwards to the variant's impl;
//! - the scenario enum ([`crate::HdvModelSpec`], [`crate::CavControllerSpec`]), tagged by
//!   `"type"` with each model's name;
//! - the run ([`crate::HdvRun`], [`crate::CavRun`]): the parameters of consecutive vehicles of
//!   one model in one `Vec`, which a hot loop visits with a [`RunVisitor`] — the loop is
//!   compiled once per model type and dispatches once per run, not per vehicle.

use rand_chacha::ChaCha8Rng;

use crate::equilibrium::{SpacingCurve, SteadyStates};
use crate::error::{ModelError, ParamError};
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::sampling::SampleContext;
use crate::split_delay_gains::SplitDelayGains;

/// One vehicle's car-following model: its acceleration from what it sees, and what follows
/// from that (equilibria, linearisation).
///
/// `ov` is the scenario's optimal-velocity function V (docs/model.md §1), shared by every vehicle;
/// the OV models read it, the others ignore it.
pub trait CarFollowing: Copy + Send + Sync + 'static {
    /// Whether [`CarFollowing::accel_mps2`] reads the predecessor's acceleration
    /// ([`Observation::leader_accel_mps2`], CACC's feed-forward); the runner supplies it only
    /// then. Without communication delay that is the acceleration the predecessor gets in the
    /// same evaluation, so such vehicles are evaluated one after the other.
    const READS_LEADER_ACCEL: bool = false;

    /// Whether the law reads what only a V2V link delivers (the predecessor's acceleration,
    /// speeds beyond the predecessor): the vehicles a scenario may give a `v2v` link. Default:
    /// those that read the predecessor's acceleration.
    const RECEIVES_V2V: bool = Self::READS_LEADER_ACCEL;

    /// Acceleration, m/s², from what the vehicle sees: `obs` is already as old as
    /// [`CarFollowing::input_delays`] says.
    fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64;

    /// How old the inputs are: a human driver's reaction time τ on all of them, a CAV's own
    /// sensors current and its predecessor's data `comm_delay_s` old.
    fn input_delays(&self) -> InputDelays;

    /// The spacing (front to front, as it is, not as seen) at which the vehicle keeps
    /// `speed_mps` with zero acceleration, m.
    fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError>;

    /// Gains about the equilibrium at `v_star_mps` (docs/model.md §4): the partial derivatives of
    /// [`CarFollowing::accel_mps2`] there, `∂a/∂h = k1`, `∂a/∂v_{i−1} = k3`,
    /// `∂a/∂v_i = −(k2 + k3 + k1 λ2)`, `∂a/∂a_{i−1} = ka`, with `gains.tau_s` the age of the
    /// own inputs and `predecessor_delay_s` that of the predecessor's (equal for human
    /// drivers: [`SplitDelayGains::from`] a [`crate::LinearGains`]).
    fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError>;

    /// The vehicle's equilibria, for [`crate::ring_equilibrium`]. Default: one spacing per
    /// speed, [`CarFollowing::equilibrium_spacing_m`] at any speed; models with fewer
    /// equilibrium speeds, or without spacing feedback, say so here.
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        let (me, ov) = (*self, *ov);
        SteadyStates::Curve(SpacingCurve::new(
            (f64::NEG_INFINITY, f64::INFINITY),
            move |v| me.equilibrium_spacing_m(&ov, v),
        ))
    }

    /// How many vehicles ahead it reads, n: [`Observation::speed_n_ahead_mps`] is then the
    /// speed of vehicle i − n. Default 1 (the predecessor only).
    fn predecessors(&self) -> u32 {
        1
    }

    /// The sensitivity α, 1/s, of the models that have one (the run summary reports it).
    fn alpha_per_s(&self) -> Option<f64> {
        None
    }

    /// Whether one loop over the drivers `run` may compute all their accelerations with
    /// [`CarFollowing::accel_mps2_vectorised`] from observations gathered beforehand (the
    /// loop the compiler vectorises). Default: unless the model reads the predecessor's
    /// acceleration or speeds further ahead, which that loop does not gather.
    fn vectorises(run: &[Self]) -> bool {
        !Self::READS_LEADER_ACCEL && run.iter().all(|p| p.predecessors() == 1)
    }

    /// [`CarFollowing::accel_mps2`] as the vectorised loop computes it, for the drivers of a
    /// run where [`CarFollowing::vectorises`] holds. It must give the same bits (the same
    /// operations in the same order); override it to drop a branch that keeps the compiler
    /// from vectorising (the IDM's test of δ).
    #[inline]
    fn accel_mps2_vectorised(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        self.accel_mps2(ov, obs)
    }
}

/// The scenario form of a model (docs/format.md §3): its fields as a scenario writes them, and how
/// each vehicle's parameters are drawn from them ([`crate::sampling`]).
///
/// A form says what it checks before anything is drawn ([`ModelSpec::check`]) and how one
/// vehicle is drawn ([`ModelSpec::draw`]); [`ModelSpec::sample`], the same for every model,
/// does the rest.
pub trait ModelSpec {
    /// One vehicle's parameters.
    type Params: CarFollowing;

    /// The order in which each vehicle's parameters are drawn.
    const SAMPLING_ORDER: &'static [&'static str];

    /// What can be checked before anything is drawn (each field's shape against the group's
    /// `count`: a list's length, a distribution's settings), in the order errors are reported.
    fn check(&self, count: usize) -> Result<(), ParamError>;

    /// Vehicle `vehicle` of the group (0-based): its parameters drawn in
    /// [`ModelSpec::SAMPLING_ORDER`] and checked against the context.
    fn draw(
        &self,
        vehicle: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<Self::Params, ParamError>;

    /// `count` vehicles: the context and the fields checked, then vehicle by vehicle, each
    /// one's parameters in [`ModelSpec::SAMPLING_ORDER`].
    fn sample(
        &self,
        count: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<Vec<Self::Params>, ParamError> {
        ctx.validate()?;
        self.check(count)?;
        (0..count).map(|j| self.draw(j, rng, ctx)).collect()
    }
}

/// Code generic over the model type, run on consecutive drivers of one model (see
/// [`crate::HdvRun::visit`]): what a hot loop implements to be compiled once per model.
pub trait RunVisitor {
    /// What the visit returns.
    type Output;

    /// Visits `run`, drivers of one model `M`.
    fn visit<M: CarFollowing>(self, run: &[M]) -> Self::Output;
}

/// The models of one vehicle kind, listed once (module docs). Each line is
/// `Variant("name", file, Params, Spec)`: the enums' variant, the scenario's `"type"`, the
/// model's file (declared here as a module) and its two types (re-exported here and, through
/// the generated `models` module, at the crate root).
macro_rules! models {
    (
        $(#[$model_meta:meta])* pub enum $model:ident;
        $(#[$spec_meta:meta])* pub enum $spec:ident;
        $(#[$run_meta:meta])* pub enum $run:ident;
        $(
            $(#[$variant_meta:meta])*
            $variant:ident($name:literal, $module:ident, $params:ident, $spec_ty:ident),
        )+
    ) => {
        $(
            pub mod $module;
            pub use $module::{$params, $spec_ty};
        )+

        /// The models of this kind (each one's parameters and scenario form) and the enums
        /// made of them: what the crate root re-exports.
        pub mod models {
            pub use super::{$model, $spec, $run, $($params, $spec_ty,)+};
        }

        $(#[$model_meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum $model {
            $( $(#[$variant_meta])* $variant($params), )+
        }

        impl $model {
            /// The scenario names of the models, in the list's order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The scenario name of the model.
            pub fn name(&self) -> &'static str {
                match self {
                    $( Self::$variant(_) => $name, )+
                }
            }

            /// Acceleration, m/s², from what the vehicle sees
            /// ([`CarFollowing::accel_mps2`]).
            #[inline]
            pub fn accel_mps2(
                &self,
                ov: &$crate::ov::OptimalVelocity,
                obs: $crate::observation::Observation,
            ) -> f64 {
                match self {
                    $( Self::$variant(p) => p.accel_mps2(ov, obs), )+
                }
            }

            /// How old the inputs are ([`CarFollowing::input_delays`]).
            pub fn input_delays(&self) -> $crate::observation::InputDelays {
                match self {
                    $( Self::$variant(p) => p.input_delays(), )+
                }
            }

            /// Equilibrium spacing at `speed_mps`, m
            /// ([`CarFollowing::equilibrium_spacing_m`]).
            pub fn equilibrium_spacing_m(
                &self,
                ov: &$crate::ov::OptimalVelocity,
                speed_mps: f64,
            ) -> Result<f64, $crate::error::ModelError> {
                match self {
                    $( Self::$variant(p) => p.equilibrium_spacing_m(ov, speed_mps), )+
                }
            }

            /// Gains about the equilibrium at `v_star_mps` ([`CarFollowing::linearise`]).
            pub fn linearise(
                &self,
                ov: &$crate::ov::OptimalVelocity,
                v_star_mps: f64,
            ) -> Result<$crate::split_delay_gains::SplitDelayGains, $crate::error::ModelError> {
                match self {
                    $( Self::$variant(p) => p.linearise(ov, v_star_mps), )+
                }
            }

            /// The equilibria, for [`crate::ring_equilibrium`]
            /// ([`CarFollowing::steady_states`]).
            pub fn steady_states(
                &self,
                ov: &$crate::ov::OptimalVelocity,
            ) -> $crate::equilibrium::SteadyStates {
                match self {
                    $( Self::$variant(p) => p.steady_states(ov), )+
                }
            }

            /// How many vehicles ahead it reads ([`CarFollowing::predecessors`]).
            pub fn predecessors(&self) -> u32 {
                match self {
                    $( Self::$variant(p) => p.predecessors(), )+
                }
            }

            /// Whether it reads the predecessor's acceleration
            /// ([`CarFollowing::READS_LEADER_ACCEL`]).
            pub fn reads_leader_accel(&self) -> bool {
                match self {
                    $( Self::$variant(_) => <$params as CarFollowing>::READS_LEADER_ACCEL, )+
                }
            }

            /// Whether it reads what only a V2V link delivers
            /// ([`CarFollowing::RECEIVES_V2V`]).
            pub fn receives_v2v(&self) -> bool {
                match self {
                    $( Self::$variant(_) => <$params as CarFollowing>::RECEIVES_V2V, )+
                }
            }

            /// The sensitivity α, 1/s, where the model has one
            /// ([`CarFollowing::alpha_per_s`]).
            pub fn alpha_per_s(&self) -> Option<f64> {
                match self {
                    $( Self::$variant(p) => p.alpha_per_s(), )+
                }
            }
        }

        $(#[$spec_meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
        #[serde(tag = "type")]
        pub enum $spec {
            $(
                #[doc = concat!(" `{\"type\": \"", $name, "\", ...}`.")]
                #[serde(rename = $name)]
                $variant($spec_ty),
            )+
        }

        impl $spec {
            /// The order in which each vehicle's parameters are drawn
            /// ([`ModelSpec::SAMPLING_ORDER`]).
            pub fn sampling_order(&self) -> &'static [&'static str] {
                match self {
                    $( Self::$variant(_) => <$spec_ty as ModelSpec>::SAMPLING_ORDER, )+
                }
            }

            /// Whether its vehicles read the predecessor's acceleration
            /// ([`CarFollowing::READS_LEADER_ACCEL`]), asked before any is drawn.
            pub fn reads_leader_accel(&self) -> bool {
                match self {
                    $( Self::$variant(_) => <$params as CarFollowing>::READS_LEADER_ACCEL, )+
                }
            }

            /// Whether its vehicles read what only a V2V link delivers
            /// ([`CarFollowing::RECEIVES_V2V`]): whether a group of them may have a link.
            pub fn receives_v2v(&self) -> bool {
                match self {
                    $( Self::$variant(_) => <$params as CarFollowing>::RECEIVES_V2V, )+
                }
            }

            /// The scenario names of the models whose vehicles read what only a V2V link
            /// delivers ([`CarFollowing::RECEIVES_V2V`]), in the list's order.
            pub fn names_receiving_v2v() -> Vec<&'static str> {
                let mut names = Vec::new();
                $(
                    if <$params as CarFollowing>::RECEIVES_V2V {
                        names.push($name);
                    }
                )+
                names
            }

            /// `count` vehicles of the group (see [`crate::sampling`] for the order and the
            /// algorithm).
            pub fn sample(
                &self,
                count: usize,
                rng: &mut rand_chacha::ChaCha8Rng,
                ctx: &$crate::sampling::SampleContext,
            ) -> Result<Vec<$model>, $crate::error::ParamError> {
                Ok(match self {
                    $(
                        Self::$variant(s) => s
                            .sample(count, rng, ctx)?
                            .into_iter()
                            .map($model::$variant)
                            .collect(),
                    )+
                })
            }
        }

        $(#[$run_meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub enum $run {
            $( $(#[$variant_meta])* $variant(Vec<$params>), )+
        }

        impl $run {
            /// A run of one vehicle.
            pub fn new(first: $model) -> Self {
                match first {
                    $( $model::$variant(p) => Self::$variant(vec![p]), )+
                }
            }

            /// Appends `vehicle` if it has the run's model; gives it back otherwise.
            pub fn try_push(&mut self, vehicle: $model) -> Result<(), $model> {
                match (self, vehicle) {
                    $( (Self::$variant(ps), $model::$variant(p)) => ps.push(p), )+
                    #[allow(unreachable_patterns)]
                    (_, other) => return Err(other),
                }
                Ok(())
            }

            /// Number of vehicles.
            pub fn len(&self) -> usize {
                match self {
                    $( Self::$variant(ps) => ps.len(), )+
                }
            }

            /// Whether the run has no vehicle.
            pub fn is_empty(&self) -> bool {
                self.len() == 0
            }

            /// Runs `visitor` on the vehicles `range` of the run, as a slice of the model's
            /// own type: one dispatch for the whole slice.
            #[inline(always)]
            pub fn visit<V: RunVisitor>(&self, range: std::ops::Range<usize>, visitor: V) -> V::Output {
                match self {
                    $( Self::$variant(ps) => visitor.visit(&ps[range]), )+
                }
            }
        }
    };
}

pub(crate) use models;
