//! `tmpnav completions SHELL`: the shell completion script on stdout (clap_complete).

use crate::exit::Outcome;
use clap_complete::Shell;

/// Arguments of `tmpnav completions`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: Shell,
}

/// Run `tmpnav completions`: write the script for `shell` to stdout.
pub fn run(args: Args, command: &mut clap::Command) -> Outcome {
    let name = command.get_name().to_owned();
    clap_complete::generate(args.shell, command, name, &mut std::io::stdout());
    Outcome::Success
}
