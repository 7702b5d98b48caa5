//! `cargo xtask bench-task`: the task planner on the static office problem with all nine
//! cubicles (A* with LM-cut, h_max and blind), checked against brute force (release).

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

/// Run the benchmark; an optional argument is the generator seed.
pub fn bench_task(args: &[String]) -> Result<()> {
    if args.len() > 1 {
        bail!("`cargo xtask bench-task` takes at most one argument, a seed (got {args:?})");
    }
    if let Some(seed) = args.first()
        && seed.parse::<u64>().is_err()
    {
        bail!("the seed must be a non-negative integer (got `{seed}`)");
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root()).args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "tmpnav-task",
        "--example",
        "bench_task_office",
        "--",
    ]);
    cmd.args(args);
    run_step(
        "bench_task_office (release): A* on the 9-cubicle static office problem",
        cmd,
    )
}
