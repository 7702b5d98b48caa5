//! One module per `tmpnav` subcommand.

pub mod check;
