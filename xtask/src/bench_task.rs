//! `cargo xtask bench-task`: the task planner on the static office problem with all nine
//! cubicles (A* with LM-cut, h_max and blind, checked against brute force), then on the
//! IPC-2002 instances the repository ships (A* and greedy best-first search, a time limit
//! per instance, VAL on every plan, LPG-td's measured figures beside them). Release; not
//! part of `cargo xtask test`.

use crate::tasks::{run_step, workspace_root};
use anyhow::{Result, bail};
use std::process::Command;

/// Run the benchmark. Arguments: an optional seed (office), then `--time-limit SECS`,
/// `--max-nodes N`, `--domain SUBSTRING`, `--instance NAME`, `--search astar|gbfs|lazy-gbfs`,
/// `--gbfs-heuristic ff|ff-plus-one|lama` (IPC-2002), `--skip-office`, `--skip-ipc`.
pub fn bench_task(args: &[String]) -> Result<()> {
    let mut seed: Option<&String> = None;
    let mut ipc_args: Vec<String> = Vec::new();
    let (mut office, mut ipc) = (true, true);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--skip-office" => office = false,
            "--skip-ipc" => ipc = false,
            "--no-exploration" | "--no-goal-agenda" | "--no-continuation" => {
                ipc_args.push(a.clone())
            }
            "--time-limit" | "--max-nodes" | "--domain" | "--instance" | "--search"
            | "--gbfs-heuristic" => {
                let Some(v) = it.next() else {
                    bail!("`{a}` needs a value");
                };
                ipc_args.extend([a.clone(), v.clone()]);
            }
            s if seed.is_none() && s.parse::<u64>().is_ok() => seed = Some(a),
            other => bail!(
                "`cargo xtask bench-task` takes [SEED] [--time-limit SECS] [--max-nodes N] [--domain SUBSTRING] \
                 [--instance NAME] [--search astar|gbfs|lazy-gbfs] [--gbfs-heuristic ff|ff-plus-one|lama] [--no-exploration] \
                 [--no-goal-agenda] [--no-continuation] [--skip-office] [--skip-ipc] (got `{other}`; the seed must be a non-negative integer)"
            ),
        }
    }
    let example = |name: &str| {
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
        cmd.current_dir(workspace_root()).args([
            "run",
            "--quiet",
            "--release",
            "-p",
            "tmpnav-task",
            "--example",
            name,
            "--",
        ]);
        cmd
    };
    if office {
        let mut cmd = example("bench_task_office");
        cmd.args(seed);
        run_step(
            "bench_task_office (release): A* on the 9-cubicle static office problem",
            cmd,
        )?;
    }
    if ipc {
        let mut cmd = example("bench_task_ipc");
        cmd.args(&ipc_args);
        run_step(
            "bench_task_ipc (release): A* and GBFS on the shipped IPC-2002 instances, VAL, LPG-td beside",
            cmd,
        )?;
    }
    Ok(())
}
