//! How large the exact search's work and the Pareto alternatives are on a scenario: per
//! region, from the start belief, with config-4 costs and the belief plugin's defaults
//! as they were when this example was written (collision budget 0.2, the then default,
//! kept so its figures stay comparable; label cap 200,000), the cheapest-walk search's
//! labels and time, then the Pareto search's labels, front size and time under an
//! absolute ceiling of 1, 1.1 and 1.25 times the cheapest cost and under the plugin's
//! relative ceiling
//! (`pareto_ceiling` 2). A task search makes every front walk a successor of the action,
//! so the front size is its branching per navigation action. (The walk counts are
//! `pareto_with`'s fronts; the plugin also offers the cheapest walk when no front walk
//! covers it, so a front of 0 at a ceiling of 1 x cheapest is 1 alternative there.)
//!
//! Usage: `front_sizes [SCENARIO] [DENSITY] [EPSILON ...]` (defaults:
//! scenarios/office.json, 0.5, 0.1 and 0.5).

use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use tmpnav_ekf::TransferEstimator;
use tmpnav_prm::{
    CostFloors, ExactOptions, FrontCeiling, Prepared, Query, Uncertainty, exact_with, pareto_with,
    scenario,
};
use tmpnav_world::Scenario;

/// The collision budget of the searches measured (the exact search's default until there
/// was none).
const COLLISION_BUDGET: f64 = 0.2;

fn run(path: &Path, density: f64, epsilons: &[f64]) -> Result<(), String> {
    let mut sc = Scenario::load(path).map_err(|e| e.to_string())?;
    sc.planner.set_density(density).map_err(|e| e.to_string())?;
    let roadmap = scenario::roadmap(&sc).map_err(|e| e.to_string())?;
    let models = scenario::models(&sc);
    let risk = Arc::new(scenario::risk_model(&sc, &roadmap));
    let prepared = Prepared::new(
        TransferEstimator::new(models).map_err(|e| e.to_string())?,
        &roadmap,
    )
    .map_err(|e| e.to_string())?
    .with_risk(risk);
    prepared.prepare_all(&roadmap).map_err(|e| e.to_string())?;
    let floors = CostFloors::new(&roadmap, &prepared, &Uncertainty)
        .with_turns(&roadmap, &prepared)
        .with_history(
            &roadmap,
            &prepared,
            &Uncertainty,
            tmpnav_prm::roadmap::default_threads(),
        );
    println!(
        "{}, density {density}: {} nodes, {} edges",
        path.display(),
        roadmap.nodes.len(),
        roadmap.edges.len()
    );
    let mut query = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&sc),
        eta: sc.planner.eta,
        targets: None,
        collision_budget: COLLISION_BUDGET,
    };
    for &epsilon in epsilons {
        println!("epsilon {epsilon}");
        let options = ExactOptions {
            epsilon,
            label_cap: 200_000,
        };
        for r in 0..roadmap.instances.len() {
            let name = &roadmap.region_names[r];
            query.targets = Some(vec![r]);
            let clock = Instant::now();
            let cheapest = exact_with(&roadmap, &prepared, &Uncertainty, &floors, &query, &options)
                .map_err(|e| e.to_string())?;
            let Some(best) = cheapest.outcomes[r].answer().map(|a| a.cost) else {
                println!("  {name:>4}: no feasible walk");
                continue;
            };
            println!(
                "  {name:>4}: cheapest {best:.4}, {} labels, {:.3} s",
                cheapest.stats.labels,
                clock.elapsed().as_secs_f64()
            );
            let ceilings = [1.0, 1.1, 1.25].map(|f| {
                (
                    format!("ceiling {f} x cheapest"),
                    FrontCeiling::absolute(best * f),
                )
            });
            let relative = (
                "relative ceiling 2".to_owned(),
                FrontCeiling {
                    relative: 2.0,
                    absolute: f64::INFINITY,
                },
            );
            for (label, ceiling) in ceilings.into_iter().chain([relative]) {
                let clock = Instant::now();
                let front = pareto_with(
                    &roadmap,
                    &prepared,
                    &Uncertainty,
                    &floors,
                    &query,
                    &options,
                    ceiling,
                )
                .map_err(|e| e.to_string())?;
                println!(
                    "        {label:<24} {:>7} labels, {:>5} walks, {:.3} s{}",
                    front.stats.labels,
                    front.fronts[r].len(),
                    clock.elapsed().as_secs_f64(),
                    if front.stats.cap_reached {
                        " (cap)"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().map_or("scenarios/office.json", String::as_str);
    let numbers: Result<Vec<f64>, _> = args.iter().skip(1).map(|a| a.parse::<f64>()).collect();
    let numbers = match numbers {
        Ok(n) => n,
        Err(e) => {
            eprintln!("error: DENSITY and EPSILON must be numbers: {e}");
            return ExitCode::FAILURE;
        }
    };
    let density = numbers.first().copied().unwrap_or(0.5);
    let epsilons = if numbers.len() > 1 {
        numbers[1..].to_vec()
    } else {
        vec![0.1, 0.5]
    };
    if let Err(e) = run(Path::new(path), density, &epsilons) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
