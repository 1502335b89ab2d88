//! Who follows whom. Vehicles are numbered front to back; on an open road vehicle 0 is the
//! leader and follows nobody, on a ring vehicle 0 follows the last vehicle, whose position is
//! one ring length behind its own frame.

/// The topology of a road of `vehicles` vehicles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Road {
    /// Number of vehicles, the open-road leader included.
    pub vehicles: usize,
    /// The ring's length, or None on an open road, m.
    pub ring_length_m: Option<f64>,
}

impl Road {
    pub fn new(vehicles: usize, ring_length_m: Option<f64>) -> Self {
        Road {
            vehicles,
            ring_length_m,
        }
    }

    /// The vehicle directly ahead of `i`: None for the open road's leader.
    #[inline]
    pub fn predecessor(&self, i: usize) -> Option<usize> {
        match (i, self.ring_length_m) {
            (0, None) => None,
            _ => Some(ring_predecessor(i, self.vehicles)),
        }
    }

    /// What to add to the predecessor's position to compare it with `i`'s: the ring's length
    /// for vehicle 0 on a ring (its predecessor is the last vehicle, a lap behind), else 0.
    #[inline]
    pub fn wrap_m(&self, i: usize) -> f64 {
        match (i, self.ring_length_m) {
            (0, Some(l)) => l,
            _ => 0.0,
        }
    }
}

/// The vehicle ahead of `i` among `n` numbered front to back, as on a ring: vehicle 0's is the
/// last. For callers that treat an open road's leader on their own (its value is then unused).
#[inline]
pub fn ring_predecessor(i: usize, n: usize) -> usize {
    if i == 0 {
        n - 1
    } else {
        i - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_leader_follows_nobody_and_a_ring_wraps() {
        let open = Road::new(3, None);
        assert_eq!(open.predecessor(0), None);
        assert_eq!(open.predecessor(2), Some(1));
        assert_eq!(open.wrap_m(0), 0.0);
        let ring = Road::new(3, Some(90.0));
        assert_eq!(ring.predecessor(0), Some(2));
        assert_eq!(ring.predecessor(1), Some(0));
        assert_eq!(ring.wrap_m(0), 90.0);
        assert_eq!(ring.wrap_m(1), 0.0);
    }
}
