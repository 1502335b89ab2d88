//! The models a fit can calibrate, their parameters (named as the scenario names them), the
//! default search range of each and the domain no bound may leave, and how a vector of values
//! becomes the model's own parameter struct (stopgo-model's code, not a copy of it).

use stopgo_model::{
    FvdmParams, IdmParams, LinearCavParams, LinearHdvParams, OptimalVelocity, OvmParams,
};

use crate::error::CalibrateError;

/// One parameter of a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamDef {
    /// Its scenario field name.
    pub name: &'static str,
    /// The default search range.
    pub default_bounds: (f64, f64),
    /// The values the model accepts at all (a bound outside is refused).
    pub domain: (f64, f64),
    /// Held at this value unless `--bounds` frees it (a parameter the data rarely pin).
    pub fixed_by_default: Option<f64>,
}

const fn free(name: &'static str, lo: f64, hi: f64, domain: (f64, f64)) -> ParamDef {
    ParamDef {
        name,
        default_bounds: (lo, hi),
        domain,
        fixed_by_default: None,
    }
}

const fn held(name: &'static str, value: f64, lo: f64, hi: f64, domain: (f64, f64)) -> ParamDef {
    ParamDef {
        name,
        default_bounds: (lo, hi),
        domain,
        fixed_by_default: Some(value),
    }
}

const POS: (f64, f64) = (1e-9, f64::INFINITY);
const NONNEG: (f64, f64) = (0.0, f64::INFINITY);
/// A delay longer than this is no driver's reaction time and would make the history huge.
const TAU: (f64, f64) = (0.0, 10.0);

/// The calibratable models: every human-driver model of the scenario format, and the linear
/// CAV law (whose own sensors are current and whose predecessor data are `comm_delay_s` old).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// Intelligent driver model with reaction delay.
    Idm,
    /// Full velocity difference model (optimal-velocity curve fitted too).
    Fvdm,
    /// Optimal velocity model.
    Ovm,
    /// The linear law `a = k1 (s − λ2 v − λ3) − k2 v + k3 Δv`, every input τ late.
    Linear,
    /// The linear CAV controller with communication delay.
    CavLinear,
}

const IDM: &[ParamDef] = &[
    free("v0_mps", 5.0, 45.0, POS),
    free("time_headway_s", 0.1, 4.0, NONNEG),
    free("a_mps2", 0.1, 5.0, POS),
    free("b_mps2", 0.1, 6.0, POS),
    free("s0_m", 0.1, 10.0, NONNEG),
    held("delta", 4.0, 1.0, 8.0, POS),
    free("tau_s", 0.0, 2.0, TAU),
];

const FVDM: &[ParamDef] = &[
    free("alpha_per_s", 0.01, 2.0, POS),
    free("beta_per_s", 0.0, 2.0, NONNEG),
    free("tau_s", 0.0, 2.0, TAU),
    free("v_max_mps", 1.0, 40.0, POS),
    free("h_c_m", 1.0, 60.0, (f64::NEG_INFINITY, f64::INFINITY)),
    held("c_per_m", 0.086, 0.01, 1.0, POS),
    held(
        "offset",
        0.913,
        0.0,
        1.5,
        (f64::NEG_INFINITY, f64::INFINITY),
    ),
];

const OVM: &[ParamDef] = &[
    free("alpha_per_s", 0.01, 2.0, POS),
    free("tau_s", 0.0, 2.0, TAU),
    free("v_max_mps", 1.0, 40.0, POS),
    free("h_c_m", 1.0, 60.0, (f64::NEG_INFINITY, f64::INFINITY)),
    held("c_per_m", 0.086, 0.01, 1.0, POS),
    held(
        "offset",
        0.913,
        0.0,
        1.5,
        (f64::NEG_INFINITY, f64::INFINITY),
    ),
];

const LINEAR: &[ParamDef] = &[
    free("k1", 0.0, 1.0, NONNEG),
    held("k2", 0.0, 0.0, 2.0, NONNEG),
    free("k3", 0.0, 2.0, NONNEG),
    free("lambda2_s", 0.0, 4.0, NONNEG),
    free("lambda3_m", 0.0, 30.0, (f64::NEG_INFINITY, f64::INFINITY)),
    free("tau_s", 0.0, 2.0, TAU),
];

