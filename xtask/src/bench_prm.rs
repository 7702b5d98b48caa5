//! `cargo xtask bench-prm`: the office roadmap at d = 2 — sampling, connection, edge drives
//! and transfer matrices timed separately, one exact search (config-4 costs) from S to
//! every region next to the paper's BFS, and transfer propagation against the step-by-step
//! EKF over every edge (release).

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

/// Run the benchmark; optional arguments: scenario path and density.
pub fn bench_prm(args: &[String]) -> Result<()> {
    if args.len() > 2 {
        bail!("`cargo xtask bench-prm` takes at most a scenario path and a density (got {args:?})");
    }
    if let Some(density) = args.get(1)
        && density.parse::<f64>().is_err()
    {
        bail!("the density must be a number (got `{density}`)");
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root()).args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "tmpnav-prm",
        "--example",
        "bench_office",
        "--",
    ]);
    cmd.args(args);
    run_step("bench_office (release): the office roadmap at d = 2", cmd)
}
