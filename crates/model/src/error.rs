//! Typed errors: [`ModelError`] (a model asked for something it cannot give), [`ParamError`]
//! (a parameter value or distribution is invalid; carries the field) and [`RingError`] (no
//! equilibrium fits a ring).

use std::fmt;

use thiserror::Error;

/// A model cannot give what was asked (an equilibrium, a linearisation).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// `V⁻¹` was asked for a speed the optimal-velocity curve never reaches.
    #[error(
        "speed {speed_mps} m/s is outside the optimal-velocity curve's range \
         ({min_mps}, {max_mps}) m/s: no spacing gives it"
    )]
    SpeedOutsideOvRange {
        /// The speed asked for, m/s.
        speed_mps: f64,
        /// Lower end of the (open) range, m/s.
        min_mps: f64,
        /// Upper end of the (open) range, m/s.
        max_mps: f64,
    },
    /// IDM is in equilibrium only for speeds in `[0, v0)`.
    #[error("IDM has no equilibrium at {speed_mps} m/s: equilibrium speeds lie in [0, v0 = {v0_mps}) m/s")]
    SpeedOutsideIdmRange {
        /// The speed asked for, m/s.
        speed_mps: f64,
        /// The driver's desired speed, m/s.
        v0_mps: f64,
    },
    /// A model without spacing feedback (k1 = 0, or ACC with kp = 0) is in equilibrium at any
    /// spacing, but only at its reference speed.
    #[error(
        "{model} has no spacing feedback (k1 = 0): it is in equilibrium only at its reference \
         speed {reference_mps} m/s, not at {speed_mps} m/s"
    )]
    NoSpacingFeedback {
        /// Which model (for the message).
        model: &'static str,
        /// The speed asked for, m/s.
        speed_mps: f64,
        /// The only equilibrium speed, m/s.
        reference_mps: f64,
    },
    /// `cacc_multi` with more than one predecessor responds to several vehicles ahead: it has no
    /// single-predecessor transfer function.
    #[error(
        "cacc_multi with {predecessors} predecessors reacts to vehicles beyond its direct \
         predecessor: it has no single-predecessor transfer function (LinearGains)"
    )]
    MultiPredecessor {
        /// The number of predecessors the controller uses.
        predecessors: u32,
    },
    /// The vehicle sees its own state and its predecessor's with different delays, which the
    /// single-delay form of `LinearGains` cannot express; keep the `SplitDelayGains`.
    #[error(
        "own inputs are {own_s} s old but the predecessor's are {predecessor_s} s old: not the \
         single-delay form of LinearGains (keep the SplitDelayGains)"
    )]
    SplitDelay {
        /// Age of the vehicle's own position and speed, s.
        own_s: f64,
        /// Age of the predecessor's data, s.
        predecessor_s: f64,
    },
}

/// Where in a parameter value the problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// The value as a whole (a number, a distribution's settings).
    Whole,
    /// Item `i` of a per-vehicle list (the JSON path gets `[i]`).
    ListItem(usize),
    /// The value of vehicle `i` of the group (0-based): drawn from a distribution, or checked
    /// against something that differs per vehicle (the predecessor's length).
    Draw(usize),
    /// The field's default: the file does not give it (an equilibrium spacing that follows
    /// from v*, say), so the problem lies with what the default follows from.
    Default,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Whole | Location::Default => Ok(()),
            Location::ListItem(i) => write!(f, "[{i}]"),
            Location::Draw(i) => write!(f, " (vehicle {i} of the group)"),
        }
    }
}

/// What is wrong with a parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamProblem {
    /// A value breaks the field's rule (`requirement` reads e.g. "must be > 0").
    Invalid {
        /// The offending value.
        value: f64,
        /// The rule it breaks.
        requirement: &'static str,
    },
    /// A per-vehicle list whose length is not the group's `count`.
    ListLength {
        /// Items in the list.
        got: usize,
        /// Vehicles in the group.
        expected: usize,
    },
    /// A distribution's settings are impossible (sd < 0, min > max, …).
    BadDistribution(String),
    /// A bounded normal kept drawing outside its bounds.
    HopelessBounds {
        /// Lower bound (−∞ when absent).
        min: f64,
        /// Upper bound (+∞ when absent).
        max: f64,
        /// Consecutive draws that fell outside.
        tries: u32,
    },
    /// The equilibrium spacing does not exceed the predecessor's length (vehicles would overlap).
    Overlap {
        /// The equilibrium spacing (front to front), m.
        spacing_m: f64,
        /// The predecessor's length, m.
        leader_length_m: f64,
    },
    /// A CAV with spacing feedback whose standstill spacing λ3 (front to front) does not exceed
    /// the predecessor's length: it aims for a negative gap in slow traffic.
    NegativeStandstillGap {
        /// λ3, m.
        lambda3_m: f64,
        /// The predecessor's length, m.
        leader_length_m: f64,
        /// The vehicle's own length, m.
        length_m: f64,
        /// The spacing gain's field (`k1`, or `kp` of the ACC family).
        gain_name: &'static str,
        /// Its value (> 0).
        gain: f64,
    },
    /// `{"c_over_alpha": c}` on a model without a sensitivity α.
    COverAlphaWithoutAlpha,
    /// No equilibrium exists for the value at the reference speed.
    NoEquilibrium(ModelError),
}

