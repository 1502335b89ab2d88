//! stopgo-model: the optimal-velocity function, human driver models, CAV controllers,
//! parameter sampling, equilibria and linearisation (MODEL.md §1–4).
//!
//! (Being filled by the car-following models issue.)

pub mod linear_gains;
pub use linear_gains::LinearGains;
