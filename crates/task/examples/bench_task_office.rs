//! Benchmark of the task planner alone (run by `cargo xtask bench-task`): the office
//! domain with a static distance table instead of the motion-cost attachment, all nine
//! cubicles requested, solved optimally with each admissible heuristic and checked against
//! the brute-force optimum over the 9! visiting orders.
//!
//! Usage: `bench_task_office [SEED]` (default seed 9).

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Options, Outcome, SearchKind};

fn main() -> std::process::ExitCode {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(9);
    let office = common::Office::random(seed, 9);
    let domain_path = common::domain_path("office_static.pddl");
    let domain_text = match std::fs::read_to_string(&domain_path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cannot read {}: {e}", domain_path.display());
            return std::process::ExitCode::FAILURE;
        }
    };
    let (domain, problem) = match (
        tmpnav_pddl::parse_domain(&domain_text, "office_static.pddl"),
        tmpnav_pddl::parse_problem(&office.problem(true), "office-9.pddl"),
    ) {
        (Ok(d), Ok(p)) => (d, p),
        _ => {
            eprintln!("the generated office problem does not parse");
            return std::process::ExitCode::FAILURE;
        }
    };
    let started = Instant::now();
    let optimum = office.brute_force(&|d, _| d);
    let brute = started.elapsed();
    println!(
        "office-static, 9 of 9 cubicles (seed {seed}); brute force over 9! orders: {optimum:.3} in {:.3}s",
        brute.as_secs_f64()
    );
    println!(
        "{:<8} {:>10} {:>10} {:>10} {:>10} {:>9} {:>8}",
        "h", "cost", "expanded", "generated", "evaluated", "time_s", "optimal"
    );
    let mut ok = true;
    for h in [
        HeuristicKind::LmCut,
        HeuristicKind::HMax,
        HeuristicKind::Blind,
    ] {
        let options = Options {
            search: SearchKind::AStar,
            heuristic: h,
            ..Options::default()
        };
        let started = Instant::now();
        let solved = tmpnav_task::solve(&domain, &problem, None, &options);
        let total = started.elapsed();
        match solved {
            Ok((_, result)) => match result.outcome {
                Outcome::Solved { plan, .. } => {
                    let matches = (plan.metric - optimum).abs() < 1e-6;
                    ok &= matches;
                    println!(
                        "{:<8} {:>10.3} {:>10} {:>10} {:>10} {:>9.3} {:>8}",
                        result.heuristic,
                        plan.metric,
                        result.stats.expanded,
                        result.stats.generated,
                        result.stats.evaluated,
                        total.as_secs_f64(),
                        if matches { "yes" } else { "NO" }
                    );
                }
                other => {
                    ok = false;
                    println!("{h:?}: not solved: {other:?}");
                }
            },
            Err(e) => {
                ok = false;
                println!("{h:?}: error: {e}");
            }
        }
    }
    if ok {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
