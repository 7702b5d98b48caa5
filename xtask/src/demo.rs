//! `cargo xtask demo`: the paper's office scenario end to end. Builds the CLI and the four
//! configuration plugins in release, then plans c = 4 with config4 at d = 1.5: the plan on
//! stdout, the costs on stderr, `target/demo/plan.json` and `target/demo/plan.svg`.

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root());
    cmd
}

/// Run the demo.
pub fn demo(args: &[String]) -> Result<()> {
    if let Some(extra) = args.first() {
        bail!("`cargo xtask demo` takes no arguments (got `{extra}`)");
    }
    let mut build = cargo();
    build.args(["build", "--release", "--quiet", "--package", "tmpnav-cli"]);
    for i in 1..=4 {
        build.args(["--package", &format!("tmpnav-plugin-config{i}")]);
    }
    run_step(
        "cargo build --release (tmpnav and plugins config1-config4)",
        build,
    )?;

    let root = workspace_root();
    let out = root.join("target/demo");
    std::fs::create_dir_all(&out)?;
    let mut plan = Command::new(root.join("target/release/tmpnav"));
    plan.current_dir(&root).args([
        "plan",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c4.pddl",
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        "config4",
        "--density",
        "1.5",
        "--out",
        "target/demo/plan.json",
        "--svg",
        "target/demo/plan.svg",
    ]);
    run_step(
        "tmpnav plan: office, c = 4, config4, d = 1.5 -> target/demo/plan.json, plan.svg",
        plan,
    )
}