impl fmt::Display for ParamProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamProblem::Invalid { value, requirement } => write!(f, "{value} {requirement}"),
            ParamProblem::ListLength { got, expected } => write!(
                f,
                "the list has {got} values but the group has {expected} vehicles (one value per vehicle)"
            ),
            ParamProblem::BadDistribution(msg) => f.write_str(msg),
            ParamProblem::HopelessBounds { min, max, tries } => write!(
                f,
                "{tries} normal draws in a row fell outside [{min}, {max}]: the bounds are too \
                 narrow for the mean and sd"
            ),
            ParamProblem::Overlap {
                spacing_m,
                leader_length_m,
            } => write!(
                f,
                "the equilibrium spacing {spacing_m} m does not exceed the predecessor's length \
                 {leader_length_m} m (the vehicles would overlap)"
            ),
            ParamProblem::NegativeStandstillGap {
                lambda3_m,
                leader_length_m,
                length_m,
                gain_name,
                gain,
            } => write!(
                f,
                "the standstill spacing {lambda3_m} m (front to front) does not exceed the \
                 predecessor's length {leader_length_m} m (this vehicle is {length_m} m long): \
                 with {gain_name} = {gain} > 0 the controller aims for a negative gap in slow \
                 traffic; use more than {leader_length_m} m, e.g. {} m (the default, a 2 m gap)",
                leader_length_m + crate::cav::STANDSTILL_GAP_M
            ),
            ParamProblem::COverAlphaWithoutAlpha => f.write_str(
                "{\"c_over_alpha\": c} needs a model with a sensitivity α (ovm, fvdm; linear uses k2)",
            ),
            ParamProblem::NoEquilibrium(e) => write!(f, "no equilibrium at the reference speed: {e}"),
        }
    }
}

/// An invalid parameter: the field (as named in the scenario), where in its value, and why.
/// The runner prefixes the JSON path of the model.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}{location}: {problem}")]
pub struct ParamError {
    /// The scenario field, e.g. `alpha_per_s`.
    pub field: &'static str,
    /// Where in the value.
    pub location: Location,
    /// What is wrong.
    pub problem: ParamProblem,
}

/// No equilibrium of the given vehicles fits a ring of the given length (docs/model.md §1).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RingError {
    /// The ring needs at least one vehicle.
    #[error("a ring needs at least one vehicle")]
    Empty,
    /// The ring length is not a positive finite number.
    #[error("ring length {length_m} m must be a positive finite number")]
    BadLength {
        /// The length given, m.
        length_m: f64,
    },
    /// The vehicles share no speed at which all of them have an equilibrium.
    #[error("the vehicles share no equilibrium speed: their ranges intersect in ({min_mps}, {max_mps}) m/s (speeds are ≥ 0)")]
    NoCommonSpeed {
        /// Largest lower end, m/s.
        min_mps: f64,
        /// Smallest upper end, m/s.
        max_mps: f64,
    },
    /// Even at the lowest admissible speed the equilibrium spacings sum to more than the ring.
    #[error(
        "ring of {length_m} m is too short: at the lowest equilibrium speed {speed_mps} m/s the \
         equilibrium spacings already sum to {total_spacing_m} m"
    )]
    TooShort {
        /// The ring length, m.
        length_m: f64,
        /// The lowest admissible speed, m/s.
        speed_mps: f64,
        /// Σ h_i* there, m.
        total_spacing_m: f64,
    },
    /// Even at the highest admissible speed the equilibrium spacings sum to less than the ring.
    #[error(
        "ring of {length_m} m is too long: up to {speed_mps} m/s the equilibrium spacings sum to \
         at most {total_spacing_m} m"
    )]
    TooLong {
        /// The ring length, m.
        length_m: f64,
        /// The highest speed tried, m/s.
        speed_mps: f64,
        /// Σ h_i* there, m.
        total_spacing_m: f64,
    },
    /// Vehicles without spacing feedback are in equilibrium at different reference speeds.
    #[error(
        "vehicles without spacing feedback hold different reference speeds ({first_mps} and \
         {second_mps} m/s): no common equilibrium"
    )]
    ConflictingFreeSpeeds {
        /// One reference speed, m/s.
        first_mps: f64,
        /// Another, m/s.
        second_mps: f64,
    },
    /// Every vehicle accepts any spacing at any speed: the equilibrium is not determined.
    #[error("no vehicle regulates its spacing or speed: the ring equilibrium is not determined")]
    Undetermined,
    /// A vehicle's equilibrium spacing failed inside the common range.
    #[error("vehicle {vehicle}: {source}")]
    Model {
        /// Index in the slice given.
        vehicle: usize,
        /// The model's error.
        source: ModelError,
    },
}
