//! The predicted success (`tmpnav_sim::predict`, the linear-Gaussian closed loop) against
//! the simulator's measured success, on a cubicle entered through its door by a noisy
//! robot; the two share the scenario and the models, not the code that runs the loop.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use tmpnav_ekf::{Belief, UpdateAt};
use tmpnav_sim::{
    Leg, Mission, MonteCarlo, PlannedNode, SimOptions, Simulator, predict, scenario_models,
};
use tmpnav_world::Scenario;

/// A 4 m × 4 m cubicle [5, 9]² whose west wall has a 1.2 m door between y = 6.4 and
/// y = 7.6, a noisy robot (five times the default odometry noise) and two landmarks.
fn cubicle() -> Scenario {
    let text = r#"{
        "bounds": {"min": [0, 0], "max": [10, 10]},
        "walls": [[[5, 7.6], [5, 9], [9, 9], [9, 5], [5, 5], [5, 6.4]]],
        "regions": [
            {"name": "s", "kind": "start", "polygon": [[0.5, 0.5], [2.5, 0.5], [2.5, 9.5], [0.5, 9.5]]},
            {"name": "c1", "kind": "cubicle", "polygon": [[5, 5], [9, 5], [9, 9], [5, 9]]}
        ],
        "landmarks": [{"id": 1, "position": [0.5, 9.5]}, {"id": 2, "position": [8.5, 8.5]}],
        "robot": {"alpha1": 0.01, "alpha2": 0.0025, "alpha3": 0.05, "alpha4": 0.0025},
        "start": {"mean": [1.5, 7, 0], "covariance": [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.005]]}
    }"#;
    Scenario::from_json_str(text, Path::new("."), "cubicle").unwrap()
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

fn measured(scenario: &Scenario, plan: &Mission) -> f64 {
    let mut options = SimOptions::from_scenario(scenario);
    options.update_at = UpdateAt::Steps;
    let sim = Simulator::new(scenario, plan.clone(), options).unwrap();
    MonteCarlo {
        runs: 1000,
        seed: 5,
        threads: None,
    }
    .execute(&sim)
    .unwrap()
    .summary
    .success_rate
}

fn predicted(scenario: &Scenario, plan: &Mission) -> f64 {
    predict(
        scenario,
        plan,
        &scenario_models(scenario),
        scenario.planner.step_length,
        UpdateAt::Steps,
        4000,
        5,
    )
    .unwrap()
    .success
}

#[test]
fn predicted_success_agrees_with_the_simulated_one() {
    let scenario = cubicle();
    // Through the door's centre, and 0.25 m off it (towards the south jamb).
    for (path, y) in [("centre", 7.0), ("off centre", 6.75)] {
        let plan = mission(&scenario, &[(1.5, 7.0), (3.5, y), (7.0, y)]);
        let (m, p) = (measured(&scenario, &plan), predicted(&scenario, &plan));
        eprintln!("{path}: measured {m}, predicted {p}");
        // Not a test of a trivial plan: runs fail off the centre (measured 0.945 there;
        // 0.979 through the centre).
        assert!(path == "centre" || m < 0.97, "{path}: measured {m}");
        // Standard errors up to 0.007 (1000 runs) and 0.004 (4000 draws); the model is
        // optimistic by a few points more (predicted 1.000 and 0.988 here): it leaves out
        // the steering limit and the filter's nonlinearity. With a 1 m door and a start
        // variance of 0.03 m² it said 0.9998 where 0.932 was measured (see the README).
        assert!((m - p).abs() < 0.06, "{path}: measured {m}, predicted {p}");
    }
    let centre = predicted(
        &scenario,
        &mission(&scenario, &[(1.5, 7.0), (3.5, 7.0), (7.0, 7.0)]),
    );
    let jamb = predicted(
        &scenario,
        &mission(&scenario, &[(1.5, 7.0), (3.5, 6.75), (7.0, 6.75)]),
    );
    assert!(centre > jamb, "centre {centre} vs off centre {jamb}");
}

#[test]
fn prediction_is_deterministic_and_refuses_zero_samples() {
    let scenario = cubicle();
    let plan = mission(&scenario, &[(1.5, 7.0), (3.5, 7.0), (7.0, 7.0)]);
    assert_eq!(predicted(&scenario, &plan), predicted(&scenario, &plan));
    let models = scenario_models(&scenario);
    assert!(predict(&scenario, &plan, &models, 0.5, UpdateAt::Steps, 0, 1).is_err());
}
