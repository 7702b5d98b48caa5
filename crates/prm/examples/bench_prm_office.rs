//! The roadmap benchmark behind `cargo xtask bench-prm` (run it in release): the office
//! scenario's roadmap build at densities 1, 1.5 and 2 — free area, sampling, connection,
//! edge drives and transfer matrices timed separately, the best and the median of several
//! fresh builds, on every core and on one; then, at the last density, one exact search
//! (config-4 costs) from the start to every region next to the paper's BFS, and transfer
//! propagation against the step-by-step EKF over every edge.
//!
//! Usage: `bench_prm_office [SCENARIO] [DENSITY ...]` (defaults: scenarios/office.json, 1 1.5 2);
//! `BENCH_ROUNDS` (default 9) sets the builds per density, `BENCH_EPSILON` (default
//! 1e-9) and `BENCH_LABEL_CAP` (default 300000) the exact search's relative pruning slack
//! ε and label cap.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use tmpnav_ekf::{Belief, Estimator, Observations, StepEkf, TransferEstimator};
use tmpnav_prm::{
    ExactOptions, Prepared, Query, RegionOutcome, Roadmap, SearchResult, Uncertainty, bfs, exact,
    roadmap::default_threads, scenario,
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
            RegionOutcome::TooRisky { least_risk } => {
                println!("  {name:>4}: too risky (least collision risk {least_risk:.4})")
            }
            RegionOutcome::Unreached => println!("  {name:>4}: unreached"),
        }
    }
}

fn env_number<T: std::str::FromStr>(name: &str, default: T) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    match std::env::var(name) {
        Ok(v) => v.parse().map_err(|e| format!("{name} `{v}`: {e}")),
        Err(_) => Ok(default),
    }
}

fn load(path: &Path, density: f64) -> Result<Scenario, String> {
    let mut scenario = Scenario::load(path).map_err(|e| e.to_string())?;
    scenario
        .planner
        .set_density(density)
        .map_err(|e| e.to_string())?;
    Ok(scenario)
}

/// CPU time this thread has run (Linux `/proc/thread-self/schedstat`), for timings that the
/// other processes on a loaded machine do not inflate; `None` elsewhere.
fn thread_cpu_time() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

/// One fresh build's phase times (the scenario is reloaded so its cached free area is not).
#[derive(Clone, Copy)]
struct Phases {
    free_area: Duration,
    sampling: Duration,
    connection: Duration,
    drives: Duration,
    /// What a plugin's `create` pays: the build and the (lazy) estimator data.
    create: Duration,
    /// Preparing every edge's transfer afterwards.
    transfers: Duration,
    /// CPU time of `create` on this thread (all of it when built on one thread).
    create_cpu: Option<Duration>,
}

fn one_build(path: &Path, density: f64, threads: usize) -> Result<(Phases, Roadmap), String> {
    let scenario = load(path, density)?;
    let clock = Instant::now();
    let _ = scenario.world.free_area(scenario.planning_radius());
    let free_area = clock.elapsed();
    let config = scenario::roadmap_config(&scenario);
    let cpu = thread_cpu_time();
    let clock = Instant::now();
    let roadmap = Roadmap::build_with_threads(
        &scenario,
        &config,
        scenario::start_position(&scenario),
        threads,
    )
    .map_err(|e| e.to_string())?;
    let transfer =
        TransferEstimator::new(scenario::models(&scenario)).map_err(|e| e.to_string())?;
    let prepared = Prepared::new(transfer, &roadmap).map_err(|e| e.to_string())?;
    let create = clock.elapsed();
    let create_cpu = thread_cpu_time()
        .zip(cpu)
        .map(|(after, before)| after - before);
    let clock = Instant::now();
    prepared
        .prepare_all_with_threads(&roadmap, threads)
        .map_err(|e| e.to_string())?;
    let transfers = clock.elapsed();
    let t = roadmap.timings;
    Ok((
        Phases {
            free_area,
            sampling: t.sampling,
            connection: t.connection,
            drives: t.observations,
            create,
            transfers,
            create_cpu,
        },
        roadmap,
    ))
}

/// Best and median (ms) of one phase over the rounds.
fn best_median(rounds: &[Phases], phase: impl Fn(&Phases) -> Duration) -> (f64, f64) {
    let mut v: Vec<f64> = rounds.iter().map(|p| ms(phase(p))).collect();
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2])
}

