//! `tmpnav`: task-motion planning for robot navigation in belief space.
//!
//! Each subcommand lives in its own module under `commands/`; this file only parses the
//! command line and maps outcomes to the exit codes documented in the README.

mod commands;
mod exit;
mod output;
mod values;

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

/// Task-motion planning for robot navigation in belief space.
#[derive(Debug, Parser)]
#[command(name = "tmpnav", version, about, long_about = None)]
struct Cli {
    /// Say only errors and results: no progress, no intermediate plans, no plugin log.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Say more: also the plugins' own log (for our plugins, the roadmap they built).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check a PDDL domain (and optionally a problem) and print a summary.
    Check(commands::check::Args),
    /// Plan for a PDDL domain and problem: plan on stdout, summary on stderr.
    Solve(commands::solve::Args),
    /// Validate a plan against a domain and problem and print its metric value.
    Validate(commands::validate::Args),
    /// Build a scenario's belief roadmap; print its size, free area and build times.
    Roadmap(commands::roadmap::Args),
    /// Task-motion planning with a motion-cost plugin: plan on stdout, costs on stderr.
    Plan(commands::plan::Args),
    /// List the motion-cost plugins found (or check the given ones).
    Plugins(commands::plugins::Args),
    /// Execute a plan.json many times with a simulated robot and an EKF (Monte Carlo).
    Simulate(commands::simulate::Args),
    /// Export a plan.json for a robot: Nav2 NavigateThroughPoses goals (YAML), waypoint CSV.
    Export(commands::export::Args),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(commands::completions::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            // clap prints help and version to stdout with success; real misuse is exit 2.
            let code = if err.use_stderr() {
                exit::Outcome::Usage
            } else {
                exit::Outcome::Success
            };
            let _ = err.print();
            return code.into();
        }
    };
    let verbosity = output::Verbosity::from_flags(cli.quiet, cli.verbose);
    let outcome = match cli.command {
        Command::Check(args) => commands::check::run(args),
        Command::Solve(args) => commands::solve::run(args, verbosity),
        Command::Validate(args) => commands::validate::run(args),
        Command::Roadmap(args) => commands::roadmap::run(args, verbosity),
        Command::Plan(args) => commands::plan::run(args, verbosity),
        Command::Plugins(args) => commands::plugins::run(args),
        Command::Simulate(args) => commands::simulate::run(args, verbosity),
        Command::Export(args) => commands::export::run(args, verbosity),
        Command::Completions(args) => commands::completions::run(args, &mut Cli::command()),
    };
    outcome.into()
}
