//! One module per `tmpnav` subcommand.

pub mod check;
pub mod solve;
pub mod validate;
