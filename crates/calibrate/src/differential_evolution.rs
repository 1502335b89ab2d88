//! Differential evolution (Storn & Price 1997), strategy best/1/bin with dithered mutation and
//! deferred updating, so that a generation's trials can be evaluated in parallel and the
//! result depends only on the seed.

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Settings of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeSettings {
    /// Population size per dimension (scipy's `popsize`).
    pub population_per_dim: usize,
    /// Largest number of generations.
    pub max_generations: usize,
    /// Mutation factor drawn per generation from this range (dithering).
    pub mutation: (f64, f64),
    /// Crossover probability.
    pub crossover: f64,
    /// Stop when the energies' standard deviation is below `tol · |mean|`.
    pub tol: f64,
    /// … or below this absolute value.
    pub atol: f64,
}

impl Default for DeSettings {
    fn default() -> Self {
        Self {
            population_per_dim: 15,
            max_generations: 1000,
            mutation: (0.5, 1.0),
            crossover: 0.7,
            tol: 0.01,
            atol: 0.0,
        }
    }
}

/// The best point found, its value and the evaluations spent.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub value: f64,
    pub evaluations: u64,
}

/// Minimises `f` over the box `lo..=hi` (each `lo[i] < hi[i]`), from a Latin-hypercube
/// population drawn with `seed`. Evaluations run on rayon's threads; the result is the same
/// on any number of them.
pub fn minimise<F>(f: F, lo: &[f64], hi: &[f64], settings: &DeSettings, seed: u64) -> Minimum
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    let dim = lo.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let np = (settings.population_per_dim * dim).max(5);
    let scale = |u: &[f64]| -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(i, &ui)| lo[i] + ui * (hi[i] - lo[i]))
            .collect()
    };
    // Latin hypercube in the unit cube: one point per stratum along every axis.
    let mut pop: Vec<Vec<f64>> = vec![vec![0.0; dim]; np];
    for d in 0..dim {
        let mut strata: Vec<usize> = (0..np).collect();
        for i in (1..np).rev() {
            strata.swap(i, rng.random_range(0..=i));
        }
        for (p, &s) in pop.iter_mut().zip(&strata) {
            p[d] = (s as f64 + rng.random::<f64>()) / np as f64;
        }
    }
    let mut energy: Vec<f64> = pop.par_iter().map(|u| f(&scale(u))).collect();
    let mut evaluations = np as u64;
    for _ in 0..settings.max_generations {
        let best = argmin(&energy);
        let factor = rng.random_range(settings.mutation.0..=settings.mutation.1);
        let trials: Vec<Vec<f64>> = (0..np)
            .map(|i| {
                let (r1, r2) = two_others(&mut rng, np, i);
                let forced = rng.random_range(0..dim);
                (0..dim)
                    .map(|d| {
                        if d == forced || rng.random::<f64>() < settings.crossover {
                            let m = pop[best][d] + factor * (pop[r1][d] - pop[r2][d]);
                            // Out of the box: a fresh uniform draw there (as scipy does).
                            if (0.0..=1.0).contains(&m) {
                                m
                            } else {
                                rng.random::<f64>()
                            }
                        } else {
                            pop[i][d]
                        }
                    })
                    .collect()
            })
            .collect();
        let trial_energy: Vec<f64> = trials.par_iter().map(|u| f(&scale(u))).collect();
        evaluations += np as u64;
        for (i, (t, e)) in trials.into_iter().zip(trial_energy).enumerate() {
            if e <= energy[i] {
                pop[i] = t;
                energy[i] = e;
            }
        }
        let mean = energy.iter().sum::<f64>() / np as f64;
        let var = energy.iter().map(|e| (e - mean) * (e - mean)).sum::<f64>() / np as f64;
        if var.sqrt() <= settings.atol + settings.tol * mean.abs() {
            break;
        }
    }
    let best = argmin(&energy);
    Minimum {
        x: scale(&pop[best]),
        value: energy[best],
        evaluations,
    }
}

fn argmin(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v < values[best] {
            best = i;
        }
    }
    best
}

/// Two distinct indices, both different from `i`.
fn two_others(rng: &mut ChaCha8Rng, n: usize, i: usize) -> (usize, usize) {
    let mut pick = |not: &[usize]| loop {
        let r = rng.random_range(0..n);
        if !not.contains(&r) {
            return r;
        }
    };
    let r1 = pick(&[i]);
    let r2 = pick(&[i, r1]);
    (r1, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|&xi| xi * xi - 10.0 * (2.0 * std::f64::consts::PI * xi).cos())
                .sum::<f64>()
    }

    fn tight() -> DeSettings {
        DeSettings {
            tol: 1e-10,
            atol: 1e-12,
            max_generations: 3000,
            ..DeSettings::default()
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum_at_one() {
        let m = minimise(rosenbrock, &[-5.0; 3], &[5.0; 3], &tight(), 7);
        for xi in &m.x {
            assert!((xi - 1.0).abs() < 1e-3, "{:?}", m.x);
        }
        assert!(m.value < 1e-6);
    }

    #[test]
    fn escapes_the_local_minima_of_rastrigin() {
        let m = minimise(rastrigin, &[-5.12; 4], &[5.12; 4], &tight(), 3);
        for xi in &m.x {
            assert!(xi.abs() < 1e-3, "{:?}", m.x);
        }
        assert!(m.value < 1e-6);
    }

    #[test]
    fn the_seed_alone_decides_the_result() {
        let a = minimise(
            rastrigin,
            &[-5.12; 2],
            &[5.12; 2],
            &DeSettings::default(),
            11,
        );
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let b = pool.install(|| {
            minimise(
                rastrigin,
                &[-5.12; 2],
                &[5.12; 2],
                &DeSettings::default(),
                11,
            )
        });
        assert_eq!(a, b);
    }
}
