//! `tmpnav`: task-motion planning for robot navigation in belief space.
//!
//! Each subcommand lives in its own module under `commands/`; this file only parses the
//! command line and maps outcomes to the exit codes documented in the README.

mod commands;
mod exit;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Task-motion planning for robot navigation in belief space.
#[derive(Debug, Parser)]
#[command(name = "tmpnav", version, about, long_about = None)]
struct Cli {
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
    let outcome = match cli.command {
        Command::Check(args) => commands::check::run(args),
        Command::Solve(args) => commands::solve::run(args),
        Command::Validate(args) => commands::validate::run(args),
        Command::Roadmap(args) => commands::roadmap::run(args),
        Command::Plan(args) => commands::plan::run(args),
        Command::Plugins(args) => commands::plugins::run(args),
        Command::Simulate(args) => commands::simulate::run(args),
    };
    outcome.into()
}
