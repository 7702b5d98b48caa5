//! The crate's integration tests as one test binary: each `tests/*.rs` would otherwise be
//! a binary of its own, linking the crate and all its dependencies again. Every file of
//! `tests/` is listed here (`cargo xtask test` fails when one is not).
// The files keep their own `mod common;`, as when each was a binary of its own.
#![allow(clippy::duplicate_mod)]

#[path = "alternatives.rs"]
mod alternatives;
#[path = "anytime.rs"]
mod anytime;
#[path = "attachment.rs"]
mod attachment;
#[path = "corpus.rs"]
mod corpus;
#[path = "goal_agenda.rs"]
mod goal_agenda;
#[path = "landmarks.rs"]
mod landmarks;
#[path = "numeric_heuristic.rs"]
mod numeric_heuristic;
#[path = "office.rs"]
mod office;
#[path = "plan_improvement.rs"]
mod plan_improvement;
#[path = "reasonable_orderings.rs"]
mod reasonable_orderings;
#[path = "schedule.rs"]
mod schedule;
#[path = "schedule_continuation.rs"]
mod schedule_continuation;
#[path = "semantics.rs"]
mod semantics;
#[path = "stepwise.rs"]
mod stepwise;
