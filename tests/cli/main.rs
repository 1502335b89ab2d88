//! The end-to-end tests: the `stopgo` binary run as a user runs it, one module per command or
//! topic. One test binary rather than one per file, so the suite links once.
//! (`tests/hardening_fuzz.rs` stays apart: its counting global allocator would measure every
//! test of the binary it is in.)

mod common;

mod analyze;
mod calibrate;
mod conventions;
mod corpus;
mod cut_in;
mod design;
mod determinism;
mod doc_commands;
mod ensemble;
mod faults;
mod flags;
mod imperfections;
mod k1_zero_drift;
mod live;
mod metrics;
mod plot;
mod reference_time_domain;
mod run;
mod standstill_spacing;
mod summary;
mod sumo;
mod sweep;
mod validate;
mod verdicts;
