//! Observers that write a run somewhere: the trajectory CSV, the MCAP log. They sit outside
//! the simulation core and see it only through [`Observer`](crate::observer::Observer).

pub mod csv;
pub mod mcap;
