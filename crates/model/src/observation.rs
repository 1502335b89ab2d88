//! What a driver or controller sees, and how old each part of it is.

/// The inputs of one acceleration evaluation, *as the vehicle sees them*: the runner builds it
/// from the delayed state (see [`InputDelays`]), so every model is a plain function of it.
///
/// Conventions of docs/format.md §2: `spacing = x_{i−1} − x_i` (front to front), `gap = spacing −
/// length_{i−1}`, `dv = v_{i−1} − v_i`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Observation {
    /// Spacing to the predecessor, front to front, m.
    pub spacing_m: f64,
    /// Gap to the predecessor, bumper to bumper, m.
    pub gap_m: f64,
    /// The vehicle's own speed, m/s.
    pub speed_mps: f64,
    /// Predecessor's speed minus own speed, m/s.
    pub dv_mps: f64,
    /// The predecessor's acceleration, m/s² (read by the models that say
    /// [`CarFollowing::READS_LEADER_ACCEL`](crate::CarFollowing::READS_LEADER_ACCEL): CACC).
    pub leader_accel_mps2: f64,
    /// The speed of vehicle i − n, m/s, n = [`CarFollowing::predecessors`]
    /// (the predecessor's when n = 1; read by `cacc_multi`).
    ///
    /// [`CarFollowing::predecessors`]: crate::CarFollowing::predecessors
    pub speed_n_ahead_mps: f64,
}

impl Observation {
    /// An observation from spacing, the predecessor's length, own speed, speed difference and the
    /// predecessor's acceleration (the gap follows; the vehicle n ahead is the predecessor).
    #[inline]
    pub fn new(
        spacing_m: f64,
        leader_length_m: f64,
        speed_mps: f64,
        dv_mps: f64,
        leader_accel_mps2: f64,
    ) -> Self {
        Self {
            spacing_m,
            gap_m: spacing_m - leader_length_m,
            speed_mps,
            dv_mps,
            leader_accel_mps2,
            speed_n_ahead_mps: speed_mps + dv_mps,
        }
    }

    /// The same with the speed of vehicle i − n, m/s.
    #[inline]
    pub fn with_speed_n_ahead(self, speed_n_ahead_mps: f64) -> Self {
        Self {
            speed_n_ahead_mps,
            ..self
        }
    }

    /// The predecessor's speed `v_{i−1} = v_i + dv`, m/s.
    #[inline]
    pub fn leader_speed_mps(&self) -> f64 {
        self.speed_mps + self.dv_mps
    }
}

/// How old the data are that a vehicle acts on at time t.
///
/// With `own_s = θo` and `predecessor_s = θp` the runner builds the [`Observation`] as
/// `spacing = x_{i−1}(t − θp) − x_i(t − θo)`, `speed = v_i(t − θo)`,
/// `dv = v_{i−1}(t − θp) − v_i(t − θo)`, `leader_accel = a_{i−1}(t − θp)`,
/// `speed_n_ahead = v_{i−n}(t − θp)`.
/// Human drivers: θo = θp = τ_i (their perception–reaction time sees everything late).
/// CAVs: θo = 0 (own sensors are current), θp = `comm_delay_s` (V2V data are that old).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputDelays {
    /// Age of the vehicle's own position and speed, s.
    pub own_s: f64,
    /// Age of the predecessor's (and further vehicles') data, s.
    pub predecessor_s: f64,
}

impl InputDelays {
    /// The same delay on every input.
    pub fn uniform(delay_s: f64) -> Self {
        Self {
            own_s: delay_s,
            predecessor_s: delay_s,
        }
    }

    /// The largest of the two, s (what the history must cover).
    pub fn max_s(&self) -> f64 {
        self.own_s.max(self.predecessor_s)
    }
}
