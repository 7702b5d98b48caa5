//! The mission search ([`tmpnav_prm::mission`]) on a scenario: the cheapest walk sequence
//! that visits the given target regions in any order and ends in the last one, with
//! config-4 costs, at each ε given, without a collision budget or with one for the whole
//! mission (`budget=B`: the scenario's risk model, `tmpnav_prm::risk`); each leg is
//! re-priced by `evaluate_walk` as a check. Compare the motion cost with the sum of a
//! `tmpnav plan` run's "motion cost" lines on the same roadmap.
//!
//! `per-pruning`: the earlier ε rule ([`MissionOptions::per_pruning`]) instead of the
//! apexes.
//!
//! Usage: `mission SCENARIO DENSITY EPSILONS [per-pruning] [across] [cap=N] [budget=B] TARGET... LAST`, EPSILONS
//! comma-separated, e.g. `mission scenarios/office.json 0.5 0.5,0.1 budget=0.1 c3 c6 l`.

use std::path::Path;
use std::process::ExitCode;

use tmpnav_ekf::TransferEstimator;
use tmpnav_prm::{
    MissionOptions, MissionQuery, Prepared, Uncertainty, mission, scenario, search::evaluate_walk,
};
use tmpnav_world::Scenario;

fn run(args: &[String]) -> Result<(), String> {
    let [path, density, epsilons, goals @ ..] = args else {
        return Err(
            "usage: mission SCENARIO DENSITY EPSILONS [per-pruning] [across] [cap=N] [budget=B] TARGET... LAST"
                .to_owned(),
        );
    };
    let (per_pruning, goals) = match goals.split_first() {
        Some((first, rest)) if first == "per-pruning" => (true, rest),
        _ => (false, goals),
    };
    let (across, goals) = match goals.split_first() {
        Some((first, rest)) if first == "across" => (true, rest),
        _ => (false, goals),
    };
    let (label_cap, goals) = match goals.split_first() {
        Some((first, rest)) if first.starts_with("cap=") => (
            first["cap=".len()..]
                .parse::<usize>()
                .map_err(|e| format!("cap: {e}"))?,
            rest,
        ),
        _ => (MissionOptions::default().label_cap, goals),
    };
    let (budget, goals) = match goals.split_first() {
        Some((first, rest)) if first.starts_with("budget=") => (
            first["budget=".len()..]
                .parse::<f64>()
                .map_err(|e| format!("budget: {e}"))?,
            rest,
        ),
        _ => (f64::INFINITY, goals),
    };
    let Some((last, targets)) = goals.split_last() else {
        return Err("name the last region".to_owned());
    };
    let density: f64 = density.parse().map_err(|e| format!("DENSITY: {e}"))?;
    let epsilons: Vec<f64> = epsilons
        .split(',')
        .map(|e| e.parse().map_err(|e| format!("EPSILONS: {e}")))
        .collect::<Result<_, _>>()?;
    let mut sc = Scenario::load(Path::new(path)).map_err(|e| e.to_string())?;
    sc.planner.set_density(density).map_err(|e| e.to_string())?;
    let roadmap = scenario::roadmap(&sc).map_err(|e| e.to_string())?;
    let prepared = Prepared::new(
        TransferEstimator::new(scenario::models(&sc)).map_err(|e| e.to_string())?,
        &roadmap,
    )
    .map_err(|e| e.to_string())?
    .with_risk(std::sync::Arc::new(scenario::risk_model(&sc, &roadmap)));
    let region = |name: &String| {
        roadmap
            .region_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("no region `{name}`"))
    };
    let query = MissionQuery {
        start: roadmap.start,
        belief: scenario::start_belief(&sc),
        eta: sc.planner.eta,
        targets: targets.iter().map(region).collect::<Result<_, _>>()?,
        last: region(last)?,
        collision_budget: budget,
    };
    println!(
        "{path}, density {density}: {} nodes, {} edges; visit {} then {last}; collision budget {budget}",
        roadmap.nodes.len(),
        roadmap.edges.len(),
        targets.join(" ")
    );
    for epsilon in epsilons {
        let options = MissionOptions {
            epsilon,
            per_pruning,
            merge_across_arrivals: across,
            label_cap,
        };
        let result = mission(&roadmap, &prepared, &Uncertainty, &query, &options)
            .map_err(|e| e.to_string())?;
        let s = &result.stats;
        let Some(cost) = result.cost else {
            println!(
                "epsilon {epsilon}: no mission ({} labels, {} expanded, {} dominated, {} superseded, {} merged{}, {:.3} s)",
                s.labels,
                s.expansions,
                s.dominated,
                s.superseded,
                result.merged,
                if s.cap_reached { ", cap" } else { "" },
                s.elapsed.as_secs_f64()
            );
            continue;
        };
        println!(
            "epsilon {epsilon}: motion cost {cost:.6}, risk {:.4}; {} labels, {} expanded, {} dominated, {} superseded, {} merged, {:.3} s",
            result.risk,
            s.labels,
            s.expansions,
            s.dominated,
            s.superseded,
            result.merged,
            s.elapsed.as_secs_f64()
        );
        let mut belief = query.belief;
        let mut repriced = 0.0;
        for leg in &result.legs {
            let (c, beliefs) = evaluate_walk(&roadmap, &prepared, &Uncertainty, &belief, &leg.path)
                .ok_or("a leg that is not a walk on the roadmap")?;
            repriced += c;
            belief = *beliefs.last().ok_or("an empty leg")?;
            println!(
                "  → {:<4} cost {:.6} (re-priced {c:.6}), goal trace {:.4}, risk {:.4}, {} edges",
                roadmap.region_names[leg.region],
                leg.cost,
                leg.goal_trace,
                leg.risk,
                leg.path.len() - 1
            );
        }
        println!("  re-priced total {repriced:.6}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
