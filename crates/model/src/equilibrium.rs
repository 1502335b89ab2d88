//! Steady states and the ring equilibrium (docs/model.md §1).
//!
//! In equilibrium every vehicle moves at the same speed v with its own spacing h_i*(v). On a
//! ring of length L the speed is the v that closes the ring, `Σ_i h_i*(v) = L`. Every model
//! here with non-negative gains has an h_i*(v) that increases with v, so there is at most one
//! such v; [`ring_equilibrium`] brackets it on the speeds all vehicles admit (and v ≥ 0) and
//! finds it to 1e-12 m/s (bisection, then Brent's method), or says why none exists.

use rayon::prelude::*;

use crate::error::{ModelError, RingError};
use crate::root_finding::brent;

/// The equilibrium spacing of one vehicle as a function of speed, on an open speed interval.
pub struct SpacingCurve {
    /// Speeds (m/s) at which the vehicle has an equilibrium spacing: an open interval whose ends
    /// may be infinite; towards a finite end the spacing diverges (±∞), except IDM's v = 0,
    /// which is attained.
    pub speed_range_mps: (f64, f64),
    spacing: Box<dyn Fn(f64) -> Result<f64, ModelError> + Send + Sync>,
}

impl SpacingCurve {
    /// A curve from its speed range and `h*(v)`.
    pub fn new(
        speed_range_mps: (f64, f64),
        spacing: impl Fn(f64) -> Result<f64, ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self {
            speed_range_mps,
            spacing: Box::new(spacing),
        }
    }

    /// `h*(v)`, m.
    pub fn spacing_m(&self, speed_mps: f64) -> Result<f64, ModelError> {
        (self.spacing)(speed_mps)
    }
}

impl std::fmt::Debug for SpacingCurve {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpacingCurve")
            .field("speed_range_mps", &self.speed_range_mps)
            .finish_non_exhaustive()
    }
}

/// The set of a vehicle's equilibria (speed, spacing).
#[derive(Debug)]
pub enum SteadyStates {
    /// One spacing per speed.
    Curve(SpacingCurve),
    /// Any spacing is an equilibrium — at `speed_mps` only, or at any speed when `None` (a
    /// controller without spacing feedback, k1 = 0; without speed feedback either when `None`).
    AnySpacing {
        /// The only equilibrium speed, m/s, if there is one.
        speed_mps: Option<f64>,
    },
}

/// The equilibrium of a ring.
#[derive(Debug, Clone, PartialEq)]
pub struct RingEquilibrium {
    /// Common speed, m/s.
    pub speed_mps: f64,
    /// Each vehicle's spacing, m, in the order given (vehicles without spacing feedback share
    /// what the others leave).
    pub spacings_m: Vec<f64>,
}

/// Speed tolerance of the root, m/s.
const SPEED_TOL_MPS: f64 = 1e-12;

/// Rings at least this large have their spacings summed on rayon's threads, in chunks of
/// [`SUM_CHUNK`] whose sums are added in order: the same bits whatever the number of threads
/// (not those of one running sum, which is kept below the size).
const PARALLEL_VEHICLES: usize = stopgo_parallel::PARALLEL_FROM;
const SUM_CHUNK: usize = 1 << 12;

/// `Σ f(item)` over `items`: one running sum for a small ring, fixed chunks for a large one.
fn sum_over<T: Sync>(items: &[T], f: impl Fn(&T) -> f64 + Sync) -> f64 {
    if items.len() < PARALLEL_VEHICLES {
        return items.iter().map(&f).sum();
    }
    let chunks: Vec<f64> = items
        .par_chunks(SUM_CHUNK)
        .map(|c| c.iter().map(&f).sum::<f64>())
        .collect();
    chunks.iter().sum()
}

