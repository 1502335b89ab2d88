//! Human drivers' acceleration noise (docs/format.md §7 `model.noise`): an Ornstein–Uhlenbeck
//! process ξ_i added to each noisy driver's acceleration, one seeded stream per driver.
//!
//! `dξ = −ξ/θ dt + σ √(2/θ) dW` has stationary sd σ and autocorrelation `e^{−|Δt|/θ}`. The
//! noise is held constant within an integration step (every stage of the step sees the same
//! value), and its values at the step times are the process sampled exactly:
//!
//! ```text
//! ξ_{n+1} = ρ ξ_n + σ √(1 − ρ²) z_n,    ρ = e^{−Δt/θ},   z_n ~ N(0, 1),   ξ_0 ~ N(0, σ²)
//! ```
//!
//! so the held values are stationary with sd σ and lag-k correlation `ρ^k` whatever the step
//! (docs/imperfections.md has the sources).
//!
//! Streams: the driver of id `i` has its own Xoshiro256++ generator, seeded with the first 32 bytes of
//! `ChaCha8Rng::seed_from_u64(seed ^ SALT)` on stream `i` (ChaCha's 64-bit stream number),
//! and draws its normals by `rand_distr`'s ziggurat ([`StandardNormal`]). The noise is drawn
//! for every driver at every step, so its cost counts: ChaCha8 itself, or the polar method
//! with `libm`'s `ln`, cost a third more and twice as much. A driver's noise depends on the
//! seed and its vehicle's id only (so it keeps its stream through a lane change): not on the thread count, the integrator's stages, or
//! the other drivers. The ziggurat calls the platform's `exp`/`ln` in its rare wedge and tail
//! cases, so across platforms (not threads) the bits could differ where those round
//! differently.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// An Ornstein–Uhlenbeck acceleration noise (docs/format.md §7 `{"ou": {...}}`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuNoise {
    /// Stationary standard deviation σ, m/s² (> 0).
    pub sd_mps2: f64,
    /// Correlation time θ, s (> 0): the autocorrelation is `e^{−|Δt|/θ}`.
    pub correlation_s: f64,
}

/// Mixed into the run's seed so that the noise streams are not the population's generator.
const SALT: u64 = 0x6e6f_6973_6521_6f75;

/// One driver's process.
#[derive(Debug, Clone)]
struct Stream {
    rng: Xoshiro256PlusPlus,
    /// ρ = e^{−Δt/θ}.
    decay: f64,
    /// σ √(1 − ρ²).
    innovation_sd: f64,
}

impl Stream {
    /// Vehicle `id`'s stream for `n`, and its first value (from the stationary law).
    fn start(n: &OuNoise, seed: u64, id: usize, dt_s: f64) -> (Self, f64) {
        let mut seeder = ChaCha8Rng::seed_from_u64(seed ^ SALT);
        seeder.set_stream(id as u64);
        let rng = Xoshiro256PlusPlus::from_rng(&mut seeder);
        let decay = (-dt_s / n.correlation_s).exp();
        let mut stream = Stream {
            rng,
            decay,
            innovation_sd: n.sd_mps2 * (1.0 - decay * decay).sqrt(),
        };
        let first = n.sd_mps2 * stream.normal();
        (stream, first)
    }

    #[inline]
    fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }
}

/// The noise of every noisy follower of a run, advanced once per step.
#[derive(Debug, Clone)]
pub struct DriverNoise {
    /// Per follower (state order), the current ξ, m/s²; 0 for drivers without noise.
    values_mps2: Vec<f64>,
    /// `(follower, its stream)` for the noisy ones.
    streams: Vec<(usize, Stream)>,
}

impl DriverNoise {
    /// Streams for `noise[k]` of follower `k` (`None`: no noise), follower `k` being vehicle
    /// `k + first_vehicle`; the first values drawn from the stationary law.
    pub fn new(noise: &[Option<OuNoise>], first_vehicle: usize, seed: u64, dt_s: f64) -> Self {
        let ids: Vec<usize> = (first_vehicle..first_vehicle + noise.len()).collect();
        Self::keyed(noise, &ids, seed, dt_s)
    }

    /// As [`DriverNoise::new`], follower `k` having the id `ids[k]` (its stream's key).
    pub fn keyed(noise: &[Option<OuNoise>], ids: &[usize], seed: u64, dt_s: f64) -> Self {
        let mut values_mps2 = vec![0.0; noise.len()];
        let mut streams = Vec::new();
        for (k, (n, &id)) in noise.iter().zip(ids).enumerate() {
            let Some(n) = n else { continue };
            let (stream, first) = Stream::start(n, seed, id, dt_s);
            values_mps2[k] = first;
            streams.push((k, stream));
        }
        DriverNoise {
            values_mps2,
            streams,
        }
    }

