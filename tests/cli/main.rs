//! End-to-end tests of the `tether` binary, one module per command: exit codes,
//! messages, JSON, and the transcripts of the README and the book.
//!
//! The modules that read Rerun recordings, or check the default build's
//! transcripts and golden files (which list the traces), are compiled with the
//! `rerun` feature (the default); a build without it runs `without_rerun` in
//! their place, which checks that every recording flag is refused.

mod bench;
mod campaign;
#[cfg(feature = "rerun")]
mod certify;
mod class_decision;
mod common;
mod design;
mod design_limits;
mod edges;
mod flags;
mod hardening;
mod method_table;
mod module_order;
mod peak_scenarios;
mod reproduce;
#[cfg(feature = "rerun")]
mod rrd;
mod sim;
mod sweep;
#[cfg(feature = "rerun")]
mod transcripts;
mod verify;
#[cfg(feature = "rerun")]
mod verify_search;
#[cfg(not(feature = "rerun"))]
mod without_rerun;
