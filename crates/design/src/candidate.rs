//! The candidates: every (k1, k2, k3) of the gain grid at every CAV share, screened by the
//! frequency domain as `stopgo optimize` scores them (the first CAV, its delay and actuator
//! lag, the HDVs behind it): a triple must be feasible with a stable own loop, and string
//! stable for the HDVs each CAV leads — its n* at least the longest run of HDVs behind a CAV
//! in the platoon at that share (or `min_n_star` when given).

use serde::Serialize;
use stopgo_analysis::{gain_search_chain, linearise_population};
use stopgo_freq::{gain_search, BestGains, GainSearchInput, GainSearchResult, LinearGains};
use stopgo_scenario::Prepared;
use stopgo_sim::VehicleKind;
use stopgo_sweep::penetration::{cav_count, even_positions};

use crate::error::DesignError;

/// The gain grid, as `stopgo optimize` takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct GainGrid {
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    pub k3: Vec<f64>,
}

/// What the frequency domain says of one candidate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Frequency {
    /// n* ≥ the HDVs each CAV leads.
    pub string_stable: bool,
    /// −2: infeasible or an unstable own loop.
    pub n_star: i32,
    pub n_stable: i32,
    pub n_safe: i32,
    /// The continuous margin behind n* (the tie-break of `optimize`).
    pub n_star_frac: f64,
    /// The n* the screen asks for.
    pub required_n_star: usize,
}

/// One candidate: gains, CAV share, the CAVs it has, what the frequency domain says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub id: usize,
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    /// The share of the HDVs turned into CAVs (None: the scenario's own CAVs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penetration: Option<f64>,
    /// Vehicle ids of every CAV at this share.
    pub cav_vehicles: Vec<usize>,
    /// The longest run of HDVs behind one CAV.
    pub hdvs_per_cav: usize,
    pub frequency: Frequency,
    /// Passed the screen (the frequency-domain best always runs, passed or not).
    pub screened_in: bool,
    /// Is the frequency-domain best of the grid.
    pub frequency_best: bool,
}

/// The screen's result.
#[derive(Debug, Clone)]
pub struct Screen {
    pub candidates: Vec<Candidate>,
    pub search: GainSearchResult,
    /// Triples × shares.
    pub screened: usize,
    /// HDVs behind the first CAV: the chain n* is counted on.
    pub chain_hdvs: usize,
}

/// The layout at `share`: the CAV ids and the longest run of HDVs behind a CAV. `kinds` are
/// the followers' kinds in platoon order (the leader first on an open road).
pub fn layout(kinds: &[VehicleKind], share: Option<f64>) -> (Vec<usize>, usize) {
    let mut kinds = kinds.to_vec();
    if let Some(p) = share {
        let scope: Vec<usize> = (0..kinds.len())
            .filter(|&i| kinds[i] == VehicleKind::Hdv)
            .collect();
        let n = cav_count(p, scope.len());
        if n > 0 {
            for pos in even_positions(n, scope.len()) {
                kinds[scope[pos]] = VehicleKind::Cav;
            }
        }
    }
    let cavs: Vec<usize> = (0..kinds.len())
        .filter(|&i| kinds[i] == VehicleKind::Cav)
        .collect();
    let mut longest = 0;
    let mut run: Option<usize> = None;
    for k in &kinds {
        match k {
            VehicleKind::Cav => run = Some(0),
            VehicleKind::Hdv => {
                if let Some(r) = run.as_mut() {
                    *r += 1;
                    longest = longest.max(*r);
                }
            }
            VehicleKind::Leader => run = None,
        }
    }
    (cavs, longest)
}

/// Screens the grid at each share (`[None]`: the scenario as it is). `prepared` is the
/// scenario with its base seed: the population the frequency domain linearises.
pub fn screen(
    prepared: &Prepared,
    grid: &GainGrid,
    shares: &[Option<f64>],
    min_n_star: Option<usize>,
) -> Result<Screen, DesignError> {
    let loaded = &prepared.loaded;
    let omegas = stopgo_analysis::scenario_omegas(loaded)?;
    let vehicles = linearise_population(loaded, &prepared.population)?;
    let chain = gain_search_chain(loaded, &vehicles)?;
    let hdvs: Vec<LinearGains> = chain.hdvs.iter().map(|v| v.gains).collect();
    let input =
        |k1: &'_ [f64], k2: &'_ [f64], k3: &'_ [f64]| -> Result<GainSearchResult, DesignError> {
            gain_search(
                &GainSearchInput {
                    hdvs: &hdvs,
                    cav: chain.cav.gains,
                    eta: loaded.scenario.analysis.eta,
                    omega_rad_s: &omegas,
                    k1,
                    k2,
                    k3,
                },
                None,
            )
            .map_err(|e| DesignError::Usage(format!("{}: {e}", loaded.file)))
        };
    let search = input(&grid.k1, &grid.k2, &grid.k3)?;
    let kinds: Vec<VehicleKind> = prepared
        .population
        .vehicles
        .iter()
        .map(|v| v.kind)
        .collect();
    let best_index = search.best.map(|b| b.index);
    let mut candidates = Vec::new();
    let mut screened = 0;
    for &share in shares {
        let (cav_vehicles, hdvs_per_cav) = layout(&kinds, share);
        let required = min_n_star.unwrap_or(hdvs_per_cav);
        for (i1, &k1) in grid.k1.iter().enumerate() {
            for (i2, &k2) in grid.k2.iter().enumerate() {
                for (i3, &k3) in grid.k3.iter().enumerate() {
                    screened += 1;
                    let n_star = search.n_star[i1][i2][i3];
                    let passes = n_star >= 0 && n_star >= required as i32;
                    let is_best = best_index == Some([i1, i2, i3]);
                    if !(passes || is_best) {
                        continue;
                    }
                    // The one triple again: its fractional margin (the grid keeps integers).
                    let one = input(&[k1], &[k2], &[k3])?;
                    let b: Option<BestGains> = one.best;
                    let frequency = Frequency {
                        string_stable: n_star >= hdvs_per_cav as i32,
                        n_star,
                        n_stable: search.n_stable[i1][i2][i3],
                        n_safe: search.n_safe[i1][i2][i3],
                        n_star_frac: b.map_or(f64::NEG_INFINITY, |b| b.n_star_frac),
                        required_n_star: required,
                    };
                    candidates.push(Candidate {
                        id: candidates.len(),
                        k1,
                        k2,
                        k3,
                        penetration: share,
                        cav_vehicles: cav_vehicles.clone(),
                        hdvs_per_cav,
                        frequency,
                        screened_in: passes,
                        frequency_best: is_best,
                    });
                }
            }
        }
    }
    Ok(Screen {
        candidates,
        search,
        screened,
        chain_hdvs: chain.hdvs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use VehicleKind::{Cav as C, Hdv as H, Leader as L};

    #[test]
    fn layouts_count_the_hdvs_behind_each_cav() {
        assert_eq!(layout(&[L, C, H, H, H], None), (vec![1], 3));
        assert_eq!(layout(&[L, C, H, H, C, H], None), (vec![1, 4], 2));
        // HDVs ahead of every CAV are led by no CAV.
        assert_eq!(layout(&[L, H, C, H], None), (vec![2], 1));
        // A third of six HDVs: two new CAVs at scope positions 0 and 3.
        assert_eq!(
            layout(&[L, C, H, H, H, H, H, H], Some(1.0 / 3.0)),
            (vec![1, 2, 5], 2)
        );
    }
}
