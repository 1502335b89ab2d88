//! The one error type of the crate: every way an input can be refused.

use thiserror::Error;

/// Why a frequency-domain computation refused its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FreqError {
    /// A gain, delay or parameter is NaN or infinite.
    #[error("{field} must be finite (got {value})")]
    NonFinite {
        /// Name of the offending field.
        field: &'static str,
        /// The value received.
        value: f64,
    },
    /// A delay below zero: nobody reacts before seeing.
    #[error("tau_s must be >= 0 (got {0})")]
    NegativeDelay(f64),
    /// A lag below zero: an actuator cannot anticipate its command.
    #[error("actuator_lag_s must be >= 0 (got {0})")]
    NegativeActuatorLag(f64),
    /// `|ka| >= 1` keeps `|T(jw)|` at or above 1 as `w -> inf`, so no finite critical
    /// frequency exists.
    #[error("|ka| = {0} >= 1: |T(jw)| does not fall below 1 at high frequency, no finite critical frequency")]
    UnboundedInstability(f64),
    /// A frequency grid with no point.
    #[error("the frequency grid is empty")]
    EmptyGrid,
    /// A grid frequency that is not a finite positive number.
    #[error("omega_rad_s[{index}] = {value}: frequencies must be finite and > 0")]
    BadFrequency {
        /// Position in the grid.
        index: usize,
        /// The value received.
        value: f64,
    },
    /// A geomspace that numpy would refuse or that would reach 0.
    #[error("geomspace [{lo}, {hi}, {n}]: needs finite lo > 0, hi > 0 and an integer n >= 1")]
    BadGeomspace {
        /// First frequency.
        lo: f64,
        /// Last frequency.
        hi: f64,
        /// Number of points as given.
        n: f64,
    },
    /// The spacing tolerance ratio eta must be a finite positive number.
    #[error("eta must be finite and > 0 (got {0})")]
    BadEta(f64),
    /// A gain axis `A:B:N` that does not parse or makes no values.
    #[error("gain range {text:?}: {reason}")]
    BadRange {
        /// The text received.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A gain search of more triples than it may score.
    #[error(
        "{} × {} × {} = {points} gain triples is more than a search may score ({max}): use fewer values",
        .lens[0], .lens[1], .lens[2]
    )]
    GainGridTooLarge {
        /// Values of `k1`, `k2`, `k3`.
        lens: [usize; 3],
        /// Their product.
        points: u128,
        /// The cap.
        max: usize,
    },
    /// A refused vehicle, named by its number in the platoon.
    #[error("vehicle {vehicle}: {source}")]
    Vehicle {
        /// Vehicle number as supplied by the caller.
        vehicle: usize,
        /// What is wrong with it.
        source: Box<FreqError>,
    },
}

impl FreqError {
    /// Attach the vehicle number to an error about one vehicle's gains.
    pub(crate) fn for_vehicle(self, vehicle: usize) -> Self {
        FreqError::Vehicle {
            vehicle,
            source: Box::new(self),
        }
    }
}
