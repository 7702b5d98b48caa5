//! `tmpnav roadmap`: build a scenario's belief roadmap (samples, instantiations, passage
//! nodes, collision-checked edges, per-edge drives and Belief Roadmap transfer matrices), print its size, the
//! free area and the build times, and optionally draw it as SVG.

use crate::exit::Outcome;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tmpnav_prm::{NodeKind, Prepared, PrmError, Roadmap, scenario as prm_scenario};
use tmpnav_viz::{Palette, Picture};
use tmpnav_world::{Connection, Scenario};

/// Arguments of `tmpnav roadmap`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file (JSON, see scenarios/README.md).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Samples per m² of free space (overrides `planner.density`).
    #[arg(long, allow_negative_numbers = true)]
    pub density: Option<f64>,
    /// Gaps up to this wide (m) get passage nodes; 0: uniform samples only (overrides
    /// `planner.passage_width`).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub passage_width: Option<f64>,
    /// Sampling seed (overrides `planner.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write a picture of the map and the roadmap to this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `tmpnav roadmap`.
pub fn run(args: Args, verbosity: crate::output::Verbosity) -> Outcome {
    let mut scenario = match Scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    if let Some(density) = args.density
        && let Err(e) = scenario.planner.set_density(density)
    {
        // The override came from the command line, so name the flag, not the file field.
        let reason = e.to_string();
        let reason = reason.strip_prefix("planner.density: ").unwrap_or(&reason);
        eprintln!("error: --density: {reason}");
        return Outcome::Usage;
    }
    if let Some(width) = args.passage_width {
        let planner = tmpnav_world::Planner {
            passage_width: width,
            ..scenario.planner
        };
        // The one parameter check, as for the scenario file and --param.
        if let Err(e) = planner.validate() {
            let reason = e.to_string();
            let reason = reason
                .strip_prefix("planner.passage_width: ")
                .unwrap_or(&reason);
            eprintln!("error: --passage-width: {reason}");
            return Outcome::Usage;
        }
        scenario.planner = planner;
    }
    if let Some(seed) = args.seed {
        scenario.planner.seed = seed;
    }

    let bar = verbosity.spinner("building the roadmap");
    let clock = Instant::now();
    let config = prm_scenario::roadmap_config(&scenario);
    let roadmap = match Roadmap::build(&scenario, &config, prm_scenario::start_position(&scenario))
    {
        Ok(r) => r,
        Err(e) => return roadmap_failure(&args, &e),
    };
    let transfer_clock = Instant::now();
    let prepared = tmpnav_ekf::TransferEstimator::new(prm_scenario::models(&scenario))
        .map_err(PrmError::from)
        .and_then(|estimator| Prepared::new(estimator, &roadmap))
        // Preparation is lazy (searches prepare the edges they use); this command
        // reports what preparing every edge costs.
        .and_then(|prepared| prepared.prepare_all(&roadmap));
    if let Err(e) = prepared {
        return roadmap_failure(&args, &e);
    }
    let transfer_time = transfer_clock.elapsed();
    let total = clock.elapsed();
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }

    let samples = roadmap
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Sample)
        .count();
    // The start node also counts as an instantiation of the region containing it; count
    // the sampled instantiations only, so that start + samples + instantiations = nodes.
    let instantiations = roadmap
        .nodes
        .iter()
        .filter(|n| matches!(n.kind, NodeKind::Instance(_)))
        .count();
    let passage_nodes = roadmap
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Passage)
        .count();
    let doors = roadmap
        .passages
        .iter()
        .filter(|p| p.kind == tmpnav_prm::PassageKind::Door)
        .count();
    // Samples in closed-off pockets (a room without a door) cost time and area but can never
    // be used; say how many there are.
    let reachable = roadmap
        .reachable_from(roadmap.start)
        .iter()
        .filter(|&&r| r)
        .count();
    let t = roadmap.timings;
    let connection = match scenario.planner.connection {
        Connection::Nearest(k) => format!("k = {k}"),
        Connection::Radius(r) => format!("radius = {r} m"),
    };

    if let Some(path) = &args.svg {
        let picture = picture(&scenario, &roadmap);
        if let Err(e) = picture.write(path) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return Outcome::InvalidInput;
        }
    }

    if args.json {
        let summary = json!({
            "scenario": scenario.name,
            "file": args.scenario.display().to_string(),
            "free_area_m2": roadmap.free_area,
            "density": scenario.planner.density,
            "seed": scenario.planner.seed,
            "nodes": roadmap.nodes.len(),
            "samples": samples,
            "instantiations": instantiations,
            "passage_width": scenario.planner.passage_width,
            "passage_nodes": passage_nodes,
            "passages": roadmap.passages.len(),
            "doors": doors,
            "regions": roadmap.region_names.len(),
            "reachable_nodes": reachable,
            "directed_edges": roadmap.edges.len(),
            "connections": roadmap.connection_count(),
            "build_seconds": {
                "total": total.as_secs_f64(),
                "sampling": t.sampling.as_secs_f64(),
                "connection": t.connection.as_secs_f64(),
                "observations": t.observations.as_secs_f64(),
                "transfer_matrices": transfer_time.as_secs_f64(),
            },
            "svg": args.svg.as_ref().map(|p| p.display().to_string()),
        });
        println!("{summary:#}");
    } else {
        println!(
            "scenario    {} ({})",
            scenario.name,
            args.scenario.display()
        );
        println!("free area   {:.1} m²", roadmap.free_area);
        println!(
            "density     {} per m² (seed {})",
            scenario.planner.density, scenario.planner.seed
        );
        println!(
            "nodes       {}: 1 start, {samples} samples, {instantiations} instantiations of {} regions, {passage_nodes} passage nodes",
            roadmap.nodes.len(),
            roadmap.region_names.len()
        );
        if scenario.planner.passage_width > 0.0 {
            println!(
                "passages    {} no wider than {} m: {doors} doors, {} corridor points",
                roadmap.passages.len(),
                scenario.planner.passage_width,
                roadmap.passages.len() - doors
            );
        }
        println!(
            "reachable   {reachable} of {} nodes from the start",
            roadmap.nodes.len()
        );
        println!(
            "edges       {} directed ({} connections, {connection})",
            roadmap.edges.len(),
            roadmap.connection_count()
        );
        println!(
            "build time  {:.3} s: sampling {:.3}, connection {:.3}, observations {:.3}, transfer matrices {:.3}",
            total.as_secs_f64(),
            t.sampling.as_secs_f64(),
            t.connection.as_secs_f64(),
            t.observations.as_secs_f64(),
            transfer_time.as_secs_f64()
        );
        if let Some(path) = &args.svg {
            println!("picture     {}", path.display());
        }
    }
    Outcome::Success
}