/// Solves `Σ_i h_i*(v) = length_m` for the common speed v ≥ 0 (docs/model.md §1).
///
/// Vehicles whose spacing is free at one speed fix the ring's speed to it, and share the length
/// the others leave. Errors say why no equilibrium exists: ring too short (even the lowest
/// admissible speed needs more room), too long, no common speed, conflicting reference speeds.
/// Overlap (a spacing not exceeding the predecessor's length) is left to the caller, who knows
/// the lengths.
pub fn ring_equilibrium(
    vehicles: &[SteadyStates],
    length_m: f64,
) -> Result<RingEquilibrium, RingError> {
    if vehicles.is_empty() {
        return Err(RingError::Empty);
    }
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(RingError::BadLength { length_m });
    }
    let mut free_speed: Option<f64> = None;
    let mut free_count = 0usize;
    for v in vehicles {
        if let SteadyStates::AnySpacing { speed_mps } = v {
            free_count += 1;
            if let Some(s) = *speed_mps {
                match free_speed {
                    Some(f) if (f - s).abs() > 1e-12 * f.abs().max(1.0) => {
                        return Err(RingError::ConflictingFreeSpeeds {
                            first_mps: f,
                            second_mps: s,
                        })
                    }
                    _ => free_speed = Some(s),
                }
            }
        }
    }
    let spacings_at = |speed: f64| -> Result<Vec<Option<f64>>, RingError> {
        let spacing = |(i, v): (usize, &SteadyStates)| match v {
            SteadyStates::Curve(c) => c
                .spacing_m(speed)
                .map(Some)
                .map_err(|source| RingError::Model { vehicle: i, source }),
            SteadyStates::AnySpacing { .. } => Ok(None),
        };
        if vehicles.len() < PARALLEL_VEHICLES {
            return vehicles.iter().enumerate().map(spacing).collect();
        }
        // In order afterwards, so that the error reported is the first vehicle's.
        let all: Vec<_> = vehicles.par_iter().enumerate().map(spacing).collect();
        all.into_iter().collect()
    };
    let finish = |speed: f64| -> Result<RingEquilibrium, RingError> {
        let fixed = spacings_at(speed)?;
        let used: f64 = fixed.iter().flatten().sum();
        let share = if free_count > 0 {
            let rest = length_m - used;
            if rest <= 0.0 {
                return Err(RingError::TooShort {
                    length_m,
                    speed_mps: speed,
                    total_spacing_m: used,
                });
            }
            rest / free_count as f64
        } else {
            0.0
        };
        Ok(RingEquilibrium {
            speed_mps: speed,
            spacings_m: fixed.into_iter().map(|h| h.unwrap_or(share)).collect(),
        })
    };

    if let Some(speed) = free_speed {
        return finish(speed);
    }
    if free_count > 0 {
        // Free at any speed: they absorb any slack, so the speed is not pinned down.
        return Err(RingError::Undetermined);
    }

    let curves: Vec<&SpacingCurve> = vehicles
        .iter()
        .filter_map(|v| match v {
            SteadyStates::Curve(c) => Some(c),
            SteadyStates::AnySpacing { .. } => None,
        })
        .collect();
    let lo = curves
        .iter()
        .map(|c| c.speed_range_mps.0)
        .fold(0.0_f64, f64::max);
    let hi = curves
        .iter()
        .map(|c| c.speed_range_mps.1)
        .fold(f64::INFINITY, f64::min);
    // NaN ends (a NaN range from bad parameters) also land here.
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        return Err(RingError::NoCommonSpeed {
            min_mps: lo,
            max_mps: hi,
        });
    }
    // Σ h(v) − L; a vehicle outside its (open) range counts as ±∞ by the side of the range it
    // is on, which is where its spacing diverges.
    let excess = |speed: f64| -> f64 {
        let spacing = |c: &&SpacingCurve| match c.spacing_m(speed) {
            Ok(h) => h,
            Err(_) => {
                let (a, b) = c.speed_range_mps;
                if speed >= 0.5 * (a + b) {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }
            }
        };
        sum_over(&curves, spacing) - length_m
    };
    let f_lo = excess(lo);
    if f_lo > 0.0 {
        return Err(RingError::TooShort {
            length_m,
            speed_mps: lo,
            total_spacing_m: f_lo + length_m,
        });
    }
    if f_lo == 0.0 {
        return finish(lo);
    }
    let mut b = hi;
    let mut f_b = excess(hi);
    if hi.is_infinite() {
        // Only linear models (unbounded speeds): expand until the ring is overfilled.
        b = lo.max(1.0);
        f_b = excess(b);
        while f_b <= 0.0 && b < 1e6 {
            b *= 2.0;
            f_b = excess(b);
        }
    }
    if f_b <= 0.0 {
        if f_b == 0.0 {
            return finish(b);
        }
        return Err(RingError::TooLong {
            length_m,
            speed_mps: b,
            total_spacing_m: f_b + length_m,
        });
    }
    // Bisect while an end is infinite (a vehicle at the end of its speed range), then Brent's
    // method on the finite bracket: a handful of passes over the vehicles instead of the 45 of
    // bisection to 1e-12 (a large part of a big ring's start-up).
    let (mut a, mut f_a) = (lo, f_lo);
    while b - a > SPEED_TOL_MPS && !(f_a.is_finite() && f_b.is_finite()) {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let f_m = excess(m);
        if f_m > 0.0 {
            (b, f_b) = (m, f_m);
        } else {
            (a, f_a) = (m, f_m);
        }
    }
    if b - a > SPEED_TOL_MPS && f_a.is_finite() && f_b.is_finite() {
        return finish(brent(excess, a, b, f_a, f_b, SPEED_TOL_MPS));
    }
    finish(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(h0: f64, slope: f64) -> SteadyStates {
        SteadyStates::Curve(SpacingCurve::new(
            (f64::NEG_INFINITY, f64::INFINITY),
            move |v| Ok(h0 + slope * v),
        ))
    }

    #[test]
    fn linear_spacings_close_the_ring() {
        // 3 vehicles with h = 5 + v: 15 + 3v = 60 → v = 15
        let vs = [line(5.0, 1.0), line(5.0, 1.0), line(5.0, 1.0)];
        let eq = ring_equilibrium(&vs, 60.0).unwrap();
        assert!((eq.speed_mps - 15.0).abs() < 1e-11);
        assert!(eq.spacings_m.iter().all(|h| (h - 20.0).abs() < 1e-10));
    }

    #[test]
    fn too_short_and_too_long_are_told_apart() {
        let vs = [line(10.0, 1.0), line(10.0, 1.0)];
        // At v = 0 the spacings already need 20 m.
        assert!(matches!(
            ring_equilibrium(&vs, 15.0),
            Err(RingError::TooShort { .. })
        ));
        // Constant spacings never reach 100 m.
        let flat = [line(10.0, 0.0), line(10.0, 0.0)];
        assert!(matches!(
            ring_equilibrium(&flat, 100.0),
            Err(RingError::TooLong { .. })
        ));
    }

    #[test]
    fn free_spacing_vehicle_takes_the_rest_at_its_speed() {
        // h = 5 + v for two vehicles at v = 10: 30 m; the free one takes 100 − 30 = 70 m.
        let vs = [
            line(5.0, 1.0),
            SteadyStates::AnySpacing {
                speed_mps: Some(10.0),
            },
            line(5.0, 1.0),
        ];
        let eq = ring_equilibrium(&vs, 100.0).unwrap();
        assert_eq!(eq.speed_mps, 10.0);
        assert_eq!(eq.spacings_m, vec![15.0, 70.0, 15.0]);
        let conflicting = [
            SteadyStates::AnySpacing {
                speed_mps: Some(10.0),
            },
            SteadyStates::AnySpacing {
                speed_mps: Some(12.0),
            },
        ];
        assert!(matches!(
            ring_equilibrium(&conflicting, 100.0),
            Err(RingError::ConflictingFreeSpeeds { .. })
        ));
    }

    #[test]
    fn bad_rings_are_refused() {
        assert_eq!(ring_equilibrium(&[], 10.0), Err(RingError::Empty));
        assert!(matches!(
            ring_equilibrium(&[line(1.0, 1.0)], -3.0),
            Err(RingError::BadLength { .. })
        ));
        let disjoint = [
            SteadyStates::Curve(SpacingCurve::new((0.0, 1.0), Ok)),
            SteadyStates::Curve(SpacingCurve::new((2.0, 3.0), Ok)),
        ];
        assert!(matches!(
            ring_equilibrium(&disjoint, 10.0),
            Err(RingError::NoCommonSpeed { .. })
        ));
    }

    /// A ring above `PARALLEL_VEHICLES` of heterogeneous lines h_i = a_i + b_i v.
    fn large_ring() -> (Vec<SteadyStates>, f64, f64) {
        let n = PARALLEL_VEHICLES + 7000;
        let (a, b): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| (5.0 + (i % 13) as f64 * 0.37, 0.8 + (i % 7) as f64 * 0.09))
            .unzip();
        let exact_v = 17.25;
        let length_m: f64 = a.iter().zip(&b).map(|(a, b)| a + b * exact_v).sum();
        let vs = a.iter().zip(&b).map(|(&a, &b)| line(a, b)).collect();
        (vs, length_m, exact_v)
    }

    #[test]
    fn a_large_ring_sums_in_parallel_to_the_same_bits_on_any_number_of_threads() {
        let (vs, length_m, exact_v) = large_ring();
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| ring_equilibrium(&vs, length_m).unwrap())
        };
        let (one, two, three) = (on(1), on(2), on(3));
        assert_eq!(one.speed_mps.to_bits(), two.speed_mps.to_bits());
        assert_eq!(one.speed_mps.to_bits(), three.speed_mps.to_bits());
        assert_eq!(one.spacings_m, two.spacings_m);
        // And it is the ring's equilibrium: Σ h = L at the exact speed (to the rounding of a
        // sum of 4·10⁴ terms of ~20 m, relative to Σb ≈ 4·10⁴).
        assert!((one.speed_mps - exact_v).abs() < 1e-9, "{}", one.speed_mps);
    }

    #[test]
    fn a_large_ring_reports_its_first_bad_vehicle() {
        // A free vehicle sets the speed; two curves fail there: the first is the one told.
        let n = PARALLEL_VEHICLES + 7000;
        let bad = |i: usize| i == n - 10 || i == PARALLEL_VEHICLES + 5;
        let vs: Vec<SteadyStates> = (0..n)
            .map(|i| match i {
                0 => SteadyStates::AnySpacing {
                    speed_mps: Some(10.0),
                },
                i if bad(i) => SteadyStates::Curve(SpacingCurve::new((0.0, 1.0), |v| {
                    Err(ModelError::SpeedOutsideIdmRange {
                        speed_mps: v,
                        v0_mps: 1.0,
                    })
                })),
                _ => line(5.0, 1.0),
            })
            .collect();
        for _ in 0..5 {
            match ring_equilibrium(&vs, 1e9) {
                Err(RingError::Model { vehicle, .. }) => assert_eq!(vehicle, PARALLEL_VEHICLES + 5),
                other => panic!("{other:?}"),
            }
        }
    }
}
