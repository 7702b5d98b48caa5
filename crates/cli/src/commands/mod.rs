//! One module per `tmpnav` subcommand.

pub mod check;
pub mod plan;
pub mod plugins;
pub mod roadmap;
pub mod simulate;
pub mod solve;
pub mod validate;