fn roadmap_failure(args: &Args, e: &PrmError) -> Outcome {
    eprintln!("error: {}: roadmap: {e}", args.scenario.display());
    if matches!(e, PrmError::Unreachable { .. }) {
        eprintln!("hint: a denser roadmap (--density) or another --seed may connect them");
    }
    Outcome::InvalidInput
}

fn picture(scenario: &Scenario, roadmap: &Roadmap) -> Picture {
    let mut picture = Picture::of_scenario(scenario);
    picture.set_title(format!(
        "{}: roadmap at d = {} per m², seed {}",
        scenario.name, scenario.planner.density, scenario.planner.seed
    ));
    let positions: Vec<_> = roadmap.nodes.iter().map(|n| n.position).collect();
    // Each connection appears as two directed edges; draw it once.
    let edges: Vec<(usize, usize)> = roadmap
        .edges
        .iter()
        .filter(|e| e.from < e.to)
        .map(|e| (e.from, e.to))
        .collect();
    picture.add_roadmap(&positions, &edges);
    let instances: Vec<_> = roadmap
        .instances
        .iter()
        .flatten()
        .map(|&n| roadmap.nodes[n].position)
        .collect();
    picture.add_points("region instantiations", &instances, Palette::colour(1));
    let passages: Vec<_> = roadmap
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Passage)
        .map(|n| n.position)
        .collect();
    if !passages.is_empty() {
        picture.add_points(
            "passage nodes (door centres and axes, corridor axes)",
            &passages,
            Palette::colour(2),
        );
    }
    picture
}
