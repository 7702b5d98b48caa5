//! The roadmap benchmark behind `cargo xtask bench-prm` (run it in release): the office
//! scenario at density 2 — sampling, connection, edge drives and transfer matrices timed
//! separately; one exact search (config-4 costs) from the start to every region, next to
//! the paper's BFS; and transfer propagation against the step-by-step EKF over every edge.
//!
//! Usage: `bench_office [SCENARIO] [DENSITY]` (defaults: scenarios/office.json, 2);
//! `BENCH_TOLERANCE` (default 1e-2) and `BENCH_LABEL_CAP` (default 300000) set the exact
//! search's dominance tolerance and label cap.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use tmpnav_ekf::{Belief, Estimator, Observations, StepEkf, TransferEstimator};
use tmpnav_prm::{
    ExactOptions, Prepared, Query, RegionOutcome, Roadmap, SearchResult, Uncertainty, bfs, exact,
    scenario,
};
use tmpnav_world::Scenario;

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn print_result(name: &str, roadmap: &Roadmap, result: &SearchResult) {
    println!(
        "{name}: {:.2} ms, {} labels, {} expansions, {} propagations, {} dominated, {} superseded{}",
        ms(result.stats.elapsed),
        result.stats.labels,
        result.stats.expansions,
        result.stats.propagations,
        result.stats.dominated,
        result.stats.superseded,
        if result.stats.cap_reached {
            ", LABEL CAP REACHED"
        } else {
            ""
        }
    );
    for (r, outcome) in result.outcomes.iter().enumerate() {
        let name = &roadmap.region_names[r];
        match outcome {
            RegionOutcome::Feasible(a) => println!(
                "  {name:>4}: cost {:8.4}  goal trace {:.4}  {} nodes in walk",
                a.cost,
                a.goal_trace,
                a.path.len()
            ),
            RegionOutcome::Infeasible { best_goal_trace } => {
                println!("  {name:>4}: infeasible (least goal trace {best_goal_trace:.4})")
            }
            RegionOutcome::Unreached => println!("  {name:>4}: unreached"),
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "scenarios/office.json".into()),
    );
    let density: f64 = match args.next() {
        Some(d) => d.parse().map_err(|e| format!("density `{d}`: {e}"))?,
        None => 2.0,
    };
    let mut scenario = Scenario::load(&path).map_err(|e| e.to_string())?;
    scenario
        .planner
        .set_density(density)
        .map_err(|e| e.to_string())?;
    let config = scenario::roadmap_config(&scenario);
    let models = scenario::models(&scenario);

    let clock = Instant::now();
    let free_area = scenario.free_area();
    let free_area_time = clock.elapsed();
    let roadmap = Roadmap::build(&scenario, &config, scenario::start_position(&scenario))
        .map_err(|e| e.to_string())?;
    println!(
        "{}: free area {:.1} m², density {density}, {} nodes, {} connections ({} directed edges), step {} m, update at {:?}",
        path.display(),
        free_area,
        roadmap.nodes.len(),
        roadmap.connection_count(),
        roadmap.edges.len(),
        config.step_length,
        config.update_at
    );
    let steps: usize = roadmap.edges.iter().map(|e| e.drive.steps()).sum();
    let t = roadmap.timings;
    println!(
        "sampling      {:8.2} ms (free area {:.2} ms of it)",
        ms(t.sampling),
        ms(free_area_time)
    );
    println!(
        "connection    {:8.2} ms (k-nearest/radius + swept-disc collision checks)",
        ms(t.connection)
    );
    println!(
        "edge drives   {:8.2} ms (steps and landmark visibility, {steps} steps)",
        ms(t.observations)
    );

    let transfer = TransferEstimator::new(models).map_err(|e| e.to_string())?;
    let clock = Instant::now();
    let prepared = Prepared::new(transfer, &roadmap).map_err(|e| e.to_string())?;
    println!(
        "transfers     {:8.2} ms ({} edges)",
        ms(clock.elapsed()),
        roadmap.edges.len()
    );

    let query = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&scenario),
        eta: scenario.planner.eta,
        targets: None,
    };
    let label_cap: usize = match std::env::var("BENCH_LABEL_CAP") {
        Ok(v) => v
            .parse()
            .map_err(|e| format!("BENCH_LABEL_CAP `{v}`: {e}"))?,
        Err(_) => 300_000,
    };
    let tolerance: f64 = match std::env::var("BENCH_TOLERANCE") {
        Ok(v) => v
            .parse()
            .map_err(|e| format!("BENCH_TOLERANCE `{v}`: {e}"))?,
        // With the library's near-exact 1e-9 the office search at d = 2 runs into any
        // reasonable label cap (loops that shave ever less off Σ); 1e-2 m² finishes.
        Err(_) => 1e-2,
    };
    let options = ExactOptions {
        label_cap,
        tolerance,
    };
    println!("exact search: tolerance {tolerance:e}, label cap {label_cap}");
    let result =
        exact(&roadmap, &prepared, &Uncertainty, &query, &options).map_err(|e| e.to_string())?;
    print_result("exact (config 4: c_Σ + c_Σg)", &roadmap, &result);
    let baseline = bfs(&roadmap, &prepared, &Uncertainty, &query).map_err(|e| e.to_string())?;
    print_result("bfs (the paper's)", &roadmap, &baseline);

    // Propagation over every edge, once per edge, from the start covariance with the
    // start heading (so most edges begin with a turn).
    let ekf = StepEkf::new(models, Observations::MaximumLikelihood).map_err(|e| e.to_string())?;
    let beliefs: Vec<Belief> = roadmap
        .edges
        .iter()
        .map(|e| {
            let mut b = query.belief;
            b.mean.x = e.drive.from.x;
            b.mean.y = e.drive.from.y;
            b
        })
        .collect();
    let rounds = 5;
    let clock = Instant::now();
    let mut fast = Vec::new();
    for _ in 0..rounds {
        fast = roadmap
            .edges
            .iter()
            .zip(&beliefs)
            .zip(&prepared.edges)
            .map(|((e, b), t)| prepared.estimator.propagate(b, &e.drive, t))
            .collect();
    }
    let fast_time = clock.elapsed() / rounds;
    let clock = Instant::now();
    let mut slow = Vec::new();
    for _ in 0..rounds {
        slow = roadmap
            .edges
            .iter()
            .zip(&beliefs)
            .map(|(e, b)| ekf.propagate(b, &e.drive, &()))
            .collect();
    }
    let slow_time = clock.elapsed() / rounds;
    let worst = fast
        .iter()
        .zip(&slow)
        .map(|(a, b)| (a.cov - b.cov).abs().max() / b.cov.abs().max())
        .fold(0.0_f64, f64::max);
    println!(
        "propagation over {} edges: transfer {:.3} ms, step-by-step EKF {:.3} ms, ratio {:.1}x; worst relative difference {worst:.1e}",
        roadmap.edges.len(),
        ms(fast_time),
        ms(slow_time),
        slow_time.as_secs_f64() / fast_time.as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench_office: error: {e}");
            ExitCode::FAILURE
        }
    }
}