const CAV_LINEAR: &[ParamDef] = &[
    free("k1", 0.0, 1.0, NONNEG),
    held("k2", 0.0, 0.0, 2.0, NONNEG),
    free("k3", 0.0, 2.0, NONNEG),
    free("lambda2_s", 0.0, 4.0, NONNEG),
    free("lambda3_m", 0.0, 30.0, (f64::NEG_INFINITY, f64::INFINITY)),
    free("comm_delay_s", 0.0, 2.0, TAU),
];

/// One driver ready to simulate: a model of stopgo-model with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Driver {
    Idm(IdmParams),
    Fvdm(FvdmParams, OptimalVelocity),
    Ovm(OvmParams, OptimalVelocity),
    Linear(LinearHdvParams),
    CavLinear(LinearCavParams),
}

impl ModelKind {
    /// The names `--model` takes.
    pub const NAMES: &'static [&'static str] = &["idm", "fvdm", "ovm", "linear", "cav-linear"];

    /// The model of a `--model` value.
    pub fn parse(name: &str) -> Result<Self, CalibrateError> {
        Ok(match name {
            "idm" => ModelKind::Idm,
            "fvdm" => ModelKind::Fvdm,
            "ovm" => ModelKind::Ovm,
            "linear" => ModelKind::Linear,
            "cav-linear" => ModelKind::CavLinear,
            other => {
                return Err(CalibrateError::flag(
                    "--model",
                    format!(
                        "unknown model `{other}` (one of {})",
                        Self::NAMES.join(", ")
                    ),
                ))
            }
        })
    }

    /// Its `--model` name.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Idm => "idm",
            ModelKind::Fvdm => "fvdm",
            ModelKind::Ovm => "ovm",
            ModelKind::Linear => "linear",
            ModelKind::CavLinear => "cav-linear",
        }
    }

    /// Its parameters, in the order of every value vector.
    pub fn params(self) -> &'static [ParamDef] {
        match self {
            ModelKind::Idm => IDM,
            ModelKind::Fvdm => FVDM,
            ModelKind::Ovm => OVM,
            ModelKind::Linear => LINEAR,
            ModelKind::CavLinear => CAV_LINEAR,
        }
    }

    /// The index of parameter `name`, or the error for `flag`.
    pub fn index_of(self, name: &str, flag: &str) -> Result<usize, CalibrateError> {
        self.params()
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.params().iter().map(|p| p.name).collect();
                CalibrateError::flag(
                    flag,
                    format!(
                        "`{name}` is not a parameter of {} (its parameters: {})",
                        self.name(),
                        names.join(", ")
                    ),
                )
            })
    }

    /// The driver of `values` (one per [`ModelKind::params`]) behind a leader of
    /// `leader_length_m`.
    pub fn driver(self, values: &[f64], leader_length_m: f64) -> Driver {
        let v = |i: usize| values[i];
        match self {
            ModelKind::Idm => Driver::Idm(IdmParams {
                v0_mps: v(0),
                time_headway_s: v(1),
                a_mps2: v(2),
                b_mps2: v(3),
                s0_m: v(4),
                delta: v(5),
                tau_s: v(6),
                leader_length_m,
            }),
            ModelKind::Fvdm => Driver::Fvdm(
                FvdmParams {
                    alpha_per_s: v(0),
                    beta_per_s: v(1),
                    tau_s: v(2),
                    shift_mps: 0.0,
                },
                OptimalVelocity {
                    v_max_mps: v(3),
                    h_c_m: v(4),
                    c_per_m: v(5),
                    offset: v(6),
                },
            ),
            ModelKind::Ovm => Driver::Ovm(
                OvmParams {
                    alpha_per_s: v(0),
                    tau_s: v(1),
                    shift_mps: 0.0,
                },
                OptimalVelocity {
                    v_max_mps: v(2),
                    h_c_m: v(3),
                    c_per_m: v(4),
                    offset: v(5),
                },
            ),
            // The law about v* = 0 with h* = λ3: k1 (h − λ3 − λ2 v) − k2 v + k3 Δv.
            ModelKind::Linear => Driver::Linear(LinearHdvParams {
                k1: v(0),
                k2: v(1),
                k3: v(2),
                lambda2_s: v(3),
                spacing_m: v(4),
                tau_s: v(5),
                v_star_mps: 0.0,
            }),
            ModelKind::CavLinear => Driver::CavLinear(LinearCavParams {
                k1: v(0),
                k2: v(1),
                k3: v(2),
                lambda2_s: v(3),
                lambda3_m: v(4),
                v_star_mps: 0.0,
                comm_delay_s: v(5),
            }),
        }
    }
}
