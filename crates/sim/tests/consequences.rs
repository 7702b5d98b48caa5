//! Uncertainty has consequences: through the same narrow door, a route that passes
//! landmarks succeeds more often than the shorter route in the dark. This is the claim
//! belief-space planning rests on (the paper's config4 against config1), checked on a map
//! small enough to reason about by hand.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use tmpnav_ekf::Belief;
use tmpnav_sim::{Leg, Mission, MonteCarlo, PlannedNode, SimOptions, Simulator, compare_plans};
use tmpnav_world::Scenario;

/// A 20 m × 10 m room; a wall at x = 15 with a 1 m door (y 4.5 to 5.5) to the goal room;
/// landmarks only along the north wall (sensor range 3 m: invisible from y = 5).
fn room() -> Scenario {
    let text = r#"{
        "bounds": {"min": [0, 0], "max": [20, 10]},
        "walls": [[[15, 0], [15, 4.5]], [[15, 5.5], [15, 10]]],
        "regions": [
            {"name": "s", "kind": "start", "polygon": [[0.5, 4], [2, 4], [2, 6], [0.5, 6]]},
            {"name": "g", "kind": "goal", "polygon": [[16, 3], [19, 3], [19, 7], [16, 7]]}
        ],
        "landmarks": [
            {"id": 1, "position": [8, 9.5]}, {"id": 2, "position": [10, 9.5]},
            {"id": 3, "position": [12, 9.5]}, {"id": 4, "position": [14, 9.5]}
        ],
        "sensor": {"range": 3.0},
        "start": {"mean": [1, 5, 0]}
    }"#;
    Scenario::from_json_str(text, Path::new("."), "room").unwrap()
}

fn mission(scenario: &Scenario, waypoints: &[(f64, f64)]) -> Mission {
    Mission {
        start: Belief::new(scenario.start.mean, scenario.start.covariance),
        legs: vec![Leg {
            action: "(goto_region r s g)".into(),
            goal_region: "g".into(),
            nodes: waypoints
                .iter()
                .map(|&(x, y)| PlannedNode::at(x, y))
                .collect(),
        }],
    }
}

#[test]
fn the_informed_route_beats_the_short_one_through_a_narrow_door() {
    let scenario = room();
    let options = SimOptions::from_scenario(&scenario);
    let dark = Simulator::new(
        &scenario,
        mission(&scenario, &[(1.0, 5.0), (14.0, 5.0), (17.0, 5.0)]),
        options,
    )
    .unwrap();
    let informed = Simulator::new(
        &scenario,
        mission(
            &scenario,
            &[
                (1.0, 5.0),
                (7.0, 8.0),
                (13.0, 8.0),
                (14.0, 5.0),
                (17.0, 5.0),
            ],
        ),
        options,
    )
    .unwrap();
    let rows = compare_plans(
        &[("dark", &dark), ("informed", &informed)],
        &MonteCarlo {
            runs: 300,
            seed: 11,
            threads: None,
        },
    )
    .unwrap();
    let (d, i) = (&rows[0].summary, &rows[1].summary);
    eprintln!("{}", tmpnav_sim::comparison_line(&rows));
    assert!(
        i.success_rate > d.success_rate + 0.2,
        "informed {} vs dark {}",
        i.success_rate,
        d.success_rate
    );
    assert!(i.collision_rate < d.collision_rate);
    assert!(i.final_estimation_error_mean < d.final_estimation_error_mean);
}
