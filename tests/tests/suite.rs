//! The crate's integration tests as one test binary: each `tests/*.rs` would otherwise be
//! a binary of its own, linking the crate and all its dependencies again. Every file of
//! `tests/` is listed here (`cargo xtask test` fails when one is not).
// The files keep their own `mod common;`, as when each was a binary of its own.
#![allow(clippy::duplicate_mod)]

#[path = "crash.rs"]
mod crash;
#[path = "determinism.rs"]
mod determinism;
#[path = "faults.rs"]
mod faults;
#[path = "faults_scenarios.rs"]
mod faults_scenarios;
#[path = "limits.rs"]
mod limits;
#[path = "plugins.rs"]
mod plugins;
#[path = "simulate.rs"]
mod simulate;
