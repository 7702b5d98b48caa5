//! The crate's integration tests as one test binary: each `tests/*.rs` would otherwise be
//! a binary of its own, linking the crate and all its dependencies again. Every file of
//! `tests/` is listed here (`cargo xtask test` fails when one is not).

#[path = "configs.rs"]
mod configs;
#[path = "family.rs"]
mod family;
#[path = "oracle.rs"]
mod oracle;
