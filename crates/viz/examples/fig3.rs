//! A picture in the spirit of Fig. 3 of Thomas et al.: on the office roadmap, the shortest
//! route from `s` to a region (config 1) against the least c_Σ + c_Σg route (config 4), each
//! with its 2σ ellipses.
//! `cargo run -p tmpnav-viz --example fig3 -- [REGION] [OUT.svg]` (defaults: c5, fig3.svg).

use nalgebra::Point2;
use std::path::{Path, PathBuf};
use tmpnav_prm::{
    ExactOptions, Prepared, Query, RegionOutcome, Roadmap, Uncertainty, exact, scenario,
    shortest_length,
};
use tmpnav_viz::{Picture, xy_block};
use tmpnav_world::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let region = std::env::args().nth(1).unwrap_or_else(|| "c5".into());
    let out = PathBuf::from(std::env::args().nth(2).unwrap_or_else(|| "fig3.svg".into()));
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json");
    let office = Scenario::load(&file)?;
    let roadmap = Roadmap::build(
        &office,
        &scenario::roadmap_config(&office),
        scenario::start_position(&office),
    )?;
    let estimator = tmpnav_ekf::TransferEstimator::new(scenario::models(&office))?;
    let prepared = Prepared::new(estimator, &roadmap)?;
    let target = roadmap
        .region_index(&region)
        .ok_or_else(|| format!("no region `{region}` in the office"))?;
    let query = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&office),
        eta: office.planner.eta,
        targets: Some(vec![target]),
        collision_budget: f64::INFINITY,
    };
    let shortest = shortest_length(
        &roadmap,
        &prepared,
        &Query {
            eta: f64::INFINITY,
            ..query.clone()
        },
    )?;
    // A relative pruning slack keeps the label search quick for a picture.
    let options = ExactOptions {
        epsilon: 0.1,
        ..ExactOptions::default()
    };
    let informed = exact(&roadmap, &prepared, &Uncertainty, &query, &options)?;
    let mut picture = Picture::of_scenario(&office);
    picture.set_title(format!(
        "office: s → {region}, d = {}",
        office.planner.density
    ));
    for (label, result) in [
        ("config 1: shortest", &shortest),
        ("config 4: c_Σ + c_Σg", &informed),
    ] {
        match &result.outcomes[target] {
            RegionOutcome::Feasible(answer) => {
                let positions: Vec<Point2<f64>> = answer
                    .path
                    .iter()
                    .map(|&n| roadmap.nodes[n].position)
                    .collect();
                let covariances: Vec<_> = answer.beliefs.iter().map(|b| xy_block(&b.cov)).collect();
                let c_sigma: f64 = answer.beliefs[1..].iter().map(|b| b.cov.trace()).sum();
                let length: f64 = positions.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
                let label = format!(
                    "{label} ({length:.1} m, c_Σ + c_Σg = {:.2})",
                    c_sigma + answer.goal_trace
                );
                picture.add_plan(&label, &positions, &covariances);
                println!("{label}");
            }
            other => println!("{label}: {other:?}"),
        }
    }
    picture.write(&out)?;
    println!("picture {}", out.display());
    Ok(())
}
