//! What [`trajectory_metrics`](crate::trajectory_metrics) and
//! [`read_trajectories`](crate::read_trajectories) read steps from: a CSV or an FCD reader.

use std::io::{BufRead, Read};

use crate::fcd_reader::FcdReader;
use crate::trajectory_error::TrajectoryError;
use crate::trajectory_reader::TrajectoryReader;
use crate::trajectory_step::TrajectoryStep;

/// A file read one time step at a time.
pub trait StepSource {
    /// The next step, `None` at the end.
    fn next_step(&mut self) -> Result<Option<TrajectoryStep<'_>>, TrajectoryError>;
    /// Vehicle ids in platoon order.
    fn vehicle_ids(&self) -> &[u64];
    /// The file's ids when they are names.
    fn vehicle_names(&self) -> Option<Vec<String>>;
    /// Steps read so far.
    fn steps(&self) -> u64;
    /// Whether spacings come from the file's own column where filled.
    fn has_spacing_column(&self) -> bool;
    /// Whether spacings come from positions in id order (not from an ordering by position).
    fn ordered_by_id(&self) -> bool;
    /// Whether each step names the vehicle each one follows (a `predecessor` column).
    fn has_predecessor_column(&self) -> bool {
        false
    }
    /// When who follows whom is decided by position at each step (SUMO's FCD): the slots
    /// front to back at the last step read. `None`: by the step's `predecessor`, else by
    /// slot order.
    fn front_to_back(&self) -> Option<&[usize]> {
        None
    }
}

impl<R: Read> StepSource for TrajectoryReader<R> {
    fn next_step(&mut self) -> Result<Option<TrajectoryStep<'_>>, TrajectoryError> {
        TrajectoryReader::next_step(self)
    }
    fn vehicle_ids(&self) -> &[u64] {
        TrajectoryReader::vehicle_ids(self)
    }
    fn vehicle_names(&self) -> Option<Vec<String>> {
        TrajectoryReader::vehicle_names(self)
    }
    fn steps(&self) -> u64 {
        TrajectoryReader::steps(self)
    }
    fn has_spacing_column(&self) -> bool {
        TrajectoryReader::has_spacing_column(self)
    }
    fn ordered_by_id(&self) -> bool {
        true
    }
    fn has_predecessor_column(&self) -> bool {
        TrajectoryReader::has_predecessor_column(self)
    }
}

impl<R: BufRead> StepSource for FcdReader<R> {
    fn next_step(&mut self) -> Result<Option<TrajectoryStep<'_>>, TrajectoryError> {
        FcdReader::next_step(self)
    }
    fn vehicle_ids(&self) -> &[u64] {
        FcdReader::vehicle_ids(self)
    }
    fn vehicle_names(&self) -> Option<Vec<String>> {
        Some(FcdReader::vehicle_names(self))
    }
    fn steps(&self) -> u64 {
        FcdReader::steps(self)
    }
    fn has_spacing_column(&self) -> bool {
        false
    }
    fn ordered_by_id(&self) -> bool {
        false
    }
    fn front_to_back(&self) -> Option<&[usize]> {
        Some(FcdReader::front_to_back(self))
    }
}
