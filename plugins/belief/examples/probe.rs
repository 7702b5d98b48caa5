//! Times one search from the start belief, for tuning: `cargo run --release -p
//! tmpnav-belief-plugin --example probe -- scenarios/office.json config4 exact 1.5`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::time::Instant;
use tmpnav_belief_plugin::{CostKind, Engine};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let text = std::fs::read_to_string(&args[0]).unwrap();
    let kind = match args[1].as_str() {
        "config1" => CostKind::PathLength,
        "config2" => CostKind::StraightLine,
        "config3" => CostKind::DistanceAndUncertainty,
        _ => CostKind::Uncertainty,
    };
    let mut params = vec![("search", args[2].as_str()), ("density", args[3].as_str())];
    if let Some(t) = args.get(4) {
        params.push(("epsilon", t.as_str()));
    }
    if let Some(c) = args.get(5) {
        params.push(("label_cap", c.as_str()));
    }
    let engine = Engine::new(kind, &params, &text).unwrap();
    let clock = Instant::now();
    let answers = engine.answers(&engine.initial_state()).unwrap();
    println!("search {:.3}s", clock.elapsed().as_secs_f64());
    for (r, a) in answers.iter().enumerate() {
        match a {
            Ok(m) => println!(
                "{} cost {:.4} trace {:.4} nodes {}",
                engine.roadmap.region_names[r],
                m.cost,
                m.goal_trace,
                m.path.len()
            ),
            Err(e) => println!("{} {e:?}", engine.roadmap.region_names[r]),
        }
    }
}
