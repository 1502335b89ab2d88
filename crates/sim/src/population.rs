//! The vehicles of a run: what drives each, its length and bounds, the equilibrium they
//! share and where each starts. [`Population`] is data: the scenario crate samples and places
//! it from a file (docs/format.md §3 order), tests and callers may build one directly.

use stopgo_model::{
    CavController, HdvModel, InputDelays, ModelError, OptimalVelocity, Road, SteadyStates,
};

use crate::imperfections::noise::OuNoise;
use crate::observer::VehicleKind;
/// What drives a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Driver {
    /// The open-road leader: its motion is prescribed.
    Leader,
    Hdv(HdvModel),
    Cav(CavController),
}

/// One vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    pub kind: VehicleKind,
    pub length_m: f64,
    pub driver: Driver,
    /// Acceleration bounds of eq. 2 (±∞ when none).
    pub accel_min_mps2: f64,
    pub accel_max_mps2: f64,
    /// Index of the scenario group (None for the leader).
    pub group: Option<usize>,
    /// First-order lag between the command and the acceleration, s (0: none; docs/format.md §7).
    pub actuator_lag_s: f64,
    /// The driver's acceleration noise, if any (docs/format.md §7 `model.noise`).
    pub noise: Option<OuNoise>,
    /// A CACC's V2V link (rate, loss, timeout), if its messages are not ideal.
    pub v2v: Option<crate::imperfections::v2v::V2vLink>,
    /// A CAV's sensors (noise, update rate, filter), if its measurements are not ideal.
    pub perception: Option<crate::imperfections::perception::Perception>,
}

/// The scenario's vehicles in their initial equilibrium.
#[derive(Debug, Clone)]
pub struct Population {
    pub vehicles: Vec<Vehicle>,
    pub ov: OptimalVelocity,
    /// The common equilibrium speed at t = 0, m/s.
    pub v_star_mps: f64,
    /// Ring length, or None on an open road.
    pub ring_length_m: Option<f64>,
    /// Equilibrium spacing of each vehicle (NaN for the open-road leader), m.
    pub spacings_m: Vec<f64>,
    /// Initial positions (vehicle 0 at 0, the others behind), m.
    pub x0_m: Vec<f64>,
}

impl Population {
    /// The reference speed of decision A1 (the v* every driver's equilibrium and a CAV's
    /// sampled settings are built at): the scenario's `equilibrium_speed_mps`; on a ring of
    /// `vehicles` without one, V(L/N), the speed of identical unshifted drivers spread evenly.
    /// `None` on an open road without one (the leader's speed is required there).
    pub fn reference_speed_mps(
        equilibrium_speed_mps: Option<f64>,
        ring_length_m: Option<f64>,
        vehicles: usize,
        ov: &OptimalVelocity,
    ) -> Option<f64> {
        match (equilibrium_speed_mps, ring_length_m) {
            (Some(v), _) => Some(v),
            (None, Some(length_m)) => Some(ov.v(length_m / vehicles as f64).max(0.0)),
            (None, None) => None,
        }
    }

    /// Number of vehicles, the open-road leader included.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// True when there are no vehicles (never, for a built population).
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Whether vehicle 0 is an open-road leader.
    pub fn is_open_road(&self) -> bool {
        self.ring_length_m.is_none()
    }

    /// The longest delay any driver reads its inputs with, s (the depth of history a run
    /// keeps).
    pub fn max_delay_s(&self) -> f64 {
        self.vehicles
            .iter()
            .map(|v| v.driver.input_delays().max_s())
            .fold(0.0, f64::max)
    }

    /// Who follows whom.
    pub fn road(&self) -> Road {
        Road::new(self.len(), self.ring_length_m)
    }

    /// Positions with vehicle 0 at 0 and each follower `spacings_m[i]` behind the one ahead.
    pub fn nominal_positions_m(spacings_m: &[f64]) -> Vec<f64> {
        let mut x_m = vec![0.0; spacings_m.len()];
        for i in 1..x_m.len() {
            x_m[i] = x_m[i - 1] - spacings_m[i];
        }
        x_m
    }

    /// The first vehicle whose start position `x0_m` overlaps the vehicle ahead (gap ≤ 0, or
    /// no gap at all: NaN).
    pub fn first_overlap(&self) -> Option<Overlap> {
        (0..self.len()).find_map(|i| self.overlap_at(i))
    }

    /// Whether vehicle `i` starts overlapping the vehicle ahead.
    pub fn overlap_at(&self, i: usize) -> Option<Overlap> {
        let road = self.road();
        let ahead = road.predecessor(i)?;
        let gap_m =
            self.x0_m[ahead] + road.wrap_m(i) - self.x0_m[i] - self.vehicles[ahead].length_m;
        (gap_m.is_nan() || gap_m <= 0.0).then_some(Overlap {
            vehicle: i,
            ahead,
            gap_m,
        })
    }
}

/// A vehicle that starts overlapping the one ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    pub vehicle: usize,
    pub ahead: usize,
    pub gap_m: f64,
}

impl Driver {
    /// How old what the driver sees is (the leader sees nothing: no delay).
    pub fn input_delays(&self) -> InputDelays {
        match self {
            Driver::Hdv(m) => m.input_delays(),
            Driver::Cav(c) => c.input_delays(),
            Driver::Leader => InputDelays {
                own_s: 0.0,
                predecessor_s: 0.0,
            },
        }
    }

    /// The speeds and spacings at which the driver can cruise (a ring's equilibrium is where
    /// every driver's meet); the leader's motion is prescribed, so any spacing suits it.
    pub fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        match self {
            Driver::Hdv(m) => m.steady_states(ov),
            Driver::Cav(c) => c.steady_states(ov),
            Driver::Leader => SteadyStates::AnySpacing { speed_mps: None },
        }
    }

    /// The spacing at which the driver cruises at `speed_mps` (NaN for the leader, whose
    /// spacing is not defined).
    pub fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        match self {
            Driver::Hdv(m) => m.equilibrium_spacing_m(ov, speed_mps),
            Driver::Cav(c) => c.equilibrium_spacing_m(ov, speed_mps),
            Driver::Leader => Ok(f64::NAN),
        }
    }
}
