//! `cargo xtask bench-configs [--quick]`: the paper's §5 experiments (DESIGN.md §7) on our
//! scenarios. Builds the four configuration plugins in release, then runs the in-process
//! benchmark binary of `tmpnav-bench` (it loads the plugins one after another through
//! `tmpnav-host`): markdown on stdout, JSON and SVG under `target/bench/`.

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root());
    cmd
}

/// Run the benchmark.
pub fn bench_configs(args: &[String]) -> Result<()> {
    if let Some(bad) = args.iter().find(|a| *a != "--quick") {
        bail!("`cargo xtask bench-configs` takes only --quick (got `{bad}`)");
    }
    let mut build = cargo();
    build.args(["build", "--release", "--quiet"]);
    for i in 1..=4 {
        build.args(["--package", &format!("tmpnav-plugin-config{i}")]);
    }
    run_step("cargo build --release (plugins config1-config4)", build)?;
    let mut bench = cargo();
    bench.args([
        "run",
        "--release",
        "--quiet",
        "--package",
        "tmpnav-bench",
        "--bin",
        "bench_configs",
        "--",
    ]);
    bench.args(args);
    // The binary finds the plugins by name; point it at the release builds.
    bench.env(
        "TMPNAV_PLUGIN_PATH",
        workspace_root().join("target/release"),
    );
    run_step(
        "bench_configs (in-process, plugins swapped at run time)",
        bench,
    )
}
