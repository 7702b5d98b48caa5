//! `cargo xtask bench-prm`: the office roadmap build at d = 1, 1.5 and 2 — free area,
//! sampling, connection, edge drives and transfer matrices timed separately (best and median
//! of several fresh builds, on every core and on one); then at the last density one exact
//! search (config-4 costs) from S to every region next to the paper's BFS, and transfer
//! propagation against the step-by-step EKF over every edge (release).

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

/// Run the benchmark; optional arguments: scenario path, then densities.
pub fn bench_prm(args: &[String]) -> Result<()> {
    for density in args.iter().skip(1) {
        if density.parse::<f64>().is_err() {
            bail!("a density must be a number (got `{density}`)");
        }
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root()).args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "tmpnav-prm",
        "--example",
        "bench_prm_office",
        "--",
    ]);
    cmd.args(args);
    run_step(
        "bench_prm_office (release): the office roadmap build and searches",
        cmd,
    )
}