    /// The noise after a lane event: follower `k` of the new lane was follower `from[k]` (its
    /// stream and value carry over) or enters now with `noise[k]` and id `ids[k]` (a fresh
    /// stream, its first value from the stationary law).
    pub fn relane(
        &mut self,
        from: &[Option<usize>],
        noise: &[Option<OuNoise>],
        ids: &[usize],
        seed: u64,
        dt_s: f64,
    ) {
        let mut old: Vec<Option<Stream>> = vec![None; self.values_mps2.len()];
        for (k, s) in self.streams.drain(..) {
            old[k] = Some(s);
        }
        let mut values_mps2 = vec![0.0; from.len()];
        for (k, f) in from.iter().enumerate() {
            let carried = f.and_then(|o| old.get_mut(o).and_then(Option::take).map(|s| (o, s)));
            match (carried, noise[k]) {
                (Some((o, stream)), _) => {
                    values_mps2[k] = self.values_mps2[o];
                    self.streams.push((k, stream));
                }
                (None, Some(n)) if f.is_none() => {
                    let (stream, first) = Stream::start(&n, seed, ids[k], dt_s);
                    values_mps2[k] = first;
                    self.streams.push((k, stream));
                }
                (None, _) => {}
            }
        }
        self.values_mps2 = values_mps2;
    }

    /// Whether any driver is noisy.
    pub fn is_empty(&self) -> bool {
        self.streams.is_empty()
    }

    /// The values held for the current step, per follower, m/s².
    pub fn values_mps2(&self) -> &[f64] {
        &self.values_mps2
    }

    /// Moves every process one step on.
    pub fn advance(&mut self) {
        for (k, s) in &mut self.streams {
            let z = s.normal();
            let x = &mut self.values_mps2[*k];
            *x = s.decay * *x + s.innovation_sd * z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(sd: f64, theta: f64, dt: f64, seed: u64) -> DriverNoise {
        DriverNoise::new(
            &[Some(OuNoise {
                sd_mps2: sd,
                correlation_s: theta,
            })],
            1,
            seed,
            dt,
        )
    }

    #[test]
    fn a_long_stream_has_the_stationary_variance_and_autocorrelation() {
        // σ = 0.3 m/s², θ = 2 s, Δt = 0.1 s: ρ = e^{−0.05}. Over N = 4·10⁶ steps (20 000 θ)
        // the sample variance's relative sd is about √(2(1+ρ²)/(N(1−ρ²))) ≈ 0.0032 and a
        // correlation's (Bartlett) at most √((1+ρ²)/(N(1−ρ²))) ≈ 0.0022: the bounds below
        // are about eight of those.
        let (sd, theta, dt) = (0.3, 2.0, 0.1);
        let mut noise = one(sd, theta, dt, 7);
        let n = 4_000_000;
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            xs.push(noise.values_mps2()[0]);
            noise.advance();
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            (var / (sd * sd) - 1.0).abs() < 0.025,
            "variance {var} vs {}",
            sd * sd
        );
        assert!(mean.abs() < 5.0 * sd * (2.0 * theta / (n as f64 * dt)).sqrt());
        for lag_steps in [1usize, 10, 20, 40] {
            let c = xs
                .iter()
                .zip(&xs[lag_steps..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / (n - lag_steps) as f64
                / var;
            let want = (-(lag_steps as f64) * dt / theta).exp();
            assert!(
                (c - want).abs() < 0.02,
                "lag {lag_steps}: {c} vs e^(-kΔt/θ) = {want}"
            );
        }
    }

    #[test]
    fn streams_depend_on_the_seed_and_the_vehicle_only() {
        let noise = OuNoise {
            sd_mps2: 0.2,
            correlation_s: 1.0,
        };
        // Vehicle 5 alone, and vehicle 5 among others: the same values.
        let mut alone = DriverNoise::new(&[Some(noise)], 5, 3, 0.1);
        let mut among = DriverNoise::new(&[Some(noise), None, Some(noise)], 3, 3, 0.1);
        for _ in 0..100 {
            assert_eq!(alone.values_mps2()[0], among.values_mps2()[2]);
            alone.advance();
            among.advance();
        }
        assert_eq!(among.values_mps2()[1], 0.0);
        let other_seed = one(0.2, 1.0, 0.1, 4);
        assert_ne!(
            other_seed.values_mps2()[0],
            one(0.2, 1.0, 0.1, 3).values_mps2()[0]
        );
    }
}
