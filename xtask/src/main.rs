//! `cargo xtask`: the project's automation, in Rust so that it needs nothing but cargo.
//!
//! Subcommands: `demo`, `test`, `help`. Later issues add benchmarks and generators; each
//! lives in its own module and is listed in [`USAGE`].

mod bench_configs;
mod bench_prm;
mod bench_task;
mod demo;
mod pddl;
mod tasks;
mod val;

use anyhow::{Result, bail};

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  demo     release build, then plan office c=4 with config4 at d=1.5 (target/demo/plan.json, plan.svg)
  test     every check: rustfmt, clippy (-D warnings), all tests (installs VAL under target/val/ if missing)
  gen-office  write domains/office/c{2,4,6,9}.pddl (--check: fail if they differ)
  bench-pddl  time parsing + checking a generated 1 MB PDDL problem (release)
  bench-task  A* (LM-cut, h_max, blind) on the 9-cubicle office vs brute force, then A* and GBFS on the shipped IPC-2002 instances with VAL and LPG-td beside ([SEED] [--time-limit S] [--max-nodes N] [--domain D] [--instance NAME] [--search astar|gbfs|lazy-gbfs] [--gbfs-heuristic ff|ff-plus-one|lama] [--no-exploration] [--no-goal-agenda] [--no-continuation] [--skip-office] [--skip-ipc])
  bench-prm   office roadmap build phases at d=1,1.5,2; exact vs BFS search, transfer vs EKF (release)
  bench-configs  the paper's section 5 experiments with the four plugins (--quick: one seed, c = 2, d = 1 and 1.5)
  help     this text
";

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("xtask: error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let command = args.next().unwrap_or_else(|| "help".to_owned());
    let rest: Vec<String> = args.collect();
    match command.as_str() {
        "demo" => demo::demo(&rest),
        "test" => tasks::test(&rest),
        "gen-office" => pddl::gen_office(&rest),
        "bench-pddl" => pddl::bench_pddl(&rest),
        "bench-task" => bench_task::bench_task(&rest),
        "bench-configs" => bench_configs::bench_configs(&rest),
        "bench-prm" => bench_prm::bench_prm(&rest),
        "help" | "-h" | "--help" => {
            print!("{USAGE}");
            Ok(())
        }
        other => bail!("unknown command `{other}`\n\n{USAGE}"),
    }
}
