//! stopgo-runner (being written).
pub mod analysis;
pub mod leader;
pub mod observer;
pub mod platoon;
pub mod population;
pub mod prepare;
pub mod scenario;
pub mod simulation;
pub mod sink;
pub mod summary;
