//! Executes the mission search's plan ([`tmpnav_prm::mission`]: config-4 costs, without a
//! collision budget or with one for the whole mission, `budget=B`) in the simulator, beside its LQG-MP prediction, the way
//! `tmpnav simulate` executes a plan.json (readings after every step, collisions end a
//! run). The mission search is not reachable from `tmpnav plan` yet, so this is how its
//! plans are executed.
//!
//! `per-pruning`: the earlier ε rule of the search ([`tmpnav_prm::MissionOptions::per_pruning`]).
//!
//! Usage: `mission_execution SCENARIO DENSITY EPSILON RUNS SEED [per-pruning] [budget=B] TARGET... LAST`,
//! e.g. `mission_execution scenarios/office.json 1.5 0.5 1000 3 budget=0.1 c3 c4 c6 c9 l`.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use tmpnav_ekf::{TransferEstimator, UpdateAt};
use tmpnav_prm::{MissionOptions, MissionQuery, Prepared, Uncertainty, mission, scenario};
use tmpnav_sim::{Leg, Mission, MonteCarlo, PlannedNode, SimOptions, Simulator};
use tmpnav_world::Scenario;

fn run(args: &[String]) -> Result<()> {
    let [path, density, epsilon, runs, seed, goals @ ..] = args else {
        bail!(
            "usage: mission_execution SCENARIO DENSITY EPSILON RUNS SEED [per-pruning] [budget=B] TARGET... LAST"
        );
    };
    let (per_pruning, goals) = match goals.split_first() {
        Some((first, rest)) if first == "per-pruning" => (true, rest),
        _ => (false, goals),
    };
    let (budget, goals) = match goals.split_first() {
        Some((first, rest)) if first.starts_with("budget=") => (
            first["budget=".len()..].parse::<f64>().context("budget")?,
            rest,
        ),
        _ => (f64::INFINITY, goals),
    };
    let Some((last, targets)) = goals.split_last() else {
        bail!("name the last region");
    };
    let density: f64 = density.parse().context("DENSITY")?;
    let epsilon: f64 = epsilon.parse().context("EPSILON")?;
    let runs: usize = runs.parse().context("RUNS")?;
    let seed: u64 = seed.parse().context("SEED")?;
    let mut sc = Scenario::load(Path::new(path))?;
    sc.planner.set_density(density)?;
    let roadmap = scenario::roadmap(&sc)?;
    let prepared = Prepared::new(TransferEstimator::new(scenario::models(&sc))?, &roadmap)?
        .with_risk(std::sync::Arc::new(scenario::risk_model(&sc, &roadmap)));
    let region = |name: &String| {
        roadmap
            .region_index(name)
            .with_context(|| format!("no region `{name}`"))
    };
    let query = MissionQuery {
        start: roadmap.start,
        belief: scenario::start_belief(&sc),
        eta: sc.planner.eta,
        targets: targets.iter().map(region).collect::<Result<_>>()?,
        last: region(last)?,
        collision_budget: budget,
    };
    let options = MissionOptions {
        epsilon,
        per_pruning,
        ..MissionOptions::default()
    };
    let found = mission(&roadmap, &prepared, &Uncertainty, &query, &options)?;
    let Some(cost) = found.cost else {
        bail!(
            "no mission found ({} labels{}, {:.2} s)",
            found.stats.labels,
            if found.stats.cap_reached {
                ", label cap"
            } else {
                ""
            },
            found.stats.elapsed.as_secs_f64()
        );
    };
    println!(
        "{path}, d = {density}, ε = {epsilon}, budget {budget}: motion cost {cost:.6}, risk bound {:.4} ({} labels, {} merged, {:.2} s)",
        found.risk,
        found.stats.labels,
        found.merged,
        found.stats.elapsed.as_secs_f64()
    );
    let legs: Vec<Leg> = found
        .legs
        .iter()
        .map(|leg| Leg {
            action: format!("goto {}", roadmap.region_names[leg.region]),
            goal_region: roadmap.region_names[leg.region].clone(),
            nodes: leg
                .path
                .iter()
                .zip(&leg.beliefs)
                .map(|(&v, b)| PlannedNode {
                    position: roadmap.nodes[v].position,
                    covariance: Some(b.cov),
                })
                .collect(),
        })
        .collect();
    let plan = Mission {
        start: query.belief,
        legs,
    };
    let mut sim_options = SimOptions::from_scenario(&sc);
    sim_options.update_at = UpdateAt::Steps;
    let simulator = Simulator::new(&sc, plan.clone(), sim_options)?;
    let report = MonteCarlo {
        runs,
        seed,
        threads: None,
    }
    .execute(&simulator)?;
    let prediction = tmpnav_sim::predict(
        &sc,
        &plan,
        &tmpnav_sim::scenario_models(&sc),
        sim_options.step_length,
        sim_options.update_at,
        4000,
        seed,
    )?;
    let s = &report.summary;
    println!(
        "{runs} runs, seed {seed}: success {:.3} (predicted {:.3}), collision {:.3} (predicted {:.3}), mean NEES {:.3} [{:.3}, {:.3}]",
        s.success_rate,
        prediction.success,
        s.collision_rate,
        prediction.collision,
        s.nees_mean,
        s.nees_interval_95[0],
        s.nees_interval_95[1]
    );
    for (r, predicted) in s.regions.iter().zip(&prediction.collisions) {
        println!(
            "  leg {} → {:<4} on plan {:.3}, collided {:.3} (predicted {predicted:.3})",
            r.leg, r.region, r.on_plan_rate, r.collision_rate
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
