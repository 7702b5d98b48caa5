//! `tmpnav check`: parse and check a domain and optionally a problem.

use crate::exit::Outcome;
use std::path::PathBuf;

/// Arguments of `tmpnav check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The PDDL domain file.
    #[arg(long)]
    pub domain: PathBuf,
    /// A PDDL problem file for the domain.
    #[arg(long)]
    pub problem: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `tmpnav check`.
pub fn run(args: Args) -> Outcome {
    let _ = args;
    eprintln!("error: not supported yet: the PDDL reader is being written (issue 2)");
    Outcome::InvalidInput
}
