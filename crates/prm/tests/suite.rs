//! The crate's integration tests as one test binary: each `tests/*.rs` would otherwise be
//! a binary of its own, linking the crate and all its dependencies again. Every file of
//! `tests/` is listed here (`cargo xtask test` fails when one is not).
// The files keep their own `mod common;`, as when each was a binary of its own.
#![allow(clippy::duplicate_mod)]

#[path = "instantiations.rs"]
mod instantiations;
#[path = "mission.rs"]
mod mission;
#[path = "mission_budget.rs"]
mod mission_budget;
#[path = "oracle.rs"]
mod oracle;
#[path = "passages.rs"]
mod passages;
#[path = "risk.rs"]
mod risk;
#[path = "roadmap.rs"]
mod roadmap;
#[path = "willow_map.rs"]
mod willow_map;