fn bench_builds(path: &Path, densities: &[f64], rounds: usize) -> Result<(), String> {
    let all = default_threads();
    println!(
        "roadmap build of {}: best / median of {rounds} fresh builds (ms), on {all} threads and on 1",
        path.display()
    );
    println!(
        "{:>5} {:>6} {:>7} | {:>15} {:>15} {:>15} {:>15} {:>15} | {:>15} {:>15} | {:>15} {:>15}",
        "d",
        "nodes",
        "edges",
        "free area",
        "sampling",
        "connection",
        "edge drives",
        "create (lazy)",
        "create, 1 thr",
        "CPU, 1 thr",
        "all transfers",
        "transfers, 1 thr"
    );
    for &density in densities {
        let mut parallel = Vec::with_capacity(rounds);
        let mut serial = Vec::with_capacity(rounds);
        let mut size = (0, 0);
        for _ in 0..rounds.max(1) {
            let (phases, roadmap) = one_build(path, density, all)?;
            size = (roadmap.nodes.len(), roadmap.edges.len());
            parallel.push(phases);
            serial.push(one_build(path, density, 1)?.0);
        }
        let cell = |(best, median): (f64, f64)| format!("{best:6.2} / {median:6.2}");
        println!(
            "{density:>5} {:>6} {:>7} | {:>15} {:>15} {:>15} {:>15} {:>15} | {:>15} {:>15} | {:>15} {:>15}",
            size.0,
            size.1,
            cell(best_median(&parallel, |p| p.free_area)),
            cell(best_median(&parallel, |p| p.sampling)),
            cell(best_median(&parallel, |p| p.connection)),
            cell(best_median(&parallel, |p| p.drives)),
            cell(best_median(&parallel, |p| p.create)),
            cell(best_median(&serial, |p| p.create)),
            if serial.iter().all(|p| p.create_cpu.is_some()) {
                cell(best_median(&serial, |p| p.create_cpu.unwrap_or_default()))
            } else {
                "n/a".to_owned()
            },
            cell(best_median(&parallel, |p| p.transfers)),
            cell(best_median(&serial, |p| p.transfers)),
        );
    }
    println!(
        "(sampling includes the free area; create = sampling + connection + edge drives + lazy \
         estimator data; CPU = the one-thread create's CPU time, which a loaded machine does not \
         inflate; all transfers = preparing every edge afterwards, as an exact search does)"
    );
    Ok(())
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "scenarios/office.json".into()),
    );
    let mut densities = args
        .map(|d| d.parse().map_err(|e| format!("density `{d}`: {e}")))
        .collect::<Result<Vec<f64>, String>>()?;
    if densities.is_empty() {
        densities = vec![1.0, 1.5, 2.0];
    }
    let rounds: usize = env_number("BENCH_ROUNDS", 9)?;
    bench_builds(&path, &densities, rounds)?;

    let density = densities[densities.len() - 1];
    let scenario = load(&path, density)?;
    let config = scenario::roadmap_config(&scenario);
    let models = scenario::models(&scenario);
    let roadmap = Roadmap::build(&scenario, &config, scenario::start_position(&scenario))
        .map_err(|e| e.to_string())?;
    println!(
        "\nsearches at density {density}: {} nodes, {} connections ({} directed edges), step {} m, update at {:?}",
        roadmap.nodes.len(),
        roadmap.connection_count(),
        roadmap.edges.len(),
        config.step_length,
        config.update_at
    );

    let transfer = TransferEstimator::new(models).map_err(|e| e.to_string())?;
    let prepared = Prepared::new(transfer, &roadmap).map_err(|e| e.to_string())?;
    prepared.prepare_all(&roadmap).map_err(|e| e.to_string())?;

    let query = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&scenario),
        eta: scenario.planner.eta,
        targets: None,
        collision_budget: f64::INFINITY,
    };
    let label_cap: usize = env_number("BENCH_LABEL_CAP", 300_000)?;
    let epsilon: f64 = env_number("BENCH_EPSILON", tmpnav_prm::DEFAULT_EPSILON)?;
    let options = ExactOptions { label_cap, epsilon };
    println!("exact search: epsilon {epsilon}, label cap {label_cap}");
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
        fast = beliefs
            .iter()
            .enumerate()
            .map(|(id, b)| prepared.propagate(&roadmap, b, id))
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
            eprintln!("bench_prm_office: error: {e}");
            ExitCode::FAILURE
        }
    }
}
