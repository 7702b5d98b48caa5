//! Cubicle entries and collisions, noise-free so that the oracle is the geometry itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use tmpnav_ekf::Belief;
use tmpnav_sim::{Leg, Mission, MonteCarlo, PlannedNode, SimOptions, Simulator, TrueNoise};
use tmpnav_world::Scenario;

/// A 4 m × 4 m cubicle [5, 9]² whose west wall has a 2 m door between y = 6 and y = 8.
fn office() -> Scenario {
    let text = r#"{
        "bounds": {"min": [0, 0], "max": [10, 10]},
        "walls": [[[5, 8], [5, 9], [9, 9], [9, 5], [5, 5], [5, 6]]],
        "regions": [
            {"name": "s", "kind": "start", "polygon": [[0.5, 0.5], [2.5, 0.5], [2.5, 9.5], [0.5, 9.5]]},
            {"name": "c1", "kind": "cubicle", "polygon": [[5, 5], [9, 5], [9, 9], [5, 9]]}
        ],
        "landmarks": [{"id": 1, "position": [4.5, 9.5]}, {"id": 2, "position": [8.5, 8.5]}],
        "start": {"mean": [1.5, 7, 0]}
    }"#;
    Scenario::from_json_str(text, Path::new("."), "office").unwrap()
}

fn mission(scenario: &Scenario, waypoints: &[(f64, f64)]) -> Mission {
    Mission {
        start: Belief::new(scenario.start.mean, scenario.start.covariance),
        legs: vec![Leg {
            action: "(goto_region s c1)".into(),
            goal_region: "c1".into(),
            nodes: waypoints
                .iter()
                .map(|&(x, y)| PlannedNode::at(x, y))
                .collect(),
        }],
    }
}

fn noise_free(scenario: &Scenario, stop_on_collision: bool) -> SimOptions {
    let mut options = SimOptions::from_scenario(scenario);
    options.noise = TrueNoise::NONE;
    options.stop_on_collision = stop_on_collision;
    options
}

#[test]
fn entering_through_the_door_is_recognised() {
    let scenario = office();
    let plan = mission(&scenario, &[(1.5, 7.0), (4.0, 7.0), (7.0, 7.0)]);
    let record = Simulator::new(&scenario, plan, noise_free(&scenario, true))
        .unwrap()
        .run(1, 0);
    assert!(record.success && !record.collided);
    assert_eq!(record.legs[0].entered_through_door, Some(true));
    assert!(record.legs[0].reached);
}

#[test]
fn entering_through_a_wall_is_a_collision_and_not_a_door_entry() {
    let scenario = office();
    // In from the south, straight through the wall y = 5.
    let plan = mission(&scenario, &[(1.5, 7.0), (3.0, 3.0), (7.0, 3.0), (7.0, 7.0)]);
    let carry_on = Simulator::new(&scenario, plan.clone(), noise_free(&scenario, false))
        .unwrap()
        .run(1, 0);
    assert!(carry_on.collided && !carry_on.success);
    assert_eq!(carry_on.legs[0].entered_through_door, Some(false));
    assert!(
        carry_on.legs[0].reached,
        "it did get inside, through the wall"
    );
    let collision = carry_on.collision.as_ref().unwrap();
    assert!((collision.position[1] - 5.0).abs() < 0.5, "{collision:?}");

    let stopped = Simulator::new(&scenario, plan, noise_free(&scenario, true))
        .unwrap()
        .run(1, 0);
    assert!(stopped.collided && !stopped.legs[0].reached);
    assert_eq!(stopped.legs[0].entered_through_door, Some(false));
    // The run ended with the step that touched the wall, short of the cubicle's inside.
    let last = stopped.trace.last().unwrap();
    assert_eq!(stopped.collision.as_ref().unwrap().position, *last);
    assert!(last[1] <= 5.0 + 1e-9, "{last:?}");
    assert!(stopped.trace.len() < carry_on.trace.len());
}

#[test]
fn grazing_the_door_jamb_under_noise_collides_sometimes() {
    let scenario = office();
    // Through the door 0.3 m from its south jamb (robot radius 0.2): free when noise-free,
    // but a few centimetres of error touch the jamb.
    let plan = mission(&scenario, &[(1.5, 7.0), (1.5, 6.3), (7.0, 6.3)]);
    let clean = Simulator::new(&scenario, plan.clone(), noise_free(&scenario, true))
        .unwrap()
        .run(1, 0);
    assert!(clean.success);
    let noisy = Simulator::new(&scenario, plan, SimOptions::from_scenario(&scenario)).unwrap();
    let report = MonteCarlo {
        runs: 200,
        seed: 5,
        threads: None,
    }
    .execute(&noisy)
    .unwrap();
    let s = &report.summary;
    assert!(s.collision_rate > 0.0 && s.collision_rate < 1.0, "{s:?}");
    assert!(
        (s.success_rate + s.collision_rate - 1.0).abs() < 0.05,
        "{s:?}"
    );
    // Every run that collided while entering was not a door entry.
    for r in &report.records {
        if r.legs[0].entered_through_door == Some(true) {
            assert!(!r.collided || r.collision.as_ref().unwrap().position[0] > 5.2);
        }
    }
}
