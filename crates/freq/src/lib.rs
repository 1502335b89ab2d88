//! stopgo-freq: frequency-domain string stability of a mixed platoon (docs/model.md §4–5).
//!
//! What it answers, from the linearised gains ([`LinearGains`]) of each follower:
//!
//! - the transfer function `T(jω)` of a delayed human driver or a CAV
//!   ([`transfer_function`]), its closed forms eq. 20 / eq. 27, `|1 − T_A|`;
//! - where a follower amplifies waves: `F(ω)` of eq. 21 ([`stability_margin()`]), the exact
//!   unstable bands and critical frequency `ω_c` ([`critical_frequency()`]), and the paper's
//!   eq. 25, which is only an upper bound on `ω_c` ([`eq25_bound()`]);
//! - whether a vehicle's own loop is stable, and up to which delay ([`local_stability()`],
//!   docs/model.md §5b): without it no `|T|` describes a steady state;
//! - whether a CAV controller is admissible: eq. 39–40 ([`is_feasible`]);
//! - how many HDVs one CAV keeps string stable (`n_stable`) and within the spacing budget
//!   (`n_safe`), frequency by frequency and at worst (`n*`) ([`chain_counts()`],
//!   [`analyze_platoon`] for the whole `analyze --json` document);
//! - the gain search of the paper's Fig. 2 ([`gain_search()`]).
//!
//! Any model the model crate linearises works (OVM, FVDM, IDM, linear, ACC, CACC with its
//! feed-forward `ka`), not only the paper's. Natural logs, SI units, rad/s.
//!
//! ```
//! use stopgo_freq::{chain_counts, critical_frequency, geomspace, is_feasible};
//! use stopgo_model::LinearGains;
//!
//! // The mean human driver of docs/model.md §7: FVDM α = 0.04, β = 0.185, V' = 1.19685, τ = 1 s.
//! let hdv = LinearGains { k1: 0.04 * 1.196848834867331, k2: 0.04, k3: 0.185,
//!                         lambda2_s: 0.0, tau_s: 1.0, ka: 0.0, actuator_lag_s: 0.0 };
//! let crit = critical_frequency(&hdv)?;
//! assert!((crit.omega_critical_rad_s - 0.3615263342612101).abs() < 1e-9);
//!
//! // The paper's optimum CAV (k1 = 0, k2 = η k3) in front of 60 such drivers.
//! let cav = LinearGains { k1: 0.0, k2: 1.0, k3: 0.5, lambda2_s: 1.125, tau_s: 0.0, ka: 0.0, actuator_lag_s: 0.0 };
//! assert!(is_feasible(&cav));
//! let omega = geomspace(0.001, 2.0, 500)?;
//! let counts = chain_counts(&cav, &vec![hdv; 60], 2.0, &omega)?;
//! assert_eq!(counts.n_star, 2);
//! # Ok::<(), stopgo_freq::FreqError>(())
//! ```

pub mod chain_counts;
pub mod complex;
pub mod critical_frequency;
pub mod eq25_bound;
pub mod error;
pub mod feasibility;
pub mod frequency_grid;
pub mod gain_range;
pub mod gain_search;
pub mod gains_check;
pub mod local_stability;
pub mod platoon_analysis;
pub mod prefix_count;
pub mod stability_margin;
pub mod transfer_function;

pub use chain_counts::{chain_counts, counts_from_logs, ChainCounts, ChainLogs};
pub use complex::Complex;
pub use critical_frequency::{critical_frequency, CriticalFrequency};
pub use eq25_bound::{eq25_bound, Eq25Bound, Eq25Status};
pub use error::FreqError;
pub use feasibility::{eq39_lhs, is_feasible};
pub use frequency_grid::{check_omegas, geomspace, FrequencyGrid};
pub use gain_range::{
    check_gain_grid, even_value, even_values, parse_gain_range, MAX_GAIN_GRID_POINTS,
};
pub use gain_search::{gain_search, BestGains, GainSearchInput, GainSearchResult, TIE_BREAK};
pub use gains_check::check_gains;
pub use local_stability::{local_stability, LocalStability};
pub use platoon_analysis::{
    analyze_platoon, CavAnalysis, ChainAnalysis, HdvAnalysis, PlatoonAnalysis, PlatoonVehicle,
    VehicleKind,
};
pub use prefix_count::{prefix_count, PrefixCount};
pub use stability_margin::{scan_upper_bound_rad_s, stability_margin};
pub use stopgo_model::LinearGains;
pub use transfer_function::{
    abs_one_minus_t, abs_t, cumulative_transfer, mag2_eq20, mag2_eq27, one_minus_t,
    split_delay_parts, t_cav, t_hdv, transfer,
};
