//! Deterministic, platform-independent sampling of vehicle populations.
//!
//! # How a population is drawn (so anyone can reproduce it)
//!
//! 1. One generator per scenario: `ChaCha8Rng::seed_from_u64(seed)` ([`population_rng`];
//!    `rand_chacha` 0.9, whose output stream is value-stable).
//! 2. Groups in file order; within a group vehicle by vehicle; within a vehicle the parameters
//!    in the order listed in the model's file (`SAMPLING_ORDER` of each spec). Numbers and
//!    lists draw nothing; every distribution draw consumes generator output as below.
//! 3. A uniform `u` in (0, 1) is `((x >> 11) + 0.5) · 2⁻⁵³` with `x = next_u64()`.
//! 4. A standard normal `z` is Marsaglia's polar method, keeping the first of the pair:
//!    draw `u1`, `u2`; `p = 2u1 − 1`, `q = 2u2 − 1`, `s = p² + q²`; redraw both while
//!    `s ≥ 1`; `z = p · sqrt(−2 ln s / s)`. The second value is discarded, so each draw
//!    depends only on the generator's position.
//! 5. `normal{mean, sd, min?, max?}` = `mean + sd · z`, redrawn (new `z`) while outside
//!    `[min, max]`, at most [`MAX_NORMAL_TRIES`] times, then an error;
//!    `uniform{min, max}` = `min + (max − min) · u`; `lognormal{mu, sigma}` = `exp(mu + sigma·z)`.
//!
//! `ln` and `exp` come from the pure-Rust `libm` crate and `sqrt` is IEEE-exact, so the same
//! seed gives bit-identical parameters on every platform (the system's libm may differ in the
//! last bit), with any number of threads (the runner samples before it parallelises).

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Location, ParamError, ParamProblem};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, Rule, TauSpec};

/// Draws a bounded normal may spend before its bounds are declared hopeless.
pub const MAX_NORMAL_TRIES: u32 = 1000;

/// The scenario's generator: `ChaCha8Rng::seed_from_u64(seed)`.
pub fn population_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A uniform number in the open interval (0, 1) from the top 53 bits of one `next_u64`.
pub fn uniform_open01(rng: &mut ChaCha8Rng) -> f64 {
    // The +0.5 keeps both ends out, so ln(u) and 1/u are always finite.
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number by Marsaglia's polar method (first of the pair).
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let p = 2.0 * uniform_open01(rng) - 1.0;
        let q = 2.0 * uniform_open01(rng) - 1.0;
        let s = p * p + q * q;
        if s < 1.0 && s > 0.0 {
            return p * (-2.0 * libm::log(s) / s).sqrt();
        }
    }
}

/// `mean + sd · z`, redrawn while outside `[min, max]`; `None` after [`MAX_NORMAL_TRIES`] misses.
pub fn bounded_normal(rng: &mut ChaCha8Rng, mean: f64, sd: f64, min: f64, max: f64) -> Option<f64> {
    (0..MAX_NORMAL_TRIES)
        .map(|_| mean + sd * standard_normal(rng))
        .find(|x| (min..=max).contains(x))
}

/// `min + (max − min) · u`.
pub fn uniform(rng: &mut ChaCha8Rng, min: f64, max: f64) -> f64 {
    min + (max - min) * uniform_open01(rng)
}

/// `exp(mu + sigma · z)`.
pub fn lognormal(rng: &mut ChaCha8Rng, mu: f64, sigma: f64) -> f64 {
    libm::exp(mu + sigma * standard_normal(rng))
}

/// What sampling needs to know besides the parameter values: the optimal-velocity curve, the
/// reference equilibrium speed v* (for decision A1's shift and the CAV policies) and the
/// predecessors' lengths (for the overlap check and IDM, which works on the gap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleContext {
    /// The scenario's optimal-velocity function.
    pub ov: OptimalVelocity,
    /// Reference equilibrium speed v*, m/s.
    pub v_star_mps: f64,
    /// Length of every vehicle of this group, m (the predecessor of vehicles 1.. of the group).
    pub length_m: f64,
    /// Length of the vehicle ahead of the group's first vehicle, m (the leader, the previous
    /// group's last vehicle, or on a ring the last vehicle).
    pub first_leader_length_m: f64,
}

impl SampleContext {
    /// The predecessor's length for vehicle `vehicle` of the group, m.
    pub fn leader_length_m(&self, vehicle: usize) -> f64 {
        if vehicle == 0 {
            self.first_leader_length_m
        } else {
            self.length_m
        }
    }

    /// Checks the context: a valid curve, finite v* ≥ 0, positive finite lengths.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.ov.validate()?;
        let checks: [(&'static str, f64, bool, &'static str); 3] = [
            (
                "equilibrium_speed_mps",
                self.v_star_mps,
                self.v_star_mps >= 0.0,
                "must be finite and ≥ 0",
            ),
            (
                "length_m",
                self.length_m,
                self.length_m > 0.0,
                "must be finite and > 0",
            ),
            (
                "length_m",
                self.first_leader_length_m,
                self.first_leader_length_m > 0.0,
                "(of the vehicle ahead) must be finite and > 0",
            ),
        ];
        for (field, value, ok, requirement) in checks {
            if !(ok && value.is_finite()) {
                return Err(ParamError {
                    field,
                    location: Location::Whole,
                    problem: ParamProblem::Invalid { value, requirement },
                });
            }
        }
        Ok(())
    }
}

