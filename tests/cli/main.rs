//! End-to-end tests of the `tether` binary, one module per command: exit codes,
//! messages, JSON, and the transcripts of the README and the book.

mod bench;
mod campaign;
mod certify;
mod class_decision;
mod common;
mod design;
mod design_limits;
mod edges;
mod flags;
mod hardening;
mod method_table;
mod peak_scenarios;
mod reproduce;
mod rrd;
mod sim;
mod sweep;
mod transcripts;
mod verify;
mod verify_search;
