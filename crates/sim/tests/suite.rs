//! The crate's integration tests as one test binary: each `tests/*.rs` would otherwise be
//! a binary of its own, linking the crate and all its dependencies again. Every file of
//! `tests/` is listed here (`cargo xtask test` fails when one is not).
// The files keep their own `mod common;`, as when each was a binary of its own.
#![allow(clippy::duplicate_mod)]

#[path = "consequences.rs"]
mod consequences;
#[path = "corridor.rs"]
mod corridor;
#[path = "cubicle.rs"]
mod cubicle;
#[path = "predict.rs"]
mod predict;
