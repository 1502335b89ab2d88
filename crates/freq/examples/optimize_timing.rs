//! Wall time of the gain search at 21³ and 101³ (60 HDVs, 500 frequencies) and of the
//! analysis of 1000 HDVs: `cargo run --release -p stopgo-freq --example optimize_timing`.

use std::time::Instant;
use stopgo_freq::{
    analyze_platoon, even_values, gain_search, geomspace, FreqError, GainSearchInput, LinearGains,
    PlatoonVehicle, VehicleKind,
};

/// A deterministic heterogeneous population near docs/model.md §7's (the bench uses the same).
fn hdvs(n: usize) -> Vec<LinearGains> {
    (0..n)
        .map(|i| {
            let u = ((i as f64 + 0.5) * 0.618_033_988_749_895).fract() - 0.5;
            let v = ((i as f64 + 0.5) * 0.414_213_562_373_095).fract() - 0.5;
            let alpha = 0.04 * (1.0 + 0.2 * u);
            LinearGains {
                k1: alpha * (1.2 + 0.2 * v),
                k2: alpha,
                k3: 0.185 * (1.0 + 0.2 * v),
                lambda2_s: 0.0,
                tau_s: 1.0 / (25.0 * alpha),
                ka: 0.0,
                actuator_lag_s: 0.0,
            }
        })
        .collect()
}

fn main() -> Result<(), FreqError> {
    let cav = LinearGains {
        k1: 0.0,
        k2: 1.0,
        k3: 0.5,
        lambda2_s: 1.125,
        tau_s: 0.0,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let omega = geomspace(0.001, 2.0, 500)?;
    let population = hdvs(60);
    for n in [21, 101] {
        let axis = even_values(0.0, 1.0, n);
        let input = GainSearchInput {
            hdvs: &population,
            cav,
            eta: 2.0,
            omega_rad_s: &omega,
            k1: &axis,
            k2: &axis,
            k3: &axis,
        };
        let t = Instant::now();
        let r = gain_search(&input, None)?;
        let best = r.best.map(|b| (b.k1, b.k2, b.k3, b.n_star));
        println!(
            "optimize {n}^3, 60 HDVs, 500 w: {:.3} s, best {best:?}",
            t.elapsed().as_secs_f64()
        );
    }
    let mut platoon = vec![PlatoonVehicle::new(1, VehicleKind::Cav, cav)];
    platoon.extend(
        hdvs(1000)
            .into_iter()
            .enumerate()
            .map(|(i, g)| PlatoonVehicle::new(i + 2, VehicleKind::Hdv, g)),
    );
    let t = Instant::now();
    let a = analyze_platoon(&platoon, 2.0, &omega)?;
    println!(
        "analyze 1000 HDVs x 500 w: {:.3} s, n* = {:?}",
        t.elapsed().as_secs_f64(),
        a.n_star
    );
    Ok(())
}
