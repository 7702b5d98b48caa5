//! Draws the shipped scenarios with a grid roadmap, a synthetic plan with growing
//! covariance and noisy traces, to check the pictures by eye:
//! `cargo run -p tmpnav-viz --example gallery -- OUT_DIR`.

use nalgebra::{Matrix2, Point2};
use std::path::PathBuf;
use tmpnav_viz::Picture;
use tmpnav_world::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out)?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    for name in ["office", "willow", "lab"] {
        let scenario = Scenario::load(&root.join(format!("{name}.json")))?;
        let mut picture = Picture::of_scenario(&scenario);
        let b = scenario.world.bounds();
        // A 1.5 m grid roadmap with 4-neighbour edges where the robot can drive.
        let mut nodes = Vec::new();
        let mut index = std::collections::HashMap::new();
        let (nx, ny) = ((b.width() / 1.5) as i64, (b.height() / 1.5) as i64);
        for i in 0..nx {
            for j in 0..ny {
                let p = Point2::new(
                    b.min.x + 0.75 + 1.5 * i as f64,
                    b.min.y + 0.75 + 1.5 * j as f64,
                );
                if scenario.robot_free(&p) {
                    index.insert((i, j), nodes.len());
                    nodes.push(p);
                }
            }
        }
        let mut edges = Vec::new();
        for (&(i, j), &a) in &index {
            for (di, dj) in [(1, 0), (0, 1)] {
                if let Some(&b) = index.get(&(i + di, j + dj))
                    && scenario.robot_path_free(&nodes[a], &nodes[b])
                {
                    edges.push((a, b));
                }
            }
        }
        picture.add_roadmap(&nodes, &edges);
        let start = Point2::new(scenario.start.mean.x, scenario.start.mean.y);
        let goal = scenario
            .regions
            .last()
            .map(|r| r.centroid())
            .unwrap_or(start);
        let plan: Vec<Point2<f64>> = (0..=12)
            .map(|k| start + (goal - start) * (k as f64 / 12.0))
            .collect();
        let covariances: Vec<Matrix2<f64>> = (0..=12)
            .map(|k| {
                let s = 0.01 + 0.02 * k as f64;
                Matrix2::new(s, 0.4 * s, 0.4 * s, 0.5 * s)
            })
            .collect();
        picture.add_plan("straight plan (synthetic)", &plan, &covariances);
        let traces: Vec<Vec<Point2<f64>>> = (0..5)
            .map(|r| {
                plan.iter()
                    .enumerate()
                    .map(|(k, p)| {
                        let wobble = ((r * 7 + k * 3) % 11) as f64 / 11.0 - 0.5;
                        Point2::new(
                            p.x + 0.1 * k as f64 * wobble,
                            p.y - 0.08 * k as f64 * wobble,
                        )
                    })
                    .collect()
            })
            .collect();
        picture.add_traces("traces (synthetic)", &traces);
        picture.write(&out.join(format!("{name}.svg")))?;
    }
    Ok(())
}
