//! One recorded step of the platoon, as the accumulators see it.

/// What every vehicle looks like at one recorded step: one value per vehicle in each slice,
/// vehicle 0 first.
///
/// A vehicle without a predecessor (vehicle 0 on an open road) has `f64::NAN` as spacing and
/// gap: `NaN` rather than `Option` so the runner can hand over its own arrays without
/// copying. Vehicle `i > 0` follows vehicle `i - 1`; vehicle 0 follows the last vehicle
/// (a ring) exactly when its gap is a number (docs/format.md §2).
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Speed `v_i`, m/s.
    pub speed_mps: &'a [f64],
    /// Spacing `h_i = x_{i-1} - x_i` (front to front; wrapped around on a ring), m.
    pub spacing_m: &'a [f64],
    /// Gap `h_i - length_{i-1}` (bumper to bumper), m.
    pub gap_m: &'a [f64],
}