/// A field's value whose shape is checked before anything is drawn ([`ParamSpec::check`],
/// [`TauSpec::check`]; an absent optional field has nothing to check).
pub(crate) trait Shape {
    fn check_shape(&self, field: &'static str, count: usize) -> Result<(), ParamError>;
}

impl Shape for ParamSpec {
    fn check_shape(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        self.check(field, count)
    }
}

impl Shape for TauSpec {
    fn check_shape(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        self.check(field, count)
    }
}

impl<T: Shape> Shape for &T {
    fn check_shape(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        (**self).check_shape(field, count)
    }
}

impl<T: Shape> Shape for Option<T> {
    fn check_shape(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        self.as_ref()
            .map_or(Ok(()), |s| s.check_shape(field, count))
    }
}

/// Checks the shape of each field against the group's `count`, in order: the first error is
/// the one reported.
pub(crate) fn check_shapes(
    count: usize,
    fields: &[(&'static str, &dyn Shape)],
) -> Result<(), ParamError> {
    fields
        .iter()
        .try_for_each(|(name, spec)| spec.check_shape(name, count))
}

/// A number of a scenario form as one vehicle's value is drawn from it: the field's name, its
/// value and the rule the value obeys.
pub(crate) type Field<'a> = (&'static str, &'a ParamSpec, Rule);

/// The gains `k1`, `k2`, `k3`, `lambda2_s` of the linear forms (human and CAV), each ≥ 0, in
/// the order they are drawn.
pub(crate) fn linear_gain_fields(gains: [&ParamSpec; 4]) -> [Field<'_>; 4] {
    let [k1, k2, k3, lambda2_s] = gains;
    [
        ("k1", k1, Rule::NonNegative),
        ("k2", k2, Rule::NonNegative),
        ("k3", k3, Rule::NonNegative),
        ("lambda2_s", lambda2_s, Rule::NonNegative),
    ]
}

/// The shapes of `fields` checked against the group's `count`, in order.
pub(crate) fn check_fields(count: usize, fields: &[Field<'_>]) -> Result<(), ParamError> {
    fields
        .iter()
        .try_for_each(|(name, spec, _)| spec.check(name, count))
}

/// Vehicle `vehicle`'s values of `fields`, drawn in order.
pub(crate) fn draw_fields<const N: usize>(
    fields: &[Field<'_>; N],
    vehicle: usize,
    rng: &mut ChaCha8Rng,
) -> Result<[f64; N], ParamError> {
    let mut x = [0.0; N];
    for (slot, (name, spec, rule)) in x.iter_mut().zip(fields) {
        *slot = spec.value(name, vehicle, *rule, rng)?;
    }
    Ok(x)
}

/// `Ok` when the equilibrium spacing exceeds the predecessor's length.
pub(crate) fn check_no_overlap(
    field: &'static str,
    location: Location,
    spacing_m: f64,
    leader_length_m: f64,
) -> Result<(), ParamError> {
    if spacing_m > leader_length_m {
        Ok(())
    } else {
        Err(ParamError {
            field,
            location,
            problem: ParamProblem::Overlap {
                spacing_m,
                leader_length_m,
            },
        })
    }
}

/// The location a per-vehicle value came from: its list item, its draw, or the whole value.
pub(crate) fn location_of(spec: &ParamSpec, vehicle: usize) -> Location {
    match spec {
        ParamSpec::Number(_) => Location::Whole,
        ParamSpec::List(_) => Location::ListItem(vehicle),
        _ => Location::Draw(vehicle),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_inside_the_open_interval() {
        let mut rng = population_rng(7);
        for _ in 0..10_000 {
            let u = uniform_open01(&mut rng);
            assert!(u > 0.0 && u < 1.0);
        }
    }

    #[test]
    fn uniform_follows_the_documented_bit_recipe() {
        // Independent of our helper: the same generator, the formula written out.
        let mut a = population_rng(42);
        let mut b = population_rng(42);
        let x = b.next_u64();
        let expected = ((x >> 11) as f64 + 0.5) / 9007199254740992.0; // 2^53
        assert_eq!(uniform_open01(&mut a), expected);
    }

    #[test]
    fn hopeless_bounds_give_none() {
        let mut rng = population_rng(1);
        // 50 sd away from the mean: never inside in 1000 tries.
        assert!(bounded_normal(&mut rng, 0.0, 1.0, 50.0, 51.0).is_none());
        // sd = 0 inside the bounds is the mean itself.
        assert_eq!(bounded_normal(&mut rng, 2.0, 0.0, 1.0, 3.0), Some(2.0));
    }
}
