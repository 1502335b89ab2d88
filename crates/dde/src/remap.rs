//! A new integrator for a system whose components changed (some kept, some new, some gone),
//! continuing an old integrator's solution: the state and history of a system that changes its
//! make-up at a step boundary.

use crate::error::DdeError;
use crate::integrator::{Config, Integrator};
use crate::system::{DelaySystem, InitialHistory};

/// Where a component of the new system comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The old system's component of that index: its value and history carry over.
    Kept(usize),
    /// A new component: its value and history come from the fill function.
    New,
}

impl Integrator {
    /// An integrator for `system` that starts at this one's current time and point, with
    /// component `c` of the new state taken from `sources[c]`: kept components carry their
    /// stored history over; new ones get `fill(c, t_s) = (y, y')` at every grid time; old
    /// components no source names are dropped. The new integrator starts its own count of
    /// steps, and the current point is its start: the derivative from the left there is the
    /// old one, from the right the new system's, so a change of the right-hand side at the
    /// boundary is a kink the history keeps, as at a first start (the old start's kink is
    /// not carried: remap once the longest delay has passed it, or where the old system had
    /// none). Where the new system reads
    /// further back than this one's history holds, a kept component is continued back
    /// linearly from its oldest stored point.
    ///
    /// # Errors
    /// As [`Integrator::new`]; a source naming a component this one does not have is
    /// [`DdeError::BadSource`], a source list of the wrong length [`DdeError::SourceCount`].
    pub fn remap<S, F>(&self, system: &S, sources: &[Source], fill: F) -> Result<Self, DdeError>
    where
        S: DelaySystem + ?Sized,
        F: Fn(usize, f64) -> (f64, f64) + Sync,
    {
        let dim = self.ring.dim;
        if let Some((index, &Source::Kept(old))) = sources
            .iter()
            .enumerate()
            .find(|(_, s)| matches!(s, Source::Kept(old) if *old >= dim))
        {
            return Err(DdeError::BadSource { index, old, dim });
        }
        if sources.len() != system.dim() {
            return Err(DdeError::SourceCount {
                got: sources.len(),
                expected: system.dim(),
            });
        }
        let history = Carried {
            old: self,
            sources,
            fill,
        };
        Integrator::new(
            system,
            &history,
            Config {
                method: self.method,
                dt_s: self.dt_s,
                t0_s: self.t_s(),
            },
        )
    }

    /// The stored value and derivative of component `c` at grid point `back` steps before the
    /// current one (linearly continued beyond the oldest row held).
    fn stored(&self, c: usize, back: i64) -> (f64, f64) {
        let held = self.ring.rows as i64 - 1;
        let (b, extra) = if back > held {
            (held, back - held)
        } else {
            (back, 0)
        };
        let o = self.ring.offset(self.n - b) + c;
        let (y, d) = if b == 0 {
            // The current point's stored derivative is that of the last stage (the first stage
            // of the next step has not run): the derivative from the left.
            (self.y[c], self.ring.d[o])
        } else {
            (self.ring.y[o], self.ring.d[o])
        };
        (y - d * extra as f64 * self.dt_s, d)
    }
}

struct Carried<'a, F> {
    old: &'a Integrator,
    sources: &'a [Source],
    fill: F,
}

impl<F: Fn(usize, f64) -> (f64, f64) + Sync> InitialHistory for Carried<'_, F> {
    fn state(&self, t_s: f64, y: &mut [f64], dy: &mut [f64]) {
        // Grid times only (the integrator asks for nothing else): the steps back from now.
        let back = ((self.old.t_s() - t_s) / self.old.dt_s).round() as i64;
        for (c, source) in self.sources.iter().enumerate() {
            let (v, d) = match *source {
                Source::Kept(old) => self.old.stored(old, back),
                Source::New => (self.fill)(c, t_s),
            };
            y[c] = v;
            dy[c] = d;
        }
    }
}
