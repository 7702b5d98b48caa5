//! The collision-risk bound on the office: from the start belief, the risk of each
//! region's answer of the paper's BFS and of the exact search without a budget, then the
//! exact search under a budget (time, labels, answers). A diagnostic for choosing
//! `planner.collision_probability`; run in release:
//! `cargo run --release -p tmpnav-prm --example risk_office [SCENARIO] [BUDGET]`.

use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

use tmpnav_ekf::TransferEstimator;
use tmpnav_prm::{
    ExactOptions, Prepared, Query, RegionOutcome, Roadmap, SearchResult, Uncertainty, bfs, exact,
    scenario,
};
use tmpnav_world::Scenario;

fn show(name: &str, roadmap: &Roadmap, result: &SearchResult) {
    println!(
        "{name}: {:.1} ms, {} labels{}",
        result.stats.elapsed.as_secs_f64() * 1e3,
        result.stats.labels,
        if result.stats.cap_reached {
            ", LABEL CAP REACHED"
        } else {
            ""
        }
    );
    for (r, outcome) in result.outcomes.iter().enumerate() {
        let region = &roadmap.region_names[r];
        match outcome {
            RegionOutcome::Feasible(a) => println!(
                "  {region:>3}: cost {:7.3} goal trace {:.3} risk {:.4} ({} nodes)",
                a.cost,
                a.goal_trace,
                a.risk,
                a.path.len()
            ),
            RegionOutcome::TooRisky { least_risk } => {
                println!("  {region:>3}: too risky (least risk {least_risk:.4})")
            }
            RegionOutcome::Infeasible { best_goal_trace } => {
                println!("  {region:>3}: infeasible (least trace {best_goal_trace:.3})")
            }
            RegionOutcome::Unreached => println!("  {region:>3}: unreached"),
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().map_or("scenarios/office.json", String::as_str);
    let budget: f64 = args.get(1).and_then(|b| b.parse().ok()).unwrap_or(0.1);
    let run = || -> Result<(), String> {
        let sc = Scenario::load(Path::new(path)).map_err(|e| e.to_string())?;
        let roadmap = scenario::roadmap(&sc).map_err(|e| e.to_string())?;
        let models = scenario::models(&sc);
        let risk = Arc::new(scenario::risk_model(&sc, &roadmap));
        let prepared = Prepared::new(
            TransferEstimator::new(models).map_err(|e| e.to_string())?,
            &roadmap,
        )
        .map_err(|e| e.to_string())?
        .with_risk(risk);
        let mut query = Query {
            start: roadmap.start,
            belief: scenario::start_belief(&sc),
            eta: sc.planner.eta,
            targets: None,
            collision_budget: 1e9,
        };
        println!(
            "{} nodes, {} edges",
            roadmap.nodes.len(),
            roadmap.edges.len()
        );
        let options = ExactOptions {
            epsilon: 0.1,
            label_cap: 200_000,
        };
        show(
            "bfs, risk priced, no budget",
            &roadmap,
            &bfs(&roadmap, &prepared, &Uncertainty, &query).map_err(|e| e.to_string())?,
        );
        show(
            "exact, risk priced, no budget",
            &roadmap,
            &exact(&roadmap, &prepared, &Uncertainty, &query, &options)
                .map_err(|e| e.to_string())?,
        );
        query.collision_budget = budget;
        show(
            &format!("bfs, budget {budget}"),
            &roadmap,
            &bfs(&roadmap, &prepared, &Uncertainty, &query).map_err(|e| e.to_string())?,
        );
        show(
            &format!("exact, budget {budget}"),
            &roadmap,
            &exact(&roadmap, &prepared, &Uncertainty, &query, &options)
                .map_err(|e| e.to_string())?,
        );
        // From one instantiation of every region, with a posterior-like belief.
        for (r, list) in roadmap.instances.iter().enumerate() {
            let Some(&node) = list.first() else { continue };
            let p = roadmap.nodes[node].position;
            let q = Query {
                start: node,
                belief: tmpnav_ekf::Belief::new(
                    nalgebra::Vector3::new(p.x, p.y, 0.0),
                    nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.04, 0.04, 0.01)),
                ),
                ..query.clone()
            };
            let free = Query {
                collision_budget: f64::INFINITY,
                ..q.clone()
            };
            let unpriced = exact(&roadmap, &prepared, &Uncertainty, &free, &options)
                .map_err(|e| e.to_string())?;
            println!(
                "  without a budget: {:.1} ms, {} labels",
                unpriced.stats.elapsed.as_secs_f64() * 1e3,
                unpriced.stats.labels
            );
            let result = exact(&roadmap, &prepared, &Uncertainty, &q, &options)
                .map_err(|e| e.to_string())?;
            let risky = result
                .outcomes
                .iter()
                .filter(|o| matches!(o, RegionOutcome::TooRisky { .. }))
                .count();
            println!(
                "from {}: {:.1} ms, {} labels{}, {} too risky",
                roadmap.region_names[r],
                result.stats.elapsed.as_secs_f64() * 1e3,
                result.stats.labels,
                if result.stats.cap_reached { " CAP" } else { "" },
                risky
            );
        }
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
